//! What behaviour a run evolved: the diagnostics beside the paper's figures (docs/MODEL.md D14,
//! issue 10), and the behaviour class derived from them.
//!
//! Gate passings alone cannot tell a wall follower from a robot bouncing at random (always-Move
//! scores about the paper's fixed-GPM mean), so every run also reports, from its time-series
//! rows ([`crate::results::record::Row`]):
//! - the *sensing share*: the share of the swarm whose behaviour automaton senses (some
//!   reachable state's next state depends on the sensor values, decided exactly by
//!   `robot_node::analysis`);
//! - collisions per robot per 1,000 cycles, and the mean distance driven per robot and cycle;
//! - the best window of [`WINDOW_CYCLES`] cycles by gate passings (the run's best behaviour,
//!   which may have been lost again; Sec. 5 notes that "good behavior … got lost again later"),
//!   with the same figures inside that window;
//! - a [`Class`] of that window's behaviour;
//! - the *guided window* (issue 27): the best window by gate passings among those with fewer
//!   than [`COLLISION_RATE`] collisions per robot per 1,000 cycles. A run shows *sensor-guided
//!   gate passing* ([`Diagnostics::sensor_guided`]) when that window has at least [`GATE_RATE`]
//!   passings per 100 cycles and the fittest robot's automaton senses at the end.
//!
//! - *retention* (issue 41): whether the run still shows sensor-guided gate passing in its last
//!   window ([`Diagnostics::kept`]), every stretch of cycles over which it *held* (a window
//!   that [`holds`]: at least [`GATE_RATE`] gate passings per 100 cycles, fewer than
//!   [`COLLISION_RATE`] collisions, and a fittest robot whose automaton senses at the window's
//!   last row), and the cycle at which a run that held lost it for good
//!   ([`Diagnostics::lost_at`]).
//!
//! The window slides by whole rows: it is the last `⌊WINDOW_CYCLES / record.interval⌋` rows
//! (the whole run if it is shorter); of equal windows the earliest wins.

use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Length of the best window, cycles (issue 10: 30,000 cycles, a tenth of the paper's run).
pub const WINDOW_CYCLES: u64 = 30_000;

/// A swarm senses when at least this share of its automata sense.
pub const SENSING_SHARE: f64 = 0.5;

/// Collisions per robot per 1,000 cycles at and above which robots are bouncing. Measured
/// baselines (docs/results/before-issue-27.md section 2, medians of 10 hand-written swarms): always-Move 20.9,
/// the Fig. 5a avoider at full speed 0.79, the wall follower 0.01; the median of the old
/// model's runs was 12–14.
pub const COLLISION_RATE: f64 = 5.0;

/// Gate passings per 100 cycles above which a behaviour passes the gate: the paper's threshold
/// for its gate-passing groups (Sec. 5).
pub const GATE_RATE: f64 = 0.8;

/// Mean forward distance per robot and cycle below which the swarm stands, mm (a tenth of
/// Move's 4 mm).
pub const STANDING_SPEED: f64 = 0.4;

/// The behaviour a window shows, from its figures (thresholds above, in this order):
///
/// ```text
/// speed < 0.4 mm/cycle                                  standing
/// collisions ≥ 5 per robot per 1,000 cycles:  sensing share < 0.5   blind_bouncing
///                                             otherwise             sensing_bouncing
/// fewer collisions:  sensing share < 0.5                            blind_circling
///                    gate passings > 0.8 per 100 cycles             gate_passing
///                    otherwise                                      collision_avoidance
/// ```
///
/// `blind_circling` covers every way of avoiding crashes without looking (circles, spirals,
/// driving in a loop); `gate_passing` and `collision_avoidance` are the paper's groups 2–3 and
/// 1 (Sec. 5), now required to sense and to avoid collisions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum Class {
    Standing,
    BlindBouncing,
    SensingBouncing,
    BlindCircling,
    CollisionAvoidance,
    GatePassing,
}

impl Class {
    pub const ALL: [Class; 6] = [
        Class::Standing,
        Class::BlindBouncing,
        Class::SensingBouncing,
        Class::BlindCircling,
        Class::CollisionAvoidance,
        Class::GatePassing,
    ];

    /// The class of a window's figures (see the type's docs).
    pub fn of(w: &Figures) -> Class {
        let senses = w.sensing_share >= SENSING_SHARE;
        if w.speed < STANDING_SPEED {
            Class::Standing
        } else if w.collisions_per_robot_per_1000 >= COLLISION_RATE {
            if senses {
                Class::SensingBouncing
            } else {
                Class::BlindBouncing
            }
        } else if !senses {
            Class::BlindCircling
        } else if w.gate_passings_per_100_cycles > GATE_RATE {
            Class::GatePassing
        } else {
            Class::CollisionAvoidance
        }
    }

    /// The identifier used in files (`summary.json`, CSV).
    pub fn id(self) -> &'static str {
        match self {
            Class::Standing => "standing",
            Class::BlindBouncing => "blind_bouncing",
            Class::SensingBouncing => "sensing_bouncing",
            Class::BlindCircling => "blind_circling",
            Class::CollisionAvoidance => "collision_avoidance",
            Class::GatePassing => "gate_passing",
        }
    }

    /// A phrase for people.
    pub fn describe(self) -> &'static str {
        match self {
            Class::Standing => "standing (robots barely move)",
            Class::BlindBouncing => "blind bouncing (driving into obstacles without looking)",
            Class::SensingBouncing => "sensing, yet bouncing (frequent collisions)",
            Class::BlindCircling => "blind circling (few collisions without looking)",
            Class::CollisionAvoidance => "sensor-based collision avoidance",
            Class::GatePassing => "sensor-guided gate passing",
        }
    }
}

impl std::fmt::Display for Class {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.id())
    }
}

/// The behaviour figures of a stretch of cycles.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Figures {
    /// First and last cycle of the stretch.
    pub from_cycle: u64,
    pub to_cycle: u64,
    /// Gate passings of the whole swarm per 100 cycles.
    pub gate_passings_per_100_cycles: f64,
    /// Collisions per robot per 1,000 cycles.
    pub collisions_per_robot_per_1000: f64,
    /// Share of the swarm's automata that sense, averaged over the stretch's rows.
    pub sensing_share: f64,
    /// Mean forward distance driven per robot and cycle, mm.
    pub speed: f64,
}

/// The behaviour diagnostics of `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Diagnostics {
    /// The class of the best window's behaviour.
    pub class: Class,
    /// Over the whole run.
    pub run: Figures,
    /// The window of [`WINDOW_CYCLES`] with the most gate passings.
    pub best_window: Figures,
    /// Share of the swarm whose automaton senses at the end.
    pub final_sensing_share: f64,
    /// Whether the fittest robot's automaton senses at the end.
    pub best_senses: bool,
    /// The window of [`WINDOW_CYCLES`] with the most gate passings among those with fewer than
    /// [`COLLISION_RATE`] collisions per robot per 1,000 cycles (`None`: no such window, or a
    /// summary written before issue 27).
    #[serde(default)]
    pub guided_window: Option<Figures>,
    /// Retention (issue 41): the last window (the run's last [`WINDOW_CYCLES`], or the whole
    /// run if shorter) holds sensor-guided gate passing ([`holds`], with the fittest robot's
    /// automaton at the end).
    #[serde(default)]
    pub kept: bool,
    /// The figures of that last window (`None` in a summary written before issue 41).
    #[serde(default)]
    pub last_window: Option<Figures>,
    /// The stretches over which the run held sensor-guided gate passing: `[first, last]` cycles
    /// at which the window ending there [`holds`] (consecutive rows joined), in order.
    #[serde(default)]
    pub held: Vec<[u64; 2]>,
    /// A run that held and did not keep it: the first row's cycle after its last holding
    /// window, from which on it never held again.
    #[serde(default)]
    pub lost_at: Option<u64>,
}

/// Whether a window's figures show sensor-guided gate passing, given whether the fittest
/// robot's automaton senses at its last row: at least [`GATE_RATE`] gate passings per 100
/// cycles at fewer than [`COLLISION_RATE`] collisions per robot per 1,000 cycles.
pub fn holds(w: &Figures, best_senses: bool) -> bool {
    best_senses
        && w.gate_passings_per_100_cycles >= GATE_RATE
        && w.collisions_per_robot_per_1000 < COLLISION_RATE
}

impl Diagnostics {
    /// Sensor-guided gate passing (issue 27): a guided window with at least [`GATE_RATE`] gate
    /// passings per 100 cycles, and a fittest robot whose automaton senses at the end.
    pub fn sensor_guided(&self) -> bool {
        self.best_senses
            && self
                .guided_window
                .as_ref()
                .is_some_and(|w| w.gate_passings_per_100_cycles >= GATE_RATE)
    }
}

/// One time-series row's worth of counts: the interval `(cycle − cycles, cycle]`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    pub cycle: u64,
    pub cycles: u64,
    /// Gate passings and collisions of the whole swarm in the interval.
    pub passings: u64,
    pub collisions: u64,
    /// Share of the swarm whose automaton senses, at the end of the interval.
    pub sensing_share: f64,
    /// Forward distance driven by all robots together in the interval, mm.
    pub travelled: f64,
    /// Whether the fittest robot's automaton senses at the end of the interval.
    #[serde(default)]
    pub best_senses: bool,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
struct Sum {
    rows: u64,
    cycles: u64,
    passings: u64,
    collisions: u64,
    sensing_share: f64,
    travelled: f64,
}

impl Sum {
    fn add(&mut self, s: &Sample) {
        self.rows += 1;
        self.cycles += s.cycles;
        self.passings += s.passings;
        self.collisions += s.collisions;
        self.sensing_share += s.sensing_share;
        self.travelled += s.travelled;
    }

    fn of<'a>(steps: impl IntoIterator<Item = &'a Sample>) -> Sum {
        let mut sum = Sum::default();
        for s in steps {
            sum.add(s);
        }
        sum
    }

    fn collisions_per_robot_per_1000(&self, robots: usize) -> f64 {
        self.collisions as f64 * 1000.0 / self.cycles.max(1) as f64 / robots.max(1) as f64
    }

    fn figures(&self, robots: usize, from_cycle: u64, to_cycle: u64) -> Figures {
        let cycles = self.cycles.max(1) as f64;
        Figures {
            from_cycle,
            to_cycle,
            gate_passings_per_100_cycles: self.passings as f64 * 100.0 / cycles,
            collisions_per_robot_per_1000: self.collisions_per_robot_per_1000(robots),
            sensing_share: self.sensing_share / self.rows.max(1) as f64,
            speed: self.travelled / cycles / robots.max(1) as f64,
        }
    }
}

/// Follows the time-series rows of a run and keeps its best window (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tracker {
    robots: usize,
    /// Rows per window.
    rows: usize,
    window: VecDeque<Sample>,
    run: Sum,
    /// The best full window so far: its sum and first and last cycle.
    best: Option<(Sum, u64, u64)>,
    /// The best full window with fewer than [`COLLISION_RATE`] collisions per robot per 1,000
    /// cycles.
    #[serde(default)]
    guided: Option<(Sum, u64, u64)>,
    /// Window ends at which the window held ([`holds`]), as joined stretches.
    #[serde(default)]
    held: Vec<[u64; 2]>,
    /// Whether the newest full window held.
    #[serde(default)]
    holding: bool,
    /// The cycle of the row after the newest holding window, once the window stopped holding.
    #[serde(default)]
    dropped_at: Option<u64>,
}

impl Tracker {
    /// For a run of `robots` with a row every `interval` cycles.
    pub fn new(robots: usize, interval: u64) -> Tracker {
        Tracker {
            robots,
            rows: (WINDOW_CYCLES / interval.max(1)).max(1) as usize,
            window: VecDeque::new(),
            run: Sum::default(),
            best: None,
            guided: None,
            held: Vec::new(),
            holding: false,
            dropped_at: None,
        }
    }

    /// One row's counts.
    pub fn row(&mut self, s: Sample) {
        self.run.add(&s);
        self.window.push_back(s);
        if self.window.len() > self.rows {
            self.window.pop_front();
        }
        if self.window.len() == self.rows {
            // Summed afresh (a few hundred rows) rather than kept by adding and subtracting:
            // float sums that subtract drift, and the best window must not depend on that.
            let now = Sum::of(&self.window);
            let from = self.window.front().map_or(1, |f| f.cycle - f.cycles + 1);
            let better = |b: &Option<(Sum, u64, u64)>| {
                b.as_ref().is_none_or(|(b, _, _)| now.passings > b.passings)
            };
            if better(&self.best) {
                self.best = Some((now, from, s.cycle));
            }
            // Calm as the window's reported figure says (guided.py reads the same figure).
            let calm = now.collisions_per_robot_per_1000(self.robots) < COLLISION_RATE;
            if calm && better(&self.guided) {
                self.guided = Some((now, from, s.cycle));
            }
            let holding = holds(&now.figures(self.robots, from, s.cycle), s.best_senses);
            if holding {
                match self.held.last_mut() {
                    Some(span) if self.holding => span[1] = s.cycle,
                    _ => self.held.push([s.cycle, s.cycle]),
                }
                self.dropped_at = None;
            } else if self.holding {
                self.dropped_at = Some(s.cycle);
            }
            self.holding = holding;
        }
    }

    /// The diagnostics at the end of the run.
    pub fn finish(&self, final_sensing_share: f64, best_senses: bool) -> Diagnostics {
        let last = self.window.back().map_or(0, |s| s.cycle);
        let run = self.run.figures(self.robots, 1, last);
        let best_window = match &self.best {
            Some((sum, from, to)) => sum.figures(self.robots, *from, *to),
            // Shorter than a window: the whole run is the window.
            None => run.clone(),
        };
        let guided_window = match &self.guided {
            Some((sum, from, to)) => Some(sum.figures(self.robots, *from, *to)),
            None if self.best.is_none() && run.collisions_per_robot_per_1000 < COLLISION_RATE => {
                Some(run.clone())
            }
            None => None,
        };
        let last_window = if self.window.len() == self.rows {
            let from = self.window.front().map_or(1, |f| f.cycle - f.cycles + 1);
            Sum::of(&self.window).figures(self.robots, from, last)
        } else {
            run.clone()
        };
        let kept = holds(&last_window, best_senses);
        // A run shorter than a window holds (or not) as a whole.
        let held = if self.window.len() < self.rows && kept {
            vec![[last, last]]
        } else {
            self.held.clone()
        };
        let lost_at = if kept { None } else { self.dropped_at };
        Diagnostics {
            class: Class::of(&best_window),
            run,
            best_window,
            final_sensing_share,
            best_senses,
            guided_window,
            kept,
            last_window: Some(last_window),
            held,
            lost_at,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn figures(gate: f64, coll: f64, sensing: f64, speed: f64) -> Figures {
        Figures {
            gate_passings_per_100_cycles: gate,
            collisions_per_robot_per_1000: coll,
            sensing_share: sensing,
            speed,
            ..Figures::default()
        }
    }

    fn sample(
        cycle: u64,
        cycles: u64,
        passings: u64,
        collisions: u64,
        sensing_share: f64,
        travelled: f64,
    ) -> Sample {
        Sample {
            cycle,
            cycles,
            passings,
            collisions,
            sensing_share,
            travelled,
            best_senses: true,
        }
    }

    /// Issue 41: retention, the stretches held and the cycle a run lost it.
    #[test]
    fn retention_follows_the_last_window_and_the_stretches_held() {
        // 10 robots, rows of 10,000 cycles, windows of 3 rows: a window holds from 240
        // passings (0.8 per 100 cycles) below 1,500 collisions, with the fittest robot sensing.
        let run = |rows: &[(u64, u64, bool)]| {
            let mut t = Tracker::new(10, 10_000);
            for (k, &(p, c, senses)) in rows.iter().enumerate() {
                let mut s = sample((k as u64 + 1) * 10_000, 10_000, p, c, 1.0, 40_000.0);
                s.best_senses = senses;
                t.row(s);
            }
            t.finish(1.0, rows.last().is_none_or(|r| r.2))
        };
        // Holds at the windows ending at rows 3–4 and 6, then loses it.
        let d = run(&[
            (100, 0, true),
            (100, 0, true),
            (100, 0, true), // window 300: holds (cycle 30,000)
            (100, 0, true), // holds (40,000)
            (10, 0, true),  // 210: not
            (200, 0, true), // 310: holds (60,000)
            (0, 0, true),   // 210: lost at 70,000
            (0, 0, true),
        ]);
        assert_eq!(d.held, vec![[30_000, 40_000], [60_000, 60_000]]);
        assert!(!d.kept);
        assert_eq!(d.lost_at, Some(70_000));
        let last = d.last_window.unwrap();
        assert_eq!((last.from_cycle, last.to_cycle), (50_001, 80_000));
        // Kept to the end: no loss.
        let d = run(&[(100, 0, true); 4]);
        assert!(d.kept && d.lost_at.is_none());
        assert_eq!(d.held, vec![[30_000, 40_000]]);
        // The fittest robot blind at the last row, or too many collisions: not held there.
        let d = run(&[
            (100, 0, true),
            (100, 0, true),
            (100, 0, true),
            (100, 0, false),
        ]);
        assert_eq!((d.kept, d.lost_at), (false, Some(40_000)));
        let d = run(&[(100, 0, true), (100, 0, true), (100, 1500, true)]);
        assert!(!d.kept && d.held.is_empty() && d.lost_at.is_none());
        // Shorter than a window: the whole run decides.
        let d = run(&[(100, 0, true)]);
        assert!(d.kept);
        assert_eq!(d.held, vec![[10_000, 10_000]]);
    }

    #[test]
    fn classes_follow_the_thresholds() {
        // (gate passings / 100 cycles, collisions / robot / 1,000 cycles, sensing share, speed)
        let cases = [
            ((3.0, 0.1, 1.0, 0.2), Class::Standing),
            ((0.7, 13.0, 0.1, 3.0), Class::BlindBouncing),
            ((0.9, 6.0, 0.9, 3.0), Class::SensingBouncing),
            ((0.2, 1.0, 0.2, 2.0), Class::BlindCircling),
            ((0.5, 1.0, 0.8, 2.0), Class::CollisionAvoidance),
            ((3.4, 0.2, 1.0, 3.5), Class::GatePassing),
            // The paper's threshold is strict: exactly 0.8 is not gate passing.
            ((0.8, 1.0, 1.0, 2.0), Class::CollisionAvoidance),
        ];
        for ((g, c, s, v), class) in cases {
            assert_eq!(Class::of(&figures(g, c, s, v)), class, "{g} {c} {s} {v}");
        }
        for c in Class::ALL {
            let json = serde_json::to_string(&c).unwrap();
            assert_eq!(json, format!("\"{}\"", c.id()));
        }
    }

    #[test]
    fn the_best_window_slides_by_rows_and_keeps_the_earliest_maximum() {
        // 10 robots, a row every 10,000 cycles: windows of 3 rows.
        let mut t = Tracker::new(10, 10_000);
        let passings = [1, 5, 5, 5, 1, 9, 0, 1];
        for (k, &p) in passings.iter().enumerate() {
            let c = (k as u64 + 1) * 10_000;
            t.row(sample(
                c,
                10_000,
                p,
                30,
                if k == 5 { 1.0 } else { 0.0 },
                40_000.0,
            ));
        }
        let d = t.finish(0.3, true);
        // Windows: 11, 15, 11, 15, 10, 10 → the first 15 (rows 2..4, cycles 10,001..40,000).
        assert_eq!(
            (d.best_window.from_cycle, d.best_window.to_cycle),
            (10_001, 40_000)
        );
        assert!(
            (d.best_window.gate_passings_per_100_cycles - 15.0 * 100.0 / 30_000.0).abs() < 1e-12
        );
        assert!((d.best_window.collisions_per_robot_per_1000 - 0.3).abs() < 1e-12);
        assert!((d.best_window.speed - 0.4).abs() < 1e-12);
        assert_eq!(d.best_window.sensing_share, 0.0);
        assert!((d.run.sensing_share - 1.0 / 8.0).abs() < 1e-12);
        assert_eq!((d.run.from_cycle, d.run.to_cycle), (1, 80_000));
        assert_eq!(d.final_sensing_share, 0.3);
        assert!(d.best_senses);
    }

    #[test]
    fn a_run_shorter_than_a_window_is_its_own_window() {
        let mut t = Tracker::new(2, 100);
        t.row(sample(100, 100, 3, 0, 1.0, 600.0));
        t.row(sample(200, 100, 1, 0, 1.0, 600.0));
        let d = t.finish(1.0, true);
        assert_eq!(d.best_window, d.run);
        assert_eq!(d.run.gate_passings_per_100_cycles, 2.0);
        assert_eq!(d.class, Class::GatePassing);
    }

    #[test]
    fn the_guided_window_is_the_best_calm_one() {
        // Issue 27. 10 robots, a row every 10,000 cycles, windows of 3 rows (30,000 cycles): a
        // window is calm below 5 × 10 × 30 = 1,500 collisions. Rows 2–4 pass most (900) but
        // collide (1,600 a row, too many for any window); rows 5–7 are calm with 300 passings (1.0 per 100 cycles).
        let rows = [
            (0, 0),
            (300, 1600),
            (300, 1600),
            (300, 1600),
            (100, 0),
            (100, 0),
            (100, 0),
            (0, 900),
        ];
        let mut t = Tracker::new(10, 10_000);
        for (k, &(p, c)) in rows.iter().enumerate() {
            t.row(sample((k as u64 + 1) * 10_000, 10_000, p, c, 1.0, 40_000.0));
        }
        let d = t.finish(1.0, true);
        assert_eq!(d.best_window.from_cycle, 10_001);
        let g = d.guided_window.clone().unwrap();
        assert_eq!((g.from_cycle, g.to_cycle), (40_001, 70_000));
        assert!((g.gate_passings_per_100_cycles - 1.0).abs() < 1e-12);
        assert!(d.sensor_guided());
        // Not when the fittest robot's automaton is blind, nor below 0.8 per 100 cycles.
        assert!(!t.finish(1.0, false).sensor_guided());
        let mut slow = Tracker::new(10, 10_000);
        for k in 0..3 {
            slow.row(sample((k + 1) * 10_000, 10_000, 70, 0, 1.0, 40_000.0));
        }
        assert!(!slow.finish(1.0, true).sensor_guided());
        // Exactly 5 collisions per robot per 1,000 cycles is not calm.
        let mut edge = Tracker::new(10, 10_000);
        for k in 0..3 {
            edge.row(sample((k + 1) * 10_000, 10_000, 300, 500, 1.0, 40_000.0));
        }
        assert_eq!(edge.finish(1.0, true).guided_window, None);
    }
}
