//! Property tests of the "for all genes / automata" contracts of the brain.

use proptest::prelude::*;
use robot_node::automaton::{CommandSet, State, Transition};
use robot_node::condition::{Atom, CmpOp, Condition, Connective, Operand, Token};
use robot_node::translate::{decode, script};
use robot_node::*;

fn atom(sensors: u8) -> impl Strategy<Value = Atom> {
    let operand = prop_oneof![
        (0..sensors).prop_map(Operand::Sensor),
        (1..=255u8).prop_map(Operand::Const),
    ];
    prop_oneof![
        1 => Just(Atom::True),
        1 => Just(Atom::False),
        6 => (operand.clone(), 0..8usize, operand).prop_map(|(a, o, b)| Atom::Cmp(a, CmpOp::ALL[o], b)),
    ]
}

fn condition(sensors: u8) -> impl Strategy<Value = Condition> {
    let leaf = atom(sensors).prop_map(Condition::atom);
    leaf.prop_recursive(4, 16, 2, |inner| {
        (inner.clone(), any::<bool>(), inner)
            .prop_map(|(a, and, b)| a.join(if and { Connective::And } else { Connective::Or }, b))
    })
}

fn automaton<S: Space>() -> impl Strategy<Value = Automaton<S>> {
    let names =
        proptest::sample::subsequence((1..=255u8).collect::<Vec<_>>(), 0..24).prop_shuffle();
    names.prop_flat_map(|names| {
        let n = names.len();
        let ops = proptest::collection::vec((0..S::Cmd::ALL.len(), any::<u8>(), any::<u8>()), n);
        let edges = proptest::collection::vec(
            proptest::collection::vec((0..n.max(1), condition(S::SENSOR_COUNT)), 0..4),
            n,
        );
        (Just(names), ops, edges).prop_map(|(names, ops, edges)| {
            let states = names
                .iter()
                .zip(ops)
                .zip(edges)
                .map(|((&name, (c, x, y)), out)| State {
                    name,
                    op: Operation::new(S::Cmd::ALL[c], x, y),
                    out: out
                        .into_iter()
                        .map(|(to, cond)| Transition {
                            to: names[to],
                            cond,
                        })
                        .collect(),
                })
                .collect();
            Automaton::from_states(states).expect("valid by construction")
        })
    })
}

/// Total size of an automaton: states, transitions and condition symbols.
fn size<S: Space>(a: &Automaton<S>) -> usize {
    a.len()
        + a.states()
            .iter()
            .flat_map(|s| &s.out)
            .map(|t| 1 + t.cond.len())
            .sum::<usize>()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn universal_translator_round_trips_behaviours(b in automaton::<Behaviour>()) {
        prop_assert_eq!(dec(&encode_behaviour(&b), universal()), b);
    }

    #[test]
    fn universal_translator_round_trips_translators(t in automaton::<Translation>()) {
        prop_assert_eq!(dec_trans(&encode_translator(&t), universal()), t);
    }

    #[test]
    fn every_universal_translator_round_trips_both_spaces(
        b in automaton::<Behaviour>(),
        t in automaton::<Translation>(),
    ) {
        for u in Universal::ALL {
            prop_assert_eq!(&dec(&u.encode(&b), u.translator()), &b, "{}", u);
            prop_assert_eq!(&dec_trans(&u.encode(&t), u.translator()), &t, "{}", u);
        }
    }

    #[test]
    fn blocks_reads_any_near_zero_gene_in_blocks_of_seven(
        gene in proptest::collection::vec(prop_oneof![0..=63u8, 192..=255u8], 1..300),
    ) {
        // The positional reading: one instruction per byte after the header except the
        // block's first (its state name goes to a register), whatever the values; every
        // complete block adds exactly one transition.
        let s = script(&gene, Universal::Blocks.translator());
        let body = gene.len() - 1;
        prop_assert_eq!(s.len(), body - body.div_ceil(7));
        let b = dec(&gene, Universal::Blocks.translator());
        prop_assert_eq!(b.transition_count(), body / 7);
    }

    #[test]
    fn text_form_round_trips(b in automaton::<Behaviour>(), t in automaton::<Translation>()) {
        prop_assert_eq!(text::parse::<Behaviour>(&text::print(&b)).unwrap(), b);
        prop_assert_eq!(text::parse::<Translation>(&text::print(&t)).unwrap(), t);
    }

    #[test]
    fn any_gene_with_any_translator_decodes_within_linear_size(
        gene in proptest::collection::vec(any::<u8>(), 0..2000),
        t in automaton::<Translation>(),
    ) {
        // At most one instruction per symbol, and each instruction adds at most a bounded
        // amount of structure (finishing a condition adds at most as many symbols as it holds).
        let s = script(&gene, &t);
        prop_assert!(s.len() <= gene.len());
        let b = decode::<Behaviour>(&gene, &t);
        let m = decode::<Translation>(&gene, &t);
        prop_assert!(size(&b) <= 3 * gene.len() + 1, "size {} for |g| = {}", size(&b), gene.len());
        prop_assert!(size(&m) <= 3 * gene.len() + 1);
        prop_assert!(b.len() <= 255);
    }

    #[test]
    fn evolved_translators_decode_any_gene(
        tgene in proptest::collection::vec(any::<u8>(), 0..900),
        gene in proptest::collection::vec(any::<u8>(), 0..900),
    ) {
        // Translators as evolution makes them: u's decoding of a random translator gene, then
        // that translator's decoding of itself, for both universal translators.
        for u in Universal::ALL {
            let t1 = dec_trans(&tgene, u.translator());
            let t2 = dec_trans(&tgene, &t1);
            for t in [&t1, &t2] {
                let b = dec(&gene, t);
                prop_assert!(size(&b) <= 3 * gene.len() + 1);
            }
        }
    }

    #[test]
    fn conditions_built_by_scripts_are_valid_postfix(gene in proptest::collection::vec(any::<u8>(), 0..1500)) {
        for u in Universal::ALL {
        let b = dec(&gene, u.translator());
        for s in b.states() {
            for t in &s.out {
                prop_assert!(Condition::try_from(t.cond.tokens().to_vec()).is_ok());
                prop_assert!(t.cond.tokens().iter().all(|k| !matches!(k, Token::Atom(Atom::Cmp(_, _, Operand::Const(0))))));
            }
        }
        }
    }
}

#[test]
fn a_huge_gene_decodes_without_overflowing_the_stack() {
    // 300,000 bytes of TC instructions for u (class of 249: TC) with no edg until the end: one
    // condition with 100,000 atoms, finished by 99,999 connectives, then evaluated and printed.
    let mut gene: Vec<u8> = std::iter::repeat_n([249u8, 0, 0], 100_000)
        .flatten()
        .collect();
    gene.extend([255, 1, 1]); // edg(1, 1)
    let b = dec(&gene, universal());
    assert_eq!(b.transition_count(), 1);
    let c = &b.state(1).unwrap().out[0].cond;
    assert_eq!(c.len(), 199_999);
    assert!(c.eval(&[0; 7]));
    let text = text::print(&b);
    assert_eq!(text::parse::<Behaviour>(&text).unwrap(), b);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// The sensing analysis decides exactly what evaluating every sensor tuple would show: for
    /// conditions over two sensors, all 65,536 tuples are enumerated.
    #[test]
    fn next_states_agree_with_enumerating_every_sensor_tuple(
        out in proptest::collection::vec((1..=3u8, condition(2)), 0..5),
    ) {
        let mut a = Marb::new();
        for q in 1..=3 {
            a.insert_state(q, Operation::new(BehaviourCmd::Move, 4, 0));
        }
        for (to, cond) in out {
            a.insert_transition(1, to, cond);
        }
        let mut seen = [false; 256];
        for h1 in 0..=255u8 {
            for h2 in 0..=255u8 {
                let q = a.next(Some(1), &[h1, h2, 0, 0, 0, 0, 0]).unwrap();
                seen[q as usize] = true;
            }
        }
        let mut brute: Vec<u8> = (0..=255u8).filter(|&q| seen[q as usize]).collect();
        let (mut exact, decided) = robot_node::analysis::next_states(&a, 1);
        exact.sort();
        brute.sort();
        prop_assert!(decided);
        prop_assert_eq!(exact, brute);
    }
}
