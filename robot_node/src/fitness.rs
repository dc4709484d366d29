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
//!
//! Every change of the value is also entered in the robot's books under its cause (issue 41):
//! the three terms of the snapshot, evaporation, what reproduction gave (`inherited`: the
//! adopted parent's value less the robot's own, the memory genome's coming back) and the resets
//! of fitness measured afresh after a mutation. Two books are kept, both [`Books`]:
//! - [`Fitness::books`], the *flows*: every change summed since the start (evaporation a term
//!   of its own). Their differences between two cycles sum to the change of the value;
//! - [`Fitness::live`], the *stock*: the value now by origin, every term halved at each
//!   evaporation (so `evaporation` stays 0). They sum to the value itself, and summed over
//!   cycles they split the run's mean fitness by cause.
//!
//! Both balance exactly up to float rounding; they tell a fitness that behaviour earned from
//! one that selection's bookkeeping made (docs/MODEL.md, "Sec. 4 — The fitness books").

use crate::config::FitnessParams;
use serde::{Deserialize, Serialize};

/// A robot's fitness by cause, one term per rule: as flows, the sum since the start of every
/// change under that rule ([`Fitness::books`], whose sum is the value); as a stock, the part
/// of the value now that the rule made ([`Fitness::live`], every term halving at evaporation).
/// Exact up to float rounding (snapshot terms are integers, halving is exact in binary; only
/// `inherited`'s differences round).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Books {
    /// Snapshots' gate bonus (`+10` per snapshot with a passing since the last).
    pub gate: f64,
    /// Snapshots' collision penalties (`−3` per collision).
    pub collisions: f64,
    /// Snapshots' non-moving punishment (`−1` when the operation is not a Move).
    pub not_moving: f64,
    /// Evaporation (`−value / 2` at every halving; always 0 in the stock, where every term
    /// halves instead).
    pub evaporation: f64,
    /// Reproduction: the adopted parent's value (or 0 when measured afresh) less the robot's
    /// own, and the memory genome's value coming back less the value it replaced.
    pub inherited: f64,
    /// Fitness measured afresh after a mutation changed the automaton (`fresh_fitness =
    /// change`): minus the value at the reset. 0 under the paper's rule.
    pub reset: f64,
}

impl Books {
    /// The sum of the terms: the fitness value they account for.
    pub fn total(&self) -> f64 {
        self.gate
            + self.collisions
            + self.not_moving
            + self.evaporation
            + self.inherited
            + self.reset
    }

    /// The terms as `(name, value)`, in the order of the fields (the names of the time series'
    /// columns without their prefix).
    pub fn terms(&self) -> [(&'static str, f64); 6] {
        [
            ("gate", self.gate),
            ("collisions", self.collisions),
            ("not_moving", self.not_moving),
            ("evaporation", self.evaporation),
            ("inherited", self.inherited),
            ("reset", self.reset),
        ]
    }

    /// The terms in the order of the fields (`RobotStatus.books` on the wire).
    pub fn to_array(&self) -> [f64; 6] {
        self.terms().map(|(_, v)| v)
    }

    /// The books from [`Books::to_array`]'s order.
    pub fn from_array(a: [f64; 6]) -> Books {
        let [gate, collisions, not_moving, evaporation, inherited, reset] = a;
        Books {
            gate,
            collisions,
            not_moving,
            evaporation,
            inherited,
            reset,
        }
    }

    /// Every term times `k`.
    pub fn scaled(&self, k: f64) -> Books {
        Books::default().add_scaled(self, k)
    }

    /// Term by term `self + k · other` (sums and differences of books).
    pub fn add_scaled(&self, other: &Books, k: f64) -> Books {
        Books {
            gate: self.gate + k * other.gate,
            collisions: self.collisions + k * other.collisions,
            not_moving: self.not_moving + k * other.not_moving,
            evaporation: self.evaporation + k * other.evaporation,
            inherited: self.inherited + k * other.inherited,
            reset: self.reset + k * other.reset,
        }
    }
}

/// Why a value replaces the fitness outside the snapshot and evaporation rules.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Replaced {
    /// Reproduction: an adoption, or the memory genome back.
    Inherited,
    /// Fitness measured afresh after a mutation.
    Reset,
}

/// The fitness of one robot and the events counted since its last snapshot.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Fitness {
    /// The current fitness value.
    pub value: f64,
    /// Collisions since the last snapshot.
    pub collisions: u32,
    /// Gate passings since the last snapshot.
    pub passings: u32,
    /// Every change of `value` by its cause, summed since the start (the flows; state files
    /// written before issue 41 start them at 0).
    #[serde(default)]
    pub books: Books,
    /// `value` by origin (the stock): each term halves at every evaporation.
    #[serde(default)]
    pub live: Books,
}

impl Fitness {
    /// Adds the events of one cycle.
    pub fn observe(&mut self, collisions: u32, passings: u32) {
        self.collisions = self.collisions.saturating_add(collisions);
        self.passings = self.passings.saturating_add(passings);
    }

    /// Adds a snapshot and starts counting anew; returns the snapshot.
    pub fn snapshot(&mut self, moving: bool, p: &FitnessParams) -> f64 {
        let collisions = p.collision * self.collisions as f64;
        let gate = if self.passings > 0 { p.gate } else { 0.0 };
        let not_moving = if moving { 0.0 } else { p.not_moving };
        let s = collisions + gate + not_moving;
        for b in [&mut self.books, &mut self.live] {
            b.collisions += collisions;
            b.gate += gate;
            b.not_moving += not_moving;
        }
        self.value += s;
        self.collisions = 0;
        self.passings = 0;
        s
    }

    /// Halves the fitness.
    pub fn evaporate(&mut self) {
        let half = self.value / 2.0;
        self.books.evaporation -= self.value - half;
        self.live = self.live.scaled(0.5);
        self.value = half;
    }

    /// Replaces the value (an adoption, the memory genome back, a fresh start), entering the
    /// difference under `why`.
    pub fn replace(&mut self, value: f64, why: Replaced) {
        let delta = value - self.value;
        for b in [&mut self.books, &mut self.live] {
            match why {
                Replaced::Inherited => b.inherited += delta,
                Replaced::Reset => b.reset += delta,
            }
        }
        self.value = value;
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
        f.replace(7.25, Replaced::Inherited);
        f.replace(0.0, Replaced::Reset);
        let b = f.books;
        assert_eq!(
            (
                b.gate,
                b.collisions,
                b.not_moving,
                b.evaporation,
                b.inherited,
                b.reset
            ),
            (10.0, -6.0, -1.0, -1.5, 5.75, -7.25)
        );
        assert_eq!(b.total(), f.value);
        // The stock: the snapshots' 10 − 6 − 1 halved once, then the same replacements.
        let l = f.live;
        assert_eq!(
            (
                l.gate,
                l.collisions,
                l.not_moving,
                l.evaporation,
                l.inherited,
                l.reset
            ),
            (5.0, -3.0, -0.5, 0.0, 5.75, -7.25)
        );
        assert_eq!(l.total(), f.value);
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
