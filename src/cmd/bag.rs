//! `evoswarm bag recover`: a recording cut by a kill rewritten whole (`crate::results::bag`).

use crate::results::bag;
use crate::swarm::config::Layers;
use anyhow::Result;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct BagArgs {
    #[command(subcommand)]
    pub what: BagWhat,
}

#[derive(clap::Subcommand)]
pub enum BagWhat {
    /// Rewrite a recording that a kill cut short (FILE.mcap, its rosbag2 folder, or the
    /// results folder holding it) with its summary, index and metadata.yaml, keeping every
    /// whole chunk; say how many messages it kept and up to which cycle.
    Recover {
        /// An .mcap file, a rosbag2 folder or a results folder holding one.
        path: PathBuf,
    },
}

impl BagArgs {
    pub fn run(self) -> Result<()> {
        match self.what {
            BagWhat::Recover { path } => {
                // The run's period (its results folder's config.toml) names the cycles.
                let cfg = crate::view::serve::config_of(&path, &Layers::default())?;
                let r = bag::recover(&path, cfg.distributed.period_ms)?;
                let upto = match r.last_cycle {
                    Some(c) => format!("up to cycle {c}"),
                    None => "with no /clock".to_string(),
                };
                match &r.cut {
                    Some(why) => println!(
                        "recovered {}: kept {} messages on {} topics, {upto} (the file ended in \
                         its chunk under way: {why})",
                        r.path.display(),
                        r.messages,
                        r.topics
                    ),
                    None => println!(
                        "{} is whole: {} messages on {} topics, {upto}; nothing to recover",
                        r.path.display(),
                        r.messages,
                        r.topics
                    ),
                }
                Ok(())
            }
        }
    }
}
