//! `evoswarm run`: one embedded run with its results folder.

use crate::protocol::wire::Tap;
use crate::results::bag::BAG_DIR;
use crate::results::bag::BagWriter;
use crate::results::progress::Progress;
use crate::results::record::Recorder;
use crate::results::record::Summary;
use crate::swarm::args::{ConfigArgs, OutputArgs};
use crate::swarm::checkpoint::Checkpoint;
use crate::swarm::config::Layers;
use crate::swarm::config::RunConfig;
use crate::swarm::runner::Swarm;
use crate::view::scene::Scene;
use crate::view::serve::ServeArgs;
use crate::view::shared::Mode;
use crate::view::shared::Shared;
use crate::view::shared::ViewSink;
use anyhow::Result;
use std::path::Path;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Watching and recording an embedded run (`run --view`, `run --record`).
#[derive(clap::Args, Clone, Debug)]
pub struct WatchArgs {
    /// Show the run live on a web page (the URL is printed), paced at real time × --speed,
    /// with pause and single step; the run is the same run, watched or not.
    #[arg(long)]
    pub view: bool,
    /// Real time × SPEED with --view (one cycle per distributed.period_ms at 1; 0: as fast as
    /// it goes); the page changes it.
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// Record the topics a distributed swarm would have published into <out>/rosbag2 (rosbag2
    /// MCAP, at simulated time).
    #[arg(long)]
    pub record: bool,
    #[command(flatten)]
    pub serve: ServeArgs,
}

impl WatchArgs {
    pub fn none() -> WatchArgs {
        WatchArgs {
            view: false,
            speed: 1.0,
            record: false,
            serve: ServeArgs {
                port: 0,
                address: "127.0.0.1".into(),
                listen_fd: None,
            },
        }
    }
}

/// The observers of `--view` and `--record`.
type Watch = Tap<(Option<ViewSink>, Option<BagWriter>)>;

fn watch(cfg: &RunConfig, out: &Path, w: &WatchArgs, resumed: bool) -> Result<Option<Watch>> {
    if !(w.view || w.record) {
        return Ok(None);
    }
    crate::view::shared::check_speed(w.speed).map_err(|e| anyhow::anyhow!("--{e}"))?;
    if w.record && resumed {
        anyhow::bail!(
            "--record cannot record a resumed run (its recording would begin at the checkpoint)"
        );
    }
    let view = if w.view {
        let scene = Scene::new(&cfg.arena, cfg.robots, cfg.distributed.period_ms);
        let title = format!("embedded run, {} robots, seed {}", cfg.robots, cfg.seed);
        let shared = Shared::new(Mode::Embedded, title, String::new(), scene, w.speed);
        let (l, url) = w.serve.listener()?;
        crate::view::server::spawn(l, Arc::clone(&shared))?;
        crate::view::shared::announce(&url, "the run");
        Some(ViewSink::new(shared, cfg.distributed.period_ms))
    } else {
        None
    };
    let bag = if w.record {
        Some(BagWriter::create(&out.join(BAG_DIR))?)
    } else {
        None
    };
    Ok(Some(Tap::new(cfg, (view, bag))))
}

/// After the run: the recording finished (the view's server lives on in its thread).
fn unwatch(w: Option<Watch>, quiet: bool) -> Result<()> {
    let Some(tap) = w else { return Ok(()) };
    let (_, bag) = tap.sink;
    if let Some(b) = bag {
        let info = b.finish()?;
        if !quiet {
            eprintln!(
                "recorded {} messages on {} topics ({} bytes) into {}",
                info.messages,
                info.topics,
                info.bytes,
                info.path.display()
            );
        }
    }
    Ok(())
}

/// With `--view`, after the run: the page stays until Ctrl-C.
fn linger(w: &WatchArgs, stop: &AtomicBool) {
    if w.view && !stop.load(Ordering::Relaxed) {
        eprintln!("the run is over; the view stays open until Ctrl-C");
        while !stop.load(Ordering::Relaxed) {
            std::thread::sleep(std::time::Duration::from_millis(100));
        }
    }
}

/// Runs `cfg` in `out` until its last cycle or until `stop` (then the summary is marked
/// `interrupted_after`): from the start, or, when `out` holds checkpoints of this
/// configuration, on from the newest (what a stopped sweep does when it is run again).
pub fn run_to(cfg: &RunConfig, out: &Path, quiet: bool, stop: &AtomicBool) -> Result<Summary> {
    run_watched(cfg, out, quiet, stop, &WatchArgs::none())
}

/// [`run_to`], watched or recorded as `w` says.
fn run_watched(
    cfg: &RunConfig,
    out: &Path,
    quiet: bool,
    stop: &AtomicBool,
    w: &WatchArgs,
) -> Result<Summary> {
    let ckpt = match crate::swarm::checkpoint::cycles(out) {
        Ok(c) if !c.is_empty() => Some(Checkpoint::newest(out, cfg)?),
        _ => None,
    };
    run_from(cfg, out, ckpt, quiet, stop, w)
}

/// Runs `cfg` in `out` from the start or on from `ckpt`, until its last cycle or `stop`.
fn run_from(
    cfg: &RunConfig,
    out: &Path,
    ckpt: Option<Checkpoint>,
    quiet: bool,
    stop: &AtomicBool,
    w: &WatchArgs,
) -> Result<Summary> {
    let mut watching = watch(cfg, out, w, ckpt.is_some())?;
    let (mut recorder, mut swarm) = match ckpt {
        None => (Recorder::create(out, cfg)?, Swarm::new(cfg)?),
        Some(c) => {
            if !quiet {
                eprintln!(
                    "resuming {} after cycle {} of {} (checkpoint {})",
                    out.display(),
                    c.cycle,
                    cfg.cycles,
                    crate::swarm::checkpoint::dir(out).display()
                );
            }
            (
                Recorder::resume(out, cfg, c.cycle, c.recorder.clone())?,
                Swarm::restore(cfg, c)?,
            )
        }
    };
    let mut progress = Progress::new(cfg.cycles, quiet || w.view);
    let mut probe = cfg.record.loss_probe.then(crate::swarm::loss::Probe::new);
    swarm.run_until(
        &mut (&mut recorder, (&mut progress, (&mut watching, &mut probe))),
        stop,
    );
    let summary = recorder.into_summary();
    unwatch(watching, quiet)?;
    if let (Some(p), Ok(s)) = (probe, &summary)
        && s.execution.interrupted_after.is_none()
    {
        write_loss(out, p.into_record(), s)?;
    }
    summary
}

/// `loss.json`: the loss probe's record and its analysis (`crate::swarm::loss`).
fn write_loss(out: &Path, record: crate::swarm::loss::Record, s: &Summary) -> Result<()> {
    #[derive(serde::Serialize)]
    struct Loss {
        analysis: crate::swarm::loss::Analysis,
        #[serde(flatten)]
        record: crate::swarm::loss::Record,
    }
    let analysis = crate::swarm::loss::analyse(&record, s.robots, s.behaviour.lost_at);
    let text = serde_json::to_string(&Loss { analysis, record })?;
    crate::util::io::write_atomic(&out.join("loss.json"), text.as_bytes())
}

/// What the terminal shows at the end of `run` or `run --resume`; an interrupted run is an
/// error that says how to go on.
fn report(summary: &Summary, cfg: &RunConfig, dir: &Path, quiet: bool) -> Result<()> {
    if !quiet {
        println!("{}", crate::results::inspect::describe(summary));
        println!("results in {}", dir.display());
    }
    crate::results::record::refuse_interrupted(summary, cfg, dir, "evoswarm run")
}

/// `evoswarm run --resume DIR`: continues the run in `dir` from its newest checkpoint, with the
/// configuration in its `config.toml`, to the same results as a run that never stopped.
pub fn resume_cmd(dir: &Path, quiet: bool, w: &WatchArgs) -> Result<()> {
    crate::results::record::refuse_finished(dir)?;
    let cfg = RunConfig::read(&dir.join("config.toml"))?;
    // A folder without checkpoints is refused, not run from the start.
    let ckpt = Checkpoint::newest(dir, &cfg)?;
    let stop = crate::util::signals::stop_flag()?;
    let summary = run_from(&cfg, dir, Some(ckpt), quiet, &stop, w)?;
    report(&summary, &cfg, dir, quiet)?;
    linger(w, &stop);
    Ok(())
}

pub fn run_cmd(layers: &Layers, out: Option<&Path>, quiet: bool, w: &WatchArgs) -> Result<()> {
    let cfg = layers.build()?;
    let out = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| crate::results::record::default_out(&cfg));
    crate::results::record::refuse_used(&out, "evoswarm run")?;
    if !quiet {
        eprintln!(
            "running {} robots for {} cycles, {} GPM, seed {} → {}",
            cfg.robots,
            cfg.cycles,
            cfg.brain.mode,
            cfg.seed,
            out.display()
        );
    }
    let stop = crate::util::signals::stop_flag()?;
    let summary = run_watched(&cfg, &out, quiet, &stop, w)?;
    report(&summary, &cfg, &out, quiet)?;
    linger(w, &stop);
    Ok(())
}
/// `evoswarm run`.
#[derive(clap::Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub cfg: ConfigArgs,
    #[command(flatten)]
    pub output: OutputArgs,
    /// Continue the run in DIR from its newest checkpoint (its config.toml; no other
    /// configuration flags), to the results it would have had without stopping.
    #[arg(long, value_name = "DIR", conflicts_with = "out")]
    pub resume: Option<PathBuf>,
    #[command(flatten)]
    pub watch: crate::cmd::run::WatchArgs,
}

impl RunArgs {
    pub fn run(self) -> Result<()> {
        match self.resume {
            Some(dir) => {
                self.cfg.refuse_with("--resume")?;
                resume_cmd(&dir, self.output.quiet, &self.watch)
            }
            None => run_cmd(
                &self.cfg.layers()?,
                self.output.out.as_deref(),
                self.output.quiet,
                &self.watch,
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::swarm::config::Layers;

    /// Issue 41: the fitness books balance. In every row of `timeseries.csv` the six terms sum
    /// to the change of the mean fitness since the row before, and in `summary.json` the books
    /// of the mean fitness sum to it; under the paper's rule, fitness measured afresh, the
    /// memory genome with recombination, encounter selection, a snapshot period that does not
    /// divide the evaporation period, and random search.
    #[test]
    fn the_fitness_books_balance() {
        let variants: [&[&str]; 6] = [
            &[],
            &["brain.fresh_fitness=change"],
            &["brain.memory=true", "brain.recombination=0.5"],
            &["brain.selection=encounters"],
            &["brain.t_fit=7"],
            &["brain.control=random_search"],
        ];
        for extra in variants {
            let mut set: Vec<String> = [
                "robots=10",
                "cycles=6000",
                "record.interval=100",
                "brain.t_repr=100",
                "brain.behaviour_mutation.epsilon=0.05",
            ]
            .iter()
            .chain(extra)
            .map(|s| s.to_string())
            .collect();
            set.push("record.trajectory_cycles=0".into());
            let cfg = Layers {
                set,
                seed: Some(3),
                ..Layers::default()
            }
            .build()
            .unwrap();
            let dir = tempfile::tempdir().unwrap();
            let s = run_to(&cfg, dir.path(), true, &AtomicBool::new(false)).unwrap();
            let rows =
                crate::results::timeseries::read_timeseries(&dir.path().join("timeseries.csv"))
                    .unwrap();
            assert_eq!(rows.len(), 60);
            let mut before = 0.0f64;
            let mut seen = robot_node::fitness::Books::default();
            for r in &rows {
                let b = r.books();
                let tol = 1e-9 * (1.0 + r.mean_fitness.abs() + before.abs());
                assert!(
                    (b.total() - (r.mean_fitness - before)).abs() < tol,
                    "{extra:?} cycle {}: books {b:?} sum to {}, the mean fitness changed by {}",
                    r.cycle,
                    b.total(),
                    r.mean_fitness - before
                );
                before = r.mean_fitness;
                for (k, v) in b.to_array().into_iter().enumerate() {
                    let mut a = seen.to_array();
                    a[k] += v.abs();
                    seen = robot_node::fitness::Books::from_array(a);
                }
            }
            let f = &s.fitness_books;
            assert!(
                (f.mean_fitness.total() - s.mean_fitness).abs()
                    < 1e-9 * (1.0 + s.mean_fitness.abs()),
                "{extra:?}: {:?} against {}",
                f.mean_fitness,
                s.mean_fitness
            );
            let flows = f.flows_per_1000_cycles.total() * cfg.cycles as f64 / 1000.0;
            assert!(
                (flows - s.end.mean_fitness).abs() < 1e-9 * (1.0 + s.end.mean_fitness.abs()),
                "{extra:?}: {:?} against {}",
                f.flows_per_1000_cycles,
                s.end.mean_fitness
            );
            assert_eq!(f.mean_fitness.evaporation, 0.0);
            let gross: f64 = f.shares.terms().iter().map(|(_, v)| v.abs()).sum();
            assert!((gross - 1.0).abs() < 1e-12, "{:?}", f.shares);
            // The books are not all in one term: the start stands still, robots evaporate,
            // and (but for random search, which selects nothing) children inherit.
            assert!(
                seen.not_moving > 0.0 && seen.evaporation > 0.0,
                "{extra:?}: {seen:?}"
            );
            let selects = !extra.contains(&"brain.control=random_search");
            assert_eq!(seen.inherited > 0.0, selects, "{extra:?}: {seen:?}");
            assert_eq!(
                seen.reset > 0.0,
                extra.contains(&"brain.fresh_fitness=change"),
                "{extra:?}: {seen:?}"
            );
        }
    }

    /// Issue 41: the loss probe only observes: a run with it is the run without it (summary
    /// and time series), and its `loss.json` analyses the run's own loss.
    #[test]
    fn the_loss_probe_leaves_the_run_as_it_is() {
        let run = |probe: bool| {
            let cfg = Layers {
                set: vec![
                    "robots=10".into(),
                    "cycles=40000".into(),
                    "brain.t_repr=100".into(),
                    format!("record.loss_probe={probe}"),
                ],
                seed: Some(5),
                ..Layers::default()
            }
            .build()
            .unwrap();
            let dir = tempfile::tempdir().unwrap();
            let s = run_to(&cfg, dir.path(), true, &AtomicBool::new(false)).unwrap();
            let series = std::fs::read_to_string(dir.path().join("timeseries.csv")).unwrap();
            let loss = std::fs::read_to_string(dir.path().join("loss.json")).ok();
            (s, series, loss)
        };
        let (a, series_a, loss_a) = run(false);
        let (b, series_b, loss_b) = run(true);
        assert!(loss_a.is_none());
        assert_eq!((a.checksum, a.behaviour), (b.checksum, b.behaviour.clone()));
        assert_eq!(series_a, series_b);
        let loss: serde_json::Value = serde_json::from_str(&loss_b.unwrap()).unwrap();
        assert_eq!(
            loss["analysis"]["lost_at"],
            serde_json::json!(b.behaviour.lost_at)
        );
        assert_eq!(loss["bins"].as_array().unwrap().len(), 40);
        assert_eq!(loss["alive"][39]["ids"].as_array().unwrap().len(), 10);
        let passings: u64 = loss["bins"]
            .as_array()
            .unwrap()
            .iter()
            .map(|b| b["passings"].as_u64().unwrap())
            .sum();
        assert_eq!(passings, b.gate_passings, "the probe counts every passing");
    }
}
