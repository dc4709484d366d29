//! Integration tests that run the real `evoswarm` binary as a separate process.

mod cli;
mod distributed;
mod run;
mod util;
mod view;
