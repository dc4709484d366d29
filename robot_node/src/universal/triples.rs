//! `triples`: the universal translator that reads a gene as instruction triples (paper Sec. 3;
//! docs/MODEL.md, "Sec. 3 — The universal translators").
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
//! The encoder of [`super`] writes any automaton as a script that rebuilds it and each
//! instruction as a triple with the command byte [`command_byte`]; so `dec(encode(b), u) = b`
//! and `dec_trans(encode(t), u) = t` for every `b`, `t` (property-tested), and `g₀ = encode(u)`.

use crate::automaton::{Mapt, Operation, TranslatorCmd};
use crate::condition::{Atom, CmpOp, Condition, Operand};
use crate::script::ScriptCmd;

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

/// The triple reader's 17 states, state 1 initial: 1 (`NXT`, on `c`), the selectors `2 + A`
/// (`NXT`, on `X`, passing unconditionally to their emitters) and the emitters `10 + A`
/// (`A(100, 99)` on `X`: the current and the next symbol; no transition, so that `Y` falls back
/// to state 1). The classes of `c` (state 1's transitions) are each translator's own.
pub(super) fn triple_reader() -> Mapt {
    let mut u = Mapt::new();
    u.insert_state(SKIP, Operation::new(TranslatorCmd::NXT, 0, 0));
    for c in ScriptCmd::ALL {
        u.insert_state(selector(c), Operation::new(TranslatorCmd::NXT, 0, 0));
    }
    for c in ScriptCmd::ALL {
        u.insert_state(emitter(c), Operation::new(c.translator(), 100, 99));
    }
    for c in ScriptCmd::ALL {
        u.insert_transition(selector(c), emitter(c), Condition::always());
    }
    u
}

/// State 1's transition to the selector of `c`.
pub(super) fn select(u: &mut Mapt, c: ScriptCmd, cond: Condition) {
    u.insert_transition(SKIP, selector(c), cond);
}

/// Builds `u` (17 states; [`super::Universal::translator`] keeps the one copy).
pub(super) fn build() -> Mapt {
    let mut u = triple_reader();
    let h100 = Operand::Sensor(1);
    for (op, k, cmd) in CLASSES {
        let cond = Condition::atom(Atom::Cmp(h100, op, Operand::Const(k)));
        select(&mut u, cmd, cond);
    }
    select(&mut u, LAST_CLASS, Condition::always());
    u
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::script::Instr;
    use crate::translate::{dec, dec_trans, script};
    use crate::universal::{encode_behaviour, initial_translator_gene, universal};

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
