//! The swarm's topics as values: every message a swarm puts on the wire, with the topic it goes
//! on ([`Wire`]), for the tools that watch, record and replay a swarm without taking part in it
//! (`evoswarm view`, `record`, `replay`).
//!
//! Three places make them, and all give the same messages for the same cycle:
//! - a distributed swarm: [`crate::ros::listen`] subscribes to every topic of [`topics`];
//! - an embedded run: [`Tap`], an observer that builds from the runner what the arena and the
//!   robot nodes would have published (the same conversions, on the same schedule);
//! - a recording: [`Wire::decode`] of each message of a rosbag2 MCAP file ([`crate::results::bag`]).
//!
//! A message's bytes ([`Wire::cdr`]) are its serialized payload as DDS carries it: the 4-byte
//! CDR encapsulation header, then the CDR body, what rosbag2 stores.

use crate::protocol::convert;
use crate::protocol::topics::ARENA_NAMESPACE;
use crate::protocol::topics::Topic;
use crate::swarm::config::Link;
use crate::swarm::config::RunConfig;

use crate::protocol::markers;
use crate::protocol::topics::resolve;
use crate::protocol::topics::robot_namespace;
use crate::protocol::topics::topic;
use crate::swarm::contract::Observer;
use crate::swarm::contract::SwarmView;
use crate::swarm::contract::Totals;
use anyhow::{Result, anyhow};
use evoswarm_msgs as msg;
use evoswarm_msgs::standard as std_msg;
use robot_node::Selection;

/// A message of one of the swarm's topics.
#[derive(Clone, Debug, PartialEq)]
pub enum Payload {
    Perception(msg::Perception),
    Operation(msg::Operation),
    Status(Box<msg::RobotStatus>),
    Offer(Box<msg::GenomeOffer>),
    Clock(std_msg::Clock),
    Tf(std_msg::TFMessage),
    TfStatic(std_msg::TFMessage),
    Diagnostics(std_msg::DiagnosticArray),
    Poses(std_msg::PoseArray),
    Markers(std_msg::MarkerArray),
    Ir(std_msg::Range),
    CmdVel(std_msg::Twist),
    Events(msg::BodyEvents),
    Neighbours(msg::Neighbours),
}

/// The kinds of message, one per topic of the protocol.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Perception,
    Operation,
    Status,
    Ir,
    CmdVel,
    Events,
    Neighbours,
    Offer,
    Clock,
    Tf,
    TfStatic,
    Diagnostics,
    Poses,
    Markers,
}

/// Whether a topic is a robot's (in its namespace), the arena's tool topic (in
/// [`ARENA_NAMESPACE`]) or the swarm's (absolute).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Owner {
    Robot,
    Arena,
    Swarm,
}

/// Every kind with its topic and owner, in the order of [`Kind`].
const KINDS: [(Kind, Topic, Owner); 14] = [
    (Kind::Perception, topic::PERCEPTION, Owner::Robot),
    (Kind::Operation, topic::OPERATION, Owner::Robot),
    (Kind::Status, topic::STATUS, Owner::Robot),
    (Kind::Ir, topic::IR, Owner::Robot),
    (Kind::CmdVel, topic::CMD_VEL, Owner::Robot),
    (Kind::Events, topic::EVENTS, Owner::Robot),
    (Kind::Neighbours, topic::NEIGHBOURS, Owner::Robot),
    (Kind::Offer, topic::GENOME_OFFERS, Owner::Swarm),
    (Kind::Clock, topic::CLOCK, Owner::Swarm),
    (Kind::Tf, topic::TF, Owner::Swarm),
    (Kind::TfStatic, topic::TF_STATIC, Owner::Swarm),
    (Kind::Diagnostics, topic::DIAGNOSTICS, Owner::Swarm),
    (Kind::Poses, topic::POSES, Owner::Arena),
    (Kind::Markers, topic::MARKERS, Owner::Arena),
];

impl Kind {
    fn spec(self) -> (Topic, Owner) {
        let (k, t, o) = KINDS[self as usize];
        debug_assert_eq!(k, self);
        (t, o)
    }

    /// The protocol's topic of this kind (name, type, QoS).
    pub fn topic(self) -> Topic {
        self.spec().0
    }

    /// The full name of this kind's topic, robot `robot`'s for a robot's topic (`None` then:
    /// it has none).
    pub fn name(self, robot: Option<u32>) -> Option<String> {
        let (t, owner) = self.spec();
        match (owner, robot) {
            (Owner::Robot, Some(i)) => Some(resolve(&robot_namespace(i), t.name)),
            (Owner::Robot, None) => None,
            (Owner::Arena, _) => Some(resolve(ARENA_NAMESPACE, t.name)),
            (Owner::Swarm, _) => Some(t.name.to_string()),
        }
    }

    fn is_robots(self) -> bool {
        self.spec().1 == Owner::Robot
    }
}

impl Payload {
    pub fn kind(&self) -> Kind {
        match self {
            Payload::Perception(_) => Kind::Perception,
            Payload::Operation(_) => Kind::Operation,
            Payload::Status(_) => Kind::Status,
            Payload::Ir(_) => Kind::Ir,
            Payload::CmdVel(_) => Kind::CmdVel,
            Payload::Events(_) => Kind::Events,
            Payload::Neighbours(_) => Kind::Neighbours,
            Payload::Offer(_) => Kind::Offer,
            Payload::Clock(_) => Kind::Clock,
            Payload::Tf(_) => Kind::Tf,
            Payload::TfStatic(_) => Kind::TfStatic,
            Payload::Diagnostics(_) => Kind::Diagnostics,
            Payload::Poses(_) => Kind::Poses,
            Payload::Markers(_) => Kind::Markers,
        }
    }

    /// The protocol's topic of this message (name, type, QoS).
    pub fn topic(&self) -> Topic {
        self.kind().topic()
    }

    fn encode(&self) -> Vec<u8> {
        match self {
            Payload::Perception(m) => crate::protocol::cdr::encode(m),
            Payload::Operation(m) => crate::protocol::cdr::encode(m),
            Payload::Status(m) => crate::protocol::cdr::encode(m),
            Payload::Offer(m) => crate::protocol::cdr::encode(m),
            Payload::Clock(m) => crate::protocol::cdr::encode(m),
            Payload::Tf(m) | Payload::TfStatic(m) => crate::protocol::cdr::encode(m),
            Payload::Diagnostics(m) => crate::protocol::cdr::encode(m),
            Payload::Poses(m) => crate::protocol::cdr::encode(m),
            Payload::Markers(m) => crate::protocol::cdr::encode(m),
            Payload::Ir(m) => crate::protocol::cdr::encode(m),
            Payload::CmdVel(m) => crate::protocol::cdr::encode(m),
            Payload::Events(m) => crate::protocol::cdr::encode(m),
            Payload::Neighbours(m) => crate::protocol::cdr::encode(m),
        }
    }

    fn decode(kind: Kind, cdr: &[u8]) -> Result<Payload> {
        Ok(match kind {
            Kind::Perception => Payload::Perception(crate::protocol::cdr::decode(cdr)?),
            Kind::Operation => Payload::Operation(crate::protocol::cdr::decode(cdr)?),
            Kind::Status => Payload::Status(Box::new(crate::protocol::cdr::decode(cdr)?)),
            Kind::Ir => Payload::Ir(crate::protocol::cdr::decode(cdr)?),
            Kind::CmdVel => Payload::CmdVel(crate::protocol::cdr::decode(cdr)?),
            Kind::Events => Payload::Events(crate::protocol::cdr::decode(cdr)?),
            Kind::Neighbours => Payload::Neighbours(crate::protocol::cdr::decode(cdr)?),
            Kind::Offer => Payload::Offer(Box::new(crate::protocol::cdr::decode(cdr)?)),
            Kind::Clock => Payload::Clock(crate::protocol::cdr::decode(cdr)?),
            Kind::Tf => Payload::Tf(crate::protocol::cdr::decode(cdr)?),
            Kind::TfStatic => Payload::TfStatic(crate::protocol::cdr::decode(cdr)?),
            Kind::Diagnostics => Payload::Diagnostics(crate::protocol::cdr::decode(cdr)?),
            Kind::Poses => Payload::Poses(crate::protocol::cdr::decode(cdr)?),
            Kind::Markers => Payload::Markers(crate::protocol::cdr::decode(cdr)?),
        })
    }
}

/// A message on its topic: `robot` is the robot whose namespace the topic is in.
#[derive(Clone, Debug, PartialEq)]
pub struct Wire {
    pub topic: String,
    pub robot: Option<u32>,
    pub payload: Payload,
}

impl Wire {
    /// `payload` on its topic: robot `robot`'s when the topic is a robot's.
    pub fn new(robot: Option<u32>, payload: Payload) -> Wire {
        let kind = payload.kind();
        let robot = robot.filter(|_| kind.is_robots());
        Wire {
            // A robot's message without a robot goes on the topic's own (relative) name.
            topic: kind
                .name(robot)
                .unwrap_or_else(|| kind.topic().name.to_string()),
            robot,
            payload,
        }
    }

    /// `pkg/msg/Name`.
    pub fn type_name(&self) -> String {
        self.payload.topic().type_name()
    }

    /// The serialized payload (encapsulation header and CDR body).
    pub fn cdr(&self) -> Vec<u8> {
        self.payload.encode()
    }

    /// The message `cdr` of type `type_name` on `topic`; an error names a topic or type that
    /// is not the swarm's, or a payload that does not decode.
    pub fn decode(topic: &str, type_name: &str, cdr: &[u8]) -> Result<Wire> {
        let robot = topic
            .strip_prefix("/robot_")
            .and_then(|rest| rest.split_once('/'))
            .and_then(|(i, _)| i.parse::<u32>().ok());
        let (kind, ..) = KINDS
            .iter()
            .find(|(k, t, _)| {
                t.type_name() == type_name && k.name(robot).is_some_and(|n| n == topic)
            })
            .ok_or_else(|| anyhow!("{topic} ({type_name}) is not a topic of the swarm"))?;
        let payload =
            Payload::decode(*kind, cdr).map_err(|e| anyhow!("{topic} ({type_name}): {e:#}"))?;
        Ok(Wire {
            topic: topic.to_string(),
            robot: robot.filter(|_| kind.is_robots()),
            payload,
        })
    }
}

/// Every topic a swarm of `cfg` uses on DDS, with the robot it belongs to: what a recorder
/// subscribes to. Per robot its status and its body's topics (on the same-host link the
/// perception and operation topics carry only every `viz_interval`-th cycle's, for tools: the
/// others go as datagrams); the swarm's and the arena's.
pub fn topics(cfg: &RunConfig) -> Vec<(String, Kind, Option<u32>)> {
    let body: &[Kind] = match cfg.distributed.link {
        Link::Dds | Link::Local => &[Kind::Perception, Kind::Operation],
        Link::Standard => &[Kind::Ir, Kind::CmdVel, Kind::Events, Kind::Neighbours],
    };
    let robots = (0..cfg.robots as u32).flat_map(|i| {
        body.iter()
            .chain([&Kind::Status])
            .map(move |k| (*k, Some(i)))
    });
    let shared = KINDS
        .iter()
        .filter(|(k, _, owner)| {
            *owner != Owner::Robot
                && (*k != Kind::TfStatic || cfg.distributed.link == Link::Standard)
        })
        .map(|(k, _, _)| (*k, None));
    robots
        .chain(shared)
        .filter_map(|(k, r)| Some((k.name(r)?, k, r)))
        .collect()
}

/// Where the messages of a cycle go: a recording, a view.
pub trait Sink {
    /// The messages of cycle `cycle` (simulated time `time_ns`), in publishing order.
    fn put(&mut self, cycle: u64, time_ns: u64, wires: &[Wire]);
    /// After the last cycle.
    fn close(&mut self) {}
}

impl<S: Sink> Sink for Option<S> {
    fn put(&mut self, cycle: u64, time_ns: u64, wires: &[Wire]) {
        if let Some(s) = self {
            s.put(cycle, time_ns, wires);
        }
    }
    fn close(&mut self) {
        if let Some(s) = self {
            s.close();
        }
    }
}

/// Both sinks at once (`run --view --record`): the second takes the messages first, so that a
/// view in the first place (which waits between cycles) never holds a recording back.
impl<A: Sink, B: Sink> Sink for (A, B) {
    fn put(&mut self, cycle: u64, time_ns: u64, wires: &[Wire]) {
        self.1.put(cycle, time_ns, wires);
        self.0.put(cycle, time_ns, wires);
    }
    fn close(&mut self) {
        self.1.close();
        self.0.close();
    }
}

/// The embedded run's wire: after every cycle, the messages the distributed swarm's nodes
/// would have published for it, on the arena's and the robots' schedules (`/clock` and the
/// perceptions of the next cycle every cycle, the operations of this one, offers on their
/// cycles, statuses and `/diagnostics` when `status_due`, poses, frames and markers every
/// `distributed.viz_interval`), handed to a [`Sink`]. It only reads the swarm, so a run is the
/// same run with a tap or without.
pub struct Tap<S: Sink> {
    pub sink: S,
    period_ns: u64,
}

impl<S: Sink> Tap<S> {
    pub fn new(cfg: &RunConfig, sink: S) -> Tap<S> {
        Tap {
            sink,
            period_ns: (cfg.distributed.period_ms * 1e6) as u64,
        }
    }

    fn wires(&self, s: &dyn SwarmView) -> Vec<Wire> {
        let cfg = s.config();
        let t = s.cycle();
        let n = cfg.robots;
        let stamp = msg::Time::of_cycle(t, self.period_ns);
        let mut out = Vec::with_capacity(3 * n + 4);
        let ex = s.exchange();
        if let Some(ex) = ex
            && t > 0
        {
            for i in 0..n {
                let offered = ex.offers.get(i).is_some_and(Option::is_some);
                let op = convert::operation(i as u32, t, &ex.ops[i], offered);
                out.push(Wire::new(Some(i as u32), Payload::Operation(op)));
            }
            for o in ex.offers.iter().flatten() {
                let m = convert::offer_msg(o);
                out.push(Wire::new(None, Payload::Offer(Box::new(m))));
            }
        }
        let health = || Health {
            cycle: t,
            robots: n,
            totals: s.totals().clone(),
            ..Health::default()
        };
        let tools = Tools::of(s, health, cfg.distributed.viz_interval, stamp);
        out.push(Wire::new(None, Payload::Clock(tools.clock)));
        if cfg.status_due(t) {
            for i in 0..n {
                let m =
                    convert::status_msg(i as u32, t, s.fitness_sum(i), &s.status(i), s.genome(i));
                out.push(Wire::new(Some(i as u32), Payload::Status(Box::new(m))));
            }
        }
        if let Some(d) = tools.diagnostics {
            out.push(Wire::new(None, Payload::Diagnostics(d)));
        }
        if let Some((tf, poses, markers)) = tools.frames {
            out.push(Wire::new(None, Payload::Tf(tf)));
            out.push(Wire::new(None, Payload::Poses(poses)));
            out.push(Wire::new(None, Payload::Markers(markers)));
        }
        // The perceptions that open the next cycle.
        if t < cfg.cycles {
            let next = t + 1;
            let next_stamp = msg::Time::of_cycle(next, self.period_ns);
            let k = cfg.arena.neighbours;
            let epoch =
                cfg.brain.selection == Selection::Epochs && next.is_multiple_of(cfg.brain.t_repr);
            for (i, r) in s.world().reports().iter().enumerate() {
                let heard = match (cfg.brain.selection, ex) {
                    (Selection::Encounters, Some(ex)) => ex.heard[i].clone(),
                    _ => Vec::new(),
                };
                let near = if epoch {
                    s.world().neighbours(i, k)
                } else {
                    Vec::new()
                };
                let p = convert::perception_msg(i, next, next_stamp, r, near, heard);
                out.push(Wire::new(Some(i as u32), Payload::Perception(p)));
            }
        }
        out
    }
}

impl<S: Sink> Observer for Tap<S> {
    /// The start state is published as a cycle's end is.
    fn begin(&mut self, s: &dyn SwarmView) {
        self.cycle(s);
    }
    fn cycle(&mut self, s: &dyn SwarmView) {
        let w = self.wires(s);
        self.sink.put(s.cycle(), s.cycle() * self.period_ns, &w);
    }
    fn end(&mut self, _s: &dyn SwarmView, _e: &crate::swarm::contract::Execution) {
        self.sink.close();
    }
}

/// The arena's tool topics after a cycle, on their schedule: `/clock` every cycle,
/// `/diagnostics` when the robots report (`status_due`), frames, poses and markers every
/// `viz_interval` cycles. The arena node publishes them; [`Tap`] hands them on.
pub struct Tools {
    pub clock: std_msg::Clock,
    pub diagnostics: Option<std_msg::DiagnosticArray>,
    pub frames: Option<(std_msg::TFMessage, std_msg::PoseArray, std_msg::MarkerArray)>,
}

impl Tools {
    /// Those of the swarm `s` now; `health` is asked only when `/diagnostics` is due.
    pub fn of(
        s: &dyn SwarmView,
        health: impl FnOnce() -> Health,
        viz_interval: u64,
        stamp: msg::Time,
    ) -> Tools {
        let t = s.cycle();
        let frames = (viz_interval > 0 && t.is_multiple_of(viz_interval)).then(|| {
            let w = s.world();
            let fitness: Vec<f64> = (0..s.config().robots)
                .map(|i| s.status(i).fitness)
                .collect();
            (
                markers::transforms(w, stamp),
                markers::pose_array(w, stamp),
                markers::marker_array(w, &fitness, stamp),
            )
        });
        Tools {
            clock: std_msg::Clock { clock: stamp },
            diagnostics: s
                .config()
                .status_due(t)
                .then(|| diagnostics(&health(), stamp)),
            frames,
        }
    }
}

/// What `/diagnostics` reports of a run ([`diagnostics`]).
#[derive(Clone, Debug, Default)]
pub struct Health {
    pub cycle: u64,
    pub robots: usize,
    pub missing: Vec<u32>,
    pub dropped: u64,
    pub resent: u64,
    pub rejoined: u64,
    pub totals: Totals,
}

/// The run's health for `/diagnostics` (REP 107): one status for the arena, a warning while
/// robots are missing; the counts (and the swarm's gate passings and collisions since the
/// start, which a viewer's time series take from here) as key-value pairs. The arena node
/// publishes it; an embedded run's [`Tap`] gives the same with nobody missing.
pub fn diagnostics(h: &Health, stamp: msg::Time) -> std_msg::DiagnosticArray {
    use std_msg::{DiagnosticStatus, KeyValue};
    let (robots, missing) = (h.robots, &h.missing);
    let (level, message) = match missing.len() {
        0 => (DiagnosticStatus::OK, format!("{robots} robots answering")),
        m => (
            DiagnosticStatus::WARN,
            format!("{m} of {robots} robots missing: {missing:?}"),
        ),
    };
    let kv = |key: &str, value: String| KeyValue {
        key: key.into(),
        value,
    };
    std_msg::DiagnosticArray {
        header: std_msg::Header {
            stamp,
            frame_id: String::new(),
        },
        status: vec![DiagnosticStatus {
            level,
            name: "evoswarm: arena".into(),
            message,
            hardware_id: "arena".into(),
            values: vec![
                kv("cycle", h.cycle.to_string()),
                kv("robots", robots.to_string()),
                kv("missing robots", format!("{missing:?}")),
                kv("dropped messages", h.dropped.to_string()),
                kv("resent perceptions", h.resent.to_string()),
                kv("rejoined", h.rejoined.to_string()),
                kv(GATE_PASSINGS, h.totals.passings.to_string()),
                kv(COLLISIONS, h.totals.collisions.to_string()),
            ],
        }],
    }
}

/// The keys of the swarm's totals in `/diagnostics`.
pub const GATE_PASSINGS: &str = "gate passings";
pub const COLLISIONS: &str = "collisions";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_message_decodes_from_its_topic_and_type() {
        let cfg = RunConfig::default();
        let mut samples = vec![
            Wire::new(
                Some(3),
                Payload::Perception(msg::Perception {
                    cycle: 7,
                    ir: [1, 2, 3, 4, 5, 6, 7],
                    ..Default::default()
                }),
            ),
            Wire::new(Some(3), Payload::Operation(msg::Operation::default())),
            Wire::new(Some(12), Payload::Status(Box::default())),
            Wire::new(None, Payload::Offer(Box::default())),
            Wire::new(None, Payload::Clock(std_msg::Clock::default())),
            Wire::new(None, Payload::Tf(std_msg::TFMessage::default())),
            Wire::new(None, Payload::TfStatic(std_msg::TFMessage::default())),
            Wire::new(None, Payload::Poses(std_msg::PoseArray::default())),
            Wire::new(None, Payload::Markers(std_msg::MarkerArray::default())),
            Wire::new(
                None,
                Payload::Diagnostics(diagnostics(&Health::default(), Default::default())),
            ),
            Wire::new(Some(0), Payload::Ir(std_msg::Range::default())),
            Wire::new(Some(0), Payload::CmdVel(std_msg::Twist::default())),
            Wire::new(Some(0), Payload::Events(msg::BodyEvents::default())),
            Wire::new(Some(0), Payload::Neighbours(msg::Neighbours::default())),
        ];
        assert_eq!(samples.len(), KINDS.len());
        for (i, (k, _, _)) in KINDS.iter().enumerate() {
            assert_eq!(*k as usize, i, "KINDS is in the order of Kind");
        }
        assert_eq!(samples[0].topic, "/robot_3/perception");
        assert_eq!(samples[3].topic, "/genome_offers");
        assert_eq!(samples[7].topic, "/arena/poses");
        assert_eq!(samples[0].type_name(), "evoswarm_msgs/msg/Perception");
        assert_eq!(samples[4].type_name(), "rosgraph_msgs/msg/Clock");
        for w in samples.drain(..) {
            let back = Wire::decode(&w.topic, &w.type_name(), &w.cdr()).unwrap();
            assert_eq!(back, w);
            // Each type has its schema for the recording.
            assert!(
                evoswarm_msgs::schema::ros2msg(&w.type_name()).is_some(),
                "{}",
                w.topic
            );
        }
        let e = Wire::decode(
            "/robot_3/perception",
            "rosgraph_msgs/msg/Clock",
            &[0, 1, 0, 0],
        )
        .unwrap_err();
        assert!(e.to_string().contains("not a topic of the swarm"), "{e}");
        let e = Wire::decode("/clock", "rosgraph_msgs/msg/Clock", &[0, 1, 0, 0]).unwrap_err();
        assert!(format!("{e:#}").contains("/clock"), "{e:#}");
        // The recorder's list: 3 robots' topics, then the swarm's and the arena's.
        let mut c = cfg.clone();
        c.robots = 3;
        let names: Vec<String> = topics(&c).into_iter().map(|(n, _, _)| n).collect();
        assert_eq!(names.len(), 3 * 3 + 6, "{names:?}");
        assert!(names.contains(&"/robot_2/operation".to_string()));
        assert!(!names.contains(&"/tf_static".to_string()));
    }
}
