//! Issue 14: watching, recording and replaying a swarm. The web view is checked in a real
//! browser (headless Chromium, `tests/interop/browser.py`), recordings with the Python MCAP
//! reader that ROS 2 tools use (`tests/interop/read_bag.py`).

use crate::util::{evoswarm_bin, tmp};
use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

/// Automata grow quickly in these runs.
use crate::distributed::EVOLVING;

fn script(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/interop/{name}.py"))
}

fn bin_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_arena_node"))
        .parent()
        .unwrap()
        .to_path_buf()
}

/// A process that is killed when the test ends, however it ends.
struct Running(Child);

impl Drop for Running {
    fn drop(&mut self) {
        let pid = nix::unistd::Pid::from_raw(self.0.id() as i32);
        let _ = nix::sys::signal::kill(pid, nix::sys::signal::Signal::SIGINT);
        std::thread::sleep(std::time::Duration::from_millis(300));
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Starts `evoswarm args` and waits for the URL it prints.
fn serving(args: &[&str]) -> (Running, String) {
    let mut c = Command::new(evoswarm_bin())
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("evoswarm starts");
    let out = c.stdout.take().unwrap();
    let running = Running(c);
    let mut lines = BufReader::new(out).lines();
    let url = loop {
        let line = lines
            .next()
            .expect("evoswarm printed the URL")
            .expect("a line");
        if let Some((_, u)) = line.split_once("open ") {
            break u.trim().to_string();
        }
    };
    // Keep reading (and dropping) its output so that it never blocks on a full pipe.
    std::thread::spawn(move || for _ in lines {});
    (running, url)
}

/// Runs the browser on `url`; what it saw.
fn browser(url: &str, robots: usize, shot: &Path, extra: &[&str]) -> Value {
    crate::util::need(
        &["chromium", "chromium-browser", "google-chrome"],
        "chromium",
    );
    let o = Command::new("python3")
        .arg(script("browser"))
        .arg(url)
        .args(["--robots", &robots.to_string(), "--screenshot"])
        .arg(shot)
        .args(extra)
        .output()
        .expect("python3 runs");
    let so = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && so.contains("browser: ok"),
        "browser.py failed:\n{so}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let png = std::fs::read(shot).unwrap();
    assert_eq!(&png[1..4], b"PNG", "a PNG screenshot");
    serde_json::from_str(so.lines().next().unwrap()).unwrap()
}

fn check_seen(seen: &Value, robots: usize) {
    assert_eq!(seen["robots"], robots);
    let c = &seen["cycles"];
    assert!(c[1].as_u64() > c[0].as_u64(), "the cycle advanced: {seen}");
    let p = &seen["series_points"];
    assert!(p[1].as_u64() > p[0].as_u64(), "the series grew: {seen}");
}

#[test]
fn the_view_shows_an_embedded_run_in_a_browser() {
    let out = tmp("view", "embedded");
    let shot = out.with_extension("png");
    let out_s = out.display().to_string();
    let mut args = vec![
        "run",
        "--view",
        "--port",
        "0",
        "--speed",
        "4",
        "--quiet",
        "--out",
        &out_s,
        "--set",
        "robots=10",
        "--set",
        "cycles=40000",
    ];
    args.extend_from_slice(EVOLVING);
    let (_run, url) = serving(&args);
    let seen = browser(&url, 10, &shot, &["--pause", "--click-after", "1500"]);
    check_seen(&seen, 10);
    assert!(seen["automaton_states"].as_u64().unwrap() > 0, "{seen}");
}

#[test]
fn the_view_shows_a_distributed_swarm_in_a_browser() {
    let out = tmp("view", "distributed");
    let shot = out.with_extension("png");
    let out_s = out.display().to_string();
    let bins = bin_dir().display().to_string();
    let mut args = vec![
        "launch",
        "--view",
        "--port",
        "0",
        "--quiet",
        "--robots",
        "5",
        "--domain-id",
        "44",
        "--bin-dir",
        &bins,
        "--out",
        &out_s,
        "--set",
        "cycles=20000",
        "--set",
        "distributed.clock=realtime",
        "--set",
        "distributed.period_ms=4",
    ];
    args.extend_from_slice(EVOLVING);
    let (_launch, url) = serving(&args);
    let seen = browser(&url, 5, &shot, &["--click-after", "1500"]);
    check_seen(&seen, 5);
}

/// What `read_bag.py` saw in a recording.
pub(crate) fn read_bag(dir: &Path) -> Value {
    let o = Command::new("python3")
        .arg(script("read_bag"))
        .arg(dir)
        .output()
        .expect("python3 runs");
    assert!(
        o.status.success(),
        "read_bag.py failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).unwrap()
}

/// The topics of a swarm of `n` robots on the DDS link.
fn swarm_topics(n: usize) -> Vec<String> {
    let mut t: Vec<String> = [
        "/clock",
        "/tf",
        "/arena/poses",
        "/arena/markers",
        "/genome_offers",
        "/diagnostics",
    ]
    .map(String::from)
    .into();
    for i in 0..n {
        for k in ["perception", "operation", "status"] {
            t.push(format!("/robot_{i}/{k}"));
        }
    }
    t.sort();
    t
}

fn topics_of(bag: &Value) -> Vec<String> {
    let mut t: Vec<String> = bag["counts"].as_object().unwrap().keys().cloned().collect();
    t.sort();
    t
}

#[test]
fn a_recorded_distributed_run_opens_in_the_python_mcap_reader() {
    let out = tmp("view", "record-dist");
    let out_s = out.display().to_string();
    let bins = bin_dir().display().to_string();
    let mut args = vec![
        "launch",
        "--record",
        "--quiet",
        "--robots",
        "4",
        "--domain-id",
        "45",
        "--bin-dir",
        &bins,
        "--out",
        &out_s,
        "--set",
        "cycles=1000",
    ];
    args.extend_from_slice(EVOLVING);
    let o = Command::new(evoswarm_bin()).args(&args).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bag = read_bag(&out.join("rosbag2"));
    // Every message decoded (the script fails otherwise), on every topic of the swarm.
    assert_eq!(topics_of(&bag), swarm_topics(4), "{bag}");
    let counts = &bag["counts"];
    assert_eq!(counts["/clock"], 1000, "every cycle's clock");
    assert_eq!(
        counts["/arena/poses"], 100,
        "every viz_interval (10) cycles"
    );
    for i in 0..4 {
        // Each robot's 1,000 operations, perhaps some twice (a lockstep re-send).
        assert!(
            counts[format!("/robot_{i}/operation")].as_u64().unwrap() >= 1000,
            "{bag}"
        );
    }
    assert_eq!(
        bag["types"]["/robot_0/status"],
        "evoswarm_msgs/msg/RobotStatus"
    );
    assert_eq!(bag["last"]["/robot_1/status"]["cycle"], 1000);
    assert_eq!(bag["last"]["/arena/poses"]["poses"], 4);
    assert_eq!(bag["last"]["/diagnostics"]["cycle"], "1000");
}

#[test]
fn an_embedded_recording_has_the_swarm_topics_and_does_not_change_the_run() {
    let rec = tmp("view", "record-emb");
    let plain = tmp("view", "record-emb-plain");
    let again = tmp("view", "record-emb-again");
    let common = ["--quiet", "--set", "robots=4", "--set", "cycles=1000"];
    for (dir, record) in [(&rec, true), (&plain, false), (&again, true)] {
        let mut c = Command::new(evoswarm_bin());
        c.arg("run")
            .args(common)
            .args(EVOLVING)
            .arg("--out")
            .arg(dir);
        if record {
            c.arg("--record");
        }
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let bag = read_bag(&rec.join("rosbag2"));
    assert_eq!(topics_of(&bag), swarm_topics(4), "{bag}");
    let counts = &bag["counts"];
    assert_eq!(counts["/clock"], 1001, "cycles 0..=1000");
    assert_eq!(counts["/robot_2/operation"], 1000);
    assert_eq!(counts["/robot_2/perception"], 1000);
    // Statuses every record.interval (100) cycles and at cycle 0, as a robot node sends them.
    assert_eq!(counts["/robot_2/status"], 11);
    // Recording does not change the run, and the same run records the same bytes.
    assert_eq!(checksum(&rec), checksum(&plain));
    let bytes = |d: &Path| std::fs::read(d.join("rosbag2/rosbag2_0.mcap")).unwrap();
    assert!(
        bytes(&rec) == bytes(&again),
        "two recordings of one run differ"
    );
}

/// The state checksum of the finished run in `d`.
fn checksum(d: &Path) -> Value {
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    assert!(s["execution"]["interrupted_after"].is_null(), "{s}");
    s["checksum"].clone()
}

/// An embedded run of `robots` for `cycles` with `--record`, into `out`.
fn recorded_run(out: &Path, robots: usize, cycles: u64) {
    let o = Command::new(evoswarm_bin())
        .args(["run", "--record", "--quiet", "--set"])
        .arg(format!("robots={robots}"))
        .arg("--set")
        .arg(format!("cycles={cycles}"))
        .args(EVOLVING)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn the_view_replays_a_recording_with_its_time_slider() {
    let out = tmp("view", "replay");
    recorded_run(&out, 6, 3000);
    let bag = out.join("rosbag2").display().to_string();
    let (_view, url) = serving(&["replay", &bag, "--port", "0", "--speed", "3"]);
    let shot = out.with_extension("png");
    let seen = browser(&url, 6, &shot, &["--pause", "--seek", "2500"]);
    check_seen(&seen, 6);
    assert_eq!(seen["seeked"], 2500, "{seen}");
}

/// `replay --publish` puts a recording back on its topics: `evoswarm record` on the same domain
/// (in a private network namespace) hears every message of its reliable topics again.
#[test]
fn a_replayed_recording_is_heard_on_its_topics() {
    let out = tmp("view", "republish");
    recorded_run(&out, 3, 600);
    let again = out.join("heard");
    let e = evoswarm_bin();
    let cfg = out.join("config.toml");
    let script = format!(
        "{setup} && {e} record --out {again} --config {cfg} --domain-id 46 & rec=$!; \
         sleep 1; {e} replay {bag} --publish --speed 5 --domain-id 46 --config {cfg} && sleep 1; \
         kill -TERM $rec; wait $rec",
        setup = evoswarm::ros::launch::NETNS_SETUP,
        again = again.display(),
        cfg = cfg.display(),
        bag = out.join("rosbag2").display(),
    );
    let o = Command::new("unshare")
        .args(["-rn", "sh", "-c", &script])
        .output()
        .unwrap();
    let so = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{so}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(so.contains("published "), "{so}");
    let sent = read_bag(&out.join("rosbag2"));
    let heard = read_bag(&again);
    for topic in [
        "/robot_0/status",
        "/robot_2/status",
        "/diagnostics",
        "/genome_offers",
        "/arena/poses",
    ] {
        assert_eq!(
            heard["counts"][topic], sent["counts"][topic],
            "{topic}: {heard}"
        );
    }
    // Best effort topics may lose a sample here and there, not most.
    let n = |b: &Value| b["counts"]["/robot_1/perception"].as_u64().unwrap_or(0);
    assert!(
        n(&heard) * 10 >= n(&sent) * 9,
        "{} of {}",
        n(&heard),
        n(&sent)
    );
}

/// `run --view` is the same run as `run`: the view only reads the swarm between cycles.
#[test]
fn watching_an_embedded_run_does_not_change_it() {
    let watched = tmp("view", "watched");
    let plain = tmp("view", "unwatched");
    let (w, p) = (watched.display().to_string(), plain.display().to_string());
    let common = ["--quiet", "--set", "robots=5", "--set", "cycles=1500"];
    let mut args = vec!["run", "--view", "--port", "0", "--speed", "0", "--out", &w];
    args.extend_from_slice(&common);
    args.extend_from_slice(EVOLVING);
    let (_run, _url) = serving(&args);
    let summary = watched.join("summary.json");
    let t0 = std::time::Instant::now();
    while !summary.exists() {
        assert!(t0.elapsed().as_secs() < 60, "the watched run did not end");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let o = Command::new(evoswarm_bin())
        .args(["run", "--out", &p])
        .args(common)
        .args(EVOLVING)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(checksum(&watched), checksum(&plain));
}

/// A results folder keeps poses for the last cycles only: the view opens where they start and
/// says which cycles hold them and how to record them all (issue 29).
#[test]
fn a_finished_run_opens_in_the_view_where_its_poses_start_and_says_so() {
    let out = tmp("view", "poses");
    let o = Command::new(evoswarm_bin())
        .args(["run", "--quiet", "--set", "robots=3", "--set", "cycles=400"])
        .args(["--set", "record.trajectory_cycles=150", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t = evoswarm::view::serve::timeline(&out, 11.0).unwrap();
    assert_eq!(t.start, 251);
    let note = t.note.unwrap();
    assert!(note.contains("poses for cycles 251..400 only"), "{note}");
    assert!(note.contains("--record"), "{note}");
    // The time series still begins at the start of the run.
    let first = t
        .steps
        .iter()
        .find(|(_, s)| matches!(s, evoswarm::view::player::Step::Point(_)));
    assert!(first.is_some_and(|(c, _)| *c < 251));
}
