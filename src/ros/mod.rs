//! The distributed swarm over ROS 2 (ros2-client + rustdds): one arena node process and one
//! robot node process per robot. This module is the shell around the same model the embedded
//! runner drives; `docs/PROTOCOL.md` is the protocol written out.
//!
//! - [`args`]: `--ros-args` (namespaces, remaps, parameters, parameter files);
//! - [`robot`]: the robot node: a [`robot_node::Brain`] behind a [`robot::Body`];
//! - [`arena`]: the arena node: the [`arena_sim::World`], the lockstep / realtime clock, the
//!   results folder;
//! - [`local`]: the same-host link (`distributed.link = "local"`): perception and operation
//!   as Unix datagrams instead of DDS samples;
//! - [`convert`]: the conversions between the model's types and the messages of `evoswarm_msgs`;
//! - [`launch`]: `evoswarm launch` (an arena and N robots as processes, in a private network
//!   namespace);
//! - here: the topics, their types and QoS, the DDS participant.
//!
//! Topics (relative names resolve in the robot's namespace, `/robot_<i>` by default):
//!
//! | topic | type | from → to |
//! |---|---|---|
//! | `/robot_<i>/perception` | `evoswarm_msgs/Perception` | arena → robot i, every cycle |
//! | `/robot_<i>/operation` | `evoswarm_msgs/Operation` | robot i → arena, every cycle |
//! | `/robot_<i>/status` | `evoswarm_msgs/RobotStatus` | robot i → arena, monitors |
//! | `/genome_offers` | `evoswarm_msgs/GenomeOffer` | robot → robots in range, every epoch |
//! | `/clock` | `rosgraph_msgs/Clock` | arena → all, every cycle |
//! | `/tf` | `tf2_msgs/TFMessage` | arena → tools: `arena` → `robot_<i>/base_link`, with the poses |
//! | `/diagnostics` | `diagnostic_msgs/DiagnosticArray` | arena → tools, every `record.interval` cycles |
//! | `/arena/poses` | `geometry_msgs/PoseArray` | arena → tools, every `viz_interval` cycles |
//! | `/arena/markers` | `visualization_msgs/MarkerArray` | arena → rviz2 / Foxglove |

pub mod arena;
pub mod args;
pub mod bench;
pub mod cli;
pub mod convert;
pub mod forge;
pub mod launch;
pub mod listen;
pub mod local;
pub mod markers;
pub mod robot;
pub mod roster;
pub mod security;
pub mod standard;
pub mod tools;
pub mod wire;

use crate::config::{Discovery, DistributedConfig};
use anyhow::{Result, anyhow};
use evoswarm_msgs as msg;
use ros2_client::{Context, MessageTypeName, Name, Node, NodeName, NodeOptions, QosProfile};
use std::time::Duration;

/// The node name of a robot process.
pub const ROBOT_NODE: &str = "robot_node";
/// The node name of the arena process.
pub const ARENA_NODE: &str = "arena_node";
/// The arena's default namespace: its tool topics are `/arena/poses` and `/arena/markers`.
pub const ARENA_NAMESPACE: &str = "/arena";

/// One topic of the protocol: its name as the code writes it (relative names resolve in the
/// node's namespace), its message type and its QoS. Publisher and subscriber both take their
/// QoS from here, so the two sides always match.
#[derive(Clone, Copy, Debug)]
pub struct Topic {
    pub name: &'static str,
    package: &'static str,
    message: &'static str,
    /// Reliable, or best effort (the lockstep protocol re-sends what is lost).
    reliable: bool,
    /// Keep-last depth.
    depth: usize,
    /// Transient-local durability: a writer keeps its newest `late_joiners` samples for readers
    /// that match later (a robot process that restarted); 0: volatile.
    late_joiners: usize,
}

impl Topic {
    /// The QoS of a subscription.
    pub fn qos(&self) -> QosProfile {
        self.qos_with_depth(self.depth)
    }

    /// The QoS of a publisher: a transient-local writer keeps only what a late joiner needs.
    pub fn writer_qos(&self) -> QosProfile {
        match self.late_joiners {
            0 => self.qos(),
            n => self.qos_with_depth(n),
        }
    }

    fn qos_with_depth(&self, depth: usize) -> QosProfile {
        let keep = ros2_client::qos::History::KeepLast { depth };
        let q = if self.reliable {
            QosProfile::publisher_default()
                .reliability_reliable(ros2_client::qos::WhenFull::Wait(Duration::from_millis(500)))
                .history(keep)
        } else {
            QosProfile::subscription_default()
                .reliability_best_effort()
                .history(keep)
        };
        if self.late_joiners > 0 {
            q.durability(ros2_client::qos::Durability::TransientLocal)
        } else {
            q
        }
    }

    /// The writer's QoS as rosbag2 (metadata version 9) writes `offered_qos_profiles`: a YAML
    /// list of one profile.
    pub fn rosbag2_qos(&self) -> String {
        let (depth, durability) = match self.late_joiners {
            0 => (self.depth, "volatile"),
            n => (n, "transient_local"),
        };
        let reliability = if self.reliable {
            "reliable"
        } else {
            "best_effort"
        };
        let inf = "\n    sec: 9223372036\n    nsec: 854775807";
        format!(
            "- history: keep_last\n  depth: {depth}\n  reliability: {reliability}\n  \
             durability: {durability}\n  deadline:{inf}\n  lifespan:{inf}\n  liveliness: \
             automatic\n  liveliness_lease_duration:{inf}\n  avoid_ros_namespace_conventions: false"
        )
    }

    pub fn type_name(&self) -> MessageTypeName {
        MessageTypeName::new(self.package, self.message)
    }
}

/// The topics (docs/PROTOCOL.md has the table with the reasons for each QoS).
pub mod topic {
    use super::Topic;
    use evoswarm_msgs::PACKAGE;

    const fn t(
        name: &'static str,
        package: &'static str,
        message: &'static str,
        reliable: bool,
        depth: usize,
    ) -> Topic {
        Topic {
            name,
            package,
            message,
            reliable,
            depth,
            late_joiners: 0,
        }
    }
    pub const PERCEPTION: Topic = t("perception", PACKAGE, "Perception", false, 64);
    pub const OPERATION: Topic = t("operation", PACKAGE, "Operation", false, 64);
    pub const STATUS: Topic = t("status", PACKAGE, "RobotStatus", true, 16);
    /// Transient local (each writer's newest 2 offers): a robot that restarted hears the offers
    /// of the epoch it rejoins in, made before it matched.
    pub const GENOME_OFFERS: Topic = Topic {
        late_joiners: 2,
        ..t("/genome_offers", PACKAGE, "GenomeOffer", true, 256)
    };
    /// rclcpp's clock QoS (`rclcpp::ClockQoS`: best effort, keep last 1).
    pub const CLOCK: Topic = t("/clock", "rosgraph_msgs", "Clock", false, 1);
    /// tf2's broadcaster QoS (reliable, keep last 100).
    pub const TF: Topic = t("/tf", "tf2_msgs", "TFMessage", true, 100);
    /// tf2's static broadcaster QoS (reliable, transient local, keep last 1): the standard
    /// body's IR frames, once.
    pub const TF_STATIC: Topic = Topic {
        late_joiners: 1,
        ..t("/tf_static", "tf2_msgs", "TFMessage", true, 1)
    };
    /// rclcpp's default QoS (reliable, keep last 10), as diagnostic_updater publishes.
    pub const DIAGNOSTICS: Topic = t(
        "/diagnostics",
        "diagnostic_msgs",
        "DiagnosticArray",
        true,
        10,
    );
    /// The standard-interface body (`distributed.link = "standard"`). The IR readings: seven
    /// `sensor_msgs/Range` per cycle on one topic, told apart by frame id; best effort as
    /// rclcpp's sensor-data QoS, two cycles deep.
    pub const IR: Topic = t("ir", "sensor_msgs", "Range", false, 14);
    /// What the robot drives: reliable (a driver's default-QoS subscription matches it).
    pub const CMD_VEL: Topic = t("cmd_vel", "geometry_msgs", "Twist", true, 10);
    /// Crashes and gate passings: reliable, they count in the fitness.
    pub const EVENTS: Topic = t("events", PACKAGE, "BodyEvents", true, 16);
    pub const NEIGHBOURS: Topic = t("neighbours", PACKAGE, "Neighbours", true, 4);
    pub const POSES: Topic = t("poses", "geometry_msgs", "PoseArray", true, 1);
    pub const MARKERS: Topic = t("markers", "visualization_msgs", "MarkerArray", true, 1);
}

/// The namespace of robot `i`.
pub fn robot_namespace(i: u32) -> String {
    format!("/robot_{i}")
}

/// The DDS domain: `ROS_DOMAIN_ID` as ROS 2 defines it (0..=232; unset or empty: 0).
pub fn domain_id_from_env() -> Result<u16> {
    match std::env::var("ROS_DOMAIN_ID") {
        Ok(v) if !v.trim().is_empty() => v
            .trim()
            .parse::<u16>()
            .ok()
            .filter(|d| *d <= 232)
            .ok_or_else(|| anyhow!("ROS_DOMAIN_ID = {v:?} is out of range (allowed: 0..=232)")),
        _ => Ok(0),
    }
}

/// The DDS domain: `given` (a `--domain-id`), else `ROS_DOMAIN_ID` ([`domain_id_from_env`]).
pub fn domain_id(given: Option<u16>) -> Result<u16> {
    match given {
        Some(d) => Ok(d),
        None => domain_id_from_env(),
    }
}

/// A ROS 2 context on its own DDS participant in `domain` (`d.discovery`): only on 127.0.0.1, or
/// on this host's interfaces in `d.networks` (every interface when it is empty); with DDS
/// Security when `secure` says so ([`security::from_env`]).
pub fn context(
    domain: u16,
    d: &DistributedConfig,
    secure: Option<&security::Secure>,
) -> Result<Context> {
    let mut b = rustdds::DomainParticipantBuilder::new(domain);
    match d.discovery {
        Discovery::Localhost => {
            b = b.with_only_networks([std::net::IpAddr::from([127, 0, 0, 1])]);
        }
        Discovery::Subnet => {
            let nets = d.networks()?;
            if !nets.is_empty() {
                b = b.with_only_networks(interfaces_in(&nets)?);
            }
        }
    }
    if let Some(s) = secure {
        b = security::builder(b, s);
    }
    let dp = b.build().map_err(|e| {
        let how = match secure {
            Some(s) => format!(" with enclave {} ({})", s.enclave, s.dir.display()),
            None => String::new(),
        };
        anyhow!("creating the DDS participant in domain {domain}{how}: {e:?}")
    })?;
    Context::from_domain_participant(dp).map_err(|e| anyhow!("creating the ROS 2 context: {e:?}"))
}

/// This host's interface addresses that lie in one of `nets`; none is an error that names
/// them and the addresses the host has.
fn interfaces_in(nets: &[ipnet::IpNet]) -> Result<Vec<std::net::IpAddr>> {
    let mut all = Vec::new();
    for ifa in nix::ifaddrs::getifaddrs().map_err(|e| anyhow!("listing interfaces: {e}"))? {
        let Some(a) = ifa.address else { continue };
        let ip = match (a.as_sockaddr_in(), a.as_sockaddr_in6()) {
            (Some(v4), _) => std::net::IpAddr::V4(v4.ip()),
            (_, Some(v6)) => std::net::IpAddr::V6(v6.ip()),
            _ => continue,
        };
        all.push(ip);
    }
    let inside: Vec<_> = all
        .iter()
        .copied()
        .filter(|ip| nets.iter().any(|n| n.contains(ip)))
        .collect();
    if inside.is_empty() {
        let nets: Vec<String> = nets.iter().map(|n| n.to_string()).collect();
        anyhow::bail!(
            "distributed.networks = {nets:?}: this host has no interface in them (its \
             addresses: {all:?})"
        );
    }
    Ok(inside)
}

/// A node `name` in namespace `ns`.
pub fn node(ctx: &Context, ns: &str, name: &str) -> Result<Node> {
    let nn = NodeName::new(ns, name).map_err(|e| anyhow!("node name {ns}/{name}: {e:?}"))?;
    ctx.new_node(
        nn,
        NodeOptions::new()
            .enable_rosout(false)
            .start_parameter_services(false),
    )
    .map_err(|e| anyhow!("creating node {ns}/{name}: {e:?}"))
}

/// The fully qualified name of topic `name` for a node in namespace `ns`. (ros2-client resolves a
/// relative name in the root namespace to `rt//name`, which no other DDS implementation
/// matches, so names are resolved here.)
pub fn resolve(ns: &str, name: &str) -> String {
    if name.starts_with('/') {
        name.to_string()
    } else {
        format!("{}/{name}", ns.trim_end_matches('/'))
    }
}

fn topic_name(node: &Node, name: &str) -> Result<Name> {
    let full = resolve(node.namespace(), name);
    Name::parse(&full).map_err(|e| anyhow!("topic name {full}: {e:?}"))
}

/// The DDS topic of `topic` under the name `name` (the topic's own, remapped, or a robot's),
/// resolved in `node`'s namespace when relative.
fn dds_topic(node: &mut Node, topic: &Topic, name: &str) -> Result<rustdds::Topic> {
    let n = topic_name(node, name)?;
    node.create_topic(&n, topic.type_name(), &topic.qos())
        .map_err(|e| anyhow!("topic {name}: {e:?}"))
}

/// A publisher on `topic`, named `name`.
pub fn publisher<M: serde::Serialize>(
    node: &mut Node,
    topic: &Topic,
    name: &str,
) -> Result<ros2_client::Publisher<M>> {
    let t = dds_topic(node, topic, name)?;
    node.create_publisher(&t, Some(topic.writer_qos()))
        .map_err(|e| anyhow!("publisher on {name}: {e:?}"))
}

/// A subscription to `topic`, named `name`.
pub fn subscription<M: 'static>(
    node: &mut Node,
    topic: &Topic,
    name: &str,
) -> Result<ros2_client::Subscription<M>> {
    let t = dds_topic(node, topic, name)?;
    node.create_subscription(&t, Some(topic.qos()))
        .map_err(|e| anyhow!("subscription to {name}: {e:?}"))
}

/// Logging for the node binaries: `RUST_LOG` if set, else warnings, with rustdds's per-datagram
/// size warnings (every genome offer is over 1,500 bytes) and its discovery chatter at `error`.
pub fn init_logging(level: Option<&str>) {
    let default = format!(
        "{},rustdds=error,rustdds::discovery::discovery_db=off,rustdds::dds::pubsub=off,ros2_client=error,ros2_client::node=off",
        level.unwrap_or("warn").to_lowercase()
    );
    let env = env_logger::Env::default().default_filter_or(default);
    let _ = env_logger::Builder::from_env(env)
        .format_timestamp_millis()
        .try_init();
}

/// Waits (polling every 20 ms, up to `timeout`) until `ready()`; whether it became true.
pub async fn wait_until(timeout: Duration, mut ready: impl FnMut() -> bool) -> bool {
    let end = tokio::time::Instant::now() + timeout;
    loop {
        if ready() {
            return true;
        }
        if tokio::time::Instant::now() >= end {
            return false;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// The DDS topic name of ROS name `name` resolved in `namespace` (`rt/genome_offers`).
pub fn dds_name(namespace: &str, name: &str) -> String {
    format!("rt{}", resolve(namespace, name))
}

/// How many other participants this participant's discovery knows with a reader on DDS topic
/// `dds_topic`, or with a writer there, whichever is fewer: the robots whose genome offers this
/// robot can hear and that can hear its own (once each of them knows this robot's endpoints in
/// turn, which its own count says). From the discovery database, so the node needs no spinner:
/// a spinner's ROS graph reader (`ros_discovery_info`, reliable) matched every other node, N²
/// reliable pairs in a swarm of N that only its start handshake used.
pub fn discovered_peers(ctx: &Context, dds_topic: &str) -> usize {
    let dp = ctx.domain_participant();
    let readers: std::collections::BTreeSet<_> = dp
        .discovered_readers()
        .into_iter()
        .filter(|r| r.subscription_topic_data.topic_name() == dds_topic)
        .map(|r| r.reader_proxy.remote_reader_guid.prefix)
        .collect();
    let writers: std::collections::BTreeSet<_> = dp
        .discovered_writers()
        .into_iter()
        .filter(|w| w.publication_topic_data.topic_name == dds_topic)
        .map(|w| w.writer_proxy.remote_writer_guid.prefix)
        .collect();
    readers.len().min(writers.len())
}

#[cfg(test)]
mod tests {
    /// The shipped rviz2 configuration shows what the arena publishes: its fixed frame, and
    /// each display's topic with the publisher's reliability.
    #[test]
    fn the_rviz_config_shows_the_arena_topics() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/launch_scripts/swarm.rviz");
        let text = std::fs::read_to_string(path).unwrap();
        let v: serde_yaml_ng::Value = serde_yaml_ng::from_str(&text).unwrap();
        let m = &v["Visualization Manager"];
        assert_eq!(m["Global Options"]["Fixed Frame"], super::markers::FRAME);
        let ours = |t: &super::Topic| super::resolve(super::ARENA_NAMESPACE, t.name);
        let mut shown = Vec::new();
        for d in m["Displays"].as_sequence().unwrap() {
            let Some(topic) = d["Topic"]["Value"].as_str() else {
                continue;
            };
            let t = [super::topic::POSES, super::topic::MARKERS]
                .into_iter()
                .find(|t| ours(t) == topic)
                .unwrap_or_else(|| panic!("{topic}: not a topic of the arena"));
            let reliable = d["Topic"]["Reliability Policy"] == "Reliable";
            assert_eq!(reliable, t.reliable, "{topic}");
            shown.push(topic.to_string());
        }
        assert_eq!(shown, ["/arena/markers", "/arena/poses"]);
    }

    #[test]
    fn names_resolve_like_ros() {
        assert_eq!(super::resolve("/", "poses"), "/poses");
        assert_eq!(
            super::resolve("/robot_3", "perception"),
            "/robot_3/perception"
        );
        assert_eq!(
            super::resolve("/robot_3", "/genome_offers"),
            "/genome_offers"
        );
        assert_eq!(super::resolve("/a/b/", "x"), "/a/b/x");
    }
}
