//! The `spp` application: command line, result files and (later) the sweep
//! service around the pure `spp-solver` crate. All I/O lives here.

pub mod cli;
pub mod params;
pub mod results;
pub mod simulation;
pub mod vtu;
