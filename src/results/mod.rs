//! What a run leaves and shows: its results folder ([`record`]: summary, best automaton,
//! checkpoints), the CSV files ([`timeseries`], [`trajectory`]), the pictures drawn from them
//! ([`pictures`], [`plot`]), a sweep's time courses ([`timecourse`]), `evoswarm inspect` ([`inspect`]), progress bars ([`progress`]),
//! and rosbag2 MCAP recordings ([`bag`]).
//!
//! May import: `swarm`, `protocol`, `util`.

pub mod bag;
pub mod inspect;
pub mod pictures;
pub mod plot;
pub mod progress;
pub mod record;
pub mod timecourse;
pub mod timeseries;
pub mod trajectory;
