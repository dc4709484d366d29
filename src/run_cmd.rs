//! `evoswarm run`: one embedded run with its results folder.

use crate::config::{Layers, RunConfig};
use crate::progress::Progress;
use crate::record::{Recorder, Summary};
use crate::runner::Swarm;
use anyhow::Result;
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
        .unwrap_or_else(|| default_out(&cfg));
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
