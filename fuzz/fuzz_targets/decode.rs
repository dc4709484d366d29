//! The gene decoder with any translator: a translator decoded by the universal translator `u`
//! from any gene (and iterated towards its fixpoint as a translator mutation does), then any
//! gene decoded by it into a behaviour and into a translator. Decoding never panics, is a
//! function (the same twice), keeps every condition within its sensors, and what it gives
//! survives the text form and the universal encoding.
#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use robot_node::automaton::{Automaton, Behaviour, Space, Translation};
use robot_node::{mutation, text, translate, universal};

#[derive(Arbitrary, Debug)]
struct Input {
    translator_gene: Vec<u8>,
    gene: Vec<u8>,
    /// Decodings of the translator fixpoint (0: the translator `u` decodes, as it stands).
    iterations: u8,
}

fn check<S: Space>(a: &Automaton<S>) {
    for s in a.states() {
        for t in &s.out {
            assert!(a.contains(t.to), "a transition to a missing state");
            assert!(t.cond.check_sensors(S::SENSOR_COUNT).is_ok());
        }
    }
    assert_eq!(text::parse::<S>(&text::print(a)).as_ref(), Ok(a));
    assert_eq!(
        &translate::decode::<S>(&universal::encode(a), universal::universal()),
        a
    );
}

fuzz_target!(|input: Input| {
    let u = universal::universal();
    let t = if input.iterations == 0 {
        translate::dec_trans(&input.translator_gene, u)
    } else {
        let max = u32::from(input.iterations % 8) + 1;
        mutation::retranslate_fixpoint(&input.translator_gene, u, max).0
    };
    check::<Translation>(&t);
    let b = translate::decode::<Behaviour>(&input.gene, &t);
    assert_eq!(
        b,
        translate::decode::<Behaviour>(&input.gene, &t),
        "dec is a function"
    );
    check::<Behaviour>(&b);
    check::<Translation>(&translate::decode::<Translation>(&input.gene, &t));
});
