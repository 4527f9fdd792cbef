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

use super::{ConvergenceFailure, EvaluationError, IncrementalSystem, Timings};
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
    pub iterations: usize,
    pub residual_history: Vec<f64>,
    pub energy_history: Vec<f64>,
    pub timings: Timings,
    /// Why it failed; None: converged.
    pub failure: Option<ConvergenceFailure>,
}

impl NewtonOutcome {
    pub fn converged(&self) -> bool {
        self.failure.is_none()
    }

    /// Continues this outcome with the solve that followed it (from its end
    /// state): the later verdict, the iterations and histories of both.
    pub fn absorb(&mut self, next: NewtonOutcome) {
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
    let mut newton = Newton {
        system,
        linear,
        tangent,
        lambda,
        settings,
        out: NewtonOutcome {
            iterations: 0,
            residual_history: Vec::new(),
            energy_history: Vec::new(),
            timings: Timings::default(),
            failure: None,
        },
        r: vec![0.0; n],
        du: vec![0.0; n],
        trial: vec![0.0; n],
        r_trial: vec![0.0; n],
    };
    let verdict = newton.iterate(u);
    let mut out = newton.out;
    out.failure = verdict.err();
    out
}

/// A convergence test's verdict when it does not fail the solve.
enum Test {
    Converged,
    Iterate,
}

/// One Newton solve in progress: the system at a fixed load factor, the
/// work vectors (residual, direction, line-search trial and its residual)
/// and the outcome so far.
struct Newton<'a, S: ?Sized> {
    system: &'a mut S,
    linear: &'a mut dyn LinearSolver,
    tangent: &'a mut CscMatrix,
    lambda: f64,
    settings: &'a NewtonSettings,
    out: NewtonOutcome,
    r: Vec<f64>,
    du: Vec<f64>,
    trial: Vec<f64>,
    r_trial: Vec<f64>,
}

impl<S: IncrementalSystem + ?Sized> Newton<'_, S> {
    /// Iterates from `u` (updated in place) until a test converges or fails.
    fn iterate(&mut self, u: &mut [f64]) -> Result<(), ConvergenceFailure> {
        let t = Instant::now();
        self.system
            .evaluate(self.lambda, u, &mut self.r, Some(&mut *self.tangent))
            .map_err(ConvergenceFailure::Predictor)?;
        self.out.timings.assembly += t.elapsed();
        let mut r_norm = norm(&self.r);
        let r0 = r_norm;
        let mut energy0 = None;
        loop {
            self.out.residual_history.push(r_norm);
            let force_bound = (self.settings.force_tolerance * self.system.force_scale()
                + self.settings.absolute_force_tolerance)
                .max(self.system.round_off_force());
            if let Test::Converged = self.test(r_norm, r0, force_bound, energy0)? {
                return Ok(());
            }
            let energy = self.direction(r_norm, force_bound)?;
            energy0.get_or_insert(energy);
            let Some(phi) = self.line_search(u, r_norm, energy)? else {
                if r_norm <= force_bound {
                    // No decrease below a residual that holds the force test:
                    // round-off, not a failure (the energy test cannot be met).
                    return Ok(());
                }
                return Err(ConvergenceFailure::LineSearch { residual: r_norm });
            };
            u.copy_from_slice(&self.trial);
            std::mem::swap(&mut self.r, &mut self.r_trial);
            r_norm = phi;
        }
    }

    /// The tests before an iteration: converged (force, and energy unless
    /// waived), diverged, stagnated, out of iterations.
    fn test(
        &self,
        r_norm: f64,
        r0: f64,
        force_bound: f64,
        energy0: Option<f64>,
    ) -> Result<Test, ConvergenceFailure> {
        let (settings, out) = (self.settings, &self.out);
        let energy_ok = match (energy0, out.energy_history.last()) {
            (Some(e0), Some(&e)) => e <= settings.energy_tolerance * e0,
            _ => false,
        };
        if r_norm <= force_bound
            && (energy_ok || r_norm <= settings.energy_waiver * force_bound || out.iterations == 0)
        {
            return Ok(Test::Converged);
        }
        if !r_norm.is_finite() || r_norm > settings.divergence_factor * r0.max(force_bound) {
            return Err(ConvergenceFailure::Diverged { residual: r_norm });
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
                return Ok(Test::Converged);
            }
            return Err(ConvergenceFailure::Stagnated {
                iterations: out.iterations,
                residual: r_norm,
                bound: force_bound,
            });
        }
        if out.iterations >= settings.max_iterations {
            return Err(ConvergenceFailure::IterationLimit {
                iterations: out.iterations,
                residual: r_norm,
                bound: force_bound,
            });
        }
        Ok(Test::Iterate)
    }

    /// The Newton direction, K du = -r, solved only as accurately as the
    /// iteration needs (inexact Newton): a relative error eta leaves eta
    /// ||r|| in the next residual, so eta = `linear_tolerance` does not
    /// hold up the quadratic decrease, and near convergence eta may grow
    /// until that part is a tenth of the force bound. Returns |du . r|.
    fn direction(&mut self, r_norm: f64, force_bound: f64) -> Result<f64, ConvergenceFailure> {
        self.linear.set_relative_tolerance(
            (0.1 * force_bound / r_norm).clamp(self.settings.linear_tolerance, 0.1),
        );
        let t = Instant::now();
        self.linear
            .factorize(self.tangent)
            .map_err(ConvergenceFailure::LinearSolver)?;
        self.out.timings.factorization += t.elapsed();
        let t = Instant::now();
        self.du.iter_mut().zip(&self.r).for_each(|(d, r)| *d = -r);
        self.linear
            .solve_in_place(&mut self.du)
            .map_err(ConvergenceFailure::LinearSolver)?;
        self.out.timings.solve += t.elapsed();
        let energy = self
            .du
            .iter()
            .zip(&self.r)
            .map(|(a, b)| a * b)
            .sum::<f64>()
            .abs();
        self.out.energy_history.push(energy);
        self.out.iterations += 1;
        Ok(energy)
    }

    /// Line search on the directional derivative s(alpha) = du . r(u +
    /// alpha du) (for a potential, the slope of the energy along du): the
    /// full step unless the element map fails or |s(1)| > 0.9 |s(0)|; then
    /// the secant root of s, at least a tenth and at most half the step.
    /// Leaves the accepted state in `trial` and returns its residual norm;
    /// None: no step was accepted.
    fn line_search(
        &mut self,
        u: &[f64],
        r_norm: f64,
        energy: f64,
    ) -> Result<Option<f64>, ConvergenceFailure> {
        let steps = self.settings.line_search_steps;
        let s0 = -energy;
        let mut alpha = 1.0;
        for attempt in 0..=steps {
            for i in 0..u.len() {
                self.trial[i] = u[i] + alpha * self.du[i];
            }
            let t = Instant::now();
            let eval = self.system.evaluate(
                self.lambda,
                &self.trial,
                &mut self.r_trial,
                Some(&mut *self.tangent),
            );
            self.out.timings.assembly += t.elapsed();
            let s_alpha = match eval {
                Ok(()) => self
                    .du
                    .iter()
                    .zip(&self.r_trial)
                    .map(|(a, b)| a * b)
                    .sum::<f64>(),
                Err(EvaluationError::InvertedElement { .. }) => f64::NAN,
                Err(e) => return Err(ConvergenceFailure::Evaluation(e)),
            };
            let phi = norm(&self.r_trial);
            let ok = s_alpha.is_finite() && phi.is_finite();
            if ok && (s_alpha.abs() <= 0.9 * s0.abs() || phi < r_norm || steps == 0) {
                return Ok(Some(phi));
            }
            if attempt == steps {
                break;
            }
            // s is linear in alpha near the root: s(a) ~ s0 + (s(alpha) - s0) a / alpha.
            alpha = if ok && s_alpha != s0 {
                (alpha * s0 / (s0 - s_alpha)).clamp(0.1 * alpha, 0.5 * alpha)
            } else {
                0.5 * alpha
            };
        }
        Ok(None)
    }
}
