//! The robot node: one robot's [`Brain`] behind a [`Body`], trading genome offers with the
//! robots in its communication range: its own offer goes out on `/genome_offers`, and it hears
//! its neighbours' on its `offers` topic, passed on by the arena (`distributed.offers =
//! "relayed"`, `crate::ros::relay`), or on `/genome_offers` itself (`"shared"`). Nothing here
//! selects for anyone else: selection happens onboard, among the offers this robot heard.
//!
//! One cycle, as the brain's docs order it (`robot_node::brain`):
//!
//! ```text
//! body.sense()                    perception t (IR, events, neighbour ids on epochs)
//! brain.begin(t)                  transition, snapshot, evaporation → operation (and on
//!                                 epochs the own offer: the genome before selection)
//! epoch:                          publish the own offer, wait for the listed neighbours'
//!                                 offers of this epoch (offer_timeout)
//! brain.finish(t, offers)         selection among those offers (in the order the body listed
//!                                 them), mutations, Σ fitness
//! cfg.status_due(t):             publish status t (record interval, last cycle, or trace)
//! body.act(t, operation)          operation t goes out last, so the arena can step as soon as
//!                                 it has it
//! ```
//!
//! A perception for a cycle already answered (the arena's retry) gets the same operation and
//! status again; a perception with cycle 0 ends the run.

use crate::protocol::convert;
use crate::protocol::topics::topic;

use crate::ros::body::{Body, Sensed};
use crate::swarm::config::ClockMode;
use crate::swarm::config::Link;
use crate::swarm::config::Offers;
use crate::swarm::config::RunConfig;
use anyhow::{Context, Result, anyhow, bail};
use evoswarm_msgs as msg;
use robot_node::{BehaviourOp, Brain, GenomeOffer, Selection};
use std::collections::BTreeMap;
use std::time::Duration;

/// What a body senses after waiting: `first`, the perception that ended the wait, or of those
/// that arrived with it (`rest`: re-sends that queued up while the robot was busy) the last, so
/// that a robot answers a burst of re-sends once; the end of the run (cycle 0) stays the newest.
/// Perceptions that did not decode are counted in `dropped`. `None`: the run is over.
fn newest<E: std::fmt::Debug>(
    robot: u32,
    dropped: &mut u64,
    first: msg::Perception,
    rest: impl Iterator<Item = std::result::Result<msg::Perception, E>>,
) -> Option<Sensed> {
    let mut newest = first;
    for r in rest {
        match r {
            Ok(p) if newest.cycle != 0 => newest = p,
            Ok(_) => {}
            Err(e) => malformed(robot, dropped, e),
        }
    }
    (newest.cycle != 0).then(|| Sensed {
        cycle: newest.cycle,
        perception: convert::perception(&newest),
        neighbours: newest.neighbours,
        heard: newest.heard,
    })
}

/// Counts and logs a perception that did not decode.
fn malformed(robot: u32, dropped: &mut u64, e: impl std::fmt::Debug) {
    *dropped += 1;
    log::warn!("robot {robot}: dropped a malformed perception: {e:?}");
}

/// The body of a simulated robot: the arena's `perception` and `operation` topics in the
/// robot's namespace.
pub struct TopicBody {
    robot: u32,
    perception: crate::ros::bus::Subscription<msg::Perception>,
    operation: crate::ros::bus::Publisher<msg::Operation>,
    /// Perceptions that did not decode, dropped.
    dropped: u64,
}

impl TopicBody {
    pub async fn new(
        node: &mut crate::ros::bus::Node,
        robot: u32,
        names: &crate::ros::args::RosArgs,
    ) -> Result<Self> {
        let (p, o) = (&topic::PERCEPTION, &topic::OPERATION);
        Ok(TopicBody {
            robot,
            perception: node.subscription(p, names.remap(p.name)).await?,
            operation: node.publisher(o, names.remap(o.name)).await?,
            dropped: 0,
        })
    }
}

impl Body for TopicBody {
    /// The newest perception ([`newest`]).
    async fn sense(&mut self) -> Result<Option<Sensed>> {
        let first = loop {
            match self.perception.async_take().await {
                Ok((p, _)) => break p,
                Err(e) => malformed(self.robot, &mut self.dropped, e),
            }
        };
        let sub = &mut self.perception;
        let rest = std::iter::from_fn(|| sub.take().transpose()).map(|r| r.map(|(p, _)| p));
        Ok(newest(self.robot, &mut self.dropped, first, rest))
    }

    fn act(&mut self, cycle: u64, op: &BehaviourOp, offered: bool) -> Result<()> {
        self.operation
            .publish(convert::operation(self.robot, cycle, op, offered))
            .map_err(|e| anyhow!("publishing operation {cycle}: {e:?}"))
    }

    fn dropped(&self) -> u64 {
        self.dropped
    }
}

/// The body of a simulated robot on the arena's host (`distributed.link = "local"`): the
/// perception and operation as datagrams of [`crate::ros::local`]; the operation is also published on
/// its topic every `viz_interval` cycles, for tools.
pub struct LocalBody {
    robot: u32,
    perception: crate::ros::local::Receiver,
    sender: crate::ros::local::Sender,
    /// The arena's receiving address for this robot's operations.
    arena: std::os::unix::net::SocketAddr,
    operation: crate::ros::bus::Publisher<msg::Operation>,
    viz_interval: u64,
    dropped: u64,
}

impl LocalBody {
    pub async fn new(
        node: &mut crate::ros::bus::Node,
        robot: u32,
        domain: u16,
        names: &crate::ros::args::RosArgs,
        viz_interval: u64,
    ) -> Result<Self> {
        use crate::ros::local::{End, address};
        let o = &topic::OPERATION;
        Ok(LocalBody {
            robot,
            perception: crate::ros::local::Receiver::bind(
                &address(domain, robot, End::Perception),
                domain,
                robot,
            )?,
            sender: crate::ros::local::Sender::new()?,
            arena: address(domain, robot, End::Operation),
            operation: node.publisher(o, names.remap(o.name)).await?,
            viz_interval,
            dropped: 0,
        })
    }
}

impl Body for LocalBody {
    /// The newest perception ([`newest`]).
    async fn sense(&mut self) -> Result<Option<Sensed>> {
        let first = loop {
            match self.perception.recv::<msg::Perception>().await {
                Ok(p) => break p,
                Err(e) => malformed(self.robot, &mut self.dropped, e),
            }
        };
        let rx = &mut self.perception;
        let rest = std::iter::from_fn(|| rx.try_recv::<msg::Perception>());
        Ok(newest(self.robot, &mut self.dropped, first, rest))
    }

    /// Sends the operation; one that is lost (the arena gone, its queue full) is asked for
    /// again by the arena, or the run has ended.
    fn act(&mut self, cycle: u64, op: &BehaviourOp, offered: bool) -> Result<()> {
        let m = convert::operation(self.robot, cycle, op, offered);
        self.sender.send(&self.arena, &m)?;
        if self.viz_interval > 0
            && cycle.is_multiple_of(self.viz_interval)
            && let Err(e) = self.operation.publish(m)
        {
            log::warn!("robot {}: publishing operation {cycle}: {e:?}", self.robot);
        }
        Ok(())
    }

    fn dropped(&self) -> u64 {
        self.dropped
    }
}

/// Offers heard (on the robot's `offers` topic, or on `/genome_offers`), by (robot, sender's
/// cycle), kept as they came: only those of the robot's neighbours are decoded (automata
/// parsed), when it selects.
struct Inbox {
    sub: crate::ros::bus::Subscription<msg::GenomeOffer>,
    offers: BTreeMap<(u32, u64), msg::GenomeOffer>,
    dropped: u64,
    /// What makes an offer plausible ([`convert::implausible`]).
    brain: robot_node::BrainConfig,
    /// Lockstep: the cycle this robot is in (set by `live_cycle` before it takes offers);
    /// realtime: `None` (see [`convert::implausible`]).
    now: Option<u64>,
    /// Whose writers may write the offers it hears (checked in a secure swarm).
    writers: Offerers,
    /// This robot, and the offers of others it has received (`RobotStatus.offers_heard`).
    robot: u32,
    heard: u64,
}

impl Inbox {
    /// Keeps `m` if its writer may speak for its robot and it is plausible; else counts and
    /// drops it.
    fn keep(&mut self, m: msg::GenomeOffer, info: &ros2_client::MessageInfo) {
        if !self.writers.allow(&info.publisher_gid(), m.robot) {
            self.dropped += 1;
            log::warn!(
                "dropped a genome offer in robot {}'s name from a writer without {} certificate",
                m.robot,
                self.writers.whose()
            );
            return;
        }
        if let Some(why) = convert::implausible(&m, self.now, &self.brain) {
            self.dropped += 1;
            log::warn!("dropped an implausible genome offer: {why}");
            return;
        }
        if m.robot != self.robot {
            self.heard += 1;
        }
        self.offers.insert((m.robot, m.cycle), m);
    }

    fn undecodable(&mut self, e: impl std::fmt::Debug) {
        self.dropped += 1;
        log::warn!("dropped an undecodable genome offer: {e:?}");
    }

    /// Takes everything that has arrived, without waiting.
    fn drain(&mut self) {
        loop {
            match self.sub.take() {
                Ok(Some((m, info))) => self.keep(m, &info),
                Ok(None) => return,
                Err(e) => self.undecodable(e),
            }
        }
    }

    /// Waits until every robot in `from` has an offer of its `cycle` here, or until `timeout`.
    async fn gather(&mut self, cycle: u64, from: &[u32], timeout: Duration) {
        let deadline = tokio::time::Instant::now() + timeout;
        loop {
            self.drain();
            if from.iter().all(|r| self.offers.contains_key(&(*r, cycle))) {
                return;
            }
            match tokio::time::timeout_at(deadline, self.sub.async_take()).await {
                Ok(Ok((m, info))) => self.keep(m, &info),
                Ok(Err(e)) => self.undecodable(e),
                Err(_) => return,
            }
        }
    }

    /// The decoded offer of `m`; a malformed one is counted and left out.
    fn decode(&mut self, m: &msg::GenomeOffer) -> Option<GenomeOffer> {
        match convert::offer(m) {
            Ok(o) => Some(o),
            Err(e) => {
                self.dropped += 1;
                log::warn!("dropped a malformed genome offer: {e:#}");
                None
            }
        }
    }

    /// Epoch selection: the decoded offers of `cycle` from `from`, in that order. Forgets every
    /// offer of this cycle and older.
    fn take(&mut self, cycle: u64, from: &[u32]) -> Vec<GenomeOffer> {
        let found: Vec<msg::GenomeOffer> = from
            .iter()
            .filter_map(|j| self.offers.get(&(*j, cycle)).cloned())
            .collect();
        self.offers.retain(|&(_, c), _| c > cycle);
        found.iter().filter_map(|m| self.decode(m)).collect()
    }

    /// Encounter selection: the newest offer of each robot in `from` made at `upto` or before,
    /// in the order of `from`; forgets those robots' offers up to `upto`, and everybody's older
    /// than `oldest` (offers never listed: robots out of range).
    fn take_newest(&mut self, from: &[u32], upto: u64, oldest: u64) -> Vec<GenomeOffer> {
        let mut found = Vec::with_capacity(from.len());
        for &j in from {
            let newest = self.offers.range((j, 0)..=(j, upto)).next_back();
            found.extend(newest.map(|(_, m)| m.clone()));
            self.offers.retain(|&(r, c), _| r != j || c > upto);
        }
        self.offers.retain(|&(_, c), _| c >= oldest);
        found.iter().filter_map(|m| self.decode(m)).collect()
    }
}

/// Whose writers may write the offers a robot hears: in a secure swarm, with shared offers robot
/// `j`'s offers come from robot `j`'s certificate only, with relayed offers from the arena's.
/// Without security, anyone's.
enum Offerers {
    Robots(crate::ros::security::Binding),
    Arena(crate::ros::security::WriterCheck),
}

impl Offerers {
    /// Whether writer `gid` may write an offer in robot `robot`'s name.
    fn allow(&self, gid: &ros2_client::Gid, robot: u32) -> bool {
        match self {
            Offerers::Robots(binding) => binding.speaks_for(gid, robot),
            Offerers::Arena(arena) => arena.allows(gid),
        }
    }

    /// Whose certificate that writer must have, for a log line.
    fn whose(&self) -> &'static str {
        match self {
            Offerers::Robots(_) => "its",
            Offerers::Arena(_) => "the arena's",
        }
    }
}

/// Who this process is, and the run it takes part in.
#[derive(Clone, Debug)]
pub struct RobotOptions {
    pub robot: u32,
    pub namespace: String,
    pub node_name: String,
    pub config: RunConfig,
    pub domain: u16,
    pub names: crate::ros::args::RosArgs,
    /// The robot's state folder (`crate::swarm::persist`): where it keeps its state and journal, and
    /// from where a restarted process continues. `None`: nothing is kept.
    pub state_dir: Option<std::path::PathBuf>,
    /// Resume from the state of this checkpoint cycle (a run resumed from the arena's
    /// checkpoint) instead of the newest state.
    pub resume_cycle: Option<u64>,
}

/// What a robot did, for its log.
#[derive(Clone, Debug, Default)]
pub struct RobotReport {
    pub cycles: u64,
    pub offers_missed: u64,
    pub dropped: u64,
    pub cycles_stood_still: u64,
}

/// How long a robot waits for its neighbours' offers in an epoch: `offer_timeout_s`, and in
/// realtime at most two cycle periods (nobody waits longer than the world does).
fn offer_timeout(d: &crate::swarm::config::DistributedConfig) -> Duration {
    match d.clock {
        ClockMode::Lockstep => Duration::from_secs_f64(d.offer_timeout_s),
        ClockMode::Realtime => {
            Duration::from_secs_f64(d.offer_timeout_s.min(2.0 * d.period_ms / 1000.0))
        }
    }
}

/// When a robot first repeats its offer while it waits. Sooner, in a lossless swarm of 30 an
/// epoch often outlasted the wait and every offer went out twice (`bench distributed`, N = 30:
/// 450 cycles/s with 5 ms, 558 with 25 ms, 555 with no repeat at all); later costs under heavy
/// loss (30 %, N = 8: 77 cycles/s with 5 ms, 55 with 25 ms). Measured with this delay as a
/// temporary environment variable, not in the tree.
const FIRST_REPEAT: Duration = Duration::from_millis(25);

/// The next perception, within `silence` (else `Err(Elapsed)`); meanwhile `offer` is sent
/// again after [`FIRST_REPEAT`], then twice, four times … as long (at most every 200 ms), for a
/// neighbour that lost it.
async fn wait_offering(
    body: &mut impl Body,
    topics: &Topics,
    offer: Option<&GenomeOffer>,
    silence: Duration,
) -> Result<Result<Option<Sensed>>, tokio::time::error::Elapsed> {
    let Some(offer) = offer else {
        return tokio::time::timeout(silence, body.sense()).await;
    };
    let deadline = tokio::time::Instant::now() + silence;
    let mut pause = FIRST_REPEAT;
    loop {
        let wake = (tokio::time::Instant::now() + pause).min(deadline);
        match tokio::time::timeout_at(wake, body.sense()).await {
            Ok(s) => return Ok(s),
            Err(e) if wake >= deadline => return Err(e),
            Err(_) => {
                let _ = publish_offer(offer, topics);
                pause = (pause * 2).min(Duration::from_millis(200));
            }
        }
    }
}

/// Publishes this robot's offer.
fn publish_offer(own: &GenomeOffer, topics: &Topics) -> Result<()> {
    topics
        .offers
        .publish(convert::offer_msg(own))
        .map_err(|e| anyhow!("publishing the genome offer of cycle {}: {e:?}", own.cycle))
}

/// Robot `robot`'s status message at the end of `cycle`.
fn status_msg(
    robot: u32,
    brain: &Brain,
    cycle: u64,
    dropped: u64,
    restarts: u32,
) -> msg::RobotStatus {
    let mut m = convert::status_msg(
        robot,
        cycle,
        brain.fitness_sum(),
        &brain.status(),
        brain.genome(),
    );
    m.dropped_messages = dropped;
    m.restarts = restarts;
    m
}

/// Why a robot gives up: no perception for `start_timeout_s`.
fn no_arena(opts: &RobotOptions) -> anyhow::Error {
    let cfg = &opts.config;
    anyhow!(
        "no perception from the arena for {} s (distributed.start_timeout_s): is an arena_node \
         running in DDS domain {} with robots = {}?",
        cfg.distributed.start_timeout_s,
        opts.domain,
        cfg.robots
    )
}

/// The start handshake (also after a restart or a resume): reports the handshake status
/// (the cycle it continues after, how many peers its genome topic has matched) every 250 ms
/// until a perception has come and the genome topic has matched every other robot both ways
/// (or `start_timeout_s` went by: it goes on with fewer, and says so). Returns the newest
/// perception; with none within `start_timeout_s`, an error.
async fn handshake(
    node: &crate::ros::bus::Node,
    body: &mut impl Body,
    topics: &Topics,
    brain: &Brain,
    after: u64,
    restarts: u32,
    opts: &RobotOptions,
) -> Result<Option<Sensed>> {
    let cfg = &opts.config;
    let others = crate::ros::node::peers_needed(cfg) as usize;
    let patience = Duration::from_secs_f64(cfg.distributed.start_timeout_s);
    let waiting = tokio::time::Instant::now();
    let mut newest: Option<Option<Sensed>> = None;
    loop {
        let peers = node.peers(&topics.heard_from, &topics.hears_me).await;
        log::debug!(
            "robot {}: start after {:.2} s: {peers} of {others} peers known, perception {}",
            opts.robot,
            waiting.elapsed().as_secs_f64(),
            if newest.is_some() { "come" } else { "not yet" }
        );
        let matched = peers >= others;
        let patient = waiting.elapsed() < patience;
        if let Some(s) = newest.take_if(|_| matched || !patient) {
            if !matched {
                log::warn!(
                    "robot {}: the genome topics matched {peers} of {others} peers within {} s; going on",
                    opts.robot,
                    patience.as_secs_f64()
                );
            }
            return Ok(s);
        }
        let mut st = status_msg(opts.robot, brain, after, 0, restarts);
        st.handshake = true;
        st.peers = peers as u32;
        let _ = topics.status.publish(st);
        let tick = tokio::time::Instant::now() + Duration::from_millis(250);
        // Everything that arrives until the next tick; the newest perception counts.
        while let Ok(s) = tokio::time::timeout_at(tick, body.sense()).await {
            let s = s?;
            let end = s.is_none();
            newest = Some(s);
            if end {
                return Ok(None);
            }
            if matched {
                break;
            }
        }
        if newest.is_none() && !patient {
            return Err(no_arena(opts));
        }
    }
}

/// The robot's own topics besides its body: its status, its own offers on `/genome_offers`
/// and the offers it hears (on its `offers` topic, or on `/genome_offers` too).
struct Topics {
    status: crate::ros::bus::Publisher<msg::RobotStatus>,
    offers: crate::ros::bus::Publisher<msg::GenomeOffer>,
    /// The full names of the topic its offers go out on and of the one it hears offers on
    /// (for the handshake's peer count, [`crate::ros::bus::Node::peers`]: who hears it, and
    /// whom it hears).
    hears_me: String,
    heard_from: String,
    inbox: Inbox,
}

impl Topics {
    async fn open(
        node: &mut crate::ros::bus::Node,
        names: &crate::ros::args::RosArgs,
        cfg: &RunConfig,
        robot: u32,
        binding: crate::ros::security::Binding,
    ) -> Result<Topics> {
        let (st, go) = (&topic::STATUS, &topic::GENOME_OFFERS);
        let relayed = cfg.distributed.offers == Offers::Relayed;
        let heard = if relayed { &topic::OFFERS } else { go };
        let (hears_me, heard_from) = (
            node.full_name(names.remap(go.name)),
            node.full_name(names.remap(heard.name)),
        );
        let writers = match relayed {
            true => Offerers::Arena(crate::ros::security::Binding::arena(binding.checks())?),
            false => Offerers::Robots(binding),
        };
        Ok(Topics {
            status: node.publisher(st, names.remap(st.name)).await?,
            offers: node.publisher(go, names.remap(go.name)).await?,
            hears_me,
            heard_from,
            inbox: Inbox {
                sub: node.subscription(heard, names.remap(heard.name)).await?,
                offers: BTreeMap::new(),
                dropped: 0,
                brain: cfg.brain.clone(),
                now: None,
                writers,
                robot,
                heard: 0,
            },
        })
    }
}

/// What a robot said in the last cycle it answered: said again when the arena asks again.
struct Said {
    cycle: u64,
    op: BehaviourOp,
    status: Option<msg::RobotStatus>,
    offer: Option<GenomeOffer>,
}

/// One new cycle `t` of the brain (step 2 of the cycle in `crate::swarm::runner`): `Brain::begin`, on
/// reproduction cycles the trade of offers with the neighbours the arena named, `Brain::finish`,
/// the robot's files (`crate::swarm::persist`), and the status when one is due.
async fn live_cycle(
    robot: &mut Robot,
    sensed: &Sensed,
    topics: &mut Topics,
    opts: &RobotOptions,
    dropped_by_body: u64,
) -> Result<Said> {
    let t = sensed.cycle;
    topics.inbox.now = (opts.config.distributed.clock == ClockMode::Lockstep).then_some(t);
    let brain = &mut robot.brain;
    let (op, own) = brain.begin(t, &sensed.perception);
    let cfg = &opts.config;
    let timeout = offer_timeout(&cfg.distributed);
    if let Some(own) = &own {
        publish_offer(own, topics)?;
    }
    let (heard, wanted) = match cfg.brain.selection {
        // An epoch's trade: the listed neighbours' offers of this cycle, waited for.
        Selection::Epochs => match &own {
            Some(_) => {
                let near: Vec<u32> = sensed
                    .neighbours
                    .iter()
                    .copied()
                    .filter(|&j| j != opts.robot)
                    .collect();
                topics.inbox.gather(t, &near, timeout).await;
                (topics.inbox.take(t, &near), near.len())
            }
            None => (Vec::new(), 0),
        },
        // What the robots in range said in the previous cycle: waited for in lockstep (the
        // arena listed only robots that answered), never in realtime.
        Selection::Encounters => {
            let said = t - 1;
            if cfg.distributed.clock == ClockMode::Lockstep {
                topics.inbox.gather(said, &sensed.heard, timeout).await;
            } else {
                topics.inbox.drain();
            }
            let oldest = t.saturating_sub(2 * cfg.brain.t_repr);
            let heard = topics.inbox.take_newest(&sensed.heard, said, oldest);
            (heard, sensed.heard.len())
        }
    };
    let missed = (wanted - heard.len()) as u64;
    robot.report.offers_missed += missed;
    brain.finish(t, &heard);
    if let Some(dir) = &mut robot.files {
        let entry = crate::swarm::persist::Entry {
            cycle: t,
            perception: Some(sensed.perception),
            offers: heard,
            offers_missed: missed,
        };
        let missed_so_far = robot.report.offers_missed;
        dir.record(brain, &entry, op, own.as_ref(), missed_so_far, cfg)?;
    }
    let dropped = dropped_by_body + topics.inbox.dropped;
    let st = cfg.status_due(t).then(|| {
        let mut m = status_msg(opts.robot, brain, t, dropped, robot.restarts);
        m.offers_missed = robot.report.offers_missed;
        m.offers_heard = topics.inbox.heard;
        m
    });
    if let Some(st) = &st {
        topics
            .status
            .publish(st.clone())
            .map_err(|e| anyhow!("publishing status {t}: {e:?}"))?;
    }
    robot.report.cycles += 1;
    Ok(Said {
        cycle: t,
        op,
        status: st,
        offer: own,
    })
}

/// Cycle `t`, which this robot missed (its process was down, or the perception was lost in
/// realtime): its body stood still, and so does its brain ([`Brain::stand_still`]).
fn missed_cycle(robot: &mut Robot, t: u64, cfg: &RunConfig) -> Result<()> {
    robot.brain.stand_still(t);
    if let Some(dir) = &mut robot.files {
        let entry = crate::swarm::persist::Entry {
            cycle: t,
            perception: None,
            offers: Vec::new(),
            offers_missed: 0,
        };
        let missed = robot.report.offers_missed;
        dir.record(&robot.brain, &entry, BehaviourOp::STOP, None, missed, cfg)?;
    }
    Ok(())
}

/// The robot process's own state: its brain, its files and what it counted.
struct Robot {
    brain: Brain,
    files: Option<crate::swarm::persist::StateDir>,
    restarts: u32,
    report: RobotReport,
}

/// The robot as it starts: from its files if it has any (a restart, or `resume_cycle`), else
/// a fresh brain; with what it said in the last cycle it answered.
fn start(opts: &RobotOptions) -> Result<(Robot, Option<Said>)> {
    let cfg = &opts.config;
    let mut files = match &opts.state_dir {
        Some(d) => Some(crate::swarm::persist::StateDir::open(d, opts.robot, cfg)?),
        None => None,
    };
    let restored = match (&mut files, opts.resume_cycle) {
        (Some(f), Some(c)) => Some(f.load_checkpoint(cfg, c)?),
        (Some(f), None) => f.load(cfg)?,
        (None, Some(_)) => bail!("--resume-cycle needs --state-dir"),
        (None, None) => None,
    };
    let Some(r) = restored else {
        if let Some(d) = &opts.state_dir {
            // Said, because a robot that should have come back with its genome and did not
            // shows here (the soak test counts these lines).
            log::warn!(
                "robot {}: no state in {}: starting from the paper's start genome",
                opts.robot,
                d.display()
            );
        }
        let brain = crate::swarm::contract::new_brains(cfg, [opts.robot])?.remove(0);
        let robot = Robot {
            brain,
            files,
            restarts: 0,
            report: RobotReport::default(),
        };
        return Ok((robot, None));
    };
    log::warn!(
        "robot {}: continuing after cycle {} from {} (restart {})",
        opts.robot,
        r.cycle,
        opts.state_dir
            .as_deref()
            .unwrap_or(std::path::Path::new("?"))
            .display(),
        r.restarts
    );
    let status = cfg
        .status_due(r.cycle)
        .then(|| status_msg(opts.robot, &r.brain, r.cycle, 0, r.restarts));
    let said = (r.cycle > 0).then(|| Said {
        cycle: r.cycle,
        op: r.op,
        status,
        offer: r.offer.clone(),
    });
    let robot = Robot {
        brain: r.brain,
        files,
        restarts: r.restarts,
        report: RobotReport {
            offers_missed: r.offers_missed,
            ..RobotReport::default()
        },
    };
    Ok((robot, said))
}

/// Runs robot `opts.robot` until the arena ends the run (or SIGTERM, after which it writes
/// its state).
pub async fn run(opts: RobotOptions) -> Result<RobotReport> {
    let cfg = &opts.config;
    if opts.robot as usize >= cfg.robots {
        bail!(
            "robot = {} is out of range (allowed: 0..={} for robots = {})",
            opts.robot,
            cfg.robots - 1,
            cfg.robots
        );
    }
    let (robot, last) = start(&opts)?;
    let sigterm = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
        .context("installing the SIGTERM handler")?;
    let secure = crate::ros::security::from_env(opts.names.enclave.as_deref())?;
    let who = crate::ros::node::Participant::Robot(opts.robot);
    let (mut node, secure) = crate::ros::bus::open(
        opts.domain,
        cfg,
        secure,
        who,
        &opts.namespace,
        &opts.node_name,
    )
    .await?;
    match cfg.distributed.link {
        Link::Dds => {
            let body = TopicBody::new(&mut node, opts.robot, &opts.names).await?;
            live(node, body, robot, last, sigterm, &opts, secure).await
        }
        Link::Local => {
            let viz = cfg.distributed.viz_interval;
            let body = LocalBody::new(&mut node, opts.robot, opts.domain, &opts.names, viz).await?;
            live(node, body, robot, last, sigterm, &opts, secure).await
        }
        Link::Standard => {
            let body =
                crate::ros::standard::StandardBody::new(&mut node, opts.robot, &opts.names, cfg)
                    .await?;
            live(node, body, robot, last, sigterm, &opts, secure).await
        }
    }
}

/// Answers perception `sensed`: a re-sent one of the cycle answered last with the same
/// answer again; a new one after the cycles it missed (`missed_cycle`) with this cycle
/// (`live_cycle`). `last` is then this cycle's answer, `recent_offer` the offer of the cycle
/// answered before it.
async fn answer(
    sensed: &Sensed,
    last: &mut Option<Said>,
    recent_offer: &mut Option<GenomeOffer>,
    robot: &mut Robot,
    body: &mut impl Body,
    topics: &mut Topics,
    opts: &RobotOptions,
) -> Result<()> {
    let t = sensed.cycle;
    match &last {
        Some(said) if t <= said.cycle => {
            // The arena asks again (a lost sample): answer again, the same.
            if t == said.cycle {
                if let Some(st) = &said.status {
                    let _ = topics.status.publish(st.clone());
                }
                body.act(t, &said.op, said.offer.is_some())?;
            }
        }
        _ => {
            let first = last.as_ref().map_or(1, |s| s.cycle + 1);
            for missed in first..t {
                missed_cycle(robot, missed, &opts.config)?;
            }
            let said = live_cycle(robot, sensed, topics, opts, body.dropped()).await?;
            body.act(t, &said.op, said.offer.is_some())?;
            if let Some(previous) = last.take().and_then(|s| s.offer) {
                *recent_offer = Some(previous);
            }
            *last = Some(said);
        }
    }
    Ok(())
}

/// On SIGTERM: the robot's state as of its last answer, saved for its restart.
fn save_on_term(robot: &mut Robot, last: Option<&Said>, opts: &RobotOptions) -> Result<()> {
    if let (Some(files), Some(said)) = (&mut robot.files, last) {
        let missed = robot.report.offers_missed;
        files.save(
            &robot.brain,
            said.cycle,
            said.op,
            said.offer.as_ref(),
            missed,
        )?;
    }
    log::warn!(
        "robot {}: terminated after cycle {}; state saved",
        opts.robot,
        last.map_or(0, |s| s.cycle)
    );
    Ok(())
}

/// The robot's life with its body: the handshake, then a cycle for every perception until the
/// arena ends the run (or SIGTERM).
// The robot's whole life: its node, body, brain and last words, the signal that ends it, its
// options and whether its swarm is secure. Bundling them would only rename them.
#[allow(clippy::too_many_arguments)]
async fn live(
    mut node: crate::ros::bus::Node,
    mut body: impl Body,
    mut robot: Robot,
    mut last: Option<Said>,
    mut sigterm: tokio::signal::unix::Signal,
    opts: &RobotOptions,
    secure: bool,
) -> Result<RobotReport> {
    let cfg = &opts.config;
    let binding = crate::ros::security::Binding::new(secure, cfg.robots)?;
    let mut topics = Topics::open(&mut node, &opts.names, cfg, opts.robot, binding).await?;
    // No spinner: the handshake counts peers from the discovery database
    // (`crate::ros::node::discovered_peers`), and a spinner would subscribe to the ROS graph and /clock.
    let after = last.as_ref().map_or(0, |s| s.cycle);
    let mut next = handshake(
        &node,
        &mut body,
        &topics,
        &robot.brain,
        after,
        robot.restarts,
        opts,
    )
    .await?;
    // After a restart: the own offer of the last cycle answered goes out again (its neighbours
    // may not have heard it before this robot died).
    if let Some(offer) = last.as_ref().and_then(|s| s.offer.as_ref()) {
        publish_offer(offer, &topics)?;
    }
    // Without an arena a robot gives up after `start_timeout_s`, at the start as in the run.
    let silence = Duration::from_secs_f64(cfg.distributed.start_timeout_s);
    let mut recent_offer: Option<GenomeOffer> = None;
    while let Some(sensed) = next {
        let t = sensed.cycle;
        answer(
            &sensed,
            &mut last,
            &mut recent_offer,
            &mut robot,
            &mut body,
            &mut topics,
            opts,
        )
        .await?;
        // The own offer that a neighbour may be waiting for now, sent again while the next
        // perception does not come (under datagram loss): epochs, the offer of the cycle just
        // answered (the neighbours select in it); encounters, that of the cycle before (heard
        // in the cycle the others are in now).
        let recent = match cfg.brain.selection {
            Selection::Epochs => last.as_ref().and_then(|s| s.offer.as_ref()),
            Selection::Encounters => recent_offer.as_ref().filter(|o| o.cycle + 1 == t),
        };
        next = tokio::select! {
            s = wait_offering(&mut body, &topics, recent, silence) => s.map_err(|_| no_arena(opts))??,
            _ = sigterm.recv() => {
                save_on_term(&mut robot, last.as_ref(), opts)?;
                None
            }
        };
    }
    robot.report.dropped = body.dropped() + topics.inbox.dropped;
    robot.report.cycles_stood_still = robot.brain.stats().cycles_stood_still;
    Ok(robot.report)
}
