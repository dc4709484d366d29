//! The swarm drawn for rviz2 and Foxglove: the robots' poses as a `geometry_msgs/PoseArray` and
//! the robots, their headings and the wall as a `visualization_msgs/MarkerArray`, in metres in
//! the fixed frame `arena` (origin at the field's corner, x along the long side; REP 103 units).
//! Pure functions of the world and the robots' fitness; the arena node publishes them.

use arena_sim::World;
use evoswarm_msgs as msg;
use evoswarm_msgs::standard as std_msg;

/// The fixed frame of the field.
pub const FRAME: &str = "arena";

fn header(stamp: msg::Time) -> std_msg::Header {
    std_msg::Header {
        stamp,
        frame_id: FRAME.into(),
    }
}

/// The robots' poses.
pub fn pose_array(w: &World, stamp: msg::Time) -> std_msg::PoseArray {
    std_msg::PoseArray {
        header: header(stamp),
        poses: w.bodies().iter().map(|b| pose_of(&b.pose)).collect(),
    }
}

/// A pose of the model (mm, degrees) in metres and a quaternion.
pub fn pose_of(p: &arena_sim::Pose) -> std_msg::Pose {
    std_msg::Pose {
        position: std_msg::Point {
            x: p.x / 1000.0,
            y: p.y / 1000.0,
            z: 0.0,
        },
        orientation: std_msg::Quaternion::yaw(p.heading.to_radians()),
    }
}

/// Robot `i`'s body frame (REP 105 naming, under its namespace).
pub fn base_link(i: usize) -> String {
    format!("robot_{i}/base_link")
}

/// The robots' frames for `/tf`: `arena` → `robot_<i>/base_link`, each at its pose.
pub fn transforms(w: &World, stamp: msg::Time) -> std_msg::TFMessage {
    std_msg::TFMessage {
        transforms: w
            .bodies()
            .iter()
            .enumerate()
            .map(|(i, b)| {
                let p = pose_of(&b.pose);
                std_msg::TransformStamped {
                    header: header(stamp),
                    child_frame_id: base_link(i),
                    transform: std_msg::Transform {
                        translation: std_msg::Vector3 {
                            x: p.position.x,
                            y: p.position.y,
                            z: p.position.z,
                        },
                        rotation: p.orientation,
                    },
                }
            })
            .collect(),
    }
}

/// One marker to add: its namespace, id, shape, pose, size (m) and colour (r, g, b; opaque).
fn marker(
    header: &std_msg::Header,
    (ns, id): (&str, usize),
    r#type: i32,
    pose: std_msg::Pose,
    [x, y, z]: [f64; 3],
    [r, g, b]: [f32; 3],
) -> std_msg::Marker {
    std_msg::Marker {
        header: header.clone(),
        ns: ns.into(),
        id: id as i32,
        r#type,
        action: std_msg::Marker::ADD,
        pose,
        scale: std_msg::Vector3 { x, y, z },
        color: std_msg::ColorRGBA { r, g, b, a: 1.0 },
        ..Default::default()
    }
}

/// Robots as cylinders (coloured by `fitness`, one per robot: red is the lowest, green the
/// highest) with an arrow for the heading, and the wall with its gate.
pub fn marker_array(w: &World, fitness: &[f64], stamp: msg::Time) -> std_msg::MarkerArray {
    let header = header(stamp);
    let (lo, hi) = fitness
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &f| {
            (a.min(f), b.max(f))
        });
    let mut markers = Vec::with_capacity(2 * fitness.len() + 2);
    let d = w.config().robot_size / 1000.0;
    for (i, b) in w.bodies().iter().enumerate() {
        let x = if hi > lo {
            ((fitness[i] - lo) / (hi - lo)) as f32
        } else {
            0.5
        };
        let mut pose = pose_of(&b.pose);
        pose.position.z = 0.01;
        let body = (std_msg::Marker::CYLINDER, [d, d, 0.02], [1.0 - x, x, 0.2]);
        let heading = (std_msg::Marker::ARROW, [d, 0.004, 0.004], [0.1, 0.1, 0.1]);
        for (ns, (shape, size, colour)) in [("robots", body), ("headings", heading)] {
            markers.push(marker(&header, (ns, i), shape, pose, size, colour));
        }
    }
    let f = &w.config().field;
    if f.middle_wall {
        // The wall (drawn 4 mm thick; it has no thickness in the model) in two parts around
        // the gate.
        let (x, gy, gw) = (
            f.wall_x() / 1000.0,
            f.gate_y() / 1000.0,
            f.gate_width / 1000.0,
        );
        let h = f.height / 1000.0;
        let parts = [(0.0, gy - gw / 2.0), (gy + gw / 2.0, h)];
        for (k, (y0, y1)) in parts.into_iter().enumerate() {
            let pose = std_msg::Pose {
                position: std_msg::Point {
                    x,
                    y: (y0 + y1) / 2.0,
                    z: 0.025,
                },
                orientation: std_msg::Quaternion::yaw(0.0),
            };
            let size = [0.004, (y1 - y0).max(0.0), 0.05];
            markers.push(marker(
                &header,
                ("wall", k),
                std_msg::Marker::CUBE,
                pose,
                size,
                [0.5, 0.5, 0.5],
            ));
        }
    }
    std_msg::MarkerArray { markers }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robots_headings_and_two_wall_parts_coloured_by_fitness() {
        let cfg = arena_sim::ArenaConfig::default();
        let w = World::random(&cfg, 3, 1).unwrap();
        let m = marker_array(&w, &[0.0, 5.0, 10.0], msg::Time::default());
        assert_eq!(m.markers.len(), 3 * 2 + 2);
        let robots: Vec<_> = m.markers.iter().filter(|k| k.ns == "robots").collect();
        assert_eq!(robots[0].color.r, 1.0, "lowest fitness is red");
        assert_eq!(robots[2].color.g, 1.0, "highest fitness is green");
        assert!((robots[0].pose.position.x - w.pose(0).x / 1000.0).abs() < 1e-12);
        let walls: Vec<_> = m.markers.iter().filter(|k| k.ns == "wall").collect();
        // The two parts and the gate between them span the field's height.
        let f = &cfg.field;
        let span: f64 = walls.iter().map(|k| k.scale.y).sum::<f64>() + f.gate_width / 1000.0;
        assert!((span - f.height / 1000.0).abs() < 1e-9, "{span}");
        assert!(m.markers.iter().all(|k| k.header.frame_id == FRAME));
    }

    /// Headings are degrees in the model, radians in ROS (REP 103): a robot heading 90° (along
    /// +y) has the quaternion of a quarter turn about z, in its pose and in its frame.
    #[test]
    fn poses_and_frames_turn_by_the_heading_in_radians() {
        let q = pose_of(&arena_sim::Pose {
            x: 100.0,
            y: 200.0,
            heading: 90.0,
        })
        .orientation;
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!((q.z - h).abs() < 1e-12 && (q.w - h).abs() < 1e-12, "{q:?}");
        let w = World::random(&arena_sim::ArenaConfig::default(), 3, 2).unwrap();
        let tf = transforms(&w, msg::Time::default());
        assert_eq!(tf.transforms.len(), 3);
        for (i, t) in tf.transforms.iter().enumerate() {
            assert_eq!(
                (t.header.frame_id.as_str(), t.child_frame_id.clone()),
                (FRAME, base_link(i))
            );
            let p = w.pose(i);
            assert!((t.transform.translation.x - p.x / 1000.0).abs() < 1e-12);
            let yaw = 2.0 * t.transform.rotation.z.atan2(t.transform.rotation.w);
            let d = (yaw.to_degrees() - p.heading).rem_euclid(360.0);
            assert!(
                !(1e-9..=360.0 - 1e-9).contains(&d),
                "robot {i}: {yaw} rad for {}°",
                p.heading
            );
        }
    }
}
