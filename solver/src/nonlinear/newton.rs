//! Newton-Raphson at a fixed load factor, with a line search on the
//! directional derivative du . r (the energy slope, for hyperelasticity).
//!
//! Converged when `||r|| <= force_tolerance * force_scale + absolute_force_tolerance`
//! and `|du . r| <= energy_tolerance * |du_0 . r_0|` (the energy test is
//! waived once ||r|| is below `energy_waiver` times the force bound: the
//! energy test is relative to the first iteration, so for small increments
//! it asks for far less than the force bound alone).
//! The force bound never falls below the system's round-off estimate, so a
//! tolerance tighter than the arithmetic allows cannot stall the solve; with
//! a residual that holds the force test but no longer falls (stagnation, or
//! a line search that finds no decrease) is converged too.

use super::{EvaluationError, IncrementalSystem, Timings};
use crate::linalg::{CscMatrix, LinearSolver};
use std::time::Instant;

/// Newton settings (plain data).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonSettings {
    pub max_iterations: usize,
    /// Relative force tolerance on the residual norm.
    pub force_tolerance: f64,
    /// Absolute floor (N) of the force tolerance.
    pub absolute_force_tolerance: f64,
    /// Relative tolerance of |du . r| against the first iteration's.
    pub energy_tolerance: f64,
    /// The energy test is waived once ||r|| <= energy_waiver * force bound.
    pub energy_waiver: f64,
    /// Backtracking steps of the line search (0 = full Newton steps).
    pub line_search_steps: usize,
    /// Give up when ||r|| grows beyond this factor of the first residual.
    pub divergence_factor: f64,
    /// Relative accuracy asked of each linear solve away from convergence
    /// (iterative solvers; direct solvers are exact).
    pub linear_tolerance: f64,
    /// From this many iterations on, give up when the residual has not
    /// halved over the last four (0: never).
    pub stagnation_iterations: usize,
}

impl Default for NewtonSettings {
    fn default() -> Self {
        NewtonSettings {
            max_iterations: 25,
            force_tolerance: 1e-8,
            absolute_force_tolerance: 1e-12,
            energy_tolerance: 1e-16,
            energy_waiver: 1e-3,
            line_search_steps: 4,
            divergence_factor: 1e8,
            linear_tolerance: 1e-6,
            stagnation_iterations: 0,
        }
    }
}

/// Result of one Newton solve.
#[derive(Clone, Debug, PartialEq)]
pub struct NewtonOutcome {
    pub converged: bool,
    pub iterations: usize,
    pub residual_history: Vec<f64>,
    pub energy_history: Vec<f64>,
    pub timings: Timings,
    /// Why it failed, when it did.
    pub failure: Option<String>,
}

impl NewtonOutcome {
    /// Continues this outcome with the solve that followed it (from its end
    /// state): the later verdict, the iterations and histories of both.
    pub fn absorb(&mut self, next: NewtonOutcome) {
        self.converged = next.converged;
        self.failure = next.failure;
        self.iterations += next.iterations;
        self.residual_history.extend(next.residual_history);
        self.energy_history.extend(next.energy_history);
        self.timings += next.timings;
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Solves r(u, lambda) = 0 for `u` (updated in place) starting from `u`.
pub fn newton_solve<S: IncrementalSystem + ?Sized>(
    system: &mut S,
    linear: &mut dyn LinearSolver,
    tangent: &mut CscMatrix,
    lambda: f64,
    u: &mut [f64],
    settings: &NewtonSettings,
) -> NewtonOutcome {
    let n = system.n_free();
    let mut out = NewtonOutcome {
        converged: false,
        iterations: 0,
        residual_history: Vec::new(),
        energy_history: Vec::new(),
        timings: Timings::default(),
        failure: None,
    };
    let mut r = vec![0.0; n];
    let mut du = vec![0.0; n];
    let mut trial = vec![0.0; n];
    let mut r_trial = vec![0.0; n];
    let t = Instant::now();
    if let Err(e) = system.evaluate(lambda, u, &mut r, Some(tangent)) {
        out.failure = Some(format!("at the predictor: {e}"));
        return out;
    }
    out.timings.assembly += t.elapsed();
    let mut r_norm = norm(&r);
    let r0 = r_norm;
    let mut energy0 = None;
    loop {
        out.residual_history.push(r_norm);
        let force_bound = (settings.force_tolerance * system.force_scale()
            + settings.absolute_force_tolerance)
            .max(system.round_off_force());
        let energy_ok = match (energy0, out.energy_history.last()) {
            (Some(e0), Some(&e)) => e <= settings.energy_tolerance * e0,
            _ => false,
        };
        if r_norm <= force_bound
            && (energy_ok || r_norm <= settings.energy_waiver * force_bound || out.iterations == 0)
        {
            out.converged = true;
            return out;
        }
        if !r_norm.is_finite() || r_norm > settings.divergence_factor * r0.max(force_bound) {
            out.failure = Some(format!("diverged: residual {r_norm:.3e} N"));
            return out;
        }
        // Stagnation: no halving over the last four iterations (a contact
        // point cycling between states, or no solution at this step).
        let h = &out.residual_history;
        if settings.stagnation_iterations > 0
            && out.iterations >= settings.stagnation_iterations
            && h.len() > 4
            && r_norm > 0.5 * h[h.len() - 5]
        {
            if r_norm <= force_bound {
                // The force test holds and round-off stops the energy test.
                out.converged = true;
                return out;
            }
            out.failure = Some(format!(
                "stagnated after {} iterations at residual {r_norm:.3e} N > {force_bound:.3e} N",
                out.iterations
            ));
            return out;
        }
        if out.iterations >= settings.max_iterations {
            out.failure = Some(format!(
                "{} iterations, residual {r_norm:.3e} N > {force_bound:.3e} N",
                out.iterations
            ));
            return out;
        }
        // Newton direction: K du = -r, solved only as accurately as the
        // iteration needs (inexact Newton): a relative error eta leaves eta
        // ||r|| in the next residual, so eta = `linear_tolerance` does not
        // hold up the quadratic decrease, and near convergence eta may grow
        // until that part is a tenth of the force bound.
        linear.set_relative_tolerance(
            (0.1 * force_bound / r_norm).clamp(settings.linear_tolerance, 0.1),
        );
        let t = Instant::now();
        if let Err(e) = linear.factorize(tangent) {
            out.failure = Some(e.to_string());
            return out;
        }
        out.timings.factorization += t.elapsed();
        let t = Instant::now();
        du.iter_mut().zip(&r).for_each(|(d, r)| *d = -r);
        if let Err(e) = linear.solve_in_place(&mut du) {
            out.failure = Some(e.to_string());
            return out;
        }
        out.timings.solve += t.elapsed();
        let energy = du.iter().zip(&r).map(|(a, b)| a * b).sum::<f64>().abs();
        out.energy_history.push(energy);
        energy0.get_or_insert(energy);
        out.iterations += 1;

        // Line search on the directional derivative s(alpha) = du . r(u +
        // alpha du) (for a potential, the slope of the energy along du): the
        // full step unless the element map fails or |s(1)| > 0.9 |s(0)|; then
        // the secant root of s, at least a tenth and at most half the step.
        let s0 = -energy;
        let mut alpha = 1.0;
        let mut accepted = None;
        for attempt in 0..=settings.line_search_steps {
            for i in 0..n {
                trial[i] = u[i] + alpha * du[i];
            }
            let t = Instant::now();
            let eval = system.evaluate(lambda, &trial, &mut r_trial, Some(tangent));
            out.timings.assembly += t.elapsed();
            let s_alpha = match eval {
                Ok(()) => du.iter().zip(&r_trial).map(|(a, b)| a * b).sum::<f64>(),
                Err(EvaluationError::InvertedElement { .. }) => f64::NAN,
                Err(e) => {
                    out.failure = Some(e.to_string());
                    return out;
                }
            };
            let phi = norm(&r_trial);
            let ok = s_alpha.is_finite() && phi.is_finite();
            if ok
                && (s_alpha.abs() <= 0.9 * s0.abs()
                    || phi < r_norm
                    || settings.line_search_steps == 0)
            {
                accepted = Some(phi);
                break;
            }
            if attempt == settings.line_search_steps {
                break;
            }
            // s is linear in alpha near the root: s(a) ~ s0 + (s(alpha) - s0) a / alpha.
            alpha = if ok && s_alpha != s0 {
                (alpha * s0 / (s0 - s_alpha)).clamp(0.1 * alpha, 0.5 * alpha)
            } else {
                0.5 * alpha
            };
        }
        let Some(phi) = accepted else {
            if r_norm <= force_bound {
                // No decrease below a residual that holds the force test:
                // round-off, not a failure (the energy test cannot be met).
                out.converged = true;
                return out;
            }
            out.failure = Some(format!("line search found no decrease from {r_norm:.3e} N"));
            return out;
        };
        u.copy_from_slice(&trial);
        std::mem::swap(&mut r, &mut r_trial);
        r_norm = phi;
    }
}
