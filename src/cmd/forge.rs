//! `evoswarm forge`: the attacker of the security tests (`crate::ros::forge`).

use crate::ros::forge::{ForgeOptions, forge, report};
use crate::ros::node::{domain_id, init_logging};
use crate::swarm::args::ConfigArgs;
use crate::util::signals::stop_flag;

#[derive(clap::Args)]
pub struct ForgeArgs {
    #[command(flatten)]
    pub cfg: ConfigArgs,
    /// DDS domain id (default: ROS_DOMAIN_ID, else 0).
    #[arg(long, value_parser = clap::value_parser!(u16).range(0..=232))]
    pub domain_id: Option<u16>,
    /// The robots to speak for (comma separated; default: every robot of the configuration).
    #[arg(long = "as", value_name = "IDS", value_delimiter = ',')]
    pub targets: Vec<u32>,
    /// Leave these robots out of the default --as (comma separated).
    #[arg(
        long,
        value_name = "IDS",
        value_delimiter = ',',
        conflicts_with = "targets"
    )]
    pub except: Vec<u32>,
    /// The fitness claimed (default: 90 % of the highest plausible fitness).
    #[arg(long)]
    pub fitness: Option<f64>,
    /// How long to forge, in seconds.
    #[arg(long, default_value_t = 30.0)]
    pub seconds: f64,
    /// The DDS Security enclave (as --ros-args --enclave).
    #[arg(long)]
    pub enclave: Option<String>,
}

impl ForgeArgs {
    pub fn run(self) -> anyhow::Result<()> {
        let cfg = self.cfg.layers()?.build()?;
        let domain = domain_id(self.domain_id)?;
        init_logging(None);
        let fitness = self.fitness.unwrap_or(0.9 * cfg.brain.fitness_bounds().1);
        let targets = match self.targets.is_empty() {
            true => ForgeOptions::all_but(&cfg, &self.except),
            false => self.targets,
        };
        let seconds = self.seconds;
        anyhow::ensure!(
            seconds.is_finite() && seconds > 0.0 && seconds <= 86_400.0,
            "--seconds = {seconds} is out of range (allowed: > 0 and <= 86400)"
        );
        let stop = stop_flag()?;
        let opts = ForgeOptions {
            targets,
            fitness,
            seconds,
            enclave: self.enclave,
        };
        let f = forge(&cfg, domain, &opts, &stop)?;
        println!("{}", report(&f));
        Ok(())
    }
}
