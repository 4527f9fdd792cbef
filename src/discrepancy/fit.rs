//! The fitting primitives of the workflow's steps a and c: the runs of a
//! set of model points, the optimum of a surface with its figures, and the
//! fitted parameters as reported.

use super::interval::{Interval, JointFit};
use super::misfit::{total, Misfit};
use super::model::{Effect, ModelPoint, Request};
use super::observed::Observed;
use super::report::ParameterValue;
use super::surface::{misfits, Prediction, Surface};
use std::collections::BTreeMap;

/// One request per configuration (those `only` keeps) and point, points
/// outer.
pub(super) fn requests(
    obs: &[Observed],
    points: &[ModelPoint],
    only: impl Fn(&Observed) -> bool,
) -> Vec<Request> {
    points
        .iter()
        .flat_map(|&point| {
            obs.iter().filter(|o| only(o)).map(move |o| Request {
                config: o.config,
                point,
                u_max: o.travel,
            })
        })
        .collect()
}

/// The fitted candidate: its surface, optimum and figures.
pub(super) struct Fit {
    pub(super) mu: f64,
    pub(super) p: f64,
    pub(super) scale: f64,
    pub(super) misfit: Misfit,
    pub(super) per_config: Vec<Misfit>,
    /// The prediction at the optimum.
    pub(super) prediction: Prediction,
    pub(super) at_edge: bool,
}

pub(super) fn fit_surface(obs: &[Observed], s: &Surface) -> Fit {
    let (mu, p, _) = s.minimise(|a, b| s.misfit(obs, a, b).sse);
    let pred = s.predict(mu, p);
    let per_config = misfits(obs, &pred);
    let (m0, m1) = (s.mu[0], s.mu[s.mu.len() - 1]);
    let p1 = s.p[s.p.len() - 1];
    let span = m1 - m0;
    let at_edge = mu < m0 + 0.01 * span
        || mu > m1 - 0.01 * span
        || (s.p.len() > 1 && p > p1 - 0.01 * (p1 - s.p[0]));
    Fit {
        mu,
        p,
        scale: s.scale(mu, p),
        misfit: total(&per_config),
        per_config,
        prediction: pred,
        at_edge,
    }
}

/// A reported value with its 95% interval, and the standard error the
/// interval implies when both its ends are found (half its width over
/// 1.96).
fn reported(value: f64, interval: Option<Interval>, units: &str) -> ParameterValue {
    let se = interval
        .filter(|i| !i.lower_open && !i.upper_open)
        .map_or(f64::NAN, |i| (i.upper - i.lower) / (2.0 * 1.96));
    ParameterValue::new(value, se, units).with_interval(interval)
}

/// The baseline's fitted parameters: mu and G.
pub(super) fn fit_parameters_base(j: &JointFit, g_ref: f64) -> BTreeMap<String, ParameterValue> {
    let mut m = BTreeMap::new();
    m.insert("mu".into(), reported(j.mu, Some(j.mu_interval), "1"));
    m.insert(
        "shear_modulus".into(),
        reported(j.scale * g_ref, Some(j.scale_interval.scaled(g_ref)), "MPa"),
    );
    m
}

pub(super) fn fit_parameters(
    effect: Effect,
    j: &JointFit,
    g_ref: f64,
) -> BTreeMap<String, ParameterValue> {
    let mut m = fit_parameters_base(j, g_ref);
    if let Some((name, units)) = effect.parameter() {
        // The physical value is the scale times the node value (W / G and
        // tau0 / G are what the nodes fix).
        m.insert(
            name.into(),
            reported(
                j.scale * j.p,
                j.p_interval.map(|i| i.scaled(j.scale)),
                units,
            ),
        );
    } else {
        m.insert(
            "tip_contact".into(),
            ParameterValue::new(1.0, 0.0, "switch"),
        );
    }
    m
}
