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
}
