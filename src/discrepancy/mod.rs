//! The discrepancy workflow: where simulation and measurement
//! disagree, which missing effect explains it, and how much the gap
//! shrinks with it. [`observed`] prepares the measured runs, [`surface`]
//! is the fitting engine with [`misfit`] its measure and `fit` its
//! primitives, [`workflow`] the steps (with `locate` for step b and
//! `candidates` for step c) on its [`settings`], [`report`] the output,
//! [`model`] the trait behind which the simulations run (implemented on the
//! service's queue and pool by `crate::queue_model`); [`synth`] writes
//! measured-like files from simulations. Over HTTP a workflow is a durable
//! job: [`request`] checks what is posted, [`queue`] stores it in the
//! `workflows` table, [`runner`] runs it.

mod candidates;
mod fit;
pub mod interval;
mod locate;
pub mod misfit;
pub mod model;
pub mod observed;
pub mod queue;
pub mod report;
pub mod request;
pub mod runner;
pub mod settings;
pub mod surface;
pub mod synth;
pub mod workflow;

#[cfg(test)]
mod tests;

pub use model::{Effect, ForceModel, ModelPoint, Request, SimCurve};
pub use observed::{observe, Observed};
pub use report::Report;
pub use settings::Settings;
pub use workflow::run;
