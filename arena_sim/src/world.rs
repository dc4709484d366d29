//! The Jasmine IIIp world: robot bodies on the field, their motion, collisions, gate passings
//! and sensor readings.
//!
//! [`World::step`] applies one [`Action`] per robot, in robot-id order, each robot's motion
//! checked against the walls and against the robots as they are at that moment (so collisions
//! are resolved one robot at a time), and then returns every robot's [`Report`]: the events of
//! this step and the perception for the next cycle. Per robot and step:
//!
//! ```text
//! motion := Move(X): forward min(X, max_move) | TurnLeft/TurnRight(X): ±min(X, max_turn)
//!         | Stop: none | Idle: the motion of the previous step
//! if the moved body would overlap a wall or a robot: crash (count it for the mover only);
//!    put the robot at a random free place within crash_radius of its last position with a
//!    random heading, trying crash_tries places, else leave it where it was
//! side := Left / Right when the whole body is on that side of the middle wall (else unchanged)
//! gate passing: the side changed by a motion (from fully on one side to fully on the other,
//!    which the wall allows only through the opening); a change by a crash relocation is not
//!    a passing
//! ```
//!
//! The side is a hysteresis: a robot whose body straddles the wall line (in the opening) keeps
//! the side it came from, so it must move its centre by at least a body's width
//! (`robot_size · (|cos| + |sin|) ≥ 26 mm`) to pass, and circling on the wall line is not a
//! stream of passings.
//!
//! How a command becomes a motion and a motion a pose is `crate::kinematics`; the cone search
//! that turns the world into readings is `crate::sensors`.
//!
//! A uniform grid over the field (cells wider than any robot-robot interaction) keeps the cost of
//! a step linear in the number of robots at fixed density.

use crate::config::{ArenaConfig, FieldConfig};
use crate::geometry::{Cone, Segment, Square, Vec2};
use crate::kinematics::{Action, Motion, Pose};
use crate::sensors::{ConeSearch, SENSOR_COUNT, SENSORS, max_range};
use crate::wall_cells::WallCells;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The arena's generator for run `seed`: ChaCha8 on stream 0 (robots use streams `id + 1`).
pub fn arena_rng(seed: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(0);
    rng
}

/// Up to this many robots (the bits of a `u64`), [`World::near`] scans them all instead of the
/// grid's cells, whose loops of varying length no branch predictor learns: at the paper's 30
/// robots the scan took 6 % off `evoswarm bench run` (min of 4 alternating runs). More robots go
/// through the grid, which keeps a query's cost independent of N at a fixed density.
const SCAN_MAX: usize = 64;

/// Slack (mm) added wherever a shortcut decides that a robot is too far to matter (the half side
/// of a scanned query square, a body's circumscribed radius in sensing): far above the rounding
/// of positions of at most a few metres (about 1e-12 mm), far below anything a reading resolves.
const MARGIN: f64 = 1e-6;

/// The mask of all seven sensors for [`World::sense_masked`].
pub const ALL_SENSORS: u8 = 0x7f;

/// A robot's body and its counters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Body {
    pub pose: Pose,
    /// cos and sin of the heading, kept with the pose.
    cos: f64,
    sin: f64,
    motion: Motion,
    /// Crashes since the start.
    pub collisions: u64,
    /// Gate passings since the start.
    pub passings: u64,
    /// Distance driven forward since the start, mm (successful moves only).
    pub travelled: f64,
    /// The side of the middle wall the whole body was on last (`None` before it first was).
    side: Option<Side>,
}

/// A side of the middle wall.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
enum Side {
    Left,
    Right,
}

/// What one robot experienced in a step, and what its sensors read afterwards.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Report {
    /// IR sensors 1..7 (index 0 is sensor 1), each 0..=255.
    pub ir: [u8; 7],
    pub collided: bool,
    pub passed: bool,
}

/// Why a scene cannot be set up.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SceneError {
    #[error(
        "robot {robot}: x = {x}, y = {y} is not a finite position, or heading = {heading} is not finite"
    )]
    NotFinite {
        robot: usize,
        x: f64,
        y: f64,
        heading: f64,
    },
    #[error(
        "robot {robot} at ({x}, {y}) does not fit inside the field (0..{width} × 0..{height} mm, robots are {size} mm wide)"
    )]
    Outside {
        robot: usize,
        x: f64,
        y: f64,
        width: f64,
        height: f64,
        size: f64,
    },
    #[error(
        "robot {robot} at ({x}, {y}) overlaps the middle wall at x = {wall_x} mm (gate: y = {gate_lo}..{gate_hi} mm)"
    )]
    OnWall {
        robot: usize,
        x: f64,
        y: f64,
        wall_x: f64,
        gate_lo: f64,
        gate_hi: f64,
    },
    #[error("robot {robot} overlaps robot {other}")]
    Overlap { robot: usize, other: usize },
    #[error(
        "could not place robot {robot} at a free random position after {tries} tries: the field is too crowded for {robots} robots"
    )]
    Crowded {
        robot: usize,
        tries: u32,
        robots: usize,
    },
    #[error("invalid arena configuration: {0}")]
    Config(#[from] crate::config::ConfigError),
    #[error("a world state that does not fit the configuration: {0}")]
    State(String),
}

/// Uniform grid of robot ids over the field.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Grid {
    cell: f64,
    cols: usize,
    rows: usize,
    cells: Vec<Vec<u32>>,
    of: Vec<usize>,
}

impl Grid {
    fn new(field: &FieldConfig, cell: f64) -> Self {
        let cols = ((field.width / cell).ceil() as usize).max(1);
        let rows = ((field.height / cell).ceil() as usize).max(1);
        Grid {
            cell,
            cols,
            rows,
            cells: vec![Vec::new(); cols * rows],
            of: Vec::new(),
        }
    }
    fn coords(&self, p: Vec2) -> (usize, usize) {
        // `as` truncates and saturates (negative → 0): the floor for the field's coordinates.
        let cx = ((p.x / self.cell) as usize).min(self.cols - 1);
        let cy = ((p.y / self.cell) as usize).min(self.rows - 1);
        (cx, cy)
    }
    fn index(&self, p: Vec2) -> usize {
        let (cx, cy) = self.coords(p);
        cy * self.cols + cx
    }
    fn insert(&mut self, id: usize, p: Vec2) {
        let c = self.index(p);
        self.cells[c].push(id as u32);
        self.of.push(c);
    }
    fn moved(&mut self, id: usize, p: Vec2) {
        let c = self.index(p);
        let old = self.of[id];
        if c != old {
            let v = &mut self.cells[old];
            let k = v
                .iter()
                .position(|&x| x as usize == id)
                .expect("in its cell");
            v.swap_remove(k);
            self.cells[c].push(id as u32);
            self.of[id] = c;
        }
    }
    /// The `k` ids other than `me` whose `centre` is nearest to `c` (ties: lower id first),
    /// nearest first: rings of cells around `c`, outwards until no farther ring can hold a
    /// nearer one.
    fn nearest(&self, me: u32, c: Vec2, k: usize, centre: impl Fn(u32) -> Vec2) -> Vec<u32> {
        if k == 0 {
            return Vec::new();
        }
        let mut found: Vec<(f64, u32)> = Vec::new();
        let (cx, cy) = self.coords(c);
        let max_ring = self.cols.max(self.rows);
        let by_distance = |a: &(f64, u32), b: &(f64, u32)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
        for ring in 0..=max_ring {
            let (x0, x1) = (cx as isize - ring as isize, cx as isize + ring as isize);
            let (y0, y1) = (cy as isize - ring as isize, cy as isize + ring as isize);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let on_ring = x == x0 || x == x1 || y == y0 || y == y1;
                    let inside =
                        x >= 0 && y >= 0 && (x as usize) < self.cols && (y as usize) < self.rows;
                    if !on_ring || !inside {
                        continue;
                    }
                    for &j in &self.cells[y as usize * self.cols + x as usize] {
                        if j != me {
                            found.push(((centre(j) - c).len2(), j));
                        }
                    }
                }
            }
            // Every robot in a farther ring is at least `ring · cell` away.
            if found.len() >= k {
                found.sort_by(by_distance);
                let limit = ring as f64 * self.cell;
                if found[k - 1].0 <= limit * limit {
                    break;
                }
            }
        }
        found.sort_by(by_distance);
        found.truncate(k);
        found.into_iter().map(|(_, j)| j).collect()
    }

    /// Calls `f` for every robot in the cells overlapping the square of half side `r` around `p`.
    fn near(&self, p: Vec2, r: f64, mut f: impl FnMut(usize)) {
        let (x0, y0) = self.coords(Vec2::new(p.x - r, p.y - r));
        let (x1, y1) = self.coords(Vec2::new(p.x + r, p.y + r));
        for cy in y0..=y1 {
            for cx in x0..=x1 {
                for &id in &self.cells[cy * self.cols + cx] {
                    f(id as usize);
                }
            }
        }
    }
}

/// What changes in a [`World`] from step to step, as plain data: the bodies, the neighbour
/// grid (kept as it is, so that the order in which a query meets robots stays the same), the
/// arena's generator at its position and the last reports. With the configuration it gives
/// the world back exactly ([`World::restore`]); a checkpoint holds it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorldState {
    bodies: Vec<Body>,
    grid: Grid,
    rng: ChaCha8Rng,
    reports: Vec<Report>,
}

/// The simulated world (see the module docs).
#[derive(Clone, Debug)]
pub struct World {
    cfg: ArenaConfig,
    /// Middle-wall segments (the outer walls are the field boundary).
    walls: Vec<Segment>,
    /// All wall segments including the outer ones, for the sensors.
    sensed_walls: Vec<Segment>,
    bodies: Vec<Body>,
    grid: Grid,
    rng: ChaCha8Rng,
    reports: Vec<Report>,
    /// Half of the robot's side, mm.
    half: f64,
    /// Largest wall distance any sensor sees.
    wall_range: f64,
    /// The sensor cones for heading 0 at the origin (turned and moved per robot).
    cones: [Cone; 7],
    /// Per sensor, the square of the largest distance at which a wall still reads nonzero:
    /// beyond it nothing is read, and nothing nearer than a wall hides anything.
    wall_ranges2: [f64; SENSOR_COUNT],
    /// Which walls each sensor can see from where ([`WallCells`]), shared by the world's clones.
    wall_cells: std::sync::Arc<WallCells>,
}

impl World {
    fn empty(cfg: &ArenaConfig, seed: u64) -> Result<World, SceneError> {
        cfg.validate()?;
        let f = &cfg.field;
        let (w, h) = (f.width, f.height);
        let mut walls = Vec::new();
        if f.middle_wall {
            let x = f.wall_x();
            let (lo, hi) = (
                f.gate_y() - f.gate_width / 2.0,
                f.gate_y() + f.gate_width / 2.0,
            );
            if lo > 0.0 {
                walls.push(Segment::new(Vec2::new(x, 0.0), Vec2::new(x, lo.min(h))));
            }
            if hi < h {
                walls.push(Segment::new(Vec2::new(x, hi.max(0.0)), Vec2::new(x, h)));
            }
        }
        let corners = [
            Vec2::new(0.0, 0.0),
            Vec2::new(w, 0.0),
            Vec2::new(w, h),
            Vec2::new(0.0, h),
        ];
        let mut sensed_walls: Vec<Segment> = (0..4)
            .map(|i| Segment::new(corners[i], corners[(i + 1) % 4]))
            .collect();
        sensed_walls.extend(&walls);
        let half = cfg.robot_size / 2.0;
        let r = cfg.sensor_radius;
        let wall_range = max_range(1.0, 0.75, r);
        let robot_range = max_range(2.0, 0.75, r);
        // Cells wider than any robot-robot interaction: sensing (range + body diagonal) and
        // collisions (two diagonals + one motion + the crash radius).
        let cell = (robot_range + half * 2f64.sqrt())
            .max(cfg.robot_size * 2f64.sqrt() + cfg.max_move + cfg.crash_radius)
            .max(1.0);
        let cones = SENSORS.map(|(dir, open, _)| Cone::new(Vec2::default(), dir, open));
        let wall_ranges2 = SENSORS.map(|(_, _, b)| max_range(1.0, b, r).powi(2));
        let wall_cells = std::sync::Arc::new(WallCells::new(&sensed_walls, w, h, wall_range));
        Ok(World {
            cones,
            wall_ranges2,
            wall_cells,
            grid: Grid::new(f, cell),
            cfg: cfg.clone(),
            walls,
            sensed_walls,
            bodies: Vec::new(),
            rng: arena_rng(seed),
            reports: Vec::new(),
            half,
            wall_range,
        })
    }

    fn add(&mut self, pose: Pose) {
        let id = self.bodies.len();
        let (sin, cos) = pose.heading.to_radians().sin_cos();
        let side = self.side_of(&pose, cos, sin);
        self.bodies.push(Body {
            pose,
            cos,
            sin,
            motion: Motion::None,
            collisions: 0,
            passings: 0,
            travelled: 0.0,
            side,
        });
        self.grid.insert(id, Vec2::new(pose.x, pose.y));
    }

    fn finish_setup(mut self) -> World {
        self.reports = vec![Report::default(); self.bodies.len()];
        for i in 0..self.bodies.len() {
            self.reports[i].ir = self.sense(i);
        }
        self
    }

    /// This world's state now ([`WorldState`]).
    pub fn snapshot(&self) -> WorldState {
        WorldState {
            bodies: self.bodies.clone(),
            grid: self.grid.clone(),
            rng: self.rng.clone(),
            reports: self.reports.clone(),
        }
    }

    /// The world of `cfg` in `state`, exactly as [`World::snapshot`] saw it. A state that
    /// does not fit the configuration (another field, robot count or grid) is refused.
    pub fn restore(cfg: &ArenaConfig, state: WorldState) -> Result<World, SceneError> {
        let mut w = World::empty(cfg, 0)?;
        let n = state.bodies.len();
        let fits = state.reports.len() == n
            && state.grid.of.len() == n
            && (state.grid.cols, state.grid.rows) == (w.grid.cols, w.grid.rows)
            && state.grid.cell == w.grid.cell
            && state.grid.cells.len() == w.grid.cells.len()
            && state.grid.of.iter().all(|&c| c < w.grid.cells.len())
            && state
                .grid
                .cells
                .iter()
                .flatten()
                .all(|&id| (id as usize) < n);
        if !fits {
            return Err(SceneError::State(format!(
                "{n} bodies in a {}x{} grid do not fit this arena's {}x{} grid",
                state.grid.cols, state.grid.rows, w.grid.cols, w.grid.rows
            )));
        }
        w.bodies = state.bodies;
        w.grid = state.grid;
        w.rng = state.rng;
        w.reports = state.reports;
        Ok(w)
    }

    /// `n` robots at uniformly random free positions with uniformly random headings, drawn from
    /// the arena's generator for `seed` (Sec. 5).
    pub fn random(cfg: &ArenaConfig, n: usize, seed: u64) -> Result<World, SceneError> {
        let mut w = World::empty(cfg, seed)?;
        let tries = 100_000;
        for robot in 0..n {
            let mut placed = false;
            for _ in 0..tries {
                let pose = Pose {
                    x: w.rng.random::<f64>() * cfg.field.width,
                    y: w.rng.random::<f64>() * cfg.field.height,
                    heading: w.rng.random::<f64>() * 360.0,
                };
                if w.is_free(usize::MAX, &pose) {
                    w.add(pose);
                    placed = true;
                    break;
                }
            }
            if !placed {
                return Err(SceneError::Crowded {
                    robot,
                    tries,
                    robots: n,
                });
            }
        }
        Ok(w.finish_setup())
    }

    /// Robots at given poses; rejects poses outside the field, on the wall or overlapping.
    /// `seed` drives the crash relocations.
    pub fn from_poses(cfg: &ArenaConfig, poses: &[Pose], seed: u64) -> Result<World, SceneError> {
        let mut w = World::empty(cfg, seed)?;
        for (robot, p) in poses.iter().enumerate() {
            if !(p.x.is_finite() && p.y.is_finite() && p.heading.is_finite()) {
                return Err(SceneError::NotFinite {
                    robot,
                    x: p.x,
                    y: p.y,
                    heading: p.heading,
                });
            }
            let pose = Pose {
                heading: p.heading.rem_euclid(360.0),
                ..*p
            };
            let sq = w.square(&pose);
            let f = &cfg.field;
            if !sq.inside(f.width, f.height) {
                return Err(SceneError::Outside {
                    robot,
                    x: p.x,
                    y: p.y,
                    width: f.width,
                    height: f.height,
                    size: cfg.robot_size,
                });
            }
            if w.walls.iter().any(|s| sq.overlaps_segment(s)) {
                return Err(SceneError::OnWall {
                    robot,
                    x: p.x,
                    y: p.y,
                    wall_x: f.wall_x(),
                    gate_lo: f.gate_y() - f.gate_width / 2.0,
                    gate_hi: f.gate_y() + f.gate_width / 2.0,
                });
            }
            for (other, b) in w.bodies.iter().enumerate() {
                if sq.overlaps(&w.square(&b.pose)) {
                    return Err(SceneError::Overlap { robot, other });
                }
            }
            w.add(pose);
        }
        Ok(w.finish_setup())
    }

    pub fn config(&self) -> &ArenaConfig {
        &self.cfg
    }
    pub fn len(&self) -> usize {
        self.bodies.len()
    }
    pub fn is_empty(&self) -> bool {
        self.bodies.is_empty()
    }
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }
    pub fn pose(&self, i: usize) -> Pose {
        self.bodies[i].pose
    }
    /// The reports of the last step (after construction: the first perception, no events).
    pub fn reports(&self) -> &[Report] {
        &self.reports
    }

    fn square(&self, p: &Pose) -> Square {
        Square::new(Vec2::new(p.x, p.y), p.heading, self.half)
    }

    /// Robot `j`'s body, from its cached heading.
    #[inline]
    fn body_square(&self, j: usize) -> Square {
        let b = &self.bodies[j];
        Square {
            centre: Vec2::new(b.pose.x, b.pose.y),
            cos: b.cos,
            sin: b.sin,
            half: self.half,
        }
    }

    /// Whether robot `id` (or a new robot, `usize::MAX`) fits at `pose`.
    fn is_free(&self, id: usize, pose: &Pose) -> bool {
        self.fits(id, &self.square(pose))
    }

    /// Whether robot `id` (or a new robot, `usize::MAX`) fits as the body `sq`.
    fn fits(&self, id: usize, sq: &Square) -> bool {
        let f = &self.cfg.field;
        let c = sq.centre;
        let diag = self.half * std::f64::consts::SQRT_2;
        let clear_of_border =
            c.x >= diag && c.y >= diag && c.x <= f.width - diag && c.y <= f.height - diag;
        if !clear_of_border && !sq.inside(f.width, f.height) {
            return false;
        }
        let near_middle = f.middle_wall && (c.x - f.wall_x()).abs() < diag;
        if near_middle && self.walls.iter().any(|s| sq.overlaps_segment(s)) {
            return false;
        }
        let mut free = true;
        self.near(c, 2.0 * diag, |j| {
            if free && j != id && sq.overlaps(&self.body_square(j)) {
                free = false;
            }
        });
        free
    }

    /// Calls `f` for every robot whose centre lies within the square of half side `r` around
    /// `p`, and maybe for others (the callers test each robot's distance themselves, so which
    /// superset they are given never changes an answer). Up to [`SCAN_MAX`] robots are all
    /// tested, without a branch, into a bit set ([`MARGIN`] added to `r`), then visited in
    /// id order; more go through the grid's cells.
    #[inline]
    fn near(&self, p: Vec2, r: f64, mut f: impl FnMut(usize)) {
        if self.bodies.len() > SCAN_MAX {
            return self.grid.near(p, r, f);
        }
        let r = r + MARGIN;
        let mut found = 0u64;
        for (j, b) in self.bodies.iter().enumerate() {
            let inside = ((b.pose.x - p.x).abs() <= r) & ((b.pose.y - p.y).abs() <= r);
            found |= (inside as u64) << j;
        }
        while found != 0 {
            let j = found.trailing_zeros() as usize;
            found &= found - 1;
            f(j);
        }
    }

    /// The seven IR values of robot `i` in the current world.
    pub fn sense(&self, i: usize) -> [u8; 7] {
        self.sense_masked(i, ALL_SENSORS)
    }

    /// The IR values of robot `i` for the sensors in `mask` (bit `k` for sensor `k + 1`); the
    /// others read 0. Each value is the same as [`World::sense`] gives.
    ///
    /// Walls first, then robots, each obstacle offered to a cone only when it could still be
    /// the closest thing in it. A robot is first bounded by its circumscribed circle (radius
    /// `half·√2` about its centre): a cone whose best so far is nearer than the circle, or that
    /// the circle lies wholly outside of (beyond one of its boundary lines, or behind its
    /// apex), cannot be changed by it, and a robot no cone can use is passed over without
    /// building its edges. These are only shortcuts (each skipped test would have found
    /// nothing nearer, with a margin far above rounding), so the readings are the exhaustive
    /// search's, bit for bit (the reference in the tests).
    pub fn sense_masked(&self, i: usize, mask: u8) -> [u8; 7] {
        let mask = mask & ALL_SENSORS;
        if mask == 0 {
            return [0; 7];
        }
        let b = &self.bodies[i];
        let c = Vec2::new(b.pose.x, b.pose.y);
        let mut search = ConeSearch::new(&self.cones, &self.wall_ranges2, c, b.cos, b.sin, mask);
        let seen = self.wall_cells.at(c.x, c.y, b.pose.heading);
        search.walls_seen(&self.sensed_walls, seen);
        let diag = self.half * std::f64::consts::SQRT_2;
        // The circumscribed circle with a margin far above the rounding of any distance here.
        let rho = diag + MARGIN;
        // Beyond this distance from the centre nothing changes any reading of `mask`.
        let reach = (self.wall_range + diag).min(search.limit2().sqrt() + rho);
        self.near(c, reach, |j| {
            if j == i {
                return;
            }
            let o = &self.bodies[j];
            let p = Vec2::new(o.pose.x, o.pose.y) - c;
            let dist2 = p.len2();
            if dist2 <= reach * reach {
                search.robot(p, dist2, rho, || self.body_square(j));
            }
        });
        search.readings(self.cfg.sensor_radius)
    }

    /// The ids of the `k` robots nearest to robot `i` by centre distance (ties: lower id first),
    /// nearest first.
    pub fn neighbours(&self, i: usize, k: usize) -> Vec<u32> {
        let k = k.min(self.bodies.len().saturating_sub(1));
        let centre = |j: u32| {
            let p = self.bodies[j as usize].pose;
            Vec2::new(p.x, p.y)
        };
        let c = centre(i as u32);
        if self.bodies.len() > SCAN_MAX {
            return self.grid.nearest(i as u32, c, k, centre);
        }
        if k == 0 {
            return Vec::new();
        }
        // A few robots: all of them, the k first by (distance, id) picked out, then sorted.
        // The order is total, so this is the grid's answer.
        let mut found: Vec<(f64, u32)> = (0..self.bodies.len() as u32)
            .filter(|&j| j != i as u32)
            .map(|j| ((centre(j) - c).len2(), j))
            .collect();
        let by_distance = |a: &(f64, u32), b: &(f64, u32)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
        if k < found.len() {
            found.select_nth_unstable_by(k - 1, by_distance);
            found.truncate(k);
        }
        found.sort_unstable_by(by_distance);
        found.into_iter().map(|(_, j)| j).collect()
    }

    /// Applies one action per robot (robot-id order) and returns every robot's report; robots
    /// beyond `actions.len()` stop.
    pub fn step(&mut self, actions: &[Action]) -> &[Report] {
        self.step_masked(actions, |_| ALL_SENSORS)
    }

    /// Like [`World::step`], but robot `i`'s report holds only the sensors in `mask(i)` (the
    /// others read 0): for callers that know which sensors a robot will read.
    pub fn step_masked(&mut self, actions: &[Action], mask: impl Fn(usize) -> u8) -> &[Report] {
        let (max_move, max_turn) = (self.cfg.max_move, self.cfg.max_turn);
        for i in 0..self.bodies.len() {
            let a = actions.get(i).copied().unwrap_or(Action::STOP);
            let motion = Motion::of(a, self.bodies[i].motion, max_move, max_turn);
            self.bodies[i].motion = motion;
            let old = self.bodies[i].pose;
            let (cos, sin) = (self.bodies[i].cos, self.bodies[i].sin);
            let target = motion.target(old, cos, sin, self.half);
            let mut report = Report::default();
            if let Some((target, sq)) = target {
                // The body takes the heading's cos and sin from the square that was checked.
                let (new, sq) = if self.fits(i, &sq) {
                    if let Motion::Forward(d) = motion {
                        self.bodies[i].travelled += d;
                    }
                    (target, sq)
                } else {
                    report.collided = true;
                    self.bodies[i].collisions += 1;
                    self.relocate(i, old).unwrap_or((old, self.body_square(i)))
                };
                let side = self.side_of(&new, sq.cos, sq.sin);
                let body = &mut self.bodies[i];
                if let Some(side) = side {
                    report.passed =
                        !report.collided && body.side.is_some_and(|before| before != side);
                    body.side = Some(side);
                }
                body.passings += report.passed as u64;
                (body.cos, body.sin) = (sq.cos, sq.sin);
                body.pose = new;
                self.grid.moved(i, Vec2::new(new.x, new.y));
            }
            self.reports[i] = report;
        }
        for i in 0..self.bodies.len() {
            self.reports[i].ir = self.sense_masked(i, mask(i));
        }
        &self.reports
    }

    /// A random free pose within `crash_radius` of `old` with a random heading (or the old one,
    /// `crash_heading = keep`), with its body; `None` when no try was free. The same draws are
    /// made either way.
    fn relocate(&mut self, i: usize, old: Pose) -> Option<(Pose, Square)> {
        for _ in 0..self.cfg.crash_tries {
            let r = self.cfg.crash_radius * self.rng.random::<f64>().sqrt();
            let u = Vec2::from_angle(self.rng.random::<f64>() * 360.0);
            let turn = self.rng.random::<f64>() * 360.0;
            let heading = match self.cfg.crash_heading {
                crate::config::CrashHeading::Random => turn,
                crate::config::CrashHeading::Keep => old.heading,
            };
            let pose = Pose {
                x: old.x + u.x * r,
                y: old.y + u.y * r,
                heading,
            };
            let sq = self.square(&pose);
            if self.fits(i, &sq) {
                return Some((pose, sq));
            }
        }
        None
    }

    /// The side of the middle wall that the whole body at `p` (heading cos, sin) is on, `None`
    /// when it straddles the wall line or the field has no gate to pass.
    fn side_of(&self, p: &Pose, cos: f64, sin: f64) -> Option<Side> {
        let f = &self.cfg.field;
        if !f.middle_wall || f.gate_width <= 0.0 {
            return None;
        }
        // Half the extent of the rotated square along x.
        let reach = self.half * (cos.abs() + sin.abs());
        let x = f.wall_x();
        if p.x + reach < x {
            Some(Side::Left)
        } else if p.x - reach > x {
            Some(Side::Right)
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::{Obstacle, ir_value};
    use proptest::prelude::*;
    use rand::Rng;

    /// `n` robots at random on the paper's field after `steps` steps of random actions (so that
    /// headings and crash relocations vary), and the action generator (stream `stream`) for more.
    fn moved_world(n: usize, seed: u64, steps: usize, stream: u64) -> (World, ChaCha8Rng) {
        let mut w = World::random(&ArenaConfig::default(), n, seed).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_add(stream));
        for _ in 0..steps {
            let a: Vec<Action> = (0..n).map(|_| Action::random(&mut rng)).collect();
            w.step(&a);
        }
        (w, rng)
    }

    /// [`World::sense_masked`] as first written: every wall and every robot within the wall
    /// range tried on every cone of the mask. The readings the shortcuts must keep.
    fn sense_exhaustive(w: &World, i: usize, mask: u8) -> [u8; 7] {
        let mut out = [0u8; 7];
        let b = &w.bodies[i];
        let c = Vec2::new(b.pose.x, b.pose.y);
        let cones = w.cones.map(|k| k.turned(c, b.cos, b.sin));
        let mut best = [f64::INFINITY; 7];
        let mut kind = [Obstacle::Wall; 7];
        let mut see = |seg: &Segment, lower: f64, what: Obstacle| {
            for k in 0..SENSOR_COUNT {
                if mask & (1 << k) != 0
                    && lower < best[k]
                    && lower <= w.wall_ranges2[k]
                    && let Some(d) = cones[k].distance2_to(seg)
                    && d < best[k]
                {
                    best[k] = d;
                    kind[k] = what;
                }
            }
        };
        for seg in &w.sensed_walls {
            let lower = seg.distance2(c);
            if lower <= w.wall_range * w.wall_range {
                see(seg, lower, Obstacle::Wall);
            }
        }
        let reach = w.wall_range + w.half * std::f64::consts::SQRT_2;
        w.grid.near(c, reach, |j| {
            let o = &w.bodies[j];
            if j == i || (Vec2::new(o.pose.x, o.pose.y) - c).len2() > reach * reach {
                return;
            }
            for e in w.body_square(j).edges() {
                if Square::faces(&e, c) {
                    see(&e, e.distance2(c), Obstacle::Robot);
                }
            }
        });
        for k in 0..SENSOR_COUNT {
            if best[k].is_finite() {
                let r = w.cfg.sensor_radius;
                out[k] = ir_value(best[k].sqrt(), kind[k].reflectivity(), SENSORS[k].2, r);
            }
        }
        out
    }

    proptest! {
        /// The k nearest robots of the scan (up to 64 robots) are those of the grid's rings.
        #[test]
        fn the_scanned_neighbours_are_the_grids(seed: u64, n in 2usize..=64, k in 0usize..12, steps in 0usize..30) {
            let (w, _) = moved_world(n, seed, steps, 3);
            for i in 0..n {
                let kk = k.min(n - 1);
                let centre = |j: u32| Vec2::new(w.bodies[j as usize].pose.x, w.bodies[j as usize].pose.y);
                let grid = w.grid.nearest(i as u32, centre(i as u32), kk, centre);
                prop_assert_eq!(w.neighbours(i, k), grid, "robot {}", i);
            }
        }
    }

    /// [`World::fits`] as a search over every robot and every wall.
    fn fits_exhaustive(w: &World, id: usize, sq: &Square) -> bool {
        let f = &w.cfg.field;
        sq.inside(f.width, f.height)
            && !w.walls.iter().any(|s| sq.overlaps_segment(s))
            && (0..w.bodies.len()).all(|j| j == id || !sq.overlaps(&w.body_square(j)))
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]
        /// Whether a body fits, through the scan (up to 64 robots) or the grid (more), is what
        /// a search over every robot and wall says: bodies moved and turned a little from every
        /// robot's pose, where collisions are likely.
        #[test]
        fn fits_is_what_the_exhaustive_search_says(seed: u64, n in 2usize..200, steps in 0usize..40) {
            let (w, mut rng) = moved_world(n, seed, steps, 2);
            for i in 0..n {
                // On another robot's centre: a collision, whatever the world (it was a chance
                // that some of the random tries below collide, and a sparse world once had none).
                let other = w.square(&w.bodies[(i + 1) % n].pose);
                prop_assert!(!w.fits(i, &other) && !fits_exhaustive(&w, i, &other), "robot {}", i);
                for _ in 0..8 {
                    let p = w.bodies[i].pose;
                    let pose = Pose {
                        x: p.x + rng.random_range(-30.0..30.0),
                        y: p.y + rng.random_range(-30.0..30.0),
                        heading: rng.random_range(0.0..360.0),
                    };
                    let sq = w.square(&pose);
                    let fits = w.fits(i, &sq);
                    prop_assert_eq!(fits, fits_exhaustive(&w, i, &sq), "robot {} at {:?}", i, pose);
                }
            }
        }
        /// Issue 31: robots centred exactly on the borders of the wall-visibility cells (and a
        /// rounding step either side), heading exactly along the sector borders, near every
        /// wall and corner and in the gate: the per-cell wall candidates leave no reading changed.
        #[test]
        fn wall_cells_read_what_the_exhaustive_search_reads_on_their_borders(
            seed: u64,
            cells in proptest::collection::vec((0u32..72, 0u32..49, 0u32..36, 0u8..3, 0u8..3), 1..12),
        ) {
            use crate::wall_cells::{CELL_MM, SECTORS};
            let cfg = ArenaConfig::default();
            let nudge = |v: f64, k: u8| match k {
                0 => v,
                1 => v.next_up(),
                _ => v.next_down(),
            };
            let mut poses: Vec<Pose> = Vec::new();
            for &(cx, cy, s, kx, kh) in &cells {
                let pose = Pose {
                    x: nudge(f64::from(cx) * CELL_MM, kx),
                    y: nudge(f64::from(cy) * CELL_MM, kx),
                    heading: nudge(f64::from(s) * 360.0 / SECTORS as f64, kh).max(0.0),
                };
                let w = World::from_poses(&cfg, &[pose], seed);
                let clear = poses.iter().all(|p| (p.x - pose.x).hypot(p.y - pose.y) > 40.0);
                if w.is_ok() && clear {
                    poses.push(pose);
                }
            }
            prop_assume!(!poses.is_empty());
            let w = World::from_poses(&cfg, &poses, seed).unwrap();
            for (i, pose) in poses.iter().enumerate() {
                prop_assert_eq!(
                    w.sense_masked(i, ALL_SENSORS),
                    sense_exhaustive(&w, i, ALL_SENSORS),
                    "robot {} at {:?}", i, pose
                );
            }
        }
        /// Worlds from sparse to crowded (robots touching, in corners, at the gate), after
        /// random motion so that headings and crash relocations vary; every robot, every mask.
        #[test]
        fn shortcut_sensing_reads_what_the_exhaustive_search_reads(
            seed: u64,
            n in 2usize..200,
            steps in 0usize..60,
        ) {
            let (w, mut rng) = moved_world(n, seed, steps, 1);
            for i in 0..n {
                for mask in [ALL_SENSORS, 1, 2, 0b101_0100, rng.random::<u8>() & ALL_SENSORS] {
                    prop_assert_eq!(
                        w.sense_masked(i, mask),
                        sense_exhaustive(&w, i, mask),
                        "robot {} mask {:#b}", i, mask
                    );
                }
            }
        }
    }
}
