//! Stopping a run on SIGTERM or SIGINT: a flag the runner's loop reads after every cycle, so
//! that a stopped run still writes its summary (marked `interrupted_after`) and keeps its
//! checkpoints for `--resume`. A second signal of the same kind ends the process at once.

use anyhow::{Context, Result};
use signal_hook::consts::{SIGINT, SIGTERM};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// A flag that becomes true at the first SIGTERM or SIGINT; at the second the process exits
/// with the signal's conventional code (128 + its number).
pub fn stop_flag() -> Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [SIGTERM, SIGINT] {
        // Registered first, so it acts only once the flag is set: the second signal.
        signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, Arc::clone(&stop))
            .context("installing a signal handler")?;
        signal_hook::flag::register(sig, Arc::clone(&stop))
            .context("installing a signal handler")?;
    }
    Ok(stop)
}
