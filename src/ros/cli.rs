//! The command lines of the two node binaries, `robot_node` and `arena_node`: plain flags
//! (clap) and ROS 2 arguments (`--ros-args …`, [`super::args`]), both filling the same
//! [`RunConfig`] layers as `evoswarm run`:
//!
//! ```text
//! defaults → --config FILE → --params-file YAML → -p key:=value → --set key=value → --seed/--mode
//! ```

use crate::ros::args::RosArgs;
use crate::swarm::args::ConfigArgs;
use crate::swarm::args::OutputArgs;
use crate::swarm::config::Layers;
use crate::swarm::config::Middleware;
use crate::swarm::config::RunConfig;
use anyhow::{Context, Result, anyhow};
use clap::Parser;
use std::process::ExitCode;

/// Flags both nodes take.
#[derive(clap::Args, Clone, Debug)]
pub struct Common {
    #[command(flatten)]
    pub config: ConfigArgs,
    /// DDS domain (default: ROS_DOMAIN_ID, else 0).
    #[arg(long, value_parser = clap::value_parser!(u16).range(0..=232))]
    pub domain_id: Option<u16>,
}

/// `robot_node`: one robot of a distributed swarm.
#[derive(Parser, Debug)]
#[command(
    name = "robot_node",
    version,
    about = "One robot of an evoswarm swarm: its brain as a ROS 2 node",
    after_help = "ROS 2 arguments: --ros-args -r __ns:=/robot_3 -p key:=value --params-file FILE.yaml"
)]
struct RobotCli {
    /// This robot's id, 0..robots−1 (default: the `robot` parameter, else the number that ends
    /// the namespace, as in /robot_3).
    #[arg(long)]
    robot: Option<u32>,
    /// Keep this robot's state here (state file and journal, docs/PROTOCOL.md "Robot state");
    /// started again with the same folder, the robot continues where it was.
    #[arg(long, value_name = "DIR")]
    state_dir: Option<std::path::PathBuf>,
    /// Continue from the state of this checkpoint cycle (a run resumed from the arena's
    /// checkpoint; needs --state-dir).
    #[arg(long, value_name = "CYCLE", requires = "state_dir")]
    resume_cycle: Option<u64>,
    #[command(flatten)]
    common: Common,
}

/// `arena_node`: the simulated field of a distributed swarm.
#[derive(Parser, Debug)]
#[command(
    name = "arena_node",
    version,
    about = "The Jasmine IIIp arena of an evoswarm swarm as a ROS 2 node",
    after_help = "ROS 2 arguments: --ros-args -p key:=value --params-file FILE.yaml"
)]
struct ArenaCli {
    #[command(flatten)]
    output: OutputArgs,
    /// Continue the run in --out from its newest checkpoint (the robots resume from their
    /// states of the same cycle: `robot_node --resume-cycle`).
    #[arg(long)]
    resume: bool,
    #[command(flatten)]
    common: Common,
}

fn layers(c: &Common, params: crate::ros::args::Params) -> Result<Layers> {
    Ok(Layers {
        params,
        ..c.config.layers()?
    })
}

fn domain(c: &Common) -> Result<u16> {
    crate::ros::node::domain_id(c.domain_id)
}

/// Runs `f` on the node's thread: a single-threaded tokio runtime on DDS (the DDS stack has its
/// own threads); on Zenoh a runtime with one worker, because the Zenoh crate blocks in place
/// (which tokio allows only in a multi-threaded runtime's `block_on`) and has its own threads
/// too ([`zenoh_threads`]).
fn block_on<T>(
    d: &crate::swarm::config::DistributedConfig,
    f: impl std::future::Future<Output = Result<T>>,
) -> Result<T> {
    if d.direct_send {
        // rustdds reads it when the node's first writer is made (vendor/README.md, "Direct
        // send"). SAFETY: set before the runtime and the DDS stack start, while this process
        // has one thread.
        unsafe { std::env::set_var("RUSTDDS_DIRECT_SEND", "1") };
    }
    let rt = match d.middleware {
        Middleware::Dds => tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build(),
        Middleware::Zenoh => {
            zenoh_threads();
            tokio::runtime::Builder::new_multi_thread()
                .worker_threads(1)
                .enable_all()
                .build()
        }
    }
    .context("starting the tokio runtime")?;
    rt.block_on(f)
}

/// Zenoh's own runtimes, one thread each unless `ZENOH_RUNTIME` says otherwise: its default of
/// two receiving threads per process doubles the threads of a swarm of single-robot processes
/// on a host that has two cores for a hundred of them.
fn zenoh_threads() {
    if std::env::var_os("ZENOH_RUNTIME").is_none() {
        // SAFETY: called before the runtime starts, while this process has one thread (the
        // DDS stack starts later, in the node).
        unsafe { std::env::set_var("ZENOH_RUNTIME", "(rx: (worker_threads: 1))") };
    }
}

fn exit(name: &str, r: Result<()>) -> ExitCode {
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{name}: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn split_args() -> Result<(Vec<String>, RosArgs)> {
    crate::ros::args::split(std::env::args().skip(1))
}

/// The robot id a namespace such as `/robot_3` names: the number that ends it.
fn id_of_namespace(ns: &str) -> Option<u32> {
    let start = ns.trim_end_matches(|c: char| c.is_ascii_digit()).len();
    ns[start..].parse().ok()
}

pub fn robot_main() -> ExitCode {
    exit("robot_node", robot())
}

fn robot() -> Result<()> {
    let (plain, ros_args) = split_args()?;
    let cli = RobotCli::try_parse_from(std::iter::once("robot_node".to_string()).chain(plain))
        .unwrap_or_else(|e| e.exit());
    crate::ros::node::init_logging(ros_args.log_level.as_deref());
    let node_name = ros_args
        .node_name
        .clone()
        .unwrap_or_else(|| crate::protocol::topics::ROBOT_NODE.to_string());
    // The id decides the default namespace, and the namespace may decide the id.
    let ns_given = ros_args.namespace.clone();
    let (params, apart) = ros_args.parameters(
        &node_name,
        &format!("{}/{node_name}", ns_given.as_deref().unwrap_or("")),
        &["robot"],
    )?;
    let from_param = match apart.get("robot") {
        Some(v) => Some(
            v.as_integer()
                .and_then(|i| u32::try_from(i).ok())
                .ok_or_else(|| {
                    anyhow!("parameter robot = {v} is out of range (allowed: 0..robots)")
                })?,
        ),
        None => None,
    };
    let robot = cli
        .robot
        .or(from_param)
        .or_else(|| ns_given.as_deref().and_then(id_of_namespace))
        .ok_or_else(|| {
            anyhow!("which robot is this? give --robot N, -p robot:=N or a namespace like /robot_3")
        })?;
    let namespace = ns_given.unwrap_or_else(|| crate::protocol::topics::robot_namespace(robot));
    let config: RunConfig = layers(&cli.common, params)?.build()?;
    let opts = crate::ros::robot::RobotOptions {
        robot,
        namespace,
        node_name,
        config,
        domain: domain(&cli.common)?,
        names: ros_args,
        state_dir: cli.state_dir,
        resume_cycle: cli.resume_cycle,
    };
    let d = opts.config.distributed.clone();
    let report = block_on(&d, crate::ros::robot::run(opts))?;
    log::info!(
        "robot {robot}: {} cycles, {} neighbour offers missed, {} malformed messages dropped",
        report.cycles,
        report.offers_missed,
        report.dropped
    );
    if report.offers_missed > 0 || report.dropped > 0 {
        eprintln!(
            "robot_node {robot}: {} neighbour offers missed, {} malformed messages dropped",
            report.offers_missed, report.dropped
        );
    }
    Ok(())
}

pub fn arena_main() -> ExitCode {
    exit("arena_node", arena())
}

fn arena() -> Result<()> {
    let (plain, ros_args) = split_args()?;
    let cli = ArenaCli::try_parse_from(std::iter::once("arena_node".to_string()).chain(plain))
        .unwrap_or_else(|e| e.exit());
    crate::ros::node::init_logging(ros_args.log_level.as_deref());
    // Its tool topics (poses, markers) live under its own namespace; the robots' topics are
    // named absolutely and /clock, /tf, /diagnostics are global (issue 15).
    let namespace = ros_args
        .namespace
        .clone()
        .unwrap_or_else(|| crate::protocol::topics::ARENA_NAMESPACE.to_string());
    let node_name = ros_args
        .node_name
        .clone()
        .unwrap_or_else(|| crate::protocol::topics::ARENA_NODE.to_string());
    let (params, _) = ros_args.parameters(
        &node_name,
        &format!("{}/{node_name}", namespace.trim_end_matches('/')),
        &[],
    )?;
    let config = layers(&cli.common, params)?.build()?;
    crate::ros::arena::check(&config)?;
    let out = cli
        .output
        .out
        .unwrap_or_else(|| crate::results::record::default_out(&config));
    let opts = crate::ros::arena::ArenaOptions {
        config,
        out: out.clone(),
        quiet: cli.output.quiet,
        domain: domain(&cli.common)?,
        namespace,
        names: ros_args,
        resume: cli.resume,
    };
    let d = opts.config.distributed.clone();
    let summary = block_on(&d, crate::ros::arena::run(opts))?;
    if !cli.output.quiet {
        println!("{}", crate::results::inspect::describe(&summary));
        println!(
            "{:.0} cycles/s, start-up {:.2} s; results in {}",
            summary.execution.cycles_per_s,
            summary.execution.startup_s.unwrap_or(0.0),
            out.display()
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn robot_ids_come_from_namespaces() {
        assert_eq!(super::id_of_namespace("/robot_3"), Some(3));
        assert_eq!(super::id_of_namespace("/swarm/r17"), Some(17));
        assert_eq!(super::id_of_namespace("/robot_"), None);
    }
}
