//! The message definitions as text, for recorders: rosbag2 and Foxglove decode a recorded CDR
//! message by its schema, the `.msg` text of its type followed by the texts of every type it
//! uses (the `ros2msg` schema encoding). [`ros2msg`] builds that text for this package's
//! messages (from `msg/*.msg`) and for the standard ones the swarm publishes ([`STANDARD`]);
//! the tests in `lib.rs` hold both against the Rust mirrors, field for field.

/// This package's messages: (name, the `.msg` file's text).
pub const OURS: &[(&str, &str)] = &[
    ("Perception", include_str!("../msg/Perception.msg")),
    ("Operation", include_str!("../msg/Operation.msg")),
    ("GenomeOffer", include_str!("../msg/GenomeOffer.msg")),
    ("RobotStatus", include_str!("../msg/RobotStatus.msg")),
    ("BodyEvents", include_str!("../msg/BodyEvents.msg")),
    ("Neighbours", include_str!("../msg/Neighbours.msg")),
];

/// The upstream definitions (ROS 2 Jazzy, comments and constants left out) of the standard
/// messages mirrored in [`crate::standard`], as (Rust name, ROS name, fields).
pub const STANDARD: &[(&str, &str, &str)] = &[
    (
        "Time",
        "builtin_interfaces/Time",
        "int32 sec\nuint32 nanosec",
    ),
    (
        "Duration",
        "builtin_interfaces/Duration",
        "int32 sec\nuint32 nanosec",
    ),
    (
        "Clock",
        "rosgraph_msgs/Clock",
        "builtin_interfaces/Time clock",
    ),
    (
        "Header",
        "std_msgs/Header",
        "builtin_interfaces/Time stamp\nstring frame_id",
    ),
    (
        "ColorRGBA",
        "std_msgs/ColorRGBA",
        "float32 r\nfloat32 g\nfloat32 b\nfloat32 a",
    ),
    (
        "Point",
        "geometry_msgs/Point",
        "float64 x\nfloat64 y\nfloat64 z",
    ),
    (
        "Vector3",
        "geometry_msgs/Vector3",
        "float64 x\nfloat64 y\nfloat64 z",
    ),
    (
        "Quaternion",
        "geometry_msgs/Quaternion",
        "float64 x\nfloat64 y\nfloat64 z\nfloat64 w",
    ),
    (
        "Pose",
        "geometry_msgs/Pose",
        "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation",
    ),
    (
        "PoseArray",
        "geometry_msgs/PoseArray",
        "std_msgs/Header header\ngeometry_msgs/Pose[] poses",
    ),
    (
        "CompressedImage",
        "sensor_msgs/CompressedImage",
        "std_msgs/Header header\nstring format\nuint8[] data",
    ),
    (
        "UVCoordinate",
        "visualization_msgs/UVCoordinate",
        "float32 u\nfloat32 v",
    ),
    (
        "MeshFile",
        "visualization_msgs/MeshFile",
        "string filename\nuint8[] data",
    ),
    (
        "Marker",
        "visualization_msgs/Marker",
        "std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\ngeometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\nbuiltin_interfaces/Duration lifetime\nbool frame_locked\ngeometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\nstring texture_resource\nsensor_msgs/CompressedImage texture\nvisualization_msgs/UVCoordinate[] uv_coordinates\nstring text\nstring mesh_resource\nvisualization_msgs/MeshFile mesh_file\nbool mesh_use_embedded_materials",
    ),
    (
        "MarkerArray",
        "visualization_msgs/MarkerArray",
        "visualization_msgs/Marker[] markers",
    ),
    (
        "Transform",
        "geometry_msgs/Transform",
        "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation",
    ),
    (
        "TransformStamped",
        "geometry_msgs/TransformStamped",
        "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform",
    ),
    (
        "TFMessage",
        "tf2_msgs/TFMessage",
        "geometry_msgs/TransformStamped[] transforms",
    ),
    (
        "Range",
        "sensor_msgs/Range",
        "uint8 ULTRASOUND=0\nuint8 INFRARED=1\nstd_msgs/Header header\nuint8 radiation_type\nfloat32 field_of_view\nfloat32 min_range\nfloat32 max_range\nfloat32 range",
    ),
    (
        "Twist",
        "geometry_msgs/Twist",
        "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular",
    ),
    (
        "KeyValue",
        "diagnostic_msgs/KeyValue",
        "string key\nstring value",
    ),
    (
        "DiagnosticStatus",
        "diagnostic_msgs/DiagnosticStatus",
        "byte OK=0\nbyte WARN=1\nbyte ERROR=2\nbyte STALE=3\nbyte level\nstring name\nstring message\nstring hardware_id\ndiagnostic_msgs/KeyValue[] values",
    ),
    (
        "DiagnosticArray",
        "diagnostic_msgs/DiagnosticArray",
        "std_msgs/Header header\ndiagnostic_msgs/DiagnosticStatus[] status",
    ),
];

/// `pkg/Name` of a type written `pkg/Name` or `pkg/msg/Name`.
fn short(ros: &str) -> String {
    match ros.split('/').collect::<Vec<_>>()[..] {
        [pkg, "msg", name] => format!("{pkg}/{name}"),
        _ => ros.to_string(),
    }
}

/// The definition of `ros` (`pkg/Name` or `pkg/msg/Name`): one of [`OURS`] or [`STANDARD`].
pub fn definition(ros: &str) -> Option<&'static str> {
    let ros = short(ros);
    if let Some(name) = ros.strip_prefix(&format!("{}/", crate::PACKAGE)) {
        return OURS.iter().find(|(n, _)| *n == name).map(|(_, t)| *t);
    }
    STANDARD
        .iter()
        .find(|(_, r, _)| *r == ros)
        .map(|(_, _, t)| *t)
}

/// The complex types a definition's fields name (`pkg/Name`, arrays' element types), in order.
fn used(text: &str) -> Vec<String> {
    text.lines()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .filter(|l| !l.is_empty() && !l.contains('='))
        .filter_map(|l| l.split_whitespace().next())
        .map(|t| t.split('[').next().unwrap_or(t))
        .filter(|t| t.contains('/'))
        .map(short)
        .collect()
}

/// The `ros2msg` schema of `ros`: its definition, then each type it uses (depth first, each
/// once) after a line of 80 `=` and `MSG: pkg/Name`, as `ros2 bag record` writes it. `None`
/// when `ros` or a type it uses is not known here.
pub fn ros2msg(ros: &str) -> Option<String> {
    let root = short(ros);
    let mut text = definition(&root)?.trim_end().to_string();
    let mut done = vec![root.clone()];
    let mut todo: Vec<String> = used(definition(&root)?).into_iter().rev().collect();
    while let Some(t) = todo.pop() {
        if done.contains(&t) {
            continue;
        }
        let def = definition(&t)?;
        text.push_str("\n================================================================================\nMSG: ");
        text.push_str(&t);
        text.push('\n');
        text.push_str(def.trim_end());
        done.push(t);
        todo.extend(used(def).into_iter().rev());
    }
    text.push('\n');
    Some(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_schema_holds_every_type_it_uses_once() {
        let s = ros2msg("visualization_msgs/msg/MarkerArray").unwrap();
        assert!(s.starts_with("visualization_msgs/Marker[] markers\n"));
        for t in [
            "visualization_msgs/Marker",
            "std_msgs/Header",
            "builtin_interfaces/Time",
            "geometry_msgs/Pose",
            "geometry_msgs/Point",
            "builtin_interfaces/Duration",
            "sensor_msgs/CompressedImage",
            "visualization_msgs/MeshFile",
        ] {
            assert_eq!(
                s.matches(&format!("\nMSG: {t}\n")).count(),
                1,
                "{t} in\n{s}"
            );
        }
        let p = ros2msg("evoswarm_msgs/msg/Perception").unwrap();
        assert!(p.contains("uint8[7] ir"));
        assert!(p.contains("\nMSG: std_msgs/Header\n"));
        assert!(p.contains("\nMSG: builtin_interfaces/Time\n"));
        assert_eq!(ros2msg("evoswarm_msgs/msg/Nothing"), None);
        assert_eq!(ros2msg("nav_msgs/msg/Odometry"), None);
    }

    #[test]
    fn every_known_type_has_a_whole_schema() {
        for (n, _) in OURS {
            assert!(ros2msg(&format!("evoswarm_msgs/msg/{n}")).is_some(), "{n}");
        }
        for (_, r, _) in STANDARD {
            assert!(ros2msg(r).is_some(), "{r}");
        }
    }
}
