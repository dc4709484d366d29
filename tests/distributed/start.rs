//! Starting, running and stopping a distributed swarm: lockstep runs equal to the embedded
//! run (every selection, translator and mutation reading), 30 and 100 robot processes, the
//! realtime clock, the launchers (`evoswarm launch`, `swarm.sh`, the ros2 launch file) and
//! their refusals.

use super::*;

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

/// Issue 30: relayed offers (the default) reach each robot from its k = 7 neighbours alone, one
/// each per epoch; shared offers reach every robot from every other (and again when a robot
/// repeats its own). Both are the embedded run.
#[test]
fn offers_reach_the_robots_that_select_among_them() {
    let base = tmp("offers");
    let (n, epochs, k) = (12, 4, 7);
    let args = [
        "--seed",
        "9",
        "--set",
        "robots=12",
        "--set",
        "cycles=400",
        "--set",
        "brain.t_repr=100",
    ];
    let e = base.join("embedded");
    embedded(&e, &args);
    for (offers, domain) in [("relayed", 47), ("shared", 48)] {
        let d = base.join(offers);
        let set = format!("distributed.offers={offers}");
        let mut with = args.to_vec();
        with.extend(["--set", &set]);
        launch(domain, &d, &with);
        assert_eq!(run_part(&d), run_part(&e), "{offers}");
        let heard = summary(&d)["execution"]["offers_heard"].as_u64().unwrap();
        match offers {
            "relayed" => assert_eq!(heard, n * epochs * k, "{offers}"),
            // Every other robot's of each epoch; of the last (the run's last cycle) at least the
            // neighbours', which the robots wait for before their last status.
            _ => assert!(
                heard >= n * (epochs - 1) * (n - 1) + n * k,
                "{offers}: {heard}"
            ),
        }
    }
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
    // Issue 30: refused by name, with the cap and the commands that spread a swarm over hosts.
    assert!(
        err.contains("robots = 500") && err.contains("1..=119") && err.contains("120 participants"),
        "{err}"
    );
    assert!(
        err.contains("--robot-ids FIRST..LAST") && err.contains("--no-arena"),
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

/// Issue 15: `launch_scripts/swarm.launch.py` (launch_ros `Node` actions in namespaces) checked
/// with stand-ins for ROS 2's launch modules, and the swarm run from the command lines that
/// launch_ros builds for those Nodes.
#[test]
fn the_ros2_launch_file_runs_a_swarm() {
    let so = interop("launch_file", &tmp("launch-file"), 43, &[]);
    assert!(so.contains("launch_file: ok: 4 Nodes"), "{so}");
}

/// Issue 15: 100 robot processes on one host never completed their start (76–79 of 100 ready
/// after 400 s); issue 30: the most one host holds, 119 robots and the arena, start over DDS
/// and the lockstep run is the embedded run.
#[test]
fn a_swarm_of_119_robots_the_most_one_host_holds_starts_and_is_the_embedded_run() {
    let base = tmp("hundred");
    let args = [
        "--seed",
        "8",
        "--set",
        "robots=119",
        "--set",
        "cycles=200",
        "--set",
        "record.interval=50",
        "--set",
        "distributed.start_timeout_s=180",
    ];
    let (e, d) = (base.join("embedded"), base.join("distributed"));
    embedded(&e, &args);
    launch(42, &d, &args);
    same_results(&e, &d);
    let exec = &summary(&d)["execution"];
    assert!(exec.get("missing_robots").is_none(), "{exec}");
    eprintln!("119 robots: start-up {} s", exec["startup_s"]);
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

/// Issue 41: the control without selection (mutation only) is the same run distributed as
/// embedded, and nobody adopts.
#[test]
fn the_no_selection_control_gives_the_embedded_run_in_lockstep() {
    let s = same_run(
        64,
        "no-selection",
        "8",
        &["--set", "brain.control=no_selection"],
    );
    let fin = &s["final"];
    assert_eq!(fin["adoptions"].as_u64().unwrap(), 0, "{fin}");
    assert!(fin["behaviour_changes"].as_u64().unwrap() > 50, "{fin}");
}

/// Issue 41: random search (a random behaviour gene at every reproduction) is the same run
/// distributed as embedded.
#[test]
fn the_random_search_control_gives_the_embedded_run_in_lockstep() {
    let s = same_run(
        65,
        "random-search",
        "9",
        &["--set", "brain.control=random_search"],
    );
    let fin = &s["final"];
    assert_eq!(fin["adoptions"].as_u64().unwrap(), 0, "{fin}");
    assert!(fin["mean_behaviour_gene"].as_f64().unwrap() > 20.0, "{fin}");
}

/// Issue 41: `Move(0)` punished as not moving is the same run distributed as embedded.
#[test]
fn the_motion_reading_of_not_moving_gives_the_embedded_run_in_lockstep() {
    let s = same_run(
        66,
        "motion",
        "10",
        &["--set", "brain.fitness.moving=motion"],
    );
    assert!(
        s["final"]["adoptions"].as_u64().unwrap() > 8,
        "{}",
        s["final"]
    );
}

/// Issue 41: hardening (no mutation while the fitness is above a level) is the same run
/// distributed as embedded.
#[test]
fn hardening_gives_the_embedded_run_in_lockstep() {
    let s = same_run(67, "harden", "11", &["--set", "brain.harden_above=0"]);
    let fin = &s["final"];
    assert!(fin["adoptions"].as_u64().unwrap() > 8, "{fin}");
    assert!(fin["behaviour_changes"].as_u64().unwrap() > 20, "{fin}");
}

/// Issue 41: the loss probe needs an embedded run; launch refuses it by name before it starts
/// anything.
#[test]
fn launch_refuses_the_loss_probe_by_name() {
    let out = tmp("loss-probe");
    let o = launch_command(68, &out, &["--set", "record.loss_probe=true"])
        .output()
        .unwrap();
    crate::util::fails(&o, "record.loss_probe = true");
    assert!(!out.join("logs").exists(), "nothing was started");
}
