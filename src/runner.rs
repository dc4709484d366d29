//! The embedded swarm runner: every robot's [`Brain`] stepped against one [`World`] in a single
//! process, with the semi-decentralized reproduction of the paper (Sec. 4).
//!
//! One cycle `t` (DESIGN.md "One cycle"; the brain's side is written down in
//! `robot_node::brain`, the world's in `arena_sim::world`):
//!
//! ```text
//! perception_i(t) = world report of robot i (7 IR values, collision / gate passing of step t−1)
//! for every robot i in id order:     op_i = brain_i.act(t, perception_i)
//! if t is a reproduction cycle:      offers = every brain's offer (before anyone selects)
//!                                    brain_i.select(offers of its k = 7 nearest robots)
//! for every robot i:                 brain_i.develop(t)           (mutations)
//! world.step(op_0 … op_{N−1})        motions in id order, collisions one robot at a time; then
//!                                    each robot's sensors (only those its next transition reads)
//! observer.cycle(&swarm)             all side effects (records, progress) happen here
//! ```
//!
//! The loop itself does no I/O; what is recorded is up to the [`Observer`].

use crate::config::RunConfig;
use arena_sim::{Action, Command, World};
use robot_node::{BehaviourCmd, BehaviourOp, Brain, GenomeOffer, Perception};
use std::sync::Arc;

/// Side effects of a run hang off this trait; `()` observes nothing.
pub trait Observer {
    /// Called after every cycle, with the swarm in its state at the end of that cycle.
    fn cycle(&mut self, _swarm: &Swarm) {}
}

impl Observer for () {}

impl<T: Observer + ?Sized> Observer for &mut T {
    fn cycle(&mut self, s: &Swarm) {
        (**self).cycle(s);
    }
}

impl<A: Observer, B: Observer> Observer for (A, B) {
    fn cycle(&mut self, s: &Swarm) {
        self.0.cycle(s);
        self.1.cycle(s);
    }
}

/// Running totals over the run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Totals {
    /// Gate passings over the whole swarm, since the start.
    pub passings: u64,
    /// Collisions over the whole swarm, since the start.
    pub collisions: u64,
    /// Σ over cycles of the mean fitness of the swarm (for the run's mean fitness).
    pub fitness_sum: f64,
    /// Reproduction epochs so far.
    pub epochs: u64,
}

/// The arena's action for a behavioural operation.
pub fn action_of(op: &BehaviourOp) -> Action {
    let command = match op.cmd {
        BehaviourCmd::Move => Command::Move,
        BehaviourCmd::TurnLeft => Command::TurnLeft,
        BehaviourCmd::TurnRight => Command::TurnRight,
        BehaviourCmd::Stop => Command::Stop,
        BehaviourCmd::Idle => Command::Idle,
    };
    Action::new(command, op.x)
}

/// A robot's perception from the arena's report.
pub fn perception_of(r: &arena_sim::Report) -> Perception {
    Perception {
        ir: r.ir,
        collisions: r.collided as u32,
        passings: r.passed as u32,
    }
}

/// A whole swarm in one process.
pub struct Swarm {
    cfg: RunConfig,
    world: World,
    brains: Vec<Brain>,
    actions: Vec<Action>,
    offers: Vec<GenomeOffer>,
    /// The cycle last completed (0 before the first).
    cycle: u64,
    totals: Totals,
    /// Compute all seven sensors of every robot, not only those its next transition reads.
    full_sensing: bool,
}

impl Swarm {
    /// Robots at random places (arena stream of `cfg.seed`), each with a fresh brain.
    /// `cfg` must be valid ([`RunConfig::validate`]).
    pub fn new(cfg: &RunConfig) -> anyhow::Result<Swarm> {
        let world = World::random(&cfg.arena, cfg.robots, cfg.seed)?;
        let brain_cfg = Arc::new(cfg.brain.clone());
        let brains = (0..cfg.robots)
            .map(|i| Brain::new(i as u32, cfg.seed, Arc::clone(&brain_cfg)))
            .collect();
        Ok(Swarm {
            cfg: cfg.clone(),
            world,
            brains,
            actions: vec![Action::STOP; cfg.robots],
            offers: Vec::with_capacity(cfg.robots),
            cycle: 0,
            totals: Totals::default(),
            full_sensing: false,
        })
    }

    /// Whether to compute all seven sensors of every robot each cycle. Off by default: a robot's
    /// next transition reads only the sensors named in its current state's outgoing conditions,
    /// so only those are computed; the run is the same either way (tested), only faster.
    pub fn set_full_sensing(&mut self, on: bool) {
        self.full_sensing = on;
    }

    pub fn config(&self) -> &RunConfig {
        &self.cfg
    }
    pub fn world(&self) -> &World {
        &self.world
    }
    pub fn brains(&self) -> &[Brain] {
        &self.brains
    }
    /// The cycle last completed.
    pub fn cycle(&self) -> u64 {
        self.cycle
    }
    pub fn totals(&self) -> &Totals {
        &self.totals
    }
    /// Runs one cycle (see the module docs).
    pub fn step(&mut self) {
        let t = self.cycle + 1;
        for (i, b) in self.brains.iter_mut().enumerate() {
            let p = perception_of(&self.world.reports()[i]);
            self.actions[i] = action_of(&b.act(t, &p));
        }
        if self
            .brains
            .first()
            .is_some_and(|b| b.is_reproduction_cycle(t))
        {
            self.reproduce(t);
        }
        for b in &mut self.brains {
            b.develop(t);
        }
        let brains = &self.brains;
        let reports = if self.full_sensing {
            self.world.step(&self.actions)
        } else {
            self.world
                .step_masked(&self.actions, |i| brains[i].sensors_needed())
        };
        let (mut passings, mut collisions) = (0u32, 0u32);
        for r in reports {
            passings += r.passed as u32;
            collisions += r.collided as u32;
        }
        let tot = &mut self.totals;
        tot.passings += passings as u64;
        tot.collisions += collisions as u64;
        tot.fitness_sum +=
            self.brains.iter().map(|b| b.fitness()).sum::<f64>() / self.brains.len() as f64;
        self.cycle = t;
    }

    fn reproduce(&mut self, t: u64) {
        self.offers.clear();
        self.offers.extend(self.brains.iter().map(|b| b.offer(t)));
        let k = self.cfg.arena.neighbours;
        for (i, b) in self.brains.iter_mut().enumerate() {
            let near = self.world.neighbours(i, k);
            b.select(near.iter().map(|&j| &self.offers[j as usize]));
        }
        self.offers.clear();
        self.totals.epochs += 1;
    }

    /// Runs the remaining cycles, calling the observer after each.
    pub fn run(&mut self, observer: &mut impl Observer) {
        while self.cycle < self.cfg.cycles {
            self.step();
            observer.cycle(self);
        }
    }

    /// The fittest robot (ties: lower id).
    pub fn best(&self) -> &Brain {
        let mut best = &self.brains[0];
        for b in &self.brains[1..] {
            if b.fitness() > best.fitness() {
                best = b;
            }
        }
        best
    }

    /// A checksum of the whole state (poses, counters, fitness, genes, automata): equal states
    /// give equal checksums on every platform (FNV-1a over a fixed byte encoding).
    pub fn checksum(&self) -> String {
        let mut h = Fnv::default();
        h.u64(self.cycle);
        for (body, b) in self.world.bodies().iter().zip(&self.brains) {
            for v in [body.pose.x, body.pose.y, body.pose.heading, b.fitness()] {
                h.u64(v.to_bits());
            }
            h.u64(body.collisions);
            h.u64(body.passings);
            h.bytes(b.behaviour_gene());
            h.bytes(b.translator_gene());
            h.bytes(robot_node::text::print(b.translator()).as_bytes());
            h.bytes(robot_node::text::print(b.behaviour()).as_bytes());
            h.u64(b.state().map_or(0, |s| s as u64 + 1));
        }
        format!("{:016x}", h.0)
    }
}

/// FNV-1a, 64 bit: a tiny hash that is the same everywhere (unlike `DefaultHasher`).
struct Fnv(u64);

impl Default for Fnv {
    fn default() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    fn bytes(&mut self, b: &[u8]) {
        self.u64(b.len() as u64);
        for &x in b {
            self.0 = (self.0 ^ x as u64).wrapping_mul(0x0100_0000_01b3);
        }
    }
    fn u64(&mut self, v: u64) {
        for x in v.to_le_bytes() {
            self.0 = (self.0 ^ x as u64).wrapping_mul(0x0100_0000_01b3);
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
}
