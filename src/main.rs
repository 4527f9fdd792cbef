//! `spp`: single-pillar-pair contact simulations. The command-line front end;
//! all numerics live in the `spp-solver` crate.

use clap::{Parser, Subcommand};
use spp::cli;

#[derive(Parser)]
#[command(
    name = "spp",
    version,
    about = "Single-pillar-pair contact simulations of soft PDMS pillars"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Build the two-body SPP mesh, report its size and quality, write VTK.
    Mesh(cli::mesh::MeshArgs),
    /// Run one SPP simulation to separation.
    Simulate(cli::simulate::SimulateArgs),
    /// Write the job of `simulate` (same flags) as an Abaqus/CalculiX input deck.
    ExportInp(cli::export_inp::ExportInpArgs),
    /// Compare spp's result file with CalculiX's .dat of the exported deck.
    PeerCompare(cli::peer_compare::PeerCompareArgs),
    /// Element check: spp's locking cantilever in spp and in CalculiX (C3D8, C3D8I, C3D8R).
    PeerLocking(cli::peer_locking::PeerLockingArgs),
    /// Time one Newton iteration (assembly, factorization, solve) on the SPP mesh.
    BenchNewton(cli::bench::BenchArgs),
    /// Run the sweep service: HTTP API, SQLite job queue, local worker pool
    /// or Slurm executor.
    Serve(cli::serve::ServeArgs),
    /// Run jobs of a `spp serve` elsewhere, over HTTP (a Slurm task, or by hand).
    Worker(cli::worker::WorkerArgs),
    /// Find where simulations and measurements disagree and which missing
    /// effect explains it; writes report.json, report.md and SVG plots.
    Discrepancy(cli::discrepancy::DiscrepancyArgs),
    /// Write measured-like tribometer files from simulations with chosen
    /// effects, noise and an unknown displacement origin.
    Synth(cli::discrepancy::SynthArgs),
}

fn main() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::Mesh(args) => cli::mesh::run(args),
        Command::BenchNewton(args) => cli::bench::run(args),
        Command::Simulate(args) => cli::simulate::run(args),
        Command::ExportInp(args) => cli::export_inp::run(args),
        Command::PeerCompare(args) => cli::peer_compare::run(args),
        Command::PeerLocking(args) => cli::peer_locking::run(args),
        Command::Serve(args) => cli::serve::run(args),
        Command::Worker(args) => cli::worker::run(args),
        Command::Discrepancy(args) => cli::discrepancy::run_discrepancy(args),
        Command::Synth(args) => cli::discrepancy::run_synth(args),
    }
}
