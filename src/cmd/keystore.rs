//! `evoswarm keystore`: DDS Security keystores in the SROS2 layout (`crate::ros::keystore`,
//! docs/SECURITY.md).

use crate::ros::keystore::{self, Validity};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct KeystoreArgs {
    #[command(subcommand)]
    pub what: KeystoreWhat,
}

#[derive(clap::Subcommand)]
pub enum KeystoreWhat {
    /// A new keystore in DIR: one CA, the governance, and the enclaves /robot_0 … /robot_<N-1>,
    /// /arena and /tools, each with the permissions of its role.
    Create {
        dir: PathBuf,
        /// Robots in the swarm (an enclave each).
        #[arg(long)]
        robots: usize,
        /// sign: authenticated and tamper-proof; encrypt: also confidential.
        #[arg(long, value_enum, default_value = "sign")]
        protection: crate::ros::keystore::Protection,
        /// Validity of the certificates and permissions, in days.
        #[arg(long, default_value_t = 3650, value_parser = clap::value_parser!(u32).range(1..=36500))]
        days: u32,
    },
    /// Add (or renew) enclave NAME (/robot_<i>, /arena, or a tools name) to the keystore in
    /// DIR, signed by its CA.
    Enclave {
        dir: PathBuf,
        name: String,
        /// Validity of the certificate and permissions, in days.
        #[arg(long, default_value_t = 3650, value_parser = clap::value_parser!(u32).range(1..=36500))]
        days: u32,
        /// A certificate that expired yesterday, its permissions still valid (to test that a
        /// swarm refuses it).
        #[arg(long)]
        expired: bool,
    },
}

impl KeystoreArgs {
    pub fn run(self) -> anyhow::Result<()> {
        match self.what {
            KeystoreWhat::Create {
                dir,
                robots,
                protection,
                days,
            } => {
                let v = Validity {
                    days,
                    expired: false,
                };
                keystore::create(&dir, robots, protection, v)?;
                println!(
                    "keystore for {robots} robots ({protection:?} protection) in {}",
                    dir.display()
                );
            }
            KeystoreWhat::Enclave {
                dir,
                name,
                days,
                expired,
            } => {
                let e = keystore::enclave(&dir, &name, Validity { days, expired })?;
                println!("enclave {name} in {}", e.display());
            }
        }
        Ok(())
    }
}
