//! The discrepancy workflow (issue 5): where simulation and measurement
//! disagree, which missing effect explains it, and how much the gap
//! shrinks with it. [`observed`] prepares the measured runs, [`surface`]
//! is the fitting engine, [`workflow`] the steps (with [`locate`] for step b and [`candidates`]
//! for step c), [`report`] the output,
//! [`model`] the trait behind which the simulations run and [`service`]
//! its implementation on the service's queue and pool; [`synth`] writes
//! measured-like files from simulations. Over HTTP a workflow is a durable
//! job: [`request`] checks what is posted, [`queue`] stores it in the
//! `workflows` table, [`runner`] runs it.

mod candidates;
mod locate;
pub mod model;
pub mod observed;
pub mod queue;
pub mod report;
pub mod request;
pub mod runner;
pub mod service;
pub mod surface;
pub mod synth;
pub mod workflow;

#[cfg(test)]
mod tests;

pub use model::{Effect, ForceModel, ModelPoint, Request, SimCurve};
pub use observed::{observe, Observed};
pub use report::Report;
pub use workflow::{run, Settings};
