//! The distributed swarm: arena_node and robot_node as separate processes, spawned by
//! `evoswarm launch` or by `launch_scripts/swarm.sh` from the shell. Every test runs its swarm
//! in a private network namespace of its own (the launchers' default) and in a DDS domain of
//! its own, so tests may run in parallel without hearing each other.

use crate::util::{evoswarm_bin, rows, run_part};
use nix::sys::signal::Signal;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

pub(crate) fn bin_dir() -> PathBuf {
    let arena = PathBuf::from(env!("CARGO_BIN_EXE_arena_node"));
    let robot = PathBuf::from(env!("CARGO_BIN_EXE_robot_node"));
    assert_eq!(arena.parent(), robot.parent());
    arena.parent().unwrap().to_path_buf()
}

fn tmp(name: &str) -> PathBuf {
    crate::util::tmp("dist", name)
}

/// A run long enough for many behaviour mutations (t_mut = 20), translator mutations that
/// change the translator (t_trans = 100 at ε_trans = 1 %) and reproduction epochs (t_repr = 50).
pub const EVOLVING: &[&str] = &[
    "--set",
    "brain.t_mut=20",
    "--set",
    "brain.t_trans=100",
    "--set",
    "brain.t_repr=50",
    "--set",
    "brain.translator_mutation.epsilon=0.01",
];

fn launch(domain: u16, out: &Path, args: &[&str]) -> Output {
    let o = Command::new(evoswarm_bin())
        .arg("launch")
        .args(["--quiet", "--domain-id", &domain.to_string(), "--out"])
        .arg(out)
        .arg("--bin-dir")
        .arg(bin_dir())
        .args(args)
        .output()
        .expect("evoswarm launch runs");
    assert!(
        o.status.success(),
        "evoswarm launch {args:?} failed: {}\narena log:\n{}",
        String::from_utf8_lossy(&o.stderr),
        std::fs::read_to_string(out.join("logs/arena.log")).unwrap_or_default()
    );
    o
}

pub(crate) fn embedded(out: &Path, args: &[&str]) {
    let o = Command::new(evoswarm_bin())
        .args(["run", "--quiet", "--out"])
        .arg(out)
        .args(args)
        .output()
        .expect("evoswarm run runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Robot `i`'s log in the results folder `out`.
fn robot_log(out: &Path, i: u32) -> String {
    std::fs::read_to_string(out.join(format!("logs/robot_{i}.log"))).unwrap()
}

pub(crate) fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// Runs the same configuration embedded and as a lockstep distributed swarm (8 robots, 2000
/// cycles, seed `seed`, DDS domain `domain`) and checks that they are the same run, line by line of the trace;
/// returns the distributed summary.
fn same_run(domain: u16, name: &str, seed: &str, extra: &[&str]) -> serde_json::Value {
    let base = tmp(name);
    let mut args = vec![
        "--seed",
        seed,
        "--set",
        "robots=8",
        "--set",
        "cycles=2000",
        "--set",
        "record.interval=50",
        "--set",
        "record.trace=true",
    ];
    args.extend_from_slice(EVOLVING);
    args.extend_from_slice(extra);
    embedded(&base.join("embedded"), &args);
    launch(domain, &base.join("distributed"), &args);
    let (e, d) = (base.join("embedded"), base.join("distributed"));
    // Poses, fitness, genes and automata of every robot after every cycle.
    let trace = std::fs::read_to_string(e.join("trace.csv")).unwrap();
    assert_eq!(trace.lines().count(), 2001);
    same_results(&e, &d);
    let s = summary(&d);
    assert_eq!(s["execution"]["runner"], "distributed");
    assert!(s["execution"].get("missing_robots").is_none());
    s
}

#[test]
fn lockstep_gives_the_embedded_run_cycle_by_cycle() {
    let s = same_run(21, "equivalence", "4", &[]);
    // The run did evolve: mutations, translator changes and adoptions all happened.
    let fin = &s["final"];
    assert!(fin["behaviour_changes"].as_u64().unwrap() > 50, "{fin}");
    assert!(fin["translator_changes"].as_u64().unwrap() > 0, "{fin}");
    assert!(fin["adoptions"].as_u64().unwrap() > 8, "{fin}");
    assert_eq!(s["epochs"], 40);
}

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

/// Issue 16: the clock-free variants are the same run distributed as embedded.
#[test]
fn encounters_memory_and_recombination_give_the_embedded_run_in_lockstep() {
    // Seed 17: a run in which memory genomes come back (2 times; most short runs earn no
    // positive fitness to remember).
    let s = same_run(
        27,
        "encounters",
        "17",
        &[
            "--set",
            "brain.selection=encounters",
            "--set",
            "brain.memory=true",
            "--set",
            "brain.recombination=0.5",
            // The byte reading of M (issue 27 made `gene` the default): its frequent changes
            // give the memory genome something to restore in a short run.
            "--set",
            "brain.behaviour_mutation.scope=byte",
            "--set",
            "brain.translator_mutation.scope=byte",
        ],
    );
    let fin = &s["final"];
    assert!(fin["adoptions"].as_u64().unwrap() > 8, "{fin}");
    assert!(fin["recombinations"].as_u64().unwrap() > 8, "{fin}");
    assert!(fin["memory_restores"].as_u64().unwrap() > 0, "{fin}");
    // Robots reproduce on their own timers: far more reproduction cycles than 2000 / 50.
    assert!(s["epochs"].as_u64().unwrap() > 200, "{}", s["epochs"]);
}

/// Issue 27: the `blocks` universal translator is the same run distributed as embedded (its
/// start genes travel in the first offers, and the flexible GPM evolves it).
#[test]
fn the_blocks_translator_gives_the_embedded_run_in_lockstep() {
    let s = same_run(60, "blocks", "5", &["--set", "brain.universal=blocks"]);
    let fin = &s["final"];
    assert!(fin["adoptions"].as_u64().unwrap() > 8, "{fin}");
    assert!(fin["translator_changes"].as_u64().unwrap() > 0, "{fin}");
    // Blocks' 25 states (not triples' 17) at the start, evolved from there.
    assert!(
        fin["mean_translator_states"].as_f64().unwrap() > 17.0,
        "{fin}"
    );
}

/// Issue 27: the gene reading of mutation M (one event reaches every byte) is the same run
/// distributed as embedded.
#[test]
fn the_gene_reading_of_mutation_gives_the_embedded_run_in_lockstep() {
    let s = same_run(
        61,
        "gene-scope",
        "6",
        &[
            "--set",
            "brain.behaviour_mutation.scope=gene",
            "--set",
            "brain.translator_mutation.scope=gene",
            "--set",
            "brain.behaviour_mutation.epsilon=0.05",
        ],
    );
    let fin = &s["final"];
    assert!(fin["behaviour_changes"].as_u64().unwrap() > 50, "{fin}");
    assert!(fin["adoptions"].as_u64().unwrap() > 8, "{fin}");
}

/// Issue 27: fitness measured afresh after every change of genome is the same run distributed
/// as embedded.
#[test]
fn fresh_fitness_gives_the_embedded_run_in_lockstep() {
    let s = same_run(62, "fresh", "7", &["--set", "brain.fresh_fitness=change"]);
    let fin = &s["final"];
    assert!(fin["adoptions"].as_u64().unwrap() > 8, "{fin}");
    assert!(fin["behaviour_changes"].as_u64().unwrap() > 50, "{fin}");
}

/// The child processes of `pid` (from /proc).
fn children(pid: u32) -> Vec<u32> {
    std::fs::read_to_string(format!("/proc/{pid}/task/{pid}/children"))
        .unwrap_or_default()
        .split_whitespace()
        .filter_map(|p| p.parse().ok())
        .collect()
}

fn cmdline(pid: u32) -> String {
    std::fs::read(format!("/proc/{pid}/cmdline"))
        .map(|b| String::from_utf8_lossy(&b).replace('\0', " "))
        .unwrap_or_default()
}

/// Every process below `pid` (children, their children, …).
fn descendants(pid: u32) -> Vec<u32> {
    let mut all = children(pid);
    let mut k = 0;
    while k < all.len() {
        let more = children(all[k]);
        all.extend(more);
        k += 1;
    }
    all
}

/// The process below `pid` whose command line contains `what`, once the run in `out` has
/// written more than `rows` rows of its time series.
fn process_once(pid: u32, what: &str, out: &Path, rows: usize) -> u32 {
    let mut found = None;
    let ok = wait_for(Duration::from_secs(60), || {
        found = descendants(pid)
            .into_iter()
            .find(|c| cmdline(*c).contains(what));
        let written =
            std::fs::read_to_string(out.join("timeseries.csv")).map_or(0, |t| t.lines().count());
        found.is_some() && written > rows
    });
    assert!(ok, "{what} or row {rows} never came");
    found.unwrap()
}

/// `program` (with the arguments the caller adds) in a private network namespace with a
/// multicast loopback, as the launchers make one.
pub(crate) fn in_private_netns(program: &str) -> Command {
    let mut c = Command::new("unshare");
    c.args(["-rn", "sh", "-c"])
        .arg(format!(
            "{} && exec \"$@\"",
            evoswarm::ros::launch::NETNS_SETUP
        ))
        .args(["sh", program]);
    c
}

/// Sends `sig` to process `pid` of this test's own swarm.
fn signal(pid: u32, sig: Signal) {
    let pid = nix::unistd::Pid::from_raw(pid as i32);
    nix::sys::signal::kill(pid, sig).expect("kill(2)");
}

/// Stops process `pid` (SIGSTOP) for `how_long`, then lets it go on (SIGCONT).
fn pause(pid: u32, how_long: Duration) {
    signal(pid, Signal::SIGSTOP);
    std::thread::sleep(how_long);
    signal(pid, Signal::SIGCONT);
}

/// Waits for a launch that must succeed; its output (the error shows its standard error).
/// Runs `c` (`what` names it), asserts that it succeeded (showing both its outputs if not), and
/// returns its standard output.
fn ran(c: &mut Command, what: &str) -> String {
    let o = c.output().unwrap_or_else(|e| panic!("{what}: {e}"));
    let (so, se) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(o.status.success(), "{what} failed:\n{so}\n{se}");
    so.into_owned()
}

fn succeeds(launcher: Child) -> Output {
    let out = launcher.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Waits until `cond` or `limit`; whether it held.
fn wait_for(limit: Duration, mut cond: impl FnMut() -> bool) -> bool {
    let start = Instant::now();
    while start.elapsed() < limit {
        if cond() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    false
}

fn swarm_sh(domain: u16, out: &Path, n: usize, respawn: u32, node_args: &[&str]) -> Child {
    Command::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/launch_scripts/swarm.sh"
    ))
    .args(["-n", &n.to_string(), "-d", &domain.to_string()])
    .args(["-r", &respawn.to_string(), "-o"])
    .arg(out)
    .arg("--")
    .args(node_args)
    .env("EVOSWARM_BIN", bin_dir())
    // The nodes' own reports (cycles, offers missed) in their logs; rustdds stays at warn.
    .env("RUST_LOG", "warn,evoswarm=info")
    .stdout(Stdio::null())
    .stderr(Stdio::piped())
    .spawn()
    .expect("swarm.sh starts")
}

/// Kills robot 2 of a 6-robot swarm (DDS domain `domain`) once it is under way; checks that the
/// run goes on to the end without it. Returns the results folder.
fn kill_robot_2(domain: u16, name: &str, respawn: u32, extra: &[&str]) -> PathBuf {
    let out = tmp(name);
    let mut args = vec![
        "--seed",
        "2",
        "--set",
        "cycles=4000",
        "--set",
        "record.interval=10",
        "--set",
        "distributed.timeout_s=0.5",
        "--set",
        "distributed.offer_timeout_s=0.2",
    ];
    args.extend_from_slice(EVOLVING);
    args.extend_from_slice(extra);
    let mut sh = swarm_sh(domain, &out, 6, respawn, &args);
    let pid = sh.id();
    // Robot 2's process, once the run is under way (a few rows of the time series).
    let victim = process_once(pid, "robot_node --robot 2 ", &out, 20);
    signal(victim, Signal::SIGKILL);
    let status = sh.wait().unwrap();
    let mut err = String::new();
    std::io::Read::read_to_string(sh.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert!(status.success(), "swarm.sh: {status}\n{err}");
    let s = summary(&out);
    assert_eq!(s["cycles"], 4000, "the run went on to the end");
    let log = std::fs::read_to_string(out.join("logs/arena.log")).unwrap();
    if respawn == 0 {
        assert!(log.contains("robot 2 missing"), "{log}");
        assert_eq!(s["execution"]["missing_robots"], serde_json::json!([2]));
    } else {
        // Started again, it came back from its state (the arena may not even have given up on
        // it: a restart takes less than distributed.timeout_s).
        assert!(s["execution"].get("missing_robots").is_none(), "{s}");
        assert_eq!(s["execution"]["rejoined"], 1, "{}", s["execution"]);
        assert!(err.contains("robot 2 exited"), "{err}");
        let robot = robot_log(&out, 2);
        assert!(robot.contains("continuing after cycle"), "{robot}");
    }
    // The others went on evolving after the kill.
    let rows = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let last = rows.lines().last().unwrap();
    assert!(last.starts_with("4000,"), "{last}");
    out
}

#[test]
fn a_robot_killed_with_sigkill_does_not_stop_the_run() {
    kill_robot_2(22, "fault", 0, &[]);
}

/// Issue 12: swarm.sh starts a robot that died again, and it continues from its state.
#[test]
fn swarm_sh_starts_a_killed_robot_again() {
    kill_robot_2(36, "fault-respawn", 3, &[]);
}

/// Issue 16: with encounter selection nobody waits for the offer of a robot that is gone (the
/// arena lists only robots whose operation said they offered), so no survivor misses one.
#[test]
fn in_encounters_nobody_waits_for_a_killed_robot() {
    let out = kill_robot_2(
        28,
        "fault-encounters",
        0,
        &["--set", "brain.selection=encounters"],
    );
    for i in [0, 1, 3, 4, 5] {
        let log = robot_log(&out, i);
        assert!(
            log.contains("4000 cycles, 0 neighbour offers missed"),
            "robot {i}: {log}"
        );
    }
}

#[test]
fn thirty_robot_processes_run_the_embedded_run() {
    let base = tmp("smoke30");
    let args = ["--seed", "3", "--set", "cycles=400"];
    launch(23, &base.join("d"), &args);
    embedded(&base.join("e"), &args);
    let s = summary(&base.join("d"));
    assert_eq!(s["robots"], 30);
    assert_eq!(run_part(&base.join("d")), run_part(&base.join("e")));
    let logs: Vec<_> = std::fs::read_dir(base.join("d/logs")).unwrap().collect();
    assert_eq!(
        logs.len(),
        30 + 2,
        "a log per process and the launch configuration"
    );
}

/// Waits until `launcher` runs `nodes` node processes and its arena is ready, sends it SIGTERM,
/// and checks that it exits with 143 and leaves no process behind.
fn stops_every_process_on_sigterm(mut launcher: Child, out: &Path, nodes: usize) {
    let pid = launcher.id();
    let mut kids = Vec::new();
    let up = wait_for(Duration::from_secs(60), || {
        kids = descendants(pid);
        let running = kids
            .iter()
            .filter(|k| cmdline(**k).contains("_node"))
            .count();
        running == nodes
            && std::fs::read_to_string(out.join("logs/arena.log"))
                .is_ok_and(|l| l.contains("ready"))
    });
    assert!(up, "the swarm did not start: {kids:?}");
    signal(pid, Signal::SIGTERM);
    let status = launcher.wait().unwrap();
    assert_eq!(status.code(), Some(143));
    let gone = wait_for(Duration::from_secs(10), || {
        kids.iter()
            .all(|k| !Path::new(&format!("/proc/{k}")).exists() || cmdline(*k).is_empty())
    });
    assert!(
        gone,
        "orphans left: {:?}",
        kids.iter().map(|k| cmdline(*k)).collect::<Vec<_>>()
    );
}

#[test]
fn launch_stops_every_process_on_sigterm() {
    let out = tmp("sigterm");
    let launcher = Command::new(evoswarm_bin())
        .args(["launch", "--robots", "4", "--domain-id", "24", "--out"])
        .arg(&out)
        .arg("--bin-dir")
        .arg(bin_dir())
        .args(["--set", "cycles=100000000"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    stops_every_process_on_sigterm(launcher, &out, 5);
}

#[test]
fn bad_launch_options_name_the_field() {
    let o = Command::new(evoswarm_bin())
        .args(["launch", "--robots", "500", "--bin-dir"])
        .arg(bin_dir())
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("robots = 500") && err.contains("1..=119"),
        "{err}"
    );
    let o = Command::new(env!("CARGO_BIN_EXE_robot_node"))
        .args(["--set", "robots=4", "--ros-args", "-r", "__ns:=/robot_9"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("robot = 9 is out of range"), "{err}");
    // Issue 15: a part of a swarm past its robots, a network that is none, a network this host
    // has no interface in.
    let fails = |bin: &str, args: &[&str], want: &str| {
        let o = Command::new(bin).args(args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(want), "{args:?}: {err}");
    };
    let evoswarm = evoswarm_bin().to_string();
    let bins = bin_dir().display().to_string();
    fails(
        &evoswarm,
        &[
            "launch",
            "--robots",
            "4",
            "--robot-ids",
            "2..5",
            "--bin-dir",
            &bins,
        ],
        "--robot-ids 2..5 is out of range (allowed: within 0..3 for robots = 4)",
    );
    fails(
        &evoswarm,
        &["launch", "--robot-ids", "5..2"],
        "FIRST is after LAST",
    );
    fails(
        &evoswarm,
        &["launch", "--resume", "/nonexistent", "--no-arena"],
        "a part of one (--robot-ids, --no-arena) cannot be resumed yet",
    );
    let robot = env!("CARGO_BIN_EXE_robot_node");
    fails(
        robot,
        &[
            "--robot",
            "0",
            "--set",
            "distributed.networks=[\"10.77.0/24\"]",
        ],
        "distributed.networks: \"10.77.0/24\" is not a network",
    );
    fails(
        robot,
        &[
            "--robot",
            "0",
            "--set",
            "distributed.discovery=subnet",
            "--set",
            "distributed.networks=[\"10.199.0.0/16\"]",
        ],
        "this host has no interface in them",
    );
}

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

/// Runs the Python script `tests/interop/<name>.py` in a private network namespace with the
/// node binaries, a results folder `out` and DDS domain `domain` (then `extra`); checks that it
/// says `<name>: ok` and returns its standard output.
fn interop(name: &str, out: &Path, domain: u16, extra: &[&str]) -> String {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/interop/{name}.py"));
    let mut c = in_private_netns("python3");
    c.arg(script)
        .arg("--bin-dir")
        .arg(bin_dir())
        .arg("--out")
        .arg(out)
        .args(["--domain", &domain.to_string()])
        .args(extra);
    let so = ran(&mut c, &format!("{name}.py"));
    assert!(so.contains(&format!("{name}: ok")), "{so}");
    so
}

/// Runs `tests/interop/cyclone_interop.py` with `--link link`; its standard output.
fn cyclone_interop(link: &str, domain: u16) -> String {
    let out = tmp(&format!("cyclone-{link}"));
    interop("cyclone_interop", &out, domain, &["--link", link])
}

#[test]
fn cyclone_dds_reads_and_writes_the_swarm_topics() {
    // Eclipse Cyclone DDS (an independent DDS implementation, the default of several ROS 2
    // distributions) decodes the topics from the .msg files and plays a robot the arena accepts.
    cyclone_interop("dds", 25);
}

/// Issue 17: on the same-host link the robots' bodies leave DDS, and a tool still sees every
/// topic (perception and operation every `viz_interval` cycles).
#[test]
fn cyclone_dds_sees_the_topics_of_a_swarm_on_the_local_link() {
    let so = cyclone_interop("local", 26);
    // Cycles 10, 20 … 300 (the script checks that the operations are of those cycles too).
    assert!(so.contains("(local link): 30 perceptions"), "{so}");
}

#[test]
fn realtime_steps_on_the_clock_whatever_arrives() {
    let out = tmp("realtime");
    let args = [
        "--robots",
        "4",
        "--set",
        "cycles=300",
        "--set",
        "distributed.clock=realtime",
        "--set",
        "distributed.period_ms=5",
    ];
    launch(26, &out, &args);
    let s = summary(&out);
    assert_eq!(s["cycles"], 300);
    // The arena cannot run ahead of its clock: 300 periods of 5 ms at least.
    let wall = s["execution"]["wall_time_s"].as_f64().unwrap();
    assert!(wall >= 1.5, "{wall} s for 300 cycles of 5 ms");
    let rows = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    assert_eq!(rows.lines().count(), 1 + 3);
}

/// Issue 15: the robot node runs unchanged against a driver written apart from it (Python,
/// Cyclone DDS, its own box world and kinematics) over the standard interfaces: Range readings,
/// Twist commands, its own clock; it evolves, and drops the two malformed readings.
#[test]
fn a_robot_evolves_against_an_independent_standard_driver() {
    interop("standard_driver", &tmp("standard-driver"), 40, &[]);
}

/// Issue 15: `launch_scripts/swarm.launch.py` (launch_ros `Node` actions in namespaces) checked
/// with stand-ins for ROS 2's launch modules, and the swarm run from the command lines that
/// launch_ros builds for those Nodes.
#[test]
fn the_ros2_launch_file_runs_a_swarm() {
    let so = interop("launch_file", &tmp("launch-file"), 43, &[]);
    assert!(so.contains("launch_file: ok: 4 Nodes"), "{so}");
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

/// Issue 15: 100 robot processes on one host (the arena refuses more than 119). Their start
/// never completed before (76–79 of 100 ready after 400 s); now they start, and the lockstep
/// run is the embedded run.
#[test]
fn a_swarm_of_100_robots_starts_and_is_the_embedded_run() {
    let base = tmp("hundred");
    let args = [
        "--seed",
        "8",
        "--set",
        "robots=100",
        "--set",
        "cycles=200",
        "--set",
        "record.interval=50",
        "--set",
        "distributed.link=local",
        "--set",
        "distributed.start_timeout_s=180",
    ];
    let (e, d) = (base.join("embedded"), base.join("distributed"));
    embedded(&e, &args);
    launch(42, &d, &args);
    same_results(&e, &d);
    let exec = &summary(&d)["execution"];
    assert!(exec.get("missing_robots").is_none(), "{exec}");
    eprintln!("100 robots: start-up {} s", exec["startup_s"]);
}

#[test]
fn swarm_sh_stops_every_process_on_sigterm() {
    let out = tmp("sh-sigterm");
    let sh = swarm_sh(27, &out, 3, 3, &["--set", "cycles=100000000"]);
    stops_every_process_on_sigterm(sh, &out, 4);
}

/// Issue 12: an arena whose robots never came ran cycles of nobody, wrote a summary and exited
/// 0. Now it names the robots that were not ready, exits non-zero and writes no summary.
#[test]
fn a_start_without_robots_fails_and_names_them() {
    let out = tmp("no-robots");
    let arena = bin_dir().join("arena_node");
    let o = in_private_netns(&arena.display().to_string())
        .args(["--quiet", "--set", "robots=3", "--set"])
        .args([
            "distributed.start_timeout_s=0.5",
            "--domain-id",
            "29",
            "--out",
        ])
        .arg(&out)
        .output()
        .expect("unshare and arena_node run");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("only 0 of 3 robots were ready") && err.contains("not ready: [0, 1, 2]"),
        "{err}"
    );
    assert!(!out.join("summary.json").exists());
}

/// A lockstep run of 6 robots long enough to kill things in (12,000 cycles, checkpoints every
/// 1,500), with timeouts that outlast a restart: what issue 12's fault tests share.
fn faulty_run_args() -> Vec<&'static str> {
    let mut args = vec![
        "--seed",
        "6",
        "--set",
        "robots=6",
        "--set",
        "cycles=12000",
        "--set",
        "record.interval=50",
        "--set",
        "record.trace=true",
        "--set",
        "distributed.timeout_s=30",
        "--set",
        "distributed.offer_timeout_s=30",
        "--set",
        "distributed.checkpoint_interval=1500",
    ];
    args.extend_from_slice(EVOLVING);
    args
}

/// `evoswarm launch` of `args` into `out`, not waited for.
fn spawn_launch(domain: u16, out: &Path, args: &[&str]) -> Child {
    Command::new(evoswarm_bin())
        .arg("launch")
        .args(["--quiet", "--domain-id", &domain.to_string(), "--out"])
        .arg(out)
        .arg("--bin-dir")
        .arg(bin_dir())
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("evoswarm launch starts")
}

/// A number in `lo..hi` that differs from run to run (the test prints what it drew).
fn random_in(lo: usize, hi: usize) -> usize {
    lo + crate::util::nanos() % (hi - lo)
}

/// Checks that the trace (where `a` has one), time series, trajectory, best automata and
/// summaries (outside `execution`) of `a` and `b` are the same.
pub(crate) fn same_results(a: &Path, b: &Path) {
    let files = [
        "trace.csv",
        "timeseries.csv",
        "trajectory.csv",
        "best.marb",
        "best.mapt",
    ];
    let traced = a.join("trace.csv").exists();
    crate::util::same_files(a, b, &files[usize::from(!traced)..]);
    assert_eq!(run_part(a), run_part(b));
}

/// Issue 12: a robot killed with SIGKILL stayed dead, and started again by hand it began from
/// the start genome. Now `launch` starts it again, it continues from its state file and
/// journal, and the lockstep run is still the embedded run, line by line of the trace.
#[test]
fn killed_robots_come_back_with_their_genomes_and_the_run_stays_the_embedded_run() {
    rejoin(30, "rejoin", &[]);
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

/// Kills robots 3 and 5 (SIGKILL) at random cycles of a launched run of `faulty_run_args` and
/// `extra`; they come back, and the run is the embedded run.
fn rejoin(domain: u16, name: &str, extra: &[&str]) {
    let base = tmp(name);
    let mut args = faulty_run_args();
    args.extend_from_slice(extra);
    let (d, e) = (base.join("distributed"), base.join("embedded"));
    let launcher = spawn_launch(domain, &d, &args);
    let pid = launcher.id();
    for (robot, at) in [(3, random_in(20, 100)), (5, random_in(120, 200))] {
        let victim = process_once(pid, &format!("robot_node --robot {robot} "), &d, at);
        eprintln!("killing robot {robot} at about cycle {}", rows(&d) * 50);
        signal(victim, Signal::SIGKILL);
    }
    succeeds(launcher);
    embedded(&e, &args);
    same_results(&d, &e);
    let s = summary(&d);
    assert_eq!(s["execution"]["rejoined"], 2, "{}", s["execution"]);
    assert!(
        s["execution"].get("deviation").is_none(),
        "{}",
        s["execution"]
    );
    for robot in [3, 5] {
        let log = robot_log(&d, robot);
        assert!(
            log.contains("continuing after cycle"),
            "robot {robot}: {log}"
        );
    }
}

/// Issue 12: a killed arena lost the run. Now the arena writes checkpoints and the robots keep
/// their states of the same cycles: every process of the swarm is killed (SIGKILL) at a random
/// cycle, `launch --resume` continues from the newest checkpoint, is stopped by SIGTERM (an
/// interrupted summary) and resumed again, and the results are those of the run that was never
/// interrupted.
#[test]
fn a_killed_swarm_resumes_to_the_uninterrupted_run() {
    let base = tmp("resume");
    let args = faulty_run_args();
    let (d, e) = (base.join("distributed"), base.join("embedded"));
    let launcher = spawn_launch(31, &d, &args);
    let pid = launcher.id();
    let at = random_in(40, 200);
    assert!(
        wait_for(Duration::from_secs(60), || rows(&d) > at),
        "row {at} never came"
    );
    let mut all = children(pid);
    all.push(pid);
    eprintln!(
        "killing {} processes at about cycle {}",
        all.len(),
        rows(&d) * 50
    );
    for p in &all {
        signal(*p, Signal::SIGKILL);
    }
    let _ = launcher.wait_with_output();
    assert!(!d.join("summary.json").exists());
    // A fresh launch into the interrupted run's folder is refused, naming --resume.
    let o = Command::new(evoswarm_bin())
        .args(["launch", "--quiet", "--out"])
        .arg(&d)
        .arg("--bin-dir")
        .arg(bin_dir())
        .args(&args)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--resume"));
    let resume = || {
        Command::new(evoswarm_bin())
            .args(["launch", "--quiet", "--domain-id", "31", "--resume"])
            .arg(&d)
            .arg("--bin-dir")
            .arg(bin_dir())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    // SIGTERM to the resumed launch, later: the arena ends the cycle under way and writes the
    // summary so far, marked interrupted; the launch says how to go on and exits 143.
    let launcher = resume();
    let at = random_in(at + 10, at + 30);
    assert!(
        wait_for(Duration::from_secs(60), || rows(&d) > at),
        "row {at} never came"
    );
    signal(launcher.id(), Signal::SIGTERM);
    let o = launcher.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(143), "{err}");
    let c = summary(&d)["execution"]["interrupted_after"]
        .as_u64()
        .unwrap_or_else(|| panic!("no interrupted summary: {err}"));
    eprintln!("terminated after cycle {c}");
    assert!(
        err.contains(&format!("the run stopped after cycle {c} of 12000")),
        "{err}"
    );
    succeeds(resume());
    embedded(&e, &args);
    same_results(&d, &e);
    let s = summary(&d);
    // The second resume goes on from the newest checkpoint before the SIGTERM (every 1,500
    // cycles); when that is the checkpoint the first resume started from, the first resume's
    // cycles were all done again and only one resume is behind the results.
    let resumed: Vec<u64> = s["execution"]["resumed_after"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    let second = c / 1500 * 1500;
    assert_eq!(resumed.last(), Some(&second), "{resumed:?}");
    assert!(resumed.len() == 2 || resumed == [second], "{resumed:?}");
    assert!(s["execution"].get("interrupted_after").is_none());
}

/// `evoswarm launch` of `args` into `out` in a private network namespace whose loopback drops
/// `percent` % of the UDP datagrams it sends (an nftables `numgen random` rule, in the
/// namespace only).
fn launch_lossy(percent: u32, domain: u16, out: &Path, args: &[&str]) -> Output {
    let o = lossy_launch(percent, domain, out, args)
        .output()
        .expect("unshare runs");
    assert!(
        o.status.success(),
        "launch with {percent} % loss failed: {}\narena log:\n{}",
        String::from_utf8_lossy(&o.stderr),
        std::fs::read_to_string(out.join("logs/arena.log")).unwrap_or_default()
    );
    o
}

/// The command of [`launch_lossy`].
fn lossy_launch(percent: u32, domain: u16, out: &Path, args: &[&str]) -> Command {
    let mut launch: Vec<String> = vec!["--out".into(), out.display().to_string()];
    launch.extend(args.iter().map(|a| a.to_string()));
    lossy(percent, domain, &launch)
}

/// `evoswarm launch --quiet --domain-id DOMAIN --bin-dir … ARGS` in a private network namespace
/// that drops `percent` % of the UDP datagrams it sends.
fn lossy(percent: u32, domain: u16, args: &[String]) -> Command {
    crate::util::need("nft", "nftables");
    let rule = format!(
        "nft add table inet loss && nft add chain inet loss out \
         '{{ type filter hook output priority 0; }}' && nft add rule inet loss out meta l4proto \
         udp numgen random mod 100 '<' {percent} drop"
    );
    let mut c = Command::new("unshare");
    c.args(["-rn", "sh", "-c"])
        .arg(format!(
            "{} && {rule} && exec \"$@\"",
            evoswarm::ros::launch::NETNS_SETUP
        ))
        .arg("sh")
        .arg(evoswarm_bin())
        .args(["launch", "--netns", "host", "--quiet", "--domain-id"])
        .arg(domain.to_string())
        .arg("--bin-dir")
        .arg(bin_dir())
        .args(args);
    c
}

/// Issue 12: with 10 % of the datagrams lost a lockstep run fell to 4 cycles per second, with
/// 30 % to 1.4 (a fixed 200 ms re-send). Now the re-send follows the measured answer time and
/// robots repeat their offers while they wait: both runs finish, and each is the embedded run.
#[test]
fn lockstep_under_10_and_30_percent_datagram_loss_is_the_embedded_run() {
    let base = tmp("loss");
    let mut args = vec![
        "--seed",
        "9",
        "--set",
        "robots=6",
        "--set",
        "cycles=800",
        "--set",
        "record.interval=50",
        "--set",
        "distributed.offer_timeout_s=30",
        "--set",
        "distributed.timeout_s=30",
    ];
    args.extend_from_slice(EVOLVING);
    let e = base.join("embedded");
    embedded(&e, &args);
    for (percent, domain) in [(10, 32), (30, 33)] {
        let d = base.join(format!("loss-{percent}"));
        launch_lossy(percent, domain, &d, &args);
        same_results(&d, &e);
        let s = summary(&d);
        let resent = s["execution"]["resent_perceptions"].as_u64().unwrap_or(0);
        assert!(
            resent > 100,
            "{percent} % loss, {resent} re-sends: was anything lost?"
        );
        eprintln!(
            "{percent} % loss: {:.0} cycles/s, {resent} perceptions re-sent",
            s["execution"]["cycles_per_s"].as_f64().unwrap()
        );
    }
}

/// Issue 12: a robot stopped for 10 s and continued (SIGSTOP, SIGCONT: Ctrl-Z, a debugger, a
/// frozen cgroup) went deaf in 4 of 5 tries: rustdds's event loops ended on EINTR. With the
/// vendored fix (vendor/README.md) a stopped robot and a stopped arena both go on, and the
/// lockstep run is still the embedded run.
#[test]
fn a_stopped_and_continued_robot_and_arena_go_on() {
    let base = tmp("sigstop");
    let args = faulty_run_args();
    let (d, e) = (base.join("distributed"), base.join("embedded"));
    let launcher = spawn_launch(34, &d, &args);
    let pid = launcher.id();
    for (who, at) in [("robot_node --robot 2 ", 30), ("arena_node", 120)] {
        pause(process_once(pid, who, &d, at), Duration::from_secs(3));
    }
    succeeds(launcher);
    let logs = std::fs::read_dir(d.join("logs"))
        .unwrap()
        .map(|f| std::fs::read_to_string(f.unwrap().path()).unwrap_or_default())
        .collect::<String>();
    assert!(!logs.contains("poll failed"), "an event loop ended");
    embedded(&e, &args);
    same_results(&d, &e);
}

/// Issue 12: the realtime clock under faults. With 10 % of the datagrams lost and a robot
/// stopped for 2 s, the arena keeps its period, records the stopped robot's absence and says
/// that the run is not the embedded run; nothing crashes.
#[test]
fn realtime_keeps_its_period_under_loss_and_a_stopped_robot() {
    let d = tmp("realtime-faults");
    let args = [
        "--seed",
        "3",
        "--set",
        "robots=5",
        "--set",
        "cycles=1500",
        "--set",
        "distributed.clock=realtime",
        "--set",
        "distributed.period_ms=5",
        "--set",
        "distributed.timeout_s=0.5",
        "--set",
        "record.interval=50",
    ];
    let launcher = lossy_launch(10, 35, &d, &args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = launcher.id();
    pause(
        process_once(pid, "robot_node --robot 1 ", &d, 5),
        Duration::from_secs(2),
    );
    succeeds(launcher);
    let s = summary(&d);
    let e = &s["execution"];
    assert_eq!(s["cycles"], 1500);
    // 1,500 cycles of 5 ms: 7.5 s, whatever was lost or stopped.
    let wall = e["wall_time_s"].as_f64().unwrap();
    assert!((7.4..9.0).contains(&wall), "{wall} s for 7.5 s of cycles");
    let absences = e["absences"].as_array().expect("absences recorded");
    assert!(
        absences.iter().any(|a| a["robot"] == 1),
        "robot 1's stop is recorded: {e}"
    );
    assert!(e["deviation"].is_string(), "{e}");
}

/// The soak (issue 12), outside the default suite (about 10 minutes):
/// `cargo nextest run --cargo-profile release --run-ignored only -E 'test(soak)' --no-capture`.
/// A 30-robot lockstep run under 10 % datagram loss in which 100 robot processes are killed (SIGKILL) at random times,
/// and the arena 3 times, each followed by `launch --resume`. It holds when every killed robot
/// came back with its genome (no robot started from the start genome twice), and the run is the
/// uninterrupted embedded run: time series, trajectory, best automata and the summary with its
/// checksum of every robot's final state. `SOAK_CYCLES` sets the run's length
/// (default 24,000) and `SOAK_ROBOT_KILLS` the kills (default 100).
#[test]
#[ignore = "the soak: about 10 minutes; see the doc comment for the command"]
fn soak_30_robots_with_robot_and_arena_kills_under_loss_is_the_embedded_run() {
    let env = |k: &str, d: usize| {
        std::env::var(k)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(d)
    };
    let cycles = env("SOAK_CYCLES", 24_000);
    let robot_kills = env("SOAK_ROBOT_KILLS", 100);
    let arena_kills = 3;
    let n = 30u32;
    let base = tmp("soak");
    let (d, e) = (base.join("distributed"), base.join("embedded"));
    let cycles_arg = format!("cycles={cycles}");
    let mut args = vec![
        "--seed",
        "12",
        "--set",
        "robots=30",
        "--set",
        &cycles_arg,
        "--set",
        "record.interval=100",
        // No trace: it makes every robot send its status (its genome) every cycle, which under
        // loss repairs at the DDS heartbeat's pace. The summary's checksum of the final state,
        // the time series, trajectory and best automata are compared instead.
        "--set",
        "distributed.timeout_s=60",
        "--set",
        "distributed.offer_timeout_s=60",
        "--set",
        "distributed.checkpoint_interval=1000",
        "--set",
        "distributed.respawn=1000",
    ];
    args.extend_from_slice(EVOLVING);
    let start = Instant::now();
    let rows_total = cycles / 100;
    let mut launch_args: Vec<String> = vec!["--out".into(), d.display().to_string()];
    launch_args.extend(args.iter().map(|a| a.to_string()));
    let resume_args: Vec<String> = vec!["--resume".into(), d.display().to_string()];
    let (mut killed, mut arena_killed) = (0, 0);
    for segment in 0..=arena_kills {
        let launch_args = if segment == 0 {
            &launch_args
        } else {
            &resume_args
        };
        let mut launcher = lossy(10, 40, launch_args)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let pid = launcher.id();
        // This segment's share of the robot kills, then (but in the last) the arena, at a row
        // in the segment's quarter of the run.
        let share = (robot_kills - killed).div_ceil(arena_kills + 1 - segment);
        let arena_row =
            (segment + 1) * rows_total / (arena_kills + 1) - random_in(1, 5 * rows_total / 100);
        let mut in_segment = 0;
        while in_segment < share && launcher.try_wait().unwrap().is_none() {
            let robot = random_in(0, n as usize);
            let who = format!("robot_node --robot {robot} ");
            if rows(&d) > 2
                && let Some(p) = descendants(pid)
                    .into_iter()
                    .find(|c| cmdline(*c).contains(&who))
            {
                signal(p, Signal::SIGKILL);
                killed += 1;
                in_segment += 1;
            }
            std::thread::sleep(Duration::from_millis(random_in(100, 1500) as u64));
        }
        if segment < arena_kills {
            assert!(
                wait_for(Duration::from_secs(600), || rows(&d) > arena_row),
                "row {arena_row} never came"
            );
            let arena = descendants(pid)
                .into_iter()
                .find(|c| cmdline(*c).contains("arena_node"))
                .expect("the arena runs");
            eprintln!(
                "killing the arena at about cycle {} ({killed} robot kills so far)",
                rows(&d) * 100
            );
            signal(arena, Signal::SIGKILL);
            arena_killed += 1;
            let o = launcher.wait_with_output().unwrap();
            assert!(!o.status.success(), "a killed arena is a failed launch");
        } else {
            let o = launcher.wait_with_output().unwrap();
            assert!(
                o.status.success(),
                "the last segment failed: {}",
                String::from_utf8_lossy(&o.stderr)
            );
        }
    }
    let wall = start.elapsed().as_secs_f64();
    embedded(&e, &args);
    let logs: Vec<String> = (0..n).map(|i| robot_log(&d, i)).collect();
    let count = |what: &str| -> usize { logs.iter().map(|l| l.matches(what).count()).sum() };
    let rejoined = count("continuing after cycle");
    let fresh = count("starting from the paper's start genome");
    let lost = fresh.saturating_sub(n as usize);
    let s = summary(&d);
    eprintln!(
        "soak: {cycles} cycles, 30 robots, 10 % loss, {wall:.0} s: {killed} robot kills, \
         {arena_killed} arena kills and resumes; robots came back {rejoined} times (restarts and \
         resumes), {lost} genomes lost; resumed after {}; re-sent perceptions (last segment) {}",
        s["execution"]["resumed_after"], s["execution"]["resent_perceptions"]
    );
    assert!(killed >= robot_kills, "only {killed} robot kills");
    assert_eq!(arena_killed, arena_kills);
    assert_eq!(lost, 0, "robots that started from the start genome again");
    assert_eq!(fresh, n as usize);
    same_results(&d, &e);
    std::fs::remove_dir_all(base).unwrap();
}
