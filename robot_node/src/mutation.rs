//! Evolutionary operators on genes and automata (paper Sec. 4, "Mutation").
//!
//! - [`mutate_gene`] is mutation M on one byte gene: with probability ε each byte gets
//!   `round(N(0,1) · d)` added (scope `byte`; with scope `gene`, with probability ε every byte
//!   gets its own such value); then with probability `ε · f⁺(|g|)` a byte of value
//!   `round(N(0,1) · d)` is appended, and with probability `ε · f⁻(|g|)` the rightmost byte is
//!   deleted (`|g|` is the length before this mutation; both factors from the same length).
//!   Values are put back into `0..=255` by wrapping modulo 256 (docs/MODEL.md D7; see
//!   `docs/MODEL.md` for why wrap and not clamp). No byte is appended to a gene of
//!   [`MAX_GENE_LEN`] bytes.
//! - [`mutate_translator`] is M on the translator gene followed by the fixpoint iteration
//!   `t := dec_trans(g', t)` until the translator no longer changes (at most
//!   `max_retranslations` decodings), undone when the result is the empty translator.
//! - [`mutate_automaton`] is the stand-in for M_old (the automaton-level mutation of the
//!   authors' earlier papers, not given in full here): one random structural edit of the
//!   behaviour automaton.
//!
//! Randomness always comes from the caller's generator.

use crate::automaton::{
    Automaton, BehaviourCmd, CommandSet, Mapt, Marb, Operation, Space, Transition,
};
use crate::condition::{Atom, CmpOp, Condition, Operand, Token};
use crate::config::{MoldParams, MutationParams, Scope};
use crate::genome::{MAX_GENE_LEN, MAX_TRANSITIONS};
use crate::translate::dec_trans;
use rand::Rng;
use rand_distr::{Distribution, Geometric, StandardNormal};

/// What one application of mutation M did to a gene.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GeneMutation {
    /// Bytes that received a Gaussian change (a change that rounds to 0 is counted too).
    pub changed: u32,
    pub appended: bool,
    pub deleted: bool,
}

/// `round(N(0,1) · d)` as a step on the byte circle.
fn gaussian_step(d: f64, rng: &mut impl Rng) -> i64 {
    let z: f64 = StandardNormal.sample(rng);
    (z * d).round() as i64
}

fn wrap_byte(v: i64) -> u8 {
    v.rem_euclid(256) as u8
}

/// Mutation M on `gene` (see the module docs).
pub fn mutate_gene(gene: &mut Vec<u8>, p: &MutationParams, rng: &mut impl Rng) -> GeneMutation {
    let mut out = GeneMutation::default();
    let len = gene.len();
    // Whether every byte gets its change: the gene reading's event of probability ε (drawn on an
    // empty gene too, so that the stream does not depend on the length), or the byte reading
    // with ε = 1.
    let every_byte = match p.scope {
        Scope::Gene => p.epsilon > 0.0 && rng.random_bool(p.epsilon.min(1.0)),
        Scope::Byte => p.epsilon >= 1.0,
    };
    if every_byte {
        for b in gene.iter_mut() {
            *b = wrap_byte(*b as i64 + gaussian_step(p.d, rng));
            out.changed += 1;
        }
    } else if p.scope == Scope::Byte && p.epsilon > 0.0 && len > 0 {
        // Skip to the next changed byte with a geometric draw instead of one Bernoulli draw per
        // byte: the same distribution, ~1/ε fewer draws.
        let skip = Geometric::new(p.epsilon).expect("0 < ε < 1");
        let mut i = skip.sample(rng);
        while i < len as u64 {
            let b = &mut gene[i as usize];
            *b = wrap_byte(*b as i64 + gaussian_step(p.d, rng));
            out.changed += 1;
            i += 1 + skip.sample(rng);
        }
    }
    let grow = (p.epsilon * p.grow.at(len)).min(1.0);
    let shrink = (p.epsilon * p.shrink.at(len)).min(1.0);
    // At the bound the draw is still made, so that the stream does not depend on the bound.
    if grow > 0.0 && rng.random_bool(grow) && len < MAX_GENE_LEN {
        gene.push(wrap_byte(gaussian_step(p.d, rng)));
        out.appended = true;
    }
    if shrink > 0.0 && rng.random_bool(shrink) && gene.pop().is_some() {
        out.deleted = true;
    }
    out
}

/// The outcome of a translator mutation.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TranslatorMutation {
    pub gene: GeneMutation,
    /// Number of decodings `dec_trans(g', t)` performed (1..=max).
    pub decodings: u32,
    /// Whether the iteration reached a fixpoint (the last decoding changed nothing).
    pub stable: bool,
    /// Whether the mutation was undone because it led to the empty translator.
    pub undone: bool,
    /// Whether the translator automaton changed (false when undone).
    pub changed: bool,
}

/// M on the translator gene, then `t := dec_trans(g', t)` until stable (at most `max` times);
/// undone when the result is empty (Sec. 4). `gene` and `translator` are updated in place.
pub fn mutate_translator(
    gene: &mut Vec<u8>,
    translator: &mut Mapt,
    p: &MutationParams,
    max: u32,
    rng: &mut impl Rng,
) -> TranslatorMutation {
    let mut g = gene.clone();
    let gm = mutate_gene(&mut g, p, rng);
    let (t, decodings, stable) = retranslate_fixpoint(&g, translator, max);
    if t.is_empty() {
        return TranslatorMutation {
            gene: gm,
            decodings,
            stable,
            undone: true,
            changed: false,
        };
    }
    let changed = t != *translator;
    *gene = g;
    *translator = t;
    TranslatorMutation {
        gene: gm,
        decodings,
        stable,
        undone: false,
        changed,
    }
}

/// Iterates `t := dec_trans(gene, t)` from `start` until a decoding changes nothing or `max`
/// decodings were made. Returns the translator, the number of decodings, and whether it is a
/// fixpoint.
pub fn retranslate_fixpoint(gene: &[u8], start: &Mapt, max: u32) -> (Mapt, u32, bool) {
    let mut current = dec_trans(gene, start);
    let mut n = 1;
    if current == *start {
        return (current, n, true);
    }
    while n < max {
        let next = dec_trans(gene, &current);
        n += 1;
        if next == current {
            return (current, n, true);
        }
        current = next;
    }
    (current, n, false)
}

/// Which structural edit the M_old stand-in made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AutomatonEdit {
    InsertState,
    DeleteState,
    InsertTransition,
    DeleteTransition,
    ChangeCondition,
    ChangeOperation,
}

fn random_op<S: Space>(rng: &mut impl Rng) -> Operation<S::Cmd> {
    let all = S::Cmd::ALL;
    Operation::new(
        all[rng.random_range(0..all.len())],
        rng.random(),
        rng.random(),
    )
}

fn random_atom<S: Space>(rng: &mut impl Rng) -> Atom {
    Atom::Cmp(
        Operand::Sensor(rng.random_range(0..S::SENSOR_COUNT)),
        CmpOp::ALL[rng.random_range(0..8)],
        Operand::Const(rng.random_range(1..=255)),
    )
}

/// Adds `round(N(0, d²))` to `v` on the circle of `n` values starting at `lo`.
fn perturb(v: u8, lo: u8, n: u16, d: f64, rng: &mut impl Rng) -> u8 {
    let s = gaussian_step(d, rng);
    (lo as i64 + (v as i64 - lo as i64 + s).rem_euclid(n as i64)) as u8
}

/// The M_old stand-in: one structural edit of `a`, chosen by the weights of `p` among the edits
/// that are possible on `a` (an empty automaton can only gain a state). Returns the edit made,
/// `None` when no edit was possible.
///
/// - insert state: a random unused name with a random operation;
/// - delete state: a random state and every transition into it;
/// - insert transition: between two random states, with a random atom `h_i ◁ c`;
/// - delete transition: a random one;
/// - change condition: in a random transition, one random atom: its constant by
///   `round(N(0, d²))`, its comparison, or its sensor, or flip `true`/`false`;
/// - change operation: of a random state, its command or its parameter by `round(N(0, d²))`.
pub fn mutate_automaton(a: &mut Marb, p: &MoldParams, rng: &mut impl Rng) -> Option<AutomatonEdit> {
    use AutomatonEdit::*;
    let n = a.len();
    let m = a.transition_count();
    let candidates = [
        (InsertState, p.insert_state, n < 255),
        (DeleteState, p.delete_state, n > 0),
        (
            InsertTransition,
            p.insert_transition,
            n > 0 && m < MAX_TRANSITIONS,
        ),
        (DeleteTransition, p.delete_transition, m > 0),
        (ChangeCondition, p.change_condition, m > 0),
        (ChangeOperation, p.change_operation, n > 0),
    ];
    let total: f64 = candidates.iter().filter(|c| c.2).map(|c| c.1).sum();
    if total <= 0.0 {
        return None;
    }
    let mut x = rng.random::<f64>() * total;
    let mut edit = None;
    for (e, w, ok) in candidates {
        if ok && w > 0.0 {
            edit = Some(e);
            if x < w {
                break;
            }
            x -= w;
        }
    }
    let edit = edit?;
    let names: Vec<u8> = a.states().iter().map(|s| s.name).collect();
    let pick = |rng: &mut dyn rand::RngCore| names[rng.random_range(0..names.len())];
    match edit {
        InsertState => {
            let free: Vec<u8> = (1..=255u8).filter(|&q| !a.contains(q)).collect();
            let q = free[rng.random_range(0..free.len())];
            a.insert_state(q, random_op::<crate::automaton::Behaviour>(rng));
        }
        DeleteState => {
            a.remove_state(pick(rng));
        }
        InsertTransition => {
            let (from, to) = (pick(rng), pick(rng));
            a.insert_transition(
                from,
                to,
                Condition::atom(random_atom::<crate::automaton::Behaviour>(rng)),
            );
        }
        DeleteTransition | ChangeCondition => {
            let k = rng.random_range(0..m);
            let (from, idx) = nth_transition(a, k);
            if edit == DeleteTransition {
                a.remove_transition(from, idx);
            } else {
                let t = &mut a.transitions_mut(from).expect("exists")[idx];
                change_condition(t, p.d, rng);
            }
        }
        ChangeOperation => {
            let q = pick(rng);
            let op = a.op_mut(q).expect("exists");
            if rng.random_bool(0.5) {
                op.cmd = BehaviourCmd::ALL[rng.random_range(0..BehaviourCmd::ALL.len())];
            } else {
                op.x = perturb(op.x, 0, 256, p.d, rng);
            }
        }
    }
    Some(edit)
}

fn nth_transition<S: Space>(a: &Automaton<S>, k: usize) -> (u8, usize) {
    let mut k = k;
    for s in a.states() {
        if k < s.out.len() {
            return (s.name, k);
        }
        k -= s.out.len();
    }
    unreachable!("k < transition_count")
}

fn change_condition(t: &mut Transition, d: f64, rng: &mut impl Rng) {
    let mut tokens: Vec<Token> = t.cond.tokens().to_vec();
    let atoms: Vec<usize> = (0..tokens.len())
        .filter(|&i| matches!(tokens[i], Token::Atom(_)))
        .collect();
    let i = atoms[rng.random_range(0..atoms.len())];
    let Token::Atom(atom) = tokens[i] else {
        unreachable!()
    };
    tokens[i] = Token::Atom(match atom {
        Atom::True => Atom::False,
        Atom::False => Atom::True,
        Atom::Cmp(x, op, y) => match rng.random_range(0..3) {
            0 => {
                let bump = |z: Operand, rng: &mut _| match z {
                    Operand::Const(c) => Operand::Const(perturb(c, 1, 255, d, rng)),
                    s => s,
                };
                let (x, y) = if matches!(y, Operand::Const(_)) {
                    (x, bump(y, rng))
                } else {
                    (bump(x, rng), y)
                };
                Atom::Cmp(x, op, y)
            }
            1 => Atom::Cmp(x, CmpOp::ALL[rng.random_range(0..8)], y),
            _ => {
                let s =
                    Operand::Sensor(rng.random_range(0..crate::automaton::Behaviour::SENSOR_COUNT));
                if matches!(x, Operand::Sensor(_)) {
                    Atom::Cmp(s, op, y)
                } else {
                    Atom::Cmp(x, op, s)
                }
            }
        },
    });
    t.cond = Condition::try_from(tokens).expect("same shape");
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automaton::BehaviourOp;
    use crate::config::LengthFactor;
    use crate::universal::{initial_translator_gene, universal};
    use proptest::prelude::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn rates_match_epsilon_and_length_factors() {
        // 300-byte gene, ε = 5‰: change rate per byte ε, append ε·f⁺(300) = ε·10,
        // delete ε·f⁻(300) = ε·11. 40,000 mutations on a fixed seed, the byte reading.
        let p = MutationParams::BEHAVIOUR.with_scope(Scope::Byte);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let n = 40_000u32;
        let (mut changed, mut app, mut del) = (0u64, 0u32, 0u32);
        for _ in 0..n {
            let mut g = vec![100u8; 300];
            let m = mutate_gene(&mut g, &p, &mut rng);
            changed += m.changed as u64;
            app += m.appended as u32;
            del += m.deleted as u32;
        }
        let within = |obs: f64, expect: f64, trials: f64| {
            let sd = (expect * (1.0 - expect) / trials).sqrt();
            (obs - expect).abs() < 5.0 * sd
        };
        assert!(
            within(changed as f64 / (n as f64 * 300.0), 0.005, n as f64 * 300.0),
            "change rate {}",
            changed as f64 / (n as f64 * 300.0)
        );
        assert!(
            within(app as f64 / n as f64, 0.05, n as f64),
            "append rate {}",
            app as f64 / n as f64
        );
        assert!(
            within(del as f64 / n as f64, 0.055, n as f64),
            "delete rate {}",
            del as f64 / n as f64
        );
    }

    #[test]
    fn the_gene_reading_changes_every_byte_or_none() {
        // Issue 27: scope = gene, "a value R … is added to every byte of the gene" in an event
        // of probability ε; appending and deleting as in the byte reading.
        let p = MutationParams {
            epsilon: 0.3,
            grow: LengthFactor {
                base: 0.0,
                per_byte: 0.0,
            },
            shrink: LengthFactor {
                base: 0.0,
                per_byte: 0.0,
            },
            scope: Scope::Gene,
            ..MutationParams::BEHAVIOUR
        };
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut events = 0;
        for _ in 0..4000 {
            let mut g = vec![100u8; 50];
            let m = mutate_gene(&mut g, &p, &mut rng);
            assert!(m.changed == 0 || m.changed == 50, "{m:?}");
            events += (m.changed == 50) as u32;
            if m.changed == 0 {
                assert_eq!(g, vec![100u8; 50]);
            }
        }
        let rate = events as f64 / 4000.0;
        assert!((rate - 0.3).abs() < 0.03, "event rate {rate}");
        // The byte reading changes about ε · |g| bytes per event instead.
        let byte = p.with_scope(Scope::Byte);
        let mut changed = 0;
        for _ in 0..400 {
            changed += mutate_gene(&mut vec![100u8; 50], &byte, &mut rng).changed;
        }
        assert!((changed as f64 / 400.0 - 15.0).abs() < 1.5, "{changed}");
    }

    #[test]
    fn genes_stop_growing_at_the_bound_and_transitions_too() {
        // Issue 12: a configuration whose f⁺ never falls grew genes without end.
        let p = MutationParams {
            epsilon: 1.0,
            d: 2.0,
            grow: LengthFactor {
                base: 1.0,
                per_byte: 0.0,
            },
            shrink: LengthFactor {
                base: 0.0,
                per_byte: 0.0,
            },
            scope: Scope::Byte,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut g = vec![1u8; MAX_GENE_LEN - 2];
        let grew: Vec<bool> = (0..4)
            .map(|_| mutate_gene(&mut g, &p, &mut rng).appended)
            .collect();
        assert_eq!(
            (g.len(), grew),
            (MAX_GENE_LEN, vec![true, true, false, false])
        );
        let only_insert = MoldParams {
            insert_state: 0.0,
            delete_state: 0.0,
            insert_transition: 1.0,
            delete_transition: 0.0,
            change_condition: 0.0,
            change_operation: 0.0,
            d: 1.0,
        };
        let mut a = Marb::new();
        a.insert_state(1, BehaviourOp::new(BehaviourCmd::Stop, 0, 0));
        for _ in 0..MAX_TRANSITIONS {
            a.insert_transition(1, 1, Condition::atom(Atom::True));
        }
        assert_eq!(mutate_automaton(&mut a, &only_insert, &mut rng), None);
        assert_eq!(a.transition_count(), MAX_TRANSITIONS);
    }

    #[test]
    fn gaussian_steps_have_standard_deviation_d() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let n = 100_000;
        let steps: Vec<i64> = (0..n).map(|_| gaussian_step(2.0, &mut rng)).collect();
        let mean = steps.iter().sum::<i64>() as f64 / n as f64;
        let var = steps
            .iter()
            .map(|&s| (s as f64 - mean).powi(2))
            .sum::<f64>()
            / n as f64;
        // Rounding adds 1/12 to the variance: 4 + 1/12.
        assert!(mean.abs() < 0.03, "mean {mean}");
        assert!((var - (4.0 + 1.0 / 12.0)).abs() < 0.1, "var {var}");
    }

    #[test]
    fn bytes_wrap_around_the_circle() {
        let p = MutationParams {
            epsilon: 1.0,
            d: 50.0,
            ..MutationParams::BEHAVIOUR
        };
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut saw_wrap = false;
        for _ in 0..200 {
            let mut g = vec![250u8, 5];
            mutate_gene(&mut g, &p, &mut rng);
            saw_wrap |= g[0] < 100 || g[1] > 150;
        }
        assert!(saw_wrap);
    }

    #[test]
    fn translator_mutation_of_g0_mostly_keeps_a_fixpoint() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let p = MutationParams {
            epsilon: 0.01,
            scope: Scope::Byte,
            ..MutationParams::TRANSLATOR
        };
        let (mut stable, mut changed) = (0, 0);
        for _ in 0..200 {
            let mut g = initial_translator_gene().to_vec();
            let mut t = universal().clone();
            let r = mutate_translator(&mut g, &mut t, &p, 100, &mut rng);
            assert!(r.decodings >= 1 && r.decodings <= 100);
            assert!(!t.is_empty(), "an empty translator is never kept");
            if r.undone {
                assert_eq!(&t, universal());
                assert_eq!(g, initial_translator_gene());
            }
            stable += r.stable as u32;
            changed += r.changed as u32;
        }
        assert!(changed > 0, "some mutations change the translator");
        assert!(stable > 150, "most reach a fixpoint: {stable}");
    }

    #[test]
    fn undone_when_translation_is_empty() {
        // A translator gene that u decodes to nothing (the empty script) gives the empty
        // translator: delete everything with a deleting mutation of a tiny gene.
        let mut g = vec![];
        let mut t = universal().clone();
        let p = MutationParams {
            epsilon: 0.0,
            ..MutationParams::TRANSLATOR
        };
        let r = mutate_translator(&mut g, &mut t, &p, 100, &mut ChaCha8Rng::seed_from_u64(0));
        assert!(r.undone);
        assert_eq!(&t, universal());
    }

    /// Regression: with `nod` as the first standard translator command, a translator whose
    /// states all came from `nod` (initial operation `nod(h99)`, no transitions) decoded every
    /// gene, its own included, into another such translator: a self-reproducing degenerate
    /// fixpoint that never emits `edg`, so behaviours lost all transitions (run seed 1, 300,000
    /// cycles, flexible GPM: mean transitions 0 from cycle 60,000 on). With `NXT` as the standard
    /// translator command such translators emit nothing, the fixpoint ends in the empty
    /// translator, and the mutation is undone.
    #[test]
    fn nod_only_translators_are_not_a_fixpoint() {
        use crate::script::{Instr, Interpreter, ScriptCmd};
        let nods: Vec<Instr> = [7u8, 3, 200]
            .iter()
            .map(|&x| Instr::new(ScriptCmd::Nod, x, 0))
            .collect();
        let t: Mapt = Interpreter::run(&nods);
        assert_eq!(t.op(7).unwrap().cmd, crate::automaton::TranslatorCmd::NXT);
        assert!(crate::translate::script(initial_translator_gene(), &t).is_empty());
        let (fix, _, _) = retranslate_fixpoint(&[9, 1, 2, 9, 5, 6], &t, 100);
        assert!(fix.is_empty());
    }

    proptest! {
        #[test]
        fn mutation_keeps_bytes_in_range_and_changes_length_by_at_most_one(
            gene in proptest::collection::vec(any::<u8>(), 0..400), seed: u64, eps in 0.0f64..=1.0, d in 0.0f64..100.0
        ) {
            let mut g = gene.clone();
            let p = MutationParams { epsilon: eps, d, ..MutationParams::BEHAVIOUR };
            let m = mutate_gene(&mut g, &p, &mut ChaCha8Rng::seed_from_u64(seed));
            let dl = g.len() as i64 - gene.len() as i64;
            prop_assert!((-1..=1).contains(&dl));
            prop_assert_eq!(dl, m.appended as i64 - m.deleted as i64);
            prop_assert!(m.changed as usize <= gene.len());
        }

        #[test]
        fn fixpoint_stops_within_the_bound(gene in proptest::collection::vec(any::<u8>(), 0..600), max in 1u32..=100) {
            let (_, n, _) = retranslate_fixpoint(&gene, universal(), max);
            prop_assert!(n >= 1 && n <= max);
        }

        #[test]
        fn mold_edits_keep_automata_valid(seed: u64, steps in 1usize..300) {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut a = Marb::new();
            for _ in 0..steps {
                mutate_automaton(&mut a, &MoldParams::default(), &mut rng);
            }
            // Valid: survives a round trip through the validating constructor and the text form.
            let back = Marb::from_states(a.states().to_vec()).unwrap();
            prop_assert_eq!(&back, &a);
            prop_assert_eq!(crate::text::parse::<crate::automaton::Behaviour>(&crate::text::print(&a)).unwrap(), a);
        }
    }
}
