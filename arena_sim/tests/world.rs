//! The Jasmine world against hand-computed cases and its invariants.

use arena_sim::*;
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn open_field() -> ArenaConfig {
    ArenaConfig {
        field: FieldConfig {
            width: 5000.0,
            height: 5000.0,
            middle_wall: false,
            ..FieldConfig::default()
        },
        ..ArenaConfig::default()
    }
}

fn pose(x: f64, y: f64, heading: f64) -> Pose {
    Pose { x, y, heading }
}

fn world(cfg: &ArenaConfig, poses: &[Pose]) -> World {
    World::from_poses(cfg, poses, 1).expect("valid scene")
}

#[test]
fn nothing_in_range_reads_zero() {
    let w = world(&open_field(), &[pose(2500.0, 2500.0, 17.0)]);
    assert_eq!(w.reports()[0].ir, [0; 7]);
}

#[test]
fn facing_a_wall_at_50_mm() {
    // Right wall of the open field at x = 5000; the robot's centre 50 mm from it.
    let w = world(&open_field(), &[pose(4950.0, 2500.0, 0.0)]);
    // Sensor 1: ⌊255·51^((13 − 50·0.75)/150)⌋ = 134; sensor 2: ⌊255·51^((13 − 50)/150)⌋ = 96;
    // sensors 3 and 7 (cones 30°..90°, −90°..−30°) meet the wall first on their edge at 30°:
    // x = 50 / cos 30° = 57.74 → 78. Sensors 4..6 look away.
    assert_eq!(w.reports()[0].ir, [134, 96, 78, 0, 0, 0, 78]);
}

#[test]
fn every_sensor_sees_a_wall_straight_ahead() {
    // Turn the robot so that sensor k looks straight at the wall: heading = −(k − 2)·60°.
    for k in 2..=7usize {
        let heading = -((k - 2) as f64) * 60.0;
        let w = world(&open_field(), &[pose(4950.0, 2500.0, heading)]);
        assert_eq!(w.reports()[0].ir[k - 1], 96, "sensor {k}");
    }
    // At 100 mm: sensor 1 reads 50, sensor 2 reads 26.
    let w = world(&open_field(), &[pose(4900.0, 2500.0, 0.0)]);
    assert_eq!(&w.reports()[0].ir[..2], &[50, 26]);
}

#[test]
fn a_robot_ahead_reflects_half_as_well() {
    // Robot 1's near side 50 mm ahead of robot 0's centre: A = 2.
    // Sensor 1: ⌊255·51^((13 − 50·2·0.75)/150)⌋ = 50; sensor 2: ⌊255·51^((13 − 100)/150)⌋ = 26.
    // Robot 1's body spans ±14.6° from robot 0: outside the 30°..90° cones of sensors 3 and 7.
    let w = world(
        &open_field(),
        &[pose(2500.0, 2500.0, 0.0), pose(2563.0, 2500.0, 0.0)],
    );
    assert_eq!(w.reports()[0].ir, [50, 26, 0, 0, 0, 0, 0]);
    // And robot 1 sees robot 0 behind it with sensor 5.
    assert_eq!(w.reports()[1].ir, [0, 0, 0, 0, 26, 0, 0]);
}

#[test]
fn cone_edges_are_sharp() {
    // Robot facing the middle wall 100 mm away, below the lower end of its upper part at
    // (720, 585). At y = 528 that end is at atan(57/100) = 29.7°, just inside sensor 2's cone
    // (±30°): x = √(100² + 57²) = 115.1 mm → 17. At y = 527 it is at 30.1°: just outside.
    let cfg = ArenaConfig::default();
    let inside = world(&cfg, &[pose(620.0, 528.0, 0.0)]);
    assert_eq!(inside.reports()[0].ir[1], 17);
    let outside = world(&cfg, &[pose(620.0, 527.0, 0.0)]);
    assert_eq!(outside.reports()[0].ir[1], 0);
}

#[test]
fn the_gate_opening_is_seen_through() {
    // In front of the gate, 100 mm from the wall line: sensors 1 and 2 look through the 190 mm
    // opening; sensors 3 and 7 see the ends of the wall pieces at √(100² + 95²) = 137.9 mm → 9.
    let w = world(&ArenaConfig::default(), &[pose(620.0, 490.0, 0.0)]);
    assert_eq!(w.reports()[0].ir, [0, 0, 9, 0, 0, 0, 9]);
    // Beside the gate the same sensors see the wall.
    let w = world(&ArenaConfig::default(), &[pose(620.0, 200.0, 0.0)]);
    assert_eq!(&w.reports()[0].ir[..2], &[50, 26]);
}

#[test]
fn kinematics_follow_the_paper() {
    let mut w = world(&open_field(), &[pose(2500.0, 2500.0, 0.0)]);
    w.step(&[Action::new(Command::Move, 10)]);
    let p = w.pose(0);
    assert!(
        (p.x - 2504.0).abs() < 1e-9 && (p.y - 2500.0).abs() < 1e-9,
        "Move(10) drives 4 mm: {p:?}"
    );
    w.step(&[Action::new(Command::TurnLeft, 90)]);
    assert!(
        (w.pose(0).heading - 10.0).abs() < 1e-9,
        "TurnLeft(90) turns 10°"
    );
    w.step(&[Action::new(Command::Idle, 0)]);
    assert!(
        (w.pose(0).heading - 20.0).abs() < 1e-9,
        "Idle repeats the turn"
    );
    w.step(&[Action::new(Command::TurnRight, 3)]);
    assert!((w.pose(0).heading - 17.0).abs() < 1e-9);
    let before = w.pose(0);
    w.step(&[Action::new(Command::Stop, 200)]);
    assert_eq!(w.pose(0), before, "Stop stays");
    w.step(&[Action::new(Command::Idle, 0)]);
    assert_eq!(w.pose(0), before, "Idle after Stop stays");
    w.step(&[Action::new(Command::Move, 2)]);
    w.step(&[Action::new(Command::Idle, 0)]);
    let moved = (w.pose(0).x - before.x).hypot(w.pose(0).y - before.y);
    assert!(
        (moved - 4.0).abs() < 1e-9,
        "Move(2) then Idle: 2 + 2 mm, got {moved}"
    );
    assert_eq!(w.bodies()[0].collisions, 0);
}

#[test]
fn driving_into_a_wall_crashes_once_per_attempt_and_never_overlaps() {
    // 2 mm from the right wall, facing it.
    let mut w = world(&open_field(), &[pose(5000.0 - 15.0, 2500.0, 0.0)]);
    let r = w.step(&[Action::new(Command::Move, 4)])[0];
    assert!(r.collided);
    assert_eq!(w.bodies()[0].collisions, 1);
    // Keep pushing forward whatever the heading the crashes leave it with: every step adds at
    // most one crash, and the body never enters the wall.
    let mut crashes = 1;
    for _ in 0..200 {
        crashes += w.step(&[Action::new(Command::Move, 4)])[0].collided as u64;
        let p = w.pose(0);
        assert!(p.x <= 5000.0 - 13.0 + 1e-9, "never inside the wall: {p:?}");
        assert_eq!(w.bodies()[0].collisions, crashes, "one crash per attempt");
    }
}

#[test]
fn crash_relocation_stays_within_the_radius() {
    let mut w = world(&open_field(), &[pose(5000.0 - 15.0, 2500.0, 0.0)]);
    let mut crashes = 0;
    for _ in 0..50 {
        let before = w.pose(0);
        let r = w.step(&[Action::new(Command::Move, 4)])[0];
        crashes += r.collided as u64;
        let after = w.pose(0);
        let d = (after.x - before.x).hypot(after.y - before.y);
        if r.collided {
            assert!(d <= 4.0 + 1e-9, "relocated {d} mm");
        }
        // Turn back towards the wall (turning beside it can crash too: the corners swing).
        let turn = (360.0 - after.heading) % 360.0;
        for _ in 0..(turn / 10.0) as usize {
            crashes += w.step(&[Action::new(Command::TurnLeft, 10)])[0].collided as u64;
        }
    }
    assert_eq!(
        w.bodies()[0].collisions,
        crashes,
        "one crash per crashing attempt"
    );
    assert!(
        crashes >= 10,
        "turned back to the wall, it crashes again: {crashes}"
    );
}

#[test]
fn driving_through_the_gate_counts_each_traversal() {
    let cfg = ArenaConfig::default();
    let mut w = world(&cfg, &[pose(700.0, 490.0, 0.0)]);
    for _ in 0..10 {
        w.step(&[Action::new(Command::Move, 4)]);
    }
    assert_eq!(w.bodies()[0].passings, 1);
    assert!(w.pose(0).x > 720.0);
    for _ in 0..18 {
        w.step(&[Action::new(Command::TurnLeft, 10)]);
    }
    for _ in 0..10 {
        w.step(&[Action::new(Command::Move, 4)]);
    }
    assert_eq!(w.bodies()[0].passings, 2, "back through the gate");
    assert!(w.pose(0).x < 720.0);
    assert_eq!(w.bodies()[0].collisions, 0);
}

#[test]
fn driving_into_the_wall_beside_the_gate_counts_no_passing() {
    let mut w = world(&ArenaConfig::default(), &[pose(700.0, 200.0, 0.0)]);
    let mut crashed = false;
    for _ in 0..30 {
        crashed |= w.step(&[Action::new(Command::Move, 4)])[0].collided;
        assert!(w.pose(0).x < 720.0);
    }
    assert!(crashed);
    assert_eq!(w.bodies()[0].passings, 0);
}

#[test]
fn scenes_with_bad_robots_are_rejected_with_names() {
    let cfg = ArenaConfig::default();
    let e = World::from_poses(
        &cfg,
        &[pose(100.0, 100.0, 0.0), pose(1500.0, 100.0, 0.0)],
        0,
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .starts_with("robot 1 at (1500, 100) does not fit inside the field"),
        "{e}"
    );
    let e = World::from_poses(&cfg, &[pose(100.0, 100.0, 0.0), pose(110.0, 100.0, 0.0)], 0)
        .unwrap_err();
    assert_eq!(e.to_string(), "robot 1 overlaps robot 0");
    let e = World::from_poses(&cfg, &[pose(715.0, 100.0, 0.0)], 0).unwrap_err();
    assert!(
        e.to_string()
            .contains("robot 0 at (715, 100) overlaps the middle wall"),
        "{e}"
    );
    // In the gate itself is fine.
    assert!(World::from_poses(&cfg, &[pose(720.0, 490.0, 0.0)], 0).is_ok());
}

#[test]
fn neighbours_are_the_nearest_with_ties_by_id() {
    let cfg = open_field();
    // Robot 0 at the centre; robots 1..=4 at 100 mm on the axes (all tied), 5 at 50 mm.
    let poses = [
        pose(2500.0, 2500.0, 0.0),
        pose(2600.0, 2500.0, 0.0),
        pose(2500.0, 2600.0, 0.0),
        pose(2400.0, 2500.0, 0.0),
        pose(2500.0, 2400.0, 0.0),
        pose(2550.0, 2530.0, 0.0),
        pose(4000.0, 4000.0, 0.0),
    ];
    let w = world(&cfg, &poses);
    assert_eq!(w.neighbours(0, 3), vec![5, 1, 2]);
    assert_eq!(w.neighbours(0, 10), vec![5, 1, 2, 3, 4, 6]);
    assert_eq!(w.neighbours(6, 1), vec![1]);
}

#[test]
fn neighbours_match_brute_force_on_random_worlds() {
    let cfg = ArenaConfig {
        field: FieldConfig::scaled(4.0),
        ..ArenaConfig::default()
    };
    let w = World::random(&cfg, 480, 5).unwrap();
    for i in (0..480).step_by(37) {
        let p = w.pose(i);
        let mut all: Vec<(f64, u32)> = (0..480)
            .filter(|&j| j != i)
            .map(|j| {
                let q = w.pose(j);
                ((q.x - p.x).powi(2) + (q.y - p.y).powi(2), j as u32)
            })
            .collect();
        all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let want: Vec<u32> = all.iter().take(7).map(|x| x.1).collect();
        assert_eq!(w.neighbours(i, 7), want, "robot {i}");
    }
}

fn random_actions(rng: &mut ChaCha8Rng, n: usize) -> Vec<Action> {
    (0..n).map(|_| Action::random(rng)).collect()
}

fn assert_valid(w: &World) {
    let cfg = w.config();
    let half = cfg.robot_size / 2.0;
    for (i, b) in w.bodies().iter().enumerate() {
        let sq = geometry::Square::new(
            geometry::Vec2::new(b.pose.x, b.pose.y),
            b.pose.heading,
            half,
        );
        assert!(
            sq.inside(cfg.field.width, cfg.field.height),
            "robot {i} outside: {:?}",
            b.pose
        );
        let x = cfg.field.wall_x();
        let gate = (cfg.field.gate_y() - cfg.field.gate_width / 2.0)
            ..=(cfg.field.gate_y() + cfg.field.gate_width / 2.0);
        for seg in [
            geometry::Segment::new(
                geometry::Vec2::new(x, 0.0),
                geometry::Vec2::new(x, *gate.start()),
            ),
            geometry::Segment::new(
                geometry::Vec2::new(x, *gate.end()),
                geometry::Vec2::new(x, cfg.field.height),
            ),
        ] {
            assert!(
                !sq.overlaps_segment(&seg),
                "robot {i} on the wall: {:?}",
                b.pose
            );
        }
        for (j, o) in w.bodies().iter().enumerate().skip(i + 1) {
            let so = geometry::Square::new(
                geometry::Vec2::new(o.pose.x, o.pose.y),
                o.pose.heading,
                half,
            );
            assert!(!sq.overlaps(&so), "robots {i} and {j} overlap");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]
    #[test]
    fn no_overlaps_and_everyone_inside_after_random_operations(seed: u64, steps in 50usize..400) {
        let mut w = World::random(&ArenaConfig::default(), 30, seed).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xabcdef);
        assert_valid(&w);
        for _ in 0..steps {
            let a = random_actions(&mut rng, 30);
            w.step(&a);
            assert_valid(&w);
        }
    }
}

#[test]
fn crowded_robots_never_overlap() {
    // 200 robots on the paper's field: collisions are frequent.
    let mut w = World::random(&ArenaConfig::default(), 200, 3).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for _ in 0..300 {
        let a = random_actions(&mut rng, 200);
        w.step(&a);
    }
    assert_valid(&w);
    assert!(w.bodies().iter().map(|b| b.collisions).sum::<u64>() > 100);
}

fn run(seed: u64, cycles: usize) -> Vec<(Pose, u64, u64, [u8; 7])> {
    let mut w = World::random(&ArenaConfig::default(), 30, seed).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    for _ in 0..cycles {
        let a = random_actions(&mut rng, 30);
        w.step(&a);
    }
    w.bodies()
        .iter()
        .zip(w.reports())
        .map(|(b, r)| (b.pose, b.collisions, b.passings, r.ir))
        .collect()
}

#[test]
fn same_seed_same_world_after_10000_cycles() {
    let a = run(7, 10_000);
    assert_eq!(a, run(7, 10_000));
    assert_ne!(a, run(8, 10_000));
    assert!(
        a.iter().map(|r| r.1).sum::<u64>() > 0,
        "collisions happened"
    );
}

#[test]
fn crash_heading_keep_keeps_the_heading() {
    let cfg = ArenaConfig {
        crash_heading: CrashHeading::Keep,
        ..open_field()
    };
    let mut w = world(&cfg, &[pose(5000.0 - 15.0, 2500.0, 0.0)]);
    let mut crashes = 0;
    for _ in 0..20 {
        crashes += w.step(&[Action::new(Command::Move, 4)])[0].collided as u64;
        assert_eq!(w.pose(0).heading, 0.0, "the heading survives every crash");
    }
    // Still facing the wall after each crash, it keeps crashing (a relocation up to 4 mm back
    // can spare the next push).
    assert!(crashes >= 10, "{crashes} crashes");
    assert_eq!(w.bodies()[0].collisions, crashes);
}

#[test]
fn every_sensor_sees_a_robot_straight_ahead() {
    // Robot 1's near side 50 mm from robot 0's centre, along sensor k's axis: A = 2, B = 1
    // gives ⌊255·51^((13 − 100)/150)⌋ = 26 (and 50 for sensor 1, B = 0.75, when k = 2).
    for k in 2..=7usize {
        let dir = ((k - 2) as f64 * 60.0).to_radians();
        let (x, y) = (2500.0 + 63.0 * dir.cos(), 2500.0 + 63.0 * dir.sin());
        let heading = ((k - 2) as f64) * 60.0;
        let w = world(
            &open_field(),
            &[pose(2500.0, 2500.0, 0.0), pose(x, y, heading)],
        );
        let ir = w.reports()[0].ir;
        assert_eq!(ir[k - 1], 26, "sensor {k}: {ir:?}");
        assert_eq!(
            ir[0],
            if k == 2 { 50 } else { 0 },
            "sensor 1 with the robot at sensor {k}"
        );
    }
}

/// The side of the middle wall at `wall` that all four corners of the 26 mm body are on: −1,
/// +1, or 0 when the body straddles the line. Written from the corners, independently of the
/// world.
fn side_of(p: Pose, wall: f64) -> i32 {
    let (s, c) = p.heading.to_radians().sin_cos();
    let xs = [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)]
        .map(|(a, b)| p.x + 13.0 * (a * c - b * s));
    if xs.iter().all(|&x| x < wall) {
        -1
    } else if xs.iter().all(|&x| x > wall) {
        1
    } else {
        0
    }
}

fn side(p: Pose) -> i32 {
    side_of(p, 720.0)
}

#[test]
fn a_robot_circling_on_the_gate_line_scores_one_passing_per_traversal() {
    // Move(m), TurnLeft(10) alternately: a circle of circumference 36·m around the gate's centre.
    for (m, laps) in [(2u8, 5), (4, 5)] {
        let r = 36.0 * m as f64 / std::f64::consts::TAU;
        let mut w = world(&ArenaConfig::default(), &[pose(720.0, 490.0 - r, 0.0)]);
        let (mut crossings, mut traversals, mut last) = (0, 0, side(w.pose(0)));
        for _ in 0..laps * 36 {
            for a in [
                Action::new(Command::Move, m),
                Action::new(Command::TurnLeft, 10),
            ] {
                let before = w.pose(0);
                w.step(&[a]);
                let now = w.pose(0);
                crossings += ((before.x < 720.0) != (now.x < 720.0)) as u64;
                let s = side(now);
                if s != 0 {
                    traversals += (last != 0 && s != last) as u64;
                    last = s;
                }
            }
        }
        let b = &w.bodies()[0];
        assert_eq!(b.collisions, 0);
        // The centre crosses the wall line twice per lap either way.
        assert!(
            crossings >= 2 * laps as u64 - 1,
            "m = {m}: {crossings} crossings"
        );
        assert_eq!(b.passings, traversals, "m = {m}");
        if m == 2 {
            // A circle of radius 11.5 mm never takes the body off the line: no passing at all.
            assert_eq!(b.passings, 0);
        } else {
            // Radius 23 mm: the body is fully on each side once per lap.
            assert!(b.passings >= 2 * laps as u64 - 1, "{}", b.passings);
        }
    }
}

#[test]
fn a_crash_relocation_is_never_a_passing() {
    // Robots crowded around the gate, driving at random: every step in which a crash moved a
    // robot from one side to the other counts no passing, and such steps do happen.
    // A narrow field, 120 × 300 mm, whose middle wall at x = 60 has a 190 mm gate: the robots
    // stay crowded around the wall line.
    let cfg = ArenaConfig {
        field: FieldConfig {
            width: 120.0,
            height: 300.0,
            ..FieldConfig::default()
        },
        ..ArenaConfig::default()
    };
    let poses: Vec<Pose> = (0..15)
        .map(|k| {
            pose(
                20.0 + 40.0 * (k % 3) as f64,
                80.0 + 30.0 * (k / 3) as f64,
                0.0,
            )
        })
        .collect();
    let mut w = world(&cfg, &poses);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let side = |p: Pose| side_of(p, 60.0);
    let mut last: Vec<i32> = (0..poses.len()).map(|i| side(w.pose(i))).collect();
    let (mut crash_changes, mut passings) = (0, 0);
    for _ in 0..20_000 {
        let actions = random_actions(&mut rng, poses.len());
        let reports = w.step(&actions).to_vec();
        for (i, r) in reports.iter().enumerate() {
            let s = side(w.pose(i));
            let changed = s != 0 && last[i] != 0 && s != last[i];
            if s != 0 {
                last[i] = s;
            }
            if r.collided {
                assert!(!r.passed, "robot {i} crashed and passed");
                crash_changes += changed as u64;
            } else {
                assert_eq!(r.passed, changed, "robot {i}");
                passings += r.passed as u64;
            }
        }
    }
    assert!(
        crash_changes > 0,
        "no crash moved a robot across: the test shows nothing"
    );
    assert!(passings > 0);
}

#[test]
fn a_robot_between_a_sensor_and_a_wall_hides_the_wall() {
    // Robot 0 faces the right wall of the open field at 200 mm (sensor 1 alone would read
    // ⌊255·51^((13 − 200·0.75)/150)⌋ = 7, sensor 2 ⌊255·51^((13 − 200)/150)⌋ = 1). Robot 1
    // stands 140 mm ahead: too far to give a reading (sensor 1 reads robots up to 149.6 mm from
    // the centre, sensor 2 up to 112.2 mm; its near side is at 127 mm: sensor 1 reads
    // ⌊255·51^((13 − 127·2·0.75)/150)⌋ = 2, sensor 2 reads 0).
    let alone = world(&open_field(), &[pose(4800.0, 2500.0, 0.0)]);
    assert_eq!(alone.reports()[0].ir[0], 7);
    assert_eq!(alone.reports()[0].ir[1], 1);
    let w = world(
        &open_field(),
        &[pose(4800.0, 2500.0, 0.0), pose(4940.0, 2500.0, 0.0)],
    );
    let ir = w.reports()[0].ir;
    assert_eq!(ir[0], 2, "sensor 1 reads the robot, not the wall: {ir:?}");
    assert_eq!(
        ir[1], 0,
        "sensor 2: the robot is the closest obstacle: {ir:?}"
    );
    // Farther than any robot reading (near side at 160 mm): both read 0.
    let w = world(
        &open_field(),
        &[pose(4800.0, 2500.0, 0.0), pose(4973.0, 2500.0, 0.0)],
    );
    assert_eq!(w.reports()[0].ir[..2], [0, 0]);
}

#[test]
fn a_restored_world_steps_on_exactly_as_the_original() {
    let cfg = ArenaConfig::default();
    let mut a = World::random(&cfg, 30, 5).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let actions = |rng: &mut ChaCha8Rng| (0..30).map(|_| Action::random(rng)).collect::<Vec<_>>();
    for _ in 0..500 {
        a.step(&actions(&mut rng));
    }
    // Through a checkpoint's format (postcard bytes keep every float exactly).
    let bytes = postcard::to_stdvec(&a.snapshot()).unwrap();
    let mut b = World::restore(&cfg, postcard::from_bytes(&bytes).unwrap()).unwrap();
    for _ in 0..2_000 {
        let acts = actions(&mut rng);
        assert_eq!(a.step(&acts), b.step(&acts));
    }
    assert_eq!(a.snapshot(), b.snapshot());
    assert!(a.bodies().iter().map(|b| b.collisions).sum::<u64>() > 0);
}

#[test]
fn a_world_state_that_does_not_fit_the_arena_is_refused() {
    let state = World::random(&ArenaConfig::default(), 3, 5)
        .unwrap()
        .snapshot();
    let mut small = ArenaConfig::default();
    small.field.width = 400.0;
    let e = World::restore(&small, state).unwrap_err().to_string();
    assert!(e.contains("does not fit"), "{e}");
}
