//! The `spp` application: command line, result files and the sweep
//! service around the pure `spp-solver` crate. All I/O lives here.

pub mod cli;
pub mod config;
pub mod data_dir;
pub mod discrepancy;
pub mod http;
pub mod local_service;
pub mod measured;
pub mod params;
pub mod peer;
pub mod plot;
pub mod queue;
pub mod queue_model;
pub mod results;
pub mod simulation;
pub mod slurm;
pub mod startup;
pub mod sweep;
pub mod text;
pub mod token;
pub mod vtu;
pub mod worker;
