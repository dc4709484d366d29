//! A swarm spread over several hosts (network namespaces), equal to the embedded run.

use super::*;

/// Three "hosts" (network namespaces h1, h2, h3 on a bridge, made here in a mount namespace of
/// its own, so that nothing of them stays on the machine), discovery on their subnet
/// 10.77.0.0/24 only; `parts[h]` is the shell command that starts host h + 1's part of the
/// swarm, h1's with the arena. Waits for all three.
fn on_three_hosts(parts: [String; 3]) {
    let [h1, h2, h3] = parts;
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
        ip netns exec h2 {h2} & two=$!
        ip netns exec h3 {h3} & three=$!
        ip netns exec h1 {h1}
        wait $two && wait $three"#
    );
    ran(
        Command::new("unshare").args(["-rmn", "sh", "-c", &script]),
        "the three hosts",
    );
}

/// The node arguments of a swarm on the three hosts' subnet, with the run's `args`.
fn subnet_args(args: &[&str]) -> String {
    format!(
        "--set distributed.discovery=subnet --set 'distributed.networks=[\"10.77.0.0/24\"]' {}",
        args.join(" ")
    )
}

/// The node arguments of host `h`'s part of a swarm over Zenoh on the three hosts: its nodes
/// are clients of its own router, on its address, and the routers of hosts 2 and 3 join host
/// 1's; with the run's `args`.
fn zenoh_args(h: u32, args: &[&str]) -> String {
    let join = match h {
        1 => String::new(),
        _ => "--set 'distributed.zenoh_routers=[\"tcp/10.77.0.1:7447\"]'".into(),
    };
    format!(
        "--set distributed.middleware=zenoh --set distributed.zenoh_router=tcp/10.77.0.{h}:7447 \
         {join} {}",
        args.join(" ")
    )
}

/// `evoswarm launch` of one host's part (`--netns host`, DDS domain `domain`).
fn launch_part(domain: u16, node_args: &str, out: &Path, part: &str) -> String {
    format!(
        "{} launch --quiet --netns host --domain-id {domain} --bin-dir {} {node_args} --out {} {part}",
        evoswarm_bin(),
        bin_dir().display(),
        out.display()
    )
}

/// The run the 6-robot three-host tests launch: 1,500 evolving cycles, traced.
fn six_robots() -> Vec<&'static str> {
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
    args
}

/// Issue 15: a swarm over three "hosts" (network namespaces on a bridge, made here), discovery
/// on their subnet only: the arena and robots 0–1 on one, robots 2–3 and 4–5 on the others,
/// each part started by its own `evoswarm launch --robot-ids` (the last by `swarm.sh --ids`);
/// the lockstep run is the embedded run, line by line of the trace.
#[test]
fn a_swarm_over_three_hosts_is_the_embedded_run() {
    let base = tmp("hosts");
    let e = base.join("embedded");
    let args = six_robots();
    embedded(&e, &args);
    let node_args = subnet_args(&args);
    let swarm_sh = format!(
        "env EVOSWARM_BIN={} {}/launch_scripts/swarm.sh -n 6 --host-net -d 54 -r 0",
        bin_dir().display(),
        env!("CARGO_MANIFEST_DIR")
    );
    let out = |h: u32| base.join(format!("h{h}"));
    on_three_hosts([
        launch_part(54, &node_args, &out(1), "--robot-ids 0..1"),
        launch_part(54, &node_args, &out(2), "--no-arena --robot-ids 2..3"),
        format!(
            "{swarm_sh} -o {} --ids 4..5 --no-arena -- {node_args}",
            out(3).display()
        ),
    ]);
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

/// Issue 30: the same over Zenoh: a router per host, the robots and the arena clients of their
/// own host's router, the routers joined to host 1's; the run is the embedded run.
#[test]
fn a_swarm_over_zenoh_on_three_hosts_is_the_embedded_run() {
    let base = tmp("hosts-zenoh");
    let e = base.join("embedded");
    let args = six_robots();
    embedded(&e, &args);
    let out = |h: u32| base.join(format!("h{h}"));
    on_three_hosts([
        launch_part(56, &zenoh_args(1, &args), &out(1), "--robot-ids 0..1"),
        launch_part(
            56,
            &zenoh_args(2, &args),
            &out(2),
            "--no-arena --robot-ids 2..3",
        ),
        launch_part(
            56,
            &zenoh_args(3, &args),
            &out(3),
            "--no-arena --robot-ids 4..5",
        ),
    ]);
    let d = out(1);
    same_results(&e, &d);
    assert!(summary(&d)["execution"].get("missing_robots").is_none());
    for h in 1..=3 {
        assert!(
            out(h).join("logs/router.log").exists(),
            "host {h} started no router"
        );
    }
}

/// Issue 30: 240 robots, twice what one host holds, 80 on each of the three hosts (the arena
/// with the first 80): they start within 30 s and 500 lockstep cycles are the embedded run.
/// Long (minutes on 2 cores): run by itself, `cargo nextest run --cargo-profile release
/// --run-ignored only -E 'test(three_hosts_240)' --no-capture` (README, "Large swarms").
#[test]
#[ignore]
fn three_hosts_240_robots_start_within_30_s_and_are_the_embedded_run() {
    three_hosts_240("dds");
}

/// Issue 30: the 240 robots over Zenoh (a router per host, joined to host 1's). Long, like the
/// DDS one: `cargo nextest run --cargo-profile release --run-ignored only -E
/// 'test(three_hosts_240)' --no-capture` runs both.
#[test]
#[ignore]
fn three_hosts_240_robots_over_zenoh_start_within_30_s_and_are_the_embedded_run() {
    three_hosts_240("zenoh");
}

/// 240 robots, 80 per host, on `middleware` (dds: discovery on the subnet; zenoh: a router per
/// host): they start within 30 s and 500 lockstep cycles are the embedded run.
fn three_hosts_240(middleware: &str) {
    let base = tmp(&format!("hosts-240-{middleware}"));
    let e = base.join("embedded");
    let args = [
        "--seed",
        "30",
        "--set",
        "robots=240",
        "--set",
        "cycles=500",
        "--set",
        "record.interval=50",
        "--set",
        "distributed.start_timeout_s=180",
    ];
    embedded(&e, &args);
    let node_args = |h: u32| match middleware {
        "zenoh" => zenoh_args(h, &args),
        _ => subnet_args(&args),
    };
    let out = |h: u32| base.join(format!("h{h}"));
    let started = std::time::Instant::now();
    on_three_hosts([
        launch_part(55, &node_args(1), &out(1), "--robot-ids 0..79"),
        launch_part(55, &node_args(2), &out(2), "--no-arena --robot-ids 80..159"),
        launch_part(
            55,
            &node_args(3),
            &out(3),
            "--no-arena --robot-ids 160..239",
        ),
    ]);
    let d = out(1);
    same_results(&e, &d);
    let exec = &summary(&d)["execution"];
    assert!(exec.get("missing_robots").is_none(), "{exec}");
    let startup = exec["startup_s"].as_f64().unwrap();
    eprintln!(
        "240 robots on three hosts over {middleware}: start-up {startup:.1} s, {:.0} lockstep cycles/s, {:.0} s \
         in all",
        exec["cycles_per_s"].as_f64().unwrap_or(f64::NAN),
        started.elapsed().as_secs_f64()
    );
    assert!(startup < 30.0, "start-up {startup} s");
}
