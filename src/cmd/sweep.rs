//! `evoswarm sweep`: a grid of configurations × seeds, run in parallel, resumable.
//!
//! A sweep is a list of *blocks* (the paper's three: flexible GPM over ε_trans, fixed GPM with M,
//! fixed GPM with M_old; or a custom grid), each a list of *points* (configuration overrides),
//! each run with seeds `1..=runs`. The same seeds at every point (common random numbers) make
//! points comparable run by run. Folder layout:
//!
//! ```text
//! OUT/sweep.toml                          the sweep's definition (a rerun must match it)
//! OUT/runs/<block>/<point>/seed-<s>/      one results folder per run (see `record`)
//! OUT/aggregate.csv                       one row per run, in definition order
//! OUT/points.csv                          per point: runs, means, standard deviations, share in the gate-passing groups
//! OUT/fig11.svg                           the paper's Fig. 11 from the aggregate
//! OUT/fig11-<point>.svg                   the same per point of a --vary grid crossed with a preset
//! OUT/timecourse-<group>.svg              per GPM (a preset) or grid point: gate passings,
//!                                         collisions, sensing share and fitness terms over the
//!                                         run, mean and 95 % band (numbers: timecourse.csv)
//! OUT/retention.svg                       the share of runs holding sensor-guided gate passing
//!                                         over time, per group (numbers: retention.csv)
//! ```
//!
//! A run counts as done when its `summary.json` exists and is not an interrupted run's, so an
//! interrupted sweep restarted with the same arguments skips what is done and continues the
//! runs that had not finished from their newest checkpoints. Nothing in the aggregate depends on `--jobs` or on timing.

use crate::cmd::run::run_to;
use crate::results::record::Summary;
use crate::swarm::behaviour::Class;
use crate::swarm::config::Layers;
use crate::swarm::config::RunConfig;
use crate::util::io::write_atomic;
use crate::util::stats::mean_sd;
use crate::util::stats::median;
use anyhow::{Context, Result, anyhow, bail};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

/// One point of a block: a label and its `--set` overrides.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Point {
    pub label: String,
    pub set: Vec<String>,
}

/// A block of points sharing overrides and a number of runs per point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Block {
    pub name: String,
    pub set: Vec<String>,
    pub runs: u64,
    pub points: Vec<Point>,
    /// Every run of the block gets its own seed (point `p`, run `s`: seed `p · runs + s`)
    /// instead of the same seeds `1..=runs` at every point. Shared seeds pair the points run by
    /// run (common random numbers); distinct seeds make all runs of the block independent, which
    /// a test that pools points needs (runs that share a seed share the start and the first
    /// translator epoch, and are correlated).
    #[serde(default)]
    pub distinct_seeds: bool,
    /// The `--vary` point this block was crossed with ([`cross`]; empty for none): blocks of one
    /// variant draw one Fig. 11 together.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub variant: String,
    /// The first seed of the block (`--seeds A..B`: A): its runs use seeds
    /// `first_seed..first_seed + runs` (with `distinct_seeds`, point `p` run `s` gets
    /// `first_seed + p · runs + s − 1`). 1 unless chosen.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub first_seed: u64,
}

fn one() -> u64 {
    1
}
fn is_one(x: &u64) -> bool {
    *x == 1
}

/// `--seeds A..B` (both ends included; `A..=B` too): the seeds every point of a sweep runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Seeds {
    pub first: u64,
    pub last: u64,
}

impl Seeds {
    /// How many seeds the range holds.
    pub fn count(&self) -> u64 {
        self.last - self.first + 1
    }
}

impl std::str::FromStr for Seeds {
    type Err = anyhow::Error;
    fn from_str(s: &str) -> Result<Seeds> {
        let parsed = s.split_once("..").and_then(|(a, b)| {
            let b = b.strip_prefix('=').unwrap_or(b);
            Some((a.trim().parse::<u64>().ok()?, b.trim().parse::<u64>().ok()?))
        });
        match parsed {
            Some((first, last)) if first <= last && last <= i64::MAX as u64 => {
                Ok(Seeds { first, last })
            }
            _ => bail!(
                "--seeds {s}: expected A..B with 0 <= A <= B <= {} (seeds A to B, both \
                 included, e.g. 501..800)",
                i64::MAX
            ),
        }
    }
}

/// A whole sweep: the base configuration layers and the blocks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sweep {
    /// The base configuration (file and `--set` already applied), as TOML.
    pub base: String,
    pub blocks: Vec<Block>,
}

/// The paper's 50 ε_trans settings, in per mille: 0.01‰ to 2.00‰ in equal steps.
pub fn paper_epsilons_permille() -> Vec<f64> {
    (0..50)
        .map(|k| 0.01 + k as f64 * (2.00 - 0.01) / 49.0)
        .collect()
}

/// Blocks of a preset. `runs` is the number of runs per ε_trans point of the flexible block;
/// the single-point blocks get 50 × `runs`, so each block has as many runs as the flexible one
/// (the paper: 50 × 10, and 500 runs of M_old).
pub fn preset(name: &str, runs: u64) -> Result<Vec<Block>> {
    let flexible = || Block {
        name: "flexible".into(),
        set: vec!["brain.mode=flexible".into()],
        runs,
        distinct_seeds: false,
        variant: String::new(),
        first_seed: 1,
        points: paper_epsilons_permille()
            .into_iter()
            .map(|e| Point {
                label: format!("eps_trans={e:.4}permille"),
                set: vec![format!(
                    "brain.translator_mutation.epsilon={:e}",
                    e / 1000.0
                )],
            })
            .collect(),
    };
    let single = |name: &str, mode: &str| Block {
        name: name.into(),
        set: vec![format!("brain.mode={mode}")],
        runs: 50 * runs,
        distinct_seeds: false,
        variant: String::new(),
        first_seed: 1,
        points: vec![Point {
            label: if mode == "fixed" {
                "eps=5permille".into()
            } else {
                "mold".into()
            },
            set: vec![],
        }],
    };
    // The paper's settings inside the range it singles out (0.42‰..1.15‰: flexible beats fixed
    // "in all but one case"), against the fixed GPM with as many runs.
    let question = || {
        let mut f = flexible();
        f.name = "flexible-range".into();
        f.distinct_seeds = true;
        let eps = paper_epsilons_permille();
        f.points = f
            .points
            .into_iter()
            .zip(eps)
            .filter(|(_, e)| (0.42..=1.15).contains(e))
            .map(|(p, _)| p)
            .collect();
        let mut fixed = single("fixed", "fixed");
        fixed.runs = runs * f.points.len() as u64;
        vec![f, fixed]
    };
    Ok(match name {
        "controls" => controls(runs),
        "question" => question(),
        "flexible" => vec![flexible()],
        "fixed" => vec![single("fixed", "fixed")],
        "mold" => vec![single("mold", "mold")],
        "paper" => vec![flexible(), single("fixed", "fixed"), single("mold", "mold")],
        _ => bail!(
            "unknown preset `{name}` (expected flexible, fixed, mold, paper, question or controls)"
        ),
    })
}

/// The `controls` preset (issue 41): the controls beside evolution, each with `runs` seeds per
/// point: no selection and random search in both GPMs, and the hand-written swarms.
fn controls(runs: u64) -> Vec<Block> {
    let gpms = || {
        ["fixed", "flexible"]
            .map(|m| Point {
                label: format!("brain.mode={m}"),
                set: vec![format!("brain.mode={m}")],
            })
            .to_vec()
    };
    let control = |name: &str| Block {
        name: name.into(),
        set: vec![format!("brain.control={name}")],
        runs,
        points: gpms(),
        distinct_seeds: false,
        variant: String::new(),
        first_seed: 1,
    };
    let hand = |name: &str, text: &str| Block {
        name: name.into(),
        set: vec![
            "brain.mode=fixed".into(),
            "brain.behaviour_mutation.epsilon=0".into(),
            format!("start.behaviour={}", toml::Value::String(text.into())),
        ],
        runs,
        points: vec![Point {
            label: "hand-written".into(),
            set: vec![],
        }],
        distinct_seeds: false,
        variant: String::new(),
        first_seed: 1,
    };
    vec![
        control("no_selection"),
        control("random_search"),
        hand("always_move", ALWAYS_MOVE),
        hand("wall_follower", WALL_FOLLOWER),
        hand("avoider", AVOIDER),
    ]
}

/// The hand-written swarms of the `controls` preset (docs/results/baselines/; docs/MODEL.md
/// "Controls"): always `Move(4)`, the Fig. 5a avoider at full speed, and a wall follower.
const ALWAYS_MOVE: &str = include_str!("../../docs/results/baselines/always-move.marb");
const AVOIDER: &str = include_str!("../../docs/results/baselines/avoider.marb");
const WALL_FOLLOWER: &str = include_str!("../../docs/results/baselines/wall-follower.marb");

/// The most runs one sweep may hold (points × seeds): its job list and aggregate stay within
/// memory (about 1 KiB a run) and its folders within reason.
pub const MAX_RUNS: u64 = 1_000_000;

/// A custom block: the cartesian product of `--vary key=v1,v2,…` lists.
pub fn grid(varies: &[String], runs: u64) -> Result<Block> {
    let mut points = vec![Point {
        label: String::new(),
        set: vec![],
    }];
    let mut keys: Vec<&str> = Vec::new();
    let mut total = runs;
    for v in varies {
        let (k, vals) = v
            .split_once('=')
            .ok_or_else(|| anyhow!("--vary `{v}`: expected key=value1,value2,…"))?;
        let vals: Vec<&str> = vals
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .collect();
        if vals.is_empty() {
            bail!("--vary `{v}`: no values");
        }
        if keys.contains(&k.trim()) {
            bail!(
                "--vary {}: the key is varied twice (give all its values in one --vary {}=a,b,…)",
                k.trim(),
                k.trim()
            );
        }
        keys.push(k.trim());
        total = total.saturating_mul(vals.len() as u64);
        if total > MAX_RUNS {
            bail!(
                "the grid of --vary × --runs holds more than {MAX_RUNS} runs (allowed: 1..={MAX_RUNS}); \
                 vary fewer values or split the sweep"
            );
        }
        let mut next = Vec::new();
        for p in &points {
            for val in &vals {
                let mut set = p.set.clone();
                set.push(format!("{}={val}", k.trim()));
                // `+` joins the axes: labels go into CSV cells and folder names.
                let sep = if p.label.is_empty() { "" } else { "+" };
                next.push(Point {
                    label: format!("{}{sep}{}={val}", p.label, k.trim()),
                    set,
                });
            }
        }
        points = next;
    }
    Ok(Block {
        name: "grid".into(),
        set: vec![],
        runs,
        points,
        distinct_seeds: false,
        variant: String::new(),
        first_seed: 1,
    })
}

/// A preset's blocks at every point of a `--vary` grid: `--preset paper --vary robots=10,30` is
/// the paper's three blocks at 10 robots and again at 30. Each crossed block is named
/// `<block>+<point>` (what `compare` selects by) and keeps the preset's points, seeds and runs.
/// A key the preset sets itself cannot be varied (the preset's value would be overridden
/// without its label saying so).
pub fn cross(blocks: Vec<Block>, grid: &Block) -> Result<Vec<Block>> {
    let key = |s: &str| s.split_once('=').map_or(s, |(k, _)| k).trim().to_string();
    let preset_keys: Vec<String> = blocks
        .iter()
        .flat_map(|b| b.set.iter().chain(b.points.iter().flat_map(|p| &p.set)))
        .map(|s| key(s))
        .collect();
    if let Some(k) = grid
        .points
        .iter()
        .flat_map(|p| &p.set)
        .map(|s| key(s))
        .find(|k| preset_keys.contains(k))
    {
        bail!(
            "--vary {k}: the preset sets this key itself (vary it in a --vary grid without --preset)"
        );
    }
    Ok(grid
        .points
        .iter()
        .flat_map(|g| {
            blocks.iter().map(move |b| {
                let mut set = g.set.clone();
                set.extend(b.set.iter().cloned());
                Block {
                    name: format!("{}+{}", b.name, g.label),
                    set,
                    variant: g.label.clone(),
                    ..b.clone()
                }
            })
        })
        .collect())
}

/// One run of a sweep.
#[derive(Clone, Debug)]
pub struct Job {
    pub block: usize,
    pub point: usize,
    pub seed: u64,
    pub dir: PathBuf,
    pub cfg: RunConfig,
}

/// A label safe as a folder name.
fn folder(label: &str) -> String {
    label
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "=.-_+".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

impl Sweep {
    /// Whether the stored definition `text` describes this sweep: the same blocks and the same
    /// base configuration once parsed (so a newer binary whose configuration gained a field with
    /// a default still resumes an older sweep).
    pub fn same_as(&self, text: &str) -> bool {
        let Ok(old) = toml::from_str::<Sweep>(text) else {
            return false;
        };
        let parse = |t: &str| toml::from_str::<RunConfig>(t).ok();
        old.blocks == self.blocks
            && parse(&old.base).is_some()
            && parse(&old.base) == parse(&self.base)
    }

    /// Every run, in definition order, with its configuration validated.
    pub fn jobs(&self, out: &Path) -> Result<Vec<Job>> {
        let base: RunConfig = toml::from_str(&self.base).context("sweep base configuration")?;
        let mut jobs = Vec::new();
        for (bi, b) in self.blocks.iter().enumerate() {
            for (pi, p) in b.points.iter().enumerate() {
                for s in 0..b.runs {
                    let seed = b.first_seed
                        + if b.distinct_seeds {
                            pi as u64 * b.runs + s
                        } else {
                            s
                        };
                    let mut set = b.set.clone();
                    set.extend(p.set.iter().cloned());
                    let cfg = Layers {
                        set,
                        seed: Some(seed),
                        ..Layers::default()
                    }
                    .build_on(&base)
                    .with_context(|| format!("block {}, point {}", b.name, p.label))?;
                    let dir = out
                        .join("runs")
                        .join(folder(&b.name))
                        .join(folder(if p.label.is_empty() {
                            "default"
                        } else {
                            &p.label
                        }))
                        .join(format!("seed-{seed}"));
                    jobs.push(Job {
                        block: bi,
                        point: pi,
                        seed,
                        dir,
                        cfg,
                    });
                }
            }
        }
        Ok(jobs)
    }
}

/// One part of a sweep that runs anywhere (`--shard I/N`): the runs whose place `k` in the
/// definition order (0-based) has `k mod N = I − 1`. Interleaved, so that every shard gets its
/// share of each block and point (runs of a point cost about the same).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// 1-based.
    pub index: u64,
    pub count: u64,
}

impl std::str::FromStr for Shard {
    type Err = anyhow::Error;
    fn from_str(s: &str) -> Result<Shard> {
        let parsed = s
            .split_once('/')
            .and_then(|(i, n)| Some((i.trim().parse().ok()?, n.trim().parse().ok()?)));
        match parsed {
            Some((index, count)) if (1..=count).contains(&index) && count <= MAX_RUNS => {
                Ok(Shard { index, count })
            }
            _ => bail!(
                "--shard {s}: expected I/N with 1 <= I <= N <= {MAX_RUNS} (shard I of N, e.g. 3/16)"
            ),
        }
    }
}

impl Shard {
    /// Whether the run at place `k` of the definition order belongs to this shard.
    pub fn holds(&self, k: usize) -> bool {
        k as u64 % self.count == self.index - 1
    }
}

/// Creates `out` with the sweep's definition, or checks that the one there is this sweep's.
fn open_folder(sweep: &Sweep, out: &Path) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let def_path = out.join("sweep.toml");
    if def_path.exists() {
        let old = std::fs::read_to_string(&def_path)?;
        if !sweep.same_as(&old) {
            bail!(
                "{} holds a different sweep (its sweep.toml differs): use another --out, or the same arguments to resume",
                out.display()
            );
        }
        Ok(())
    } else {
        write_atomic(&def_path, toml::to_string(sweep)?.as_bytes())
    }
}

/// Runs the sweep into `out` with `jobs` worker threads; returns the summaries in job order and
/// writes the aggregate. With a `shard`, only that shard's runs, and no aggregate (`merge`
/// joins the shards). `stop` (a signal) ends it early: the runs under way write interrupted
/// summaries and keep their checkpoints, and running the sweep again continues them.
pub fn run_sweep(
    sweep: &Sweep,
    out: &Path,
    jobs: usize,
    quiet: bool,
    stop: &AtomicBool,
    shard: Option<Shard>,
) -> Result<Vec<Summary>> {
    open_folder(sweep, out)?;
    let all: Vec<Job> = sweep
        .jobs(out)?
        .into_iter()
        .enumerate()
        .filter(|(k, _)| shard.is_none_or(|s| s.holds(*k)))
        .map(|(_, j)| j)
        .collect();
    let todo: Vec<&Job> = all
        .iter()
        .filter(|j| !crate::results::record::finished(&j.dir))
        .collect();
    let todo_len = todo.len();
    if !quiet {
        eprintln!(
            "sweep: {} runs, {} done already, {} to run on {jobs} threads → {}",
            all.len(),
            all.len() - todo.len(),
            todo.len(),
            out.display()
        );
    }
    let queue = Queue {
        sweep,
        todo,
        total: all.len(),
        next: AtomicUsize::new(0),
        done: AtomicUsize::new(all.len() - todo_len),
        failure: Mutex::new(None),
        stop,
        quiet,
        start: Instant::now(),
    };
    std::thread::scope(|scope| {
        for _ in 0..jobs.max(1) {
            scope.spawn(|| queue.work());
        }
    });
    let Queue { failure, done, .. } = queue;
    if let Some(e) = failure.into_inner().expect("not poisoned") {
        return Err(e);
    }
    if stop.load(Ordering::Relaxed) {
        bail!(
            "sweep interrupted: {} of {} runs done; run the same command again to continue (the \
             interrupted runs go on from their checkpoints)",
            done.load(Ordering::Relaxed),
            all.len()
        );
    }
    let summaries = summaries_of(&all)?;
    if shard.is_none() {
        write_aggregate(sweep, &all, &summaries, out)?;
    }
    Ok(summaries)
}

/// The runs a sweep's worker threads take, one at a time, until none is left, one failed, or
/// the sweep is stopped.
struct Queue<'a> {
    sweep: &'a Sweep,
    todo: Vec<&'a Job>,
    /// Runs in the sweep (or its shard), finished or not.
    total: usize,
    next: AtomicUsize,
    done: AtomicUsize,
    /// The first failure; the workers stop at it.
    failure: Mutex<Option<anyhow::Error>>,
    stop: &'a AtomicBool,
    quiet: bool,
    start: Instant,
}

impl Queue<'_> {
    /// One worker: runs the next job until there is none (or a failure or a stop).
    fn work(&self) {
        loop {
            if self.failure.lock().expect("not poisoned").is_some()
                || self.stop.load(Ordering::Relaxed)
            {
                return;
            }
            let k = self.next.fetch_add(1, Ordering::Relaxed);
            let Some(job) = self.todo.get(k) else { return };
            match run_to(&job.cfg, &job.dir, true, self.stop) {
                Ok(s) if s.execution.interrupted_after.is_some() => return,
                Ok(s) => {
                    let n = self.done.fetch_add(1, Ordering::Relaxed) + 1;
                    if !self.quiet {
                        self.report(n, job, &s);
                    }
                }
                Err(e) => {
                    let e = e.context(format!("run {}", job.dir.display()));
                    self.failure.lock().expect("not poisoned").get_or_insert(e);
                    return;
                }
            }
        }
    }

    /// Prints the figures of the `n`-th finished run.
    fn report(&self, n: usize, job: &Job, s: &Summary) {
        let b = &self.sweep.blocks[job.block];
        eprintln!(
            "[{n}/{}] {} {} seed {}: {:.3} passings/100 cycles, fitness {:.2} ({:.1} s; {:.0} s elapsed)",
            self.total,
            b.name,
            b.points[job.point].label,
            job.seed,
            s.gate_passings_per_100_cycles,
            s.mean_fitness,
            s.execution.wall_time_s,
            self.start.elapsed().as_secs_f64()
        );
    }
}

/// Joins the run folders of `shards` (folders of this sweep, run anywhere with `--shard`) into
/// `out` and writes the aggregate, the same as the sweep run in one place. A run already
/// finished in `out` is kept; the others are taken from the first shard that finished them
/// (hard links where the file systems allow, copies elsewhere). A run that no shard finished, or
/// a shard of another sweep, is an error that names it.
pub fn merge(sweep: &Sweep, out: &Path, shards: &[PathBuf]) -> Result<Vec<Summary>> {
    for d in shards {
        let def = d.join("sweep.toml");
        let text = std::fs::read_to_string(&def)
            .with_context(|| format!("--merge {}: reading {}", d.display(), def.display()))?;
        if !sweep.same_as(&text) {
            bail!(
                "--merge {}: its sweep.toml is another sweep's (merge shards run with the same arguments)",
                d.display()
            );
        }
    }
    open_folder(sweep, out)?;
    let all = sweep.jobs(out)?;
    let mut missing = Vec::new();
    for j in &all {
        if crate::results::record::finished(&j.dir) {
            continue;
        }
        let rel = j
            .dir
            .strip_prefix(out)
            .expect("a job's folder is under out");
        match shards
            .iter()
            .map(|d| d.join(rel))
            .find(|d| crate::results::record::finished(d))
        {
            Some(from) => link_or_copy(&from, &j.dir)?,
            None => missing.push(rel.display().to_string()),
        }
    }
    if !missing.is_empty() {
        bail!(
            "{} of {} runs are finished in none of the shards, e.g. {}: run the missing shards \
             (or the sweep in {}) first",
            missing.len(),
            all.len(),
            missing[..missing.len().min(3)].join(", "),
            out.display()
        );
    }
    let summaries = summaries_of(&all)?;
    write_aggregate(sweep, &all, &summaries, out)?;
    Ok(summaries)
}

/// The summaries of the finished runs `all`, in their order.
fn summaries_of(all: &[Job]) -> Result<Vec<Summary>> {
    all.iter()
        .map(|j| Summary::read(&j.dir.join("summary.json")))
        .collect()
}

/// The folder `from` at `to`, file by file: hard links where possible, else copies.
fn link_or_copy(from: &Path, to: &Path) -> Result<()> {
    std::fs::create_dir_all(to).with_context(|| format!("creating {}", to.display()))?;
    for entry in std::fs::read_dir(from).with_context(|| format!("reading {}", from.display()))? {
        let entry = entry?;
        let (src, dst) = (entry.path(), to.join(entry.file_name()));
        if entry.file_type()?.is_dir() {
            link_or_copy(&src, &dst)?;
        } else if !dst.exists() && std::fs::hard_link(&src, &dst).is_err() {
            std::fs::copy(&src, &dst)
                .with_context(|| format!("copying {} to {}", src.display(), dst.display()))?;
        }
    }
    Ok(())
}

/// The ε_trans of a run in per mille, as the flexible block labels it.
fn eps_permille(s: &Summary) -> f64 {
    s.epsilon_trans * 1000.0
}

/// One run of `aggregate.csv` (its columns are these fields, in this order).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AggregateRow {
    pub block: String,
    pub point: String,
    pub mode: robot_node::Mode,
    pub epsilon_trans_permille: f64,
    pub seed: u64,
    pub robots: usize,
    pub cycles: u64,
    pub gate_passings_per_100_cycles: f64,
    pub mean_fitness: f64,
    pub gate_passing_group: bool,
    pub collisions: u64,
    pub checksum: String,
    /// The behaviour diagnostics ([`crate::swarm::behaviour`]).
    pub class: Class,
    pub sensing_share: f64,
    pub final_sensing_share: f64,
    pub best_senses: bool,
    pub collisions_per_robot_per_1000: f64,
    pub speed: f64,
    pub best_window_gate_passings_per_100_cycles: f64,
    pub best_window_collisions_per_robot_per_1000: f64,
    pub best_window_sensing_share: f64,
    /// The guided window's gate passings per 100 cycles (0 without one; issue 27).
    #[serde(default)]
    pub guided_window_gate_passings_per_100_cycles: f64,
    /// Sensor-guided gate passing ([`crate::swarm::behaviour::Diagnostics::sensor_guided`]).
    #[serde(default)]
    pub sensor_guided_gate_passing: bool,
    /// Retention (issue 41): the last window still shows sensor-guided gate passing.
    #[serde(default)]
    pub kept: bool,
    /// The first window end at which the run held it (empty: never).
    #[serde(default)]
    pub first_held_at: Option<u64>,
    /// The cycle from which on a run that held it never did again (empty: kept, or never held).
    #[serde(default)]
    pub lost_at: Option<u64>,
    /// The run's mean fitness by cause (`summary.json` `fitness_books.mean_fitness`).
    #[serde(default)]
    pub books_gate: f64,
    #[serde(default)]
    pub books_collisions: f64,
    #[serde(default)]
    pub books_not_moving: f64,
    #[serde(default)]
    pub books_evaporation: f64,
    #[serde(default)]
    pub books_inherited: f64,
    #[serde(default)]
    pub books_reset: f64,
}

impl AggregateRow {
    fn of(b: &Block, j: &Job, s: &Summary) -> AggregateRow {
        let d = &s.behaviour;
        AggregateRow {
            block: b.name.clone(),
            point: b.points[j.point].label.clone(),
            mode: s.mode,
            epsilon_trans_permille: eps_permille(s),
            seed: s.seed,
            robots: s.robots,
            cycles: s.cycles,
            gate_passings_per_100_cycles: s.gate_passings_per_100_cycles,
            mean_fitness: s.mean_fitness,
            gate_passing_group: s.gate_passing_group,
            collisions: s.collisions,
            checksum: s.checksum.clone(),
            class: d.class,
            sensing_share: d.run.sensing_share,
            final_sensing_share: d.final_sensing_share,
            best_senses: d.best_senses,
            collisions_per_robot_per_1000: d.run.collisions_per_robot_per_1000,
            speed: d.run.speed,
            best_window_gate_passings_per_100_cycles: d.best_window.gate_passings_per_100_cycles,
            best_window_collisions_per_robot_per_1000: d.best_window.collisions_per_robot_per_1000,
            best_window_sensing_share: d.best_window.sensing_share,
            guided_window_gate_passings_per_100_cycles: d
                .guided_window
                .as_ref()
                .map_or(0.0, |w| w.gate_passings_per_100_cycles),
            sensor_guided_gate_passing: d.sensor_guided(),
            kept: d.kept,
            first_held_at: d.held.first().map(|h| h[0]),
            lost_at: d.lost_at,
            books_gate: s.fitness_books.mean_fitness.gate,
            books_collisions: s.fitness_books.mean_fitness.collisions,
            books_not_moving: s.fitness_books.mean_fitness.not_moving,
            books_evaporation: s.fitness_books.mean_fitness.evaporation,
            books_inherited: s.fitness_books.mean_fitness.inherited,
            books_reset: s.fitness_books.mean_fitness.reset,
        }
    }
}

/// One point of `points.csv`: means, standard deviations and shares over its runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointRow {
    pub block: String,
    pub point: String,
    pub mode: robot_node::Mode,
    pub epsilon_trans_permille: f64,
    pub runs: usize,
    pub mean_gate_passings_per_100_cycles: f64,
    pub sd_gate_passings: f64,
    pub mean_fitness: f64,
    pub sd_fitness: f64,
    pub share_gate_passing_group: f64,
    /// Share of runs whose fittest robot ends with a sensing automaton.
    pub share_best_senses: f64,
    pub mean_sensing_share: f64,
    pub median_collisions_per_robot_per_1000: f64,
    pub mean_best_window_gate_passings_per_100_cycles: f64,
    /// Share of runs in each behaviour class ([`Class`]).
    pub share_standing: f64,
    pub share_blind_bouncing: f64,
    pub share_sensing_bouncing: f64,
    pub share_blind_circling: f64,
    pub share_collision_avoidance: f64,
    pub share_gate_passing: f64,
    /// Share of runs with sensor-guided gate passing (issue 27).
    #[serde(default)]
    pub share_sensor_guided_gate_passing: f64,
    /// Share of the runs that keep sensor-guided gate passing in their last window.
    #[serde(default)]
    pub share_kept: f64,
}

impl PointRow {
    fn of(b: &Block, label: &str, runs: &[&Summary]) -> PointRow {
        let first = runs[0];
        let of = |f: &dyn Fn(&Summary) -> f64| runs.iter().map(|s| f(s)).collect::<Vec<_>>();
        let share = |f: &dyn Fn(&Summary) -> bool| {
            runs.iter().filter(|s| f(s)).count() as f64 / runs.len() as f64
        };
        let class = |c: Class| share(&|s| s.behaviour.class == c);
        let (gp, gsd) = mean_sd(&of(&|s| s.gate_passings_per_100_cycles));
        let (fm, fsd) = mean_sd(&of(&|s| s.mean_fitness));
        PointRow {
            block: b.name.clone(),
            point: label.to_string(),
            mode: first.mode,
            epsilon_trans_permille: eps_permille(first),
            runs: runs.len(),
            mean_gate_passings_per_100_cycles: gp,
            sd_gate_passings: gsd,
            mean_fitness: fm,
            sd_fitness: fsd,
            share_gate_passing_group: share(&|s| s.gate_passing_group),
            share_best_senses: share(&|s| s.behaviour.best_senses),
            mean_sensing_share: mean_sd(&of(&|s| s.behaviour.run.sensing_share)).0,
            median_collisions_per_robot_per_1000: median(&mut of(&|s| {
                s.behaviour.run.collisions_per_robot_per_1000
            })),
            mean_best_window_gate_passings_per_100_cycles: mean_sd(&of(&|s| {
                s.behaviour.best_window.gate_passings_per_100_cycles
            }))
            .0,
            share_standing: class(Class::Standing),
            share_blind_bouncing: class(Class::BlindBouncing),
            share_sensing_bouncing: class(Class::SensingBouncing),
            share_blind_circling: class(Class::BlindCircling),
            share_collision_avoidance: class(Class::CollisionAvoidance),
            share_gate_passing: class(Class::GatePassing),
            share_sensor_guided_gate_passing: share(&|s| s.behaviour.sensor_guided()),
            share_kept: share(&|s| s.behaviour.kept),
        }
    }
}

/// Writes `rows` as a CSV file atomically.
fn write_csv<T: Serialize>(path: &Path, rows: &[T]) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r)?;
    }
    let bytes = w.into_inner().map_err(|e| anyhow!("{e}"))?;
    write_atomic(path, &bytes)
}

/// Writes `aggregate.csv`, `points.csv` and `fig11.svg` from the summaries (job order).
pub fn write_aggregate(
    sweep: &Sweep,
    jobs: &[Job],
    summaries: &[Summary],
    out: &Path,
) -> Result<()> {
    let agg: Vec<AggregateRow> = jobs
        .iter()
        .zip(summaries)
        .map(|(j, s)| AggregateRow::of(&sweep.blocks[j.block], j, s))
        .collect();
    write_csv(&out.join("aggregate.csv"), &agg)?;
    let mut pts = Vec::new();
    // One Fig. 11 per variant, in definition order: (variant, flexible points, levels).
    type Figure<'a> = (
        &'a str,
        Vec<(f64, f64, f64)>,
        Vec<crate::results::plot::Level>,
    );
    let mut figures: Vec<Figure> = Vec::new();
    for (bi, b) in sweep.blocks.iter().enumerate() {
        if figures.last().is_none_or(|f| f.0 != b.variant) {
            figures.push((&b.variant, Vec::new(), Vec::new()));
        }
        let (_, flexible, levels) = figures.last_mut().expect("pushed above");
        for (pi, p) in b.points.iter().enumerate() {
            let runs: Vec<&Summary> = jobs
                .iter()
                .zip(summaries)
                .filter(|(j, _)| j.block == bi && j.point == pi)
                .map(|(_, s)| s)
                .collect();
            if runs.is_empty() {
                continue;
            }
            let row = PointRow::of(b, &p.label, &runs);
            let (gp, fm) = (row.mean_gate_passings_per_100_cycles, row.mean_fitness);
            if b.points.len() > 1 && row.mode == robot_node::Mode::Flexible {
                flexible.push((row.epsilon_trans_permille, gp, fm));
            } else if b.points.len() == 1 {
                // A single-point block is a level of Fig. 11 (the fixed GPM, M_old).
                levels.push(crate::results::plot::Level {
                    label: format!(
                        "{}: {:.0}% of runs in gate-passing groups",
                        match row.mode {
                            robot_node::Mode::Flexible => "flexible GPM, M",
                            robot_node::Mode::Fixed => "fixed GPM, M",
                            robot_node::Mode::Mold => "fixed GPM, M_old stand-in",
                        },
                        row.share_gate_passing_group * 100.0
                    ),
                    passings: gp,
                    fitness: fm,
                });
            }
            pts.push(row);
        }
    }
    write_csv(&out.join("points.csv"), &pts)?;
    for (variant, flexible, levels) in figures {
        if flexible.is_empty() && levels.is_empty() {
            continue;
        }
        let name = if variant.is_empty() {
            "fig11.svg".to_string()
        } else {
            format!("fig11-{}.svg", folder(variant))
        };
        crate::results::plot::fig11(&flexible, &levels, &out.join(name))?;
    }
    write_courses(sweep, jobs, summaries, out)
}

/// Bins per run in a sweep's time courses (at most; none narrower than a time-series row):
/// 3,000 cycles each in the paper's run.
const COURSE_BINS: usize = 100;

/// The group of a run in a sweep's time courses and retention curves: a grid's point (its
/// axes are what the sweep compares), or a preset block's GPM (pooled over its ε_trans
/// points), with the `--vary` point it was crossed with.
fn course_group(b: &Block, j: &Job, s: &Summary) -> String {
    if b.name == "grid" {
        let l = &b.points[j.point].label;
        if l.is_empty() {
            "default".into()
        } else {
            l.clone()
        }
    } else {
        let gpm = match s.mode {
            robot_node::Mode::Flexible => "flexible GPM",
            robot_node::Mode::Fixed => "fixed GPM",
            robot_node::Mode::Mold => "M_old stand-in",
        };
        // The paper's blocks by GPM; the others (the controls) by block too.
        let base = match b.name.split('+').next().unwrap_or("") {
            "flexible" | "fixed" | "mold" | "flexible-range" => gpm.to_string(),
            name => format!("{name}, {gpm}"),
        };
        if b.variant.is_empty() {
            base
        } else {
            format!("{base}+{}", b.variant)
        }
    }
}

/// One row of `timecourse.csv`.
#[derive(Serialize)]
struct CourseRow<'a> {
    group: &'a str,
    measure: &'a str,
    cycle: u64,
    runs: usize,
    mean: f64,
    lo95: f64,
    hi95: f64,
}

/// One row of `retention.csv`.
#[derive(Serialize)]
struct RetentionRow<'a> {
    group: &'a str,
    runs: usize,
    cycle: u64,
    share_holding: f64,
    share_ever_held: f64,
}

/// The sweep's time courses (`timecourse-<group>.svg`, `timecourse.csv`) and retention curves
/// (`retention.svg`, `retention.csv`), from its runs' `timeseries.csv` and summaries.
fn write_courses(sweep: &Sweep, jobs: &[Job], summaries: &[Summary], out: &Path) -> Result<()> {
    let mut groups: Vec<(String, Vec<usize>)> = Vec::new();
    for (k, (j, s)) in jobs.iter().zip(summaries).enumerate() {
        let g = course_group(&sweep.blocks[j.block], j, s);
        match groups.iter_mut().find(|(name, _)| *name == g) {
            Some((_, runs)) => runs.push(k),
            None => groups.push((g, vec![k])),
        }
    }
    let (mut course_rows, mut retention_rows, mut curves) = (Vec::new(), Vec::new(), Vec::new());
    let mut courses = Vec::new();
    for (g, runs) in &groups {
        let cycles = summaries[runs[0]].cycles.max(1);
        // Bins of whole rows: at most COURSE_BINS, none narrower than a row.
        let interval = jobs[runs[0]].cfg.record.interval.max(1);
        let width = (cycles / COURSE_BINS as u64).max(1).div_ceil(interval) * interval;
        let bins = cycles.div_ceil(width) as usize;
        let ends: Vec<u64> = (1..=bins as u64).map(|b| (b * width).min(cycles)).collect();
        let mut binned = Vec::with_capacity(runs.len());
        for &k in runs {
            let path = jobs[k].dir.join("timeseries.csv");
            let rows = crate::results::timeseries::read_timeseries(&path)?;
            binned.push(crate::results::timecourse::bin_run(
                &rows,
                summaries[k].robots,
                width,
                bins,
            ));
        }
        let course = crate::results::timecourse::Course::of(g, ends.clone(), &binned);
        for (m, name) in crate::results::timecourse::MEASURES.iter().enumerate() {
            for (t, b) in course.ends.iter().zip(&course.bands) {
                course_rows.push((g.clone(), *name, *t, b[m]));
            }
        }
        let held: Vec<&[[u64; 2]]> = runs
            .iter()
            .map(|&k| summaries[k].behaviour.held.as_slice())
            .collect();
        let r = crate::results::timecourse::Retention::of(g, &ends, &held);
        for p in &r.points {
            retention_rows.push((g.clone(), r.runs, *p));
        }
        curves.push(r);
        courses.push(course);
    }
    let rows: Vec<CourseRow> = course_rows
        .iter()
        .map(|(g, m, t, b)| CourseRow {
            group: g,
            measure: m,
            cycle: *t,
            runs: b.n,
            mean: b.mean,
            lo95: b.lo,
            hi95: b.hi,
        })
        .collect();
    write_csv(&out.join("timecourse.csv"), &rows)?;
    let rows: Vec<RetentionRow> = retention_rows
        .iter()
        .map(|(g, n, p)| RetentionRow {
            group: g,
            runs: *n,
            cycle: p.0,
            share_holding: p.1,
            share_ever_held: p.2,
        })
        .collect();
    write_csv(&out.join("retention.csv"), &rows)?;
    crate::results::plot::retention(&curves, &out.join("retention.svg"))?;
    for c in &courses {
        crate::results::plot::time_course(
            c,
            &out.join(format!("timecourse-{}.svg", folder(&c.label))),
        )?;
    }
    Ok(())
}

/// What `evoswarm sweep` runs besides the configuration: which blocks, how many seeds, where.
/// A sweep chooses its seeds with `--seeds` (or `--runs`); a `seed` key in `--set` or `--vary`
/// would be overridden by every run's own seed, so it is refused by name (issue 41).
fn refuse_seed_key(flag: &str, items: &[String]) -> Result<()> {
    for it in items {
        let key = it.split_once('=').map_or(it.as_str(), |(k, _)| k).trim();
        if key == "seed" {
            bail!(
                "{flag} {it}: a sweep's seeds are chosen with --seeds A..B (e.g. --seeds 501..502), \
                 not with the seed key, which every run's own seed would override"
            );
        }
    }
    Ok(())
}

#[derive(clap::Args)]
pub struct SweepArgs {
    #[command(flatten)]
    pub cfg: crate::swarm::args::ConfigArgs,
    /// The paper's blocks: flexible (50 eps_trans values from 0.01 to 2.00 permille), fixed
    /// (M at eps = 5 permille), mold (the M_old stand-in), paper (all three), or question
    /// (the 18 eps_trans values within 0.42..1.15 permille against fixed, as many runs each).
    #[arg(long)]
    pub preset: Option<String>,
    /// A grid axis KEY=V1,V2,... (repeatable; the grid is their product). With --preset, the
    /// preset's blocks are run at every point of the grid (blocks named <block>+<point>).
    #[arg(long, value_name = "KEY=V1,V2,...")]
    pub vary: Vec<String>,
    /// Seeds 1..=N per point (presets: per eps_trans value; the single-setting blocks get
    /// 50 × N so that every block has as many runs; default 10, the paper's).
    /// Runs per point (seeds 1..=RUNS; default 10).
    #[arg(long, conflicts_with = "seeds")]
    pub runs: Option<u64>,
    /// The seeds of every point, A to B, both included (`--seeds 501..800`): what `--runs`
    /// does, counted from A instead of 1.
    #[arg(long, value_name = "A..B")]
    pub seeds: Option<Seeds>,
    /// Cycles per run (default: the configuration's, the paper's 300,000).
    #[arg(long)]
    pub cycles: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Sweep folder (default: sweeps/<preset>); rerun with the same arguments to resume.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run only shard I of N (runs k with k mod N = I − 1, in definition order), anywhere: no
    /// aggregate; join the shards' folders with --merge.
    #[arg(long, value_name = "I/N", conflicts_with = "merge")]
    pub shard: Option<Shard>,
    /// Join the run folders of shards (same sweep arguments) into --out and write the
    /// aggregate, the same as one sweep run in one place; runs nothing.
    #[arg(long, value_name = "DIR", num_args = 1..)]
    pub merge: Vec<PathBuf>,
    #[arg(long)]
    pub quiet: bool,
}

impl SweepArgs {
    /// Runs the sweep (or its shard), or merges shards, and prints where the aggregate is.
    pub fn run(self) -> Result<()> {
        let (def, out, jobs) = self.definition()?;
        let summaries = if self.merge.is_empty() {
            let stop = crate::util::signals::stop_flag()?;
            run_sweep(&def, &out, jobs, self.quiet, &stop, self.shard)?
        } else {
            merge(&def, &out, &self.merge)?
        };
        if self.quiet {
            return Ok(());
        }
        match self.shard {
            Some(s) => println!(
                "shard {}/{}: {} runs done in {}; join the shards with the same arguments and \
                 --merge DIR…",
                s.index,
                s.count,
                summaries.len(),
                out.display()
            ),
            None => {
                println!(
                    "{} runs; aggregate in {}",
                    summaries.len(),
                    out.join("aggregate.csv").display()
                );
                print!("{}", std::fs::read_to_string(out.join("points.csv"))?);
            }
        }
        Ok(())
    }

    /// The sweep these arguments define, its folder and its worker threads, each checked
    /// against its limit.
    fn definition(&self) -> Result<(Sweep, PathBuf, usize)> {
        anyhow::ensure!(
            self.cfg.seed.is_none(),
            "--seed: a sweep runs seeds 1..=--runs at every point (choose them with --seeds A..B)"
        );
        refuse_seed_key("--set", &self.cfg.set)?;
        refuse_seed_key("--vary", &self.vary)?;
        let runs = match (self.runs, self.seeds) {
            (_, Some(s)) => s.count(),
            (Some(r), None) => r,
            (None, None) => 10,
        };
        anyhow::ensure!(
            (1..=100_000).contains(&runs),
            "--runs = {runs} is out of range (allowed: 1..=100000)"
        );
        let mut layers = self.cfg.layers()?;
        if let Some(c) = self.cycles {
            layers.set.push(format!("cycles={c}"));
        }
        let base = layers.build()?;
        let grid = grid(&self.vary, runs)?;
        let mut blocks = match &self.preset {
            Some(p) if self.vary.is_empty() => preset(p, runs)?,
            Some(p) => cross(preset(p, runs)?, &grid)?,
            None => vec![grid],
        };
        if let Some(s) = self.seeds {
            for b in &mut blocks {
                b.first_seed = s.first;
            }
            let last = blocks
                .iter()
                .map(|b| b.first_seed.saturating_add(b.runs * b.points.len() as u64))
                .max()
                .unwrap_or(0);
            anyhow::ensure!(
                last <= i64::MAX as u64,
                "--seeds {}..{}: the sweep's seeds would pass {} (allowed: up to {})",
                s.first,
                s.last,
                i64::MAX,
                i64::MAX
            );
        }
        let total: u64 = blocks
            .iter()
            .map(|b| b.runs.saturating_mul(b.points.len() as u64))
            .fold(0, u64::saturating_add);
        anyhow::ensure!(
            total <= MAX_RUNS,
            "the sweep holds {total} runs (allowed: 1..={MAX_RUNS}); use fewer --runs or points"
        );
        let name = self.preset.clone().unwrap_or_else(|| "grid".into());
        let out = self
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from(format!("sweeps/{name}")));
        let jobs = self
            .jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
        anyhow::ensure!(
            (1..=1024).contains(&jobs),
            "--jobs = {jobs} is out of range (allowed: 1..=1024)"
        );
        let def = Sweep {
            base: base.to_toml(),
            blocks,
        };
        Ok((def, out, jobs))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_epsilons_span_the_papers_range() {
        let e = paper_epsilons_permille();
        assert_eq!(e.len(), 50);
        assert!((e[0] - 0.01).abs() < 1e-12 && (e[49] - 2.00).abs() < 1e-12);
    }

    #[test]
    fn presets_and_grids_have_the_right_shape() {
        let p = preset("paper", 10).unwrap();
        assert_eq!(
            p.iter()
                .map(|b| b.points.len() as u64 * b.runs)
                .collect::<Vec<_>>(),
            vec![500, 500, 500]
        );
        let q = preset("question", 50).unwrap();
        assert_eq!(
            q[0].points.len(),
            18,
            "the paper's settings in 0.42..1.15 permille"
        );
        assert_eq!((q[0].runs * 18, q[1].runs), (900, 900));
        // The pooled comparison needs independent runs: every flexible run has its own seed.
        let jobs = Sweep {
            base: RunConfig::default().to_toml(),
            blocks: q,
        }
        .jobs(Path::new("/tmp/q"))
        .unwrap();
        let mut seeds: Vec<u64> = jobs
            .iter()
            .filter(|j| j.block == 0)
            .map(|j| j.seed)
            .collect();
        seeds.sort();
        seeds.dedup();
        assert_eq!(seeds.len(), 900);
        let g = grid(&["robots=10,20".into(), "brain.t_mut=50,100,200".into()], 2).unwrap();
        assert_eq!(g.points.len(), 6);
        assert_eq!(g.points[5].label, "robots=20+brain.t_mut=200");
        assert!(preset("nope", 1).is_err());
        // Issue 41: the controls, every block's configuration as named.
        let jobs = Sweep {
            base: RunConfig::default().to_toml(),
            blocks: preset("controls", 3).unwrap(),
        }
        .jobs(Path::new("/tmp/c"))
        .unwrap();
        assert_eq!(jobs.len(), (2 + 2 + 1 + 1 + 1) * 3);
        let control = |j: &Job| j.cfg.brain.control;
        assert_eq!(control(&jobs[0]), robot_node::Control::NoSelection);
        assert_eq!(control(&jobs[6]), robot_node::Control::RandomSearch);
        assert_eq!(jobs[9].cfg.brain.mode, robot_node::Mode::Flexible);
        let wall = &jobs[15].cfg;
        assert_eq!(wall.start.behaviour, WALL_FOLLOWER);
        assert_eq!(wall.brain.behaviour_mutation.epsilon, 0.0);
        assert!(wall.start.automata().unwrap().is_some());
        assert_eq!(jobs[12].cfg.start.behaviour, ALWAYS_MOVE);
        assert_eq!(jobs[18].cfg.start.behaviour, AVOIDER);
        assert!(grid(&["robots".into()], 1).is_err());
        // Issue 12: an axis given twice labelled one value and ran another.
        let e = grid(&["robots=3,4".into(), "robots=5".into()], 1)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("--vary robots: the key is varied twice"),
            "{e}"
        );
        // Ten axes of ten values: refused before any job is made.
        let axes: Vec<String> = (0..10)
            .map(|k| format!("k{k}=0,1,2,3,4,5,6,7,8,9"))
            .collect();
        let e = grid(&axes, 1).unwrap_err().to_string();
        assert!(e.contains("more than 1000000 runs"), "{e}");
    }

    #[test]
    fn a_preset_crossed_with_a_grid_runs_every_block_at_every_point() {
        // Issue 12: `--preset` ignored `--vary`.
        let g = grid(&["robots=10,30".into()], 1).unwrap();
        let b = cross(preset("paper", 1).unwrap(), &g).unwrap();
        let names: Vec<&str> = b.iter().map(|b| b.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "flexible+robots=10",
                "fixed+robots=10",
                "mold+robots=10",
                "flexible+robots=30",
                "fixed+robots=30",
                "mold+robots=30"
            ]
        );
        let jobs = Sweep {
            base: RunConfig::default().to_toml(),
            blocks: b,
        }
        .jobs(Path::new("/tmp/x"))
        .unwrap();
        assert_eq!(jobs.len(), 2 * 150);
        let robots = |block: usize| {
            let mut r: Vec<usize> = jobs
                .iter()
                .filter(|j| j.block == block)
                .map(|j| j.cfg.robots)
                .collect();
            r.dedup();
            r
        };
        assert_eq!((robots(0), robots(5)), (vec![10], vec![30]));
        assert_eq!(
            jobs.iter()
                .filter(|j| j.block == 4)
                .map(|j| j.cfg.brain.mode)
                .next(),
            Some(robot_node::Mode::Fixed)
        );
        let e = cross(
            preset("fixed", 1).unwrap(),
            &grid(&["brain.mode=flexible,fixed".into()], 1).unwrap(),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("--vary brain.mode: the preset sets this key"),
            "{e}"
        );
    }

    #[test]
    fn a_sweep_stored_by_an_older_binary_still_matches() {
        let sweep = Sweep {
            base: RunConfig::default().to_toml(),
            blocks: preset("fixed", 1).unwrap(),
        };
        // An older binary's base lacked a field that now has a default.
        let mut old = sweep.clone();
        old.base = old.base.replace("crash_heading = \"random\"\n", "");
        assert_ne!(old.base, sweep.base);
        assert!(sweep.same_as(&toml::to_string(&old).unwrap()));
        let mut other = sweep.clone();
        other.blocks[0].runs = 2;
        assert!(!sweep.same_as(&toml::to_string(&other).unwrap()));
        assert!(!sweep.same_as("not a sweep"));
    }

    #[test]
    fn run_folders_follow_the_labels() {
        assert_eq!(
            folder("arena.crash_heading=keep+brain.mode=fixed"),
            "arena.crash_heading=keep+brain.mode=fixed"
        );
        assert_eq!(folder("a b/c,d"), "a_b_c_d");
    }

    #[test]
    fn jobs_validate_every_point() {
        let sweep = Sweep {
            base: RunConfig::default().to_toml(),
            blocks: vec![grid(&["robots=10,0".into()], 1).unwrap()],
        };
        let e = sweep.jobs(Path::new("/tmp/x")).unwrap_err();
        assert!(
            format!("{e:#}").contains("robots = 0 is out of range"),
            "{e:#}"
        );
    }

    /// Issue 41: `--vary seed=501,502` was accepted and every run used seed 1.
    #[test]
    fn seeds_come_from_the_seeds_range_and_a_seed_key_is_refused_by_name() {
        use clap::Parser;
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            sweep: SweepArgs,
        }
        let args =
            |a: &[&str]| Cli::try_parse_from(std::iter::once("sweep").chain(a.iter().copied()));
        for bad in [
            &["--vary", "seed=501,502"][..],
            &["--set", "seed=7"][..],
            &["--vary", "robots=3", "--vary", " seed =1"][..],
        ] {
            let e = args(bad)
                .unwrap()
                .sweep
                .definition()
                .unwrap_err()
                .to_string();
            assert!(e.contains("--seeds A..B"), "{bad:?}: {e}");
        }
        let (def, _, _) = args(&["--seeds", "501..503", "--vary", "brain.mode=fixed,flexible"])
            .unwrap()
            .sweep
            .definition()
            .unwrap();
        let jobs = def.jobs(Path::new("/tmp/s")).unwrap();
        let seeds: Vec<(usize, u64)> = jobs.iter().map(|j| (j.point, j.seed)).collect();
        assert_eq!(
            seeds,
            [(0, 501), (0, 502), (0, 503), (1, 501), (1, 502), (1, 503)]
        );
        assert_eq!(jobs[0].cfg.seed, 501);
        assert!(jobs[4].dir.ends_with("seed-502"));
        // Without --seeds, seeds 1..=runs as before.
        let (def, _, _) = args(&["--runs", "2"]).unwrap().sweep.definition().unwrap();
        let seeds: Vec<u64> = def
            .jobs(Path::new("/tmp/s"))
            .unwrap()
            .iter()
            .map(|j| j.seed)
            .collect();
        assert_eq!(seeds, [1, 2]);
        // Distinct seeds count on from the first.
        let mut q = preset("question", 1).unwrap();
        q[0].first_seed = 1001;
        let j = Sweep {
            base: RunConfig::default().to_toml(),
            blocks: q,
        }
        .jobs(Path::new("/tmp/q"))
        .unwrap();
        assert_eq!((j[0].seed, j[17].seed), (1001, 1018));
        for bad in ["5..4", "1-3", "a..b", "..3"] {
            let e = bad.parse::<Seeds>().unwrap_err().to_string();
            assert!(
                e.starts_with(&format!("--seeds {bad}: expected A..B")),
                "{e}"
            );
        }
        assert_eq!("7..=9".parse::<Seeds>().unwrap().count(), 3);
        assert!(
            args(&["--seeds", "1..3", "--runs", "3"]).is_err(),
            "--runs with --seeds"
        );
    }
}
