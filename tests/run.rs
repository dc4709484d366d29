//! `evoswarm run`, `inspect` and `sweep` as separate processes.

use crate::util::{evoswarm, fails, nanos, ok, rows, run_part, same_files};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn tmp(name: &str) -> PathBuf {
    crate::util::tmp("run", name)
}

/// `evoswarm run --quiet --seed SEED --set …` into `out`.
fn run_args(seed: &str, set: &[&str], out: &Path) -> Vec<String> {
    let mut a: Vec<String> = vec!["run".into(), "--quiet".into(), "--seed".into(), seed.into()];
    for s in set {
        a.extend(["--set".into(), s.to_string()]);
    }
    a.extend(["--out".into(), out.display().to_string()]);
    a
}

const SHORT: [&str; 8] = [
    "--set",
    "cycles=3000",
    "--set",
    "brain.t_mut=20",
    "--set",
    "brain.t_trans=200",
    "--set",
    "brain.t_repr=50",
];

#[test]
fn same_seed_gives_identical_summary_and_time_series() {
    let (a, b, c) = (tmp("a"), tmp("b"), tmp("c"));
    for d in [&a, &b] {
        let mut args = vec![
            "run",
            "--quiet",
            "--seed",
            "5",
            "--out",
            d.to_str().unwrap(),
        ];
        args.extend(SHORT);
        ok(&args);
    }
    assert_eq!(run_part(&a), run_part(&b));
    let ts = |d: &Path| std::fs::read(d.join("timeseries.csv")).unwrap();
    assert_eq!(ts(&a), ts(&b));
    assert_eq!(
        std::fs::read_to_string(a.join("timeseries.csv"))
            .unwrap()
            .lines()
            .count(),
        31
    );
    for f in [
        "config.toml",
        "best.marb",
        "best.mapt",
        "best.dot",
        "trajectory.csv",
        "trajectory.svg",
        "trajectory.png",
        "timeseries.svg",
    ] {
        assert!(a.join(f).exists(), "{f} missing");
    }
    // The stored configuration repeats the run exactly.
    ok(&[
        "run",
        "--quiet",
        "--config",
        a.join("config.toml").to_str().unwrap(),
        "--out",
        c.to_str().unwrap(),
    ]);
    assert_eq!(run_part(&a), run_part(&c));
    // Another seed gives another run.
    let d = tmp("d");
    let mut args = vec![
        "run",
        "--quiet",
        "--seed",
        "6",
        "--out",
        d.to_str().unwrap(),
    ];
    args.extend(SHORT);
    ok(&args);
    assert_ne!(run_part(&a)["checksum"], run_part(&d)["checksum"]);
}

#[test]
fn inspect_shows_the_summary_and_redraws() {
    let a = tmp("inspect");
    let mut args = vec!["run", "--quiet", "--out", a.to_str().unwrap()];
    args.extend(SHORT);
    ok(&args);
    std::fs::remove_file(a.join("trajectory.svg")).unwrap();
    let out = ok(&["inspect", a.to_str().unwrap()]);
    assert!(out.contains("gate passings per 100 cycles:"), "{out}");
    assert!(
        out.contains("30 robots, 3000 cycles, seed 1, flexible GPM"),
        "{out}"
    );
    assert!(a.join("trajectory.svg").exists());
    let o = evoswarm(&["inspect", "/nonexistent"], None);
    assert!(!o.status.success());
}

#[test]
fn bad_configurations_are_rejected_before_the_run_with_the_field() {
    let cases: [(&[&str], &str); 4] = [
        (&["--set", "robts=10"], "unknown field `robts`"),
        (
            &["--set", "cycles=0"],
            "cycles = 0 is out of range (allowed: 1..=10^10)",
        ),
        (
            &["--set", "brain.translator_mutation.epsilon=3"],
            "brain.translator_mutation.epsilon = 3 is out of range (allowed: 0..=1",
        ),
        (
            &["--set", "arena.field.gate_width=5000"],
            "arena.field.gate_width = 5000 is out of range (allowed: 0..=980 mm)",
        ),
    ];
    for (extra, want) in cases {
        let out = tmp("bad");
        let mut args = vec!["run", "--quiet", "--out", out.to_str().unwrap()];
        args.extend(extra);
        let o = evoswarm(&args, None);
        assert!(!o.status.success(), "{extra:?} was accepted");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains(want), "{extra:?}: {e}");
        assert!(
            !out.exists(),
            "nothing is written for a rejected configuration"
        );
    }
    let f = crate::util::scratch("bad-config.toml", "[brain]\nt_mutt = 3\n");
    let o = evoswarm(&["run", "--config", f.to_str().unwrap()], None);
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown field `t_mutt`"));
}

pub const SWEEP: [&str; 9] = [
    "sweep",
    "--quiet",
    "--vary",
    "brain.mode=fixed,flexible",
    "--vary",
    "robots=10,20",
    "--runs",
    "2",
    "--cycles=2000",
];

/// Issue 17: a sweep split into shards that run anywhere (`--shard I/N`) and joined with
/// `--merge` gives the aggregate, points and Fig. 11 of the sweep run in one place, byte for
/// byte; a merge with a shard missing, or of another sweep's shard, is refused by name.
#[test]
fn a_sweep_run_in_shards_and_merged_is_the_sweep_run_in_one_place() {
    let whole = tmp("shard-whole");
    let sweep = |extra: &[&str]| {
        let mut a = SWEEP.to_vec();
        a.extend(["--jobs", "1"]);
        a.extend(extra);
        evoswarm(&a, None)
    };
    let o = sweep(&["--out", whole.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let shards: Vec<PathBuf> = (1..=3).map(|i| tmp(&format!("shard-{i}"))).collect();
    for (i, d) in shards.iter().enumerate() {
        let shard = format!("{}/3", i + 1);
        let o = sweep(&["--shard", &shard, "--out", d.to_str().unwrap()]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(
            !d.join("aggregate.csv").exists(),
            "a shard writes no aggregate"
        );
    }
    let count = |d: &Path| {
        walk(&d.join("runs"))
            .into_iter()
            .filter(|p| p.ends_with("summary.json"))
            .count()
    };
    // 8 runs over 3 shards: 3, 3 and 2, none twice.
    assert_eq!(
        shards.iter().map(|d| count(d)).collect::<Vec<_>>(),
        [3, 3, 2]
    );
    let merged = tmp("shard-merged");
    let mut args = vec!["--out", merged.to_str().unwrap(), "--merge"];
    args.extend(shards[..2].iter().map(|d| d.to_str().unwrap()));
    fails(
        &sweep(&args),
        "2 of 8 runs are finished in none of the shards",
    );
    args.push(shards[2].to_str().unwrap());
    let o = sweep(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    same_files(
        &whole,
        &merged,
        &[
            "aggregate.csv",
            "points.csv",
            "fig11.svg",
            "timecourse.csv",
            "retention.csv",
            "retention.svg",
        ],
    );
    // Issue 41: a time course per grid point, drawn from the runs' files.
    let courses: Vec<String> = std::fs::read_dir(&whole)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("timecourse-") && n.ends_with(".svg"))
        .collect();
    assert_eq!(courses.len(), 4, "{courses:?}");
    let course = std::fs::read_to_string(whole.join("timecourse.csv")).unwrap();
    assert!(
        course.starts_with("group,measure,cycle,runs,mean,lo95,hi95\n"),
        "{course}"
    );
    // 4 groups × 10 measures × 20 bins (2,000 cycles in rows of 100), each of its 2 runs.
    assert_eq!(course.lines().count(), 1 + 4 * 10 * 20);
    assert!(
        course
            .lines()
            .skip(1)
            .all(|l| l.split(',').nth(3) == Some("2"))
    );
    assert_eq!(count(&merged), 8);
    // Another sweep's shard is not joined.
    let other = tmp("shard-other");
    let mut a = SWEEP.to_vec();
    a.retain(|x| *x != "--cycles=2000");
    a.extend([
        "--cycles=1000",
        "--shard",
        "1/2",
        "--out",
        other.to_str().unwrap(),
    ]);
    ok(&a);
    let none = tmp("shard-none");
    let o = sweep(&[
        "--out",
        none.to_str().unwrap(),
        "--merge",
        other.to_str().unwrap(),
    ]);
    fails(&o, "its sweep.toml is another sweep's");
    fails(&sweep(&["--shard", "4/3"]), "--shard 4/3: expected I/N");
    for d in shards.iter().chain([&whole, &merged, &other]) {
        std::fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn sweep_results_do_not_depend_on_jobs() {
    let (a, b) = (tmp("sweep1"), tmp("sweep2"));
    let mut one = SWEEP.to_vec();
    one.extend(["--jobs", "1", "--out", a.to_str().unwrap()]);
    ok(&one);
    let mut two = SWEEP.to_vec();
    two.extend(["--jobs", "2", "--out", b.to_str().unwrap()]);
    ok(&two);
    for f in ["aggregate.csv", "points.csv"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f}"
        );
    }
    let agg = std::fs::read_to_string(a.join("aggregate.csv")).unwrap();
    assert_eq!(agg.lines().count(), 1 + 8);
    // Regression: labels of two-axis grids held commas and shifted the CSV columns.
    let columns = agg.lines().next().unwrap().split(',').count();
    for (f, text) in [
        ("aggregate.csv", agg.clone()),
        (
            "points.csv",
            std::fs::read_to_string(a.join("points.csv")).unwrap(),
        ),
    ] {
        let header = text.lines().next().unwrap().split(',').count();
        assert_eq!(header, if f == "aggregate.csv" { 32 } else { 22 }, "{f}");
        for line in text.lines() {
            assert_eq!(line.split(',').count(), header, "{f}: {line}");
        }
    }
    assert_eq!(columns, 32);
    // The behaviour diagnostics are aggregated: a class per run, shares per point.
    assert!(
        agg.lines()
            .next()
            .unwrap()
            .contains(",class,sensing_share,"),
        "{agg}"
    );
    assert!(
        agg.contains("grid,brain.mode=flexible+robots=20,flexible,"),
        "{agg}"
    );
    assert!(a.join("fig11.svg").exists());
}

#[test]
fn an_interrupted_sweep_resumes_to_the_same_aggregate() {
    let (whole, cut) = (tmp("whole"), tmp("cut"));
    let args = |out: &Path| -> Vec<String> {
        [
            "sweep",
            "--quiet",
            "--vary",
            "brain.mode=fixed,flexible",
            "--runs",
            "4",
            "--cycles=30000",
            "--jobs",
            "1",
            "--out",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([out.display().to_string()])
        .collect()
    };
    let o = Command::new(env!("CARGO_BIN_EXE_evoswarm"))
        .args(args(&whole))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Start the same sweep elsewhere and stop it (SIGTERM) once some, but not all, runs are
    // done: the run under way writes an interrupted summary and a checkpoint, and the sweep
    // says how far it got.
    let child = Command::new(env!("CARGO_BIN_EXE_evoswarm"))
        .args(args(&cut))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let summaries = |d: &Path| {
        walk(&d.join("runs"))
            .into_iter()
            .filter(|p| p.ends_with("summary.json"))
            .count()
    };
    // Some run under way: its time series has rows but it has no summary yet.
    let under_way = |d: &Path| {
        walk(&d.join("runs")).into_iter().any(|p| {
            p.ends_with("timeseries.csv")
                && !p.parent().unwrap().join("summary.json").exists()
                && std::fs::read_to_string(&p).is_ok_and(|t| t.lines().count() > 20)
        })
    };
    let start = Instant::now();
    while !(summaries(&cut) >= 2 && under_way(&cut)) && start.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(2));
    }
    nix::sys::signal::kill(
        nix::unistd::Pid::from_raw(child.id() as i32),
        nix::sys::signal::Signal::SIGTERM,
    )
    .unwrap();
    let o = child.wait_with_output().unwrap();
    assert!(!o.status.success());
    let done = walk(&cut.join("runs"))
        .into_iter()
        .filter(|p| {
            p.ends_with("summary.json") && evoswarm::results::record::finished(p.parent().unwrap())
        })
        .count();
    assert!((2..8).contains(&done), "stopped after {done} of 8 runs");
    assert_eq!(summaries(&cut), done + 1, "one interrupted summary");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!("sweep interrupted: {done} of 8 runs done")),
        "{err}"
    );
    assert!(!cut.join("aggregate.csv").exists());
    let o = Command::new(env!("CARGO_BIN_EXE_evoswarm"))
        .args(args(&cut).into_iter().filter(|a| a != "--quiet"))
        .output()
        .unwrap();
    assert!(o.status.success());
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(log.contains(&format!("{done} done already")), "{log}");
    for f in ["aggregate.csv", "points.csv"] {
        assert_eq!(
            std::fs::read(whole.join(f)).unwrap(),
            std::fs::read(cut.join(f)).unwrap(),
            "{f}"
        );
    }
    // A different sweep into the same folder is refused.
    let mut other = args(&cut);
    other[5] = "3".into();
    let o = Command::new(env!("CARGO_BIN_EXE_evoswarm"))
        .args(other)
        .output()
        .unwrap();
    fails(&o, "holds a different sweep");
}

fn walk(d: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let Ok(rd) = std::fs::read_dir(d) else {
        return out;
    };
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

/// Regression: a Graphviz that fails (here a fake `dot` that exits 1, as a half-installed one
/// did during a sweep) cost the whole run; the SVG is optional and must only be skipped.
#[test]
fn a_broken_graphviz_does_not_fail_a_run() {
    let bin = tmp("fake-dot-bin");
    std::fs::create_dir_all(&bin).unwrap();
    let dot = bin.join("dot");
    std::fs::write(
        &dot,
        "#!/bin/sh\necho 'Format: \"svg\" not recognized' >&2\nexit 1\n",
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&dot, std::fs::Permissions::from_mode(0o755)).unwrap();
    let out = tmp("fake-dot-run");
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let o = Command::new(env!("CARGO_BIN_EXE_evoswarm"))
        .args([
            "run",
            "--quiet",
            "--set",
            "cycles=500",
            "--out",
            out.to_str().unwrap(),
        ])
        .env("PATH", path)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("warning: no"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(out.join("summary.json").exists());
    assert!(!out.join("best.svg").exists());
}

/// A hand-written swarm (every robot starts from a given behaviour, mutation off) is classified
/// by what it does: always-Move bounces blindly, the wall follower passes the gate by sensing.
#[test]
fn hand_written_swarms_are_classified_by_what_they_do() {
    let baselines = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/results/baselines");
    let run = |name: &str| {
        let d = tmp(name);
        let file = format!(
            "start.behaviour_file=\"{}\"",
            baselines.join(format!("{name}.marb")).display()
        );
        ok(&[
            "run",
            "--quiet",
            "--out",
            d.to_str().unwrap(),
            "--set",
            "cycles=6000",
            "--set",
            &file,
            "--set",
            "brain.behaviour_mutation.epsilon=0",
            "--set",
            "brain.translator_mutation.epsilon=0",
        ]);
        (run_part(&d), d)
    };
    let (blind, _) = run("always-move");
    let b = &blind["behaviour"];
    assert_eq!(b["class"], "blind_bouncing", "{b}");
    assert_eq!(b["run"]["sensing_share"], 0.0);
    assert_eq!(b["best_senses"], false);
    assert!(
        b["run"]["collisions_per_robot_per_1000"].as_f64().unwrap() > 10.0,
        "{b}"
    );
    let (wall, dir) = run("wall-follower");
    let w = &wall["behaviour"];
    assert_eq!(w["class"], "gate_passing", "{w}");
    assert_eq!(w["run"]["sensing_share"], 1.0);
    assert_eq!(w["best_senses"], true);
    assert!(
        w["run"]["collisions_per_robot_per_1000"].as_f64().unwrap() < 1.0,
        "{w}"
    );
    assert!(
        w["run"]["gate_passings_per_100_cycles"].as_f64().unwrap() > 2.0,
        "{w}"
    );
    // The stored configuration holds the automaton itself, not the file's name.
    let cfg = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    assert!(
        cfg.contains("h1 >= 30") && !cfg.contains("behaviour_file"),
        "{cfg}"
    );
    // The time series and inspect show the diagnostics.
    let ts = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    assert!(ts.lines().next().unwrap().ends_with(
        ",sensing_share,speed,missing_robots,cycles_stood_still,best_senses,\
                 snapshot_gate,snapshot_collisions,snapshot_not_moving,evaporation,inherited,reset"
    ));
    // Issue 41: the wall followers keep sensor-guided gate passing to the end, and the books
    // show what they earn.
    assert_eq!(w["kept"], true, "{w}");
    assert!(
        wall["fitness_books"]["mean_fitness"]["gate"]
            .as_f64()
            .unwrap()
            > 0.0,
        "{}",
        wall["fitness_books"]
    );
    assert!(
        ts.lines()
            .skip(1)
            .all(|l| l.split(',').nth(13) == Some("1.0")),
        "{ts}"
    );
    let out = ok(&["inspect", dir.to_str().unwrap()]);
    assert!(out.contains("sensor-guided gate passing"), "{out}");
}

/// Issue 12: the time series was buffered 8 KB at a time, so a killed run left nothing, or a
/// file cut in the middle of a row. Rows are now flushed as they are written: whenever the run
/// is killed, the file holds whole rows only.
#[test]
fn a_killed_run_leaves_its_time_series_so_far() {
    let out = tmp("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_evoswarm"))
        .args(["run", "--quiet", "--set", "cycles=100000000", "--out"])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let series = out.join("timeseries.csv");
    let start = Instant::now();
    let rows = || std::fs::read_to_string(&series).map_or(0, |t| t.lines().count());
    while rows() < 30 && start.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let text = std::fs::read_to_string(&series).unwrap();
    assert!(text.lines().count() >= 30, "{} rows", text.lines().count());
    assert!(
        text.ends_with('\n'),
        "cut in a row: …{}",
        &text[text.len() - 40..]
    );
    let columns = text.lines().next().unwrap().split(',').count();
    assert!(text.lines().all(|l| l.split(',').count() == columns));
    std::fs::remove_dir_all(&out).unwrap();
}

/// Issue 12: `run --out` into a finished run's folder overwrote it silently.
#[test]
fn a_finished_run_is_not_overwritten() {
    let out = tmp("twice");
    let dir = out.display().to_string();
    let args = [
        "run",
        "--quiet",
        "--set",
        "robots=3",
        "--set",
        "cycles=200",
        "--out",
        &dir,
    ];
    ok(&args);
    let before = std::fs::read(out.join("summary.json")).unwrap();
    let o = evoswarm(
        &[
            "run",
            "--quiet",
            "--seed",
            "9",
            "--set",
            "cycles=200",
            "--out",
            &dir,
        ],
        None,
    );
    fails(&o, "holds a finished run (summary.json)");
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), before);
}

/// Issue 12: a killed embedded run is resumed from its newest checkpoint (`run --resume`) and
/// gives the same results as the run that never stopped: summary outside `execution`, time
/// series, trajectory, trace, best automata. Killed twice, each time at a random cycle (the
/// test prints where), with encounter selection, memory and recombination on so that every
/// part of a brain's state matters.
#[test]
fn a_killed_and_resumed_run_equals_the_uninterrupted_run() {
    let set = [
        "robots=12",
        "cycles=120000",
        "brain.selection=encounters",
        "brain.memory=true",
        "brain.recombination=0.3",
        "record.trace=true",
        "record.trajectory_cycles=50000",
        "distributed.checkpoint_interval=4000",
    ];
    let args = |out: &Path| run_args("8", &set, out);
    let (whole, broken) = (tmp("whole"), tmp("resumed"));
    let a: Vec<String> = args(&whole);
    ok(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let nanos = nanos();
    // The second kill falls in the trajectory window (from cycle 70,001): its poses are in the
    // checkpoint too.
    for (k, kill_at_row) in [100 + nanos % 300, 720 + nanos / 7 % 300]
        .into_iter()
        .enumerate()
    {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_evoswarm"));
        if k == 0 {
            cmd.args(args(&broken));
        } else {
            cmd.args(["run", "--quiet", "--resume"]).arg(&broken);
        }
        let mut child = cmd
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let start = Instant::now();
        while rows(&broken) < kill_at_row && start.elapsed() < Duration::from_secs(120) {
            std::thread::sleep(Duration::from_millis(1));
        }
        child.kill().unwrap();
        child.wait().unwrap();
        eprintln!(
            "killed at about cycle {} (checkpoints: {:?})",
            rows(&broken) * 100,
            std::fs::read_dir(broken.join("checkpoints")).map(|d| d.count())
        );
        assert!(
            !broken.join("summary.json").exists(),
            "killed before the end"
        );
    }
    ok(&["run", "--quiet", "--resume", broken.to_str().unwrap()]);
    assert_eq!(run_part(&whole), run_part(&broken));
    same_files(
        &whole,
        &broken,
        &[
            "timeseries.csv",
            "trace.csv",
            "trajectory.csv",
            "best.marb",
            "best.mapt",
        ],
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(broken.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(
        summary["execution"]["resumed_after"]
            .as_array()
            .unwrap()
            .len(),
        2
    );
    // Resuming a finished run is refused.
    let o = evoswarm(
        &["run", "--quiet", "--resume", broken.to_str().unwrap()],
        None,
    );
    assert!(!o.status.success());
    for d in [whole, broken] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

/// Issue 12: SIGTERM to `launch` after 600 s left nothing. Now SIGTERM (or Ctrl-C) ends a run
/// after the cycle under way with the summary of the cycles so far, marked interrupted, and a
/// checkpoint of that cycle (even with periodic checkpoints off); a fresh run into the folder is
/// refused, naming `--resume`, and `--resume` continues from the very cycle where it stopped, to
/// the uninterrupted run's results.
#[test]
fn a_terminated_run_writes_its_summary_so_far_and_resumes_where_it_stopped() {
    let set = [
        "robots=10",
        "cycles=60000",
        "record.trace=true",
        "distributed.checkpoint_interval=0",
    ];
    let args = |out: &Path| run_args("5", &set, out);
    let (whole, broken) = (tmp("term-whole"), tmp("term-broken"));
    ok(&args(&whole).iter().map(String::as_str).collect::<Vec<_>>());
    let stop_at_row = 50 + nanos() % 400;
    let child = Command::new(env!("CARGO_BIN_EXE_evoswarm"))
        .args(args(&broken))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while rows(&broken) < stop_at_row && start.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(1));
    }
    nix::sys::signal::kill(
        nix::unistd::Pid::from_raw(child.id() as i32),
        nix::sys::signal::Signal::SIGTERM,
    )
    .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(!out.status.success(), "an interrupted run is not a success");
    let err = String::from_utf8_lossy(&out.stderr);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(broken.join("summary.json")).unwrap())
            .unwrap();
    let c = summary["execution"]["interrupted_after"].as_u64().unwrap();
    eprintln!("terminated after cycle {c}");
    assert!(c > 0 && c < 60000, "{c}");
    assert_eq!(
        summary["cycles"].as_u64(),
        Some(c),
        "the figures are of the cycles so far"
    );
    assert!(
        err.contains(&format!("interrupted after cycle {c} of 60000"))
            && err.contains("evoswarm run --resume"),
        "{err}"
    );
    let o = evoswarm(&["inspect", broken.to_str().unwrap()], None);
    assert!(
        String::from_utf8_lossy(&o.stdout).contains(&format!("INTERRUPTED after cycle {c}")),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    let o = evoswarm(
        &args(&broken).iter().map(String::as_str).collect::<Vec<_>>(),
        None,
    );
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("holds an interrupted run"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    ok(&["run", "--quiet", "--resume", broken.to_str().unwrap()]);
    assert_eq!(run_part(&whole), run_part(&broken));
    same_files(
        &whole,
        &broken,
        &["timeseries.csv", "trace.csv", "trajectory.csv", "best.marb"],
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(broken.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(
        summary["execution"]["resumed_after"],
        serde_json::json!([c])
    );
    assert!(summary["execution"].get("interrupted_after").is_none());
    assert!(
        !broken.join("checkpoints").exists(),
        "a finished run keeps no checkpoints"
    );
    for d in [whole, broken] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

/// Issue 12: a field of 200 × 200 m ran 14 s and then aborted allocating 90 GB for
/// `trajectory.png`, and 10 km (the allowed maximum then) aborted at the start (an 85 GB grid).
/// Now a field is at most 100 m a side, refused beyond with the field named, and a large
/// field's pictures are scaled down to at most 4096 pixels a side.
#[test]
fn a_large_field_runs_and_a_too_large_one_is_refused_by_name() {
    let out = tmp("large-field");
    let dir = out.display().to_string();
    ok(&[
        "run",
        "--quiet",
        "--set",
        "robots=3",
        "--set",
        "cycles=300",
        "--set",
        "arena.field.width=100000",
        "--set",
        "arena.field.height=60000",
        "--out",
        &dir,
    ]);
    let png = std::fs::read(out.join("trajectory.png")).unwrap();
    // PNG header: width and height as big-endian u32 at bytes 16..24.
    let side = |k: usize| u32::from_be_bytes(png[k..k + 4].try_into().unwrap());
    assert_eq!((side(16), side(20)), (4096, 2458));
    let o = evoswarm(
        &["run", "--quiet", "--set", "arena.field.width=200000"],
        None,
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("field.width = 200000") && err.contains("100000 mm"),
        "{err}"
    );
    std::fs::remove_dir_all(&out).unwrap();
}

/// Issue 27: a swarm of 30 wall followers keeps its behaviour under the defaults (the gene
/// reading of mutation M, reproduction every 400 cycles) and loses it under the reading and
/// period used before (each byte with probability ε, every 100 cycles): the erosion benchmark of
/// docs/RESULTS.md, cut to 30,000 cycles.
#[test]
fn the_defaults_keep_a_swarm_of_wall_followers_and_the_byte_reading_erodes_it() {
    let wall = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/docs/results/baselines/wall-follower.marb"
    );
    let start = format!("start.behaviour_file=\"{wall}\"");
    let gate = |extra: &[&str], name: &str| {
        let out = tmp(name);
        let mut set = vec!["cycles=30000", start.as_str()];
        set.extend_from_slice(extra);
        let args = run_args("1", &set, &out);
        ok(&args.iter().map(String::as_str).collect::<Vec<_>>());
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        (
            s["gate_passings_per_100_cycles"].as_f64().unwrap(),
            s["behaviour"]["run"]["collisions_per_robot_per_1000"]
                .as_f64()
                .unwrap(),
        )
    };
    let (kept, calm) = gate(&[], "erosion-defaults");
    assert!(
        kept >= 2.0 && calm < 2.0,
        "defaults: {kept} passings, {calm} collisions"
    );
    let (eroded, bouncing) = gate(
        &["brain.behaviour_mutation.scope=byte", "brain.t_repr=100"],
        "erosion-byte",
    );
    assert!(
        eroded < 1.5 && bouncing > 5.0,
        "byte reading: {eroded} passings, {bouncing} collisions"
    );
}

/// Issue 31: `bench run --results` times the same run as `evoswarm run` makes it (results folder
/// and pictures included): both lines name the run's checksum, which is `evoswarm run`'s.
#[test]
fn bench_run_with_results_times_the_run_that_evoswarm_run_makes() {
    let set = ["robots=6", "cycles=3000"];
    let mut a = vec!["bench", "run", "--seed", "4", "--results"];
    for s in &set {
        a.extend(["--set", s]);
    }
    let text = ok(&a);
    let sums: Vec<&str> = text
        .lines()
        .filter_map(|l| l.split("checksum ").nth(1))
        .collect();
    assert_eq!(sums.len(), 2, "{text}");
    assert!(text.contains("with its results folder"), "{text}");
    let out = tmp("bench-results");
    let args = run_args("4", &set, &out);
    ok(&args.iter().map(String::as_str).collect::<Vec<_>>());
    let summary = run_part(&out);
    for s in sums {
        assert_eq!(s.trim(), summary["checksum"].as_str().unwrap(), "{text}");
    }
    std::fs::remove_dir_all(&out).unwrap();
}
