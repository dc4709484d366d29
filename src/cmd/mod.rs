//! The subcommands of `evoswarm`, each with its clap arguments beside its code; `main.rs`
//! only dispatches to them.
//!
//! May import: everything else in this crate (`ros`, `view`, `results`, `protocol`, `swarm`,
//! `util`); nothing imports `cmd`.

pub mod automata;
pub mod bag;
pub mod bench;
pub mod compare;
pub mod forge;
pub mod gpm_stats;
pub mod inspect;
pub mod keystore;
pub mod launch;
pub mod router;
pub mod run;
pub mod solo;
pub mod sweep;
pub mod view;
pub mod world;
