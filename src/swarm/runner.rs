//! The embedded swarm runner: every robot's [`Brain`] stepped against one [`World`] in a single
//! process, with the semi-decentralized reproduction of the paper (Sec. 4).
//!
//! One cycle `t` (the brain's side is written down in
//! `robot_node::brain`, the world's in `arena_sim::world`):
//!
//! ```text
//! perception_i(t) = world report of robot i (7 IR values, collision / gate passing of step t−1)
//! for every robot i in id order:     (op_i, offer_i) = brain_i.begin(t, perception_i)
//! for every robot i in id order:     brain_i.finish(t, offers of its k = 7 nearest robots)
//!                                    (offers exist on reproduction cycles only; all were made
//!                                    before anyone selected)
//! world.step(op_0 … op_{N−1})        motions in id order, collisions one robot at a time; then
//!                                    each robot's sensors (only those its next transition reads)
//! observer.cycle(&swarm)             all side effects (records, progress) happen here
//! ```
//!
//! The loop itself does no I/O; what is recorded is up to the [`Observer`].

use crate::swarm::checkpoint::Checkpoint;
use crate::swarm::config::RunConfig;
use crate::swarm::contract::Arena;
use crate::swarm::contract::Exchange;
use crate::swarm::contract::Execution;
use crate::swarm::contract::Observer;
use crate::swarm::contract::Side;
use crate::swarm::contract::SwarmView;
use crate::swarm::contract::action_of;
use crate::swarm::contract::checksum;
use crate::swarm::contract::listen;
use crate::swarm::contract::new_brains;
use crate::swarm::contract::perception_of;
use arena_sim::Action;
use robot_node::{BehaviourOp, Brain, GenomeOffer, Selection, Status};
use std::sync::atomic::{AtomicBool, Ordering};

/// A whole swarm in one process.
pub struct Swarm {
    arena: Arena,
    brains: Vec<Brain>,
    actions: Vec<Action>,
    /// This cycle's offers, by robot (reproduction cycles only).
    offers: Vec<Option<GenomeOffer>>,
    /// Encounter selection: the offers of the previous cycle, and by robot the robots in range
    /// that made them (what it hears in this cycle).
    said: Vec<Option<GenomeOffer>>,
    heard: Vec<Vec<u32>>,
    /// Compute all seven sensors of every robot, not only those its next transition reads.
    full_sensing: bool,
    /// What the last cycle exchanged, for observers that show or record it ([`Exchange`]):
    /// each robot's operation, and the epoch's offers with the cycle they were made in.
    ops: Vec<BehaviourOp>,
    epoch_offers: Vec<Option<GenomeOffer>>,
    epoch_offers_cycle: u64,
}

impl Swarm {
    /// Robots at random places (arena stream of `cfg.seed`), each with a fresh brain.
    /// `cfg` must be valid ([`RunConfig::validate`]).
    pub fn new(cfg: &RunConfig) -> anyhow::Result<Swarm> {
        Ok(Swarm {
            arena: Arena::new(cfg)?,
            brains: new_brains(cfg, 0..cfg.robots as u32)?,
            actions: vec![Action::STOP; cfg.robots],
            offers: vec![None; cfg.robots],
            said: vec![None; cfg.robots],
            heard: vec![Vec::new(); cfg.robots],
            full_sensing: false,
            ops: vec![BehaviourOp::STOP; cfg.robots],
            epoch_offers: vec![None; cfg.robots],
            epoch_offers_cycle: 0,
        })
    }

    /// The swarm of `cfg` as a checkpoint left it: the next cycle is the checkpoint's cycle + 1.
    pub fn restore(cfg: &RunConfig, ckpt: Checkpoint) -> anyhow::Result<Swarm> {
        let Side::Embedded {
            brains,
            said,
            heard,
        } = ckpt.side
        else {
            anyhow::bail!(
                "the checkpoint of cycle {} is an arena node's, not an embedded run's",
                ckpt.cycle
            );
        };
        let n = cfg.robots;
        if brains.len() != n || said.len() != n || heard.len() != n {
            anyhow::bail!("the checkpoint holds {} robots, not {n}", brains.len());
        }
        let config = std::sync::Arc::new(cfg.brain.clone());
        let brains = brains
            .into_iter()
            .enumerate()
            .map(|(i, b)| Brain::restore(i as u32, std::sync::Arc::clone(&config), b))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Swarm {
            arena: Arena::restore(cfg, ckpt.arena)?,
            brains,
            actions: vec![Action::STOP; n],
            offers: vec![None; n],
            said,
            heard,
            full_sensing: false,
            ops: vec![BehaviourOp::STOP; n],
            epoch_offers: vec![None; n],
            epoch_offers_cycle: 0,
        })
    }

    /// Whether to compute all seven sensors of every robot each cycle. Off by default: a robot's
    /// next transition reads only the sensors named in its current state's outgoing conditions,
    /// so only those are computed; the run is the same either way (tested), only faster.
    pub fn set_full_sensing(&mut self, on: bool) {
        self.full_sensing = on;
    }

    pub fn brains(&self) -> &[Brain] {
        &self.brains
    }
    /// Runs one cycle (see the module docs).
    pub fn step(&mut self) {
        let t = self.arena.cycle + 1;
        let world = &self.arena.world;
        let mut epoch = false;
        for (i, b) in self.brains.iter_mut().enumerate() {
            let (op, offer) = b.begin(t, &perception_of(&world.reports()[i]));
            self.actions[i] = action_of(&op);
            self.ops[i] = op;
            // `offers` is all `None` between cycles; most cycles offer nothing.
            if offer.is_some() {
                self.offers[i] = offer;
                epoch = true;
            }
        }
        let k = self.arena.cfg.arena.neighbours;
        match self.arena.cfg.brain.selection {
            Selection::Epochs => {
                for (i, b) in self.brains.iter_mut().enumerate() {
                    let near = if epoch {
                        world.neighbours(i, k)
                    } else {
                        Vec::new()
                    };
                    b.finish(
                        t,
                        near.iter()
                            .filter_map(|&j| self.offers[j as usize].as_ref()),
                    );
                }
                if epoch {
                    // Kept for the observers until the next epoch, then cleared for reuse.
                    std::mem::swap(&mut self.offers, &mut self.epoch_offers);
                    self.epoch_offers_cycle = t;
                    self.offers.fill(None);
                }
            }
            Selection::Encounters => {
                for (i, b) in self.brains.iter_mut().enumerate() {
                    let said = &self.said;
                    b.finish(
                        t,
                        self.heard[i]
                            .iter()
                            .filter_map(|&j| said[j as usize].as_ref()),
                    );
                }
                let offered: Vec<bool> = self.offers.iter().map(Option::is_some).collect();
                listen(world, k, &offered, &mut self.heard);
                std::mem::swap(&mut self.said, &mut self.offers);
                self.offers.fill(None);
            }
        }
        let brains = &self.brains;
        let needed = |i: usize| brains[i].sensors_needed();
        let needed: Option<&dyn Fn(usize) -> u8> = (!self.full_sensing).then_some(&needed);
        self.arena.step(&self.actions, epoch, needed);
    }

    /// Runs the remaining cycles (all, or those after the checkpoint it was restored from):
    /// the observer's `begin`, its `cycle` after each, and its `end` with the execution's wall
    /// time and speed over the cycles run here.
    pub fn run(&mut self, observer: &mut impl Observer) {
        self.run_until(observer, &AtomicBool::new(false));
    }

    /// [`Swarm::run`], stopping after the cycle in which `stop` became true (a signal): the
    /// recorder then marks the run `interrupted_after` that cycle.
    pub fn run_until(&mut self, observer: &mut impl Observer, stop: &AtomicBool) {
        let start = std::time::Instant::now();
        let first = self.arena.cycle;
        observer.begin(self);
        while self.arena.cycle < self.arena.cfg.cycles && !stop.load(Ordering::Relaxed) {
            self.step();
            observer.cycle(self);
        }
        let wall = start.elapsed().as_secs_f64();
        let execution = Execution::new("embedded", wall, self.arena.cycle - first);
        observer.end(self, &execution);
    }

    /// See [`checksum`].
    pub fn checksum(&self) -> String {
        checksum(self)
    }
}

impl SwarmView for Swarm {
    fn arena(&self) -> &Arena {
        &self.arena
    }
    fn status(&self, i: usize) -> Status {
        self.brains[i].status()
    }
    fn fitness_sum(&self, i: usize) -> f64 {
        self.brains[i].fitness_sum()
    }
    fn genome(&self, i: usize) -> &robot_node::Genome {
        self.brains[i].genome()
    }
    fn exchange(&self) -> Option<Exchange<'_>> {
        let t = self.arena.cycle;
        let offers: &[Option<GenomeOffer>] = match self.arena.cfg.brain.selection {
            Selection::Epochs if self.epoch_offers_cycle == t && t > 0 => &self.epoch_offers,
            Selection::Epochs => &[],
            // After a cycle `said` holds the offers made in it (heard in the next).
            Selection::Encounters => &self.said,
        };
        Some(Exchange {
            ops: &self.ops,
            offers,
            heard: &self.heard,
        })
    }
    fn side(&self) -> Side {
        Side::Embedded {
            brains: self
                .brains
                .iter()
                .map(|b| b.snapshot(self.arena.cycle))
                .collect(),
            said: self.said.clone(),
            heard: self.heard.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn short(mode: robot_node::Mode) -> RunConfig {
        let mut c = RunConfig {
            robots: 30,
            cycles: 3000,
            seed: 11,
            ..RunConfig::default()
        };
        c.brain.mode = mode;
        c.brain.t_mut = 20;
        c.brain.t_trans = 200;
        c.brain.t_repr = 50;
        c.brain.translator_mutation.epsilon = 0.01;
        // The byte reading of M: every mutation event of these short runs changes some bytes.
        c.brain.behaviour_mutation.scope = robot_node::Scope::Byte;
        c.brain.translator_mutation.scope = robot_node::Scope::Byte;
        c.validate().unwrap();
        c
    }

    #[test]
    fn mutation_translator_mutation_and_reproduction_all_happen_and_genomes_spread() {
        let cfg = short(robot_node::Mode::Flexible);
        let mut s = Swarm::new(&cfg).unwrap();
        s.run(&mut ());
        let stats: Vec<_> = s.brains().iter().map(|b| *b.stats()).collect();
        assert_eq!(s.totals().epochs, 60);
        assert!(stats.iter().all(|st| st.behaviour_mutations == 150));
        assert!(stats.iter().all(|st| st.translator_mutations == 15));
        assert!(stats.iter().map(|st| st.behaviour_changes).sum::<u64>() > 100);
        assert!(stats.iter().map(|st| st.translator_changes).sum::<u64>() > 0);
        let adoptions: u64 = stats.iter().map(|st| st.adoptions).sum();
        assert!(adoptions > 30, "adoptions: {adoptions}");
        // Genomes spread: several robots carry the very same (non-empty) behaviour gene.
        let mut genes: Vec<&[u8]> = s
            .brains()
            .iter()
            .map(|b| b.behaviour_gene())
            .filter(|g| !g.is_empty())
            .collect();
        genes.sort();
        let mut most = 1;
        let mut run = 1;
        for w in genes.windows(2) {
            run = if w[0] == w[1] { run + 1 } else { 1 };
            most = most.max(run);
        }
        assert!(most >= 2, "no two robots share a behaviour gene");
        assert!(s.totals().collisions > 0);
    }

    #[test]
    fn lazy_sensing_gives_the_same_run_as_full_sensing() {
        for mode in [robot_node::Mode::Flexible, robot_node::Mode::Mold] {
            let cfg = RunConfig {
                cycles: 6000,
                ..short(mode)
            };
            let run = |full: bool| {
                let mut s = Swarm::new(&cfg).unwrap();
                s.set_full_sensing(full);
                s.run(&mut ());
                (s.checksum(), s.totals().clone())
            };
            let lazy = run(false);
            assert_eq!(lazy, run(true), "{mode}");
            assert!(lazy.1.passings + lazy.1.collisions > 0);
        }
    }

    #[test]
    fn same_seed_same_run_whatever_the_mode() {
        for mode in [
            robot_node::Mode::Flexible,
            robot_node::Mode::Fixed,
            robot_node::Mode::Mold,
        ] {
            let cfg = short(mode);
            let run = |cfg: &RunConfig| {
                let mut s = Swarm::new(cfg).unwrap();
                s.run(&mut ());
                (s.checksum(), s.totals().clone())
            };
            let a = run(&cfg);
            assert_eq!(a, run(&cfg), "{mode}");
            let other = RunConfig {
                seed: 12,
                ..cfg.clone()
            };
            assert_ne!(a.0, run(&other).0, "{mode}");
        }
    }

    /// Issue 16: the clock-free variants are deterministic, lazy sensing included, and each
    /// changes the run.
    #[test]
    fn encounters_memory_and_recombination_are_deterministic_and_matter() {
        let base = short(robot_node::Mode::Flexible);
        let run = |cfg: &RunConfig, full: bool| {
            let mut s = Swarm::new(cfg).unwrap();
            s.set_full_sensing(full);
            s.run(&mut ());
            let stats: Vec<_> = s.brains().iter().map(|b| *b.stats()).collect();
            (s.checksum(), s.totals().clone(), stats)
        };
        let paper = run(&base, false).0;
        let mut all = base.clone();
        all.brain.selection = robot_node::Selection::Encounters;
        all.brain.memory = true;
        all.brain.recombination = 0.5;
        let a = run(&all, false);
        assert_eq!(a, run(&all, false));
        assert_eq!(a, run(&all, true), "lazy sensing");
        let sum = |f: &dyn Fn(&robot_node::BrainStats) -> u64| a.2.iter().map(f).sum::<u64>();
        assert!(sum(&|s| s.adoptions) > 30);
        assert!(sum(&|s| s.recombinations) > 30);
        assert!(sum(&|s| s.memory_restores) > 0);
        // Own timers: reproductions fall on many cycles, not on every 50th only.
        assert!(a.1.epochs > 1000, "{}", a.1.epochs);
        for variant in [
            |c: &mut RunConfig| c.brain.selection = robot_node::Selection::Encounters,
            |c: &mut RunConfig| c.brain.memory = true,
            |c: &mut RunConfig| c.brain.recombination = 0.5,
        ] {
            let mut c = base.clone();
            variant(&mut c);
            assert_ne!(run(&c, false).0, paper);
        }
    }
}
