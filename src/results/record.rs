//! A run's results folder, written by the [`Recorder`] observer:
//!
//! | file | what |
//! |---|---|
//! | `config.toml` | the effective configuration with its seed (written first: `--config` it to repeat the run) |
//! | `timeseries.csv` | every `record.interval` cycles ([`Row`]): gate passings, fitness, collisions, automaton and gene sizes, counters, sensing share, speed |
//! | `summary.json` | the paper's figures (docs/MODEL.md D14), the behaviour diagnostics and class ([`crate::swarm::behaviour`]), a final-state checksum, and under `execution` everything that describes the execution rather than the run |
//! | `best.marb`, `best.mapt`, `best.dot` (`best.svg` with Graphviz) | the fittest robot's behaviour and translator at the end |
//! | `trajectory.csv`, `trajectory.svg`, `trajectory.png` | the fittest robots' paths over the last cycles |
//! | `timeseries.svg` | fitness and gate passings over time |
//! | `trace.csv` | with `record.trace`: the state checksum after every cycle (to compare runs cycle by cycle) |
//!
//! The figures: gate passings per 100 cycles over the whole swarm, averaged over the run; mean
//! fitness averaged over robots and cycles; the run belongs to the gate-passing groups (2 and 3
//! of Sec. 5) when it exceeds 0.8 passings per 100 cycles.

use crate::results::timeseries::Row;
use crate::results::trajectory::TrajectoryRow;
use crate::results::trajectory::write_trajectory;
use crate::swarm::behaviour::Diagnostics;
use crate::swarm::behaviour::Tracker;
use crate::swarm::checkpoint::RecorderState;
use crate::swarm::config::{RunConfig, TRACKED_ROBOTS};
use crate::swarm::contract::Execution;
use crate::swarm::contract::Marks;
use crate::swarm::contract::Observer;
use crate::swarm::contract::SwarmView;
use crate::util::io::write_atomic;
use anyhow::{Context, Result};
use arena_sim::Pose;
use robot_node::fitness::Books;
use serde::{Deserialize, Serialize};
use std::fs::File;

use std::path::{Path, PathBuf};

/// A fresh folder under `runs/`: `runs/<mode>-seed<seed>`, numbered when it exists already.
pub fn default_out(cfg: &RunConfig) -> PathBuf {
    let base = format!("runs/{}-seed{}", cfg.brain.mode, cfg.seed);
    let mut p = PathBuf::from(&base);
    let mut k = 2;
    while p.exists() {
        p = PathBuf::from(format!("{base}-{k}"));
        k += 1;
    }
    p
}

/// Whether the folder holds a finished run: a `summary.json` that is not an interrupted run's.
pub fn finished(out: &Path) -> bool {
    let path = out.join("summary.json");
    path.exists()
        && Summary::read(&path)
            .ok()
            .is_none_or(|s| s.execution.interrupted_after.is_none())
}

/// Refuses a results folder that already holds a finished run (its `summary.json`), so that a
/// run is never overwritten by accident.
pub fn refuse_finished(out: &Path) -> Result<()> {
    if finished(out) {
        anyhow::bail!(
            "--out {} holds a finished run (summary.json); choose another folder or remove it",
            out.display()
        );
    }
    Ok(())
}

/// Ok for a finished run; for an interrupted one, the error that says where its summary is
/// and how to go on (`resume`: the command that continues it).
pub fn refuse_interrupted(s: &Summary, cfg: &RunConfig, dir: &Path, resume: &str) -> Result<()> {
    match s.execution.interrupted_after {
        None => Ok(()),
        Some(c) => anyhow::bail!(
            "interrupted after cycle {c} of {}: {} holds the summary of the cycles so far; \
             continue with `{resume} --resume {}`",
            cfg.cycles,
            dir.display(),
            dir.display()
        ),
    }
}

/// Refuses a folder for a fresh run: a finished run ([`refuse_finished`]), or an interrupted
/// one (checkpoints, robot states or an interrupted summary), which `--resume` continues.
pub fn refuse_used(out: &Path, resume: &str) -> Result<()> {
    refuse_finished(out)?;
    if out.join("summary.json").exists()
        || out.join("state").exists()
        || crate::swarm::checkpoint::dir(out).exists()
    {
        anyhow::bail!(
            "--out {} holds an interrupted run (checkpoints, robot states or an interrupted \
             summary): continue it with `{resume} --resume {}`, or remove it",
            out.display(),
            out.display()
        );
    }
    Ok(())
}

/// One row of `trace.csv`: the state checksum ([`crate::swarm::contract::checksum`]) after a cycle.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct TraceRow {
    pub cycle: u64,
    pub checksum: String,
}

/// The state of the swarm at the end of the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Final {
    pub mean_fitness: f64,
    pub best_robot: u32,
    pub best_fitness: f64,
    pub best_states: usize,
    pub best_transitions: usize,
    pub mean_states: f64,
    pub mean_behaviour_gene: f64,
    pub mean_translator_states: f64,
    pub behaviour_changes: u64,
    pub translator_changes: u64,
    pub translator_undone: u64,
    pub adoptions: u64,
    /// Children made by recombination (only with `brain.recombination > 0`).
    #[serde(default, skip_serializing_if = "crate::swarm::contract::is_zero")]
    pub recombinations: u64,
    /// Reproductions at which a memory genome came back (only with `brain.memory`).
    #[serde(default, skip_serializing_if = "crate::swarm::contract::is_zero")]
    pub memory_restores: u64,
}

/// The fitness books of a run (issue 41; `robot_node::fitness`): the paper's mean fitness split
/// by the rule that made it, and what each rule moved over the run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FitnessBooks {
    /// The run's mean fitness (over robots and cycles, `mean_fitness`) by origin: each robot's
    /// fitness at each cycle split into what the snapshot terms, reproduction and resets put
    /// there and evaporation left (`Fitness::live`); the terms sum to `mean_fitness` up to
    /// float rounding (`evaporation` is 0: it halves every term).
    pub mean_fitness: Books,
    /// Each term of `mean_fitness` over the sum of the terms' sizes (signed; their sizes sum
    /// to 1): how much of the figure each rule made.
    pub shares: Books,
    /// What each rule changed the fitness by over the run, per robot and 1,000 cycles
    /// (`Fitness::books` at the end); they sum to the final mean fitness per 1,000 cycles
    /// of the run.
    pub flows_per_1000_cycles: Books,
}

impl FitnessBooks {
    /// The books of the swarm now.
    pub fn of(s: &dyn SwarmView) -> FitnessBooks {
        let n = s.config().robots.max(1) as f64;
        let cycles = s.cycle().max(1) as f64;
        let (mut stock, mut flows) = (Books::default(), Books::default());
        for i in 0..s.config().robots {
            let st = s.status(i);
            stock = stock.add_scaled(&st.books_sum, 1.0 / (n * cycles));
            flows = flows.add_scaled(&st.books, 1000.0 / (n * cycles));
        }
        let gross: f64 = stock.terms().iter().map(|(_, v)| v.abs()).sum();
        let k = if gross > 0.0 { 1.0 / gross } else { 0.0 };
        FitnessBooks {
            mean_fitness: stock,
            shares: stock.scaled(k),
            flows_per_1000_cycles: flows,
        }
    }
}

/// `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub robots: usize,
    pub cycles: u64,
    pub seed: u64,
    pub mode: robot_node::Mode,
    /// ε_trans of the run (flexible GPM), as a probability.
    pub epsilon_trans: f64,
    /// Gate passings of the whole swarm over the run.
    pub gate_passings: u64,
    /// The paper's measure: gate passings per 100 cycles over the whole swarm.
    pub gate_passings_per_100_cycles: f64,
    /// Fitness averaged over robots and cycles.
    pub mean_fitness: f64,
    /// Whether the run is in the gate-passing groups (> 0.8 passings per 100 cycles, Sec. 5).
    pub gate_passing_group: bool,
    pub collisions: u64,
    pub epochs: u64,
    /// What behaviour the run evolved ([`crate::swarm::behaviour`]).
    pub behaviour: Diagnostics,
    /// Where the fitness came from ([`FitnessBooks`]; zero in summaries before issue 41).
    #[serde(default)]
    pub fitness_books: FitnessBooks,
    #[serde(rename = "final")]
    pub end: Final,
    /// FNV-1a over the final state of every robot.
    pub checksum: String,
    pub execution: Execution,
}

impl Summary {
    /// The summary of the swarm now; `behaviour` has followed the run's time-series rows.
    pub fn of(s: &dyn SwarmView, behaviour: &Tracker, execution: Execution) -> Summary {
        let c = s.config();
        let t = s.totals();
        let cycles = s.cycle().max(1);
        let per100 = t.passings as f64 * 100.0 / cycles as f64;
        let best_id = crate::swarm::contract::best(s);
        let best = s.status(best_id);
        // The swarm's state now: the same aggregation as a time-series row.
        let now = Row::of(s, &Marks::default());
        let behaviour = behaviour.finish(now.sensing_share, best.senses);
        let gate = per100 > crate::swarm::behaviour::GATE_RATE;
        Summary {
            robots: c.robots,
            cycles: s.cycle(),
            seed: c.seed,
            mode: c.brain.mode,
            epsilon_trans: c.brain.translator_mutation.epsilon,
            gate_passings: t.passings,
            gate_passings_per_100_cycles: per100,
            mean_fitness: crate::swarm::contract::mean_fitness(s),
            gate_passing_group: gate,
            collisions: t.collisions,
            epochs: t.epochs,
            behaviour,
            fitness_books: FitnessBooks::of(s),
            end: Final {
                mean_fitness: now.mean_fitness,
                best_robot: best_id as u32,
                best_fitness: best.fitness,
                best_states: best.states,
                best_transitions: best.transitions,
                mean_states: now.mean_states,
                mean_behaviour_gene: now.mean_behaviour_gene,
                mean_translator_states: now.mean_translator_states,
                behaviour_changes: now.behaviour_changes,
                translator_changes: now.translator_changes,
                translator_undone: (0..c.robots)
                    .map(|i| s.status(i).stats.translator_undone)
                    .sum(),
                adoptions: now.adoptions,
                recombinations: (0..c.robots)
                    .map(|i| s.status(i).stats.recombinations)
                    .sum(),
                memory_restores: (0..c.robots)
                    .map(|i| s.status(i).stats.memory_restores)
                    .sum(),
            },
            checksum: crate::swarm::contract::checksum(s),
            execution,
        }
    }

    pub fn read(path: &Path) -> Result<Summary> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        serde_json::from_str(&text).with_context(|| format!("{} is not a summary", path.display()))
    }
}

/// A csv writer that continues `path` after its first `len` bytes (what follows is cut off);
/// the header is written again only when the file had none yet.
fn continue_csv(path: &Path, len: u64) -> Result<csv::Writer<File>> {
    let f = std::fs::OpenOptions::new()
        .write(true)
        .open(path)
        .with_context(|| format!("opening {} to resume", path.display()))?;
    let have = f.metadata()?.len();
    if have < len {
        anyhow::bail!(
            "{} has {have} bytes, fewer than the {len} of the checkpoint: it was changed since",
            path.display()
        );
    }
    f.set_len(len)?;
    let mut f = f;
    std::io::Seek::seek(&mut f, std::io::SeekFrom::End(0))?;
    Ok(csv::WriterBuilder::new()
        .has_headers(len == 0)
        .from_writer(f))
}

/// The observer that writes a results folder while the run goes on.
pub struct Recorder {
    dir: PathBuf,
    interval: u64,
    series: csv::Writer<File>,
    prev: Marks,
    behaviour: Tracker,
    /// Robots whose poses are kept during the last cycles.
    tracked: usize,
    window_start: u64,
    tracks: Vec<Vec<(u64, Pose)>>,
    trace: Option<csv::Writer<File>>,
    /// The cycles after which this run was resumed from checkpoints.
    resumed_after: Vec<u64>,
    error: Option<anyhow::Error>,
    /// What [`Observer::end`] wrote: the summary, or why it could not.
    outcome: Option<Result<Summary>>,
}

impl Recorder {
    /// Creates the folder and writes `config.toml` and the time series header.
    pub fn create(dir: &Path, cfg: &RunConfig) -> Result<Recorder> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        write_atomic(&dir.join("config.toml"), cfg.to_toml().as_bytes())?;
        let mut files = vec!["timeseries.csv"];
        if cfg.record.trace {
            files.push("trace.csv");
        }
        for f in files {
            let path = dir.join(f);
            File::create(&path).with_context(|| format!("creating {}", path.display()))?;
        }
        let start = RecorderState {
            prev: Marks::default(),
            behaviour: Tracker::new(cfg.robots, cfg.record.interval),
            // Poses of the first 100 robots only (see `record.trajectory_robots`).
            tracks: vec![Vec::new(); cfg.robots.min(TRACKED_ROBOTS)],
            series_len: 0,
            trace_len: cfg.record.trace.then_some(0),
            resumed_after: Vec::new(),
        };
        Self::open(dir, cfg, start)
    }

    /// The recorder of a run in `dir` that continues from the checkpoint of `cycle`, whose
    /// recorder state is `state`.
    pub fn resume(
        dir: &Path,
        cfg: &RunConfig,
        cycle: u64,
        mut state: RecorderState,
    ) -> Result<Recorder> {
        state.resumed_after.push(cycle);
        Self::open(dir, cfg, state)
    }

    /// The recorder of the run in `dir` in `state`, its files continued after the lengths the
    /// state gives (a new run: empty files, from their headers).
    fn open(dir: &Path, cfg: &RunConfig, state: RecorderState) -> Result<Recorder> {
        let series = continue_csv(&dir.join("timeseries.csv"), state.series_len)?;
        let trace = match (cfg.record.trace, state.trace_len) {
            (true, Some(len)) => Some(continue_csv(&dir.join("trace.csv"), len)?),
            (false, None) => None,
            _ => anyhow::bail!("the checkpoint and record.trace disagree"),
        };
        let tracked = cfg.robots.min(TRACKED_ROBOTS);
        if state.tracks.len() != tracked {
            anyhow::bail!(
                "the checkpoint tracks {} robots, not {tracked}",
                state.tracks.len()
            );
        }
        Ok(Recorder {
            dir: dir.to_path_buf(),
            interval: cfg.record.interval,
            series,
            prev: state.prev,
            behaviour: state.behaviour,
            tracked,
            window_start: cfg.cycles.saturating_sub(cfg.record.trajectory_cycles) + 1,
            tracks: state.tracks,
            trace,
            resumed_after: state.resumed_after,
            error: None,
            outcome: None,
        })
    }

    /// The recorder's state now, its files flushed ([`RecorderState`]).
    fn state(&mut self) -> Result<RecorderState> {
        self.series.flush().context("writing timeseries.csv")?;
        let series_len = self.series.get_ref().metadata()?.len();
        let trace_len = match &mut self.trace {
            Some(t) => {
                t.flush().context("writing trace.csv")?;
                Some(t.get_ref().metadata()?.len())
            }
            None => None,
        };
        Ok(RecorderState {
            prev: self.prev,
            behaviour: self.behaviour.clone(),
            tracks: self.tracks.clone(),
            series_len,
            trace_len,
            resumed_after: self.resumed_after.clone(),
        })
    }

    /// Writes the checkpoint of the cycle just recorded, with the runner's `side` of it.
    fn checkpoint(&mut self, s: &dyn SwarmView, side: crate::swarm::contract::Side) -> Result<()> {
        crate::swarm::checkpoint::Checkpoint {
            cycle: s.cycle(),
            config: s.config().to_toml(),
            arena: s.arena().snapshot(),
            recorder: self.state()?,
            side,
        }
        .write(&self.dir)
    }

    /// The run's summary once [`Observer::end`] has written the folder, or the first error of
    /// the run.
    pub fn into_summary(self) -> Result<Summary> {
        self.outcome
            .unwrap_or_else(|| Err(anyhow::anyhow!("the run ended before the recorder's end")))
    }

    /// Writes everything that is written at the end; returns the summary.
    fn write_end(&mut self, s: &dyn SwarmView, mut execution: Execution) -> Result<Summary> {
        execution.resumed_after.clone_from(&self.resumed_after);
        execution.interrupted_after = (s.cycle() < s.config().cycles).then_some(s.cycle());
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.series.flush().context("writing timeseries.csv")?;
        if let Some(t) = &mut self.trace {
            t.flush().context("writing trace.csv")?;
        }
        let summary = Summary::of(s, &self.behaviour, execution);
        // An embedded run stopped by a signal continues from where it stopped: a checkpoint of
        // this cycle (its state is the runner's alone). A distributed one goes on from its newest
        // periodic checkpoint, the cycle the robots keep copies of their state for.
        if summary.execution.interrupted_after.is_some() {
            let side = s.side();
            if matches!(side, crate::swarm::contract::Side::Embedded { .. }) {
                self.checkpoint(s, side)
                    .context("writing the checkpoint of the interruption")?;
            }
        }
        let best = s.genome(summary.end.best_robot as usize);
        std::fs::write(
            self.dir.join("best.marb"),
            robot_node::text::print(&*best.behaviour),
        )?;
        std::fs::write(
            self.dir.join("best.mapt"),
            robot_node::text::print(&*best.translator),
        )?;
        std::fs::write(
            self.dir.join("best.dot"),
            robot_node::text::dot(&*best.behaviour),
        )?;
        // The fittest robots among the tracked ones.
        let fitness: Vec<f64> = (0..self.tracked).map(|i| s.status(i).fitness).collect();
        let mut ids: Vec<usize> = (0..self.tracked).collect();
        ids.sort_by(|&a, &b| fitness[b].total_cmp(&fitness[a]).then(a.cmp(&b)));
        ids.truncate(s.config().record.trajectory_robots);
        ids.sort();
        let rows = ids.iter().flat_map(|&i| {
            self.tracks[i]
                .iter()
                .map(move |(c, p)| TrajectoryRow::new(i, *c, p))
        });
        let csv = write_trajectory(&s.config().arena, rows)?;
        std::fs::write(self.dir.join("trajectory.csv"), csv)?;
        // The summary before the pictures: a picture that fails must not lose it, and the
        // pictures can be drawn again from the files (`evoswarm inspect`).
        write_atomic(
            &self.dir.join("summary.json"),
            serde_json::to_string_pretty(&summary)?.as_bytes(),
        )?;
        // A finished run is not resumed: its checkpoints go. An interrupted one keeps them.
        let checkpoints = crate::swarm::checkpoint::dir(&self.dir);
        if summary.execution.interrupted_after.is_none() && checkpoints.exists() {
            let _ = std::fs::remove_dir_all(checkpoints);
        }
        if let Err(e) = crate::results::pictures::draw_pictures(&self.dir) {
            eprintln!(
                "warning: the pictures of {} were not drawn: {e:#} (`evoswarm inspect` draws them again)",
                self.dir.display()
            );
        }
        Ok(summary)
    }
}

impl Observer for Recorder {
    fn end(&mut self, s: &dyn SwarmView, execution: &Execution) {
        let outcome = self.write_end(s, execution.clone());
        self.outcome = Some(outcome);
    }

    fn cycle(&mut self, s: &dyn SwarmView) {
        let t = s.cycle();
        if t.is_multiple_of(self.interval) {
            let now = Marks::of(s);
            let row = Row::between(s, &self.prev, &now);
            self.behaviour.row(row.sample(&self.prev, &now));
            self.prev = now;
            // Flushed row by row: what a killed run leaves on disk is its time series so far.
            if let Err(e) = self
                .series
                .serialize(&row)
                .and_then(|()| Ok(self.series.flush()?))
                && self.error.is_none()
            {
                self.error = Some(anyhow::Error::new(e).context("writing timeseries.csv"));
            }
        }
        if let Some(f) = &mut self.trace
            && let Err(e) = f.serialize(TraceRow {
                cycle: t,
                checksum: crate::swarm::contract::checksum(s),
            })
            && self.error.is_none()
        {
            self.error = Some(anyhow::Error::new(e).context("writing trace.csv"));
        }
        if t >= self.window_start {
            for (i, track) in self.tracks.iter_mut().enumerate() {
                track.push((t, s.world().pose(i)));
            }
        }
        if s.config().checkpoint_due(t)
            && self.error.is_none()
            && let Err(e) = self.checkpoint(s, s.side())
        {
            self.error = Some(e.context(format!("writing the checkpoint of cycle {t}")));
        }
    }
}
