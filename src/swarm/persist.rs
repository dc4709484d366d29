//! A robot's durable state: what lets a robot process that died come back as the robot it was
//! (its genome, translator, fitness and its sums, counters and random stream), and lets a
//! resumed run give the same results as one that never stopped. Nothing here knows ROS: a real
//! robot's node keeps the same files.
//!
//! In a robot's state folder (`--state-dir`, `<out>/state/` under `evoswarm launch`):
//!
//! | file | what | written |
//! |---|---|---|
//! | `robot_<i>.json` | [`RobotState`] after a cycle `c`: the brain ([`BrainState`]), its own offer of `c`, counters | atomically every [`FOLD_EVERY`] cycles, at every checkpoint and on SIGTERM |
//! | `robot_<i>.journal` | one [`Entry`] per cycle answered since (its length as 4 bytes little endian, then postcard): the perception and the offers its brain took, or that it stood still | appended (and flushed) before the cycle's operation goes out |
//! | `robot_<i>.cycle-<c>.json` | the [`RobotState`] after checkpoint cycle `c` (the newest [`KEEP`]) | at every `distributed.checkpoint_interval` |
//!
//! Restart ([`StateDir::load`]): the state file, then the journal's entries after its cycle
//! replayed through the brain (deterministic: the same inputs give the same brain), so the robot
//! is back at the last cycle it answered, with that cycle's operation and own offer. Resume of a
//! run from the arena's checkpoint of cycle `c` ([`StateDir::load_checkpoint`]): the state of
//! that cycle, the journal discarded.
//!
//! Order within a cycle `t` (robot node): `begin(t)`, the trade, `finish(t)`, then
//! [`StateDir::record`] (journal entry; every [`FOLD_EVERY`] cycles and on checkpoint cycles the
//! state file and the journal emptied, on checkpoint cycles also the copy), then the operation is
//! sent. So no operation leaves a robot that its files cannot give back.
//!
//! The journal entry is the one write a cycle needs (it reaches the kernel before the operation
//! leaves, so it survives a kill of the process). The state file is only a starting point for the
//! replay: until issue 31 it was written at every own reproduction cycle (every `t_repr` = 400
//! cycles), each time with a new journal (a temporary file, a rename, a truncation: file-system
//! metadata work in every robot every 400 cycles); now every 10,000 cycles, and a restart replays
//! at most that many entries (a few milliseconds of brain cycles).

use crate::swarm::config::RunConfig;
use anyhow::{Context, Result, anyhow, bail};
use robot_node::{BehaviourOp, Brain, BrainState, GenomeOffer, Perception};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The version of the state file's layout.
pub const FORMAT: u32 = 1;
/// How many checkpoint copies a robot keeps (the newest).
pub const KEEP: usize = 3;
/// Every this many cycles the journal folds into a new state file (besides the checkpoints): a
/// restart then replays at most this many journal entries.
pub const FOLD_EVERY: u64 = 10_000;

/// A robot's state after a cycle (the file `robot_<i>.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotState {
    pub format: u32,
    pub robot: u32,
    /// The run's configuration (TOML): a state of another run is refused.
    pub config: String,
    /// How many times this robot's process came back from its state so far.
    pub restarts: u32,
    /// The brain after cycle `brain.cycle`.
    pub brain: BrainState,
    /// The robot's own offer of that cycle, if it made one (sent again after a restart).
    pub offer: Option<GenomeOffer>,
    /// The operation of that cycle (answered again when the arena asks for it).
    pub op: BehaviourOp,
    /// Neighbour offers that did not arrive in time, so far.
    pub offers_missed: u64,
}

/// One journal line: what the brain took in cycle `cycle`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Entry {
    pub cycle: u64,
    /// The perception of a cycle it ran; `None`: it stood still ([`Brain::stand_still`]).
    pub perception: Option<Perception>,
    /// The offers its brain's `finish` took, in order.
    pub offers: Vec<GenomeOffer>,
    pub offers_missed: u64,
}

/// A robot back from its files: its brain at `state.brain.cycle` and what it said then.
pub struct Restored {
    pub brain: Brain,
    /// The last cycle answered (0: none).
    pub cycle: u64,
    pub op: BehaviourOp,
    pub offer: Option<GenomeOffer>,
    pub restarts: u32,
    pub offers_missed: u64,
}

/// The state folder of robot `robot` and its open journal.
pub struct StateDir {
    dir: PathBuf,
    robot: u32,
    config: String,
    journal: Option<std::io::BufWriter<std::fs::File>>,
    /// Restarts so far, written with every state.
    pub restarts: u32,
}

impl StateDir {
    /// The state folder `dir` of robot `robot` in the run `cfg` (created if need be).
    pub fn open(dir: &Path, robot: u32, cfg: &RunConfig) -> Result<StateDir> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        Ok(StateDir {
            dir: dir.to_path_buf(),
            robot,
            config: cfg.to_toml(),
            journal: None,
            restarts: 0,
        })
    }

    pub fn state_file(&self) -> PathBuf {
        self.dir.join(format!("robot_{}.json", self.robot))
    }
    fn journal_file(&self) -> PathBuf {
        self.dir.join(format!("robot_{}.journal", self.robot))
    }
    pub fn checkpoint_file(dir: &Path, robot: u32, cycle: u64) -> PathBuf {
        dir.join(format!("robot_{robot}.cycle-{cycle:012}.json"))
    }

    fn read_state(&self, path: &Path) -> Result<RobotState> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let s: RobotState = serde_json::from_str(&text)
            .with_context(|| format!("{} is not a robot state", path.display()))?;
        if s.format != FORMAT {
            bail!(
                "{} has state format {}; this robot_node reads format {FORMAT}",
                path.display(),
                s.format
            );
        }
        if s.robot != self.robot {
            bail!(
                "{} is robot {}'s state, not robot {}'s",
                path.display(),
                s.robot,
                self.robot
            );
        }
        if s.config != self.config {
            bail!(
                "{} belongs to a run with another configuration; give this run its own state \
                 folder",
                path.display()
            );
        }
        Ok(s)
    }

    fn restored(&self, s: RobotState, cfg: &RunConfig) -> Result<Restored> {
        let cycle = s.brain.cycle;
        let brain = Brain::restore(self.robot, Arc::new(cfg.brain.clone()), s.brain)
            .map_err(|e| anyhow!("{}: {e}", self.state_file().display()))?;
        Ok(Restored {
            brain,
            cycle,
            op: s.op,
            offer: s.offer,
            restarts: s.restarts,
            offers_missed: s.offers_missed,
        })
    }

    /// The robot as its files left it (a restart): `None` when it has no state yet (a fresh
    /// start). Counts the restart.
    pub fn load(&mut self, cfg: &RunConfig) -> Result<Option<Restored>> {
        let path = self.state_file();
        if !path.exists() {
            return Ok(None);
        }
        let mut r = self.restored(self.read_state(&path)?, cfg)?;
        let journal = self.journal_file();
        if journal.exists() {
            let bytes = std::fs::read(&journal)
                .with_context(|| format!("reading {}", journal.display()))?;
            let mut rest = &bytes[..];
            for n in 1.. {
                if rest.is_empty() {
                    break;
                }
                // An entry cut short by the kill is the last one: the cycle it would record
                // was never answered, so it is not lost.
                let Some(e) = next_entry(&mut rest) else {
                    log::warn!(
                        "{}: entry {n} is cut short; replayed up to it",
                        journal.display()
                    );
                    break;
                };
                if e.cycle <= r.cycle {
                    continue;
                }
                if e.cycle != r.cycle + 1 {
                    bail!(
                        "{} jumps from cycle {} to {}: it does not continue {}",
                        journal.display(),
                        r.cycle,
                        e.cycle,
                        path.display()
                    );
                }
                replay(&mut r, &e);
            }
        }
        r.restarts += 1;
        self.restarts = r.restarts;
        // The journal continues from the state replayed so far: write it out as the new state.
        self.save(&r.brain, r.cycle, r.op, r.offer.as_ref(), r.offers_missed)?;
        Ok(Some(r))
    }

    /// The robot's state after the checkpoint cycle `cycle` (a run resumed from the arena's
    /// checkpoint); the journal and the newest state are replaced by it.
    pub fn load_checkpoint(&mut self, cfg: &RunConfig, cycle: u64) -> Result<Restored> {
        let path = Self::checkpoint_file(&self.dir, self.robot, cycle);
        let s = self.read_state(&path)?;
        if s.brain.cycle != cycle {
            bail!(
                "{} holds cycle {}, not {cycle}",
                path.display(),
                s.brain.cycle
            );
        }
        let r = self.restored(s, cfg)?;
        self.restarts = r.restarts;
        self.save(&r.brain, r.cycle, r.op, r.offer.as_ref(), r.offers_missed)?;
        Ok(r)
    }

    /// Robot state after `cycle` of `brain`, with what it said then.
    fn state(
        &self,
        brain: &Brain,
        cycle: u64,
        op: BehaviourOp,
        offer: Option<&GenomeOffer>,
        offers_missed: u64,
    ) -> RobotState {
        RobotState {
            format: FORMAT,
            robot: self.robot,
            config: self.config.clone(),
            restarts: self.restarts,
            brain: brain.snapshot(cycle),
            offer: offer.cloned(),
            op,
            offers_missed,
        }
    }

    /// Writes `s` as the newest state and empties the journal (which continues from it).
    fn fold(&mut self, s: &RobotState) -> Result<()> {
        write_json(&self.state_file(), s)?;
        let path = self.journal_file();
        let f =
            std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?;
        self.journal = Some(std::io::BufWriter::new(f));
        Ok(())
    }

    /// Records cycle `entry.cycle` of `brain` (see the module docs for when which file is
    /// written). `op` and `offer`: what the robot says in that cycle.
    pub fn record(
        &mut self,
        brain: &Brain,
        entry: &Entry,
        op: BehaviourOp,
        offer: Option<&GenomeOffer>,
        offers_missed: u64,
        cfg: &RunConfig,
    ) -> Result<()> {
        let t = entry.cycle;
        let checkpoint = cfg.checkpoint_due(t);
        let fold = checkpoint || t.is_multiple_of(FOLD_EVERY) || self.journal.is_none();
        if fold {
            let s = self.state(brain, t, op, offer, offers_missed);
            if checkpoint {
                write_json(&Self::checkpoint_file(&self.dir, self.robot, t), &s)?;
                self.forget_old_checkpoints()?;
            }
            return self.fold(&s);
        }
        let j = self.journal.as_mut().expect("opened by the first fold");
        let bytes = postcard::to_stdvec(entry)?;
        j.write_all(&(bytes.len() as u32).to_le_bytes())?;
        j.write_all(&bytes)?;
        j.flush()
            .with_context(|| format!("writing {}", self.journal_file().display()))
    }

    /// Writes the state after `cycle` now (SIGTERM: the journal folds into it).
    pub fn save(
        &mut self,
        brain: &Brain,
        cycle: u64,
        op: BehaviourOp,
        offer: Option<&GenomeOffer>,
        offers_missed: u64,
    ) -> Result<()> {
        self.fold(&self.state(brain, cycle, op, offer, offers_missed))
    }

    fn forget_old_checkpoints(&self) -> Result<()> {
        let cycles = checkpoint_cycles(&self.dir, self.robot)?;
        for c in &cycles[..cycles.len().saturating_sub(KEEP)] {
            let _ = std::fs::remove_file(Self::checkpoint_file(&self.dir, self.robot, *c));
        }
        Ok(())
    }
}

/// The cycles of robot `robot`'s checkpoint copies in `dir`, oldest first.
pub fn checkpoint_cycles(dir: &Path, robot: u32) -> Result<Vec<u64>> {
    crate::util::io::numbered_files(dir, &format!("robot_{robot}.cycle-"), ".json")
}

/// Writes a robot state as JSON, atomically.
fn write_json(path: &Path, s: &RobotState) -> Result<()> {
    crate::util::io::write_atomic(path, serde_json::to_string(s)?.as_bytes())
}

/// The next journal entry of `rest` (length, postcard), or `None` when it is cut short.
fn next_entry(rest: &mut &[u8]) -> Option<Entry> {
    let (len, body) = rest.split_first_chunk::<4>()?;
    let len = u32::from_le_bytes(*len) as usize;
    let e = postcard::from_bytes(body.get(..len)?).ok()?;
    *rest = &body[len..];
    Some(e)
}

/// One journal entry through the brain, as the robot ran it.
fn replay(r: &mut Restored, e: &Entry) {
    match &e.perception {
        Some(p) => {
            let (op, offer) = r.brain.begin(e.cycle, p);
            r.brain.finish(e.cycle, &e.offers);
            r.op = op;
            r.offer = offer;
        }
        None => {
            r.brain.stand_still(e.cycle);
            r.op = BehaviourOp::STOP;
            r.offer = None;
        }
    }
    r.offers_missed += e.offers_missed;
    r.cycle = e.cycle;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> RunConfig {
        let mut c = RunConfig {
            robots: 3,
            cycles: 5_000,
            seed: 3,
            ..RunConfig::default()
        };
        c.brain.t_repr = 50;
        c.distributed.checkpoint_interval = 1_000;
        c
    }

    fn perception(t: u64) -> Perception {
        let x = (t * 31 % 256) as u8;
        Perception {
            ir: [x, 0, x / 3, 7, 0, 90, x / 2],
            collisions: t.is_multiple_of(53) as u32,
            passings: t.is_multiple_of(301) as u32,
        }
    }

    /// Runs robot 1 from cycle `from` to `to` with its files in `dir`, as the node does.
    fn run(b: &mut Brain, dir: &mut StateDir, from: u64, to: u64, c: &RunConfig) {
        for t in from..=to {
            let p = perception(t);
            let (op, offer) = b.begin(t, &p);
            let offers: Vec<GenomeOffer> = offer
                .iter()
                .cloned()
                .map(|mut o| {
                    o.robot = 2;
                    o.fitness += 1.0;
                    o
                })
                .collect();
            b.finish(t, &offers);
            let e = Entry {
                cycle: t,
                perception: Some(p),
                offers,
                offers_missed: 0,
            };
            dir.record(b, &e, op, offer.as_ref(), 0, c).unwrap();
        }
    }

    #[test]
    fn a_robot_killed_between_epochs_comes_back_where_it_was() {
        let c = cfg();
        let tmp = tempfile::tempdir().unwrap();
        let mut d = StateDir::open(tmp.path(), 1, &c).unwrap();
        assert!(d.load(&c).unwrap().is_none(), "no state: a fresh start");
        let mut b = crate::swarm::contract::new_brains(&c, [1])
            .unwrap()
            .remove(0);
        run(&mut b, &mut d, 1, 2_437, &c);
        // Killed: the files are all that is left. A line cut short by the kill is ignored.
        drop(d);
        let journal = tmp.path().join("robot_1.journal");
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(&journal)
            .unwrap();
        f.write_all(&[40, 0, 0, 0, 1, 2, 3]).unwrap();
        let mut d = StateDir::open(tmp.path(), 1, &c).unwrap();
        let r = d.load(&c).unwrap().unwrap();
        assert_eq!(r.cycle, 2_437);
        assert_eq!(r.restarts, 1);
        assert_eq!(r.brain.snapshot(2_437), b.snapshot(2_437));
        assert_eq!(r.op, b.last_op());
        // And it goes on exactly as the robot that never died.
        let mut b2 = r.brain;
        run(&mut b, &mut d, 2_438, 3_100, &c);
        let mut d2 = StateDir::open(&tmp.path().join("other"), 1, &c).unwrap();
        run(&mut b2, &mut d2, 2_438, 3_100, &c);
        assert_eq!(b.snapshot(3_100), b2.snapshot(3_100));
        // Checkpoint copies of cycles 1000, 2000, 3000 (the newest KEEP).
        assert_eq!(
            checkpoint_cycles(tmp.path(), 1).unwrap(),
            vec![1_000, 2_000, 3_000]
        );
        let mut d3 = StateDir::open(tmp.path(), 1, &c).unwrap();
        let at = d3.load_checkpoint(&c, 2_000).unwrap();
        assert_eq!(at.cycle, 2_000);
    }

    #[test]
    fn a_state_of_another_run_or_robot_is_refused_by_name() {
        let c = cfg();
        let tmp = tempfile::tempdir().unwrap();
        let mut d = StateDir::open(tmp.path(), 1, &c).unwrap();
        let mut b = crate::swarm::contract::new_brains(&c, [1])
            .unwrap()
            .remove(0);
        run(&mut b, &mut d, 1, 60, &c);
        let mut other = c.clone();
        other.seed = 4;
        let e = StateDir::open(tmp.path(), 1, &other)
            .unwrap()
            .load(&other)
            .err()
            .unwrap();
        assert!(format!("{e:#}").contains("another configuration"), "{e:#}");
        std::fs::copy(
            tmp.path().join("robot_1.json"),
            tmp.path().join("robot_0.json"),
        )
        .unwrap();
        let e = StateDir::open(tmp.path(), 0, &c)
            .unwrap()
            .load(&c)
            .err()
            .unwrap();
        assert!(format!("{e:#}").contains("robot 1's state"), "{e:#}");
    }
}
