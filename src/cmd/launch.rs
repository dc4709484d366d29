//! `evoswarm launch`: its arguments, turned into the launcher's options
//! (`crate::ros::launch`, which starts and supervises the processes).

use crate::ros::launch::{LaunchOptions, NetNs, launch_cmd, parse_ids};
use crate::swarm::args::{ConfigArgs, OutputArgs};
use anyhow::Result;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct LaunchArgs {
    /// Number of robot processes (the same as --set robots=N).
    #[arg(long)]
    pub robots: Option<usize>,
    #[command(flatten)]
    pub cfg: ConfigArgs,
    #[command(flatten)]
    pub output: OutputArgs,
    /// private: a network namespace of the swarm's own (no root needed, nothing changes on
    /// the host); host: the host's network.
    #[arg(long, value_enum, default_value = "private")]
    pub netns: NetNs,
    /// DDS domain id (default: ROS_DOMAIN_ID, else 0).
    #[arg(long, value_parser = clap::value_parser!(u16).range(0..=232))]
    pub domain_id: Option<u16>,
    /// Folder of the arena_node and robot_node binaries (default: next to evoswarm).
    #[arg(long)]
    pub bin_dir: Option<PathBuf>,
    /// Continue the interrupted run in DIR from its newest checkpoint, the robots from
    /// their states of that cycle (its logs/launch.toml; no other configuration flags).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["out", "robots"])]
    pub resume: Option<PathBuf>,
    /// Start only robots FIRST..LAST (inclusive) here, for a swarm spread over hosts: each
    /// host launches its part with the same configuration and DDS domain (default: all).
    #[arg(long, value_name = "FIRST..LAST", value_parser = parse_ids)]
    pub robot_ids: Option<(u32, u32)>,
    /// Start no arena here (it runs on another host); this host's robots end with its run.
    #[arg(long)]
    pub no_arena: bool,
    /// Show the swarm live on a web page (the URL is printed): `evoswarm view` as one more
    /// node on the swarm's domain, its page served on the host.
    #[arg(long)]
    pub view: bool,
    /// Record every topic into <out>/rosbag2 (rosbag2 MCAP: `ros2 bag info/play`, Foxglove).
    #[arg(long)]
    pub record: bool,
    /// DDS Security (SROS2): every process authenticated with its own enclave of
    /// --keystore (default: a new keystore in <out>/keystore), unauthenticated participants
    /// shut out, and each robot speaking only for itself (docs/SECURITY.md).
    #[arg(long)]
    pub secure: bool,
    /// The keystore of --secure (`evoswarm keystore create`): an enclave per robot and the
    /// arena's, /arena.
    #[arg(long, value_name = "DIR", requires = "secure")]
    pub keystore: Option<PathBuf>,
    #[command(flatten)]
    pub serve: crate::view::serve::ServeArgs,
}

impl LaunchArgs {
    /// The swarm's exit code: non-zero when a process failed.
    pub fn run(self) -> Result<ExitCode> {
        if self.resume.is_some() {
            self.cfg.refuse_with("--resume")?;
        }
        let mut layers = self.cfg.layers()?;
        if let Some(n) = self.robots {
            layers.set.insert(0, format!("robots={n}"));
        }
        launch_cmd(&LaunchOptions {
            layers,
            out: self.output.out,
            quiet: self.output.quiet,
            netns: self.netns,
            domain: self.domain_id,
            bin_dir: self.bin_dir,
            resume: self.resume,
            robot_ids: self.robot_ids,
            arena: !self.no_arena,
            view: self.view.then_some(self.serve),
            record: self.record,
            secure: self.secure.then_some(self.keystore),
        })
    }
}
