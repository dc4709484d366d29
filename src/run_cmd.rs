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
