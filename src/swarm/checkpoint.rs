//! Checkpoints: a run's whole state after a cycle, in one file, so that a run that was killed
//! continues from it (`evoswarm run --resume`, `evoswarm launch --resume`) and gives the same
//! results as a run that never stopped.
//!
//! A [`Checkpoint`] holds what both runners share (the arena's world, totals and cycle; the
//! recorder's running figures and how much of each file belongs to the run so far) and what
//! belongs to one runner ([`Side`]): the embedded runner's brains, or the arena node's roster
//! of the robots' last reports (the robots keep their own state, `crate::ros::robot`).
//!
//! File: `<out>/checkpoints/cycle-<cycle>.ckpt` = [`MAGIC`], the format version (4 bytes, little
//! endian) and the state in postcard (serde, compact, floats bit for bit; not self-describing,
//! so no type in a checkpoint may skip a field when serializing). Written atomically
//! (temporary file, rename) after the recorder's cycle; the newest [`KEEP`] are kept.

use crate::swarm::behaviour::Tracker;
use crate::swarm::config::RunConfig;
use crate::swarm::contract::Arena;
use crate::swarm::contract::Marks;
use crate::swarm::contract::Side;
use anyhow::{Context, Result, anyhow, bail};
use arena_sim::Pose;
use arena_sim::WorldState;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The first bytes of every checkpoint file.
pub const MAGIC: &[u8] = b"evoswarm checkpoint\n";
/// The version of the layout after [`MAGIC`]; a file of another version is refused.
pub const FORMAT: u32 = 1;
/// How many checkpoints a run keeps (the newest).
pub const KEEP: usize = 2;

/// The arena's side of a swarm as data ([`Arena`] without its configuration).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArenaState {
    pub world: WorldState,
    pub totals: crate::swarm::contract::Totals,
    pub cycle: u64,
}

impl Arena {
    pub fn snapshot(&self) -> ArenaState {
        ArenaState {
            world: self.world.snapshot(),
            totals: self.totals.clone(),
            cycle: self.cycle,
        }
    }

    /// The arena of `cfg` in `state`.
    pub fn restore(cfg: &RunConfig, state: ArenaState) -> Result<Arena> {
        Ok(Arena {
            world: arena_sim::World::restore(&cfg.arena, state.world)
                .context("the checkpoint's world")?,
            cfg: cfg.clone(),
            totals: state.totals,
            cycle: state.cycle,
        })
    }
}

/// What a [`crate::results::record::Recorder`] carries from cycle to cycle besides its files, and how much of each
/// file the run has written so far: a checkpoint holds it, `Recorder::resume` takes it back.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RecorderState {
    pub(crate) prev: Marks,
    pub(crate) behaviour: Tracker,
    pub(crate) tracks: Vec<Vec<(u64, Pose)>>,
    /// Bytes of `timeseries.csv` and (with `record.trace`) of `trace.csv`.
    pub(crate) series_len: u64,
    pub(crate) trace_len: Option<u64>,
    /// The cycles after which the run was resumed so far.
    pub(crate) resumed_after: Vec<u64>,
}

/// A run's state after `cycle`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    pub cycle: u64,
    /// The run's configuration as TOML (`config.toml`): resuming under another is refused.
    pub config: String,
    pub arena: ArenaState,
    pub recorder: RecorderState,
    pub side: Side,
}

/// The folder of a run's checkpoints.
pub fn dir(out: &Path) -> PathBuf {
    out.join("checkpoints")
}

fn file(out: &Path, cycle: u64) -> PathBuf {
    dir(out).join(format!("cycle-{cycle:012}.ckpt"))
}

impl Checkpoint {
    /// Writes this checkpoint into `out/checkpoints/` atomically and forgets all but the newest
    /// [`KEEP`].
    pub fn write(&self, out: &Path) -> Result<()> {
        let d = dir(out);
        std::fs::create_dir_all(&d).with_context(|| format!("creating {}", d.display()))?;
        let mut bytes = MAGIC.to_vec();
        bytes.extend(FORMAT.to_le_bytes());
        bytes.extend(postcard::to_stdvec(self).context("encoding a checkpoint")?);
        crate::util::io::write_atomic(&file(out, self.cycle), &bytes)?;
        let all = cycles(out)?;
        for c in &all[..all.len().saturating_sub(KEEP)] {
            let _ = std::fs::remove_file(file(out, *c));
        }
        Ok(())
    }

    /// The checkpoint of `cycle` in `out`.
    pub fn read(out: &Path, cycle: u64) -> Result<Checkpoint> {
        let path = file(out, cycle);
        let bytes = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
        let body = bytes
            .strip_prefix(MAGIC)
            .ok_or_else(|| anyhow!("{} is not an evoswarm checkpoint", path.display()))?;
        let (version, body) = body
            .split_first_chunk::<4>()
            .ok_or_else(|| anyhow!("{} is cut short", path.display()))?;
        let version = u32::from_le_bytes(*version);
        if version != FORMAT {
            bail!(
                "{} has checkpoint format {version}; this evoswarm reads format {FORMAT}",
                path.display()
            );
        }
        let c: Checkpoint = postcard::from_bytes(body)
            .with_context(|| format!("{} does not decode", path.display()))?;
        if c.cycle != cycle {
            bail!("{} holds cycle {}, not {cycle}", path.display(), c.cycle);
        }
        Ok(c)
    }

    /// The newest checkpoint of `out` that reads back and belongs to `cfg`; an error says why
    /// there is none.
    pub fn newest(out: &Path, cfg: &RunConfig) -> Result<Checkpoint> {
        let all = cycles(out)?;
        let mut why = Vec::new();
        for &c in all.iter().rev() {
            match Checkpoint::read(out, c) {
                Ok(k) if k.config == cfg.to_toml() => return Ok(k),
                Ok(_) => why.push(format!(
                    "cycle {c}: written for another configuration than {}",
                    out.join("config.toml").display()
                )),
                Err(e) => why.push(format!("cycle {c}: {e:#}")),
            }
        }
        if why.is_empty() {
            bail!(
                "{} holds no checkpoint (distributed.checkpoint_interval = {}; the run may have \
                 stopped before its first)",
                dir(out).display(),
                cfg.distributed.checkpoint_interval
            );
        }
        bail!(
            "no usable checkpoint in {}: {}",
            dir(out).display(),
            why.join("; ")
        )
    }
}

/// The cycles of the checkpoints in `out`, oldest first.
pub fn cycles(out: &Path) -> Result<Vec<u64>> {
    crate::util::io::numbered_files(&dir(out), "cycle-", ".ckpt")
}
