//! What the web view shows, built from the swarm's messages: a [`Scene`] takes [`Wire`]s in
//! the order they came ([`Scene::apply`]) and answers with JSON frames for the page
//! ([`Scene::frame`], [`Scene::robot`]). It reads nothing else, so a live swarm, an embedded
//! run and a recording give the same picture of the same run.
//!
//! | message | what the scene takes from it |
//! |---|---|
//! | `/clock` | the cycle |
//! | `/arena/poses` | every robot's pose (every `viz_interval` cycles), and its trail |
//! | `robot_<i>/perception` | crashes and gate passings as they happen (the events of cycle − 1) |
//! | `robot_<i>/status` | fitness, automata, genes, counters, the newest adoption (lineage) |
//! | `/diagnostics` | the swarm's totals of gate passings and collisions: a time-series point |

use crate::protocol::wire::COLLISIONS;
use crate::protocol::wire::GATE_PASSINGS;
use crate::protocol::wire::Payload;
use crate::protocol::wire::Wire;
use arena_sim::ArenaConfig;
use evoswarm_msgs as msg;
use serde::Serialize;
use serde_json::{Value, json};
use std::collections::VecDeque;

/// Poses kept per robot for its trail.
pub const TRAIL: usize = 40;
/// Crashes and gate passings kept for the page.
pub const EVENTS: usize = 200;
/// Adoptions kept per robot.
pub const LINEAGE: usize = 64;
/// Time-series points sent per frame at most (older ones are thinned evenly).
pub const SERIES_POINTS: usize = 600;

#[derive(Clone, Debug, Default)]
struct Robot {
    /// mm, mm, degrees.
    pose: Option<[f64; 3]>,
    trail: VecDeque<[f32; 2]>,
    status: Option<Box<msg::RobotStatus>>,
    /// (cycle, parent), oldest first.
    lineage: VecDeque<(u64, u32)>,
}

/// A crash or a gate passing.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Event {
    pub cycle: u64,
    pub robot: u32,
    /// "crash" or "gate".
    pub kind: &'static str,
    /// Where the robot was last seen, mm.
    pub x: f64,
    pub y: f64,
}

/// One point of the time series: at a `/diagnostics` cycle, over the interval since the last.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Point {
    pub cycle: u64,
    /// Swarm-wide gate passings and collisions per 100 cycles in the interval.
    pub gate_passings: f64,
    pub collisions: f64,
    /// Means over the robots' newest statuses.
    pub fitness: f64,
    pub max_fitness: f64,
    pub states: f64,
    pub behaviour_gene: f64,
    /// Share of robots whose behaviour automaton senses.
    pub sensing: f64,
}

/// The view's picture of a swarm.
#[derive(Clone, Debug)]
pub struct Scene {
    field: Value,
    period_ns: u64,
    cycle: u64,
    robots: Vec<Robot>,
    events: VecDeque<Event>,
    events_total: u64,
    series: Vec<Point>,
    /// The totals of the last `/diagnostics`: (cycle, passings, collisions).
    totals: Option<(u64, u64, u64)>,
    /// Messages taken, and those not for this scene (another swarm's robot id, say).
    pub applied: u64,
    pub ignored: u64,
}

impl Scene {
    /// An empty scene of `robots` robots on the field of `arena`, cycles of `period_ms`.
    pub fn new(arena: &ArenaConfig, robots: usize, period_ms: f64) -> Scene {
        let f = &arena.field;
        Scene {
            field: json!({
                "width": f.width,
                "height": f.height,
                "wall_x": f.middle_wall.then(|| f.wall_x()),
                "gate_y": f.gate_y(),
                "gate_width": f.gate_width,
                "robot_size": arena.robot_size,
            }),
            period_ns: (period_ms * 1e6) as u64,
            cycle: 0,
            robots: vec![Robot::default(); robots],
            events: VecDeque::new(),
            events_total: 0,
            series: Vec::new(),
            totals: None,
            applied: 0,
            ignored: 0,
        }
    }

    pub fn cycle(&self) -> u64 {
        self.cycle
    }

    /// How many robots it shows.
    pub fn robots(&self) -> usize {
        self.robots.len()
    }

    pub fn series(&self) -> &[Point] {
        &self.series
    }

    fn robot_mut(&mut self, i: Option<u32>) -> Option<&mut Robot> {
        self.robots.get_mut(i? as usize)
    }

    /// Sets robot `i`'s pose (mm, degrees) and extends its trail.
    pub fn set_pose(&mut self, i: usize, x: f64, y: f64, heading: f64) {
        if let Some(r) = self.robots.get_mut(i) {
            r.pose = Some([x, y, heading]);
            r.trail.push_back([x as f32, y as f32]);
            if r.trail.len() > TRAIL {
                r.trail.pop_front();
            }
        }
    }

    /// Sets the cycle shown (a recording's time slider, a folder's trajectory).
    pub fn set_cycle(&mut self, c: u64) {
        self.cycle = c;
    }

    /// Adds a time-series point (a results folder's `timeseries.csv` rows).
    pub fn push_point(&mut self, p: Point) {
        self.series.push(p);
    }

    /// Takes one message.
    pub fn apply(&mut self, w: &Wire) {
        let before = self.applied;
        match &w.payload {
            Payload::Clock(c) => {
                self.cycle = self.cycle.max(c.clock.cycle(self.period_ns.max(1)));
                self.applied += 1;
            }
            Payload::Poses(p) => {
                for (i, pose) in p.poses.iter().enumerate() {
                    let q = &pose.orientation;
                    let yaw = 2.0 * q.z.atan2(q.w);
                    self.set_pose(
                        i,
                        pose.position.x * 1000.0,
                        pose.position.y * 1000.0,
                        yaw.to_degrees().rem_euclid(360.0),
                    );
                }
                self.applied += 1;
            }
            Payload::Perception(p) => {
                if let Some(i) = w.robot {
                    self.perception(i, p);
                }
            }
            Payload::Status(s) => self.status(w.robot, s),
            Payload::Diagnostics(d) => {
                let get = |key: &str| -> Option<u64> {
                    d.status
                        .iter()
                        .flat_map(|s| &s.values)
                        .find(|kv| kv.key == key)
                        .and_then(|kv| kv.value.parse().ok())
                };
                if let (Some(c), Some(p), Some(k)) =
                    (get("cycle"), get(GATE_PASSINGS), get(COLLISIONS))
                {
                    self.point(c, p, k);
                    self.applied += 1;
                }
            }
            _ => {}
        }
        if self.applied == before {
            self.ignored += 1;
        }
    }

    /// Robot `i`'s perception of cycle `t + 1`: the crashes and gate passings of cycle `t`,
    /// drawn where the robot is.
    fn perception(&mut self, i: u32, p: &msg::Perception) {
        let at = self
            .robots
            .get(i as usize)
            .and_then(|r| r.pose)
            .unwrap_or([0.0; 3]);
        let cycle = p.cycle.saturating_sub(1);
        let mut add = |kind, n: u32| {
            for _ in 0..n {
                self.events.push_back(Event {
                    cycle,
                    robot: i,
                    kind,
                    x: at[0],
                    y: at[1],
                });
                self.events_total += 1;
            }
        };
        add("crash", p.collisions.min(4));
        add("gate", p.gate_passings.min(4));
        while self.events.len() > EVENTS {
            self.events.pop_front();
        }
        self.cycle = self.cycle.max(cycle);
        self.applied += 1;
    }

    /// A robot's status: its figures, and its lineage when it adopted a genome.
    fn status(&mut self, robot: Option<u32>, s: &msg::RobotStatus) {
        if let Some(r) = self.robot_mut(robot) {
            if s.adopted_cycle > 0 && r.lineage.back() != Some(&(s.adopted_cycle, s.adopted_from)) {
                r.lineage.push_back((s.adopted_cycle, s.adopted_from));
                if r.lineage.len() > LINEAGE {
                    r.lineage.pop_front();
                }
            }
            r.status = Some(Box::new(s.clone()));
            self.applied += 1;
        }
    }

    /// A time-series point at cycle `c` from the swarm's totals then.
    fn point(&mut self, c: u64, passings: u64, collisions: u64) {
        let (c0, p0, k0) = self.totals.unwrap_or((0, 0, 0));
        self.totals = Some((c, passings, collisions));
        if c <= c0 {
            return;
        }
        let per100 = |n: u64, n0: u64| n.saturating_sub(n0) as f64 * 100.0 / (c - c0) as f64;
        let known: Vec<&msg::RobotStatus> = self
            .robots
            .iter()
            .filter_map(|r| r.status.as_deref())
            .collect();
        let n = known.len().max(1) as f64;
        let mean =
            |f: &dyn Fn(&msg::RobotStatus) -> f64| known.iter().map(|s| f(s)).sum::<f64>() / n;
        self.series.push(Point {
            cycle: c,
            gate_passings: per100(passings, p0),
            collisions: per100(collisions, k0),
            fitness: mean(&|s| s.fitness),
            max_fitness: known
                .iter()
                .map(|s| s.fitness)
                .reduce(f64::max)
                .unwrap_or(0.0),
            states: mean(&|s| s.states as f64),
            behaviour_gene: mean(&|s| s.behaviour_gene.len() as f64),
            sensing: mean(&|s| s.senses as u8 as f64),
        });
        self.cycle = self.cycle.max(c);
    }

    /// The fittest robot by its newest status (the lower id at equal fitness).
    pub fn best(&self) -> Option<usize> {
        let mut best: Option<(usize, f64)> = None;
        for (i, r) in self.robots.iter().enumerate() {
            if let Some(s) = &r.status
                && best.is_none_or(|(_, f)| s.fitness > f)
            {
                best = Some((i, s.fitness));
            }
        }
        best.map(|(i, _)| i)
    }

    /// The frame the page draws: the field, every robot (pose, fitness, trail), the recent
    /// events, the time series (thinned to [`SERIES_POINTS`]) and the fittest robot.
    pub fn frame(&self) -> Value {
        let robots: Vec<Value> = self
            .robots
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let s = r.status.as_deref();
                json!({
                    "id": i,
                    "pose": r.pose,
                    "fitness": s.map(|s| s.fitness),
                    "states": s.map(|s| s.states),
                    "senses": s.map(|s| s.senses),
                    "trail": r.trail,
                })
            })
            .collect();
        let n = self.series.len();
        let step = n.div_ceil(SERIES_POINTS).max(1);
        let series: Vec<&Point> = self
            .series
            .iter()
            .enumerate()
            .filter(|(k, _)| k % step == 0 || *k + 1 == n)
            .map(|(_, p)| p)
            .collect();
        json!({
            "cycle": self.cycle,
            "field": self.field,
            "robots": robots,
            "events": self.events,
            "events_total": self.events_total,
            "series": series,
            "series_total": n,
            "best": self.best(),
        })
    }

    /// Robot `i` in full: its status, both automata (text and graph), genes and lineage.
    pub fn robot(&self, i: usize) -> Option<Value> {
        let r = self.robots.get(i)?;
        let s = r.status.as_deref();
        Some(json!({
            "id": i,
            "pose": r.pose,
            "status": s.map(|s| json!({
                "cycle": s.cycle,
                "fitness": s.fitness,
                "states": s.states,
                "transitions": s.transitions,
                "translator_states": s.translator_states,
                "senses": s.senses,
                "adoptions": s.adoptions,
                "behaviour_changes": s.behaviour_changes,
                "translator_changes": s.translator_changes,
                "dropped_messages": s.dropped_messages,
            })),
            "behaviour": s.map(|s| s.behaviour.clone()),
            "behaviour_graph": s.map(|s| graph(&s.behaviour)),
            "translator": s.map(|s| s.translator.clone()),
            "behaviour_gene": s.map(|s| s.behaviour_gene.clone()),
            "translator_gene": s.map(|s| s.translator_gene.clone()),
            "lineage": r.lineage.iter().map(|(c, from)| json!({"cycle": c, "from": from})).collect::<Vec<_>>(),
        }))
    }
}

/// A behaviour automaton in the text form as a graph for the page: its states (name,
/// operation; the first is the initial) and transitions (from, to, condition). An automaton
/// that does not parse gives no states and the error.
pub fn graph(text: &str) -> Value {
    use robot_node::automaton::Behaviour;
    match robot_node::text::parse::<Behaviour>(text) {
        Ok(a) => {
            let states: Vec<Value> = a
                .states()
                .iter()
                .map(|s| json!({"name": s.name, "op": robot_node::text::print_op(&s.op)}))
                .collect();
            let edges: Vec<Value> = a
                .states()
                .iter()
                .flat_map(|s| {
                    s.out.iter().map(move |t| {
                        json!({
                            "from": s.name,
                            "to": t.to,
                            "cond": robot_node::text::print_condition::<Behaviour>(&t.cond),
                        })
                    })
                })
                .collect();
            json!({"states": states, "edges": edges})
        }
        Err(e) => json!({"states": [], "edges": [], "error": e.to_string()}),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::wire::Health;
    use crate::protocol::wire::diagnostics;
    use evoswarm_msgs::standard as std_msg;

    #[test]
    fn a_scene_follows_the_messages() {
        let mut s = Scene::new(&ArenaConfig::default(), 3, 11.0);
        let poses = std_msg::PoseArray {
            poses: (0..3)
                .map(|i| {
                    crate::protocol::markers::pose_of(&arena_sim::Pose {
                        x: 100.0 * (i + 1) as f64,
                        y: 50.0,
                        heading: 90.0,
                    })
                })
                .collect(),
            ..Default::default()
        };
        s.apply(&Wire::new(None, Payload::Poses(poses)));
        let status = |fitness: f64, adopted_cycle: u64| msg::RobotStatus {
            fitness,
            behaviour: "state 1 Move(4)\n".into(),
            adopted_cycle,
            adopted_from: 2,
            senses: true,
            states: 1,
            ..Default::default()
        };
        s.apply(&Wire::new(
            Some(1),
            Payload::Status(Box::new(status(7.0, 100))),
        ));
        s.apply(&Wire::new(
            Some(1),
            Payload::Status(Box::new(status(8.0, 100))),
        ));
        s.apply(&Wire::new(
            Some(0),
            Payload::Status(Box::new(status(3.0, 0))),
        ));
        s.apply(&Wire::new(
            Some(2),
            Payload::Perception(msg::Perception {
                cycle: 51,
                gate_passings: 1,
                ..Default::default()
            }),
        ));
        for (c, p) in [(100, 2), (200, 6)] {
            let h = Health {
                cycle: c,
                totals: crate::swarm::contract::Totals {
                    passings: p,
                    collisions: 1,
                    epochs: 0,
                },
                ..Health::default()
            };
            s.apply(&Wire::new(
                None,
                Payload::Diagnostics(diagnostics(&h, Default::default())),
            ));
        }
        let f = s.frame();
        assert_eq!(f["cycle"], 200);
        assert_eq!(f["robots"].as_array().unwrap().len(), 3);
        let x = f["robots"][1]["pose"][0].as_f64().unwrap();
        let h = f["robots"][1]["pose"][2].as_f64().unwrap();
        assert!((x - 200.0).abs() < 1e-9 && (h - 90.0).abs() < 1e-9, "{f}");
        assert_eq!(f["events"][0]["kind"], "gate");
        assert_eq!(f["events"][0]["cycle"], 50);
        assert_eq!(f["events"][0]["x"], 300.0);
        assert_eq!(f["best"], 1);
        let series = s.series();
        assert_eq!(series.len(), 2);
        assert_eq!(series[0].gate_passings, 2.0);
        assert_eq!(series[1].gate_passings, 4.0);
        assert_eq!(series[1].collisions, 0.0);
        assert_eq!(series[1].fitness, 5.5, "the mean of the robots heard of");
        assert_eq!(series[1].sensing, 1.0);
        assert_eq!(series[1].max_fitness, 8.0);
        let r = s.robot(1).unwrap();
        assert_eq!(
            r["lineage"].as_array().unwrap().len(),
            1,
            "one adoption, reported twice"
        );
        assert_eq!(r["lineage"][0]["from"], 2);
        assert_eq!(r["behaviour_graph"]["states"][0]["op"], "Move(4)");
        assert!(s.robot(3).is_none());
        // A status of a robot this scene does not have is ignored, not a panic.
        s.apply(&Wire::new(Some(9), Payload::Status(Box::default())));
        assert_eq!(s.ignored, 1);
    }

    /// The best fitness of a swarm whose robots all stand below 0 is theirs, not 0.
    #[test]
    fn the_best_of_negative_fitnesses_is_negative() {
        let mut s = Scene::new(&ArenaConfig::default(), 2, 11.0);
        for (i, f) in [(0, -3.0), (1, -1.5)] {
            let m = msg::RobotStatus {
                fitness: f,
                ..Default::default()
            };
            s.apply(&Wire::new(Some(i), Payload::Status(Box::new(m))));
        }
        let h = Health {
            cycle: 100,
            ..Health::default()
        };
        s.apply(&Wire::new(
            None,
            Payload::Diagnostics(diagnostics(&h, Default::default())),
        ));
        assert_eq!(s.series()[0].max_fitness, -1.5);
    }

    #[test]
    fn an_automaton_becomes_a_graph() {
        let g = graph("state 1 Move(4)\nstate 2 TurnLeft(10)\n1 -> 2 : h1 > 100\n2 -> 1 : true\n");
        assert_eq!(g["states"].as_array().unwrap().len(), 2, "{g}");
        assert_eq!(g["edges"].as_array().unwrap().len(), 2, "{g}");
        assert_eq!(g["edges"][0]["from"], 1);
        assert_eq!(g["edges"][0]["to"], 2);
        let bad = graph("state x");
        assert!(bad["error"].is_string());
    }
}
