//! `evoswarm solo`: one robot with a given behaviour automaton alone in the field, and its
//! trajectory drawn with the start marked, as the paper shows evolved behaviours (Sec. 5,
//! Fig. 7–9: "executed on a single robot in an empty field; the X marks the starting point").
//!
//! The robot runs the automaton as it is (no mutation, no selection), one transition per cycle
//! (docs/MODEL.md, Sec. 2); the world is the paper's field with its wall and gate, and the start
//! pose is drawn from the arena's generator for `seed`, as a run places its robots (Sec. 5).

use crate::cmd::automata::load;
use crate::swarm::contract::action_of;
use crate::util::draw::Track;
use crate::util::draw::trajectory_picture;
use anyhow::{Context, Result};
use arena_sim::{ArenaConfig, Pose, World};
use robot_node::{Behaviour, Marb};
use std::path::{Path, PathBuf};

/// What one robot did alone.
#[derive(Clone, Debug, PartialEq)]
pub struct Solo {
    /// The pose at the start and after every cycle.
    pub poses: Vec<Pose>,
    pub gate_passings: u64,
    pub collisions: u64,
}

/// Runs `b` on one robot for `cycles` cycles in the field of `cfg`, from a start drawn for
/// `seed`.
pub fn solo(b: &Marb, cfg: &ArenaConfig, cycles: u64, seed: u64) -> Result<Solo> {
    let mut w = World::random(cfg, 1, seed).context("placing the robot")?;
    let mut out = Solo {
        poses: vec![w.pose(0)],
        gate_passings: 0,
        collisions: 0,
    };
    let mut q = None;
    for _ in 0..cycles {
        let ir = w.reports()[0].ir;
        let (next, op) = b.act(q, &ir);
        q = next;
        let r = w.step(&[action_of(&op)])[0];
        out.collisions += r.collided as u64;
        out.gate_passings += r.passed as u64;
        out.poses.push(w.pose(0));
    }
    Ok(out)
}

/// `evoswarm solo AUTOMATON [--cycles N] [--seed S] [--out F]`.
pub fn solo_cmd(file: &Path, cycles: u64, seed: u64, out: Option<&Path>) -> Result<()> {
    let b = load::<Behaviour>(file)?;
    let cfg = ArenaConfig::default();
    let s = solo(&b, &cfg, cycles, seed)?;
    let start = s.poses[0];
    println!(
        "{}: {cycles} cycles alone from x = {:.1} mm, y = {:.1} mm, heading {:.1}° (seed {seed}): \
         {} gate passings ({:.2} per 100 cycles), {} collisions ({:.2} per 1,000 cycles)",
        file.display(),
        start.x,
        start.y,
        start.heading,
        s.gate_passings,
        s.gate_passings as f64 * 100.0 / cycles.max(1) as f64,
        s.collisions,
        s.collisions as f64 * 1000.0 / cycles.max(1) as f64,
    );
    let track = Track {
        robot: 0,
        poses: s.poses,
    };
    let pic = trajectory_picture(&cfg.field, cfg.robot_size, &[track]);
    let stem: PathBuf = match out {
        Some(p) => p.with_extension(""),
        None => {
            let name = file
                .file_stem()
                .map_or("solo".into(), |s| s.to_string_lossy());
            file.with_file_name(format!("{name}-solo"))
        }
    };
    for p in pic.save(&stem, 0.75)? {
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}

/// `evoswarm solo`.
#[derive(clap::Args)]
pub struct SoloArgs {
    /// Behaviour automaton (MARB text form), e.g. a run's best.marb.
    pub automaton: PathBuf,
    #[arg(long, default_value_t = 5000)]
    pub cycles: u64,
    /// Seed of the start pose (drawn as a run places its robots).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Picture path; .svg and .png are written beside each other (default:
    /// AUTOMATON-solo.svg/.png next to the automaton).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

impl SoloArgs {
    pub fn run(self) -> Result<()> {
        solo_cmd(&self.automaton, self.cycles, self.seed, self.out.as_deref())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Marb {
        robot_node::text::parse::<Behaviour>(text).unwrap()
    }

    #[test]
    fn the_wall_follower_passes_the_gate_alone_and_the_empty_automaton_stands() {
        let cfg = ArenaConfig::default();
        let wall = parse(include_str!(
            "../../docs/results/baselines/wall-follower.marb"
        ));
        let s = solo(&wall, &cfg, 6000, 1).unwrap();
        assert_eq!(s.poses.len(), 6001);
        assert!(s.gate_passings >= 2, "{} passings", s.gate_passings);
        assert!(s.collisions <= 3, "{} collisions", s.collisions);
        // Same seed, same run; another seed, another start.
        assert_eq!(solo(&wall, &cfg, 6000, 1).unwrap(), s);
        assert_ne!(solo(&wall, &cfg, 10, 2).unwrap().poses[0], s.poses[0]);
        let still = solo(&Marb::new(), &cfg, 100, 1).unwrap();
        assert!(still.poses.iter().all(|p| *p == still.poses[0]));
        // Always-Move drives into a wall and crashes.
        let blind = solo(&parse("state 1 Move(4)\n"), &cfg, 3000, 1).unwrap();
        assert!(blind.collisions > 0);
    }
}
