//! Command-line argument groups (clap) shared by `evoswarm`'s subcommands and the two node
//! binaries, so that `run`, `launch`, `sweep`, `arena_node` and `robot_node` take the same
//! configuration flags and turn them into the same [`Layers`].

use crate::swarm::config::Layers;
use std::path::PathBuf;

/// The configuration layers of a run (see `config` for their order).
#[derive(clap::Args, Clone, Debug)]
pub struct ConfigArgs {
    /// TOML configuration file (unknown keys are rejected).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override any configuration field, e.g. --set robots=10 --set brain.t_mut=50 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// The run seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Genotype-phenotype mapping and mutation: flexible, fixed or mold.
    #[arg(long)]
    pub mode: Option<robot_node::Mode>,
}

impl ConfigArgs {
    /// The layers these flags give (the file read now; no ROS parameters).
    pub fn layers(&self) -> anyhow::Result<Layers> {
        let file = match &self.config {
            Some(p) => Some((
                p.display().to_string(),
                crate::util::io::read_input(p, crate::util::io::Limit::CONFIG)?,
            )),
            None => None,
        };
        Ok(Layers {
            file,
            params: Vec::new(),
            set: self.set.clone(),
            seed: self.seed,
            mode: self.mode,
        })
    }

    /// Refuses every configuration flag: `what` (e.g. `--resume`) takes its configuration
    /// from elsewhere.
    pub fn refuse_with(&self, what: &str) -> anyhow::Result<()> {
        if self.config.is_some()
            || !self.set.is_empty()
            || self.seed.is_some()
            || self.mode.is_some()
        {
            anyhow::bail!(
                "{what} continues a run with the configuration it started with (its config.toml); \
                 --config, --set, --seed and --mode cannot change it"
            );
        }
        Ok(())
    }
}

/// Where a run's results go, and whether the terminal hears of it.
#[derive(clap::Args, Clone, Debug)]
pub struct OutputArgs {
    /// Results folder (default: a new folder under runs/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// No progress and no summary on the terminal.
    #[arg(long)]
    pub quiet: bool,
}
