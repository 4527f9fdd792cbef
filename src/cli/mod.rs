//! Subcommands of the `spp` binary.

pub mod bench;
pub mod discrepancy;
pub mod geometry;
pub mod mesh;
pub mod serve;
pub mod simulate;
