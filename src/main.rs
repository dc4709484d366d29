//! `evoswarm`: the command-line tool of the evoswarm project.
//!
//! This file only dispatches: each subcommand's arguments and code live in its module of
//! `evoswarm::cmd`. Errors are printed with their causes and exit non-zero.

use clap::{Parser, Subcommand};
use evoswarm::cmd;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "evoswarm",
    version,
    about = "Decentralized online evolution of robot swarms with a completely evolvable genotype-phenotype mapping"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a swarm evolving in one process (defaults: the paper's 30 robots, 300,000 cycles, flexible GPM).
    Run(cmd::run::RunArgs),
    /// Run a distributed swarm: an arena process and one ROS 2 robot process per robot, in a
    /// private network namespace, each logging to the results folder's logs/ (defaults: the
    /// paper's 30 robots and 300,000 cycles).
    Launch(cmd::launch::LaunchArgs),
    /// Watch a swarm on a web page: a live distributed swarm (no DIR: the swarm of the
    /// configuration on the DDS domain), or a finished run (a results folder or a recording)
    /// with a time slider.
    View(cmd::view::ViewArgs),
    /// Record every topic of a live distributed swarm into a rosbag2 folder (MCAP) until
    /// Ctrl-C or the end of its run.
    Record(cmd::view::RecordArgs),
    /// Play a recording: into the web view (default), or with --publish on its topics again,
    /// with /clock, at real time × --speed.
    Replay(cmd::view::ReplayArgs),
    /// Run a grid of configurations × seeds in parallel (resumable), e.g. the paper's three blocks.
    Sweep(cmd::sweep::SweepArgs),
    /// Compare two selections of runs from sweep aggregates (Welch CI, Mann–Whitney U, effect sizes).
    Compare(cmd::compare::CompareArgs),
    /// Show an earlier run's summary and draw its pictures again.
    Inspect(cmd::inspect::InspectArgs),
    /// Print a gene that the universal translator u decodes to the automaton in FILE.
    Encode(cmd::automata::EncodeArgs),
    /// Decode a gene (decimal bytes) into an automaton and print it in the text form.
    Decode(cmd::automata::DecodeArgs),
    /// Run a behaviour automaton on rows of 7 sensor values and print `<state> <operation>` per row.
    Trace(cmd::automata::TraceArgs),
    /// Print an automaton as Graphviz DOT, and write SVG where Graphviz is installed.
    Draw(cmd::automata::DrawArgs),
    /// Print the 7 sensor values of every robot of a scene (TOML: [[robot]] x, y, heading; optional [field]).
    Sense(cmd::world::SenseArgs),
    /// Run one robot with a behaviour automaton alone in the field and draw its trajectory (SVG
    /// and PNG, the start marked with an X), as the paper's Fig. 7–9.
    Solo(cmd::solo::SoloArgs),
    /// Draw a recorded trajectory file (CSV robot,cycle,x,y,heading) as SVG and PNG.
    DrawTrajectory(cmd::world::DrawTrajectoryArgs),
    /// Print the universal translator u (text form) or its self-reproducing gene g0.
    Universal(cmd::automata::UniversalArgs),
    /// What each universal translator makes of the genes mutation M grows (the share of `true`
    /// edges and of sensing automata, under the paper's finishing rule and the rule before
    /// issue 10), and how robust its decodings are to one mutation event (byte and gene scope).
    GpmStats(cmd::gpm_stats::GpmStatsArgs),
    /// DDS Security keystores in the SROS2 layout (docs/SECURITY.md).
    Keystore(cmd::keystore::KeystoreArgs),
    /// Speak in other robots' names on a swarm's DDS domain (the attacker of the security
    /// tests): genome offers with a plausible fitness and operations. Its credentials are
    /// whatever ROS_SECURITY_* give it.
    Forge(cmd::forge::ForgeArgs),
    /// Recordings (rosbag2 MCAP): `recover` rewrites one that a kill cut short.
    Bag(cmd::bag::BagArgs),
    /// The Zenoh router of a host's swarm (distributed.middleware = "zenoh"), until Ctrl-C or
    /// SIGTERM; `launch` starts one itself.
    Router(cmd::router::RouterArgs),
    /// Benchmarks that print their figures.
    Bench(cmd::bench::BenchArgs),
}

fn main() -> ExitCode {
    let done = match Cli::parse().command {
        Command::Run(a) => a.run().map(|()| ExitCode::SUCCESS),
        Command::Launch(a) => a.run(),
        Command::View(a) => a.run().map(|()| ExitCode::SUCCESS),
        Command::Record(a) => a.run().map(|()| ExitCode::SUCCESS),
        Command::Replay(a) => a.run().map(|()| ExitCode::SUCCESS),
        Command::Sweep(a) => a.run().map(|()| ExitCode::SUCCESS),
        Command::Compare(a) => a.run().map(|()| ExitCode::SUCCESS),
        Command::Inspect(a) => a.run().map(|()| ExitCode::SUCCESS),
        Command::Encode(a) => a.run().map(|()| ExitCode::SUCCESS),
        Command::Decode(a) => a.run().map(|()| ExitCode::SUCCESS),
        Command::Trace(a) => a.run().map(|()| ExitCode::SUCCESS),
        Command::Draw(a) => a.run().map(|()| ExitCode::SUCCESS),
        Command::Sense(a) => a.run().map(|()| ExitCode::SUCCESS),
        Command::Solo(a) => a.run().map(|()| ExitCode::SUCCESS),
        Command::DrawTrajectory(a) => a.run().map(|()| ExitCode::SUCCESS),
        Command::Universal(a) => a.run().map(|()| ExitCode::SUCCESS),
        Command::GpmStats(a) => a.run().map(|()| ExitCode::SUCCESS),
        Command::Keystore(a) => a.run().map(|()| ExitCode::SUCCESS),
        Command::Forge(a) => a.run().map(|()| ExitCode::SUCCESS),
        Command::Bag(a) => a.run().map(|()| ExitCode::SUCCESS),
        Command::Bench(a) => a.run().map(|()| ExitCode::SUCCESS),
        Command::Router(a) => a.run().map(|()| ExitCode::SUCCESS),
    };
    match done {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
