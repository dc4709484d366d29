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

use crate::geometry::{Cone, Segment, Square, Vec2};

/// The number of IR sensors.
pub const SENSOR_COUNT: usize = 7;

/// The most wall segments the sensing takes (the paper's field has 6: the border and the middle
/// wall on either side of the gate); [`ConeSearch::walls_seen`] gets a sensor mask per wall.
pub const MAX_WALLS: usize = 8;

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

/// The indices of the set bits of `mask`, lowest first: a loop over the sensors of a mask that
/// runs once per sensor in it (its branches are then as predictable as the mask).
#[inline]
pub(crate) fn bits(mask: u8) -> impl Iterator<Item = usize> {
    let mut m = mask;
    std::iter::from_fn(move || {
        (m != 0).then(|| {
            let k = m.trailing_zeros() as usize;
            m &= m - 1;
            k
        })
    })
}

/// The cone search of one robot's sensors in a mask (bit `k` for sensor `k + 1`): the squared
/// distance and kind of the closest obstacle per sensor, offered walls first
/// ([`ConeSearch::walls_seen`]), then the robots near enough ([`ConeSearch::robot`]), each only to the
/// cones it could still change; then the readings ([`ConeSearch::readings`]).
///
/// A robot is first bounded by its circumscribed circle (radius `rho` about its centre): a cone
/// whose best so far is nearer than the circle, or that the circle lies wholly outside of
/// (beyond one of its boundary lines, or behind its apex), cannot be changed by it, and a robot
/// no cone can use is passed over without building its edges. These are only shortcuts (each
/// skipped test would have found nothing nearer, with a margin far above rounding), so the
/// readings are the exhaustive search's, bit for bit (the reference in `crate::world`'s tests).
pub(crate) struct ConeSearch<'a> {
    /// The cones of the sensors in `mask`, turned to the robot's pose (apex at its centre).
    cones: [Cone; SENSOR_COUNT],
    /// Per sensor, the squared distance at which a wall still gives a nonzero reading.
    ranges2: &'a [f64; SENSOR_COUNT],
    centre: Vec2,
    mask: u8,
    best: [f64; SENSOR_COUNT],
    kind: [Obstacle; SENSOR_COUNT],
}

impl<'a> ConeSearch<'a> {
    /// The search for a robot at `centre` with heading cos, sin; `cones` are the sensor cones
    /// for heading 0 at the origin, `ranges2` each sensor's squared wall range.
    #[inline(always)]
    pub(crate) fn new(
        cones: &[Cone; SENSOR_COUNT],
        ranges2: &'a [f64; SENSOR_COUNT],
        centre: Vec2,
        cos: f64,
        sin: f64,
        mask: u8,
    ) -> Self {
        let mut search = ConeSearch {
            cones: *cones,
            ranges2,
            centre,
            mask,
            best: [f64::INFINITY; SENSOR_COUNT],
            kind: [Obstacle::Wall; SENSOR_COUNT],
        };
        for k in bits(mask) {
            search.cones[k] = cones[k].turned(centre, cos, sin);
        }
        search
    }

    /// Offers `seg` to the cones of `mask`. `lower` is a lower bound of the squared distance
    /// of every point of `seg` (its unclipped distance): a cone whose best is already closer,
    /// or that cannot see even a wall that far, is skipped without clipping. A robot too far
    /// away to be read still hides a wall behind it (the closest obstacle in the cone decides,
    /// docs/MODEL.md D10): robots are considered as far as walls are seen, and read 0 beyond
    /// their own range.
    #[inline(always)]
    fn see(&mut self, seg: &Segment, lower: f64, what: Obstacle, mask: u8) {
        for k in bits(mask) {
            if lower < self.best[k]
                && lower <= self.ranges2[k]
                && let Some(d) = self.cones[k].distance2_to(seg)
                && d < self.best[k]
            {
                self.best[k] = d;
                self.kind[k] = what;
            }
        }
    }

    /// Offers each wall segment `walls[i]` to the cones of the mask that `seen[i]` names
    /// ([`crate::wall_cells::WallCells::at`]: a superset of the cones that can see it within
    /// range), walls in index order, each with its unclipped distance as the lower bound, so that
    /// the readings are those of every wall offered to every cone.
    #[inline(always)]
    pub(crate) fn walls_seen(&mut self, walls: &[Segment], seen: &[u8; MAX_WALLS]) {
        for (seg, &cones) in walls.iter().zip(seen) {
            let cones = cones & self.mask;
            if cones != 0 {
                self.see(seg, seg.distance2(self.centre), Obstacle::Wall, cones);
            }
        }
    }

    /// The squared distance from the centre beyond which nothing changes a reading any more.
    #[inline(always)]
    pub(crate) fn limit2(&self) -> f64 {
        let mut limit2 = 0.0f64;
        for k in bits(self.mask) {
            limit2 = limit2.max(self.best[k].min(self.ranges2[k]));
        }
        limit2
    }

    /// Offers another robot: its centre `p` relative to this robot's (squared length `dist2`),
    /// its circumscribed radius `rho` (with a margin), and its body, built only when a cone
    /// can use it.
    #[inline(always)]
    pub(crate) fn robot(&mut self, p: Vec2, dist2: f64, rho: f64, body: impl FnOnce() -> Square) {
        // No point of the robot is nearer than `near` (squared: `near2`).
        let near = dist2.sqrt() - rho;
        let near2 = if near > 0.0 { near * near } else { 0.0 };
        let mut cand = 0u8;
        for k in bits(self.mask) {
            let cone = &self.cones[k];
            if near2 < self.best[k]
                && near2 <= self.ranges2[k]
                && cone.axis.dot(p) > -rho
                && cone.right.cross(p) > -rho
                && p.cross(cone.left) > -rho
            {
                cand |= 1 << k;
            }
        }
        if cand == 0 {
            return;
        }
        // Only the edges that face this robot can hold the closest point inside a cone.
        for e in body().edges() {
            if Square::faces(&e, self.centre) {
                self.see(&e, e.distance2(self.centre), Obstacle::Robot, cand);
            }
        }
    }

    /// The readings: `d(x)` of the closest obstacle per sensor of the mask (sensors at `r` mm
    /// from the centre), 0 where a cone holds nothing and for the sensors outside the mask.
    #[inline(always)]
    pub(crate) fn readings(&self, r: f64) -> [u8; SENSOR_COUNT] {
        let mut out = [0u8; SENSOR_COUNT];
        for k in bits(self.mask) {
            if self.best[k].is_finite() {
                out[k] = ir_value(
                    self.best[k].sqrt(),
                    self.kind[k].reflectivity(),
                    SENSORS[k].2,
                    r,
                );
            }
        }
        out
    }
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
