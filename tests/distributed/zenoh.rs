//! The Zenoh middleware (`distributed.middleware = "zenoh"`, issue 30): the same lockstep run
//! as the embedded runner, and an independent Zenoh peer that reads the swarm as a ROS 2 tool on
//! rmw_zenoh would, and whose malformed samples are counted and dropped.

use super::*;

/// Issue 30: over Zenoh (every node a client of the router `launch` starts) the lockstep swarm
/// is the embedded run, line by line of the trace.
#[test]
fn a_swarm_over_zenoh_is_the_embedded_run_cycle_by_cycle() {
    let s = same_run(61, "zenoh", "8", &["--set", "distributed.middleware=zenoh"]);
    assert!(
        s["final"]["adoptions"].as_u64().unwrap() > 8,
        "{}",
        s["final"]
    );
    // The relayed offers reached the robots: 8 robots × 40 epochs × 7 neighbours.
    assert_eq!(
        s["execution"]["offers_heard"],
        8 * 40 * 7,
        "{}",
        s["execution"]
    );
    // `same_run`'s folder (`tmp` would empty it): launch started the router and logged it.
    let base = std::env::temp_dir().join(format!("evoswarm-dist-{}-zenoh", std::process::id()));
    let logs = base.join("distributed/logs");
    assert!(logs.join("router.log").exists(), "launch started no router");
}

/// Issue 30: Eclipse Zenoh's Python binding finds the swarm from rmw_zenoh's liveliness tokens,
/// checks their type hashes against its own computation, decodes robot 0's topics and their
/// attachments, and publishes three malformed operations in robot 1's name: the arena counts
/// and drops them, and the run is still the embedded run.
#[test]
fn an_independent_zenoh_peer_reads_the_swarm_and_its_malformed_samples_are_dropped() {
    let out = tmp("zenoh-peer");
    let so = interop("zenoh_peer", &out, 62, &["--evoswarm", evoswarm_bin()]);
    assert!(so.contains("published 3 malformed operations"), "{so}");
    let s = summary(&out.join("run"));
    assert_eq!(s["execution"]["dropped_messages"], 3, "{}", s["execution"]);
    let e = out.join("embedded");
    embedded(
        &e,
        &[
            "--seed",
            "5",
            "--set",
            "robots=2",
            "--set",
            "cycles=3000",
            "--set",
            "record.interval=100",
            "--set",
            "brain.t_repr=100",
        ],
    );
    assert_eq!(s["checksum"], summary(&e)["checksum"]);
}

/// Issue 30: over Zenoh, robots 3 and 5 killed (SIGKILL) at random cycles come back from their
/// state, hear the offers of the epoch they rejoin in (the relay's transient-local history,
/// answered by its queryable), and the run is the embedded run.
#[test]
fn over_zenoh_killed_robots_come_back_and_the_run_stays_the_embedded_run() {
    rejoin(
        63,
        "rejoin-zenoh",
        &["--set", "distributed.middleware=zenoh"],
    );
}
