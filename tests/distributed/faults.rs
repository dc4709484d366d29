//! Faults: robots killed, restarted and rejoining, a killed swarm resumed, datagram loss,
//! processes paused and continued, and the soak that combines them; the lockstep run stays the
//! embedded run.

use super::*;

/// Stops process `pid` (SIGSTOP) for `how_long`, then lets it go on (SIGCONT).
fn pause(pid: u32, how_long: Duration) {
    signal(pid, Signal::SIGSTOP);
    std::thread::sleep(how_long);
    signal(pid, Signal::SIGCONT);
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

/// Issue 12: a robot killed with SIGKILL stayed dead, and started again by hand it began from
/// the start genome. Now `launch` starts it again, it continues from its state file and
/// journal, and the lockstep run is still the embedded run, line by line of the trace.
#[test]
fn killed_robots_come_back_with_their_genomes_and_the_run_stays_the_embedded_run() {
    rejoin(30, "rejoin", &[]);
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
    crate::util::need(&["nft"], "nftables");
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
