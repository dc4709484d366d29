//! A robot's genome as one value: the two genes and the two automata they stand for.
//!
//! In the flexible GPM the translator automaton is state (it results from the fixpoint
//! iteration, not from the translator gene alone), and in M_old mode the behaviour automaton *is*
//! the genome; so a [`Genome`] always carries both automata beside both genes, and whatever copies
//! a genome (selection, an offer on the wire, a record) copies all four together. The automata are
//! shared (`Arc`): cloning a genome copies the genes and two pointers.
//!
//! [`Genome::canonical`] is the genome's one byte encoding for comparing and hashing: the genes
//! and, for each automaton, the gene that the universal translator `triples` decodes to it
//! ([`crate::universal::encode`]), which is a function of the automaton and tells any two
//! automata apart (`dec(encode(a), u) = a`), whichever translator the robots started from.

use crate::automaton::{Mapt, Marb};
use crate::config::Mode;
use crate::universal::{Universal, encode};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The longest gene a robot carries, in bytes. Mutation M appends no byte to a gene this long,
/// and a gene from outside (an offer, a state file, a tool's input) that is longer is refused.
/// Table 1's factors never come near it: the behaviour gene stops growing at 600 bytes
/// (f⁺(600) = 0) and the translator gene (f⁺ = f⁻) random-walks a few bytes a run from g₀'s
/// 291. It is there for configurations that make genes grow (f⁺ > f⁻ at every length): decoding
/// is linear in the gene: 20 × `evoswarm decode` of a random 65,536-byte gene take 75 ms here,
/// against 33 ms for 20 empty ones, so about 2 ms each with reading and printing.
pub const MAX_GENE_LEN: usize = 65_536;

/// The most transitions an automaton may hold: M_old's stand-in inserts no transition into an
/// automaton this large, and an automaton from outside that is larger is refused. A gene of
/// [`MAX_GENE_LEN`] bytes decodes to fewer (a transition takes at least 3 bytes).
pub const MAX_TRANSITIONS: usize = 65_536;

/// A genome from outside that breaks a bound, named.
#[derive(Clone, Debug, thiserror::Error, PartialEq, Eq)]
pub enum BoundError {
    #[error("the {gene} gene has {len} bytes (allowed: 0..={MAX_GENE_LEN})")]
    Gene { gene: &'static str, len: usize },
    #[error("the {automaton} automaton has {len} transitions (allowed: 0..={MAX_TRANSITIONS})")]
    Transitions { automaton: &'static str, len: usize },
}

/// Checks a gene against [`MAX_GENE_LEN`]; `gene` names it in the error.
pub fn check_gene(gene: &'static str, g: &[u8]) -> Result<(), BoundError> {
    if g.len() > MAX_GENE_LEN {
        return Err(BoundError::Gene { gene, len: g.len() });
    }
    Ok(())
}

/// Both genes and both automata of one robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Genome {
    /// The behaviour gene (bytes); empty in M_old mode, where the automaton is the genome.
    pub behaviour_gene: Vec<u8>,
    /// The translator gene (bytes); empty in M_old mode.
    pub translator_gene: Vec<u8>,
    /// The translator automaton (MAPT).
    pub translator: Arc<Mapt>,
    /// The behaviour automaton (MARB).
    pub behaviour: Arc<Marb>,
}

impl Genome {
    /// The paper's start (Sec. 5): empty behaviour gene and automaton, the universal translator
    /// `u` and, in the flexible and fixed GPM, its self-reproducing gene `g₀`.
    pub fn paper_start(mode: Mode, u: Universal) -> Genome {
        let translator_gene = match mode {
            Mode::Mold => Vec::new(),
            Mode::Flexible | Mode::Fixed => u.initial_gene().to_vec(),
        };
        Genome {
            behaviour_gene: Vec::new(),
            translator_gene,
            translator: Arc::new(u.translator().clone()),
            behaviour: Arc::new(Marb::new()),
        }
    }

    /// Checks the bounds a genome from outside must keep ([`MAX_GENE_LEN`],
    /// [`MAX_TRANSITIONS`]); genomes the model made keep them by construction.
    pub fn check_bounds(&self) -> Result<(), BoundError> {
        check_gene("behaviour", &self.behaviour_gene)?;
        check_gene("translator", &self.translator_gene)?;
        for (automaton, len) in [
            ("behaviour", self.behaviour.transition_count()),
            ("translator", self.translator.transition_count()),
        ] {
            if len > MAX_TRANSITIONS {
                return Err(BoundError::Transitions { automaton, len });
            }
        }
        Ok(())
    }

    /// The canonical encoding, in this order, each part preceded by its length as 8
    /// little-endian bytes: behaviour gene, translator gene, `encode(translator)`,
    /// `encode(behaviour)`. Equal genomes give equal bytes and unequal ones unequal bytes.
    pub fn canonical(&self) -> Vec<u8> {
        let parts = [
            self.behaviour_gene.clone(),
            self.translator_gene.clone(),
            encode(&*self.translator),
            encode(&*self.behaviour),
        ];
        let mut out = Vec::with_capacity(parts.iter().map(|p| p.len() + 8).sum());
        for p in parts {
            out.extend_from_slice(&(p.len() as u64).to_le_bytes());
            out.extend_from_slice(&p);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automaton::{BehaviourCmd, BehaviourOp};

    #[test]
    fn the_configurations_gene_limit_is_the_genomes() {
        assert_eq!(crate::config::RANDOM_GENE_LIMIT, MAX_GENE_LEN);
    }

    #[test]
    fn genomes_past_a_bound_are_refused_by_name() {
        let mut g = Genome::paper_start(Mode::Flexible, Universal::Triples);
        assert_eq!(g.check_bounds(), Ok(()));
        g.behaviour_gene = vec![7; MAX_GENE_LEN];
        assert_eq!(g.check_bounds(), Ok(()));
        g.behaviour_gene.push(7);
        assert_eq!(
            g.check_bounds().unwrap_err().to_string(),
            "the behaviour gene has 65537 bytes (allowed: 0..=65536)"
        );
        g.behaviour_gene.clear();
        let mut m = Marb::new();
        m.insert_state(1, BehaviourOp::new(BehaviourCmd::Move, 3, 0));
        for _ in 0..=MAX_TRANSITIONS {
            m.insert_transition(
                1,
                1,
                crate::condition::Condition::atom(crate::condition::Atom::True),
            );
        }
        g.behaviour = Arc::new(m);
        assert!(matches!(
            g.check_bounds(),
            Err(BoundError::Transitions {
                automaton: "behaviour",
                len: 65537
            })
        ));
    }

    #[test]
    fn canonical_tells_automata_apart_that_share_genes() {
        let a = Genome::paper_start(Mode::Mold, Universal::Triples);
        let mut b = a.clone();
        let mut m = Marb::new();
        m.insert_state(1, BehaviourOp::new(BehaviourCmd::Move, 3, 0));
        b.behaviour = Arc::new(m);
        assert_eq!(a.behaviour_gene, b.behaviour_gene);
        assert_ne!(a.canonical(), b.canonical());
        assert_eq!(a.canonical(), a.clone().canonical());
    }

    #[test]
    fn canonical_parts_are_delimited() {
        // Moving a byte from one gene to the other changes the encoding.
        let mut a = Genome::paper_start(Mode::Mold, Universal::Triples);
        a.behaviour_gene = vec![1, 2];
        let mut b = a.clone();
        b.behaviour_gene = vec![1];
        b.translator_gene = vec![2];
        assert_ne!(a.canonical(), b.canonical());
    }
}
