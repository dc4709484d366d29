//! The seven infra-red sensors of the Jasmine IIIp (paper Sec. 1, Fig. 2; docs/MODEL.md D10).
//!
//! ```text
//!                    1   (20° cone, B = 0.75: reaches farther)
//!                    2   (60° cone)
//!              3     ▲     7            k = 2..7 look along heading + (k − 2)·60°,
//!                  ┌───┐                each with a 60° cone; together they cover
//!                  │ · │  heading ↑     the full circle. Sensor 1 looks along the
//!                  └───┘                heading with a 20° cone.
//!              4           6
//!                    5
//! ```
//!
//! Each cone's apex is the robot's centre. `x` is the distance from the centre to the closest
//! point of any obstacle (wall segment or another robot's body) inside the cone, and the value is
//! `d(x) = ⌊255 · 51^((R − x·A·B)/150)⌋` clamped to `0..=255`, with `R` the sensor's distance from
//! the centre (13 mm), `A = 1` for walls and `2` for robots (walls reflect IR better), `B = 0.75`
//! for sensor 1 and `1` otherwise; 0 when nothing is inside the cone. The obstacle kind is the
//! closest obstacle's; at equal distance a wall counts. A robot too far away to give a nonzero
//! reading is still the closest obstacle: it reads 0 and hides the wall behind it.

/// The number of IR sensors.
pub const SENSOR_COUNT: usize = 7;

/// Direction (degrees from the heading, counter-clockwise), opening (degrees) and B per sensor.
pub const SENSORS: [(f64, f64, f64); SENSOR_COUNT] = [
    (0.0, 20.0, 0.75),
    (0.0, 60.0, 1.0),
    (60.0, 60.0, 1.0),
    (120.0, 60.0, 1.0),
    (180.0, 60.0, 1.0),
    (240.0, 60.0, 1.0),
    (300.0, 60.0, 1.0),
];

/// What a sensor sees.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Obstacle {
    Wall,
    Robot,
}

impl Obstacle {
    /// A: 1 for walls, 2 for robots.
    pub fn reflectivity(self) -> f64 {
        match self {
            Obstacle::Wall => 1.0,
            Obstacle::Robot => 2.0,
        }
    }
}

/// `d(x)` for an obstacle at `x` mm with factors `a` (A) and `b` (B), sensor at `r` mm.
pub fn ir_value(x: f64, a: f64, b: f64, r: f64) -> u8 {
    // 51^y = e^(y · ln 51); exp is cheaper than powf.
    const LN_51: f64 = 3.931_825_632_724_325_7;
    // The value is positive, so the saturating cast is ⌊·⌋ clamped to 0..=255.
    (255.0 * ((r - x * a * b) / 150.0 * LN_51).exp()) as u8
}

/// The largest distance at which an obstacle still gives a nonzero value: `d(x) ≥ 1` iff
/// `x·A·B ≤ R + 150 · log₅₁ 255`.
pub fn max_range(a: f64, b: f64, r: f64) -> f64 {
    (r + 150.0 * 255f64.ln() / 51f64.ln()) / (a * b)
}

/// What a reading says in metres' worth, for a body that reports ranges (the standard-interface
/// body, `sensor_msgs/Range`): the distance `x` (mm, from the robot's centre) of a wall that gives
/// `value` on a sensor with factor `b` (B) at `r` mm, so that `ir_value(wall_distance(v), 1, b, r)
/// == v` for every `v`. A reading does not say what it sees (a robot at `x` reads like a wall at
/// `2x`), so the distance is the wall's. `None` for the two ends, where a reading names no
/// distance: 0 (nothing within [`max_range`]) and 255 (an obstacle at `r / b` or closer).
/// Between, the geometric middle of the distances that give `value` (`d(x) = value + ½`), far
/// from both ends of the interval (at least 0.07 mm, for `value` = 254), so that a distance
/// passed on in single precision reads back the same.
pub fn wall_distance(value: u8, b: f64, r: f64) -> Option<f64> {
    (1..=254).contains(&value).then(|| {
        // d(x) = 255 · 51^((r − x·b)/150) = value + ½  ⇔  x = (r − 150 · log₅₁((value + ½)/255)) / b
        (r - 150.0 * ((f64::from(value) + 0.5) / 255.0).ln() / 51f64.ln()) / b
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reading_turned_into_a_distance_reads_back_the_same() {
        for (_, _, b) in SENSORS {
            for v in 1..=254u8 {
                let x = wall_distance(v, b, 13.0).unwrap();
                assert_eq!(ir_value(x, 1.0, b, 13.0), v, "value {v}, B = {b}");
                // Through metres in single precision, as a Range message carries it.
                let m = (x / 1000.0) as f32;
                assert_eq!(ir_value(f64::from(m) * 1000.0, 1.0, b, 13.0), v);
                assert!(x > 13.0 / b && x < max_range(1.0, b, 13.0), "{x}");
            }
            assert_eq!(wall_distance(0, b, 13.0), None);
            assert_eq!(wall_distance(255, b, 13.0), None);
        }
        // Farther is weaker.
        assert!(wall_distance(10, 1.0, 13.0) > wall_distance(200, 1.0, 13.0));
    }

    #[test]
    fn values_against_hand_computation() {
        // Computed by hand (Python: floor(255 * 51 ** ((13 - x*A*B) / 150))).
        assert_eq!(ir_value(50.0, 1.0, 0.75, 13.0), 134);
        assert_eq!(ir_value(50.0, 1.0, 1.0, 13.0), 96);
        assert_eq!(ir_value(50.0, 2.0, 0.75, 13.0), 50);
        assert_eq!(ir_value(50.0, 2.0, 1.0, 13.0), 26);
        assert_eq!(ir_value(100.0, 1.0, 1.0, 13.0), 26);
        assert_eq!(ir_value(13.0, 1.0, 1.0, 13.0), 255);
        assert_eq!(ir_value(5.0, 1.0, 1.0, 13.0), 255, "clamped");
        assert_eq!(ir_value(224.0, 1.0, 1.0, 13.0), 1);
        assert_eq!(ir_value(225.0, 1.0, 1.0, 13.0), 0);
        assert!((max_range(1.0, 1.0, 13.0) - 224.4004).abs() < 1e-3);
    }
}
