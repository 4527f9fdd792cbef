//! Subcommands of the `spp` binary.

pub mod bench;
pub mod discrepancy;
pub mod export_inp;
pub mod geometry;
pub mod job_args;
pub mod mesh;
pub mod peer_compare;
pub mod peer_locking;
mod progress;
pub mod serve;
pub mod simulate;
pub mod worker;
