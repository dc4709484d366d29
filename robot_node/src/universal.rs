//! The universal translator `u` and the encoders that prove it universal (paper Sec. 3;
//! DESIGN.md item 6).
//!
//! `u` reads a gene as instruction triples `(c, X, Y)` and emits the script instruction
//! `A(X, Y)` where the command `A` is chosen by the *class* of the byte `c`. Its 17 states:
//!
//! ```text
//!            h100 class of c                    true
//!   [1 NXT] ───────────────────▶ [2+A NXT] ───────────▶ [10+A A(100, 99)] ──(none: back to 1)
//!   at c                          at X                    at X: emits A(X, Y)   then at Y: NXT
//! ```
//!
//! State 1 (initial, `NXT`) sits on `c` and branches on `h100 = c` into the selector state of
//! command `A`; on `X` the selector passes unconditionally to the emitter of `A`, whose operation
//! `A(100, 99)` inserts `A(X, Y)` (current and next symbol); on `Y` the emitter has no true
//! transition and falls back to the initial state, which is the skip. The next triple starts at
//! the next symbol.
//!
//! Command classes. Mutation M adds rounded `N(0, d²)` values (d = 2) and appends bytes drawn
//! the same way, so the bytes of an evolving gene stay near 0 (mod 256): a byte mutated 15 times
//! in a run drifts by about `2·√15 ≈ 8`. The classes are therefore narrow windows around 0 on the
//! byte circle (read as signed), so that freshly appended triples already mean different
//! commands, and the most constructive commands (`cmd`, `edg`) sit nearest 0:
//!
//! | c (unsigned)   | signed       | command |
//! |----------------|--------------|---------|
//! | 0..=2          | 0..=2        | cmd     |
//! | 253..=255      | −3..=−1      | edg     |
//! | 3..=5          | 3..=5        | TH      |
//! | 250..=252      | −6..=−4      | TO      |
//! | 6..=8          | 6..=8        | par     |
//! | 247..=249      | −9..=−7      | TC      |
//! | 9..=127        | 9..=127      | nod     |
//! | 128..=246      | −128..=−10   | add     |
//!
//! [`encode`] turns any automaton of either space into a script that rebuilds it exactly
//! (`cmd`/`par`/`add` per state in insertion order, then per transition the postfix condition as
//! `TH`/`TC`/`TO` followed by `edg`) and writes each instruction as a triple; so
//! `dec(encode_behaviour(b), u) = b` and `dec_trans(encode_translator(t), u) = t` for every `b`,
//! `t` (property-tested). [`initial_translator_gene`] is `g₀ = encode_translator(u)`, for which
//! `dec_trans(g₀, u) = u`: the flexible GPM starts at a fixpoint.

use crate::automaton::{Automaton, CommandSet, Mapt, Marb, Operation, Space, TranslatorCmd};
use crate::condition::{Atom, CmpOp, Condition, Connective, Operand, Token};
use crate::script::{Instr, ScriptCmd};
use std::sync::OnceLock;

/// Command class boundaries in transition order (first true wins): `(comparison, constant,
/// command)`; the last class takes everything else.
const CLASSES: [(CmpOp, u8, ScriptCmd); 7] = [
    (CmpOp::Lt, 3, ScriptCmd::Cmd),
    (CmpOp::Lt, 6, ScriptCmd::TH),
    (CmpOp::Lt, 9, ScriptCmd::Par),
    (CmpOp::Lt, 128, ScriptCmd::Nod),
    (CmpOp::Gt, 252, ScriptCmd::Edg),
    (CmpOp::Gt, 249, ScriptCmd::TO),
    (CmpOp::Gt, 246, ScriptCmd::TC),
];
const LAST_CLASS: ScriptCmd = ScriptCmd::Add;

/// The byte the encoder writes for a command: the member of its class nearest 0.
pub fn command_byte(cmd: ScriptCmd) -> u8 {
    match cmd {
        ScriptCmd::Cmd => 0,
        ScriptCmd::Edg => 255,
        ScriptCmd::TH => 3,
        ScriptCmd::TO => 252,
        ScriptCmd::Par => 6,
        ScriptCmd::TC => 249,
        ScriptCmd::Nod => 9,
        ScriptCmd::Add => 246,
    }
}

/// The command that `u` reads from a command byte (reference implementation of the classes,
/// used by tests and tools; `u` itself decides by its transitions).
pub fn command_class(c: u8) -> ScriptCmd {
    for (op, k, cmd) in CLASSES {
        if op.apply(c, k) {
            return cmd;
        }
    }
    LAST_CLASS
}

const SKIP: u8 = 1;
fn selector(c: ScriptCmd) -> u8 {
    2 + c as u8
}
fn emitter(c: ScriptCmd) -> u8 {
    10 + c as u8
}

fn build_universal() -> Mapt {
    let mut u = Mapt::new();
    u.insert_state(SKIP, Operation::new(TranslatorCmd::NXT, 0, 0));
    for c in ScriptCmd::ALL {
        u.insert_state(selector(c), Operation::new(TranslatorCmd::NXT, 0, 0));
    }
    for c in ScriptCmd::ALL {
        // A(100, 99): parameters are the current and the next symbol.
        u.insert_state(emitter(c), Operation::new(c.translator(), 100, 99));
    }
    let h100 = Operand::Sensor(1);
    for (op, k, cmd) in CLASSES {
        let cond = Condition::atom(Atom::Cmp(h100, op, Operand::Const(k)));
        u.insert_transition(SKIP, selector(cmd), cond);
    }
    u.insert_transition(SKIP, selector(LAST_CLASS), Condition::always());
    for c in ScriptCmd::ALL {
        u.insert_transition(selector(c), emitter(c), Condition::always());
    }
    u
}

/// The universal translator `u`.
pub fn universal() -> &'static Mapt {
    static U: OnceLock<Mapt> = OnceLock::new();
    U.get_or_init(build_universal)
}

/// `g₀`: the translator gene that `u` decodes to `u` itself.
pub fn initial_translator_gene() -> &'static [u8] {
    static G: OnceLock<Vec<u8>> = OnceLock::new();
    G.get_or_init(|| encode(universal()))
}

/// A script that rebuilds `a` exactly when interpreted from scratch.
pub fn script_for<S: Space>(a: &Automaton<S>) -> Vec<Instr> {
    let mut s = Vec::new();
    for st in a.states() {
        s.push(Instr::new(ScriptCmd::Cmd, st.name, st.op.cmd.index()));
        s.push(Instr::new(ScriptCmd::Par, st.name, st.op.x));
        s.push(Instr::new(ScriptCmd::Add, st.name, st.op.y));
    }
    let th = |z: Operand| match z {
        Operand::Sensor(i) => Instr::new(ScriptCmd::TH, S::SENSOR_FIRST + i, 0),
        Operand::Const(c) => Instr::new(ScriptCmd::TH, c, 128),
    };
    for st in a.states() {
        for t in &st.out {
            for tok in t.cond.tokens() {
                match *tok {
                    Token::Atom(Atom::True) => s.push(Instr::new(ScriptCmd::TC, 0, 0)),
                    Token::Atom(Atom::False) => s.push(Instr::new(ScriptCmd::TC, 1, 0)),
                    Token::Atom(Atom::Cmp(x, op, y)) => {
                        s.push(th(x));
                        s.push(th(y));
                        s.push(Instr::new(ScriptCmd::TO, op.index(), 0));
                    }
                    Token::Join(c) => s.push(Instr::new(
                        ScriptCmd::TO,
                        Connective::ALL
                            .iter()
                            .position(|&k| k == c)
                            .expect("in ALL") as u8,
                        0,
                    )),
                }
            }
            s.push(Instr::new(ScriptCmd::Edg, st.name, t.to));
        }
    }
    s
}

/// A gene `g` with `decode::<S>(g, u) = a`.
pub fn encode<S: Space>(a: &Automaton<S>) -> Vec<u8> {
    script_for(a)
        .into_iter()
        .flat_map(|i| [command_byte(i.cmd), i.x, i.y])
        .collect()
}

/// A behavioural gene `g` with `dec(g, u) = b`.
pub fn encode_behaviour(b: &Marb) -> Vec<u8> {
    encode(b)
}

/// A translator gene `g` with `dec_trans(g, u) = t`.
pub fn encode_translator(t: &Mapt) -> Vec<u8> {
    encode(t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::translate::{dec, dec_trans, script};

    #[test]
    fn command_bytes_fall_in_their_classes() {
        for c in ScriptCmd::ALL {
            assert_eq!(command_class(command_byte(c)), c);
        }
        assert_eq!(command_class(2), ScriptCmd::Cmd);
        assert_eq!(command_class(127), ScriptCmd::Nod);
        assert_eq!(command_class(128), ScriptCmd::Add);
        assert_eq!(command_class(253), ScriptCmd::Edg);
    }

    #[test]
    fn u_reads_triples_by_class() {
        // For every command byte, u emits A(X, Y) with A = command_class(c).
        for c in 0..=255u8 {
            let s = script(&[c, 17, 42], universal());
            assert_eq!(s, vec![Instr::new(command_class(c), 17, 42)], "c = {c}");
        }
        // Consecutive triples, and a trailing partial triple reads Y = 0.
        let s = script(&[0, 1, 2, 255, 3, 4, 3, 9], universal());
        assert_eq!(
            s,
            vec![
                Instr::new(ScriptCmd::Cmd, 1, 2),
                Instr::new(ScriptCmd::Edg, 3, 4),
                Instr::new(ScriptCmd::TH, 9, 0),
            ]
        );
    }

    #[test]
    fn g0_is_a_fixpoint_of_u() {
        let g0 = initial_translator_gene();
        assert_eq!(&dec_trans(g0, universal()), universal());
        assert_eq!(universal().len(), 17);
        assert_eq!(g0.len() % 3, 0);
    }

    #[test]
    fn fig5a_round_trips() {
        let a = crate::text::parse::<crate::automaton::Behaviour>(
            "state 1 Move(1)\nstate 2 TurnLeft(1)\n1 -> 1 : h1 <= 30\n1 -> 2 : h1 > 30\n2 -> 2 : h1 > 30\n2 -> 1 : h1 <= 30\n",
        )
        .unwrap();
        assert_eq!(dec(&encode_behaviour(&a), universal()), a);
    }
}
