//! The universal translators and the encoders that prove them universal (paper Sec. 3).
//!
//! The paper requires a universal translator `u` (every automaton of MARB and of MAPT is
//! `dec(g, u)` for some gene `g`) as every robot's start, but gives none; docs/MODEL.md
//! ("Sec. 3 — The universal translators") says why there are two and how the default was chosen.
//! [`Universal`] names them (`brain.universal`):
//!
//! - [`triples`]: `u` reads the gene as instruction triples `(c, X, Y)`, the command chosen by a
//!   narrow class of `c` around 0. A small mutation of a command byte changes the instruction.
//! - [`blocks`]: a gene whose first byte is near 0 is read *positionally*, in blocks of seven
//!   bytes, each defining a state's operation and one transition `h_s ◁ c` out of it; a small
//!   mutation changes a value (a state name, command, parameter, sensor, constant, comparison or
//!   target), never which instruction a byte feeds. Genes whose first byte lies in 64..=191 are
//!   read as triples with wide classes, which makes it universal.
//!
//! Both share the one encoder of this module: [`script_for`] writes any automaton as a script
//! that rebuilds it exactly, and each translator writes that script as triples of its own
//! command bytes ([`Universal::encode`]), so `decode(encode(a), u) = a` for every `a` of either
//! space (property-tested in `tests/properties.rs`). Each translator's start gene
//! [`Universal::initial_gene`] is its own encoding, `g₀ = encode(u)`, so that `dec_trans(g₀, u) =
//! u`: the flexible GPM starts from a fixpoint.
//!
//! The free functions [`universal`], [`encode`], [`initial_translator_gene`] are the `triples`
//! ones; [`encode`] is also the canonical encoding of automata in [`crate::genome`].
//!
//! May import: `automaton`, `condition`, `script` (its tests also text and translate).

pub mod blocks;
pub mod triples;

use crate::automaton::{Automaton, CommandSet, Mapt, Marb, Space};
use crate::condition::{Atom, Connective, Operand, Token};
use crate::script::{Instr, ScriptCmd};
use serde::{Deserialize, Serialize};
use std::sync::OnceLock;

pub use triples::{command_byte, command_class};

/// Which universal translator robots start from (`brain.universal`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Universal {
    /// Instruction triples with narrow command classes around 0 ([`triples`]).
    #[default]
    Triples,
    /// Positional blocks for genes that start near 0, wide-class triples otherwise ([`blocks`]).
    Blocks,
}

impl Universal {
    pub const ALL: [Universal; 2] = [Universal::Triples, Universal::Blocks];

    /// The configuration name.
    pub fn name(self) -> &'static str {
        match self {
            Universal::Triples => "triples",
            Universal::Blocks => "blocks",
        }
    }

    /// The translator automaton.
    pub fn translator(self) -> &'static Mapt {
        static T: OnceLock<Mapt> = OnceLock::new();
        static B: OnceLock<Mapt> = OnceLock::new();
        match self {
            Universal::Triples => T.get_or_init(triples::build),
            Universal::Blocks => B.get_or_init(blocks::build),
        }
    }

    /// `g₀`: the translator gene that this translator decodes to itself.
    pub fn initial_gene(self) -> &'static [u8] {
        static T: OnceLock<Vec<u8>> = OnceLock::new();
        static B: OnceLock<Vec<u8>> = OnceLock::new();
        let cell = match self {
            Universal::Triples => &T,
            Universal::Blocks => &B,
        };
        cell.get_or_init(|| self.encode(self.translator()))
    }

    /// The byte this translator's triples read as script command `c`.
    pub fn command_byte(self, c: ScriptCmd) -> u8 {
        match self {
            Universal::Triples => triples::command_byte(c),
            Universal::Blocks => blocks::command_byte(c),
        }
    }

    /// A gene `g` with `decode::<S>(g, self.translator()) = a`.
    pub fn encode<S: Space>(self, a: &Automaton<S>) -> Vec<u8> {
        script_for(a)
            .into_iter()
            .flat_map(|i| [self.command_byte(i.cmd), i.x, i.y])
            .collect()
    }
}

impl std::fmt::Display for Universal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Universal {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Universal::ALL
            .into_iter()
            .find(|u| u.name() == s)
            .ok_or_else(|| {
                format!("unknown universal translator `{s}` (expected triples or blocks)")
            })
    }
}

/// The universal translator `triples`.
pub fn universal() -> &'static Mapt {
    Universal::Triples.translator()
}

/// `g₀` of `triples`: the translator gene that it decodes to itself.
pub fn initial_translator_gene() -> &'static [u8] {
    Universal::Triples.initial_gene()
}

/// A script that rebuilds `a` exactly when interpreted from scratch: per state in insertion
/// order `cmd`, `par`, `add`; then per transition (per state, in order) its postfix condition as
/// `TH`/`TC`/`TO` and an `edg`.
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

/// A gene `g` with `decode::<S>(g, u) = a` for `u = triples`; also the canonical encoding of an
/// automaton ([`crate::genome::Genome::canonical`]).
pub fn encode<S: Space>(a: &Automaton<S>) -> Vec<u8> {
    Universal::Triples.encode(a)
}

/// A behavioural gene `g` with `dec(g, u) = b` (`u = triples`).
pub fn encode_behaviour(b: &Marb) -> Vec<u8> {
    encode(b)
}

/// A translator gene `g` with `dec_trans(g, u) = t` (`u = triples`).
pub fn encode_translator(t: &Mapt) -> Vec<u8> {
    encode(t)
}
