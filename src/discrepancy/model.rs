//! What the workflow asks of a simulation model, behind one trait so that
//! the fitting logic can be tested against a cheap surrogate: for a batch
//! of (configuration, model parameters, travel) it returns the force
//! histories. The real implementation (`crate::queue_model::QueueModel`)
//! submits the batch as a sweep to the service's queue and pool.
//!
//! Units: mm, N, MPa; work of adhesion in J/m^2 (as in sweep specs).

use crate::measured::Configuration;
use serde::{Deserialize, Serialize};

/// The candidate effects of SPEC 6.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Effect {
    Adhesion,
    InterfacialShearStrength,
    TipSubstrateContact,
}

impl Effect {
    pub const ALL: [Effect; 3] = [
        Effect::Adhesion,
        Effect::InterfacialShearStrength,
        Effect::TipSubstrateContact,
    ];

    /// The name used in reports (`report.json`'s `verdict`).
    pub fn name(self) -> &'static str {
        match self {
            Effect::Adhesion => "adhesion",
            Effect::InterfacialShearStrength => "interfacial_shear_strength",
            Effect::TipSubstrateContact => "tip_substrate_contact",
        }
    }

    /// The name of its fitted parameter in `parameters`, with units; None
    /// for a switch.
    pub fn parameter(self) -> Option<(&'static str, &'static str)> {
        match self {
            Effect::Adhesion => Some(("adhesion_work", "J/m^2")),
            Effect::InterfacialShearStrength => Some(("shear_strength", "MPa")),
            Effect::TipSubstrateContact => None,
        }
    }
}

/// The model's parameters for one run (at the model's shear modulus).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ModelPoint {
    /// Coulomb coefficient.
    pub mu: f64,
    /// Shear modulus G (MPa).
    pub shear_modulus: f64,
    /// Work of adhesion W (J/m^2), 0 = none.
    pub adhesion_work: f64,
    /// Range of adhesion delta (mm); not fitted (see `settings::Settings`).
    pub adhesion_range: f64,
    /// Interfacial shear strength tau0 (MPa).
    pub shear_strength: f64,
    /// Tip-substrate contact.
    pub tip_contact: bool,
}

/// Range of adhesion of the candidate and of `spp synth` (mm): the sweep
/// default. Not fitted: the candidate's parameter is W.
pub const ADHESION_RANGE: f64 = 0.05;

impl ModelPoint {
    /// The baseline (Coulomb only) at `mu` and `shear_modulus`.
    pub fn baseline(mu: f64, shear_modulus: f64) -> ModelPoint {
        ModelPoint {
            mu,
            shear_modulus,
            adhesion_work: 0.0,
            adhesion_range: ADHESION_RANGE,
            shear_strength: 0.0,
            tip_contact: false,
        }
    }

    /// This point with `effect` at `value` (ignored for the switch).
    pub fn with(mut self, effect: Effect, value: f64) -> ModelPoint {
        match effect {
            Effect::Adhesion => self.adhesion_work = value,
            Effect::InterfacialShearStrength => self.shear_strength = value,
            Effect::TipSubstrateContact => self.tip_contact = true,
        }
        self
    }
}

/// One simulation to run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Request {
    pub config: Configuration,
    pub point: ModelPoint,
    /// Driver travel (mm).
    pub u_max: f64,
}

/// A simulated history: driver displacement (mm), shear and normal force (N).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SimCurve {
    pub u: Vec<f64>,
    pub shear: Vec<f64>,
    pub normal: Vec<f64>,
}

/// A source of simulated histories.
pub trait ForceModel {
    /// Runs (or finds) every request; the curves in request order.
    fn evaluate(&mut self, requests: &[Request]) -> anyhow::Result<Vec<SimCurve>>;

    /// Several independent batches, each with its own outcome; an
    /// implementation may run them concurrently. The default runs them one
    /// after the other.
    fn evaluate_many(&mut self, batches: &[Vec<Request>]) -> Vec<anyhow::Result<Vec<SimCurve>>> {
        batches.iter().map(|b| self.evaluate(b)).collect()
    }

    /// Called between the workflow's stages with a fraction done and a
    /// sentence (progress for the HTTP job); the default ignores it.
    fn progress(&mut self, _fraction: f64, _stage: &str) {}
}
