//! Plays a finished run into the view with a time slider: a recording (rosbag2 MCAP, every
//! message at the cycle it belongs to) or a results folder without one (its `timeseries.csv`,
//! the fittest robots' poses from `trajectory.csv`, and the best robot's automata at the end).
//! A [`Timeline`] is the run as steps by cycle; [`play`] walks it at the page's speed and, on a
//! seek, builds the scene again from the start up to the cycle asked for.

use super::scene::{Point, Scene};
use super::shared::{Pace, Shared};
use crate::protocol::wire::Payload;
use crate::protocol::wire::Wire;
use crate::results::bag::Recording;
use crate::results::record::Summary;
use crate::results::timeseries::read_timeseries;
use crate::results::trajectory::TrajectoryRow;
use anyhow::{Context, Result};
use evoswarm_msgs as msg;
use std::path::Path;
use std::sync::Arc;

/// One thing that happens in a finished run.
#[derive(Clone, Debug)]
pub enum Step {
    Wire(Wire),
    /// A robot's pose (mm, degrees), from a trajectory file.
    Pose {
        robot: usize,
        x: f64,
        y: f64,
        heading: f64,
    },
    /// A time-series point, from `timeseries.csv`.
    Point(Point),
}

/// A finished run as steps in cycle order.
#[derive(Clone, Debug, Default)]
pub struct Timeline {
    pub steps: Vec<(u64, Step)>,
    /// Robots seen (the largest id + 1, or the poses' count).
    pub robots: usize,
    /// The cycle the page opens at: where the robots' poses start (0 for a recording, which
    /// holds every cycle's).
    pub start: u64,
    /// What the page says about what the run holds (a results folder keeps only the last
    /// cycles' poses), if anything.
    pub note: Option<String>,
}

impl Timeline {
    pub fn end(&self) -> u64 {
        self.steps.last().map_or(0, |(c, _)| *c)
    }

    /// A recording's messages, each at the cycle it belongs to: the newest `/clock` (or a
    /// perception's cycle − 1, or a status's cycle) before it.
    pub fn of_recording(rec: Recording, period_ms: f64) -> Timeline {
        let period_ns = (period_ms * 1e6) as u64;
        let mut cycle = 0;
        let mut robots = 0;
        let mut steps = Vec::with_capacity(rec.messages.len());
        for (_, w) in rec.messages {
            match &w.payload {
                Payload::Clock(c) => cycle = cycle.max(c.clock.cycle(period_ns.max(1))),
                Payload::Perception(p) => cycle = cycle.max(p.cycle.saturating_sub(1)),
                Payload::Status(s) => cycle = cycle.max(s.cycle),
                Payload::Poses(p) => robots = robots.max(p.poses.len()),
                _ => {}
            }
            if let Some(i) = w.robot {
                robots = robots.max(i as usize + 1);
            }
            steps.push((cycle, Step::Wire(w)));
        }
        Timeline {
            steps,
            robots,
            ..Timeline::default()
        }
    }

    /// A results folder without a recording: its time series, the trajectory's poses, and
    /// the best robot's automata (`best.marb`, `best.mapt`) as its status at the end.
    pub fn of_folder(dir: &Path) -> Result<Timeline> {
        let summary = Summary::read(&dir.join("summary.json"))?;
        let mut steps: Vec<(u64, Step)> = Vec::new();
        for r in read_timeseries(&dir.join("timeseries.csv"))? {
            steps.push((
                r.cycle,
                Step::Point(Point {
                    cycle: r.cycle,
                    gate_passings: r.gate_passings as f64,
                    collisions: r.collisions as f64,
                    fitness: r.mean_fitness,
                    max_fitness: r.max_fitness,
                    states: r.mean_states,
                    behaviour_gene: r.mean_behaviour_gene,
                    sensing: r.sensing_share,
                }),
            ));
        }
        let traj = dir.join("trajectory.csv");
        if traj.exists() {
            let text = crate::util::io::read_input(&traj, crate::util::io::Limit::TRAJECTORY)?;
            let mut r = csv::ReaderBuilder::new()
                .comment(Some(b'#'))
                .trim(csv::Trim::All)
                .from_reader(text.as_bytes());
            for row in r.deserialize::<TrajectoryRow>() {
                let row = row.with_context(|| format!("reading {}", traj.display()))?;
                steps.push((
                    row.cycle,
                    Step::Pose {
                        robot: row.robot as usize,
                        x: row.x,
                        y: row.y,
                        heading: row.heading,
                    },
                ));
            }
        }
        let best = summary.end.best_robot;
        let text = |f: &str| {
            crate::util::io::read_input(&dir.join(f), crate::util::io::Limit::AUTOMATON)
                .unwrap_or_default()
        };
        let status = msg::RobotStatus {
            robot: best,
            cycle: summary.cycles,
            fitness: summary.end.best_fitness,
            states: summary.end.best_states as u32,
            transitions: summary.end.best_transitions as u32,
            behaviour: text("best.marb"),
            translator: text("best.mapt"),
            ..Default::default()
        };
        steps.push((
            summary.cycles,
            Step::Wire(Wire::new(Some(best), Payload::Status(Box::new(status)))),
        ));
        steps.sort_by_key(|(c, _)| *c);
        let (start, note) = where_poses_start(&steps);
        Ok(Timeline {
            steps,
            robots: summary.robots,
            start,
            note,
        })
    }
}

/// Where a results folder's poses start (its `trajectory.csv` keeps the last cycles only), and
/// what the page says about it: which cycles hold poses, and how to record them all.
fn where_poses_start(steps: &[(u64, Step)]) -> (u64, Option<String>) {
    let mut poses = steps
        .iter()
        .filter(|(_, s)| matches!(s, Step::Pose { .. }))
        .map(|(c, _)| *c);
    let record = "to watch every cycle, record the run (evoswarm run --record, or launch --record)";
    let Some(a) = poses.next() else {
        let none = format!("no poses in this folder (no trajectory.csv); {record}");
        return (0, Some(none));
    };
    let b = poses.next_back().unwrap_or(a);
    if a <= 1 {
        // The poses cover the whole run: the page opens at its start, as ever.
        return (0, None);
    }
    let note = format!(
        "poses for cycles {a}..{b} only (trajectory.csv holds the last record.trajectory_cycles \
         cycles of the run); the time series covers the whole run; {record}"
    );
    (a, Some(note))
}

fn apply(scene: &mut Scene, cycle: u64, step: &Step) {
    match step {
        Step::Wire(w) => scene.apply(w),
        Step::Pose {
            robot,
            x,
            y,
            heading,
        } => scene.set_pose(*robot, *x, *y, *heading),
        Step::Point(p) => scene.push_point(p.clone()),
    }
    scene.set_cycle(cycle);
}

/// Plays `timeline` into `shared` until the page goes away (the process ends): cycle by cycle
/// at the page's speed; at the end it waits for a seek.
pub fn play(shared: Arc<Shared>, timeline: Timeline, fresh: impl Fn() -> Scene, period_ms: f64) {
    shared.control().end = timeline.end();
    if timeline.start > 0 {
        // Open where the poses start: the time series up to there, the robots in place.
        shared.control().seek = Some(timeline.start);
    }
    let mut pace = Pace::new(period_ms);
    let mut k = 0;
    loop {
        let seek = shared.control().seek.take();
        if let Some(target) = seek {
            let mut s = fresh();
            k = 0;
            while k < timeline.steps.len() && timeline.steps[k].0 <= target {
                let (c, step) = &timeline.steps[k];
                apply(&mut s, *c, step);
                k += 1;
            }
            s.set_cycle(target);
            shared.update(|scene| *scene = s);
            shared.control().finished = k == timeline.steps.len();
            continue;
        }
        if k >= timeline.steps.len() {
            shared.control().finished = true;
            let c = shared.control();
            drop(
                shared
                    .wake
                    .wait_timeout(c, std::time::Duration::from_millis(200))
                    .unwrap_or_else(|e| e.into_inner()),
            );
            continue;
        }
        // Wait as the page says, then the steps of the next cycle (unless a seek came).
        let cycle = timeline.steps[k].0;
        shared.control().finished = false;
        pace.wait(&shared, cycle);
        if shared.control().seek.is_some() {
            continue;
        }
        shared.update(|s| {
            while k < timeline.steps.len() && timeline.steps[k].0 == cycle {
                apply(s, cycle, &timeline.steps[k].1);
                k += 1;
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use evoswarm_msgs::standard as std_msg;

    #[test]
    fn a_recording_becomes_steps_by_cycle() {
        let clock = |c: u64| {
            Wire::new(
                None,
                Payload::Clock(std_msg::Clock {
                    clock: msg::Time::of_cycle(c, 11_000_000),
                }),
            )
        };
        let op = |i: u32| Wire::new(Some(i), Payload::Operation(msg::Operation::default()));
        let rec = Recording {
            messages: vec![
                (0, op(0)),
                (1, clock(1)),
                (2, op(4)),
                (3, clock(2)),
                (4, op(1)),
            ],
            skipped: 0,
            cut: None,
        };
        let t = Timeline::of_recording(rec, 11.0);
        let cycles: Vec<u64> = t.steps.iter().map(|(c, _)| *c).collect();
        assert_eq!(cycles, [0, 1, 1, 2, 2]);
        assert_eq!(t.robots, 5);
        assert_eq!(t.end(), 2);
        assert_eq!((t.start, &t.note), (0, &None));
    }
}
