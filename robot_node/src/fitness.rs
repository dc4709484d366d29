//! Onboard fitness estimation for gate passing (paper Sec. 4, "Fitness Calculation").
//!
//! Every robot starts with fitness 0. Every `t_fit` cycles a *snapshot* is added:
//!
//! ```text
//! snapshot := -3 · #(collisions since last snapshot)
//! if the gate has been passed since the last snapshot: snapshot += 10
//! if the current operation is not a Move(X):           snapshot -= 1
//! ```
//!
//! and every `t_evap` cycles the fitness is halved (evaporation). Mutation leaves it unchanged;
//! a child takes its parent's fitness. The weights are [`FitnessParams`].

use crate::config::FitnessParams;
use serde::{Deserialize, Serialize};

/// The fitness of one robot and the events counted since its last snapshot.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Fitness {
    /// The current fitness value.
    pub value: f64,
    /// Collisions since the last snapshot.
    pub collisions: u32,
    /// Gate passings since the last snapshot.
    pub passings: u32,
}

impl Fitness {
    /// Adds the events of one cycle.
    pub fn observe(&mut self, collisions: u32, passings: u32) {
        self.collisions = self.collisions.saturating_add(collisions);
        self.passings = self.passings.saturating_add(passings);
    }

    /// Adds a snapshot and starts counting anew; returns the snapshot.
    pub fn snapshot(&mut self, moving: bool, p: &FitnessParams) -> f64 {
        let mut s = p.collision * self.collisions as f64;
        if self.passings > 0 {
            s += p.gate;
        }
        if !moving {
            s += p.not_moving;
        }
        self.value += s;
        self.collisions = 0;
        self.passings = 0;
        s
    }

    /// Halves the fitness.
    pub fn evaporate(&mut self) {
        self.value /= 2.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn snapshot_follows_the_paper() {
        let p = FitnessParams::default();
        let mut f = Fitness::default();
        f.observe(2, 0);
        f.observe(0, 3);
        // -3·2 + 10 (once, however many passings) + 0 (moving)
        assert_eq!(f.snapshot(true, &p), 4.0);
        assert_eq!((f.collisions, f.passings), (0, 0));
        assert_eq!(f.snapshot(false, &p), -1.0);
        assert_eq!(f.value, 3.0);
        f.evaporate();
        assert_eq!(f.value, 1.5);
    }

    /// Robots' fitness driven by the brain's cycle rule (`Brain::begin`: events, snapshot at
    /// `t % t_fit`, halving at `t % t_evap`; then `Brain::finish`'s epoch selection, where a
    /// robot may take another's value of the same cycle) with the events `events(robot, t)`
    /// gives (collided, passed, moving) and the adoptions `adopt(robot, t)` names (whose value);
    /// the lowest and the highest value any robot had at the end of a cycle.
    fn drive(
        c: &crate::config::BrainConfig,
        robots: usize,
        cycles: u64,
        mut events: impl FnMut(usize, u64) -> (bool, bool, bool),
        mut adopt: impl FnMut(usize, u64) -> Option<usize>,
    ) -> (f64, f64) {
        let mut f = vec![Fitness::default(); robots];
        let (mut lo, mut hi) = (0.0f64, 0.0f64);
        for t in 1..=cycles {
            for (i, f) in f.iter_mut().enumerate() {
                let (collided, passed, moving) = events(i, t);
                f.observe(collided as u32, passed as u32);
                if t.is_multiple_of(c.t_fit) {
                    f.snapshot(moving, &c.fitness);
                }
                if t.is_multiple_of(c.t_evap) {
                    f.evaporate();
                }
            }
            let offered: Vec<f64> = f.iter().map(|f| f.value).collect();
            for (i, f) in f.iter_mut().enumerate() {
                if let Some(j) = adopt(i, t) {
                    f.value = offered[j];
                }
                (lo, hi) = (lo.min(f.value), hi.max(f.value));
            }
        }
        (lo, hi)
    }

    #[test]
    fn the_fitness_bounds_hold_and_are_reached() {
        let c = crate::config::BrainConfig::default();
        let (lo, hi) = c.fitness_bounds();
        assert_eq!((lo, hi), (-1812.0, 120.0));
        // The best and the worst a robot can do, every cycle: within one snapshot of the
        // bounds (here a snapshot that falls on a halving is halved at once: 110 and −1,661).
        let (_, best) = drive(&c, 1, 20_000, |_, _| (false, true, true), |_, _| None);
        assert!(best <= hi && best >= hi - 10.0, "{best}");
        let (worst, _) = drive(&c, 1, 20_000, |_, _| (true, false, false), |_, _| None);
        assert!(worst >= lo && worst <= lo + 151.0, "{worst}");
        // Any mix of events and adoptions (of a value of the same cycle, as in an epoch) stays
        // inside, for periods that divide each other or not.
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut r2 = rand_chacha::ChaCha8Rng::seed_from_u64(8);
        for (t_fit, t_evap) in [(50, 300), (7, 300), (300, 50), (1, 1), (13, 14)] {
            let c = crate::config::BrainConfig {
                t_fit,
                t_evap,
                ..crate::config::BrainConfig::default()
            };
            let (lo, hi) = c.fitness_bounds();
            let (a, b) = drive(
                &c,
                8,
                20_000,
                |i, _| {
                    let p = if i < 4 { 0.02 } else { 0.9 };
                    (
                        rng.random_bool(p),
                        rng.random_bool(1.0 - p),
                        rng.random_bool(1.0 - p),
                    )
                },
                |_, t| (t % 10 == 0).then(|| r2.random_range(0..8)),
            );
            assert!(
                a >= lo && b <= hi,
                "t_fit {t_fit}, t_evap {t_evap}: {a}..{b} not in {lo}..{hi}"
            );
        }
    }
}
