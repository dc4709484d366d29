//! Typed configuration of the arena, with the paper's values as defaults (Sec. 1 "The
//! Jasmine-IIIp Robot", Sec. 5 "Setup").

use serde::{Deserialize, Serialize};

/// The field: a rectangle with outer walls and, optionally, a wall across its middle with a gate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FieldConfig {
    /// Length of the field along x, mm (paper: 1440).
    pub width: f64,
    /// Length of the field along y, mm (paper: 980).
    pub height: f64,
    /// Whether there is a wall across the field at `wall_x` (paper: yes).
    pub middle_wall: bool,
    /// x of the middle wall, mm (default: the middle, 720).
    pub wall_x: Option<f64>,
    /// Width of the opening in the middle wall, mm (paper: 190; 0 closes the wall).
    pub gate_width: f64,
    /// y of the centre of the gate, mm (default: the middle, 490).
    pub gate_y: Option<f64>,
}

impl Default for FieldConfig {
    fn default() -> Self {
        FieldConfig {
            width: 1440.0,
            height: 980.0,
            middle_wall: true,
            wall_x: None,
            gate_width: 190.0,
            gate_y: None,
        }
    }
}

impl FieldConfig {
    pub fn wall_x(&self) -> f64 {
        self.wall_x.unwrap_or(self.width / 2.0)
    }
    pub fn gate_y(&self) -> f64 {
        self.gate_y.unwrap_or(self.height / 2.0)
    }
    /// The paper's field scaled by `k` in both directions (same layout, `k²` times the area),
    /// so that `30 · k²` robots run at the paper's density.
    pub fn scaled(k: f64) -> Self {
        let d = FieldConfig::default();
        FieldConfig {
            width: d.width * k,
            height: d.height * k,
            gate_width: d.gate_width * k,
            ..d
        }
    }
}

/// What a crash does to the heading (Sec. 1: "turning it by a random angle").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum CrashHeading {
    /// A uniformly random new heading (the paper).
    #[default]
    Random,
    /// The heading before the crash is kept (a variant for testing the model's sensitivity).
    Keep,
}

/// The robot and its world model (Jasmine IIIp, Sec. 1; docs/MODEL.md D2, D10, D11).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArenaConfig {
    pub field: FieldConfig,
    /// Side of the square robot body, mm (Jasmine IIIp: 26).
    pub robot_size: f64,
    /// R: distance of the IR sensors from the robot's centre, mm (13 for the 26 mm body).
    pub sensor_radius: f64,
    /// Largest forward motion per cycle, mm (paper: 4).
    pub max_move: f64,
    /// Largest turn per cycle, degrees (paper: 10).
    pub max_turn: f64,
    /// Radius around the last position in which a crashed robot is put back, mm (paper: 4).
    pub crash_radius: f64,
    /// Random places tried before a crashed robot stays where it was.
    pub crash_tries: u32,
    /// The heading a crashed robot is put back with.
    pub crash_heading: CrashHeading,
    /// Number of nearest robots reported on reproduction cycles (paper: 7).
    pub neighbours: usize,
}

impl Default for ArenaConfig {
    fn default() -> Self {
        ArenaConfig {
            field: FieldConfig::default(),
            robot_size: 26.0,
            sensor_radius: 13.0,
            max_move: 4.0,
            max_turn: 10.0,
            crash_radius: 4.0,
            crash_tries: 100,
            crash_heading: CrashHeading::Random,
            neighbours: 7,
        }
    }
}

/// The largest field side, mm (what bounds the neighbour grid's memory).
pub const MAX_FIELD_MM: f64 = 100_000.0;

/// A configuration value outside its allowed range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{field} = {value} is out of range (allowed: {allowed})")]
pub struct ConfigError {
    pub field: &'static str,
    pub value: String,
    pub allowed: String,
}

impl ArenaConfig {
    /// Checks every field against its allowed range; the error names the first that is not.
    // Long: one flat list of independent field checks, each field's rule in one place.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let f = &self.field;
        let check = |ok: bool, field: &'static str, value: f64, allowed: String| {
            if ok {
                Ok(())
            } else {
                Err(ConfigError {
                    field,
                    value: value.to_string(),
                    allowed,
                })
            }
        };
        let pos = |v: f64| v.is_finite() && v > 0.0;
        // The neighbour grid has a cell per ~0.2 × 0.2 m of field: 100 m × 100 m is 250,000
        // cells (a few MB); 10 km, the old limit, asked for 85 GB before the first cycle.
        check(
            pos(f.width) && f.width <= MAX_FIELD_MM,
            "field.width",
            f.width,
            "> 0 and <= 100000 mm (100 m)".into(),
        )?;
        check(
            pos(f.height) && f.height <= MAX_FIELD_MM,
            "field.height",
            f.height,
            "> 0 and <= 100000 mm (100 m)".into(),
        )?;
        let wx = f.wall_x();
        check(
            wx.is_finite() && wx > 0.0 && wx < f.width,
            "field.wall_x",
            wx,
            format!("0 < wall_x < {} mm", f.width),
        )?;
        check(
            f.gate_width.is_finite() && f.gate_width >= 0.0 && f.gate_width <= f.height,
            "field.gate_width",
            f.gate_width,
            format!("0..={} mm", f.height),
        )?;
        let gy = f.gate_y();
        check(
            gy.is_finite() && gy >= 0.0 && gy <= f.height,
            "field.gate_y",
            gy,
            format!("0..={} mm", f.height),
        )?;
        check(
            pos(self.robot_size) && self.robot_size < f.width.min(f.height),
            "robot_size",
            self.robot_size,
            "> 0 and smaller than the field".into(),
        )?;
        check(
            self.sensor_radius.is_finite() && self.sensor_radius >= 0.0,
            "sensor_radius",
            self.sensor_radius,
            ">= 0 mm".into(),
        )?;
        check(
            self.max_move.is_finite() && self.max_move >= 0.0 && self.max_move <= self.robot_size,
            "max_move",
            self.max_move,
            format!("0..={} mm (the robot size)", self.robot_size),
        )?;
        check(
            self.max_turn.is_finite() && (0.0..=180.0).contains(&self.max_turn),
            "max_turn",
            self.max_turn,
            "0..=180 degrees".into(),
        )?;
        check(
            self.crash_radius.is_finite() && self.crash_radius >= 0.0,
            "crash_radius",
            self.crash_radius,
            ">= 0 mm".into(),
        )?;
        check(
            (1..=100_000).contains(&self.crash_tries),
            "crash_tries",
            self.crash_tries as f64,
            "1..=100000".into(),
        )?;
        check(
            self.neighbours <= 1000,
            "neighbours",
            self.neighbours as f64,
            "0..=1000".into(),
        )
    }
}
