//! Recombination: a child genome from two parents (the paper's future work, Sec. 4 and 6).
//!
//! Genes are recombined with their own kind only: behaviour gene with behaviour gene, translator
//! gene with translator gene. The operator is a one-point crossover with a cut point drawn
//! independently in each parent (uniform over `0..=len`), so parents of different lengths
//! recombine without padding and the child's length varies around their mean (its expected
//! length is `(|a| + |b|) / 2`). In the flexible GPM the child's translator is formed as after a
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

/// `a[..i] ++ b[j..]` with `i` uniform in `0..=|a|` and `j` uniform in `0..=|b|`.
pub fn crossover(a: &[u8], b: &[u8], rng: &mut impl Rng) -> Vec<u8> {
    let i = rng.random_range(0..=a.len());
    let j = rng.random_range(0..=b.len());
    let mut child = Vec::with_capacity(i + b.len() - j);
    child.extend_from_slice(&a[..i]);
    child.extend_from_slice(&b[j..]);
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
        fn a_child_is_a_prefix_of_one_parent_and_a_suffix_of_the_other(
            a in proptest::collection::vec(any::<u8>(), 0..200),
            b in proptest::collection::vec(any::<u8>(), 0..200),
            seed in any::<u64>(),
        ) {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let c = crossover(&a, &b, &mut rng);
            let ok = (0..=a.len()).any(|i| {
                c.len() >= i && c[..i] == a[..i] && b.ends_with(&c[i..])
                    && c.len() - i <= b.len()
            });
            prop_assert!(ok, "{c:?} from {a:?} and {b:?}");
        }
    }

    #[test]
    fn child_lengths_average_the_parents() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let (a, b) = (vec![1u8; 100], vec![2u8; 300]);
        let n = 20_000;
        let mean = (0..n)
            .map(|_| crossover(&a, &b, &mut rng).len() as f64)
            .sum::<f64>()
            / n as f64;
        // E|child| = |a|/2 + |b|/2 = 200; the standard error of the mean is about 0.9.
        assert!((mean - 200.0).abs() < 4.0, "{mean}");
        // Both ends are reachable: the whole of a + b, and nothing.
        let lens: Vec<usize> = (0..n).map(|_| crossover(&a, &b, &mut rng).len()).collect();
        assert!(lens.iter().any(|&l| l > 390) && lens.iter().any(|&l| l < 10));
    }

    #[test]
    fn the_child_decodes_its_gene_with_its_translator() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let start = Genome::paper_start(Mode::Fixed);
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
