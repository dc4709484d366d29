//! A node that listens to a whole swarm without taking part: it subscribes to every topic of
//! [`wire::topics`] with the protocol's QoS and hands each sample on as a [`Wire`]. The
//! recorder (`evoswarm record`, `launch --record`) and the live view (`evoswarm view`,
//! `launch --view`) are two users of it; the swarm needs no change for either (they are one
//! more participant on its domain).
//!
//! ```text
//! arena_node, robot_node ×N ──DDS──▶ Listener ──Wire──▶ BagWriter (record) | Scene (view)
//! ```

use crate::swarm::config::RunConfig;

use crate::protocol::wire;
use crate::protocol::wire::Kind;
use crate::protocol::wire::Payload;
use crate::protocol::wire::Wire;
use anyhow::Result;
use evoswarm_msgs as msg;
use evoswarm_msgs::standard as std_msg;
use futures::StreamExt;
use futures::stream::LocalBoxStream;
use ros2_client::{Node, Subscription};

/// One subscription, typed by its topic's message.
enum Sub {
    Perception(Subscription<msg::Perception>),
    Operation(Subscription<msg::Operation>),
    Status(Subscription<msg::RobotStatus>),
    Offer(Subscription<msg::GenomeOffer>),
    Clock(Subscription<std_msg::Clock>),
    Tf(Subscription<std_msg::TFMessage>),
    TfStatic(Subscription<std_msg::TFMessage>),
    Diagnostics(Subscription<std_msg::DiagnosticArray>),
    Poses(Subscription<std_msg::PoseArray>),
    Markers(Subscription<std_msg::MarkerArray>),
    Ir(Subscription<std_msg::Range>),
    CmdVel(Subscription<std_msg::Twist>),
    Events(Subscription<msg::BodyEvents>),
    Neighbours(Subscription<msg::Neighbours>),
}

/// A sample, or a sample that did not decode (counted by the caller, never a panic).
pub type Heard = std::result::Result<Wire, String>;

/// The listening node and its subscriptions.
pub struct Listener {
    subs: Vec<(Sub, Option<u32>, String)>,
    _node: Node,
}

impl Listener {
    /// Subscribes `node` to every topic of a swarm of `cfg`.
    pub fn new(mut node: Node, cfg: &RunConfig) -> Result<Listener> {
        let mut subs = Vec::new();
        for (name, kind, robot) in wire::topics(cfg) {
            let (n, t) = (&mut node, kind.topic());
            let sub = match kind {
                Kind::Perception => Sub::Perception(crate::ros::node::subscription(n, &t, &name)?),
                Kind::Operation => Sub::Operation(crate::ros::node::subscription(n, &t, &name)?),
                Kind::Status => Sub::Status(crate::ros::node::subscription(n, &t, &name)?),
                Kind::Offer => Sub::Offer(crate::ros::node::subscription(n, &t, &name)?),
                Kind::Clock => Sub::Clock(crate::ros::node::subscription(n, &t, &name)?),
                Kind::Tf => Sub::Tf(crate::ros::node::subscription(n, &t, &name)?),
                Kind::TfStatic => Sub::TfStatic(crate::ros::node::subscription(n, &t, &name)?),
                Kind::Diagnostics => {
                    Sub::Diagnostics(crate::ros::node::subscription(n, &t, &name)?)
                }
                Kind::Poses => Sub::Poses(crate::ros::node::subscription(n, &t, &name)?),
                Kind::Markers => Sub::Markers(crate::ros::node::subscription(n, &t, &name)?),
                Kind::Ir => Sub::Ir(crate::ros::node::subscription(n, &t, &name)?),
                Kind::CmdVel => Sub::CmdVel(crate::ros::node::subscription(n, &t, &name)?),
                Kind::Events => Sub::Events(crate::ros::node::subscription(n, &t, &name)?),
                Kind::Neighbours => Sub::Neighbours(crate::ros::node::subscription(n, &t, &name)?),
            };
            subs.push((sub, robot, name));
        }
        Ok(Listener { subs, _node: node })
    }

    /// How many topics it listens to.
    pub fn topics(&self) -> usize {
        self.subs.len()
    }

    /// Every sample of every topic, as they come.
    pub fn stream(&self) -> LocalBoxStream<'_, Heard> {
        fn on<'a, M: 'static + serde::de::DeserializeOwned>(
            s: &'a Subscription<M>,
            robot: Option<u32>,
            name: &'a str,
            wrap: fn(M) -> Payload,
        ) -> LocalBoxStream<'a, Heard> {
            s.async_stream()
                .map(move |r| match r {
                    Ok((m, _)) => Ok(Wire {
                        topic: name.to_string(),
                        robot,
                        payload: wrap(m),
                    }),
                    Err(e) => Err(format!("{name}: {e:?}")),
                })
                .boxed_local()
        }
        let all = self.subs.iter().map(|(s, r, n)| {
            let r = *r;
            match s {
                Sub::Perception(s) => on(s, r, n, Payload::Perception),
                Sub::Operation(s) => on(s, r, n, Payload::Operation),
                Sub::Status(s) => on(s, r, n, |m| Payload::Status(Box::new(m))),
                Sub::Offer(s) => on(s, r, n, |m| Payload::Offer(Box::new(m))),
                Sub::Clock(s) => on(s, r, n, Payload::Clock),
                Sub::Tf(s) => on(s, r, n, Payload::Tf),
                Sub::TfStatic(s) => on(s, r, n, Payload::TfStatic),
                Sub::Diagnostics(s) => on(s, r, n, Payload::Diagnostics),
                Sub::Poses(s) => on(s, r, n, Payload::Poses),
                Sub::Markers(s) => on(s, r, n, Payload::Markers),
                Sub::Ir(s) => on(s, r, n, Payload::Ir),
                Sub::CmdVel(s) => on(s, r, n, Payload::CmdVel),
                Sub::Events(s) => on(s, r, n, Payload::Events),
                Sub::Neighbours(s) => on(s, r, n, Payload::Neighbours),
            }
        });
        futures::stream::select_all(all).boxed_local()
    }
}

/// Nanoseconds since the Unix epoch now: a recording's log time (rosbag2 stamps a message
/// when it is received).
pub fn now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}
