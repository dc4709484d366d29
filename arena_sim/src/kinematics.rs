//! Kinematics of the Jasmine IIIp as the arena moves it (docs/MODEL.md D2): the behavioural
//! commands ([`Command`], [`Action`]), the motion each gives, and the pose a motion leads to.
//!
//! ```text
//! Move(X): forward min(X, max_move) mm  |  TurnLeft / TurnRight(X): ±min(X, max_turn)°
//! Stop: no motion                       |  Idle: the motion of the previous cycle
//! ```
//!
//! Whether the robot may take that pose (walls, other robots, crashes) is the world's
//! (`crate::world`).

use crate::geometry::{Square, Vec2};
#[cfg(feature = "workload")]
use rand::Rng;
use serde::{Deserialize, Serialize};

/// Motion commands as the arena understands them (the behavioural commands of the paper).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Command {
    Move,
    TurnLeft,
    TurnRight,
    Stop,
    Idle,
}

/// One robot's operation for one cycle: a command and its parameter X.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Action {
    pub command: Command,
    pub amount: u8,
}

impl Action {
    pub const STOP: Action = Action {
        command: Command::Stop,
        amount: 0,
    };
    pub fn new(command: Command, amount: u8) -> Self {
        Action { command, amount }
    }

    /// A random action like an evolving swarm's, for tests and benchmarks (feature `workload`):
    /// forward with probability 0.6 (so that robots meet walls and each other), else any
    /// command; a random parameter.
    #[cfg(feature = "workload")]
    pub fn random(rng: &mut impl Rng) -> Action {
        const ALL: [Command; 5] = [
            Command::Move,
            Command::TurnLeft,
            Command::TurnRight,
            Command::Stop,
            Command::Idle,
        ];
        let command = if rng.random_bool(0.6) {
            Command::Move
        } else {
            ALL[rng.random_range(0..5)]
        };
        Action::new(command, rng.random())
    }
}

/// Where a robot is: centre in mm, heading in degrees counter-clockwise from +x.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pose {
    pub x: f64,
    pub y: f64,
    pub heading: f64,
}

/// What a robot does in one cycle: nothing, a forward distance (mm) or a turn (degrees,
/// counter-clockwise positive).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) enum Motion {
    None,
    Forward(f64),
    Turn(f64),
}

impl Motion {
    /// The motion of action `a`, the previous cycle's motion being `previous` (Idle repeats
    /// it), with the robot's limits per cycle (`max_move` mm, `max_turn` degrees).
    pub(crate) fn of(a: Action, previous: Motion, max_move: f64, max_turn: f64) -> Motion {
        match a.command {
            Command::Move => Motion::Forward((a.amount as f64).min(max_move)),
            Command::TurnLeft => Motion::Turn((a.amount as f64).min(max_turn)),
            Command::TurnRight => Motion::Turn(-(a.amount as f64).min(max_turn)),
            Command::Stop => Motion::None,
            Command::Idle => previous,
        }
    }

    /// Where this motion takes a robot at `old` (heading cos, sin; a square body of half side
    /// `half` mm), with the body there; `None` when it does not move.
    pub(crate) fn target(self, old: Pose, cos: f64, sin: f64, half: f64) -> Option<(Pose, Square)> {
        match self {
            Motion::None => None,
            Motion::Forward(d) | Motion::Turn(d) if d == 0.0 => None,
            Motion::Forward(d) => {
                let pose = Pose {
                    x: old.x + cos * d,
                    y: old.y + sin * d,
                    heading: old.heading,
                };
                let sq = Square {
                    centre: Vec2::new(pose.x, pose.y),
                    cos,
                    sin,
                    half,
                };
                Some((pose, sq))
            }
            Motion::Turn(t) => {
                let pose = Pose {
                    heading: (old.heading + t).rem_euclid(360.0),
                    ..old
                };
                Some((
                    pose,
                    Square::new(Vec2::new(pose.x, pose.y), pose.heading, half),
                ))
            }
        }
    }
}
