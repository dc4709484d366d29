//! The evoswarm tool as a library: the embedded swarm runner, run configuration, results
//! folders, sweeps, pictures and the command implementations behind `evoswarm`.
//!
//! The model itself lives in the `robot_node` (brain) and `arena_sim` (world) crates; this crate
//! puts them together and does every side effect:
//! - [`config`]: the run configuration and its layers (defaults, file, `--set`), and [`args`],
//!   the command-line flags that fill them;
//! - [`swarm`]: the contract both runners share: [`swarm::SwarmView`], the
//!   [`swarm::Observer`] hook, totals, checksum, the one brain constructor;
//! - [`runner`]: the embedded [`runner::Swarm`] and its cycle;
//! - [`record`]: results folders (summary, best automaton), with [`timeseries`] and
//!   [`trajectory`] (their CSV files), [`pictures`] (drawn from the files), and [`behaviour`]
//!   (the behaviour diagnostics and classes they report);
//! - [`progress`], [`plot`], [`draw`]: progress bars, plots, pictures;
//! - [`sweep`]: grids of runs in parallel, resumable, with the paper's presets;
//! - [`checkpoint`] and [`persist`]: what a stopped run continues from; [`signals`]: stopping
//!   on SIGTERM / SIGINT with an interrupted summary;
//! - [`stats`] (two-sample statistics) and [`compare`] (`evoswarm compare` on sweep
//!   aggregates read back as [`sweep::AggregateRow`]s);
//! - [`run_cmd`], [`inspect`], [`automata_cmd`], [`gpm_stats`], [`solo`], [`world_cmd`], [`bench`](mod@bench), [`io`]: the commands;
//! - [`ros`]: the distributed swarm (ROS 2 nodes, their protocol, and the launcher);
//! - [`bag`] (rosbag2 MCAP recordings) and [`view`] (the live web view): watching, recording
//!   and replaying a swarm, embedded or distributed, through its messages
//!   ([`ros::wire::Wire`]).

pub mod args;
pub mod automata_cmd;
pub mod bag;
pub mod behaviour;
pub mod bench;
pub mod checkpoint;
pub mod compare;
pub mod config;
pub mod draw;
pub mod gpm_stats;
pub mod inspect;
pub mod io;
pub mod keystore;
pub mod persist;
pub mod pictures;
pub mod plot;
pub mod progress;
pub mod record;
pub mod ros;
pub mod run_cmd;
pub mod runner;
pub mod signals;
pub mod solo;
pub mod stats;
pub mod swarm;
pub mod sweep;
pub mod timeseries;
pub mod trajectory;
pub mod view;
pub mod world_cmd;
