//! `blocks`: a universal translator whose small mutations change values, not structure (paper
//! Sec. 3; docs/MODEL.md, "Sec. 3 — The universal translators").
//!
//! Mutation M adds rounded `N(0, d²)` values and appends bytes drawn the same way, so an evolving
//! behaviour gene holds bytes near 0 (mod 256). `blocks` reads the first byte of a gene, the
//! *header*, and chooses a reading for the whole gene:
//!
//! - header in `0..=63` or `192..=255` (near 0): **positional**. After the header the gene is a
//!   sequence of seven-byte blocks; the position of a byte in its block alone decides what it
//!   means:
//!
//!   ```text
//!    header │ q      A       X       s        c        o        t      │ q' A' …
//!    RC     │ RV     cmd     par     TH       TH       TO       edg    │
//!    h103:= │ h101:= cmd(q,A) par(q,X) sensor  constant h_s◁c  edg(q,t) │
//!    128    │ q                       (h102=0) (h103)   o mod 8        │
//!   ```
//!
//!   Block `(q, A, X, s, c, o, t)` sets state `q`'s command to `A mod 5` and its parameter to `X`,
//!   and inserts the transition `q → t : h_s ◁ c` (`s` mapped onto `h1..h7`, `c` onto `1..255`,
//!   `◁ = CmpOp[o mod 8]`), creating `q` and `t` if new (the script's repairs). A mutation of one
//!   byte therefore changes one state name, command, parameter, sensor, constant, comparison or
//!   target; an appended or deleted byte completes or shortens the last block. A gene of `1 + 7k`
//!   bytes decodes to at most `k` transitions, the first state named being the initial one.
//!
//! - header in `64..=191`: **triples** as in [`super::triples`], `(c, X, Y)` emitting `A(X, Y)`,
//!   but with wide command classes: `A = ScriptCmd::ALL[(c − 64) / 16]`; a command byte outside
//!   `64..=191` switches to the positional reading for the rest of the gene (its byte becomes
//!   the header). The encoder writes every command byte at its class's centre, so any automaton
//!   of either space is a gene of this reading: `blocks` is universal, and its start gene
//!   `g₀ = encode(blocks)` is a fixpoint. A mutation step of `d_trans = 1` moves a command byte
//!   8 steps from a class edge.
//!
//! The translator (25 states), as a MAPT:
//!
//! ```text
//!  [1 NXT] ──(h100 < 64 OR h100 > 191)──▶ [20 RC(103,128)] ──▶ [21 RV(101,100)] ──▶ … ──▶ [27 edg(101,100)]
//!     │                                                              ▲                        │
//!     │ h100 < 80, < 96, …, true                                     └──────── true ──────────┘
//!     ▼
//!  [2+A NXT] ──true──▶ [10+A A(100,99)] ──(none: back to 1)
//! ```

use crate::automaton::{Mapt, Operation, TranslatorCmd};
use crate::condition::{Atom, CmpOp, Condition, Connective, Operand};
use crate::script::ScriptCmd;

/// The lowest header (and command byte) of the triples reading.
pub const TRIPLES_LO: u8 = 64;
/// The highest header (and command byte) of the triples reading.
pub const TRIPLES_HI: u8 = 191;
/// Width of a command class of the triples reading.
const CLASS_WIDTH: u8 = 16;

/// The byte the encoder writes for command `c`: the centre of its class.
pub fn command_byte(c: ScriptCmd) -> u8 {
    TRIPLES_LO + CLASS_WIDTH * c as u8 + CLASS_WIDTH / 2
}

/// The command that the triples reading gives a command byte, `None` for a byte that switches
/// to the positional reading (reference implementation; the translator decides by its
/// transitions).
pub fn command_class(c: u8) -> Option<ScriptCmd> {
    (TRIPLES_LO..=TRIPLES_HI)
        .contains(&c)
        .then(|| ScriptCmd::ALL[((c - TRIPLES_LO) / CLASS_WIDTH) as usize])
}

/// The triple reader's initial state (`super::triples::triple_reader`).
const START: u8 = 1;
const HEADER: u8 = 20;
/// The block's states, in the order of the block's bytes, with their operations: the positional
/// reading's registers are h101 = the block's state `q`, h102 = 0 (never written: an operand
/// read with it is a sensor), h103 = 128 (written by the header: an operand read with it is a
/// constant).
const BLOCK: [(u8, TranslatorCmd, u8, u8); 7] = [
    (21, TranslatorCmd::RV, 101, 100),
    (22, TranslatorCmd::Cmd, 101, 100),
    (23, TranslatorCmd::Par, 101, 100),
    (24, TranslatorCmd::TH, 100, 102),
    (25, TranslatorCmd::TH, 100, 103),
    (26, TranslatorCmd::TO, 100, 100),
    (27, TranslatorCmd::Edg, 101, 100),
];

/// The Fig. 5a avoider at full speed as a positional gene (header 0, then the blocks
/// `(1, Move, 4, h1, 30, >, 2)` and `(2, TurnLeft, 10, h1, 30, >, 2)`): the form in which
/// evolution meets it under `blocks`, rather than the universal encoding (`evoswarm gpm-stats`
/// measures both).
pub const AVOIDER: [u8; 15] = [0, 1, 0, 4, 1, 30, 1, 2, 2, 1, 10, 1, 30, 1, 2];

/// Builds `blocks` ([`super::Universal::translator`] keeps the one copy).
pub(super) fn build() -> Mapt {
    let mut u = super::triples::triple_reader();
    u.insert_state(HEADER, Operation::new(TranslatorCmd::RC, 103, 128));
    for (q, cmd, x, y) in BLOCK {
        u.insert_state(q, Operation::new(cmd, x, y));
    }
    let h100 = Operand::Sensor(1);
    let cmp = |op, k| Condition::atom(Atom::Cmp(h100, op, Operand::Const(k)));
    u.insert_transition(
        START,
        HEADER,
        cmp(CmpOp::Lt, TRIPLES_LO).join(Connective::Or, cmp(CmpOp::Gt, TRIPLES_HI)),
    );
    for (k, &c) in ScriptCmd::ALL.iter().enumerate() {
        let next_class = TRIPLES_LO as u16 + CLASS_WIDTH as u16 * (k as u16 + 1);
        let cond = if next_class <= TRIPLES_HI as u16 {
            cmp(CmpOp::Lt, next_class as u8)
        } else {
            Condition::always()
        };
        super::triples::select(&mut u, c, cond);
    }
    let mut previous = HEADER;
    for (q, ..) in BLOCK {
        u.insert_transition(previous, q, Condition::always());
        previous = q;
    }
    u.insert_transition(previous, BLOCK[0].0, Condition::always());
    u
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automaton::{Behaviour, BehaviourCmd, BehaviourOp};
    use crate::script::Instr;
    use crate::translate::{dec, dec_trans, script};
    use crate::universal::Universal;

    fn blocks() -> &'static Mapt {
        Universal::Blocks.translator()
    }

    #[test]
    fn command_bytes_fall_in_their_classes_and_the_rest_is_positional() {
        for c in ScriptCmd::ALL {
            assert_eq!(command_class(command_byte(c)), Some(c));
        }
        assert_eq!(command_class(64), Some(ScriptCmd::Nod));
        assert_eq!(command_class(191), Some(ScriptCmd::Edg));
        assert_eq!(command_class(63), None);
        assert_eq!(command_class(192), None);
        assert_eq!(blocks().len(), 25);
    }

    #[test]
    fn the_translator_reads_triples_by_its_classes() {
        for c in 0..=255u8 {
            let s = script(&[c, 17, 42], blocks());
            match command_class(c) {
                Some(cmd) => assert_eq!(s, vec![Instr::new(cmd, 17, 42)], "c = {c}"),
                // Positional: header, then q = 17 (stored), A = 42: cmd(17, 42).
                None => assert_eq!(s, vec![Instr::new(ScriptCmd::Cmd, 17, 42)], "c = {c}"),
            }
        }
    }

    #[test]
    fn a_positional_gene_decodes_block_by_block() {
        // Header 0; block (1, Move, 4, h1, 30, >, 2); block (2, TurnLeft, 10, h1, 30, >, 2):
        // Fig. 5a's avoider at full speed (state 2's additional parameter is a standard value).
        let g = AVOIDER;
        let s = script(&g, blocks());
        assert_eq!(
            s,
            vec![
                Instr::new(ScriptCmd::Cmd, 1, 0),
                Instr::new(ScriptCmd::Par, 1, 4),
                Instr::new(ScriptCmd::TH, 1, 0),
                Instr::new(ScriptCmd::TH, 30, 128),
                Instr::new(ScriptCmd::TO, 1, 1),
                Instr::new(ScriptCmd::Edg, 1, 2),
                Instr::new(ScriptCmd::Cmd, 2, 1),
                Instr::new(ScriptCmd::Par, 2, 10),
                Instr::new(ScriptCmd::TH, 1, 0),
                Instr::new(ScriptCmd::TH, 30, 128),
                Instr::new(ScriptCmd::TO, 1, 1),
                Instr::new(ScriptCmd::Edg, 2, 2),
            ]
        );
        let b = dec(&g, blocks());
        let text = crate::text::print(&b);
        assert!(text.contains("state 1 Move(4"), "{text}");
        assert!(text.contains("state 2 TurnLeft(10"), "{text}");
        assert!(text.contains("1 -> 2 : h1 > 30"), "{text}");
        assert!(text.contains("2 -> 2 : h1 > 30"), "{text}");
        // Every byte keeps its role under a ±1 change: the comparison byte of block 1 (index
        // 6) becomes ≤ or <; the same two states and transitions remain.
        for delta in [1u8, 255] {
            let mut m = g;
            m[6] = m[6].wrapping_add(delta);
            let b2 = dec(&m, blocks());
            assert_eq!(b2.len(), b.len());
            assert_eq!(b2.transition_count(), b.transition_count());
            assert_eq!(b2.op(1), b.op(1));
        }
    }

    #[test]
    fn a_growing_gene_builds_its_last_block_step_by_step() {
        let g = [255u8, 3, 255, 2, 0, 253, 2, 3];
        let sizes: Vec<(usize, usize)> = (0..=g.len())
            .map(|n| {
                let b = dec(&g[..n], blocks());
                (b.len(), b.transition_count())
            })
            .collect();
        // Header, q: nothing; A: state 3 exists; X, s, c, o: still one state; t: the edge.
        assert_eq!(
            sizes,
            vec![
                (0, 0),
                (0, 0),
                (0, 0),
                (1, 0),
                (1, 0),
                (1, 0),
                (1, 0),
                (1, 0),
                (1, 1)
            ]
        );
        let b = dec(&g, blocks());
        // A = 255 → 255 mod 5 = Move; X = 2; s = 0 → h7; c = 253; o = 2 → ≤; t = 3.
        assert_eq!(
            b.op(3),
            Some(BehaviourOp::new(BehaviourCmd::Move, 2, b.op(3).unwrap().y))
        );
        assert!(crate::text::print(&b).contains("3 -> 3 : h7 <= 253"));
    }

    #[test]
    fn g0_is_a_fixpoint_and_encodings_round_trip() {
        let u = Universal::Blocks;
        assert_eq!(&dec_trans(u.initial_gene(), blocks()), blocks());
        let wall = crate::text::parse::<Behaviour>(
            "state 1 Move(4)\nstate 2 TurnLeft(10)\nstate 3 TurnRight(10)\n\
             1 -> 2 : (h1 >= 30 OR h7 >= 120)\n1 -> 3 : (h7 < 60 AND h6 >= 1)\n2 -> 2 : h1 >= 30\n",
        )
        .unwrap();
        assert_eq!(dec(&u.encode(&wall), blocks()), wall);
        assert!(
            u.encode(&wall)
                .iter()
                .step_by(3)
                .all(|c| command_class(*c).is_some())
        );
    }
}
