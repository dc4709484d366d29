//! A robot's body as its brain sees it ([`Body`]): perceptions in ([`Sensed`]), operations out.
//! The robot node (`crate::ros::robot`) drives a brain through it; its implementations live
//! beside the transports they speak (the robot node's topic and local-link bodies, the
//! standard-interface body of `crate::ros::standard`).

use anyhow::Result;
use robot_node::{BehaviourOp, Perception};
use std::future::Future;

/// One cycle's perception, as a body senses it.
#[derive(Clone, Debug, PartialEq)]
pub struct Sensed {
    /// The cycle this perception opens (from 1).
    pub cycle: u64,
    pub perception: Perception,
    /// Epoch selection, on reproduction cycles: the robots within communication range,
    /// nearest first.
    pub neighbours: Vec<u32>,
    /// Encounter selection: the robots in range that broadcast an offer in the previous cycle.
    pub heard: Vec<u32>,
}

/// A robot's body as its brain sees it: perceptions in, operations out. Three implementations:
/// the simulated arena's topics ([`TopicBody`](crate::ros::robot::TopicBody), `distributed.link = "dds"`), the same-host link
/// ([`LocalBody`](crate::ros::robot::LocalBody), `"local"`), and standard ROS 2 interfaces
/// ([`StandardBody`](crate::ros::standard::StandardBody), `"standard"`: `sensor_msgs/Range` in, `geometry_msgs/Twist`
/// out, the robot's own clock), which a real robot's driver or a simulator speaks.
pub trait Body {
    /// The next perception; `None` when the run is over.
    fn sense(&mut self) -> impl Future<Output = Result<Option<Sensed>>>;
    /// Carries out the operation of `cycle`. `offered`: the robot broadcast a genome offer in
    /// this cycle (a simulated body tells the arena, which models who is in range; a real
    /// robot's radio range is physical and its body may ignore it).
    fn act(&mut self, cycle: u64, op: &BehaviourOp, offered: bool) -> Result<()>;
    /// Perceptions that did not decode, dropped so far.
    fn dropped(&self) -> u64;
}
