//! The protocol's topics as data: their names, message types and QoS (what
//! docs/PROTOCOL.md's topic table says), the node names, and how a ROS name resolves in a
//! namespace. The DDS shell turns a [`Topic`] into ros2-client's QoS (`crate::ros::node`); the
//! recorder writes it as rosbag2's `offered_qos_profiles`; nothing here needs DDS.
//!
//! Topics (relative names resolve in the robot's namespace, `/robot_<i>` by default):
//!
//!
//! | topic | type | from → to |
//! |---|---|---|
//! | `/robot_<i>/perception` | `evoswarm_msgs/Perception` | arena → robot i, every cycle |
//! | `/robot_<i>/operation` | `evoswarm_msgs/Operation` | robot i → arena, every cycle |
//! | `/robot_<i>/status` | `evoswarm_msgs/RobotStatus` | robot i → arena, monitors |
//! | `/genome_offers` | `evoswarm_msgs/GenomeOffer` | robot → robots in range (`offers = "shared"`) or the arena, every epoch |
//! | `/robot_<i>/offers` | `evoswarm_msgs/GenomeOffer` | arena → robot i: the offers of the robots in its range (`offers = "relayed"`) |
//! | `/clock` | `rosgraph_msgs/Clock` | arena → all, every cycle |
//! | `/tf` | `tf2_msgs/TFMessage` | arena → tools: `arena` → `robot_<i>/base_link`, with the poses |
//! | `/diagnostics` | `diagnostic_msgs/DiagnosticArray` | arena → tools, every `record.interval` cycles |
//! | `/arena/poses` | `geometry_msgs/PoseArray` | arena → tools, every `viz_interval` cycles |
//! | `/arena/markers` | `visualization_msgs/MarkerArray` | arena → rviz2 / Foxglove |

/// The node name of a robot process.
pub const ROBOT_NODE: &str = "robot_node";
/// The node name of the arena process.
pub const ARENA_NODE: &str = "arena_node";
/// The arena's DDS Security enclave (a keystore's `/arena`, `crate::ros::keystore`): the
/// certificate whose writers may pass offers on to the robots (relayed offers).
pub const ARENA_ENCLAVE: &str = "/arena";
/// The arena's default namespace: its tool topics are `/arena/poses` and `/arena/markers`.
pub const ARENA_NAMESPACE: &str = "/arena";

/// One topic of the protocol: its name as the code writes it (relative names resolve in the
/// node's namespace), its message type and its QoS. Publisher and subscriber both take their
/// QoS from here, so the two sides always match.
#[derive(Clone, Copy, Debug)]
pub struct Topic {
    pub name: &'static str,
    pub package: &'static str,
    pub message: &'static str,
    /// Reliable, or best effort (the lockstep protocol re-sends what is lost).
    pub reliable: bool,
    /// Keep-last depth.
    pub depth: usize,
    /// Transient-local durability: a writer keeps its newest `late_joiners` samples for readers
    /// that match later (a robot process that restarted); 0: volatile.
    pub late_joiners: usize,
}

impl Topic {
    /// The writer's QoS as rosbag2 (metadata version 9) writes `offered_qos_profiles`: a YAML
    /// list of one profile.
    pub fn rosbag2_qos(&self) -> String {
        let (depth, durability) = match self.late_joiners {
            0 => (self.depth, "volatile"),
            n => (n, "transient_local"),
        };
        let reliability = if self.reliable {
            "reliable"
        } else {
            "best_effort"
        };
        let inf = "\n    sec: 9223372036\n    nsec: 854775807";
        format!(
            "- history: keep_last\n  depth: {depth}\n  reliability: {reliability}\n  \
             durability: {durability}\n  deadline:{inf}\n  lifespan:{inf}\n  liveliness: \
             automatic\n  liveliness_lease_duration:{inf}\n  avoid_ros_namespace_conventions: false"
        )
    }

    /// The message type as ROS 2 names it: `evoswarm_msgs/msg/Perception`.
    pub fn type_name(&self) -> String {
        format!("{}/msg/{}", self.package, self.message)
    }
}

/// The topics (docs/PROTOCOL.md has the table with the reasons for each QoS).
pub mod topic {
    use super::Topic;
    use evoswarm_msgs::PACKAGE;

    const fn t(
        name: &'static str,
        package: &'static str,
        message: &'static str,
        reliable: bool,
        depth: usize,
    ) -> Topic {
        Topic {
            name,
            package,
            message,
            reliable,
            depth,
            late_joiners: 0,
        }
    }
    pub const PERCEPTION: Topic = t("perception", PACKAGE, "Perception", false, 64);
    pub const OPERATION: Topic = t("operation", PACKAGE, "Operation", false, 64);
    pub const STATUS: Topic = t("status", PACKAGE, "RobotStatus", true, 16);
    /// Transient local (each writer's newest 2 offers): a robot that restarted hears the offers
    /// of the epoch it rejoins in, made before it matched.
    pub const GENOME_OFFERS: Topic = Topic {
        late_joiners: 2,
        ..t("/genome_offers", PACKAGE, "GenomeOffer", true, 256)
    };
    /// The offers robot i hears, passed on by the arena (`distributed.offers = "relayed"`,
    /// `crate::ros::relay`). Transient local, the newest 16 (two epochs of the paper's k = 7
    /// neighbours): a robot that restarted hears the offers of the epoch it rejoins in.
    pub const OFFERS: Topic = Topic {
        late_joiners: 16,
        ..t("offers", PACKAGE, "GenomeOffer", true, 256)
    };
    /// rclcpp's clock QoS (`rclcpp::ClockQoS`: best effort, keep last 1).
    pub const CLOCK: Topic = t("/clock", "rosgraph_msgs", "Clock", false, 1);
    /// tf2's broadcaster QoS (reliable, keep last 100).
    pub const TF: Topic = t("/tf", "tf2_msgs", "TFMessage", true, 100);
    /// tf2's static broadcaster QoS (reliable, transient local, keep last 1): the standard
    /// body's IR frames, once.
    pub const TF_STATIC: Topic = Topic {
        late_joiners: 1,
        ..t("/tf_static", "tf2_msgs", "TFMessage", true, 1)
    };
    /// rclcpp's default QoS (reliable, keep last 10), as diagnostic_updater publishes.
    pub const DIAGNOSTICS: Topic = t(
        "/diagnostics",
        "diagnostic_msgs",
        "DiagnosticArray",
        true,
        10,
    );
    /// The standard-interface body (`distributed.link = "standard"`). The IR readings: seven
    /// `sensor_msgs/Range` per cycle on one topic, told apart by frame id; best effort as
    /// rclcpp's sensor-data QoS, two cycles deep.
    pub const IR: Topic = t("ir", "sensor_msgs", "Range", false, 14);
    /// What the robot drives: reliable (a driver's default-QoS subscription matches it).
    pub const CMD_VEL: Topic = t("cmd_vel", "geometry_msgs", "Twist", true, 10);
    /// Crashes and gate passings: reliable, they count in the fitness.
    pub const EVENTS: Topic = t("events", PACKAGE, "BodyEvents", true, 16);
    pub const NEIGHBOURS: Topic = t("neighbours", PACKAGE, "Neighbours", true, 4);
    pub const POSES: Topic = t("poses", "geometry_msgs", "PoseArray", true, 1);
    pub const MARKERS: Topic = t("markers", "visualization_msgs", "MarkerArray", true, 1);
}

/// The namespace of robot `i`.
pub fn robot_namespace(i: u32) -> String {
    format!("/robot_{i}")
}

/// The fully qualified name of topic `name` for a node in namespace `ns`. (ros2-client resolves a
/// relative name in the root namespace to `rt//name`, which no other DDS implementation
/// matches, so names are resolved here.)
pub fn resolve(ns: &str, name: &str) -> String {
    if name.starts_with('/') {
        name.to_string()
    } else {
        format!("{}/{name}", ns.trim_end_matches('/'))
    }
}

#[cfg(test)]
mod tests {
    /// The shipped rviz2 configuration shows what the arena publishes: its fixed frame, and
    /// each display's topic with the publisher's reliability.
    #[test]
    fn the_rviz_config_shows_the_arena_topics() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/launch_scripts/swarm.rviz");
        let text = std::fs::read_to_string(path).unwrap();
        let v: serde_yaml_ng::Value = serde_yaml_ng::from_str(&text).unwrap();
        let m = &v["Visualization Manager"];
        assert_eq!(
            m["Global Options"]["Fixed Frame"],
            crate::protocol::markers::FRAME
        );
        let ours = |t: &super::Topic| super::resolve(super::ARENA_NAMESPACE, t.name);
        let mut shown = Vec::new();
        for d in m["Displays"].as_sequence().unwrap() {
            let Some(topic) = d["Topic"]["Value"].as_str() else {
                continue;
            };
            let t = [super::topic::POSES, super::topic::MARKERS]
                .into_iter()
                .find(|t| ours(t) == topic)
                .unwrap_or_else(|| panic!("{topic}: not a topic of the arena"));
            let reliable = d["Topic"]["Reliability Policy"] == "Reliable";
            assert_eq!(reliable, t.reliable, "{topic}");
            shown.push(topic.to_string());
        }
        assert_eq!(shown, ["/arena/markers", "/arena/poses"]);
    }

    #[test]
    fn names_resolve_like_ros() {
        assert_eq!(super::resolve("/", "poses"), "/poses");
        assert_eq!(
            super::resolve("/robot_3", "perception"),
            "/robot_3/perception"
        );
        assert_eq!(
            super::resolve("/robot_3", "/genome_offers"),
            "/genome_offers"
        );
        assert_eq!(super::resolve("/a/b/", "x"), "/a/b/x");
    }
}
