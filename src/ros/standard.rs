//! The standard-interface body (`distributed.link = "standard"`): a robot's body in the messages
//! that robot drivers and simulators speak, so that the robot node runs unchanged on a real
//! Jasmine's driver, in Gazebo or Webots, or against the arena node speaking the same topics.
//!
//! Per robot, in its namespace (REP 103 units, REP 105 frames):
//!
//! ```text
//! ir          driver → robot   sensor_msgs/Range × 7 per reading, frame robot_<i>/ir_<k>
//!                              (k = 1..7, the sensors of arena_sim::sensors), range in m
//! events      driver → robot   evoswarm_msgs/BodyEvents: crashes and gate passings, when any
//! neighbours  driver → robot   evoswarm_msgs/Neighbours: who is in communication range
//! cmd_vel     robot → driver   geometry_msgs/Twist: the cycle's motion as velocities
//! ```
//!
//! One topic for the seven sensors, told apart by frame id, rather than one per sensor: the
//! Jasmine samples its seven sensors together, the body needs them together, and seven topics per
//! robot would be seven times the DDS endpoints to discover (what limits the swarm's size, issue
//! 15). The ranges are [`arena_sim::sensors::wall_distance`]: a reading turned into metres and
//! back is the same reading.
//!
//! The robot's clock: [`StandardBody`] acts every `period_ms` on its own timer, on the newest
//! readings (stale ones if no new reading came: a real robot does not wait for its sensors). It
//! numbers its cycles by the readings' stamps (`stamp / period`), so that robots driven by one
//! clock (the arena's simulated time, or synchronised robot clocks) agree on the epochs; when no
//! newer reading came it counts on by itself. It ends after cycle `cycles`.

use crate::protocol::topics::topic;

use anyhow::{Result, anyhow};
use arena_sim::sensors::{SENSOR_COUNT, SENSORS, ir_value, max_range, wall_distance};
use evoswarm_msgs as msg;
use evoswarm_msgs::standard::{Header, Range, Twist, Vector3};
use robot_node::{BehaviourCmd, BehaviourOp, Perception};
use ros2_client::MessageInfo;

type ReadResult<T> = anyhow::Result<T>;
use std::time::Duration;

/// The frame of robot `robot`'s IR sensor `k` (1..=7): at the robot's centre, its x axis along
/// the sensor's direction (a cone's apex is the centre, `arena_sim::sensors`).
pub fn ir_frame(robot: usize, k: usize) -> String {
    format!("robot_{robot}/ir_{k}")
}

/// The IR frames of robots `0..n` for `/tf_static`: `robot_<i>/base_link` → `robot_<i>/ir_<k>`,
/// no translation (a cone's apex is the centre), turned by the sensor's direction.
pub fn ir_frames(n: usize) -> evoswarm_msgs::standard::TFMessage {
    use evoswarm_msgs::standard::{Quaternion, TFMessage, Transform, TransformStamped};
    let transforms = (0..n)
        .flat_map(|i| {
            (0..SENSOR_COUNT).map(move |k| TransformStamped {
                header: Header {
                    stamp: msg::Time::default(),
                    frame_id: crate::protocol::markers::base_link(i),
                },
                child_frame_id: ir_frame(i, k + 1),
                transform: Transform {
                    translation: Vector3::default(),
                    rotation: Quaternion::yaw(SENSORS[k].0.to_radians()),
                },
            })
        })
        .collect();
    TFMessage { transforms }
}

/// The sensor index (0..7) of an IR frame `robot_<i>/ir_<k>`; `None` for any other frame.
pub fn sensor_of_frame(frame: &str) -> Option<usize> {
    let k: usize = frame.rsplit_once("/ir_")?.1.parse().ok()?;
    (1..=SENSOR_COUNT).contains(&k).then(|| k - 1)
}

/// The seven readings `ir` of robot `robot` as Range messages stamped `stamp`; `r`: the sensors'
/// distance from the centre, mm. 0 (nothing seen) is `+∞`, 255 (touching) is `−∞` (REP 117).
pub fn ranges(robot: usize, ir: &[u8; SENSOR_COUNT], stamp: msg::Time, r: f64) -> Vec<Range> {
    (0..SENSOR_COUNT)
        .map(|k| {
            let (_, opening, b) = SENSORS[k];
            let range = match ir[k] {
                0 => f32::INFINITY,
                255 => f32::NEG_INFINITY,
                v => (wall_distance(v, b, r).unwrap_or(f64::NAN) / 1000.0) as f32,
            };
            Range {
                header: Header {
                    stamp,
                    frame_id: ir_frame(robot, k + 1),
                },
                radiation_type: Range::INFRARED,
                field_of_view: opening.to_radians() as f32,
                min_range: (r / b / 1000.0) as f32,
                max_range: (max_range(1.0, b, r) / 1000.0) as f32,
                range,
            }
        })
        .collect()
}

/// The reading (0..=255) of sensor `k` (0..7) that a range of `range` m gives: `d(x)` of a wall
/// at that distance (`+∞`: 0, `−∞` or closer than the sensor: 255); `None` for NaN.
pub fn reading(k: usize, range: f32, r: f64) -> Option<u8> {
    (!range.is_nan()).then(|| ir_value(f64::from(range) * 1000.0, 1.0, SENSORS[k].2, r))
}

/// The velocities that carry out `op` within one cycle of `period_s` seconds: Move(X) drives
/// `min(X, max_move)` mm, TurnLeft/TurnRight(X) turn `min(X, max_turn)` degrees (left is positive
/// z), Stop is zero. `None` for Idle, which repeats the previous cycle's motion (the body sends
/// its previous twist again).
pub fn twist(op: &BehaviourOp, period_s: f64, max_move: f64, max_turn: f64) -> Option<Twist> {
    let x = f64::from(op.x);
    let (v, w) = match op.cmd {
        BehaviourCmd::Move => (x.min(max_move) / 1000.0 / period_s, 0.0),
        BehaviourCmd::TurnLeft => (0.0, x.min(max_turn).to_radians() / period_s),
        BehaviourCmd::TurnRight => (0.0, -x.min(max_turn).to_radians() / period_s),
        BehaviourCmd::Stop => (0.0, 0.0),
        BehaviourCmd::Idle => return None,
    };
    Some(Twist {
        linear: Vector3 {
            x: v,
            ..Vector3::default()
        },
        angular: Vector3 {
            z: w,
            ..Vector3::default()
        },
    })
}

/// The operation of robot `robot` that a twist held for one cycle of `period_s` seconds carries
/// out (its cycle left 0: the arena counts it for the cycle in which it arrives). The Jasmine
/// turns on the spot or drives straight, so a twist that does both turns; one that drives
/// backwards stops (the model has no reverse). An error for a twist that is not finite.
pub fn operation_of_twist(robot: u32, t: &Twist, period_s: f64) -> Result<msg::Operation> {
    let (v, w) = (t.linear.x, t.angular.z);
    if !v.is_finite() || !w.is_finite() {
        return Err(anyhow!(
            "cmd_vel of robot {robot}: linear.x = {v}, angular.z = {w} (allowed: finite)"
        ));
    }
    // Rounded to whole mm and degrees, the parameter's unit; saturating at 255.
    let amount = |a: f64| a.round().min(255.0) as u8;
    let (command, parameter) = if w.abs() > 1e-9 {
        let deg = amount((w.abs() * period_s).to_degrees());
        let c = if w > 0.0 {
            msg::Operation::TURN_LEFT
        } else {
            msg::Operation::TURN_RIGHT
        };
        (c, deg)
    } else if v > 1e-9 {
        (msg::Operation::MOVE, amount(v * period_s * 1000.0))
    } else {
        (msg::Operation::STOP, 0)
    };
    Ok(msg::Operation {
        robot,
        cycle: 0,
        command,
        parameter,
        additional: 0,
        offered: false,
    })
}

/// What the body has heard from its driver since it last sensed.
#[derive(Debug, Default)]
struct Heard {
    /// Per sensor, the newest reading and the cycle of its stamp.
    ir: [Option<(u64, u8)>; SENSOR_COUNT],
    collisions: u32,
    passings: u32,
    /// The newest neighbour list and the cycle of its stamp.
    neighbours: Option<(u64, Vec<u32>)>,
    dropped: u64,
}

impl Heard {
    fn range(&mut self, robot: u32, m: Range, period_ns: u64, r: f64) {
        let k = sensor_of_frame(&m.header.frame_id);
        match (k, k.and_then(|k| reading(k, m.range, r))) {
            (Some(k), Some(v)) => {
                let c = m.header.stamp.cycle(period_ns);
                if self.ir[k].is_none_or(|(old, _)| old <= c) {
                    self.ir[k] = Some((c, v));
                }
            }
            _ => self.malformed(robot, format!("range {m:?}")),
        }
    }

    fn events(&mut self, m: msg::BodyEvents) {
        self.collisions = self.collisions.saturating_add(m.collisions);
        self.passings = self.passings.saturating_add(m.gate_passings);
    }

    fn neighbours(&mut self, m: msg::Neighbours, period_ns: u64) {
        let c = m.header.stamp.cycle(period_ns);
        if self.neighbours.as_ref().is_none_or(|(old, _)| *old <= c) {
            self.neighbours = Some((c, m.robots));
        }
    }

    fn malformed(&mut self, robot: u32, what: impl std::fmt::Display) {
        self.dropped += 1;
        log::warn!("robot {robot}: dropped a malformed message from the driver: {what}");
    }

    /// The cycle of the newest complete reading: every sensor read with that stamp.
    fn complete(&self) -> Option<u64> {
        let c = self.ir[0]?.0;
        self.ir
            .iter()
            .all(|s| s.is_some_and(|(k, _)| k == c))
            .then_some(c)
    }
}

/// The driver's topics that a [`StandardBody`] listens to.
struct Driver {
    robot: u32,
    ir: crate::ros::bus::Subscription<Range>,
    events: crate::ros::bus::Subscription<msg::BodyEvents>,
    neighbours: crate::ros::bus::Subscription<msg::Neighbours>,
    period_ns: u64,
    /// The sensors' distance from the centre, mm.
    sensor_radius: f64,
}

impl Driver {
    /// Takes in one reading, or counts one that did not decode.
    fn ir(&self, heard: &mut Heard, m: ReadResult<(Range, MessageInfo)>) {
        match m {
            Ok((m, _)) => heard.range(self.robot, m, self.period_ns, self.sensor_radius),
            Err(e) => heard.malformed(self.robot, format!("{e:?}")),
        }
    }

    fn events(&self, heard: &mut Heard, m: ReadResult<(msg::BodyEvents, MessageInfo)>) {
        match m {
            Ok((m, _)) => heard.events(m),
            Err(e) => heard.malformed(self.robot, format!("{e:?}")),
        }
    }

    fn neighbours(&self, heard: &mut Heard, m: ReadResult<(msg::Neighbours, MessageInfo)>) {
        match m {
            Ok((m, _)) => heard.neighbours(m, self.period_ns),
            Err(e) => heard.malformed(self.robot, format!("{e:?}")),
        }
    }

    /// Waits for one message and takes it in.
    async fn hear_one(&self, heard: &mut Heard) {
        tokio::select! {
            m = self.ir.async_take() => self.ir(heard, m),
            m = self.events.async_take() => self.events(heard, m),
            m = self.neighbours.async_take() => self.neighbours(heard, m),
        }
    }

    /// Takes in everything that has arrived, without waiting.
    fn hear_all(&self, heard: &mut Heard) {
        while let Some(m) = self.ir.take().transpose() {
            self.ir(heard, m);
        }
        while let Some(m) = self.events.take().transpose() {
            self.events(heard, m);
        }
        while let Some(m) = self.neighbours.take().transpose() {
            self.neighbours(heard, m);
        }
    }
}

/// A robot's body on standard interfaces (module docs).
pub struct StandardBody {
    driver: Driver,
    cmd_vel: crate::ros::bus::Publisher<Twist>,
    heard: Heard,
    /// The robot's own cycle clock, from its first complete reading on.
    clock: Option<tokio::time::Interval>,
    period: Duration,
    /// The last cycle sensed (0: none yet).
    last: u64,
    /// The run's last cycle: the body ends after it.
    cycles: u64,
    /// Epoch selection: neighbours come on reproduction cycles; encounter selection: every cycle.
    encounters: bool,
    /// The motion limits, mm and degrees per cycle.
    max_move: f64,
    max_turn: f64,
    /// The twist of the previous cycle, for Idle.
    previous: Twist,
}

impl StandardBody {
    pub async fn new(
        node: &mut crate::ros::bus::Node,
        robot: u32,
        names: &crate::ros::args::RosArgs,
        cfg: &crate::swarm::config::RunConfig,
    ) -> Result<Self> {
        let (i, e, n, c) = (
            &topic::IR,
            &topic::EVENTS,
            &topic::NEIGHBOURS,
            &topic::CMD_VEL,
        );
        let period = Duration::from_secs_f64(cfg.distributed.period_ms / 1000.0);
        Ok(StandardBody {
            driver: Driver {
                robot,
                ir: node.subscription(i, names.remap(i.name)).await?,
                events: node.subscription(e, names.remap(e.name)).await?,
                neighbours: node.subscription(n, names.remap(n.name)).await?,
                period_ns: period.as_nanos() as u64,
                sensor_radius: cfg.arena.sensor_radius,
            },
            cmd_vel: node.publisher(c, names.remap(c.name)).await?,
            heard: Heard::default(),
            clock: None,
            period,
            last: 0,
            cycles: cfg.cycles,
            encounters: cfg.brain.selection == robot_node::Selection::Encounters,
            max_move: cfg.arena.max_move,
            max_turn: cfg.arena.max_turn,
            previous: Twist::default(),
        })
    }

    /// The perception of the cycle after `self.last`, from what has been heard.
    fn compose(&mut self) -> crate::ros::body::Sensed {
        let newest = self.heard.complete().unwrap_or(0);
        let t = newest.max(self.last + 1).min(self.cycles);
        self.last = t;
        let h = &mut self.heard;
        let perception = Perception {
            ir: h.ir.map(|s| s.map_or(0, |(_, v)| v)),
            collisions: std::mem::take(&mut h.collisions),
            passings: std::mem::take(&mut h.passings),
        };
        let near = match &h.neighbours {
            Some((c, robots)) if *c == t => robots.clone(),
            _ => Vec::new(),
        };
        let (neighbours, heard) = match self.encounters {
            false => (near, Vec::new()),
            true => (Vec::new(), near),
        };
        crate::ros::body::Sensed {
            cycle: t,
            perception,
            neighbours,
            heard,
        }
    }
}

impl crate::ros::body::Body for StandardBody {
    /// The first complete reading starts the robot's clock; from then on, every tick. `None`
    /// after cycle `cycles`.
    async fn sense(&mut self) -> Result<Option<crate::ros::body::Sensed>> {
        if self.last >= self.cycles {
            return Ok(None);
        }
        match &mut self.clock {
            None => {
                while self.heard.complete().is_none() {
                    self.driver.hear_one(&mut self.heard).await;
                }
                let mut clock = tokio::time::interval_at(
                    tokio::time::Instant::now() + self.period,
                    self.period,
                );
                clock.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
                self.clock = Some(clock);
            }
            Some(clock) => loop {
                tokio::select! {
                    _ = clock.tick() => break,
                    _ = self.driver.hear_one(&mut self.heard) => {}
                }
            },
        }
        self.driver.hear_all(&mut self.heard);
        Ok(Some(self.compose()))
    }

    fn act(&mut self, cycle: u64, op: &BehaviourOp, _offered: bool) -> Result<()> {
        let period_s = self.period.as_secs_f64();
        if let Some(t) = twist(op, period_s, self.max_move, self.max_turn) {
            self.previous = t;
        }
        self.cmd_vel
            .publish(self.previous)
            .map_err(|e| anyhow!("publishing cmd_vel of cycle {cycle}: {e:?}"))
    }

    fn dropped(&self) -> u64 {
        self.heard.dropped
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use robot_node::automaton::CommandSet;

    #[test]
    fn readings_go_through_ranges_and_back() {
        let r = 13.0;
        for v in 0..=255u8 {
            let ir = [v; SENSOR_COUNT];
            let ms = ranges(4, &ir, msg::Time::default(), r);
            for (k, m) in ms.iter().enumerate() {
                assert_eq!(sensor_of_frame(&m.header.frame_id), Some(k));
                assert_eq!(reading(k, m.range, r), Some(v), "sensor {}, {m:?}", k + 1);
                assert_eq!(m.radiation_type, Range::INFRARED);
                if m.range.is_finite() {
                    assert!(m.range > m.min_range && m.range < m.max_range, "{m:?}");
                }
            }
        }
        // The metres are the wall's: the arena's own reading of a wall at that distance.
        let m = &ranges(0, &[96; SENSOR_COUNT], msg::Time::default(), r)[1];
        assert!((m.range - 0.050).abs() < 0.001, "{m:?}");
        assert_eq!(reading(1, 0.050, r), Some(96));
        assert_eq!(reading(0, f32::NAN, r), None);
        assert_eq!(reading(0, 0.0, r), Some(255), "closer than the sensor");
        assert_eq!(reading(0, 5.0, r), Some(0), "out of reach");
        assert_eq!(sensor_of_frame("robot_3/ir_8"), None);
        assert_eq!(sensor_of_frame("robot_3/base_link"), None);
    }

    #[test]
    fn the_ir_frames_turn_by_the_sensor_directions() {
        let tf = ir_frames(2);
        assert_eq!(tf.transforms.len(), 14);
        let t = &tf.transforms[7 + 3];
        assert_eq!(
            (t.header.frame_id.as_str(), t.child_frame_id.as_str()),
            ("robot_1/base_link", "robot_1/ir_4")
        );
        // Sensor 4 looks 120° left of the heading.
        let q = t.transform.rotation;
        assert!(
            (2.0 * q.z.atan2(q.w) - 120f64.to_radians()).abs() < 1e-12,
            "{q:?}"
        );
        assert_eq!(sensor_of_frame(&t.child_frame_id), Some(3));
    }

    #[test]
    fn an_operation_goes_through_a_twist_and_back() {
        let p = 0.011;
        for &cmd in BehaviourCmd::ALL {
            for x in [0u8, 1, 3, 4, 9, 10, 11, 255] {
                let op = BehaviourOp::new(cmd, x, 7);
                let Some(t) = twist(&op, p, 4.0, 10.0) else {
                    assert_eq!(cmd, BehaviourCmd::Idle);
                    continue;
                };
                let back = operation_of_twist(2, &t, p).unwrap();
                let (want_cmd, want_x) = match cmd {
                    BehaviourCmd::Move if x > 0 => (msg::Operation::MOVE, x.min(4)),
                    BehaviourCmd::TurnLeft if x > 0 => (msg::Operation::TURN_LEFT, x.min(10)),
                    BehaviourCmd::TurnRight if x > 0 => (msg::Operation::TURN_RIGHT, x.min(10)),
                    // Zero motion is Stop, whatever said it.
                    _ => (msg::Operation::STOP, 0),
                };
                assert_eq!((back.command, back.parameter), (want_cmd, want_x), "{op:?}");
            }
        }
        // SI units: 4 mm in 11 ms, 10° in 11 ms.
        let t = twist(&BehaviourOp::new(BehaviourCmd::Move, 4, 0), p, 4.0, 10.0).unwrap();
        assert!((t.linear.x - 0.004 / p).abs() < 1e-12);
        let t = twist(
            &BehaviourOp::new(BehaviourCmd::TurnRight, 10, 0),
            p,
            4.0,
            10.0,
        )
        .unwrap();
        assert!((t.angular.z + 10f64.to_radians() / p).abs() < 1e-12);
        let mut bad = t;
        bad.angular.z = f64::NAN;
        assert!(operation_of_twist(0, &bad, p).is_err());
        let mut back = Twist::default();
        back.linear.x = -0.2;
        assert_eq!(
            operation_of_twist(0, &back, p).unwrap().command,
            msg::Operation::STOP
        );
    }

    #[test]
    fn a_reading_is_complete_when_every_sensor_has_the_newest_stamp() {
        let period_ns = 11_000_000;
        let mut h = Heard::default();
        let ms = ranges(0, &[10; 7], msg::Time::of_cycle(5, period_ns), 13.0);
        for m in ms.iter().take(6).cloned() {
            h.range(0, m, period_ns, 13.0);
        }
        assert_eq!(h.complete(), None);
        h.range(0, ms[6].clone(), period_ns, 13.0);
        assert_eq!(h.complete(), Some(5));
        // An older reading does not replace a newer one.
        let old = ranges(0, &[99; 7], msg::Time::of_cycle(4, period_ns), 13.0);
        h.range(0, old[0].clone(), period_ns, 13.0);
        assert_eq!(h.ir[0], Some((5, 10)));
        let mut foreign = old[0].clone();
        foreign.header.frame_id = "camera".into();
        h.range(0, foreign, period_ns, 13.0);
        assert_eq!(h.dropped, 1);
    }
}
