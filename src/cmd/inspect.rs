//! `evoswarm inspect`: an earlier run's summary and pictures (`crate::results::inspect`).

use anyhow::Result;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct InspectArgs {
    /// A results folder written by `evoswarm run`.
    pub dir: PathBuf,
}

impl InspectArgs {
    pub fn run(self) -> Result<()> {
        crate::results::inspect::inspect_cmd(&self.dir)
    }
}
