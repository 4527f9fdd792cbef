//! The single-pillar-pair run (SPEC sections 1 to 5): problem set-up from the
//! user's parameters, the quasi-static driver, and what each increment
//! records. The service turns [`record::IncrementRecord`]s into the HDF5
//! result file; nothing here does I/O.

pub mod params;
pub mod record;
pub mod run;
pub mod setup;

pub use params::{LinearSolverChoice, SppParams, MAX_INCREMENT};
pub use run::{run_spp, SppError, SppRun, SppSummary};
