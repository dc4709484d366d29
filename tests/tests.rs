//! Integration tests that run the real `evoswarm` binary as a separate process.

mod cli;
mod distributed;
mod run;
mod security;
mod util;
mod view;
