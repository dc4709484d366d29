//! Plane geometry of the arena: vectors, segments, robot bodies (squares), sensor cones.
//!
//! Frame: millimetres, origin at the field's lower-left corner, `x` along the long side, `y` up;
//! angles in degrees counter-clockwise from `+x`.

use serde::{Deserialize, Serialize};
use std::ops::{Add, Mul, Sub};

/// Overlaps thinner than this (mm) count as touching, not overlapping.
pub const EPS: f64 = 1e-9;

#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Vec2 {
    pub x: f64,
    pub y: f64,
}

impl Vec2 {
    pub const fn new(x: f64, y: f64) -> Self {
        Vec2 { x, y }
    }
    /// The unit vector at `deg` degrees.
    pub fn from_angle(deg: f64) -> Self {
        let (s, c) = deg.to_radians().sin_cos();
        Vec2 { x: c, y: s }
    }
    #[inline]
    pub fn dot(self, o: Vec2) -> f64 {
        self.x * o.x + self.y * o.y
    }
    /// The z component of the cross product: > 0 when `o` is counter-clockwise of `self`.
    #[inline]
    pub fn cross(self, o: Vec2) -> f64 {
        self.x * o.y - self.y * o.x
    }
    #[inline]
    pub fn len2(self) -> f64 {
        self.dot(self)
    }
    #[inline]
    pub fn len(self) -> f64 {
        self.len2().sqrt()
    }
    /// Rotated by the rotation whose cosine and sine are `c` and `s`.
    #[inline]
    pub fn rotate(self, c: f64, s: f64) -> Vec2 {
        Vec2::new(c * self.x - s * self.y, s * self.x + c * self.y)
    }
}

impl Add for Vec2 {
    type Output = Vec2;
    #[inline]
    fn add(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x + o.x, self.y + o.y)
    }
}
impl Sub for Vec2 {
    type Output = Vec2;
    #[inline]
    fn sub(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x - o.x, self.y - o.y)
    }
}
impl Mul<f64> for Vec2 {
    type Output = Vec2;
    #[inline]
    fn mul(self, k: f64) -> Vec2 {
        Vec2::new(self.x * k, self.y * k)
    }
}

/// A line segment from `a` to `b` (a wall, or an edge of a robot's body).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    pub a: Vec2,
    pub b: Vec2,
}

impl Segment {
    pub const fn new(a: Vec2, b: Vec2) -> Self {
        Segment { a, b }
    }

    /// Squared distance from `p` to the closest point of the segment.
    #[inline]
    pub fn distance2(&self, p: Vec2) -> f64 {
        let d = self.b - self.a;
        let l2 = d.len2();
        let s = if l2 == 0.0 {
            0.0
        } else {
            ((p - self.a).dot(d) / l2).clamp(0.0, 1.0)
        };
        (self.a + d * s - p).len2()
    }
}

/// A robot body: a square of half side `half` centred at `centre`, turned by `heading`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Square {
    pub centre: Vec2,
    /// cos and sin of the heading.
    pub cos: f64,
    pub sin: f64,
    pub half: f64,
}

impl Square {
    pub fn new(centre: Vec2, heading_deg: f64, half: f64) -> Self {
        let (s, c) = heading_deg.to_radians().sin_cos();
        Square {
            centre,
            cos: c,
            sin: s,
            half,
        }
    }

    /// Whether the segment's line leaves the square's centre on its left (the edges of
    /// [`Square::edges`] run counter-clockwise, so this is true for the edges facing `p` when
    /// called with the outside point `p` instead of the centre).
    #[inline]
    pub fn faces(seg: &Segment, p: Vec2) -> bool {
        (seg.b - seg.a).cross(p - seg.a) < 0.0
    }

    /// The four corners, counter-clockwise from front-left.
    pub fn corners(&self) -> [Vec2; 4] {
        let h = self.half;
        [(h, h), (-h, h), (-h, -h), (h, -h)]
            .map(|(x, y)| self.centre + Vec2::new(x, y).rotate(self.cos, self.sin))
    }

    /// The four edges.
    pub fn edges(&self) -> [Segment; 4] {
        let c = self.corners();
        [
            Segment::new(c[0], c[1]),
            Segment::new(c[1], c[2]),
            Segment::new(c[2], c[3]),
            Segment::new(c[3], c[0]),
        ]
    }

    /// `p` in the square's own frame (heading along +x).
    #[inline]
    fn local(&self, p: Vec2) -> Vec2 {
        (p - self.centre).rotate(self.cos, -self.sin)
    }

    /// Whether the segment passes through the square's interior (touching is not overlapping).
    pub fn overlaps_segment(&self, seg: &Segment) -> bool {
        // Liang–Barsky clipping of the segment, in local coordinates, against the open box.
        let h = self.half - EPS;
        let a = self.local(seg.a);
        let d = self.local(seg.b) - a;
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for (p, q) in [
            (-d.x, a.x + h),
            (d.x, h - a.x),
            (-d.y, a.y + h),
            (d.y, h - a.y),
        ] {
            if p == 0.0 {
                if q <= 0.0 {
                    return false;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
                if t0 > t1 {
                    return false;
                }
            }
        }
        true
    }

    /// Whether two squares overlap with positive area (separating axis test).
    pub fn overlaps(&self, o: &Square) -> bool {
        let d = o.centre - self.centre;
        let dist2 = d.len2();
        let reach = self.half + o.half;
        if dist2 >= 2.0 * reach * reach {
            return false; // farther apart than the circumscribed circles
        }
        if dist2 < reach * reach * 0.999_999 {
            return true; // the inscribed circles overlap
        }
        let axes = [
            Vec2::new(self.cos, self.sin),
            Vec2::new(-self.sin, self.cos),
            Vec2::new(o.cos, o.sin),
            Vec2::new(-o.sin, o.cos),
        ];
        let radius = |sq: &Square, u: Vec2| {
            sq.half
                * (u.dot(Vec2::new(sq.cos, sq.sin)).abs() + u.dot(Vec2::new(-sq.sin, sq.cos)).abs())
        };
        axes.iter()
            .all(|&u| d.dot(u).abs() < radius(self, u) + radius(o, u) - EPS)
    }

    /// Whether the whole square lies inside `[0, w] × [0, h]`.
    pub fn inside(&self, w: f64, h: f64) -> bool {
        self.corners()
            .iter()
            .all(|c| c.x >= -EPS && c.x <= w + EPS && c.y >= -EPS && c.y <= h + EPS)
    }
}

/// A sensor cone: apex, and the unit vectors of its right and left boundary rays. Its opening
/// must be below 180°, so that it is the intersection of two half-planes.
#[derive(Clone, Copy, Debug)]
pub struct Cone {
    pub apex: Vec2,
    pub right: Vec2,
    pub left: Vec2,
    /// The unit vector along the cone's axis.
    pub axis: Vec2,
}

impl Cone {
    pub fn new(apex: Vec2, direction_deg: f64, opening_deg: f64) -> Self {
        Cone {
            apex,
            right: Vec2::from_angle(direction_deg - opening_deg / 2.0),
            left: Vec2::from_angle(direction_deg + opening_deg / 2.0),
            axis: Vec2::from_angle(direction_deg),
        }
    }

    /// This cone turned by the rotation with cosine `c` and sine `s` about its apex, moved to
    /// `apex`.
    #[inline]
    pub fn turned(&self, apex: Vec2, c: f64, s: f64) -> Cone {
        Cone {
            apex,
            right: self.right.rotate(c, s),
            left: self.left.rotate(c, s),
            axis: self.axis.rotate(c, s),
        }
    }

    /// The squared distance from the apex to the closest point of `seg` inside the cone
    /// (boundary included), `None` when no point of the segment is inside.
    #[inline]
    pub fn distance2_to(&self, seg: &Segment) -> Option<f64> {
        let a = seg.a - self.apex;
        let d = seg.b - seg.a;
        // A cone narrower than 180° lies in front of its apex: a segment wholly behind (or beside)
        // it cannot meet it (the apex itself is never on an obstacle).
        if self.axis.dot(a) <= 0.0 && self.axis.dot(a + d) <= 0.0 {
            return None;
        }
        // Inside: cross(right, p) >= 0 (left of the right ray) and cross(p, left) >= 0; along the
        // segment p(s) = a + s·d each is f(s) = f0 + s·df >= 0, clipping s ∈ [0, 1].
        let (mut s0, mut s1) = (0.0f64, 1.0f64);
        for (f0, df) in [
            (self.right.cross(a), self.right.cross(d)),
            (a.cross(self.left), d.cross(self.left)),
        ] {
            if f0 < 0.0 && f0 + df < 0.0 {
                return None; // both ends outside this boundary
            }
            if df != 0.0 {
                let r = -f0 / df;
                if df > 0.0 {
                    s0 = s0.max(r);
                } else {
                    s1 = s1.min(r);
                }
            }
        }
        if s0 > s1 {
            return None;
        }
        let l2 = d.len2();
        let s = if l2 == 0.0 {
            s0
        } else {
            (-a.dot(d) / l2).clamp(s0, s1)
        };
        Some((a + d * s).len2())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_segment_overlap_and_touch() {
        let sq = Square::new(Vec2::new(100.0, 100.0), 0.0, 13.0);
        let wall = |x: f64| Segment::new(Vec2::new(x, 0.0), Vec2::new(x, 200.0));
        assert!(sq.overlaps_segment(&wall(112.0)));
        assert!(
            !sq.overlaps_segment(&wall(113.0)),
            "touching is not overlapping"
        );
        assert!(!sq.overlaps_segment(&wall(114.0)));
        // Turned by 45°: the corner reaches 13·√2 ≈ 18.38 mm.
        let d = Square::new(Vec2::new(100.0, 100.0), 45.0, 13.0);
        assert!(d.overlaps_segment(&wall(118.0)));
        assert!(!d.overlaps_segment(&wall(118.5)));
        // A segment ending before the square.
        assert!(!sq.overlaps_segment(&Segment::new(Vec2::new(110.0, 0.0), Vec2::new(110.0, 80.0))));
    }

    #[test]
    fn square_square_overlap() {
        let a = Square::new(Vec2::new(0.0, 0.0), 0.0, 13.0);
        assert!(a.overlaps(&Square::new(Vec2::new(25.9, 0.0), 0.0, 13.0)));
        assert!(!a.overlaps(&Square::new(Vec2::new(26.0, 0.0), 0.0, 13.0)));
        // Diagonal: two axis-aligned squares at (20, 20) overlap, at (26, 26) they touch.
        assert!(a.overlaps(&Square::new(Vec2::new(20.0, 20.0), 0.0, 13.0)));
        assert!(!a.overlaps(&Square::new(Vec2::new(26.0, 26.0), 0.0, 13.0)));
        // A 45° square's corner reaches 18.38 mm: at 31 mm it is clear of the other's side.
        assert!(!a.overlaps(&Square::new(Vec2::new(31.5, 0.0), 45.0, 13.0)));
        assert!(a.overlaps(&Square::new(Vec2::new(31.0, 0.0), 45.0, 13.0)));
    }

    #[test]
    fn cone_distance() {
        let c = Cone::new(Vec2::new(0.0, 0.0), 0.0, 60.0);
        let wall = Segment::new(Vec2::new(50.0, -100.0), Vec2::new(50.0, 100.0));
        assert!((c.distance2_to(&wall).unwrap().sqrt() - 50.0).abs() < 1e-9);
        // Cone looking at +60°: the closest point of the wall inside it is on its right ray (30°).
        let c60 = Cone::new(Vec2::new(0.0, 0.0), 60.0, 60.0);
        let want = 50.0 / 30f64.to_radians().cos();
        assert!((c60.distance2_to(&wall).unwrap().sqrt() - want).abs() < 1e-9);
        // Behind: nothing.
        let back = Cone::new(Vec2::new(0.0, 0.0), 180.0, 60.0);
        assert_eq!(back.distance2_to(&wall), None);
        // Segment entirely outside to the side.
        let side = Segment::new(Vec2::new(10.0, 40.0), Vec2::new(20.0, 60.0));
        assert_eq!(c.distance2_to(&side), None);
    }
}
