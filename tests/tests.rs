//! Integration tests that run the real `evoswarm` binary as a separate process.

mod cli;
mod distributed;
mod recording;
mod run;
mod security;
mod slurm;
mod util;
mod view;
