//! The links between bodies and the arena (`distributed.link`): the same-host local link
//! (equal to the embedded run, robust to foreign datagrams and to kills) and standard ROS 2
//! interfaces.

use super::*;

/// Issue 17: the same-host link (perception and operation as Unix datagrams) is the same run.
#[test]
fn the_local_link_gives_the_embedded_run_cycle_by_cycle() {
    let s = same_run(50, "local", "6", &["--set", "distributed.link=local"]);
    assert!(
        s["final"]["adoptions"].as_u64().unwrap() > 8,
        "{}",
        s["final"]
    );
    // Nothing was lost or asked again: the link is lossless, and no robot was slow for long.
    assert!(
        s["execution"].get("dropped_messages").is_none(),
        "{}",
        s["execution"]
    );
}

/// Issue 15: a swarm whose robots and arena speak only standard interfaces (the arena as the
/// robots' driver): it runs on the realtime clock, the robots trade genomes in the epochs that
/// the readings' stamps name, and nothing is dropped.
#[test]
fn a_swarm_on_standard_interfaces_evolves() {
    let out = tmp("standard-swarm");
    let mut args = vec![
        "--robots",
        "5",
        "--seed",
        "2",
        "--set",
        "cycles=1500",
        "--set",
        "distributed.clock=realtime",
        "--set",
        "distributed.link=standard",
    ];
    args.extend_from_slice(EVOLVING);
    launch(41, &out, &args);
    let s = summary(&out);
    assert_eq!(s["cycles"], 1500);
    let (fin, exec) = (&s["final"], &s["execution"]);
    assert!(exec.get("missing_robots").is_none(), "{exec}");
    assert!(exec.get("dropped_messages").is_none(), "{exec}");
    assert!(fin["behaviour_changes"].as_u64().unwrap() > 20, "{fin}");
    // Epoch trades: the robots agree on the epochs by the stamps of their readings.
    assert!(fin["adoptions"].as_u64().unwrap() > 5, "{fin}");
    // The bodies moved: the arena carried out the twists (robot, cycle, x, y, heading rows).
    let trajectory = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let poses: Vec<Vec<f64>> = trajectory
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("robot"))
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    // The trajectory keeps the fittest `record.trajectory_robots` (3); whether a given robot
    // evolved to move in 1,500 realtime cycles is chance (a CI run had one of the three stand
    // still), that none did is not.
    let tracked: std::collections::BTreeSet<u64> = poses.iter().map(|p| p[0] as u64).collect();
    let moved = tracked.iter().filter(|&&i| {
        let mine: Vec<&Vec<f64>> = poses.iter().filter(|p| p[0] as u64 == i).collect();
        mine.first().map(|p| &p[2..4]) != mine.last().map(|p| &p[2..4])
    });
    assert!(
        moved.count() >= 1,
        "none of the tracked robots {tracked:?} moved"
    );
}

/// Issue 17: on the same-host link too (a restarted robot binds its address again).
#[test]
fn on_the_local_link_killed_robots_come_back_and_the_run_stays_the_embedded_run() {
    rejoin(51, "rejoin-local", &["--set", "distributed.link=local"]);
}

/// Issue 17: on the same-host link, datagrams from outside the swarm (garbage on the arena's
/// and a robot's addresses, a well-formed operation claiming another robot) are counted and
/// dropped, and the run is still the embedded run.
#[test]
fn foreign_datagrams_on_the_local_link_are_counted_and_change_nothing() {
    let base = tmp("local-garbage");
    let (d, e) = (base.join("distributed"), base.join("embedded"));
    let mut args = vec![
        "--seed",
        "8",
        "--set",
        "robots=3",
        "--set",
        "cycles=6000",
        "--set",
        "record.interval=50",
    ];
    args.extend_from_slice(EVOLVING);
    // The launcher on the network of a namespace made here, so that this script shares the
    // swarm's abstract addresses; it sends once the time series has rows.
    let script = format!(
        r#"{bin} launch --quiet --netns host --domain-id 52 --out {out} --bin-dir {bins} \
             --set distributed.link=local {args} &
        launcher=$!
        while [ "$(cat {out}/timeseries.csv 2>/dev/null | wc -l)" -lt 5 ]; do sleep 0.05; done
        python3 -c '
import socket, struct
s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
at = lambda robot, end: "\0evoswarm/52/robot_%d/%s" % (robot, end)
s.sendto(b"garbage", at(0, "operation"))
s.sendto(b"\0\1\0\0" + struct.pack("<IIQBBBB", 2, 0, 1, 0, 4, 0, 0), at(0, "operation"))
s.sendto(b"\0\1\0\0" + b"\xff" * 40, at(1, "perception"))
'
        wait $launcher"#,
        bin = evoswarm_bin(),
        out = d.display(),
        bins = bin_dir().display(),
        args = args.join(" "),
    );
    ran(in_private_netns("sh").args(["-c", &script]), "the swarm");
    embedded(&e, &args);
    same_results(&d, &e);
    let s = summary(&d);
    assert_eq!(s["execution"]["dropped_messages"], 2, "{}", s["execution"]);
    let log = robot_log(&d, 1);
    assert!(log.contains("dropped a malformed perception"), "{log}");
}
