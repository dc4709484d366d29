//! Why learnt behaviour is lost (issue 41): a probe that watches an embedded run cycle by cycle
//! ([`Probe`], an [`Observer`]) and counts, in bins of [`BIN_CYCLES`], what each hypothesis of
//! the loss needs; and the analysis of a run that lost sensor-guided gate passing
//! ([`analyse`]), from the probe and the run's retention ([`crate::swarm::behaviour`]).
//!
//! The hypotheses and what is counted for each (docs/MODEL.md, "Why learnt behaviour is lost"):
//! - *mutation*: behaviour mutations that changed the gene of a robot that passed the gate since
//!   the last reproduction ([`Bin::passer_mutations`]); and the genealogy: every genome gets an
//!   id when a mutation changes a gene, and an adoption copies the parent's id, so the genomes
//!   after a loss can be traced back to those of the last stretch that held: descendants of the
//!   robots that passed then (the behaviour decayed in its own line: mutation) or of those that
//!   did not (another line took over: selection);
//! - *selection noise*: adoptions at which a robot that passed the gate since the last
//!   reproduction took the genome of one that did not ([`Bin::passer_displaced`]);
//! - *crowding*: collisions of robots near the gate ([`Bin::gate_collisions`], centre within
//!   [`GATE_RADIUS`] of the gate's centre);
//! - *evaporation*: in the fitness books of the time series, not here;
//! - *the non-moving loopholes*: robot-cycles in which the operation was a Move and the robot
//!   neither drove nor turned nor crashed ([`Bin::move_standing`], `Move(0)`), and snapshots
//!   taken on a Move by robots that moved in fewer than half of the cycles since the snapshot
//!   before ([`Bin::dodged_snapshots`]).
//!
//! The probe reads what every observer reads ([`SwarmView`]); the operation of a cycle is the
//! one of the state the robot is in at its end (at a cycle whose selection or mutation replaced
//! the automaton, that state is the new automaton's start: a cycle in 100 is read so).

use crate::swarm::contract::{Observer, SwarmView};
use robot_node::BehaviourCmd;
use serde::{Deserialize, Serialize};

/// Cycles per bin of the probe.
pub const BIN_CYCLES: u64 = 1000;

/// A collision counts as at the gate when the robot's centre is within this distance of the
/// gate's centre, mm (the gate is 190 mm wide: its opening and a robot's length around it).
pub const GATE_RADIUS: f64 = 150.0;

/// What the probe counted in one bin of [`BIN_CYCLES`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Bin {
    /// The bin's last cycle.
    pub cycle: u64,
    pub passings: u64,
    pub collisions: u64,
    /// Collisions with the robot's centre within [`GATE_RADIUS`] of the gate's centre.
    pub gate_collisions: u64,
    /// Adoptions of another robot's genome.
    pub adoptions: u64,
    /// Adoptions by a robot that passed the gate since the last reproduction.
    pub passer_adoptions: u64,
    /// … of the genome of a robot that did not.
    pub passer_displaced: u64,
    /// Robot-reproductions of robots that had passed the gate since the last one.
    pub passer_epochs: u64,
    /// Behaviour mutations that changed the gene of such a robot.
    pub passer_mutations: u64,
    /// Behaviour mutations that changed a gene (every robot).
    pub mutations: u64,
    /// Robot-cycles on a Move that neither drove, turned nor crashed.
    pub move_standing: u64,
    /// Robot-cycles on an operation that is not a Move (the snapshot punishes these).
    pub not_move: u64,
    /// Snapshots on a Move by robots that moved in fewer than half of the cycles since the
    /// snapshot before.
    pub dodged_snapshots: u64,
    pub snapshots: u64,
}

/// The genealogy at the end of a bin: each robot's genome id and whether it passed the gate in
/// the bin.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Alive {
    pub cycle: u64,
    pub ids: Vec<u32>,
    pub passed: Vec<bool>,
}

/// What a probe saw of a run (`loss.json`'s `bins`, `alive` and `parents`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// The first cycle observed (1, or the cycle after the checkpoint a resumed run started
    /// from: then the record covers only the cycles after it).
    pub from_cycle: u64,
    pub bins: Vec<Bin>,
    pub alive: Vec<Alive>,
    /// `parents[id]`: the genome `id` was mutated from (`u32::MAX`: a start genome).
    pub parents: Vec<u32>,
}

/// The observer that fills a [`Record`] (see the module docs).
pub struct Probe {
    record: Record,
    bin: Bin,
    t_fit: u64,
    t_repr: u64,
    ids: Vec<u32>,
    /// Per robot: passings, collisions, travelled, heading and gene changes at the last cycle.
    last: Vec<(u64, u64, f64, f64, u64, u64)>,
    /// Per robot: passings at the last reproduction, and at the start of the bin.
    at_epoch: Vec<u64>,
    at_bin: Vec<u64>,
    /// Per robot: cycles with motion since the last snapshot.
    moved: Vec<u64>,
}

impl Probe {
    pub fn new() -> Probe {
        Probe {
            record: Record::default(),
            bin: Bin::default(),
            t_fit: 1,
            t_repr: 1,
            ids: Vec::new(),
            last: Vec::new(),
            at_epoch: Vec::new(),
            at_bin: Vec::new(),
            moved: Vec::new(),
        }
    }

    pub fn into_record(self) -> Record {
        self.record
    }

    fn new_id(&mut self, parent: u32) -> u32 {
        self.record.parents.push(parent);
        (self.record.parents.len() - 1) as u32
    }
}

/// What one cycle is, for [`Probe::robot`].
struct Now {
    t: u64,
    /// The gate's centre, mm.
    gate: (f64, f64),
    epoch: bool,
    snapshot: bool,
}

impl Probe {
    /// Robot `i`'s part of cycle `now`; `before`: the genome ids at the start of the cycle.
    fn robot(&mut self, s: &dyn SwarmView, i: usize, now: &Now, before: &[u32]) {
        let (t, gate, epoch, snapshot) = (now.t, now.gate, now.epoch, now.snapshot);
        let body = &s.world().bodies()[i];
        let st = s.status(i);
        let (passings, collisions, travelled, heading, changes, tchanges) = self.last[i];
        let collided = body.collisions > collisions;
        self.bin.passings += body.passings - passings;
        self.bin.collisions += body.collisions - collisions;
        if collided {
            let (dx, dy) = (body.pose.x - gate.0, body.pose.y - gate.1);
            if dx.hypot(dy) <= GATE_RADIUS {
                self.bin.gate_collisions += body.collisions - collisions;
            }
        }
        let g = s.genome(i);
        let cmd = st
            .state
            .and_then(|q| g.behaviour.op(q))
            .map_or(BehaviourCmd::Stop, |op| op.cmd);
        let moved = body.travelled > travelled || body.pose.heading != heading;
        if cmd == BehaviourCmd::Move {
            if !moved && !collided {
                self.bin.move_standing += 1;
            }
        } else {
            self.bin.not_move += 1;
        }
        self.moved[i] += moved as u64;
        if snapshot {
            self.bin.snapshots += 1;
            if cmd == BehaviourCmd::Move && 2 * self.moved[i] < self.t_fit {
                self.bin.dodged_snapshots += 1;
            }
            self.moved[i] = 0;
        }
        let passer = body.passings > self.at_epoch[i];
        if let Some(a) = st.stats.last_adoption
            && a.cycle == t
        {
            let from = a.from as usize;
            self.bin.adoptions += 1;
            if passer {
                self.bin.passer_adoptions += 1;
                let parent = &s.world().bodies()[from];
                if parent.passings <= self.at_epoch[from] {
                    self.bin.passer_displaced += 1;
                }
            }
            self.ids[i] = before[from];
        }
        let changed = st.stats.behaviour_changes > changes;
        if changed {
            self.bin.mutations += 1;
            if passer {
                self.bin.passer_mutations += 1;
            }
        }
        if changed || st.stats.translator_changes > tchanges {
            self.ids[i] = self.new_id(self.ids[i]);
        }
        if epoch {
            self.bin.passer_epochs += passer as u64;
        }
        self.last[i] = (
            body.passings,
            body.collisions,
            body.travelled,
            body.pose.heading,
            st.stats.behaviour_changes,
            st.stats.translator_changes,
        );
    }
}

impl Default for Probe {
    fn default() -> Self {
        Probe::new()
    }
}

impl Observer for Probe {
    fn begin(&mut self, s: &dyn SwarmView) {
        let n = s.config().robots;
        self.t_fit = s.config().brain.t_fit;
        self.t_repr = s.config().brain.t_repr;
        self.record.from_cycle = s.cycle() + 1;
        self.ids = (0..n).map(|_| u32::MAX).collect();
        for i in 0..n {
            self.ids[i] = self.new_id(u32::MAX);
        }
        self.last = (0..n)
            .map(|i| {
                let b = &s.world().bodies()[i];
                let st = s.status(i).stats;
                (
                    b.passings,
                    b.collisions,
                    b.travelled,
                    b.pose.heading,
                    st.behaviour_changes,
                    st.translator_changes,
                )
            })
            .collect();
        self.at_epoch = self.last.iter().map(|l| l.0).collect();
        self.at_bin = self.at_epoch.clone();
        self.moved = vec![0; n];
    }

    fn cycle(&mut self, s: &dyn SwarmView) {
        let t = s.cycle();
        let n = self.ids.len();
        let field = &s.config().arena.field;
        let gate = (
            field.wall_x.unwrap_or(field.width / 2.0),
            field.gate_y.unwrap_or(field.height / 2.0),
        );
        let epoch = t.is_multiple_of(self.t_repr);
        let snapshot = t.is_multiple_of(self.t_fit);
        let before = self.ids.clone();
        let now = Now {
            t,
            gate,
            epoch,
            snapshot,
        };
        for i in 0..n {
            self.robot(s, i, &now, &before);
        }
        if epoch {
            self.at_epoch = self.last.iter().map(|l| l.0).collect();
        }
        if t.is_multiple_of(BIN_CYCLES) || t == s.config().cycles {
            self.bin.cycle = t;
            self.record.bins.push(std::mem::take(&mut self.bin));
            let passed = (0..n).map(|i| self.last[i].0 > self.at_bin[i]).collect();
            self.record.alive.push(Alive {
                cycle: t,
                ids: self.ids.clone(),
                passed,
            });
            self.at_bin = self.last.iter().map(|l| l.0).collect();
        }
    }
}

/// Rates of the probe's counters over a stretch of bins.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Rates {
    pub from_cycle: u64,
    pub to_cycle: u64,
    /// Gate passings per 100 cycles, whole swarm.
    pub gate_passings_per_100_cycles: f64,
    /// Collisions per robot per 1,000 cycles, and the share of them at the gate.
    pub collisions_per_robot_per_1000: f64,
    pub gate_collision_share: f64,
    /// Share of the adoptions by passers that took a non-passer's genome.
    pub passer_displaced_share: f64,
    /// Passers displaced per robot per 10,000 cycles.
    pub passer_displaced_per_robot_per_10000: f64,
    /// Share of the passers' reproduction periods in which their gene mutated.
    pub passer_mutation_share: f64,
    /// Share of the robot-cycles on a Move that stood (`Move(0)`).
    pub move_standing_share: f64,
    /// Share of the robot-cycles not on a Move.
    pub not_move_share: f64,
    /// Share of the snapshots that were dodged.
    pub dodged_snapshot_share: f64,
}

impl Rates {
    pub fn of(bins: &[Bin], robots: usize) -> Rates {
        let sum = |f: &dyn Fn(&Bin) -> u64| bins.iter().map(f).sum::<u64>() as f64;
        let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { 0.0 };
        let cycles = bins.len() as f64 * BIN_CYCLES as f64;
        let robots = robots.max(1) as f64;
        let robot_cycles = cycles * robots;
        let moves = robot_cycles - sum(&|b| b.not_move);
        Rates {
            from_cycle: bins.first().map_or(0, |b| b.cycle + 1 - BIN_CYCLES),
            to_cycle: bins.last().map_or(0, |b| b.cycle),
            gate_passings_per_100_cycles: ratio(sum(&|b| b.passings) * 100.0, cycles),
            collisions_per_robot_per_1000: ratio(sum(&|b| b.collisions) * 1000.0, robot_cycles),
            gate_collision_share: ratio(sum(&|b| b.gate_collisions), sum(&|b| b.collisions)),
            passer_displaced_share: ratio(
                sum(&|b| b.passer_displaced),
                sum(&|b| b.passer_adoptions),
            ),
            passer_displaced_per_robot_per_10000: ratio(
                sum(&|b| b.passer_displaced) * 10_000.0,
                robot_cycles,
            ),
            passer_mutation_share: ratio(sum(&|b| b.passer_mutations), sum(&|b| b.passer_epochs)),
            move_standing_share: ratio(sum(&|b| b.move_standing), moves),
            not_move_share: ratio(sum(&|b| b.not_move), robot_cycles),
            dodged_snapshot_share: ratio(sum(&|b| b.dodged_snapshots), sum(&|b| b.snapshots)),
        }
    }
}

/// The analysis of a run's loss (`loss.json`'s `analysis`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Analysis {
    /// The cycle the run lost sensor-guided gate passing (`behaviour.lost_at`); `None`: it did
    /// not lose it (kept it, or never held it).
    pub lost_at: Option<u64>,
    /// The [`crate::swarm::behaviour::WINDOW_CYCLES`] before the loss, and as many after it
    /// (or to the end).
    pub before: Option<Rates>,
    pub after: Option<Rates>,
    /// The whole run.
    pub run: Rates,
    /// At the last bin that held (the bin ending at or before `lost_at` − 1): how many robots
    /// had passed the gate in it, and of the genomes at the end of the `after` stretch, how
    /// many descend from those robots' genomes then (the rest descend from the others').
    pub passers_at_last_hold: Option<usize>,
    pub later_from_passers: Option<usize>,
    pub later_robots: Option<usize>,
}

/// Whether genome `id` descends from (or is) one of `of` (every id's parent is older).
fn descends(parents: &[u32], mut id: u32, of: &[u32]) -> bool {
    loop {
        if of.contains(&id) {
            return true;
        }
        match parents.get(id as usize) {
            Some(&p) if p != u32::MAX => id = p,
            _ => return false,
        }
    }
}

/// The analysis of a run from its probe `record`, for `robots`, given the cycle it lost
/// sensor-guided gate passing (`behaviour.lost_at`).
pub fn analyse(record: &Record, robots: usize, lost_at: Option<u64>) -> Analysis {
    let window = crate::swarm::behaviour::WINDOW_CYCLES;
    let run = Rates::of(&record.bins, robots);
    let Some(lost) = lost_at else {
        return Analysis {
            run,
            ..Analysis::default()
        };
    };
    let before: Vec<Bin> = record
        .bins
        .iter()
        .filter(|b| b.cycle < lost && b.cycle + window >= lost)
        .copied()
        .collect();
    let after: Vec<Bin> = record
        .bins
        .iter()
        .filter(|b| b.cycle >= lost && b.cycle < lost + window)
        .copied()
        .collect();
    let hold = record.alive.iter().rev().find(|a| a.cycle < lost);
    let later = record
        .alive
        .iter()
        .rev()
        .find(|a| a.cycle < lost + window)
        .filter(|a| a.cycle >= lost);
    let (passers, from_passers, later_n) =
        match (hold, later) {
            (Some(h), Some(l)) => {
                let p: Vec<u32> = h
                    .ids
                    .iter()
                    .zip(&h.passed)
                    .filter(|(_, p)| **p)
                    .map(|(id, _)| *id)
                    .collect();
                let others: Vec<u32> = h
                    .ids
                    .iter()
                    .zip(&h.passed)
                    .filter(|(_, p)| !**p)
                    .map(|(id, _)| *id)
                    .collect();
                // A genome that both lines share (a passer and a non-passer ran the same genome)
                // counts for the passers.
                let from = l
                    .ids
                    .iter()
                    .filter(|&&id| descends(&record.parents, id, &p))
                    .count();
                debug_assert!(l.ids.iter().all(|&id| descends(&record.parents, id, &p)
                    || descends(&record.parents, id, &others)));
                (Some(p.len()), Some(from), Some(l.ids.len()))
            }
            _ => (None, None, None),
        };
    Analysis {
        lost_at,
        before: (!before.is_empty()).then(|| Rates::of(&before, robots)),
        after: (!after.is_empty()).then(|| Rates::of(&after, robots)),
        run,
        passers_at_last_hold: passers,
        later_from_passers: from_passers,
        later_robots: later_n,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn descent_follows_parents_to_the_line_of_origin() {
        // 0, 1: start genomes; 2 from 0; 3 from 2; 4 from 1.
        let parents = [u32::MAX, u32::MAX, 0, 2, 1];
        assert!(descends(&parents, 3, &[0]));
        assert!(descends(&parents, 3, &[2]));
        assert!(!descends(&parents, 4, &[0, 2]));
        assert!(descends(&parents, 4, &[4]));
    }

    #[test]
    fn the_analysis_splits_later_genomes_by_their_line() {
        let bin = |cycle| Bin {
            cycle,
            passings: 10,
            collisions: 30,
            gate_collisions: 15,
            passer_adoptions: 4,
            passer_displaced: 1,
            ..Bin::default()
        };
        let record = Record {
            from_cycle: 1,
            bins: (1..=100).map(|k| bin(k * 1000)).collect(),
            // At 40,000 robot 0 (genome 0) passed, robot 1 (genome 1) did not; at 60,000 both
            // run descendants of genome 1.
            alive: vec![
                Alive {
                    cycle: 40_000,
                    ids: vec![0, 1],
                    passed: vec![true, false],
                },
                Alive {
                    cycle: 60_000,
                    ids: vec![3, 4],
                    passed: vec![false, false],
                },
            ],
            parents: vec![u32::MAX, u32::MAX, 1, 2, 1],
        };
        let a = analyse(&record, 2, Some(41_000));
        assert_eq!(a.passers_at_last_hold, Some(1));
        assert_eq!((a.later_from_passers, a.later_robots), (Some(0), Some(2)));
        let before = a.before.unwrap();
        assert_eq!((before.from_cycle, before.to_cycle), (10_001, 40_000));
        assert_eq!(before.gate_collision_share, 0.5);
        assert_eq!(before.passer_displaced_share, 0.25);
        assert_eq!(a.after.unwrap().from_cycle, 40_001);
        assert_eq!(analyse(&record, 2, None).lost_at, None);
    }
}
