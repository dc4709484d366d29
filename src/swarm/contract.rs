//! The contract both runners share: what a swarm shows its observers ([`SwarmView`]), the
//! observer hook itself ([`Observer`]), the run's totals and figures (mean fitness, checksum, the
//! fittest robot), the one brain constructor, and the mapping between the brain's and the
//! arena's types. The embedded runner ([`crate::swarm::runner::Swarm`]) and the distributed arena node
//! (`crate::ros::arena`) both implement [`SwarmView`], and the recorder reads either through
//! it, which is what makes their results folders comparable byte for byte.

use crate::swarm::config::RunConfig;
use arena_sim::{Action, Command, World};
use robot_node::{
    BehaviourCmd, BehaviourOp, Brain, BrainState, Genome, GenomeOffer, Perception, Status,
};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// What observers (the recorder, progress) read of a swarm, whichever runner holds it: the
/// embedded [`crate::swarm::runner::Swarm`] answers from its brains, the distributed arena node from the status
/// reports of its robot processes. Recording both through this one view is what makes their
/// results folders comparable byte for byte.
pub trait SwarmView {
    /// The arena's side, which both runners keep alike.
    fn arena(&self) -> &Arena;
    fn config(&self) -> &RunConfig {
        &self.arena().cfg
    }
    /// The cycle last completed (0 before the first).
    fn cycle(&self) -> u64 {
        self.arena().cycle
    }
    fn totals(&self) -> &Totals {
        &self.arena().totals
    }
    fn world(&self) -> &World {
        &self.arena().world
    }
    /// Robot `i`'s status at the end of the last cycle (the last one it reported, for a robot
    /// process that went silent).
    fn status(&self, i: usize) -> Status;
    /// Σ over cycles of robot `i`'s fitness at the end of each cycle.
    fn fitness_sum(&self, i: usize) -> f64;
    /// Robot `i`'s genome: both genes and both automata (typed; a robot process's automata are
    /// parsed once, when its status arrives).
    fn genome(&self, i: usize) -> &Genome;
    /// What belongs to this runner in a checkpoint.
    fn side(&self) -> Side;
    /// Robots missing now (robot processes that stopped answering; 0 in one process).
    fn missing(&self) -> usize {
        0
    }
    /// What the last cycle exchanged between the brains and the arena, where this runner holds
    /// it (the embedded one; the arena node does not see the robots' offers to each other).
    fn exchange(&self) -> Option<Exchange<'_>> {
        None
    }
}

/// What the last cycle exchanged, as the distributed swarm's topics would carry it: the
/// observers that show or record an embedded run ([`crate::protocol::wire::Tap`]) read it.
#[derive(Clone, Copy, Debug)]
pub struct Exchange<'a> {
    /// Each robot's operation in that cycle.
    pub ops: &'a [BehaviourOp],
    /// The offers made in that cycle, by robot (empty when nobody offered).
    pub offers: &'a [Option<GenomeOffer>],
    /// Encounter selection: by robot, whose offers of that cycle it hears in the next.
    pub heard: &'a [Vec<u32>],
}

/// The arena's side of a swarm, as both runners keep it: the run's configuration, the world,
/// the totals and the cycle count. The embedded runner steps it with its brains' operations,
/// the arena node with the operations its robots sent.
#[derive(Clone, Debug)]
pub struct Arena {
    pub cfg: RunConfig,
    pub world: World,
    pub totals: Totals,
    /// The cycle last completed (0 before the first).
    pub cycle: u64,
}

impl Arena {
    /// Robots at random places (arena stream of `cfg.seed`), before the first cycle.
    pub fn new(cfg: &RunConfig) -> anyhow::Result<Arena> {
        Ok(Arena {
            world: World::random(&cfg.arena, cfg.robots, cfg.seed)?,
            cfg: cfg.clone(),
            totals: Totals::default(),
            cycle: 0,
        })
    }

    /// Completes the next cycle: the world applies `actions` (step 3 of the cycle in `crate::swarm::runner`),
    /// computing every robot's sensors, or with `needed` only the sensors `needed(i)` of robot
    /// `i` (bit `k` for sensor `k + 1`); the cycle's events are counted (`epoch`: it was a
    /// reproduction cycle).
    pub fn step(&mut self, actions: &[Action], epoch: bool, needed: Option<&dyn Fn(usize) -> u8>) {
        let reports = match needed {
            None => self.world.step(actions),
            Some(f) => self.world.step_masked(actions, f),
        };
        self.totals.add(reports, epoch);
        self.cycle += 1;
    }
}

/// Side effects of a run hang off this trait; `()` observes nothing. A runner calls
/// `begin` once before the first cycle, `cycle` after every cycle, and `end` once after the
/// last, so no caller finishes an observer by hand.
pub trait Observer {
    /// Before the first cycle, with the swarm in its start state.
    fn begin(&mut self, _swarm: &dyn SwarmView) {}
    /// After every cycle, with the swarm in its state at the end of that cycle.
    fn cycle(&mut self, _swarm: &dyn SwarmView) {}
    /// After the last cycle, with what describes the execution (wall time, the runner's
    /// counters).
    fn end(&mut self, _swarm: &dyn SwarmView, _execution: &Execution) {}
}

impl Observer for () {}

impl<T: Observer + ?Sized> Observer for &mut T {
    fn begin(&mut self, s: &dyn SwarmView) {
        (**self).begin(s);
    }
    fn cycle(&mut self, s: &dyn SwarmView) {
        (**self).cycle(s);
    }
    fn end(&mut self, s: &dyn SwarmView, e: &Execution) {
        (**self).end(s, e);
    }
}

impl<T: Observer> Observer for Option<T> {
    fn begin(&mut self, s: &dyn SwarmView) {
        if let Some(o) = self {
            o.begin(s);
        }
    }
    fn cycle(&mut self, s: &dyn SwarmView) {
        if let Some(o) = self {
            o.cycle(s);
        }
    }
    fn end(&mut self, s: &dyn SwarmView, e: &Execution) {
        if let Some(o) = self {
            o.end(s, e);
        }
    }
}

impl<A: Observer, B: Observer> Observer for (A, B) {
    fn begin(&mut self, s: &dyn SwarmView) {
        self.0.begin(s);
        self.1.begin(s);
    }
    fn cycle(&mut self, s: &dyn SwarmView) {
        self.0.cycle(s);
        self.1.cycle(s);
    }
    fn end(&mut self, s: &dyn SwarmView, e: &Execution) {
        self.0.end(s, e);
        self.1.end(s, e);
    }
}

/// What describes the execution rather than the run: excluded when comparing two summaries.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Execution {
    /// `embedded` or `distributed`.
    pub runner: String,
    pub wall_time_s: f64,
    pub cycles_per_s: f64,
    pub host: String,
    pub version: String,
    /// Distributed runs: robot processes that had stopped answering by the end.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub missing_robots: Vec<u32>,
    /// Distributed runs: malformed messages the arena counted and dropped.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub dropped_messages: u64,
    /// Distributed runs: perceptions the arena sent again because no answer had come in time
    /// (a lost datagram, or a robot still waiting for its neighbours' offers).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub resent_perceptions: u64,
    /// Distributed runs: seconds until every robot was ready (discovery).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub startup_s: Option<f64>,
    /// Distributed runs: every interval in which a robot was missing (it kept still, nobody
    /// waited for it).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub absences: Vec<Absence>,
    /// Distributed runs: how many times a robot process came back from its state file (a
    /// restart after it died, counted by the robots themselves).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub rejoined: u64,
    /// Distributed runs: cycles that robots stood still with their brain off (down, then
    /// resumed from a state older than the arena's cycle), summed over robots.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub cycles_stood_still: u64,
    /// Distributed runs: genome offers the robots received, summed over their last statuses
    /// (`RobotStatus.offers_heard`; a restarted process counts from its restart).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub offers_heard: u64,
    /// The cycles after which this run was resumed from a checkpoint (`--resume`), in order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub resumed_after: Vec<u64>,
    /// Why this run is not the run the embedded runner gives for its configuration (robots
    /// missing or standing still, neighbour offers missed, the realtime clock); absent when
    /// nothing disturbed it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub deviation: Option<String>,
    /// The run was stopped (SIGTERM, SIGINT) after this cycle, before its last: the summary is
    /// of the cycles so far, and the run goes on with `--resume` from its newest checkpoint.
    /// Set by the recorder, which sees where the run ended.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interrupted_after: Option<u64>,
}

/// An interval of cycles in which robot `robot` was missing: from `from` (the first cycle it
/// did not answer) to `to` (the last; `None`: still missing at the end).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Absence {
    pub robot: u32,
    pub from: u64,
    pub to: Option<u64>,
}

/// For `skip_serializing_if`: counters that are 0 stay out of the JSON.
pub fn is_zero(v: &u64) -> bool {
    *v == 0
}

impl Execution {
    pub fn new(runner: &str, wall_time_s: f64, cycles: u64) -> Execution {
        Execution {
            runner: runner.to_string(),
            wall_time_s,
            cycles_per_s: cycles as f64 / wall_time_s.max(1e-9),
            host: std::fs::read_to_string("/proc/sys/kernel/hostname")
                .map(|s| s.trim().to_string())
                .unwrap_or_else(|_| "unknown".into()),
            version: env!("CARGO_PKG_VERSION").to_string(),
            missing_robots: Vec::new(),
            dropped_messages: 0,
            resent_perceptions: 0,
            startup_s: None,
            absences: Vec::new(),
            rejoined: 0,
            cycles_stood_still: 0,
            offers_heard: 0,
            resumed_after: Vec::new(),
            deviation: None,
            interrupted_after: None,
        }
    }
}

/// What belongs to one runner.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Side {
    /// The embedded runner: every brain, and (encounter selection) the offers of the last cycle
    /// and who hears them in the next.
    Embedded {
        brains: Vec<BrainState>,
        said: Vec<Option<GenomeOffer>>,
        heard: Vec<Vec<u32>>,
    },
    /// The arena node: the roster (every robot's newest report, missing flags, counters) and
    /// who hears whose offer in the next cycle.
    Distributed {
        roster: RosterState,
        heard: Vec<Vec<u32>>,
    },
}

/// The arena node's roster as data: by robot, its newest report and whether it is missing,
/// and the counters of the protocol so far.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RosterState {
    pub reports: Vec<Option<Report>>,
    pub missing: Vec<bool>,
    /// Per robot, the cycle of its newest offer already passed on (encounter selection).
    pub offer_listed: Vec<u64>,
    pub dropped: u64,
    pub resent: u64,
    /// The intervals in which robots were missing so far.
    pub absences: Vec<Absence>,
}

/// A robot's status report as the arena node keeps it (typed, its automata parsed once on
/// arrival, `crate::protocol::convert::report`) and a checkpoint holds it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// The cycle at whose end it was taken.
    pub cycle: u64,
    pub status: Status,
    /// Σ over cycles 1..=cycle of the robot's fitness at the end of each.
    pub fitness_sum: f64,
    pub genome: Genome,
    /// Neighbour offers the robot missed so far (a lockstep run with any is not the embedded
    /// run).
    pub offers_missed: u64,
    /// Genome offers its process received since it started (`RobotStatus.offers_heard`).
    #[serde(default)]
    pub offers_heard: u64,
}

/// Running totals over the run, as the arena counts them.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Totals {
    /// Gate passings over the whole swarm, since the start.
    pub passings: u64,
    /// Collisions over the whole swarm, since the start.
    pub collisions: u64,
    /// Reproduction epochs so far.
    pub epochs: u64,
}

impl Totals {
    /// Adds one cycle's reports; `epoch`: the cycle was a reproduction cycle.
    pub fn add(&mut self, reports: &[arena_sim::Report], epoch: bool) {
        for r in reports {
            self.passings += r.passed as u64;
            self.collisions += r.collided as u64;
        }
        self.epochs += epoch as u64;
    }
}

/// The run's mean fitness so far: averaged over robots and cycles (docs/MODEL.md D14).
pub fn mean_fitness(s: &dyn SwarmView) -> f64 {
    let n = s.config().robots;
    let sum: f64 = (0..n).map(|i| s.fitness_sum(i)).sum();
    sum / n as f64 / s.cycle().max(1) as f64
}

/// A checksum of the whole state (poses, counters, fitness, genes, automata): equal states
/// give equal checksums on every platform (FNV-1a over a fixed byte encoding; each genome
/// enters as its canonical encoding, [`Genome::canonical`]).
pub fn checksum(s: &dyn SwarmView) -> String {
    let mut h = Fnv::default();
    h.u64(s.cycle());
    for (i, body) in s.world().bodies().iter().enumerate() {
        let st = s.status(i);
        for v in [body.pose.x, body.pose.y, body.pose.heading, st.fitness] {
            h.u64(v.to_bits());
        }
        h.u64(body.collisions);
        h.u64(body.passings);
        h.bytes(&s.genome(i).canonical());
        h.u64(st.state.map_or(0, |s| s as u64 + 1));
    }
    format!("{:016x}", h.0)
}

/// Encounter selection, for both runners: who hears whom. `heard[i]` becomes the robots among
/// robot `i`'s k nearest now (before the world moves) that `offered` in this cycle; robot `i`
/// hears their offers in the next cycle (docs/MODEL.md, "in range over time").
pub fn listen(world: &World, k: usize, offered: &[bool], heard: &mut [Vec<u32>]) {
    let any = offered.contains(&true);
    for (i, h) in heard.iter_mut().enumerate() {
        h.clear();
        if any {
            h.extend(
                world
                    .neighbours(i, k)
                    .into_iter()
                    .filter(|&j| offered[j as usize]),
            );
        }
    }
}

/// The fittest robot (ties: lower id).
pub fn best(s: &dyn SwarmView) -> usize {
    let mut best = 0;
    for i in 1..s.config().robots {
        if s.status(i).fitness > s.status(best).fitness {
            best = i;
        }
    }
    best
}

/// The arena's action for a behavioural operation.
pub fn action_of(op: &BehaviourOp) -> Action {
    let command = match op.cmd {
        BehaviourCmd::Move => Command::Move,
        BehaviourCmd::TurnLeft => Command::TurnLeft,
        BehaviourCmd::TurnRight => Command::TurnRight,
        BehaviourCmd::Stop => Command::Stop,
        BehaviourCmd::Idle => Command::Idle,
    };
    Action::new(command, op.x)
}

/// A robot's perception from the arena's report.
pub fn perception_of(r: &arena_sim::Report) -> Perception {
    Perception {
        ir: r.ir,
        collisions: r.collided as u32,
        passings: r.passed as u32,
    }
}

/// The brains of robots `ids` at the start of a run of `cfg` (the paper's start, or
/// `cfg.start`, whose automata are parsed once here): the one constructor that the embedded
/// runner, the robot node and the arena (for robots that never report) share.
pub fn new_brains(
    cfg: &RunConfig,
    ids: impl IntoIterator<Item = u32>,
) -> anyhow::Result<Vec<Brain>> {
    let brain_cfg = Arc::new(cfg.brain.clone());
    let start = cfg.start.automata()?;
    ids.into_iter()
        .map(|i| {
            let mut b = Brain::new(i, cfg.seed, Arc::clone(&brain_cfg));
            if cfg.start.applies_to(i as usize, cfg.robots)
                && let Some((behaviour, translator)) = &start
            {
                b.start_from(behaviour, translator.as_ref())
                    .map_err(|e| anyhow::anyhow!("start: {e}"))?;
            }
            Ok(b)
        })
        .collect()
}

/// FNV-1a, 64 bit: a tiny hash that is the same everywhere (unlike `DefaultHasher`).
struct Fnv(u64);

impl Default for Fnv {
    fn default() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    fn bytes(&mut self, b: &[u8]) {
        self.u64(b.len() as u64);
        for &x in b {
            self.0 = (self.0 ^ x as u64).wrapping_mul(0x0100_0000_01b3);
        }
    }
    fn u64(&mut self, v: u64) {
        for x in v.to_le_bytes() {
            self.0 = (self.0 ^ x as u64).wrapping_mul(0x0100_0000_01b3);
        }
    }
}
/// The swarm's running totals at a row, to count the next row's interval from.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Marks {
    pub cycle: u64,
    pub passings: u64,
    pub collisions: u64,
    /// Forward distance driven by all robots together, mm.
    pub travelled: f64,
    /// The fitness books of all robots together (`robot_node::fitness::Books`, summed term by
    /// term; checkpoints written before issue 41 start them at 0).
    #[serde(default)]
    pub books: robot_node::fitness::Books,
}

impl Marks {
    pub fn of(s: &dyn SwarmView) -> Marks {
        Marks {
            cycle: s.cycle(),
            passings: s.totals().passings,
            collisions: s.totals().collisions,
            travelled: s.world().bodies().iter().map(|b| b.travelled).sum(),
            books: (0..s.config().robots).fold(robot_node::fitness::Books::default(), |b, i| {
                b.add_scaled(&s.status(i).books, 1.0)
            }),
        }
    }
}
