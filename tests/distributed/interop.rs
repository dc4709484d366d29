//! Independent peers: Cyclone DDS reads and writes the swarm's topics (DDS and local link), and
//! an independent standard-interface driver runs a robot.

use super::*;

/// Runs `tests/interop/cyclone_interop.py` with `--link link --offers offers`; its standard
/// output.
fn cyclone_interop(link: &str, offers: &str, domain: u16) -> String {
    let out = tmp(&format!("cyclone-{link}-{offers}"));
    interop(
        "cyclone_interop",
        &out,
        domain,
        &["--link", link, "--offers", offers],
    )
}

#[test]
fn cyclone_dds_reads_and_writes_the_swarm_topics() {
    // Eclipse Cyclone DDS (an independent DDS implementation, the default of several ROS 2
    // distributions) decodes the topics from the .msg files and plays a robot the arena accepts;
    // the arena passes robot 0's offers on to it and drops its forged ones.
    cyclone_interop("dds", "relayed", 25);
}

/// Issue 30: with shared offers the robots hear `/genome_offers` themselves, Cyclone's forged
/// offers among them, and robot 0 drops them.
#[test]
fn cyclone_dds_trades_offers_with_a_robot_on_the_shared_topic() {
    cyclone_interop("dds", "shared", 37);
}

/// Issue 17: on the same-host link the robots' bodies leave DDS, and a tool still sees every
/// topic (perception and operation every `viz_interval` cycles).
#[test]
fn cyclone_dds_sees_the_topics_of_a_swarm_on_the_local_link() {
    let so = cyclone_interop("local", "relayed", 26);
    // Cycles 10, 20 … 300 (the script checks that the operations are of those cycles too).
    assert!(so.contains("(local link): 30 perceptions"), "{so}");
}

/// Issue 15: the robot node runs unchanged against a driver written apart from it (Python,
/// Cyclone DDS, its own box world and kinematics) over the standard interfaces: Range readings,
/// Twist commands, its own clock; it evolves, and drops the two malformed readings.
#[test]
fn a_robot_evolves_against_an_independent_standard_driver() {
    interop("standard_driver", &tmp("standard-driver"), 40, &[]);
}
