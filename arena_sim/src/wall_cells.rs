//! Per-cell wall visibility (docs/MODEL.md D10): for each cell of a grid over the field, each
//! heading sector and each sensor, the wall segments that the sensor's cone can see at all
//! from a robot centred anywhere in the cell with a heading anywhere in the sector. The sensing
//! search ([`crate::sensors::ConeSearch::walls_seen`]) then clips each cone only against its
//! candidates, instead of every wall against every cone.
//!
//! ```text
//!   cell C (20 mm) ──▶ segment S, clipped to the disc of radius R + ½·diag(C) + 1 mm about C's
//!        ┌──┐           centre (R: the farthest any sensor sees a wall): S'. The directions
//!        │· │ · · · ·▶  from C to S' are those of S' ⊖ C, a convex polygon with 8 corners
//!        └──┘           (S' ends minus C's corners); their arc [lo, hi] is that polygon's.
//! sensor k, sector s:   the cone covers [s·10° + dir_k − open_k/2, (s+1)·10° + dir_k + open_k/2];
//!                       S is a candidate when the two arcs overlap (with MARGIN_DEG, and one
//!                       sector more either side).
//! ```
//!
//! A candidate is only a superset: every (cone, wall) pair left out could not have held a point
//! of the wall within `R + 1 mm` inside the cone, and a wall that far reads 0 (it reads below 1
//! from `R` on, by `1 mm · B / 150 · ln 51` ≥ 2 % at the least). So the readings are the search's
//! over every wall, bit for bit, also for robots exactly on a cell border or a sector border (the
//! cells are closed and widened by [`MARGIN_MM`], the arcs by [`MARGIN_DEG`]); tested against
//! the exhaustive search in `crate::world`'s tests.

use crate::geometry::{Segment, Vec2};
use crate::sensors::{MAX_WALLS, SENSORS};

/// The cell side, mm: the arcs widen by about `cell / distance`, so smaller cells cull more
/// and cost more to build (26 KiB for the paper's field at 20 mm).
pub const CELL_MM: f64 = 20.0;
/// Heading sectors per turn (10° each).
pub const SECTORS: usize = 36;
/// How far beyond the farthest wall range a wall still counts as seen, mm (see the module docs).
const BEYOND_MM: f64 = 1.0;
/// Slack on a cell's extent, mm: far above the rounding of a coordinate of a few metres.
const MARGIN_MM: f64 = 1e-6;
/// Slack on every arc, degrees: far above the rounding of an angle (about 1e-13°).
const MARGIN_DEG: f64 = 1e-6;

/// The table: per cell, per sector, per wall segment (`walls[i]`), the sensors whose cone may
/// see it (bit `k` for sensor `k + 1`, as a sensing mask).
#[derive(Clone, Debug)]
pub struct WallCells {
    cols: usize,
    rows: usize,
    seen: Vec<[u8; MAX_WALLS]>,
}

impl WallCells {
    /// The table for `walls` on a `width` × `height` field, walls seen up to `range` mm.
    pub fn new(walls: &[Segment], width: f64, height: f64, range: f64) -> WallCells {
        assert!(
            walls.len() <= MAX_WALLS,
            "at most {MAX_WALLS} wall segments, got {}",
            walls.len()
        );
        let cols = ((width / CELL_MM).ceil() as usize).max(1);
        let rows = ((height / CELL_MM).ceil() as usize).max(1);
        let mut seen = vec![[0u8; MAX_WALLS]; cols * rows * SECTORS];
        for cy in 0..rows {
            for cx in 0..cols {
                let (x0, y0) = (
                    cx as f64 * CELL_MM - MARGIN_MM,
                    cy as f64 * CELL_MM - MARGIN_MM,
                );
                let side = CELL_MM + 2.0 * MARGIN_MM;
                let corners = [
                    Vec2::new(x0, y0),
                    Vec2::new(x0 + side, y0),
                    Vec2::new(x0, y0 + side),
                    Vec2::new(x0 + side, y0 + side),
                ];
                let centre = Vec2::new(x0 + side / 2.0, y0 + side / 2.0);
                let half_diag = side * std::f64::consts::SQRT_2 / 2.0;
                let cell = &mut seen[(cy * cols + cx) * SECTORS..][..SECTORS];
                for (i, wall) in walls.iter().enumerate() {
                    let Some(arc) = directions(wall, centre, &corners, half_diag, range) else {
                        continue;
                    };
                    for (k, &(dir, open, _)) in SENSORS.iter().enumerate() {
                        for s in arc.sectors(dir, open) {
                            cell[s][i] |= 1 << k;
                        }
                    }
                }
            }
        }
        WallCells { cols, rows, seen }
    }

    /// Per wall, the sensors that may see it from `(x, y)` with heading `heading` (degrees).
    #[inline(always)]
    pub fn at(&self, x: f64, y: f64, heading: f64) -> &[u8; MAX_WALLS] {
        let cx = ((x / CELL_MM) as usize).min(self.cols - 1);
        let cy = ((y / CELL_MM) as usize).min(self.rows - 1);
        let s = ((heading.rem_euclid(360.0) * (SECTORS as f64 / 360.0)) as usize).min(SECTORS - 1);
        &self.seen[(cy * self.cols + cx) * SECTORS + s]
    }
}

/// An arc of directions: its middle and half width, degrees.
#[derive(Clone, Copy, Debug)]
struct Arc {
    mid: f64,
    half: f64,
}

impl Arc {
    /// The heading sectors in which the cone of a sensor looking `dir` degrees from the heading
    /// with opening `open` meets this arc: sector `s` (headings `s·w ..= (s+1)·w`, `w` = 10°)
    /// turns the cone's middle over `(s + ½)·w + dir ± w/2`, so the two arcs meet when
    /// `|(s + ½)·w + dir − mid| ≤ w/2 + open/2 + half` (on the circle). Rounded outwards by a
    /// sector either side: a superset.
    fn sectors(&self, dir: f64, open: f64) -> impl Iterator<Item = usize> {
        let w = 360.0 / SECTORS as f64;
        let reach = w / 2.0 + open / 2.0 + self.half + MARGIN_DEG;
        let (lo, hi) = if 2.0 * reach >= 360.0 {
            (0, SECTORS as i64 - 1)
        } else {
            let centre = (self.mid - dir) / w - 0.5;
            (
                (centre - reach / w).floor() as i64,
                (centre + reach / w).ceil() as i64,
            )
        };
        (lo..=hi).map(|s| s.rem_euclid(SECTORS as i64) as usize)
    }
}

/// The directions from the cell (its `corners`, `centre`, half diagonal) to the points of
/// `wall` within `range` + [`BEYOND_MM`] of some point of the cell; `None` when there are none;
/// the whole turn when the wall may pass through the cell.
fn directions(
    wall: &Segment,
    centre: Vec2,
    corners: &[Vec2; 4],
    half_diag: f64,
    range: f64,
) -> Option<Arc> {
    let reach = range + BEYOND_MM + half_diag;
    // The wall's part within `reach` of the centre: p(t) = a + t·d, |p(t) − centre| ≤ reach.
    let d = wall.b - wall.a;
    let f = wall.a - centre;
    let (qa, qb, qc) = (d.len2(), 2.0 * f.dot(d), f.len2() - reach * reach);
    let (t0, t1) = if qa == 0.0 {
        if qc > 0.0 {
            return None;
        }
        (0.0, 0.0)
    } else {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc < 0.0 {
            return None;
        }
        let r = disc.sqrt();
        let (t0, t1) = ((-qb - r) / (2.0 * qa), (-qb + r) / (2.0 * qa));
        if t1 < 0.0 || t0 > 1.0 {
            return None;
        }
        (t0.max(0.0), t1.min(1.0))
    };
    let near = Segment::new(wall.a + d * t0, wall.a + d * t1);
    if near.distance2(centre) <= (half_diag + MARGIN_MM).powi(2) {
        return Some(Arc {
            mid: 0.0,
            half: 180.0,
        });
    }
    // No point of the cell is on `near`: the polygon near ⊖ cell lies in an open half-plane
    // through the origin, so its corners' angles about the direction to its middle span it.
    let mid = (near.a + near.b) * 0.5 - centre;
    let reference = mid.y.atan2(mid.x).to_degrees();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for end in [near.a, near.b] {
        for c in corners {
            let v = end - *c;
            let a = v.y.atan2(v.x).to_degrees() - reference;
            let a = (a + 180.0).rem_euclid(360.0) - 180.0;
            lo = lo.min(a);
            hi = hi.max(a);
        }
    }
    Some(Arc {
        mid: reference + (lo + hi) / 2.0,
        half: (hi - lo) / 2.0,
    })
}
