//! Utilities that know nothing of swarms: bounded file reading and atomic writes ([`io`]),
//! stopping on SIGTERM / SIGINT ([`signals`]), two-sample statistics ([`stats`]), and drawing
//! (Graphviz, trajectory pictures, [`draw`]).
//!
//! May import: nothing of this crate.

pub mod draw;
pub mod io;
pub mod signals;
pub mod stats;
