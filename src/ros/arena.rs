//! The arena node: the Jasmine world of `arena_sim` for N robot processes. It simulates bodies
//! and tells each robot what its sensors and its communication range would tell a real robot;
//! it selects and mutates nothing. It writes the same results folder as `evoswarm run`, from
//! the robots' status reports.
//!
//! One lockstep cycle `t`:
//!
//! ```text
//! for every robot i: publish perception t (report of step t−1; on epochs the k nearest
//!                    robots that are not missing)
//! wait until every robot that is not missing has sent operation t (and status t when one
//!   is due); re-send perception t to the silent ones after the adaptive `Rto` (doubled at
//!   each re-send of the cycle); after timeout_s a
//!   silent robot is missing: it keeps still from now on and nobody waits for it, until
//!   it answers again
//! world.step(operations in robot-id order)      then /clock, poses and markers, the recorder
//! ```
//!
//! Realtime: the same, except that the step comes every `period_ms` whatever has arrived (a
//! robot without a new operation keeps still), so a slow robot acts late, as on a real field.
//!
//! Encounter selection: after the operations are in, the robots whose operation says they
//! offered are passed on to the robots that have them among their k nearest, in the next
//! perception (`heard`; [`crate::swarm::contract::listen`], as the embedded runner does).
//!
//! Start: the arena waits (start_timeout_s) until every robot has reported status 0 (its genome
//! topic matched with all others); with fewer than `ready_share` of them ready it ends the robots
//! and fails, naming the others. End: after the last cycle's statuses, perception 0 tells the
//! robots to exit.
//!
//! The parts, each readable alone: `Topics` (every endpoint, the inbox of what robots send, the
//! tool topics), `wait_ready` (the start handshake), `perceptions` (what each robot is told),
//! `Clock` (lockstep and realtime as two strategies behind `gather` and `settle`), and the
//! roster of per-robot slots ([`crate::ros::roster`]) that the view owns and the recorder
//! reads. `run` puts them together in the order above.

use crate::protocol::convert;
use crate::protocol::topics::topic;
use crate::protocol::wire;
use crate::results::progress::Progress;
use crate::results::record::Recorder;
use crate::results::record::Summary;

use crate::ros::local;
use crate::ros::relay::Relay;
use crate::ros::roster::{Incoming, Roster};
use crate::swarm::checkpoint::Checkpoint;
use crate::swarm::config;
use crate::swarm::config::RunConfig;
use crate::swarm::contract::Arena;
use crate::swarm::contract::Execution;
use crate::swarm::contract::Observer;
use crate::swarm::contract::Side;
use crate::swarm::contract::SwarmView;
use anyhow::{Result, anyhow, bail};
use arena_sim::Action;
use evoswarm_msgs::{self as msg, standard as std_msg};
use futures::stream::{LocalBoxStream, SelectAll};
use futures::{FutureExt, StreamExt};
use robot_node::{Genome, Status};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// The lockstep re-send timer: the time a robot takes to answer its perception, measured, and
/// a re-send timeout adapted to it, as TCP's retransmission timer does (RFC 6298: smoothed
/// round trip `srtt`, its variation `rttvar`; only answers to a perception sent once are
/// measured (Karn); within a cycle the first [`Rto::PATIENT`] re-sends keep the timeout, each
/// later one doubles it, at most [`Rto::DOUBLINGS`] times), kept within [`Rto::MIN`] and
/// [`Rto::MAX`]. Measured per robot, not per cycle: under
/// heavy loss hardly a cycle goes without a re-send, and a per-cycle measure would never learn.
#[derive(Clone, Debug, Default)]
pub struct Rto {
    srtt: Option<Duration>,
    rttvar: Duration,
}

impl Rto {
    /// Below this a re-send only adds traffic (tokio's timer ticks every millisecond anyway,
    /// so a timeout below 1 ms waits until the next tick).
    pub const MIN: Duration = Duration::from_micros(500);
    /// The fixed re-send interval before issue 12, now the ceiling.
    pub const MAX: Duration = Duration::from_millis(200);
    /// The timeout is `srtt + K · rttvar` (RFC 6298: 4; see `timeout`).
    pub const K: u32 = 4;
    /// Re-sends within a cycle at the base timeout before it doubles: a lost datagram is not
    /// congestion, and waiting longer only costs (measured with a temporary switch, not in the
    /// tree: with doubling from the first re-send 248 cycles/s at 10 % loss, without 374).
    pub const PATIENT: u32 = 2;
    /// At most this many doublings (a robot that is slow, not deaf, is asked every 8 · base).
    pub const DOUBLINGS: u32 = 3;

    /// A cycle answered in `rtt` without a re-send.
    pub fn sample(&mut self, rtt: Duration) {
        match self.srtt {
            None => {
                self.srtt = Some(rtt);
                self.rttvar = rtt / 2;
            }
            Some(s) => {
                self.rttvar = (self.rttvar * 3 + s.abs_diff(rtt)) / 4;
                self.srtt = Some((s * 7 + rtt) / 8);
            }
        }
    }

    /// The timeout after the `resends`-th re-send of a cycle (0: before the first).
    pub fn timeout(&self, resends: u32) -> Duration {
        let base = match self.srtt {
            // Before any measurement: the ceiling (RFC 6298's 1 s is far above any cycle here).
            None => Self::MAX,
            Some(s) => s + self.rttvar * Self::K,
        };
        let doublings = resends.saturating_sub(Self::PATIENT).min(Self::DOUBLINGS);
        (base.clamp(Self::MIN, Self::MAX) * 2u32.pow(doublings)).min(Self::MAX)
    }
}

/// The arena's run.
#[derive(Clone, Debug)]
pub struct ArenaOptions {
    pub config: RunConfig,
    pub out: PathBuf,
    pub quiet: bool,
    pub domain: u16,
    pub namespace: String,
    pub names: crate::ros::args::RosArgs,
    /// Continue the run in `out` from its newest checkpoint.
    pub resume: bool,
}

/// The swarm as the arena knows it: its own world, the robots' last status reports.
struct View {
    arena: Arena,
    /// Every robot's newest operation and status, and whether it is waited for.
    roster: Roster,
    /// Per robot, its genome and status at the start (from `swarm::new_brains`, so `start.*`
    /// counts): what the records show of a robot that never reported.
    start: Vec<(Genome, Status)>,
    /// Encounter selection: by robot, the robots in range whose offers of the last cycle it
    /// hears (sent in its next perception; [`crate::swarm::contract::listen`]).
    heard: Vec<Vec<u32>>,
    /// Relayed offers (`distributed.offers = "relayed"`): who hears whom.
    relay: Option<Relay>,
}

impl View {
    /// Encounter selection, after cycle `t`'s operations are in and before the world moves:
    /// who hears whom in the next cycle, as the embedded runner computes it. Returns whether
    /// anybody offered.
    fn listen(&mut self) -> bool {
        let offered = self.roster.take_offered();
        let k = self.arena.cfg.arena.neighbours;
        crate::swarm::contract::listen(&self.arena.world, k, &offered, &mut self.heard);
        offered.contains(&true)
    }
}

impl SwarmView for View {
    fn arena(&self) -> &Arena {
        &self.arena
    }
    fn status(&self, i: usize) -> Status {
        self.roster.slots[i]
            .report
            .as_ref()
            .map_or(self.start[i].1, |r| r.status)
    }
    fn fitness_sum(&self, i: usize) -> f64 {
        self.roster.slots[i]
            .report
            .as_ref()
            .map_or(0.0, |r| r.fitness_sum)
    }
    fn genome(&self, i: usize) -> &Genome {
        self.roster.slots[i]
            .report
            .as_ref()
            .map_or(&self.start[i].0, |r| &r.genome)
    }
    fn side(&self) -> Side {
        Side::Distributed {
            roster: self.roster.snapshot(),
            heard: self.heard.clone(),
        }
    }
    fn missing(&self) -> usize {
        self.roster.slots.iter().filter(|s| s.missing).count()
    }
}

/// How the arena reaches one robot's body (`distributed.link`). (One per robot, made once:
/// the variants' sizes do not matter.)
#[allow(clippy::large_enum_variant)]
enum Body {
    /// `"dds"`: the perception and operation topics.
    Topics {
        perception: crate::ros::bus::Publisher<msg::Perception>,
        operation: crate::ros::bus::Subscription<msg::Operation>,
    },
    /// `"local"`: datagrams to the robot's receiving address (the operations come on the
    /// receivers of [`Topics::inbox`]); the perception topic every `viz_interval` cycles.
    Local {
        to: std::os::unix::net::SocketAddr,
        perception: crate::ros::bus::Publisher<msg::Perception>,
    },
    /// `"standard"`: what a robot driver speaks ([`crate::ros::standard`]).
    Standard {
        ir: crate::ros::bus::Publisher<std_msg::Range>,
        events: crate::ros::bus::Publisher<msg::BodyEvents>,
        neighbours: crate::ros::bus::Publisher<msg::Neighbours>,
        cmd_vel: crate::ros::bus::Subscription<std_msg::Twist>,
    },
}

/// One robot's endpoints at the arena.
struct Link {
    body: Body,
    status: crate::ros::bus::Subscription<msg::RobotStatus>,
    /// Relayed offers: the offers this robot hears.
    offers: Option<crate::ros::bus::Publisher<msg::GenomeOffer>>,
}

impl Link {
    /// Robot `i`'s endpoints; with the local link (`domain` names its addresses), also the
    /// receiving address of its operations, added to `receivers`.
    async fn open(
        node: &mut crate::ros::bus::Node,
        cfg: &RunConfig,
        i: u32,
        domain: u16,
        receivers: &mut Vec<local::Receiver>,
    ) -> Result<Link> {
        let name = |t: &crate::protocol::topics::Topic| {
            crate::protocol::topics::resolve(&crate::protocol::topics::robot_namespace(i), t.name)
        };
        let (p, o, s) = (&topic::PERCEPTION, &topic::OPERATION, &topic::STATUS);
        let body = match cfg.distributed.link {
            config::Link::Dds => Body::Topics {
                perception: node.publisher(p, &name(p)).await?,
                operation: node.subscription(o, &name(o)).await?,
            },
            config::Link::Local => {
                let at = local::address(domain, i, local::End::Operation);
                receivers.push(local::Receiver::bind(&at, domain, i)?);
                Body::Local {
                    to: local::address(domain, i, local::End::Perception),
                    perception: node.publisher(p, &name(p)).await?,
                }
            }
            config::Link::Standard => {
                let (ir, ev) = (&topic::IR, &topic::EVENTS);
                let (nb, cv) = (&topic::NEIGHBOURS, &topic::CMD_VEL);
                Body::Standard {
                    ir: node.publisher(ir, &name(ir)).await?,
                    events: node.publisher(ev, &name(ev)).await?,
                    neighbours: node.publisher(nb, &name(nb)).await?,
                    cmd_vel: node.subscription(cv, &name(cv)).await?,
                }
            }
        };
        let of = &topic::OFFERS;
        Ok(Link {
            body,
            status: node.subscription(s, &name(s)).await?,
            offers: match cfg.distributed.offers {
                config::Offers::Relayed => Some(node.publisher(of, &name(of)).await?),
                config::Offers::Shared => None,
            },
        })
    }
}

/// Every topic of the arena: each robot's link, and the swarm-wide tool topics.
struct Topics {
    links: Vec<Link>,
    /// Relayed offers: every robot's own offers, on `/genome_offers`.
    offers_in: Option<crate::ros::bus::Subscription<msg::GenomeOffer>>,
    /// The local link's sending socket (`link = "local"`).
    sender: Option<local::Sender>,
    /// The cycle period, s (`link = "standard"`: a twist's velocities over one cycle), and the
    /// sensors' distance from the centre, mm (its ranges).
    period_s: f64,
    sensor_radius: f64,
    /// `distributed.viz_interval`: cycles between the tool topics' messages, and with the local
    /// link between perceptions on their topics.
    viz_interval: u64,
    clock: crate::ros::bus::Publisher<std_msg::Clock>,
    poses: crate::ros::bus::Publisher<std_msg::PoseArray>,
    markers: crate::ros::bus::Publisher<std_msg::MarkerArray>,
    tf: crate::ros::bus::Publisher<std_msg::TFMessage>,
    diagnostics: crate::ros::bus::Publisher<std_msg::DiagnosticArray>,
    /// `link = "standard"`: the IR frames' writer, kept for late joiners.
    _tf_static: Option<crate::ros::bus::Publisher<std_msg::TFMessage>>,
}

/// Everything the robots send, as one stream.
type Inbox<'a> = SelectAll<LocalBoxStream<'a, Incoming>>;

impl Topics {
    /// The arena's endpoints for `n` robots; with the local link (`domain` names its
    /// addresses), also the receiving addresses of the robots' operations, for [`Topics::inbox`].
    async fn open(
        node: &mut crate::ros::bus::Node,
        cfg: &RunConfig,
        names: &crate::ros::args::RosArgs,
        domain: u16,
    ) -> Result<(Topics, Vec<local::Receiver>)> {
        let d = &cfg.distributed;
        let relayed = d.offers == config::Offers::Relayed;
        let mut receivers = Vec::new();
        let mut links = Vec::with_capacity(cfg.robots);
        for i in 0..cfg.robots as u32 {
            links.push(Link::open(node, cfg, i, domain, &mut receivers).await?);
        }
        let go = &topic::GENOME_OFFERS;
        let offers_in = match relayed {
            true => Some(node.subscription(go, names.remap(go.name)).await?),
            false => None,
        };
        let (c, p, m) = (&topic::CLOCK, &topic::POSES, &topic::MARKERS);
        let (tf, diag) = (&topic::TF, &topic::DIAGNOSTICS);
        // The standard body's IR frames, once (transient local: a later tool still gets them).
        let tf_static = match d.link {
            config::Link::Standard => {
                let ts = &topic::TF_STATIC;
                let p = node.publisher(ts, names.remap(ts.name)).await?;
                if let Err(e) = p.publish(crate::ros::standard::ir_frames(cfg.robots)) {
                    log::warn!("publishing /tf_static: {e:?}");
                }
                Some(p)
            }
            _ => None,
        };
        let topics = Topics {
            _tf_static: tf_static,
            links,
            offers_in,
            sender: (d.link == config::Link::Local)
                .then(local::Sender::new)
                .transpose()?,
            period_s: d.period_ms / 1000.0,
            sensor_radius: cfg.arena.sensor_radius,
            viz_interval: d.viz_interval,
            clock: node.publisher(c, names.remap(c.name)).await?,
            poses: node.publisher(p, names.remap(p.name)).await?,
            markers: node.publisher(m, names.remap(m.name)).await?,
            tf: node.publisher(tf, names.remap(tf.name)).await?,
            diagnostics: node.publisher(diag, names.remap(diag.name)).await?,
        };
        Ok((topics, receivers))
    }

    /// Sends perception `p` to robot `i`: on its topic, or on the local link (and then on its
    /// topic too every `viz_interval` cycles, for tools), or as standard messages (the seven
    /// ranges; events and neighbours when there are any; nothing for the end of the run, after
    /// which a standard body ends by itself). A lost one is re-sent by the clock.
    fn send(&self, i: usize, p: &msg::Perception) {
        match &self.links[i].body {
            Body::Topics { perception, .. } => {
                let _ = perception.publish(p.clone());
            }
            Body::Local { to, perception } => {
                if let Some(tx) = &self.sender
                    && let Err(e) = tx.send(to, p)
                {
                    log::warn!("robot {i}: {e:#}");
                }
                if self.viz_interval > 0 && p.cycle.is_multiple_of(self.viz_interval) {
                    let _ = perception.publish(p.clone());
                }
            }
            Body::Standard {
                ir,
                events,
                neighbours,
                ..
            } if p.cycle > 0 => {
                let stamp = p.header.stamp;
                for r in crate::ros::standard::ranges(i, &p.ir, stamp, self.sensor_radius) {
                    let _ = ir.publish(r);
                }
                let header = p.header.clone();
                if p.collisions > 0 || p.gate_passings > 0 {
                    let m = msg::BodyEvents {
                        header: header.clone(),
                        collisions: p.collisions,
                        gate_passings: p.gate_passings,
                    };
                    if let Err(e) = events.publish(m) {
                        log::warn!("robot {i}: publishing events: {e:?}");
                    }
                }
                let near = if p.neighbours.is_empty() {
                    &p.heard
                } else {
                    &p.neighbours
                };
                if !near.is_empty() {
                    let m = msg::Neighbours {
                        header,
                        robots: near.clone(),
                    };
                    let _ = neighbours.publish(m);
                }
            }
            Body::Standard { .. } => {}
        }
    }

    /// Passes offer `m` on to robot `i` (relayed offers). A lost one is the writer's to send
    /// again (reliable).
    fn relay(&self, i: u32, m: &msg::GenomeOffer) {
        if let Some(Some(p)) = self.links.get(i as usize).map(|l| &l.offers)
            && let Err(e) = p.publish(m.clone())
        {
            log::warn!("robot {i}: passing on robot {}'s offer: {e:?}", m.robot);
        }
    }

    /// The robots' operations (from their topics, or from `local`: the local link's receivers,
    /// by robot) and statuses as they arrive; undecodable ones as `Malformed`, and so, in a
    /// secure swarm (`binding`), is whatever robot `i`'s certificate did not write on robot
    /// `i`'s topics.
    fn inbox(
        &self,
        local: Vec<local::Receiver>,
        binding: &crate::ros::security::Binding,
    ) -> Inbox<'_> {
        let mut inbox: Inbox<'_> = SelectAll::new();
        if let Some(offers) = &self.offers_in {
            inbox.push(offer_stream(offers));
        }
        for (i, rx) in local.into_iter().enumerate() {
            inbox.push(
                rx.into_stream::<msg::Operation>()
                    .map(move |r| match r {
                        Ok(m) => Incoming::Op(i, m),
                        Err(e) => Incoming::Malformed(i, format!("operation: {e:#}")),
                    })
                    .boxed_local(),
            );
        }
        let period_s = self.period_s;
        for (i, l) in self.links.iter().enumerate() {
            let own = binding.of(i as u32);
            let forged = move |what: &str| {
                Incoming::Malformed(
                    i,
                    format!("{what} on robot {i}'s topic from a writer without its certificate"),
                )
            };
            match &l.body {
                Body::Topics { operation, .. } => inbox.push(
                    operation
                        .async_stream()
                        .map(move |r| match r {
                            Ok((_, info)) if !own.allows(&info.publisher_gid()) => {
                                forged("an operation")
                            }
                            Ok((m, _)) => Incoming::Op(i, m),
                            Err(e) => Incoming::Malformed(i, format!("operation: {e:?}")),
                        })
                        .boxed_local(),
                ),
                Body::Standard { cmd_vel, .. } => inbox.push(
                    cmd_vel
                        .async_stream()
                        .map(move |r| {
                            let op = r.map_err(|e| anyhow!("cmd_vel: {e:?}")).and_then(|(t, info)| {
                                if !own.allows(&info.publisher_gid()) {
                                    bail!("a twist on robot {i}'s cmd_vel from a writer without its certificate");
                                }
                                crate::ros::standard::operation_of_twist(i as u32, &t, period_s)
                            });
                            match op {
                                Ok(op) => Incoming::Drive(i, op),
                                Err(e) => Incoming::Malformed(i, format!("{e:#}")),
                            }
                        })
                        .boxed_local(),
                ),
                Body::Local { .. } => {}
            }
            inbox.push(
                l.status
                    .async_stream()
                    .map(move |r| match r {
                        Ok((_, info)) if !own.allows(&info.publisher_gid()) => forged("a status"),
                        Ok((m, _)) => Incoming::Status(i, Box::new(m)),
                        Err(e) => Incoming::Malformed(i, format!("status: {e:?}")),
                    })
                    .boxed_local(),
            );
        }
        inbox
    }

    /// The tool topics after a cycle, on their schedule ([`wire::Tools`]).
    fn publish_tools(&self, view: &View, stamp: msg::Time) {
        let tools = wire::Tools::of(view, || health(view), self.viz_interval, stamp);
        let _ = self.clock.publish(tools.clock);
        if let Some(d) = tools.diagnostics
            && let Err(e) = self.diagnostics.publish(d)
        {
            log::warn!("publishing diagnostics: {e:?}");
        }
        if let Some((tf, poses, markers)) = tools.frames {
            if let Err(e) = self.tf.publish(tf) {
                log::warn!("publishing /tf: {e:?}");
            }
            if let Err(e) = self.poses.publish(poses) {
                log::warn!("publishing poses: {e:?}");
            }
            if let Err(e) = self.markers.publish(markers) {
                log::warn!("publishing markers: {e:?}");
            }
        }
    }
}

/// The offers on `/genome_offers` as they arrive, with their writers (relayed offers).
fn offer_stream(
    offers: &crate::ros::bus::Subscription<msg::GenomeOffer>,
) -> LocalBoxStream<'_, Incoming> {
    offers
        .async_stream()
        .map(|r| match r {
            Ok((m, info)) => Incoming::Offer(Box::new(m), info.publisher_gid()),
            Err(e) => Incoming::BadOffer(format!("an undecodable one: {e:?}")),
        })
        .boxed_local()
}

/// Takes one message that arrived during cycle `t`: an offer goes to the relay, which passes it
/// on to the robots in its sender's range (one it refuses is counted and dropped by the roster,
/// as `BadOffer`); anything else to the roster. Returns the robot whose topic it came on
/// (`None`: an offer).
fn take(view: &mut View, topics: &Topics, m: Incoming, t: u64) -> Option<usize> {
    let robot = m.robot();
    // Offers come only with relayed offers (`Topics::offers_in`), where the relay exists.
    let m = match (m, &mut view.relay) {
        (Incoming::Offer(offer, gid), Some(relay)) => {
            let lockstep = view.arena.cfg.distributed.clock == config::ClockMode::Lockstep;
            let send = |i, o: &msg::GenomeOffer| topics.relay(i, o);
            match relay.take(*offer, &gid, lockstep.then_some(t), send) {
                Ok(()) => return None,
                Err(why) => Incoming::BadOffer(why),
            }
        }
        (m, _) => m,
    };
    view.roster.take(m, t);
    robot
}

/// Relayed offers, as perceptions `sent` went out: epoch `Some(t)`, its offers to the robots
/// that list their senders among their neighbours; `None` (the standard link's encounters),
/// whatever the robots in range offer ([`Relay::deliver`]).
fn deliver_sent(view: &mut View, topics: &Topics, sent: &[msg::Perception], epoch: Option<u64>) {
    if let Some(relay) = &mut view.relay {
        let hears = sent.iter().map(|p| match epoch {
            Some(_) => p.neighbours.as_slice(),
            None => p.heard.as_slice(),
        });
        relay.deliver(hears, |_| epoch, |i, o| topics.relay(i, o));
    }
}

/// Relayed offers, encounter selection: the offers said in this cycle to the robots that hear
/// them in the next ([`View::heard`], each sender's offer of the cycle it listed).
fn deliver_heard(view: &mut View, topics: &Topics) {
    let View {
        relay,
        roster,
        heard,
        ..
    } = view;
    if let Some(relay) = relay {
        let hears = heard.iter().map(Vec::as_slice);
        let wanted = |j: usize| Some(roster.slots[j].offer_listed);
        relay.deliver(hears, wanted, |i, o| topics.relay(i, o));
    }
}

/// The start: the relay (relayed offers), then the handshake ([`wait_ready`]), checked
/// ([`check_start`]; a failed start ends the robots). Returns the seconds it took.
async fn start_up(
    inbox: &mut Inbox<'_>,
    topics: &Topics,
    view: &mut View,
    binding: &crate::ros::security::Binding,
    quiet: bool,
) -> Result<f64> {
    let cfg = view.arena.cfg.clone();
    let d = &cfg.distributed;
    if d.offers == config::Offers::Relayed {
        view.relay = Some(Relay::new(cfg.robots, &cfg.brain, binding.clone()));
        // Resumed in encounters: the hearers of the checkpoint's cycle, for the offers the
        // robots say again as they come back.
        deliver_heard(view, topics);
    }
    let after = view.arena.cycle;
    let start_timeout = Duration::from_secs_f64(d.start_timeout_s);
    let startup_s = wait_ready(inbox, topics, view, after, start_timeout, quiet).await;
    if let Err(e) = check_start(view, d, after, startup_s, quiet) {
        end_of_run(topics).await;
        return Err(e);
    }
    Ok(startup_s)
}

/// The start handshake: waits up to `timeout` until every robot has reported its handshake
/// for continuing after cycle `after` (0 at the start, the checkpoint's cycle on a resume) and
/// has matched every other robot's genome topic; robots not ready by then are missing.
/// Returns the seconds it took.
async fn wait_ready(
    inbox: &mut Inbox<'_>,
    topics: &Topics,
    view: &mut View,
    after: u64,
    timeout: Duration,
    quiet: bool,
) -> f64 {
    let t0 = Instant::now();
    let deadline = tokio::time::Instant::now() + timeout;
    let mut said = t0;
    let needed = crate::ros::node::peers_needed(&view.arena.cfg);
    while !view.roster.all_ready(after, needed) {
        match tokio::time::timeout_at(deadline, inbox.next()).await {
            Ok(Some(m)) => _ = take(view, topics, m, after),
            Ok(None) | Err(_) => break,
        }
        // How discovery goes (`RUST_LOG=evoswarm=debug`): ready robots and the genome topic's
        // matches they report, every second.
        if said.elapsed() >= Duration::from_secs(1) {
            said = Instant::now();
            let slots = &view.roster.slots;
            let ready = (0..slots.len())
                .filter(|&i| view.roster.ready(i, after))
                .count();
            let heard = slots.iter().filter(|s| s.handshake.is_some()).count();
            let short: Vec<(usize, u32)> = (0..slots.len())
                .filter(|&i| slots[i].handshake.is_some() && slots[i].peers < needed)
                .map(|i| (i, slots[i].peers))
                .take(10)
                .collect();
            let unheard: Vec<usize> = (0..slots.len())
                .filter(|&i| slots[i].handshake.is_none())
                .take(10)
                .collect();
            log::debug!(
                "start after {:.1} s: {ready} of {} robots ready, {heard} heard (not heard: \
                 {unheard:?}…); robots that know fewer than {needed} peers (robot, peers): \
                 {short:?}",
                t0.elapsed().as_secs_f64(),
                slots.len(),
            );
        }
    }
    for i in 0..view.roster.slots.len() {
        if !view.roster.ready(i, after) && !view.roster.slots[i].missing {
            let why = match view.roster.slots[i].handshake {
                Some(c) => format!("it continues after cycle {c}, the arena after {after}"),
                None => format!("not ready within {} s", timeout.as_secs_f64()),
            };
            view.roster.mark_missing(i, after + 1, &why, quiet);
        }
    }
    t0.elapsed().as_secs_f64()
}

/// Every robot's perception of cycle `t`: the report of the last step, on reproduction
/// cycles (epoch selection) the k nearest robots that are not missing, and (encounter
/// selection) the robots whose offers of the last cycle it hears.
///
/// `in_range`: encounter selection with `link = "standard"`, where the arena does not know who
/// offered (a twist does not say): every robot hears the k nearest that are not missing.
fn perceptions(
    view: &View,
    t: u64,
    stamp: msg::Time,
    epoch: bool,
    in_range: bool,
) -> Vec<msg::Perception> {
    let k = view.arena.cfg.arena.neighbours;
    let near = |i: usize| -> Vec<u32> {
        view.arena
            .world
            .neighbours(i, k)
            .into_iter()
            .filter(|&j| !view.roster.slots[j as usize].missing)
            .collect()
    };
    (0..view.arena.cfg.robots)
        .map(|i| {
            let r = &view.arena.world.reports()[i];
            let neighbours = if epoch { near(i) } else { Vec::new() };
            let heard = if in_range {
                near(i)
            } else {
                view.heard[i].clone()
            };
            convert::perception_msg(i, t, stamp, r, neighbours, heard)
        })
        .collect()
}

/// When the arena steps the world (`distributed.clock`): the two strategies behind one
/// interface, [`Clock::gather`].
struct Clock {
    mode: ClockMode,
    /// Say on the terminal when a robot goes missing.
    quiet: bool,
}

/// The state of a [`Clock`]'s strategy.
enum ClockMode {
    /// Wait for every robot's operation of cycle t (up to `timeout`, re-sending to the silent
    /// ones after the adaptive [`Rto`]); then step. The run is the embedded runner's, cycle by
    /// cycle.
    Lockstep {
        timeout: Duration,
        rto: Rto,
        /// Per robot, in the cycle being gathered: asked again, or its answer already measured
        /// (kept here so that the hot loop allocates nothing).
        measured: Vec<bool>,
    },
    /// Step every `period` whatever has arrived; a robot silent for `patience` cycles is
    /// reported missing.
    Realtime {
        period: Duration,
        next_tick: tokio::time::Instant,
        patience: u64,
    },
}

impl Clock {
    fn new(d: &crate::swarm::config::DistributedConfig, quiet: bool) -> Clock {
        let period = Duration::from_secs_f64(d.period_ms / 1000.0);
        let mode = match d.clock {
            config::ClockMode::Lockstep => ClockMode::Lockstep {
                timeout: Duration::from_secs_f64(d.timeout_s),
                rto: Rto::default(),
                measured: Vec::new(),
            },
            config::ClockMode::Realtime => ClockMode::Realtime {
                period,
                next_tick: tokio::time::Instant::now() + period,
                patience: (d.timeout_s * 1000.0 / d.period_ms).ceil() as u64,
            },
        };
        Clock { mode, quiet }
    }

    /// Collects cycle `t`'s operations into `actions` (Stop for a robot without one), as this
    /// clock decides, after `sent` went out on `links`.
    async fn gather(
        &mut self,
        t: u64,
        view: &mut View,
        inbox: &mut Inbox<'_>,
        topics: &Topics,
        sent: &[msg::Perception],
        actions: &mut [Action],
    ) {
        let c = Round {
            t,
            view,
            inbox,
            topics,
            sent,
            actions,
            quiet: self.quiet,
        };
        match &mut self.mode {
            ClockMode::Lockstep {
                timeout,
                rto,
                measured,
            } => lockstep(c, *timeout, rto, measured).await,
            ClockMode::Realtime {
                period,
                next_tick,
                patience,
            } => realtime(c, *period, next_tick, *patience).await,
        }
    }

    /// After the last cycle: realtime robots' last statuses may still be on their way.
    async fn settle(&self, view: &mut View, inbox: &mut Inbox<'_>, topics: &Topics) {
        let ClockMode::Realtime { .. } = self.mode else {
            return;
        };
        let deadline = tokio::time::Instant::now()
            + Duration::from_secs_f64(view.arena.cfg.distributed.timeout_s);
        let last = view.arena.cfg.cycles;
        while view
            .roster
            .slots
            .iter()
            .any(|slot| !slot.missing && slot.report.as_ref().is_none_or(|r| r.cycle < last))
        {
            match tokio::time::timeout_at(deadline, inbox.next()).await {
                Ok(Some(m)) => _ = take(view, topics, m, last),
                _ => break,
            }
        }
    }
}

/// One cycle's gathering: what both clocks read and write.
struct Round<'r, 'i> {
    t: u64,
    view: &'r mut View,
    inbox: &'r mut Inbox<'i>,
    topics: &'r Topics,
    /// The perceptions of cycle `t`, per robot (re-sent as they are).
    sent: &'r [msg::Perception],
    actions: &'r mut [Action],
    quiet: bool,
}

/// The lockstep clock's cycle: waits for every robot's operation of cycle `t` (up to
/// `timeout`, re-sending to the silent ones once no answer has come for the adaptive [`Rto`];
/// Karn's rule for its samples), then takes the operations as the cycle's actions (Stop for a
/// robot without one).
async fn lockstep(c: Round<'_, '_>, timeout: Duration, rto: &mut Rto, measured: &mut Vec<bool>) {
    let (t, view, inbox, sent) = (c.t, c.view, c.inbox, c.sent);
    let timeout_s = view.arena.cfg.distributed.timeout_s;
    let status_due = view.arena.cfg.status_due(t);
    let sent_at = tokio::time::Instant::now();
    let deadline = sent_at + timeout;
    let mut resends = 0;
    let mut retry = sent_at + rto.timeout(0);
    measured.clear();
    measured.resize(sent.len(), false);
    while !view.roster.complete(t, status_due) {
        match tokio::time::timeout_at(retry.min(deadline), inbox.next()).await {
            Ok(Some(m)) => {
                let Some(i) = take(view, c.topics, m, t) else {
                    continue;
                };
                if !view.roster.answered(i, t, status_due) {
                    continue;
                }
                // Karn: only answers to a perception sent once are measured.
                if !measured[i] {
                    measured[i] = true;
                    rto.sample(sent_at.elapsed());
                }
                // Answers still coming in: the silent ones are late, not lost. A re-send waits
                // for a pause of the timeout after the newest answer (a busy host answers a
                // large swarm over most of a cycle; re-sending to every robot not yet heard
                // would only add work: at N = 100 a quarter of the perceptions went twice).
                retry = retry.max(tokio::time::Instant::now() + rto.timeout(resends));
            }
            Ok(None) => break,
            Err(_) => {
                let late = tokio::time::Instant::now() >= deadline;
                for i in 0..sent.len() {
                    let r = &mut view.roster;
                    if r.slots[i].missing || r.answered(i, t, status_due) {
                        continue;
                    }
                    if late {
                        let why = format!("no answer for cycle {t} within {timeout_s} s");
                        r.mark_missing(i, t, &why, c.quiet);
                    } else {
                        c.topics.send(i, &sent[i]);
                        r.resent += 1;
                        measured[i] = true;
                    }
                }
                resends += 1;
                retry = tokio::time::Instant::now() + rto.timeout(resends);
            }
        }
    }
    log::debug!(
        "cycle {t}: {resends} re-sends, {:.3} ms, timeout {:.3} ms",
        sent_at.elapsed().as_secs_f64() * 1e3,
        rto.timeout(0).as_secs_f64() * 1e3
    );
    // Take what else has arrived (a missing robot may be back).
    while let Some(Some(m)) = inbox.next().now_or_never() {
        take(view, c.topics, m, t);
    }
    for (a, slot) in c.actions.iter_mut().zip(&view.roster.slots) {
        *a = match &slot.op {
            Some(op) if op.cycle == t => convert::action(op).unwrap_or(Action::STOP),
            _ => Action::STOP,
        };
    }
}

/// The realtime clock's cycle: takes what arrives until the tick, reports a robot silent for
/// `patience` cycles missing, and applies each robot's newest operation not applied yet.
async fn realtime(
    c: Round<'_, '_>,
    period: Duration,
    next_tick: &mut tokio::time::Instant,
    patience: u64,
) {
    let (t, view) = (c.t, c.view);
    let timeout_s = view.arena.cfg.distributed.timeout_s;
    while let Ok(Some(m)) = tokio::time::timeout_at(*next_tick, c.inbox.next()).await {
        take(view, c.topics, m, t);
    }
    *next_tick += period;
    // Silent for timeout_s: missing (reported; nobody waits for it anyway).
    for i in 0..c.sent.len() {
        let slot = &view.roster.slots[i];
        if !slot.missing && t.saturating_sub(slot.heard) > patience {
            let why = format!("no operation for {timeout_s} s");
            let from = slot.heard + 1;
            view.roster.mark_missing(i, from, &why, c.quiet);
        }
    }
    for (a, slot) in c.actions.iter_mut().zip(&mut view.roster.slots) {
        // The newest operation that has not been applied yet.
        *a = match slot.op.take() {
            Some(op) => convert::action(&op).unwrap_or(Action::STOP),
            None => Action::STOP,
        };
    }
}

/// Runs the arena for the whole run (or, with `resume`, from the newest checkpoint in its
/// results folder to the end), writes the results folder and returns its summary (the
/// execution's figures, missing robots and dropped messages under `execution`). The order of a
/// cycle is in the module docs.
pub async fn run(opts: ArenaOptions) -> Result<Summary> {
    let cfg = opts.config.clone();
    anyhow::ensure!(
        !cfg.record.loss_probe,
        "record.loss_probe = true: the loss probe reads every robot every cycle, which only an \
         embedded run (evoswarm run, evoswarm sweep) can; set it false for a distributed swarm"
    );
    let d = cfg.distributed.clone();
    let n = cfg.robots;
    let ckpt = match opts.resume {
        true => Some(Checkpoint::newest(&opts.out, &cfg)?),
        false => None,
    };
    let secure = crate::ros::security::from_env(opts.names.enclave.as_deref())?;
    let who = crate::ros::node::Participant::Arena;
    let arena_node = crate::protocol::topics::ARENA_NODE;
    let (mut node, secure) =
        crate::ros::bus::open(opts.domain, &cfg, secure, who, &opts.namespace, arena_node).await?;
    let binding = crate::ros::security::Binding::new(secure, n)?;
    let (topics, local_ops) = Topics::open(&mut node, &cfg, &opts.names, opts.domain).await?;
    let mut inbox = topics.inbox(local_ops, &binding);

    let mut view = View::start(&cfg, ckpt.as_ref())?;
    let after = view.arena.cycle;
    let startup_s = start_up(&mut inbox, &topics, &mut view, &binding, opts.quiet).await?;

    let mut recorder = match ckpt {
        None => Recorder::create(&opts.out, &cfg)?,
        Some(c) => Recorder::resume(&opts.out, &cfg, c.cycle, c.recorder)?,
    };
    let mut progress = Progress::new(cfg.cycles, opts.quiet);
    let period_ns = (d.period_ms * 1e6) as u64;
    let run_start = Instant::now();
    (&mut recorder, &mut progress).begin(&view);
    let mut clock = Clock::new(&d, opts.quiet);
    let mut actions = vec![Action::STOP; n];
    let encounters = cfg.brain.selection == robot_node::Selection::Encounters;
    let in_range = encounters && d.link == config::Link::Standard;
    // SIGTERM / SIGINT end the run after the cycle under way, with an interrupted summary.
    let stop = crate::util::signals::stop_flag()?;
    for t in after + 1..=cfg.cycles {
        if stop.load(std::sync::atomic::Ordering::Relaxed) {
            break;
        }
        let epoch = !encounters && t.is_multiple_of(cfg.brain.t_repr);
        let stamp = msg::Time::of_cycle(t, period_ns);
        let sent = perceptions(&view, t, stamp, epoch, in_range);
        for (i, p) in sent.iter().enumerate() {
            topics.send(i, p);
        }
        if epoch || in_range {
            deliver_sent(&mut view, &topics, &sent, epoch.then_some(t));
        }
        clock
            .gather(t, &mut view, &mut inbox, &topics, &sent, &mut actions)
            .await;
        let offered = encounters && view.listen();
        if encounters && !in_range {
            deliver_heard(&mut view, &topics);
        }
        view.arena.step(&actions, epoch || offered, None);
        topics.publish_tools(&view, stamp);
        (&mut recorder, &mut progress).cycle(&view);
    }
    clock.settle(&mut view, &mut inbox, &topics).await;
    let wall = run_start.elapsed().as_secs_f64();
    end_of_run(&topics).await;
    let exec = execution(&view, wall, after, startup_s);
    (&mut recorder, &mut progress).end(&view, &exec);
    let summary = recorder.into_summary()?;
    crate::results::record::refuse_interrupted(&summary, &cfg, &opts.out, "evoswarm launch")?;
    report_end(&summary, &cfg, &opts)?;
    Ok(summary)
}

/// Refuses a run in which every robot went missing; tells (unless quiet) which robots were
/// missing at the end and why the run is not the embedded run, if it is not.
fn report_end(summary: &Summary, cfg: &RunConfig, opts: &ArenaOptions) -> Result<()> {
    let missing = &summary.execution.missing_robots;
    if missing.len() == cfg.robots {
        bail!(
            "every robot went missing by the end (timeouts: distributed.timeout_s = {} s): the \
             results in {} record a run of nobody",
            cfg.distributed.timeout_s,
            opts.out.display()
        );
    }
    if !opts.quiet {
        if !missing.is_empty() {
            eprintln!("arena: robots missing at the end: {missing:?}");
        }
        if let Some(why) = &summary.execution.deviation {
            eprintln!("arena: this run is not the embedded run: {why}");
        }
    }
    Ok(())
}

impl View {
    /// The arena's view of the swarm of `cfg` at its start, or as checkpoint `ckpt` left it.
    fn start(cfg: &RunConfig, ckpt: Option<&Checkpoint>) -> Result<View> {
        let n = cfg.robots;
        let start = crate::swarm::contract::new_brains(cfg, 0..n as u32)?
            .iter()
            .map(|b| (b.genome().clone(), b.status()))
            .collect();
        Ok(match ckpt {
            None => View {
                arena: Arena::new(cfg)?,
                roster: Roster::new(n),
                start,
                heard: vec![Vec::new(); n],
                relay: None,
            },
            Some(c) => {
                let Side::Distributed { roster, heard } = c.side.clone() else {
                    bail!("the checkpoint of cycle {} is an embedded run's", c.cycle);
                };
                View {
                    arena: Arena::restore(cfg, c.arena.clone())?,
                    roster: Roster::restore(roster),
                    start,
                    heard,
                    relay: None,
                }
            }
        })
    }
}

/// What describes the execution of the cycles after `after` (the arena's side of the protocol,
/// and what the robots reported of their restarts and misses).
fn execution(view: &View, wall: f64, after: u64, startup_s: f64) -> Execution {
    let mut exec = Execution::new("distributed", wall, view.arena.cycle - after);
    let r = &view.roster;
    exec.missing_robots = r.missing();
    exec.dropped_messages = r.dropped;
    exec.resent_perceptions = r.resent;
    exec.startup_s = Some(startup_s);
    exec.absences = r.absences.clone();
    exec.rejoined = r.rejoined();
    let n = view.arena.cfg.robots;
    exec.cycles_stood_still = (0..n)
        .map(|i| view.status(i).stats.cycles_stood_still)
        .sum();
    exec.offers_heard = r
        .slots
        .iter()
        .filter_map(|s| s.report.as_ref().map(|x| x.offers_heard))
        .sum();
    let missed: u64 = r
        .slots
        .iter()
        .filter_map(|s| s.report.as_ref().map(|x| x.offers_missed))
        .sum();
    let mut why = Vec::new();
    if !exec.absences.is_empty() {
        let robots: std::collections::BTreeSet<u32> =
            exec.absences.iter().map(|a| a.robot).collect();
        why.push(format!(
            "{} absences of robots {robots:?} (they kept still)",
            exec.absences.len()
        ));
    }
    if exec.cycles_stood_still > 0 {
        why.push(format!(
            "{} robot cycles stood still with the brain off",
            exec.cycles_stood_still
        ));
    }
    if missed > 0 {
        why.push(format!("{missed} neighbour offers missed"));
    }
    if view.arena.cfg.distributed.clock == config::ClockMode::Realtime {
        why.push("the realtime clock steps whatever has arrived".into());
    }
    exec.deviation = (!why.is_empty()).then(|| why.join("; "));
    exec
}

/// Says how the start went and refuses a start with fewer ready robots than
/// `distributed.ready_share` of them, naming the others.
fn check_start(
    view: &View,
    d: &config::DistributedConfig,
    after: u64,
    startup_s: f64,
    quiet: bool,
) -> Result<()> {
    let n = view.roster.slots.len();
    let ready = (0..n).filter(|&i| view.roster.ready(i, after)).count();
    if !quiet {
        eprintln!(
            "arena: {ready} of {n} robots ready after {startup_s:.2} s; {} clock",
            d.clock
        );
    }
    let required = ((d.ready_share * n as f64).ceil() as usize).clamp(1, n);
    if ready < required {
        let late: Vec<u32> = (0..n as u32)
            .filter(|&i| !view.roster.ready(i as usize, after))
            .collect();
        bail!(
            "only {ready} of {n} robots were ready within {} s (distributed.start_timeout_s), \
             {required} required (distributed.ready_share = {}); not ready: {late:?}. No run, \
             no summary.",
            d.start_timeout_s,
            d.ready_share
        );
    }
    Ok(())
}

/// The end of a run for the robots: perception 0, a few times (a robot that misses it exits
/// on its own later).
async fn end_of_run(topics: &Topics) {
    for _ in 0..3 {
        for i in 0..topics.links.len() {
            topics.send(i, &msg::Perception::default());
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// The run's health for `/diagnostics` ([`wire::diagnostics`]).
fn health(view: &View) -> wire::Health {
    let r = &view.roster;
    wire::Health {
        cycle: view.arena.cycle,
        robots: view.arena.cfg.robots,
        missing: r.missing(),
        dropped: r.dropped,
        resent: r.resent,
        rejoined: r.rejoined(),
        totals: view.arena.totals.clone(),
    }
}

/// DDS participants one host holds in one domain: rustdds maps participant ids 0..=119 to UDP
/// ports (RTPS's port mapping, `d1 + 2 · participant id`, with the ids a participant tries).
pub const PARTICIPANTS_PER_HOST: usize = 120;

/// Checks a [`RunConfig`] for the arena before anything starts: a DDS swarm on one host
/// (`distributed.discovery = "localhost"`) fits in its [`PARTICIPANTS_PER_HOST`], the arena
/// among them. (Zenoh has no such cap: every node is a client of the router.)
pub fn check(cfg: &RunConfig) -> Result<()> {
    let d = &cfg.distributed;
    if d.discovery == config::Discovery::Localhost && d.middleware == config::Middleware::Dds {
        check_host(cfg.robots, 1, &format!("robots = {}", cfg.robots))?;
    }
    Ok(())
}

/// Refuses `robots` robot processes and `others` other participants (the arena, the view, the
/// recorder) on one host when they are more than it holds, naming the cap and how to spread a
/// swarm over hosts; `what` names the setting that asked for them.
pub fn check_host(robots: usize, others: usize, what: &str) -> Result<()> {
    let cap = PARTICIPANTS_PER_HOST;
    if robots + others > cap {
        bail!(
            "{what} is more than one host holds (allowed: 1..={} robots with {others} other \
             participant(s) here): DDS gives at most {cap} participants per domain and host \
             (rustdds's port mapping, docs/PROTOCOL.md). Spread the swarm over hosts with \
             distributed.discovery = \"subnet\": on each, `evoswarm launch --netns host --set \
             distributed.discovery=subnet --robot-ids FIRST..LAST`, with `--no-arena` on all \
             hosts but one (or `launch_scripts/swarm.sh --host-net --ids FIRST..LAST \
             --no-arena`); or use distributed.middleware = \"zenoh\", which has no such cap",
            cap.saturating_sub(others)
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::Rto;
    use std::time::Duration;

    #[test]
    fn the_resend_timeout_follows_the_measured_answers() {
        let mut r = Rto::default();
        assert_eq!(r.timeout(0), Rto::MAX, "nothing measured yet");
        for _ in 0..50 {
            r.sample(Duration::from_millis(3));
        }
        // Steady answers: the timeout comes down to about the answer time.
        let t = r.timeout(0);
        assert!(
            t >= Duration::from_millis(3) && t < Duration::from_millis(4),
            "{t:?}"
        );
        // Patient at first, then doubling, up to 8 times.
        assert_eq!(r.timeout(Rto::PATIENT), t);
        assert_eq!(r.timeout(Rto::PATIENT + 1), t * 2);
        assert_eq!(r.timeout(100), t * 8);
        // Scattered answers widen it; it never leaves its bounds.
        for k in 0..50 {
            r.sample(Duration::from_micros(if k % 2 == 0 { 100 } else { 9_000 }));
        }
        assert!(
            r.timeout(0) > Duration::from_millis(9),
            "{:?}",
            r.timeout(0)
        );
        let mut fast = Rto::default();
        fast.sample(Duration::from_micros(10));
        assert_eq!(fast.timeout(0), Rto::MIN);
        let mut slow = Rto::default();
        slow.sample(Duration::from_secs(3));
        assert_eq!(slow.timeout(0), Rto::MAX);
    }
}
