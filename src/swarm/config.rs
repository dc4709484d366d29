//! The configuration of a whole run: swarm size, length, seed, the brains' and the arena's
//! configurations, and what to record. One typed struct, filled in layers:
//!
//! ```text
//! defaults (the paper's Table 1 and Sec. 5)  →  --config FILE (TOML)  →  --set key=value …
//!   →  --seed / --mode  →  validate (names the field and its allowed range)
//! ```
//!
//! The layers are merged as TOML values before deserializing, so a partial table in a file or a
//! dotted `--set brain.translator_mutation.epsilon=0.0005` keeps the defaults of every other field,
//! and unknown keys are rejected at every level.

use anyhow::{Context, Result, anyhow, bail};
use arena_sim::ArenaConfig;
use robot_node::{BrainConfig, Mode};
use serde::{Deserialize, Serialize};

/// The robots whose poses the recorder keeps for the trajectory picture: ids below this.
pub const TRACKED_ROBOTS: usize = 100;

/// The most time-series rows a run writes (`cycles / record.interval`): a million rows are
/// about 200 MB once read back for the plot.
pub const MAX_ROWS: u64 = 1_000_000;
/// The most poses the recorder keeps for the trajectory picture (tracked robots ×
/// `record.trajectory_cycles`): 10⁷ poses are 320 MB.
pub const MAX_POSES: u64 = 10_000_000;

/// What a run records besides its summary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RecordConfig {
    /// Cycles between rows of the time series.
    pub interval: u64,
    /// How many robots the trajectory picture shows: the fittest at the end among robots
    /// 0..=99 (the recorder keeps the poses of the first 100 robots only, so that memory stays
    /// bounded: 100 × `trajectory_cycles` poses).
    pub trajectory_robots: usize,
    /// How many final cycles the trajectory picture covers.
    pub trajectory_cycles: u64,
    /// Also write `trace.csv`: the state checksum after every cycle (to compare two runs
    /// cycle by cycle; robot processes then report their status every cycle).
    pub trace: bool,
    /// Also write `loss.json`: what the probe of lost behaviour counted (issue 41;
    /// `crate::swarm::loss`). Embedded runs only (it reads every robot every cycle).
    pub loss_probe: bool,
}

impl Default for RecordConfig {
    fn default() -> Self {
        RecordConfig {
            interval: 100,
            trajectory_robots: 3,
            trajectory_cycles: 3000,
            trace: false,
            loss_probe: false,
        }
    }
}

/// Robots that start from a given behaviour (and translator) instead of the paper's start
/// (Sec. 5: the empty behaviour and the universal translator `u`): for hand-written baselines
/// (with mutation off, a hand-written swarm) and invasion experiments. Each such robot carries
/// genes that decode to exactly these automata (`robot_node::Brain::start_from`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StartConfig {
    /// The behaviour automaton in the text form (`docs/MODEL.md`); empty: the paper's start.
    pub behaviour: String,
    /// A file with the behaviour in the text form. It is read when the configuration is built
    /// and its text goes into `behaviour`, so a stored `config.toml` repeats the run without it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub behaviour_file: Option<std::path::PathBuf>,
    /// The translator automaton (MAPT) in the text form; empty: `u`. It must decode the
    /// behaviour's gene to the behaviour (as `u` does).
    pub translator: String,
    /// A file with the translator, read like `behaviour_file`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub translator_file: Option<std::path::PathBuf>,
    /// How many robots start from it, the first ones by id (none: all of them).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robots: Option<usize>,
}

impl StartConfig {
    /// Reads the files into the texts (see `behaviour_file`).
    fn read_files(&mut self) -> Result<()> {
        for (file, text, key) in [
            (
                &mut self.behaviour_file,
                &mut self.behaviour,
                "start.behaviour_file",
            ),
            (
                &mut self.translator_file,
                &mut self.translator,
                "start.translator_file",
            ),
        ] {
            if let Some(path) = file.take() {
                *text = crate::util::io::read_input(&path, crate::util::io::Limit::AUTOMATON)
                    .with_context(|| format!("{key} = {}", path.display()))?;
            }
        }
        Ok(())
    }

    /// The start automata, parsed; `None` for the paper's start.
    pub fn automata(&self) -> Result<Option<(robot_node::Marb, Option<robot_node::Mapt>)>> {
        if self.behaviour.trim().is_empty() {
            if !self.translator.trim().is_empty() {
                bail!("start.translator is set without start.behaviour");
            }
            return Ok(None);
        }
        let b = robot_node::text::parse(&self.behaviour)
            .map_err(|e| anyhow!("start.behaviour: {e}"))?;
        let t = if self.translator.trim().is_empty() {
            None
        } else {
            Some(
                robot_node::text::parse(&self.translator)
                    .map_err(|e| anyhow!("start.translator: {e}"))?,
            )
        };
        Ok(Some((b, t)))
    }

    /// Whether robot `i` of `n` starts from the given behaviour.
    pub fn applies_to(&self, i: usize, n: usize) -> bool {
        !self.behaviour.trim().is_empty() && i < self.robots.unwrap_or(n)
    }
}

/// How the arena node steps the world (`distributed.clock`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum ClockMode {
    /// Wait for every robot's operation of cycle t (up to `timeout_s`), then step: the run is
    /// the embedded runner's, cycle by cycle.
    Lockstep,
    /// Step every `period_ms` whatever has arrived, as a real robot's world does; late
    /// operations apply when they arrive.
    Realtime,
}

/// The name a value of a configuration enum has in a file and on the command line (clap's and
/// serde's lowercase names agree).
fn enum_name(v: &impl clap::ValueEnum) -> String {
    v.to_possible_value()
        .map(|p| p.get_name().to_string())
        .unwrap_or_default()
}

impl std::fmt::Display for ClockMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(&enum_name(self))
    }
}

/// Where DDS discovery looks for peers (`distributed.discovery`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Discovery {
    /// Only 127.0.0.1 (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST): the swarm stays on this host.
    Localhost,
    /// Every interface: robots on other hosts of the subnet (a real swarm).
    Subnet,
}

/// How a simulated robot's body reaches the arena (`distributed.link`): the per-cycle
/// perception and operation. Status, genome offers and the tool topics go over DDS either way.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Link {
    /// The `perception` and `operation` topics, every cycle: what a ROS 2 tool or a robot on
    /// another host sees and speaks.
    Dds,
    /// Arena and robots on one host (one network namespace): Unix datagrams carrying the same
    /// CDR payloads (`crate::ros::local`), one system call and one wake-up per message; the
    /// two topics are still published, every `viz_interval` cycles, for tools.
    Local,
    /// Standard ROS 2 interfaces, as a robot driver or a simulator offers them: the IR sensors
    /// as `sensor_msgs/Range` on `ir`, motion as `geometry_msgs/Twist` on `cmd_vel`, crashes and
    /// gate passings on `events`, who is in range on `neighbours`; the robot acts on its own
    /// clock. Realtime only: a Twist names no cycle, so nobody can wait for a cycle's answer.
    Standard,
}

impl std::fmt::Display for Link {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(&enum_name(self))
    }
}

/// The middleware the nodes speak (`distributed.middleware`; docs/PROTOCOL.md, "Discovery and
/// the network"). The messages, their CDR and the topics' names are the same on both.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Middleware {
    /// DDS (ros2-client on rustdds): no broker, discovery by multicast or named peers.
    Dds,
    /// Zenoh, as ROS 2's rmw_zenoh speaks it: every node a client of its host's router.
    Zenoh,
}

impl std::fmt::Display for Middleware {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Middleware::Dds => "dds",
            Middleware::Zenoh => "zenoh",
        })
    }
}

/// How genome offers reach the robots that select among them (`distributed.offers`;
/// docs/PROTOCOL.md, "Genome offers"). Either way every robot publishes its own offer on
/// `/genome_offers` and selects onboard among those it hears; nobody selects for anyone else.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Offers {
    /// The arena, which simulates the field and so each robot's communication range, passes
    /// each offer on to the robots in its sender's range, on their `offers` topics: a robot
    /// receives its k neighbours' offers per epoch, O(k), and matches no other robot.
    Relayed,
    /// Every robot reads `/genome_offers` and keeps its neighbours' offers: O(N) offers per
    /// robot and epoch, and every robot matches every other (robots without an arena: real
    /// robots on one radio network).
    Shared,
}

impl std::fmt::Display for Offers {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(&enum_name(self))
    }
}

/// The distributed swarm: the arena node's clock and the processes' timeouts. The embedded
/// runner ignores this section; nothing in it changes the model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DistributedConfig {
    pub clock: ClockMode,
    /// Realtime clock: the cycle period, ms (the Jasmine IIIp's ~11 ms: 300,000 cycles ≈ 55 min).
    pub period_ms: f64,
    /// Lockstep: how long the arena waits for a robot's operation, s; then the robot keeps
    /// still for that cycle, is reported missing, and the run goes on without waiting for it.
    pub timeout_s: f64,
    /// How long a robot waits for its neighbours' genome offers in a reproduction epoch, s.
    pub offer_timeout_s: f64,
    /// How long the arena waits at the start for every robot to report ready, s.
    pub start_timeout_s: f64,
    /// The share of the robots that must be ready within `start_timeout_s` (0 < share ≤ 1;
    /// default 1: all); with fewer the arena exits with an error naming the others, and writes
    /// no summary.
    pub ready_share: f64,
    /// Cycles between publications of the robots' poses and markers (0: never); with
    /// `link = "local"`, of the perceptions and operations on their topics too.
    pub viz_interval: u64,
    pub discovery: Discovery,
    /// With `discovery = "subnet"`: the networks (CIDR, e.g. `"10.77.0.0/24"`) whose interfaces
    /// DDS uses, for discovery and data; empty: every interface. A host uses its interfaces
    /// with an address in one of them (a real swarm's subnet, not the office network).
    pub networks: Vec<String>,
    /// How the robots' bodies reach the arena: `"dds"` (default), `"local"` (same host only) or
    /// `"standard"` (standard ROS 2 interfaces, realtime clock only).
    pub link: Link,
    /// How genome offers reach the robots: `"relayed"` (default: by the arena, to the robots in
    /// range) or `"shared"` (every robot reads every offer on `/genome_offers`).
    pub offers: Offers,
    /// DDS: a best-effort sample (perceptions, operations) goes out from the thread that
    /// writes it when every reader of its topic has a resolved unicast route, instead of through
    /// rustdds's event loop (one thread hand-off less per message; a rustdds patch,
    /// vendor/README.md). Default true; false sends everything through the event loop.
    pub direct_send: bool,
    /// The middleware under the nodes: `"dds"` (default: ros2-client on rustdds) or `"zenoh"`
    /// (rmw_zenoh's key expressions and liveliness tokens, through a Zenoh router).
    pub middleware: Middleware,
    /// With `middleware = "zenoh"`: the router every node of this host connects to, as a Zenoh
    /// endpoint; `evoswarm launch` starts it (`evoswarm router`) unless told not to.
    pub zenoh_router: String,
    /// With `middleware = "zenoh"`: other hosts' routers that this host's router connects to
    /// (a swarm over several hosts), as Zenoh endpoints.
    pub zenoh_routers: Vec<String>,
    /// Cycles between checkpoints of the run (0: none): the arena node's, and the embedded
    /// runner's too (`evoswarm run --resume`). The newest two are kept in `<out>/checkpoints/`;
    /// robot processes keep their state of the same cycles (docs/PROTOCOL.md, "Resume").
    pub checkpoint_interval: u64,
    /// How many times `evoswarm launch` (and `swarm.sh`) starts a robot process again that died,
    /// per robot, resuming from its state file (0: never).
    pub respawn: u32,
}

impl DistributedConfig {
    /// `networks`, parsed; an entry that is not a network names itself.
    pub fn networks(&self) -> Result<Vec<ipnet::IpNet>> {
        self.networks
            .iter()
            .map(|n| {
                n.parse::<ipnet::IpNet>().map_err(|e| {
                    anyhow!(
                        "distributed.networks: {n:?} is not a network ({e}; allowed: CIDR \
                         notation such as \"10.77.0.0/24\")"
                    )
                })
            })
            .collect()
    }
}

impl Default for DistributedConfig {
    fn default() -> Self {
        DistributedConfig {
            clock: ClockMode::Lockstep,
            period_ms: 11.0,
            timeout_s: 5.0,
            offer_timeout_s: 2.0,
            start_timeout_s: 60.0,
            ready_share: 1.0,
            viz_interval: 10,
            discovery: Discovery::Localhost,
            networks: Vec::new(),
            link: Link::Dds,
            offers: Offers::Relayed,
            direct_send: true,
            middleware: Middleware::Dds,
            zenoh_router: "tcp/127.0.0.1:7447".into(),
            zenoh_routers: Vec::new(),
            checkpoint_interval: 10_000,
            respawn: 3,
        }
    }
}

/// A whole run (defaults: the paper's setup, Sec. 5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunConfig {
    /// Number of robots (paper: 30).
    pub robots: usize,
    /// Number of cycles (paper: 300,000, about 55 minutes of a real robot).
    pub cycles: u64,
    /// The run seed: robot `i` draws from stream `i + 1`, the arena from stream 0.
    pub seed: u64,
    pub brain: BrainConfig,
    pub arena: ArenaConfig,
    pub start: StartConfig,
    pub record: RecordConfig,
    pub distributed: DistributedConfig,
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            robots: 30,
            cycles: 300_000,
            seed: 1,
            brain: BrainConfig::default(),
            arena: ArenaConfig::default(),
            start: StartConfig::default(),
            record: RecordConfig::default(),
            distributed: DistributedConfig::default(),
        }
    }
}

impl RunConfig {
    /// Checks every field against its allowed range.
    pub fn validate(&self) -> Result<()> {
        range(
            (1..=100_000).contains(&self.robots),
            "robots",
            self.robots.to_string(),
            "1..=100000",
        )?;
        range(
            (1..=10_000_000_000).contains(&self.cycles),
            "cycles",
            self.cycles.to_string(),
            "1..=10^10",
        )?;
        // TOML integers are 64-bit signed: a larger seed would write a config.toml that
        // cannot be read back.
        range(
            self.seed <= i64::MAX as u64,
            "seed",
            self.seed.to_string(),
            "0..=9223372036854775807 (2^63 − 1, what a TOML file can hold)",
        )?;
        self.brain.validate().map_err(|e| anyhow!("brain.{e}"))?;
        self.arena.validate().map_err(|e| anyhow!("arena.{e}"))?;
        if let Some(n) = self.start.robots {
            range(
                n <= self.robots,
                "start.robots",
                n.to_string(),
                &format!("0..={} (robots)", self.robots),
            )?;
        }
        if let Some((b, t)) = self.start.automata()? {
            let mut brain = robot_node::Brain::new(0, 0, std::sync::Arc::new(self.brain.clone()));
            brain
                .start_from(&b, t.as_ref())
                .map_err(|e| anyhow!("start: {e}"))?;
        }
        self.validate_record()?;
        self.distributed.validate()
    }

    /// Checks `record.*`, with the limits that depend on the run's length and size.
    fn validate_record(&self) -> Result<()> {
        let r = &self.record;
        range(
            r.interval >= 1,
            "record.interval",
            r.interval.to_string(),
            "1.. cycles",
        )?;
        range(
            r.trajectory_robots <= 100,
            "record.trajectory_robots",
            r.trajectory_robots.to_string(),
            "0..=100",
        )?;
        // Memory that grows with the run's length: the time series is read whole to be
        // plotted (about 200 bytes a row), the trajectory window is kept (32 bytes a pose).
        let rows = self.cycles / r.interval.max(1);
        range(
            rows <= MAX_ROWS,
            "record.interval",
            r.interval.to_string(),
            &format!(
                "{}.. cycles for cycles = {} (at most {MAX_ROWS} time-series rows)",
                self.cycles.div_ceil(MAX_ROWS),
                self.cycles
            ),
        )?;
        let tracked = self.robots.min(TRACKED_ROBOTS) as u64;
        range(
            tracked.saturating_mul(r.trajectory_cycles) <= MAX_POSES,
            "record.trajectory_cycles",
            r.trajectory_cycles.to_string(),
            &format!(
                "0..={} for {tracked} tracked robots (at most {MAX_POSES} poses kept)",
                MAX_POSES / tracked.max(1)
            ),
        )?;
        Ok(())
    }

    /// Whether the run writes a checkpoint after cycle `t` (every
    /// `distributed.checkpoint_interval`, never after the last cycle), and robot processes keep
    /// their state of that cycle.
    pub fn checkpoint_due(&self, t: u64) -> bool {
        let every = self.distributed.checkpoint_interval;
        every > 0 && t.is_multiple_of(every) && t < self.cycles
    }

    /// Whether a robot reports its status at the end of cycle `t`: every record interval, at
    /// the last cycle, and every cycle with tracing on. The one rule that the robot node (when
    /// to publish) and the arena (when to wait for it) share.
    pub fn status_due(&self, t: u64) -> bool {
        t.is_multiple_of(self.record.interval) || t == self.cycles || self.record.trace
    }

    /// The effective configuration as TOML (what a results folder stores as `config.toml`).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a RunConfig always serializes")
    }

    /// The configuration in the TOML file `path` (a results folder's `config.toml`), validated.
    pub fn read(path: &std::path::Path) -> Result<RunConfig> {
        let text = crate::util::io::read_input(path, crate::util::io::Limit::CONFIG)?;
        Layers {
            file: Some((path.display().to_string(), text)),
            ..Layers::default()
        }
        .build()
    }
}

impl DistributedConfig {
    /// Checks `distributed.*`.
    fn validate(&self) -> Result<()> {
        let d = self;
        let secs = |v: f64, field: &str, lo: f64| {
            range(
                v.is_finite() && v >= lo && v <= 3600.0,
                field,
                v.to_string(),
                &format!("{lo}..=3600"),
            )
        };
        secs(d.period_ms, "distributed.period_ms", 0.1)?;
        secs(d.timeout_s, "distributed.timeout_s", 0.001)?;
        secs(d.offer_timeout_s, "distributed.offer_timeout_s", 0.0)?;
        secs(d.start_timeout_s, "distributed.start_timeout_s", 0.1)?;
        range(
            d.ready_share > 0.0 && d.ready_share <= 1.0,
            "distributed.ready_share",
            d.ready_share.to_string(),
            "0 < share <= 1 (1: every robot)",
        )?;
        range(
            d.respawn <= 1000,
            "distributed.respawn",
            d.respawn.to_string(),
            "0..=1000 restarts per robot",
        )?;
        d.networks()?;
        if d.link == Link::Standard && d.clock != ClockMode::Realtime {
            return Err(anyhow!(
                "distributed.link = \"standard\" needs distributed.clock = \"realtime\" (it is \
                 \"{}\"): a cmd_vel Twist names no cycle, so the arena cannot wait for a \
                 cycle's answer",
                d.clock
            ));
        }
        Ok(())
    }
}

/// `Ok` when `ok`, else the error that `field = value` is out of range, naming what is allowed.
fn range(ok: bool, field: &str, value: String, allowed: &str) -> Result<()> {
    if ok {
        Ok(())
    } else {
        Err(anyhow!(
            "{field} = {value} is out of range (allowed: {allowed})"
        ))
    }
}

/// Parses the value of `--set key=value` as a TOML value (numbers, booleans, strings, arrays);
/// a bare word that is not valid TOML is taken as a string (`--set brain.mode=fixed`).
pub fn parse_value(v: &str) -> toml::Value {
    let doc = format!("v = {v}");
    match toml::from_str::<toml::Table>(&doc) {
        Ok(mut t) => t.remove("v").expect("parsed"),
        Err(_) => toml::Value::String(v.to_string()),
    }
}

/// Puts `value` at the dotted `path` into `table`, creating tables on the way.
fn set_path(table: &mut toml::Table, path: &str, value: toml::Value) -> Result<()> {
    let mut keys: Vec<&str> = path.split('.').collect();
    if keys.iter().any(|k| k.is_empty()) {
        bail!("`{path}` is not a valid key (use dotted names like brain.t_mut)");
    }
    let last = keys.pop().expect("non-empty");
    let mut t = table;
    for k in keys {
        let entry = t
            .entry(k.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        t = entry
            .as_table_mut()
            .ok_or_else(|| anyhow!("`{k}` in `{path}` is a value, not a section"))?;
    }
    t.insert(last.to_string(), value);
    Ok(())
}

/// Merges `over` into `base`, table by table.
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// The layers of a configuration as the command line gives them.
#[derive(Clone, Debug, Default)]
pub struct Layers {
    /// TOML text of a `--config` file, with its name for messages.
    pub file: Option<(String, String)>,
    /// ROS parameters (`--params-file`, then `-p key:=value`), dotted keys, applied before `set`.
    pub params: Vec<(String, toml::Value)>,
    /// `--set key=value` pairs in order.
    pub set: Vec<String>,
    pub seed: Option<u64>,
    pub mode: Option<Mode>,
}

impl Layers {
    /// Builds and validates the configuration (see the module docs for the order).
    pub fn build(&self) -> Result<RunConfig> {
        self.build_on(&RunConfig::default())
    }

    /// Like [`Layers::build`] on top of another base configuration.
    pub fn build_on(&self, base: &RunConfig) -> Result<RunConfig> {
        let mut table = toml::Table::try_from(base).expect("a RunConfig serializes to a table");
        if let Some((name, text)) = &self.file {
            let over: toml::Table =
                toml::from_str(text).with_context(|| format!("config file {name}"))?;
            merge(&mut table, over);
        }
        for (k, v) in &self.params {
            set_path(&mut table, k, v.clone()).with_context(|| format!("parameter {k}"))?;
        }
        for kv in &self.set {
            let (k, v) = kv
                .split_once('=')
                .ok_or_else(|| anyhow!("--set `{kv}`: expected key=value"))?;
            set_path(&mut table, k.trim(), parse_value(v.trim()))
                .with_context(|| format!("--set {kv}"))?;
        }
        let mut cfg: RunConfig =
            toml::Value::Table(table)
                .try_into()
                .map_err(|e: toml::de::Error| {
                    let what = match (&self.file, self.set.is_empty() && self.params.is_empty()) {
                        (Some((name, _)), true) => format!("config file {name}"),
                        (Some((name, _)), false) => {
                            format!("config file {name} with --set {}", self.set.join(" "))
                        }
                        (None, _) if self.set.is_empty() => "parameters".to_string(),
                        (None, _) => format!("--set {}", self.set.join(" ")),
                    };
                    anyhow!("{what}: {}", e.message())
                })?;
        cfg.start.read_files()?;
        if let Some(s) = self.seed {
            cfg.seed = s;
        }
        if let Some(m) = self.mode {
            cfg.brain.mode = m;
        }
        cfg.validate()?;
        Ok(cfg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layers(file: Option<&str>, set: &[&str]) -> Layers {
        Layers {
            file: file.map(|t| ("test.toml".to_string(), t.to_string())),
            set: set.iter().map(|s| s.to_string()).collect(),
            ..Layers::default()
        }
    }

    #[test]
    fn defaults_are_the_papers() {
        let c = Layers::default().build().unwrap();
        assert_eq!((c.robots, c.cycles), (30, 300_000));
        assert_eq!(c.brain.mode, Mode::Flexible);
        assert_eq!(c.arena.neighbours, 7);
    }

    #[test]
    fn layers_apply_in_order_and_keep_other_defaults() {
        let c = layers(
            Some("robots = 12\n[brain.translator_mutation]\nepsilon = 0.0004\n"),
            &[
                "robots=10",
                "cycles=20000",
                "brain.mode=fixed",
                "arena.field.wall_x=700",
            ],
        )
        .build()
        .unwrap();
        assert_eq!((c.robots, c.cycles), (10, 20_000));
        assert_eq!(c.brain.mode, Mode::Fixed);
        assert_eq!(c.brain.translator_mutation.epsilon, 0.0004);
        assert_eq!(
            c.brain.translator_mutation.d, 1.0,
            "the translator's own default is kept"
        );
        assert_eq!(c.arena.field.wall_x, Some(700.0));
        // The effective configuration reads back to itself.
        let back: RunConfig = toml::from_str(&c.to_toml()).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn a_start_behaviour_comes_from_a_file_and_is_stored_as_text() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let file = dir.join("wall.marb");
        std::fs::write(
            &file,
            "state 1 Move(4)\nstate 2 TurnLeft(10)\n1 -> 2 : h1 >= 30\n",
        )
        .unwrap();
        let set = format!("start.behaviour_file=\"{}\"", file.display());
        let c = layers(None, &[&set, "start.robots=3"]).build().unwrap();
        assert!(c.start.behaviour.contains("1 -> 2 : h1 >= 30"));
        assert_eq!(c.start.behaviour_file, None);
        assert!(c.start.applies_to(2, 30) && !c.start.applies_to(3, 30));
        // The stored configuration repeats the run without the file.
        std::fs::remove_file(&file).unwrap();
        let back: RunConfig = toml::from_str(&c.to_toml()).unwrap();
        assert_eq!(back, c);
        let e = layers(None, &[&set]).build().unwrap_err();
        assert!(format!("{e:#}").contains("start.behaviour_file"), "{e:#}");
        let e = layers(None, &["start.behaviour=state 1 Jump(3)"])
            .build()
            .unwrap_err();
        assert!(format!("{e:#}").starts_with("start.behaviour: "), "{e:#}");
        let e = layers(
            None,
            &["start.behaviour=state 1 Move(4)", "start.robots=31"],
        )
        .build()
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "start.robots = 31 is out of range (allowed: 0..=30 (robots))"
        );
        let e = layers(None, &["start.translator=state 1 NXT"])
            .build()
            .unwrap_err();
        assert!(e.to_string().contains("without start.behaviour"), "{e}");
    }

    #[test]
    fn unknown_keys_and_bad_values_are_named() {
        let e = layers(None, &["robts=10"]).build().unwrap_err().to_string();
        assert!(e.contains("unknown field `robts`"), "{e}");
        let e = layers(Some("[brain]\nt_mutt = 3\n"), &[])
            .build()
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("config file test.toml") && e.contains("unknown field `t_mutt`"),
            "{e}"
        );
        let e = layers(None, &["robots=0"]).build().unwrap_err().to_string();
        assert_eq!(e, "robots = 0 is out of range (allowed: 1..=100000)");
        let e = layers(None, &["brain.behaviour_mutation.epsilon=2"])
            .build()
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("brain.behaviour_mutation.epsilon = 2 is out of range"),
            "{e}"
        );
        let e = layers(None, &["arena.field.width=-5"])
            .build()
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("arena.field.width = -5 is out of range"),
            "{e}"
        );
        let e = layers(None, &["robots"]).build().unwrap_err().to_string();
        assert!(e.contains("expected key=value"), "{e}");
        let e = layers(None, &["brain.mode=sideways"])
            .build()
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown variant `sideways`"), "{e}");
        // Issue 15: the standard-interface body has no cycle numbers to wait for.
        let e = layers(None, &["distributed.link=standard"])
            .build()
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("distributed.link = \"standard\" needs distributed.clock = \"realtime\"")
                && e.contains("\"lockstep\""),
            "{e}"
        );
        let standard = ["distributed.link=standard", "distributed.clock=realtime"];
        assert!(layers(None, &standard).build().is_ok());
    }

    /// Issue 12: what grows with a run's length in memory is bounded before the run starts.
    #[test]
    fn long_records_are_refused_by_the_field_that_sizes_them() {
        let e = layers(None, &["cycles=10000000", "record.interval=1"])
            .build()
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "record.interval = 1 is out of range (allowed: 10.. cycles for cycles = 10000000 (at \
             most 1000000 time-series rows))"
        );
        assert!(
            layers(None, &["cycles=10000000", "record.interval=10"])
                .build()
                .is_ok()
        );
        let e = layers(None, &["record.trajectory_cycles=400000"])
            .build()
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "record.trajectory_cycles = 400000 is out of range (allowed: 0..=333333 for 30 \
             tracked robots (at most 10000000 poses kept))"
        );
        // The paper's whole run fits in the trajectory window.
        assert!(
            layers(None, &["record.trajectory_cycles=300000"])
                .build()
                .is_ok()
        );
    }

    /// Issue 12: `--seed` ≥ 2⁶³ wrote a config.toml that could not be read back.
    #[test]
    fn a_seed_that_toml_cannot_hold_is_refused_by_name() {
        let big = Layers {
            seed: Some(1 << 63),
            ..Layers::default()
        };
        let e = big.build().unwrap_err().to_string();
        assert!(
            e.starts_with("seed = 9223372036854775808 is out of range"),
            "{e}"
        );
        let max = Layers {
            seed: Some(i64::MAX as u64),
            ..Layers::default()
        };
        let cfg = max.build().unwrap();
        let back: RunConfig = toml::from_str(&toml::to_string(&cfg).unwrap()).unwrap();
        assert_eq!(back.seed, i64::MAX as u64);
    }
}
