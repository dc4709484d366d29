//! The onboard brain of an evoswarm robot, as a pure library.
//!
//! This crate is the model of König & Schmeck's "A Completely Evolvable Genotype-Phenotype
//! Mapping for Evolutionary Robotics": robot controllers are Moore automata (MARB) built from
//! byte genes by a translator automaton (MAPT) through a repairing script language, and the
//! translator is itself encoded in a gene and evolves with the behaviour. It knows nothing of
//! ROS, files, threads or clocks: time is the cycle number passed in, and every random draw
//! comes from the robot's own seeded generator.
//!
//! How the parts relate, bottom up:
//! - [`condition`]: transition conditions (postfix), their evaluation and the postfix builder;
//! - [`automaton`]: the generic Moore automaton, with the MARB and MAPT spaces;
//! - [`analysis`]: exact answers about an automaton from its conditions (does it sense?);
//! - [`script`]: the script language and its repairing interpreter (builds automata);
//! - [`translate`]: a MAPT traversing a gene emits a script: `dec(g, t)`, `dec_trans(g, t)`;
//! - [`universal`]: the universal translators (`triples`, `blocks`), their encoders, and `g₀`
//!   with `dec_trans(g₀, u) = u`;
//! - [`mutation`]: mutation M on genes, the translator fixpoint, the M_old stand-in;
//! - [`recombination`]: the aligned two-point crossover of two parents' genes, the child's
//!   translator;
//! - [`fitness`]: the onboard fitness snapshot and evaporation;
//! - [`genome`]: both genes and both automata as one value, with its canonical encoding;
//! - [`selection`]: genome offers, their ranking, the parent and runner-up, encounters;
//! - [`brain`]: one robot: genome, translator, behaviour, fitness, RNG, and its cycle;
//! - [`config`]: the typed configuration with the paper's Table 1 defaults;
//! - [`text`]: the text form (parse and print) and Graphviz drawing of automata.

pub mod analysis;
pub mod automaton;
pub mod brain;
pub mod condition;
pub mod config;
pub mod fitness;
pub mod genome;
pub mod mutation;
pub mod recombination;
pub mod script;
pub mod selection;
pub mod text;
pub mod translate;
pub mod universal;

pub use automaton::{
    Automaton, Behaviour, BehaviourCmd, BehaviourOp, Mapt, Marb, Operation, Space, Translation,
    TranslatorCmd,
};
pub use brain::{
    Brain, BrainState, BrainStats, Perception, RestoreError, StartError, Status, robot_rng,
};
pub use config::{
    BrainConfig, ConfigError, Control, FreshFitness, Mode, Moving, MutationParams, Scope,
    Selection, Universal,
};
pub use genome::Genome;
pub use selection::{Adoption, GenomeOffer};
pub use translate::{dec, dec_trans};
pub use universal::{encode_behaviour, encode_translator, initial_translator_gene, universal};
