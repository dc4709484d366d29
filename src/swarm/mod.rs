//! The swarm's core: what a run is and how it steps, the same for the embedded runner and the
//! distributed nodes.
//!
//! - [`config`]: the run configuration and its layers (defaults, TOML file, `--set`), and
//!   [`args`], the command-line flags that fill them;
//! - [`contract`]: what both runners share: [`contract::SwarmView`], the
//!   [`contract::Observer`] hook, the arena's side of a swarm, totals, checksum, the one brain
//!   constructor;
//! - [`runner`]: the embedded [`runner::Swarm`] and its cycle;
//! - [`behaviour`]: the behaviour diagnostics and classes every run reports;
//! - [`loss`]: the probe of why learnt behaviour is lost (`record.loss_probe`);
//! - [`checkpoint`] and [`persist`]: what a stopped run continues from (the run's state, the
//!   robots' states).
//!
//! May import: `util`.

pub mod args;
pub mod behaviour;
pub mod checkpoint;
pub mod config;
pub mod contract;
pub mod loss;
pub mod persist;
pub mod runner;
