//! The DDS side of a node: its ROS 2 context on a participant of its own (discovery bounded to
//! the configured networks, DDS Security when asked), the node, publishers and subscriptions
//! with each topic's QoS from [`crate::protocol::topics`], the DDS domain, and logging.

use crate::protocol::topics::{Topic, resolve};
use crate::ros::security;
use crate::swarm::config::{Discovery, DistributedConfig, Offers};
use anyhow::{Result, anyhow};
use ros2_client::{Context, MessageTypeName, Name, Node, NodeName, NodeOptions, QosProfile};
use std::time::Duration;

/// The QoS of a subscription.
pub fn qos(t: &Topic) -> QosProfile {
    qos_with_depth(t, t.depth)
}

/// The QoS of a publisher: a transient-local writer keeps only what a late joiner needs.
pub fn writer_qos(t: &Topic) -> QosProfile {
    match t.late_joiners {
        0 => qos(t),
        n => qos_with_depth(t, n),
    }
}

fn qos_with_depth(t: &Topic, depth: usize) -> QosProfile {
    let keep = ros2_client::qos::History::KeepLast { depth };
    let q = if t.reliable {
        QosProfile::publisher_default()
            .reliability_reliable(ros2_client::qos::WhenFull::Wait(Duration::from_millis(500)))
            .history(keep)
    } else {
        QosProfile::subscription_default()
            .reliability_best_effort()
            .history(keep)
    };
    if t.late_joiners > 0 {
        q.durability(ros2_client::qos::Durability::TransientLocal)
    } else {
        q
    }
}

/// The message type of `t` as ros2-client names it.
pub fn type_name(t: &Topic) -> MessageTypeName {
    MessageTypeName::new(t.package, t.message)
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
    who: Participant,
) -> Result<Context> {
    let mut b = rustdds::DomainParticipantBuilder::new(domain).with_entity_name(who.name());
    if let Participant::Robot(_) = who
        && d.offers == Offers::Relayed
    {
        b = b.ignoring_participants_named(Participant::ROBOTS);
    }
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

/// The context of a tool on the swarm's domain (the view, the recorder, the player, the
/// forger): DDS Security from the environment with `enclave`, announced as a
/// [`Participant::Tool`].
pub fn tool_context(domain: u16, d: &DistributedConfig, enclave: Option<&str>) -> Result<Context> {
    let secure = security::from_env(enclave)?;
    context(domain, d, secure.as_ref(), Participant::Tool)
}

/// Who a DDS participant of the swarm is, as its discovery announces it (SPDP's
/// `PID_ENTITY_NAME`). With relayed offers a robot talks to the arena and to tools only, so its
/// participant ignores every other robot's (a rustdds patch, vendor/README.md): a swarm of N
/// then runs N discovery pairs with the arena instead of N² among all.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Participant {
    Arena,
    Robot(u32),
    /// The view, the recorder, the forger, `listen`.
    Tool,
}

impl Participant {
    /// The start of every robot participant's name.
    pub const ROBOTS: &'static str = "evoswarm/robot_";

    /// The name it announces: `evoswarm/arena`, `evoswarm/robot_<i>`, `evoswarm/tool`.
    pub fn name(self) -> String {
        match self {
            Participant::Arena => "evoswarm/arena".into(),
            Participant::Robot(i) => format!("{}{i}", Participant::ROBOTS),
            Participant::Tool => "evoswarm/tool".into(),
        }
    }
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

fn topic_name(node: &Node, name: &str) -> Result<Name> {
    let full = resolve(node.namespace(), name);
    Name::parse(&full).map_err(|e| anyhow!("topic name {full}: {e:?}"))
}

/// The DDS topic of `topic` under the name `name` (the topic's own, remapped, or a robot's),
/// resolved in `node`'s namespace when relative.
fn dds_topic(node: &mut Node, topic: &Topic, name: &str) -> Result<rustdds::Topic> {
    let n = topic_name(node, name)?;
    node.create_topic(&n, type_name(topic), &qos(topic))
        .map_err(|e| anyhow!("topic {name}: {e:?}"))
}

/// A publisher on `topic`, named `name`.
pub fn publisher<M: serde::Serialize>(
    node: &mut Node,
    topic: &Topic,
    name: &str,
) -> Result<ros2_client::Publisher<M>> {
    let t = dds_topic(node, topic, name)?;
    node.create_publisher(&t, Some(writer_qos(topic)))
        .map_err(|e| anyhow!("publisher on {name}: {e:?}"))
}

/// A subscription to `topic`, named `name`.
pub fn subscription<M: 'static>(
    node: &mut Node,
    topic: &Topic,
    name: &str,
) -> Result<ros2_client::Subscription<M>> {
    let t = dds_topic(node, topic, name)?;
    node.create_subscription(&t, Some(qos(topic)))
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

/// How many other participants this participant's discovery knows with a writer on DDS topic
/// `heard_from` (whose offers this robot can hear) or with a reader on `hears_me` (who can
/// hear its own), whichever is fewer: with shared offers both are `rt/genome_offers` and the
/// count is the other robots; with relayed offers they are the robot's `offers` topic and
/// `rt/genome_offers`, and the count is 1 once the arena is known both ways (once it knows
/// this robot's endpoints in turn, which its own count says). From the discovery database, so
/// the node needs no spinner: a spinner's ROS graph reader (`ros_discovery_info`, reliable)
/// matched every other node, N² reliable pairs in a swarm of N that only its start handshake
/// used.
pub fn discovered_peers(ctx: &Context, heard_from: &str, hears_me: &str) -> usize {
    let dp = ctx.domain_participant();
    let readers: std::collections::BTreeSet<_> = dp
        .discovered_readers()
        .into_iter()
        .filter(|r| r.subscription_topic_data.topic_name() == hears_me)
        .map(|r| r.reader_proxy.remote_reader_guid.prefix)
        .collect();
    let writers: std::collections::BTreeSet<_> = dp
        .discovered_writers()
        .into_iter()
        .filter(|w| w.publication_topic_data.topic_name == heard_from)
        .map(|w| w.writer_proxy.remote_writer_guid.prefix)
        .collect();
    readers.len().min(writers.len())
}

/// The peers a robot's genome topics must have matched before it is ready
/// ([`discovered_peers`]): with shared offers every other robot, with relayed offers the arena
/// (none for a robot alone, which trades with nobody).
pub fn peers_needed(cfg: &crate::swarm::config::RunConfig) -> u32 {
    let others = cfg.robots as u32 - 1;
    match cfg.distributed.offers {
        Offers::Shared => others,
        Offers::Relayed => others.min(1),
    }
}
