//! Issue 32: recordings that survive a crash. A run (`run --record`) or a whole swarm
//! (`launch --record`) killed with SIGKILL at a random moment leaves a recording that reads up to
//! its last whole chunk, names its topics in `metadata.yaml`, and after `evoswarm bag recover`
//! opens in the Python MCAP reader of ROS 2's tools with every message decoded.

use crate::distributed::{bin_dir, descendants};
use crate::util::{evoswarm_bin, nanos, tmp};
use crate::view::read_bag;
use evoswarm::results::bag;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Cycles of 11 ms in a chunk's second of log time (`bag::CHUNK_NS`), rounded up.
const CHUNK_CYCLES: u64 = bag::CHUNK_NS.div_ceil(11_000_000);

/// An embedded recorded run of 6 robots, as the kill tests start it.
fn run_args(out: &Path) -> Command {
    let mut c = Command::new(evoswarm_bin());
    c.args(["run", "--record", "--quiet", "--seed", "2"])
        .args(["--set", "robots=6", "--set", "cycles=30000"])
        .arg("--out")
        .arg(out);
    c
}

/// The cycle of the last row of a results folder's time series (0: none). Read by hand: a kill
/// may have torn its last line, which the library's reader would refuse.
fn last_row(dir: &Path) -> u64 {
    let text = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap_or_default();
    text.lines()
        .skip(1)
        .filter_map(|l| l.split(',').next()?.trim().parse().ok())
        .last()
        .unwrap_or(0)
}

/// `evoswarm bag recover DIR`: what it said, and the cycle it kept up to.
fn recover(dir: &Path) -> (String, u64) {
    let o = Command::new(evoswarm_bin())
        .args(["bag", "recover"])
        .arg(dir)
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(
        o.status.success(),
        "bag recover: {said}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let cycle = said
        .split("up to cycle ")
        .nth(1)
        .and_then(|r| r.split(|c: char| !c.is_ascii_digit()).next()?.parse().ok())
        .unwrap_or_else(|| panic!("no cycle in: {said}"));
    (said, cycle)
}

/// Waits (up to 60 s) until the recording in results folder `dir` holds its first chunk of
/// messages, so that a kill cuts a recording rather than a process starting.
fn started(dir: &Path) {
    let file = dir.join(bag::BAG_DIR).join("rosbag2_0.mcap");
    let t0 = Instant::now();
    while std::fs::metadata(&file).map_or(0, |m| m.len()) < 10_000 {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "no recording in 60 s"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Kills `pid` and every process under it with SIGKILL.
fn kill_all(pid: u32) {
    let mut all = descendants(pid);
    all.push(pid);
    for p in all {
        let _ = nix::sys::signal::kill(
            nix::unistd::Pid::from_raw(p as i32),
            nix::sys::signal::Signal::SIGKILL,
        );
    }
}

/// What every cut recording must show, after `evoswarm bag recover`: the messages it kept are
/// those it held before (every whole chunk), the Python reader decodes each of them, and
/// `/clock` reaches within `slack` cycles of the time series' last row.
fn check_cut(dir: &Path, slack: u64) -> bag::Recording {
    let bag_dir = dir.join(bag::BAG_DIR);
    let meta = std::fs::read_to_string(bag_dir.join("metadata.yaml")).unwrap();
    let before = bag::read(&bag_dir).unwrap();
    assert!(
        before.cut.is_some(),
        "the recording of {} was cut",
        dir.display()
    );
    for (_, w) in &before.messages {
        let named = format!("name: {}\n", w.topic);
        assert!(
            meta.contains(&named),
            "metadata.yaml names {}: {meta}",
            w.topic
        );
    }
    // The view and `replay` open it as it is, up to its last whole chunk, and say so.
    let t = evoswarm::view::serve::timeline(&bag_dir, 11.0).unwrap();
    assert_eq!(t.steps.len(), before.messages.len());
    let note = t.note.unwrap_or_default();
    assert!(
        note.contains("cut short") && note.contains("bag recover"),
        "{note}"
    );
    let (said, cycle) = recover(dir);
    assert!(
        said.contains(&format!("kept {} messages", before.messages.len())),
        "{said}"
    );
    let after = bag::read(&bag_dir).unwrap();
    assert_eq!(after.cut, None);
    assert_eq!(after.messages, before.messages);
    let py = read_bag(&bag_dir);
    assert_eq!(py["decoded"], before.messages.len(), "{py}");
    let row = last_row(dir);
    assert!(
        cycle + slack >= row,
        "/clock reaches cycle {cycle}, the time series cycle {row} (slack {slack})"
    );
    after
}

/// `run --record` killed with SIGKILL at five random moments: each recording, recovered, holds
/// the uninterrupted run's recording message for message up to its last whole chunk.
#[test]
fn a_run_killed_with_sigkill_keeps_every_whole_chunk_of_its_recording() {
    let full = tmp("recording", "full");
    let t0 = Instant::now();
    let o = run_args(&full).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let took = t0.elapsed();
    let whole = bag::read(&full.join(bag::BAG_DIR)).unwrap();
    assert_eq!(whole.cut, None);
    for k in 0..5 {
        let dir = tmp("recording", &format!("cut-{k}"));
        let mut c: Child = run_args(&dir).stderr(Stdio::null()).spawn().unwrap();
        started(&dir);
        let ms = nanos() as u64 % (took.as_millis() as u64 * 6 / 10).max(1);
        eprintln!("kill {k}: {ms} ms into the recording (the whole run took {took:?})");
        std::thread::sleep(Duration::from_millis(ms));
        c.kill().unwrap();
        c.wait().unwrap();
        let kept = check_cut(&dir, CHUNK_CYCLES + 1);
        assert!(!kept.messages.is_empty());
        assert_eq!(
            kept.messages[..],
            whole.messages[..kept.messages.len()],
            "kill {k}: the kept messages are the uninterrupted recording's"
        );
    }
}

/// `launch --record` (an arena, four robots, the recorder) killed with SIGKILL at five random
/// moments: each recording, recovered, decodes whole, and its `/clock` reaches within one
/// chunk (a second of the recorder's clock, at the rate the run went) of the time series.
#[test]
fn a_swarm_killed_with_sigkill_keeps_every_whole_chunk_of_its_recording() {
    for k in 0..5u16 {
        let dir = tmp("recording", &format!("launch-{k}"));
        let mut c = Command::new(evoswarm_bin())
            .args(["launch", "--record", "--quiet", "--robots", "4"])
            .args(["--set", "cycles=20000", "--domain-id"])
            .arg((190 + k).to_string())
            .arg("--bin-dir")
            .arg(bin_dir())
            .arg("--out")
            .arg(&dir)
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        // Once the recording has begun, a random moment up to 3 s later.
        started(&dir);
        let ms = nanos() as u64 % 3000;
        eprintln!("kill {k}: {ms} ms into the recording");
        std::thread::sleep(Duration::from_millis(ms));
        kill_all(c.id());
        c.wait().unwrap();
        let kept = bag::read(&dir.join(bag::BAG_DIR)).unwrap();
        // The run's rate in the recording: cycles per second of log time.
        let clocks: Vec<(u64, u64)> = kept
            .messages
            .iter()
            .filter_map(|(t, w)| match &w.payload {
                evoswarm::protocol::wire::Payload::Clock(c) => {
                    Some((*t, c.clock.cycle(11_000_000)))
                }
                _ => None,
            })
            .collect();
        let (first, last) = (clocks[0], clocks[clocks.len() - 1]);
        let secs = (last.0 - first.0) as f64 / 1e9;
        let rate = (last.1 - first.1) as f64 / secs.max(1e-3);
        // A chunk is a second of the recorder's clock; the arena may be a second ahead.
        check_cut(&dir, (2.0 * rate) as u64 + CHUNK_CYCLES);
    }
}
