//! The simulated Jasmine IIIp world of the paper (Sec. 1 "The Jasmine-IIIp Robot", Sec. 5
//! "Setup"), as a pure library: it takes one motion per robot and returns perceptions. It knows
//! nothing of the robots' brains, of ROS, files or clocks; randomness (start positions, crash
//! relocations) comes from the arena's own seeded generator.
//!
//! - [`config`]: the field (1440 × 980 mm, a middle wall with a 190 mm gate) and the robot model;
//! - [`geometry`]: vectors, wall segments, square bodies, sensor cones;
//! - [`kinematics`]: commands, motions and the poses they lead to;
//! - [`sensors`]: the seven IR sensors, `d(x)`, and the cone search that reads them;
//! - [`world`]: the world and its `step` (bodies, collisions, gate passings, the neighbour grid).

pub mod config;
pub mod geometry;
pub mod kinematics;
pub mod sensors;
pub mod wall_cells;
pub mod world;

pub use config::{ArenaConfig, CrashHeading, FieldConfig};
pub use kinematics::{Action, Command, Pose};
pub use world::{ALL_SENSORS, Body, Report, SceneError, World, WorldState, arena_rng};
