//! A swarm spread over several hosts (network namespaces), equal to the embedded run.

use super::*;

/// Issue 15: a swarm over three "hosts" (network namespaces on a bridge, made here), discovery
/// on their subnet only: the arena and robots 0–1 on one, robots 2–3 and 4–5 on the others,
/// each part started by its own `evoswarm launch --robot-ids` (the last by `swarm.sh --ids`);
/// the lockstep run is the embedded run, line by line of the trace.
#[test]
fn a_swarm_over_three_hosts_is_the_embedded_run() {
    let base = tmp("hosts");
    let e = base.join("embedded");
    let mut args = vec![
        "--seed",
        "4",
        "--set",
        "robots=6",
        "--set",
        "cycles=1500",
        "--set",
        "record.interval=50",
        "--set",
        "record.trace=true",
    ];
    args.extend_from_slice(EVOLVING);
    embedded(&e, &args);
    let node_args = format!(
        "--set distributed.discovery=subnet --set 'distributed.networks=[\"10.77.0.0/24\"]' {}",
        args.join(" ")
    );
    let launch = format!(
        "{} launch --quiet --netns host --domain-id 54 --bin-dir {} {node_args}",
        evoswarm_bin(),
        bin_dir().display(),
    );
    let swarm_sh = format!(
        "env EVOSWARM_BIN={} {}/launch_scripts/swarm.sh -n 6 --host-net -d 54 -r 0",
        bin_dir().display(),
        env!("CARGO_MANIFEST_DIR")
    );
    let out = |h: u32| base.join(format!("h{h}")).display().to_string();
    // /run/netns on a tmpfs of this mount namespace: nothing of it stays on the machine.
    let script = format!(
        r#"set -e
        mkdir -p /run/netns && mount -t tmpfs tmpfs /run/netns
        ip link set lo up
        ip link add br0 type bridge mcast_snooping 0 && ip link set br0 up
        for h in 1 2 3; do
          ip netns add h$h
          ip link add veth$h type veth peer name eth0 netns h$h
          ip link set veth$h master br0 up
          ip -n h$h addr add 10.77.0.$h/24 dev eth0
          ip -n h$h link set eth0 up multicast on && ip -n h$h link set lo up
          ip -n h$h route add 224.0.0.0/4 dev eth0
        done
        ip netns exec h2 {launch} --out {h2} --no-arena --robot-ids 2..3 & two=$!
        ip netns exec h3 {swarm_sh} -o {h3} --ids 4..5 --no-arena -- {node_args} & three=$!
        ip netns exec h1 {launch} --out {h1} --robot-ids 0..1
        wait $two && wait $three"#,
        h1 = out(1),
        h2 = out(2),
        h3 = out(3),
    );
    ran(
        Command::new("unshare").args(["-rmn", "sh", "-c", &script]),
        "the three hosts",
    );
    let d = base.join("h1");
    same_results(&e, &d);
    assert!(summary(&d)["execution"].get("missing_robots").is_none());
    // Each host keeps the logs and states of its own robots only.
    for (h, robots) in [(2, [2, 3]), (3, [4, 5])] {
        let logs = base.join(format!("h{h}/logs"));
        for i in 0..6 {
            let has = logs.join(format!("robot_{i}.log")).exists();
            assert_eq!(has, robots.contains(&i), "host {h}, robot {i}");
        }
    }
}
