//! Recombination: a child genome from two parents (the paper's future work, Sec. 4 and 6).
//!
//! Genes are recombined with their own kind only: behaviour gene with behaviour gene, translator
//! gene with translator gene. The operator is an aligned two-point crossover: the child is the
//! first (better) parent's gene with the segment `lo..hi` taken from the second parent at the
//! same positions, `lo` and `hi` drawn uniformly in `0..=min(|a|, |b|)`. Genes of different
//! lengths recombine over their common length, and the child keeps the first parent's length,
//! so a gene's length stays the business of mutation (f⁺ and f⁻). (A one-point crossover with a
//! cut drawn independently in each parent was tried first: its lengths are unbiased on average
//! but spread, and under selection the translator genes grew to 10⁵ bytes within 200,000 cycles,
//! so that decoding stalled the run.) In the flexible GPM the child's translator is formed as after a
//! translator mutation: the fixpoint iteration of `dec_trans` on the child's translator gene,
//! starting from the first parent's translator (≤ `max_retranslations` decodings); an empty
//! result is undone (the child keeps the first parent's translator gene and translator). The
//! behaviour gene is then decoded with the child's translator. In the fixed GPM both parents
//! carry `g₀` and `u`, so only the behaviour genes change.

use crate::config::Mode;
use crate::genome::Genome;
use crate::mutation::retranslate_fixpoint;
use crate::translate::dec;
use rand::Rng;
use std::sync::Arc;

/// `a` with `a[lo..hi]` replaced by `b[lo..hi]`, `lo <= hi` drawn uniformly in
/// `0..=min(|a|, |b|)`.
pub fn crossover(a: &[u8], b: &[u8], rng: &mut impl Rng) -> Vec<u8> {
    let m = a.len().min(b.len());
    let (x, y) = (rng.random_range(0..=m), rng.random_range(0..=m));
    let (lo, hi) = (x.min(y), x.max(y));
    let mut child = a.to_vec();
    child[lo..hi].copy_from_slice(&b[lo..hi]);
    child
}

/// What a recombination did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Recombination {
    /// Decodings spent in the translator fixpoint iteration.
    pub decodings: u32,
    /// The child's translator would have been empty, so the first parent's was kept.
    pub translator_undone: bool,
}

/// The child of `first` (the better parent, whose translator the fixpoint starts from) and
/// `second`, in the GPM `mode` (flexible or fixed; M_old has no genes to recombine).
pub fn recombine(
    first: &Genome,
    second: &Genome,
    mode: Mode,
    max_retranslations: u32,
    rng: &mut impl Rng,
) -> (Genome, Recombination) {
    let behaviour_gene = crossover(&first.behaviour_gene, &second.behaviour_gene, rng);
    let mut r = Recombination::default();
    let (translator_gene, translator) = match mode {
        Mode::Flexible => {
            let g = crossover(&first.translator_gene, &second.translator_gene, rng);
            let (t, decodings, _) = retranslate_fixpoint(&g, &first.translator, max_retranslations);
            r.decodings = decodings;
            if t.is_empty() {
                r.translator_undone = true;
                (first.translator_gene.clone(), Arc::clone(&first.translator))
            } else {
                (g, Arc::new(t))
            }
        }
        Mode::Fixed | Mode::Mold => (first.translator_gene.clone(), Arc::clone(&first.translator)),
    };
    let behaviour = Arc::new(dec(&behaviour_gene, &translator));
    let child = Genome {
        behaviour_gene,
        translator_gene,
        translator,
        behaviour,
    };
    (child, r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::universal::{encode_behaviour, initial_translator_gene};
    use proptest::prelude::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    proptest! {
        #[test]
        fn a_child_is_the_first_parent_with_one_aligned_segment_of_the_second(
            a in proptest::collection::vec(any::<u8>(), 0..200),
            b in proptest::collection::vec(any::<u8>(), 0..200),
            seed in any::<u64>(),
        ) {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let c = crossover(&a, &b, &mut rng);
            prop_assert_eq!(c.len(), a.len());
            let m = a.len().min(b.len());
            let ok = (0..=m).any(|lo| (lo..=m).any(|hi| {
                c[..lo] == a[..lo] && c[lo..hi] == b[lo..hi] && c[hi..] == a[hi..]
            }));
            prop_assert!(ok, "{:?} from {:?} and {:?}", c, a, b);
        }
    }

    #[test]
    fn a_third_of_the_common_length_comes_from_the_second_parent() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let (a, b) = (vec![1u8; 300], vec![2u8; 100]);
        let n = 20_000;
        let share = (0..n)
            .map(|_| {
                crossover(&a, &b, &mut rng)
                    .iter()
                    .filter(|&&x| x == 2)
                    .count() as f64
            })
            .sum::<f64>()
            / n as f64
            / 100.0;
        // E|hi − lo| = m / 3 for two uniform cuts; the standard error is about 0.002.
        assert!((share - 1.0 / 3.0).abs() < 0.01, "{share}");
    }

    #[test]
    fn the_child_decodes_its_gene_with_its_translator() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let start = Genome::paper_start(Mode::Fixed, crate::Universal::Triples);
        let mut wall = crate::text::parse::<crate::automaton::Behaviour>(
            "state 1 Move(4)\nstate 2 TurnLeft(10)\n1 -> 2 : h1 >= 30\n2 -> 1 : h1 < 30\n",
        )
        .unwrap();
        let mut a = start.clone();
        a.behaviour_gene = encode_behaviour(&wall);
        a.behaviour = Arc::new(wall.clone());
        wall.insert_state(3, crate::BehaviourOp::STOP);
        let mut b = start.clone();
        b.behaviour_gene = encode_behaviour(&wall);
        for mode in [Mode::Fixed, Mode::Flexible] {
            for _ in 0..50 {
                let (c, r) = recombine(&a, &b, mode, 100, &mut rng);
                assert_eq!(*c.behaviour, dec(&c.behaviour_gene, &c.translator));
                if mode == Mode::Fixed || r.translator_undone {
                    assert_eq!(c.translator_gene, initial_translator_gene());
                }
                assert!(!c.translator.is_empty());
            }
        }
    }
}
