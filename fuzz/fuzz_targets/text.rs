//! The text form's parser on any text: it never panics, and an automaton it accepts prints back
//! to a text that parses to the same automaton, and its universal gene decodes to it.
#![no_main]

use libfuzzer_sys::fuzz_target;
use robot_node::automaton::{Behaviour, Space, Translation};
use robot_node::{text, translate, universal};

fn check<S: Space>(s: &str) {
    if let Ok(a) = text::parse::<S>(s) {
        let printed = text::print(&a);
        assert_eq!(
            text::parse::<S>(&printed).as_ref(),
            Ok(&a),
            "print/parse: {printed}"
        );
        let gene = universal::encode(&a);
        assert_eq!(translate::decode::<S>(&gene, universal::universal()), a);
    }
}

fuzz_target!(|s: &str| {
    check::<Behaviour>(s);
    check::<Translation>(s);
});
