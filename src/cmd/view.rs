//! `evoswarm view`, `record` and `replay`: watching, recording and replaying a swarm, live on
//! its DDS domain (`crate::ros::tools`) or finished (`crate::view::serve`).

use crate::results::bag;
use crate::ros::node::{domain_id, init_logging};
use crate::ros::tools;
use crate::swarm::args::ConfigArgs;
use crate::util::signals::stop_flag;
use crate::view::serve::{ServeArgs, replay_view};
use crate::view::shared::check_speed;
use anyhow::{Result, anyhow};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct ViewArgs {
    /// A results folder, a rosbag2 folder or an .mcap file (none: a live swarm).
    pub dir: Option<PathBuf>,
    #[command(flatten)]
    pub serve: ServeArgs,
    #[command(flatten)]
    pub cfg: ConfigArgs,
    /// DDS domain id of a live swarm (default: ROS_DOMAIN_ID, else 0).
    #[arg(long, value_parser = clap::value_parser!(u16).range(0..=232))]
    pub domain_id: Option<u16>,
    /// A finished run plays at real time × SPEED (0: as fast as it goes).
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
}

impl ViewArgs {
    pub fn run(self) -> Result<()> {
        match self.dir {
            Some(d) => replay_view(&d, &self.cfg.layers()?, &self.serve, self.speed),
            None => {
                let domain = domain_id(self.domain_id)?;
                init_logging(None);
                tools::live_view(&self.cfg.layers()?, domain, &self.serve)
            }
        }
    }
}

#[derive(clap::Args)]
pub struct RecordArgs {
    /// The rosbag2 folder to create.
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub cfg: ConfigArgs,
    /// DDS domain id (default: ROS_DOMAIN_ID, else 0).
    #[arg(long, value_parser = clap::value_parser!(u16).range(0..=232))]
    pub domain_id: Option<u16>,
}

impl RecordArgs {
    pub fn run(self) -> Result<()> {
        let domain = domain_id(self.domain_id)?;
        init_logging(None);
        let stop = stop_flag()?;
        tools::record(&self.cfg.layers()?.build()?, domain, &self.out, &stop).map(|_| ())
    }
}

#[derive(clap::Args)]
pub struct ReplayArgs {
    /// An .mcap file, a rosbag2 folder or a results folder holding one.
    pub file: PathBuf,
    /// Real time × SPEED (0: as fast as it goes).
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// Publish the recorded topics on the DDS domain instead of showing them.
    #[arg(long)]
    pub publish: bool,
    /// DDS domain id for --publish (default: ROS_DOMAIN_ID, else 0).
    #[arg(long, value_parser = clap::value_parser!(u16).range(0..=232))]
    pub domain_id: Option<u16>,
    #[command(flatten)]
    pub serve: ServeArgs,
    #[command(flatten)]
    pub cfg: ConfigArgs,
}

impl ReplayArgs {
    pub fn run(self) -> Result<()> {
        if !self.publish {
            return replay_view(&self.file, &self.cfg.layers()?, &self.serve, self.speed);
        }
        let domain = domain_id(self.domain_id)?;
        init_logging(None);
        check_speed(self.speed).map_err(|e| anyhow!("--{e}"))?;
        let rec = bag::read(&self.file)?;
        if let Some(why) = &rec.cut {
            eprintln!(
                "{}: cut short ({why}); publishing up to its last whole chunk",
                self.file.display()
            );
        }
        let cfg = self.cfg.layers()?.build()?;
        let stop = stop_flag()?;
        let n = tools::publish(&rec, &cfg, domain, self.speed, &stop)?;
        println!("published {n} messages on DDS domain {domain}");
        Ok(())
    }
}
