//! The evoswarm tool as a library: the embedded swarm runner, run configuration, results
//! folders, sweeps, pictures, the distributed swarm over ROS 2, and the command implementations
//! behind `evoswarm`.
//!
//! The model itself lives in the `robot_node` (brain) and `arena_sim` (world) crates; this crate
//! puts them together and does every side effect. Its folders, bottom up (each may import only
//! the ones above it; `scripts/architecture.py --check` holds the crate to it):
//! - [`util`]: files, signals, statistics, drawing; nothing of swarms;
//! - [`swarm`]: the swarm's core: configuration, the contract both runners share, the embedded
//!   runner, behaviour diagnostics, checkpoints and robot states;
//! - [`protocol`]: the wire protocol without DDS: topics and QoS as data, CDR, the conversions
//!   to and from `evoswarm_msgs`, every message as a value;
//! - [`results`]: results folders, CSV files, pictures, progress, rosbag2 MCAP recordings;
//! - [`view`]: the web view of a swarm, live, embedded or replayed;
//! - [`ros`]: the distributed swarm over ROS 2 (the nodes, launch, listen, record, security);
//! - [`cmd`]: the subcommands of `evoswarm`, each with its arguments.

pub mod cmd;
pub mod protocol;
pub mod results;
pub mod ros;
pub mod swarm;
pub mod util;
pub mod view;
