//! The genotype-phenotype mapping: a translator (MAPT) traverses a gene (paper Sec. 2–3).
//!
//! [`translate`] walks the gene from left to right, one symbol per step. At position `i` the
//! virtual sensors are (Fig. 4)
//!
//! ```text
//!   h99  = g[i+1]  (next symbol, 0 at the rightmost position)
//!   h100 = g[i]    (current symbol, under the reading head)
//!   h101, h102, h103  registers, 0 at the start of every translation
//! ```
//!
//! and the translator, in the automaton order of [`crate::automaton`], first takes its transition
//! on these values and then executes the operation `A(X, Y)` of the state entered:
//! - a script command inserts `A(v[X], v[Y])` into the script, `X` and `Y` read as references to
//!   the virtual sensors (mapped into `99..=103` by modulo; docs/MODEL.md D3);
//! - `RC(X, Y)` stores the constant `Y` in register `X`, `RV(X, Y)` the value of sensor `Y`
//!   (`X` mapped into `101..=103`, `Y` into `99..=103`);
//! - `NXT` does nothing.
//!
//! So a translation performs exactly `|g|` state changes and emits at most `|g|` instructions;
//! the script is interpreted on the fly ([`crate::script::Interpreter`]), which makes the cost
//! linear in `|g|` for a given translator. [`dec`] and [`dec_trans`] are pure functions.

use crate::automaton::{Automaton, Behaviour, Mapt, Marb, Space, Translation, TranslatorCmd};
use crate::script::{FinishRule, Instr, Interpreter, ScriptCmd, wrap};

/// Index into the virtual sensor tuple of a sensor reference byte (`99..=103` after modulo).
#[inline]
fn sensor_ref(x: u8) -> usize {
    (wrap(x, 99, 5) - 99) as usize
}

/// Index into the register array of a register reference byte (`101..=103` after modulo).
#[inline]
fn register_ref(x: u8) -> usize {
    (wrap(x, 101, 3) - 101) as usize
}

/// Traverses `gene` with translator `t`, handing every emitted script instruction to `emit`.
pub fn translate(gene: &[u8], t: &Mapt, mut emit: impl FnMut(Instr)) {
    let mut registers = [0u8; 3];
    let mut q: Option<u8> = None;
    for i in 0..gene.len() {
        let v = [
            gene.get(i + 1).copied().unwrap_or(0),
            gene[i],
            registers[0],
            registers[1],
            registers[2],
        ];
        q = t.next(q, &v);
        let Some(op) = q.and_then(|q| t.op(q)) else {
            return; // the empty translator emits nothing
        };
        match op.cmd {
            TranslatorCmd::RC => registers[register_ref(op.x)] = op.y,
            TranslatorCmd::RV => registers[register_ref(op.x)] = v[sensor_ref(op.y)],
            TranslatorCmd::NXT => {}
            c => {
                let cmd = ScriptCmd::of_translator(c).expect("script command");
                emit(Instr::new(cmd, v[sensor_ref(op.x)], v[sensor_ref(op.y)]));
            }
        }
    }
}

/// The script that translator `t` produces from `gene`.
pub fn script(gene: &[u8], t: &Mapt) -> Vec<Instr> {
    let mut out = Vec::new();
    translate(gene, t, |i| out.push(i));
    out
}

/// Decodes `gene` into an automaton of space `S` with translator `t`.
pub fn decode<S: Space>(gene: &[u8], t: &Mapt) -> Automaton<S> {
    decode_with(gene, t, FinishRule::Standard)
}

/// [`decode`] with another rule for finishing conditions (for measuring what the rule changes;
/// the model decodes with [`FinishRule::Standard`]).
pub fn decode_with<S: Space>(gene: &[u8], t: &Mapt, rule: FinishRule) -> Automaton<S> {
    let mut interp = Interpreter::<S>::with_rule(rule);
    translate(gene, t, |i| interp.exec(i));
    interp.finish()
}

/// `dec(g, t)`: a behaviour from a behavioural gene.
pub fn dec(gene: &[u8], t: &Mapt) -> Marb {
    decode::<Behaviour>(gene, t)
}

/// `dec_trans(g, t)`: a translator from a translator gene.
pub fn dec_trans(gene: &[u8], t: &Mapt) -> Mapt {
    decode::<Translation>(gene, t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automaton::Operation;
    use crate::condition::{Atom, CmpOp, Condition, Operand};

    /// Fig. 5 (b): state 1 edg(99, 100) while h99 ≠ h100, state 2 cmd(100, 99) while h99 = h100.
    fn fig5b() -> Mapt {
        let mut t = Mapt::new();
        t.insert_state(1, Operation::new(TranslatorCmd::Edg, 99, 100));
        t.insert_state(2, Operation::new(TranslatorCmd::Cmd, 100, 99));
        let ne = Condition::atom(Atom::Cmp(Operand::Sensor(0), CmpOp::Ne, Operand::Sensor(1)));
        let eq = Condition::atom(Atom::Cmp(Operand::Sensor(0), CmpOp::Eq, Operand::Sensor(1)));
        t.insert_transition(1, 1, ne.clone());
        t.insert_transition(1, 2, eq.clone());
        t.insert_transition(2, 2, eq);
        t.insert_transition(2, 1, ne);
        t
    }

    #[test]
    fn fig5b_emits_the_hand_derived_script() {
        // Gene 3 5 5 2: position 0 (cur 3, next 5, ≠) edg(5,3); position 1 (cur 5, next 5, =)
        // cmd(5,5); position 2 (cur 5, next 2, ≠) edg(2,5); position 3 (cur 2, next 0) edg(0,2).
        let s = script(&[3, 5, 5, 2], &fig5b());
        let e = |x, y| Instr::new(ScriptCmd::Edg, x, y);
        assert_eq!(
            s,
            vec![e(5, 3), Instr::new(ScriptCmd::Cmd, 5, 5), e(2, 5), e(0, 2)]
        );
        let b = dec(&[3, 5, 5, 2], &fig5b());
        // edg(5,3) inserts 5 first (initial), then 3; cmd(5,5) → 5 mod 5 = Move; edg(0,2): 0 ≡ 255.
        assert_eq!(b.initial(), Some(5));
        assert_eq!(
            b.states().iter().map(|s| s.name).collect::<Vec<_>>(),
            vec![5, 3, 2, 255]
        );
        assert_eq!(b.transition_count(), 3);
    }

    #[test]
    fn registers_feed_later_instructions() {
        // 1 NXT → 2 RV(101, 100) (register 101 := current symbol) → 3 nod(101, 100), which
        // emits nod(register, current symbol) on the next symbol; then back to 1 by default.
        let mut t = Mapt::new();
        t.insert_state(1, Operation::new(TranslatorCmd::NXT, 0, 0));
        t.insert_state(2, Operation::new(TranslatorCmd::RV, 101, 100));
        t.insert_state(3, Operation::new(TranslatorCmd::Nod, 101, 100));
        t.insert_transition(1, 2, Condition::always());
        t.insert_transition(2, 3, Condition::always());
        assert_eq!(
            script(&[42, 7, 9, 5, 6], &t),
            vec![
                Instr::new(ScriptCmd::Nod, 42, 7),
                Instr::new(ScriptCmd::Nod, 5, 6)
            ]
        );
    }

    #[test]
    fn empty_translator_and_empty_gene_give_empty_automata() {
        assert!(dec(&[1, 2, 3], &Mapt::new()).is_empty());
        assert!(dec(&[], &fig5b()).is_empty());
    }
}
