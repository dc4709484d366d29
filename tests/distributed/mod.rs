//! The distributed swarm: arena_node and robot_node as separate processes, spawned by
//! `evoswarm launch` or by `launch_scripts/swarm.sh` from the shell. Every test runs its swarm
//! in a private network namespace of its own (the launchers' default) and in a DDS domain of
//! its own, so tests may run in parallel without hearing each other.
//!
//! By theme: [`start`], [`faults`], [`links`], [`interop`], [`multi_host`]; here the helpers
//! they share.

use crate::util::{evoswarm_bin, rows, run_part};
use nix::sys::signal::Signal;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

mod faults;
mod interop;
mod links;
mod multi_host;
mod start;
mod zenoh;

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

/// `evoswarm launch --quiet --domain-id DOMAIN --out OUT --bin-dir … ARGS`.
fn launch_command(domain: u16, out: &Path, args: &[&str]) -> Command {
    let mut c = Command::new(evoswarm_bin());
    c.arg("launch")
        .args(["--quiet", "--domain-id", &domain.to_string(), "--out"])
        .arg(out)
        .arg("--bin-dir")
        .arg(bin_dir())
        .args(args);
    c
}

fn launch(domain: u16, out: &Path, args: &[&str]) -> Output {
    let o = launch_command(domain, out, args)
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
pub(crate) fn descendants(pid: u32) -> Vec<u32> {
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
    launch_command(domain, out, args)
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
