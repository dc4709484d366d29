//! `evoswarm run`: one embedded run with its results folder.

use crate::checkpoint::Checkpoint;
use crate::config::{Layers, RunConfig};
use crate::progress::Progress;
use crate::record::{Recorder, Summary};
use crate::runner::Swarm;
use anyhow::Result;
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// Runs `cfg` in `out` until its last cycle or until `stop` (then the summary is marked
/// `interrupted_after`): from the start, or, when `out` holds checkpoints of this
/// configuration, on from the newest (what a stopped sweep does when it is run again).
pub fn run_to(cfg: &RunConfig, out: &Path, quiet: bool, stop: &AtomicBool) -> Result<Summary> {
    let ckpt = match crate::checkpoint::cycles(out) {
        Ok(c) if !c.is_empty() => Some(Checkpoint::newest(out, cfg)?),
        _ => None,
    };
    run_from(cfg, out, ckpt, quiet, stop)
}

/// Runs `cfg` in `out` from the start or on from `ckpt`, until its last cycle or `stop`.
fn run_from(
    cfg: &RunConfig,
    out: &Path,
    ckpt: Option<Checkpoint>,
    quiet: bool,
    stop: &AtomicBool,
) -> Result<Summary> {
    let (mut recorder, mut swarm) = match ckpt {
        None => (Recorder::create(out, cfg)?, Swarm::new(cfg)?),
        Some(c) => {
            if !quiet {
                eprintln!(
                    "resuming {} after cycle {} of {} (checkpoint {})",
                    out.display(),
                    c.cycle,
                    cfg.cycles,
                    crate::checkpoint::dir(out).display()
                );
            }
            (
                Recorder::resume(out, cfg, c.cycle, c.recorder.clone())?,
                Swarm::restore(cfg, c)?,
            )
        }
    };
    let mut progress = Progress::new(cfg.cycles, quiet);
    swarm.run_until(&mut (&mut recorder, &mut progress), stop);
    recorder.into_summary()
}

/// What the terminal shows at the end of `run` or `run --resume`; an interrupted run is an
/// error that says how to go on.
fn report(summary: &Summary, cfg: &RunConfig, dir: &Path, quiet: bool) -> Result<()> {
    if !quiet {
        println!("{}", crate::inspect::describe(summary));
        println!("results in {}", dir.display());
    }
    crate::record::refuse_interrupted(summary, cfg, dir, "evoswarm run")
}

/// `evoswarm run --resume DIR`: continues the run in `dir` from its newest checkpoint, with the
/// configuration in its `config.toml`, to the same results as a run that never stopped.
pub fn resume_cmd(dir: &Path, quiet: bool) -> Result<()> {
    crate::record::refuse_finished(dir)?;
    let cfg = RunConfig::read(&dir.join("config.toml"))?;
    // A folder without checkpoints is refused, not run from the start.
    let ckpt = Checkpoint::newest(dir, &cfg)?;
    let stop = crate::signals::stop_flag()?;
    let summary = run_from(&cfg, dir, Some(ckpt), quiet, &stop)?;
    report(&summary, &cfg, dir, quiet)
}

pub fn run_cmd(layers: &Layers, out: Option<&Path>, quiet: bool) -> Result<()> {
    let cfg = layers.build()?;
    let out = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| crate::record::default_out(&cfg));
    crate::record::refuse_used(&out, "evoswarm run")?;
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
    let stop = crate::signals::stop_flag()?;
    let summary = run_to(&cfg, &out, quiet, &stop)?;
    report(&summary, &cfg, &out, quiet)
}
