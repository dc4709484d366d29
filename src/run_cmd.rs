//! `evoswarm run`: one embedded run with its results folder.

use crate::config::{Layers, RunConfig};
use crate::progress::Progress;
use crate::record::{Recorder, Summary};
use crate::runner::Swarm;
use anyhow::Result;
use std::path::Path;

/// Runs `cfg` to the end, writing its folder; progress as asked.
pub fn run_to(cfg: &RunConfig, out: &Path, quiet: bool) -> Result<Summary> {
    let mut recorder = Recorder::create(out, cfg)?;
    let mut swarm = Swarm::new(cfg)?;
    let mut progress = Progress::new(cfg.cycles, quiet);
    swarm.run(&mut (&mut recorder, &mut progress));
    recorder.into_summary()
}

/// `evoswarm run --resume DIR`: continues the run in `dir` from its newest checkpoint, with the
/// configuration in its `config.toml`, to the same results as a run that never stopped.
pub fn resume_cmd(dir: &Path, quiet: bool) -> Result<()> {
    crate::record::refuse_finished(dir)?;
    let cfg = RunConfig::read(&dir.join("config.toml"))?;
    let ckpt = crate::checkpoint::Checkpoint::newest(dir, &cfg)?;
    let cycle = ckpt.cycle;
    if !quiet {
        eprintln!(
            "resuming {} after cycle {cycle} of {} (checkpoint {})",
            dir.display(),
            cfg.cycles,
            crate::checkpoint::dir(dir).display()
        );
    }
    let mut recorder = Recorder::resume(dir, &cfg, cycle, ckpt.recorder.clone())?;
    let mut swarm = Swarm::restore(&cfg, ckpt)?;
    let mut progress = Progress::new(cfg.cycles, quiet);
    swarm.run(&mut (&mut recorder, &mut progress));
    let summary = recorder.into_summary()?;
    if !quiet {
        println!("{}", crate::inspect::describe(&summary));
        println!("results in {}", dir.display());
    }
    Ok(())
}

pub fn run_cmd(layers: &Layers, out: Option<&Path>, quiet: bool) -> Result<()> {
    let cfg = layers.build()?;
    let out = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| crate::record::default_out(&cfg));
    crate::record::refuse_finished(&out)?;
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
    let summary = run_to(&cfg, &out, quiet)?;
    if !quiet {
        println!("{}", crate::inspect::describe(&summary));
        println!("results in {}", out.display());
    }
    Ok(())
}
