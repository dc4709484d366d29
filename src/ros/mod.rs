//! The distributed swarm over ROS 2 (ros2-client + rustdds): one arena node process and one
//! robot node process per robot, and the tools that join them on their DDS domain. This is the
//! shell around the same model the embedded runner drives; the protocol itself (topics, QoS,
//! messages) is `crate::protocol`, and `docs/PROTOCOL.md` writes it out.
//!
//! - [`node`]: a node's DDS participant, publishers and subscriptions, the domain, logging;
//!   [`rmw_zenoh`]: the same over Zenoh, as rmw_zenoh names things, and `evoswarm router`;
//!   [`bus`]: either one behind ros2-client's calls, for the robot and arena nodes;
//! - [`args`] and [`cli`]: `--ros-args` and the node binaries' command lines;
//! - [`body`]: a robot's body as its brain sees it; [`robot`]: the robot node, a
//!   [`robot_node::Brain`] behind a body; [`standard`]: the body of standard ROS 2 interfaces;
//! - [`arena`]: the arena node: the [`arena_sim::World`], the lockstep / realtime clock, the
//!   results folder; [`roster`]: what it knows of each robot;
//! - [`local`]: the same-host link (`distributed.link = "local"`): perception and operation
//!   as Unix datagrams instead of DDS samples;
//! - [`security`] and [`keystore`]: DDS Security (SROS2 keystores, enclaves);
//! - [`launch`]: `evoswarm launch` (an arena and N robots as processes, in a private network
//!   namespace); [`bench`]: `evoswarm bench distributed`;
//! - [`listen`] and [`tools`]: watching, recording and replaying a live swarm; [`forge`]: the
//!   attacker of the security tests.
//!
//! May import: `view`, `results`, `protocol`, `swarm`, `util`.

pub mod arena;
pub mod args;
pub mod bench;
pub mod body;
pub mod bus;
pub mod cli;
pub mod forge;
pub mod keystore;
pub mod launch;
pub mod listen;
pub mod local;
pub mod node;
pub mod relay;
pub mod rmw_zenoh;
pub mod robot;
pub mod roster;
pub mod security;
pub mod standard;
pub mod tools;
