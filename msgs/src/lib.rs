//! serde mirrors of the ROS 2 interface package `evoswarm_msgs` kept beside this crate
//! (`package.xml`, `CMakeLists.txt`, `msg/*.msg`), so that real ROS 2 tools (`ros2 topic echo`,
//! rviz2, Foxglove) can decode the swarm's topics.
//!
//! As in ros2-client, each struct must have the layout of its `.msg` definition, field for
//! field, in CDR order. The test `mirrors_match_msg_files` parses the `.msg` files and fails on
//! any difference in field names, order or types, and on any difference in constants.
//!
//! The ROS type names that DDS carries are `evoswarm_msgs::msg::dds_::<Name>_` ([`dds_type_name`]).
//!
//! [`standard`] mirrors the standard ROS 2 messages (Jazzy layout) that the swarm publishes for
//! ROS tools (`rosgraph_msgs/Clock`, `geometry_msgs/PoseArray`, `visualization_msgs/MarkerArray`
//! …) and those of the standard-interface body (`sensor_msgs/Range`, `geometry_msgs/Twist`).

use serde::{Deserialize, Serialize};

/// The ROS 2 package name.
pub const PACKAGE: &str = "evoswarm_msgs";

/// The DDS type name of message `name` of this package, as rosidl generates it.
pub fn dds_type_name(name: &str) -> String {
    format!("{PACKAGE}::msg::dds_::{name}_")
}

/// Mirror of `builtin_interfaces/Time`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

impl Time {
    /// The simulated time of `cycle` with a cycle period of `period_ns` nanoseconds.
    pub fn of_cycle(cycle: u64, period_ns: u64) -> Time {
        let ns = cycle.saturating_mul(period_ns);
        Time {
            sec: (ns / 1_000_000_000).min(i32::MAX as u64) as i32,
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }

    /// The cycle this time names with a cycle period of `period_ns` nanoseconds: the nearest
    /// (the inverse of [`Time::of_cycle`]; a time before 0 is cycle 0).
    pub fn cycle(&self, period_ns: u64) -> u64 {
        let ns = u64::try_from(self.sec).unwrap_or(0) * 1_000_000_000 + u64::from(self.nanosec);
        (ns + period_ns / 2) / period_ns
    }
}

/// Mirror of `msg/Perception.msg`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Perception {
    pub header: standard::Header,
    pub cycle: u64,
    pub ir: [u8; 7],
    pub collisions: u32,
    pub gate_passings: u32,
    pub neighbours: Vec<u32>,
    pub heard: Vec<u32>,
}

/// Mirror of `msg/Operation.msg`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Operation {
    pub robot: u32,
    pub cycle: u64,
    pub command: u8,
    pub parameter: u8,
    pub additional: u8,
    pub offered: bool,
}

impl Operation {
    pub const MOVE: u8 = 0;
    pub const TURN_LEFT: u8 = 1;
    pub const TURN_RIGHT: u8 = 2;
    pub const STOP: u8 = 3;
    pub const IDLE: u8 = 4;
    /// The constants of `Operation.msg`, for the drift test.
    pub const CONSTANTS: [(&'static str, u8); 5] = [
        ("MOVE", Self::MOVE),
        ("TURN_LEFT", Self::TURN_LEFT),
        ("TURN_RIGHT", Self::TURN_RIGHT),
        ("STOP", Self::STOP),
        ("IDLE", Self::IDLE),
    ];
}

/// Mirror of `msg/GenomeOffer.msg`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GenomeOffer {
    pub robot: u32,
    pub cycle: u64,
    pub fitness: f64,
    pub behaviour_gene: Vec<u8>,
    pub translator_gene: Vec<u8>,
    pub translator: String,
    pub behaviour: String,
}

/// Mirror of `msg/RobotStatus.msg`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RobotStatus {
    pub robot: u32,
    pub cycle: u64,
    pub fitness: f64,
    pub fitness_sum: f64,
    pub books: [f64; 6],
    pub books_sum: [f64; 6],
    pub states: u32,
    pub transitions: u32,
    pub translator_states: u32,
    pub state: i16,
    pub senses: bool,
    pub behaviour_mutations: u64,
    pub behaviour_changes: u64,
    pub translator_mutations: u64,
    pub translator_changes: u64,
    pub translator_undone: u64,
    pub translator_unstable: u64,
    pub translator_decodings: u64,
    pub adoptions: u64,
    pub recombinations: u64,
    pub memory_restores: u64,
    pub cycles_stood_still: u64,
    pub dropped_messages: u64,
    pub offers_missed: u64,
    pub offers_heard: u64,
    pub restarts: u32,
    pub handshake: bool,
    pub peers: u32,
    pub behaviour_gene: Vec<u8>,
    pub translator_gene: Vec<u8>,
    pub behaviour: String,
    pub translator: String,
    pub adopted_cycle: u64,
    pub adopted_from: u32,
}

/// Mirror of `msg/BodyEvents.msg`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct BodyEvents {
    pub header: standard::Header,
    pub collisions: u32,
    pub gate_passings: u32,
}

/// Mirror of `msg/Neighbours.msg`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Neighbours {
    pub header: standard::Header,
    pub robots: Vec<u32>,
}

pub mod schema;
pub mod standard;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schema::STANDARD;
    use serde_reflection::{ContainerFormat, Format, Named, Tracer, TracerConfig};
    use std::collections::BTreeMap;

    /// (type, name) or (name, value) pairs.
    type Pairs = Vec<(String, String)>;

    /// A `.msg` file: its fields (type, name) in order and its constants (name, value).
    fn parse_msg(text: &str) -> (Pairs, Pairs) {
        let (mut fields, mut consts) = (Vec::new(), Vec::new());
        for line in text.lines() {
            let line = line.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let mut words = line.split_whitespace();
            let ty = words.next().expect("type").to_string();
            let rest: String = words.collect::<Vec<_>>().join(" ");
            match rest.split_once('=') {
                Some((name, value)) => {
                    consts.push((name.trim().to_string(), value.trim().to_string()))
                }
                None => fields.push((
                    ty,
                    rest.split_whitespace().next().expect("name").to_string(),
                )),
            }
        }
        (fields, consts)
    }

    /// The ROS type of a traced serde format.
    fn ros_type(f: &Format) -> String {
        match f {
            Format::U8 => "uint8".into(),
            Format::I8 => "int8".into(),
            Format::I16 => "int16".into(),
            Format::F32 => "float32".into(),
            Format::U32 => "uint32".into(),
            Format::U64 => "uint64".into(),
            Format::I32 => "int32".into(),
            Format::F64 => "float64".into(),
            Format::Bool => "bool".into(),
            Format::Str => "string".into(),
            Format::Seq(inner) => format!("{}[]", ros_type(inner)),
            Format::TupleArray { content, size } => format!("{}[{size}]", ros_type(content)),
            Format::TypeName(name) => std_type(name).unwrap_or(name).to_string(),
            other => panic!("no ROS type for {other:?}"),
        }
    }

    fn traced() -> BTreeMap<String, ContainerFormat> {
        let mut tracer = Tracer::new(TracerConfig::default());
        tracer.trace_simple_type::<Perception>().unwrap();
        tracer.trace_simple_type::<Operation>().unwrap();
        tracer.trace_simple_type::<GenomeOffer>().unwrap();
        tracer.trace_simple_type::<RobotStatus>().unwrap();
        tracer.trace_simple_type::<BodyEvents>().unwrap();
        tracer.trace_simple_type::<Neighbours>().unwrap();
        tracer
            .trace_simple_type::<crate::standard::Range>()
            .unwrap();
        tracer
            .trace_simple_type::<crate::standard::Twist>()
            .unwrap();
        tracer
            .trace_simple_type::<crate::standard::Clock>()
            .unwrap();
        tracer
            .trace_simple_type::<crate::standard::PoseArray>()
            .unwrap();
        tracer
            .trace_simple_type::<crate::standard::MarkerArray>()
            .unwrap();
        tracer
            .trace_simple_type::<crate::standard::TFMessage>()
            .unwrap();
        tracer
            .trace_simple_type::<crate::standard::DiagnosticArray>()
            .unwrap();
        tracer.registry().unwrap()
    }

    fn rust_fields(reg: &BTreeMap<String, ContainerFormat>, name: &str) -> Vec<(String, String)> {
        match &reg[name] {
            ContainerFormat::Struct(fields) => fields
                .iter()
                .map(|Named { name, value }| (ros_type(value), name.clone()))
                .collect(),
            other => panic!("{name} is not a struct: {other:?}"),
        }
    }

    #[test]
    fn mirrors_match_msg_files() {
        /// Every message of the package.
        const MESSAGES: [&str; 6] = [
            "Perception",
            "Operation",
            "GenomeOffer",
            "RobotStatus",
            "BodyEvents",
            "Neighbours",
        ];
        let reg = traced();
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("msg");
        let mut seen = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_stem().unwrap().to_str().unwrap().to_string();
            let (fields, consts) = parse_msg(&std::fs::read_to_string(&path).unwrap());
            assert!(reg.contains_key(&name), "{name}.msg has no Rust mirror");
            assert_eq!(
                rust_fields(&reg, &name),
                fields,
                "{name}: Rust mirror and {name}.msg differ"
            );
            if name == "Operation" {
                let want: Vec<(String, String)> = Operation::CONSTANTS
                    .iter()
                    .map(|(n, v)| (n.to_string(), v.to_string()))
                    .collect();
                assert_eq!(consts, want, "Operation constants");
            } else {
                assert!(consts.is_empty(), "{name} has constants without mirror");
            }
            seen += 1;
        }
        assert_eq!(seen, MESSAGES.len());
        // builtin_interfaces/Time is int32 sec, uint32 nanosec.
        assert_eq!(
            rust_fields(&reg, "Time"),
            vec![
                ("int32".to_string(), "sec".to_string()),
                ("uint32".to_string(), "nanosec".to_string())
            ]
        );
        // Every message is in CMakeLists.txt, and every package whose types they use is a
        // dependency there and in package.xml.
        let cmake = std::fs::read_to_string(dir.parent().unwrap().join("CMakeLists.txt")).unwrap();
        let package = std::fs::read_to_string(dir.parent().unwrap().join("package.xml")).unwrap();
        let dependencies = cmake
            .lines()
            .find(|l| l.trim_start().starts_with("DEPENDENCIES"))
            .expect("a DEPENDENCIES line in CMakeLists.txt");
        for n in MESSAGES {
            let text = std::fs::read_to_string(dir.join(format!("{n}.msg"))).unwrap();
            for (ty, _) in parse_msg(&text).0 {
                if let Some((pkg, _)) = ty.split_once('/') {
                    assert!(
                        dependencies.split_whitespace().any(|d| d == pkg),
                        "{n}.msg uses {pkg}, not in CMakeLists.txt's DEPENDENCIES"
                    );
                    assert!(
                        package.contains(&format!("<depend>{pkg}</depend>")),
                        "{n}.msg uses {pkg}, not a <depend> of package.xml"
                    );
                }
            }
        }
        for n in MESSAGES {
            assert!(
                cmake.contains(&format!("\"msg/{n}.msg\"")),
                "{n} missing in CMakeLists.txt"
            );
        }
    }

    /// The ROS name of a mirrored standard type.
    fn std_type(rust: &str) -> Option<&'static str> {
        STANDARD
            .iter()
            .find(|(r, _, _)| *r == rust)
            .map(|(_, ros, _)| *ros)
    }

    #[test]
    fn standard_mirrors_match_the_upstream_definitions() {
        let reg = traced();
        for (rust, ros, def) in STANDARD {
            let (fields, _) = parse_msg(def);
            // A ROS 2 `byte` is one octet in CDR, as a `uint8`.
            let fields: Vec<(String, String)> = fields
                .into_iter()
                .map(|(t, n)| (if t == "byte" { "uint8".into() } else { t }, n))
                .collect();
            assert_eq!(rust_fields(&reg, rust), fields, "{rust} vs {ros}");
        }
        let (_, consts) = parse_msg(
            STANDARD
                .iter()
                .find(|s| s.0 == "DiagnosticStatus")
                .unwrap()
                .2,
        );
        use crate::standard::DiagnosticStatus as D;
        let ours = [
            ("OK", D::OK),
            ("WARN", D::WARN),
            ("ERROR", D::ERROR),
            ("STALE", D::STALE),
        ];
        let ours: Vec<(String, String)> = ours
            .iter()
            .map(|(n, v)| (n.to_string(), v.to_string()))
            .collect();
        assert_eq!(consts, ours);
        let (_, consts) = parse_msg(STANDARD.iter().find(|s| s.0 == "Range").unwrap().2);
        use crate::standard::Range as R;
        assert_eq!(
            consts,
            [("ULTRASOUND", R::ULTRASOUND), ("INFRARED", R::INFRARED)]
                .map(|(n, v)| (n.to_string(), v.to_string()))
        );
        assert_eq!(crate::standard::Marker::SPHERE, 2);
        assert_eq!(crate::standard::Marker::ARROW, 0);
        assert_eq!(crate::standard::Marker::TEXT_VIEW_FACING, 9);
    }

    #[test]
    fn the_parser_sees_a_drift() {
        let (fields, _) = parse_msg("uint32 robot\nuint64 cycle\nuint8 command\nuint8 parameter\n");
        assert_ne!(
            rust_fields(&traced(), "Operation"),
            fields,
            "a missing field must be seen"
        );
    }

    #[test]
    fn cycle_times() {
        for c in [0, 1, 7, 300_000, 10_000_000_000] {
            assert_eq!(Time::of_cycle(c, 11_000_000).cycle(11_000_000), c);
        }
        let late = Time {
            sec: 0,
            nanosec: 16_499_999,
        };
        assert_eq!(late.cycle(11_000_000), 1, "the nearest cycle");
        assert_eq!(
            Time::of_cycle(300_000, 11_000_000),
            Time {
                sec: 3300,
                nanosec: 0
            }
        );
        assert_eq!(
            Time::of_cycle(1, 11_000_000),
            Time {
                sec: 0,
                nanosec: 11_000_000
            }
        );
        assert_eq!(
            dds_type_name("Perception"),
            "evoswarm_msgs::msg::dds_::Perception_"
        );
    }
}
