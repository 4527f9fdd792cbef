//! The increment driver on a one-unknown system with a discrete "active
//! set": a stiffening spring u + u^3 = lambda F that meets a penalty wall at
//! u = GAP. Which side of the wall counts is fixed during Newton and decided
//! after it converged, as the contact facets of the SPP runs are.

use super::driver::{solve_incrementally, IncrementSettings};
use super::{
    newton_solve, Control, ConvergenceFailure, EvaluationError, IncrementReport, IncrementalSystem,
    NewtonSettings, SolveError, StaticSolution,
};
use crate::linalg::{CscMatrix, CscPattern, LinearSolver, LinearSolverError};
use std::sync::Arc;

const F: f64 = 3.0;
const GAP: f64 = 0.6;
const WALL: f64 = 50.0;

/// How the toy's active set misbehaves inside the load window `window`.
#[derive(Clone, Copy, PartialEq)]
enum Trouble {
    None,
    /// Every check there reports one change (a point cycling between facets).
    Cycling,
    /// A re-solve there has no solution (the residual stays positive).
    FailingPass,
    /// Newton's tangent there is ten times too stiff: the residual falls
    /// by a tenth per iteration, so every solve stagnates.
    Stagnating,
}

struct Toy {
    wall: bool,
    before: Option<bool>,
    trouble: Trouble,
    window: (f64, f64),
    /// Set by a change inside the window, cleared by a revert.
    poisoned: bool,
    scale: f64,
    /// The tangent handed to Newton is this multiple of the true one (> 1:
    /// linear convergence, so where a solve stops shows).
    tangent_factor: f64,
}

impl Toy {
    fn new(trouble: Trouble) -> Self {
        Toy {
            wall: false,
            before: None,
            trouble,
            window: (0.3, 0.7),
            poisoned: false,
            scale: 1.0,
            tangent_factor: 1.0,
        }
    }
}

impl IncrementalSystem for Toy {
    fn n_free(&self) -> usize {
        1
    }

    fn evaluate(
        &mut self,
        lambda: f64,
        u: &[f64],
        residual: &mut [f64],
        tangent: Option<&mut CscMatrix>,
    ) -> Result<(), EvaluationError> {
        let x = u[0];
        let (mut r, mut k) = (x + x * x * x - lambda * F, 1.0 + 3.0 * x * x);
        if self.wall {
            r += WALL * (x - GAP);
            k += WALL;
        }
        if self.poisoned {
            // No root: Newton creeps towards the minimum and stagnates.
            r = 1e-3 + (x - 0.5).powi(2);
            k = 2.0 * (x - 0.5);
        }
        residual[0] = r;
        let stiff =
            self.trouble == Trouble::Stagnating && (self.window.0..self.window.1).contains(&lambda);
        if let Some(t) = tangent {
            t.values[0] = k * self.tangent_factor * if stiff { 10.0 } else { 1.0 };
        }
        self.scale = (lambda * F).max(1.0);
        Ok(())
    }

    fn new_tangent(&self) -> CscMatrix {
        CscMatrix::zeros(Arc::new(CscPattern::from_columns(vec![vec![0]])))
    }

    fn force_scale(&self) -> f64 {
        self.scale
    }

    fn update_active_set(&mut self, lambda: f64, u: &[f64]) -> usize {
        self.before = Some(self.wall);
        let inside = (self.window.0..self.window.1).contains(&lambda);
        match self.trouble {
            Trouble::Cycling if inside => return 1,
            Trouble::FailingPass if inside && !self.poisoned => {
                self.poisoned = true;
                return 1;
            }
            _ => {}
        }
        let wall = u[0] > GAP;
        let changed = usize::from(wall != self.wall);
        self.wall = wall;
        changed
    }

    fn revert_active_set(&mut self) {
        if let Some(w) = self.before.take() {
            self.wall = w;
        }
        self.poisoned = false;
    }

    fn rollback(&mut self) {
        self.poisoned = false;
    }
}

/// Direct solve of the 1 x 1 system.
struct Scalar(f64);

impl LinearSolver for Scalar {
    fn name(&self) -> &'static str {
        "scalar"
    }
    fn analyze(&mut self, _: &Arc<CscPattern>) -> Result<(), LinearSolverError> {
        Ok(())
    }
    fn factorize(&mut self, m: &CscMatrix) -> Result<(), LinearSolverError> {
        self.0 = m.values[0];
        Ok(())
    }
    fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolverError> {
        rhs[0] /= self.0;
        Ok(())
    }
}

fn run(toy: &mut Toy, settings: &IncrementSettings, newton: &NewtonSettings) -> StaticSolution {
    let mut all = |_: &Toy, _: &[f64], _: &IncrementReport| Control::Continue;
    solve_incrementally(toy, &mut Scalar(1.0), vec![0.0], newton, settings, &mut all)
        .expect("the toy solves")
}

fn settings() -> IncrementSettings {
    IncrementSettings {
        initial_step: 0.05,
        max_step: 0.2,
        ..IncrementSettings::default()
    }
}

/// The root of u + u^3 + WALL (u - GAP) = F (the wall is on at lambda = 1).
fn exact_end() -> f64 {
    let mut u = GAP;
    for _ in 0..50 {
        let r = u + u.powi(3) + WALL * (u - GAP) - F;
        u -= r / (1.0 + 3.0 * u * u + WALL);
    }
    u
}

// The re-solve after an active-set change is held to the caller's settings
// as the first solve is: with the energy test never met, every increment
// must end below energy_waiver x the force bound (a re-solve with looser
// settings would stop at the bound itself), and at the exact root. The
// tangent is 25% stiff, so Newton converges linearly (rate 0.2) and stops
// where its test says.
#[test]
fn active_set_passes_re_solve_with_the_callers_settings() {
    let newton = NewtonSettings {
        energy_tolerance: 0.0,
        energy_waiver: 1e-4,
        max_iterations: 60,
        ..NewtonSettings::default()
    };
    let mut toy = Toy::new(Trouble::None);
    toy.tangent_factor = 1.25;
    let sol = run(&mut toy, &settings(), &newton);
    assert!((sol.u[0] - exact_end()).abs() < 1e-12, "{}", sol.u[0]);
    assert!(sol.increments.iter().any(|r| r.active_set_passes > 0));
    for r in &sol.increments {
        let last = *r.residual_history.last().unwrap();
        assert!(last <= 1e-4 * 1e-8 * (r.load_factor * F).max(1.0), "{r:?}");
    }
}

// An increment accepted with changes still pending (the cycling point) is
// at most `pending_step_limit` long, and so is the increment after it: the
// step does not grow past the limit only to be cut back.
#[test]
fn steps_after_pending_changes_stay_within_the_limit() {
    let limit = 0.02;
    let s = IncrementSettings {
        pending_step_limit: limit,
        ..settings()
    };
    let sol = run(
        &mut Toy::new(Trouble::Cycling),
        &s,
        &NewtonSettings::default(),
    );
    let reports = &sol.increments;
    assert!(reports.iter().filter(|r| r.active_set_pending > 0).count() > 3);
    for w in reports.windows(2) {
        if w[0].active_set_pending > 0 {
            assert!(w[0].step <= limit + 1e-15 && w[1].step <= limit + 1e-15);
        }
    }
    // Once an increment was accepted with a change pending, none is cut back.
    let first = reports
        .iter()
        .position(|r| r.active_set_pending > 0)
        .unwrap();
    assert!(reports[first + 1..].iter().all(|r| r.cutbacks == 0));
    // The attempts cut back for their pending changes had converged solves:
    // their iterations are reported as failed ones, and only there.
    assert!(reports[..=first].iter().any(|r| r.cutbacks > 0));
    for r in reports {
        assert_eq!(r.cutbacks > 0, r.failed_iterations > 0, "{r:?}");
    }
    // Out of the window the step grows again to its largest.
    assert!(reports.iter().any(|r| r.load_factor > 0.7 && r.step > 0.1));
}

// A failed re-solve whose state before it is kept (`keep_state_on_failed_pass`)
// costs its stagnating iterations, but they do not count against the step:
// the increments with a kept state still grow the step (1.5x) while their
// own first solve was easy.
#[test]
fn failed_passes_do_not_hold_back_the_step() {
    let s = IncrementSettings {
        keep_state_on_failed_pass: true,
        easy_iterations: 4,
        initial_step: 0.01,
        ..settings()
    };
    let newton = NewtonSettings {
        stagnation_iterations: 5,
        ..NewtonSettings::default()
    };
    let sol = run(&mut Toy::new(Trouble::FailingPass), &s, &newton);
    let kept: Vec<&IncrementReport> = sol
        .increments
        .iter()
        .filter(|r| !r.kept_states.is_empty())
        .collect();
    assert!(kept.len() >= 2);
    assert!(kept.iter().all(|r| r.iterations > s.easy_iterations));
    let mut grown = 0;
    for w in sol.increments.windows(2) {
        if !w[0].kept_states.is_empty() && w[0].step * 1.5 < s.max_step && w[1].load_factor < 1.0 {
            assert!(
                w[1].step > w[0].step * 1.49,
                "{} -> {}",
                w[0].step,
                w[1].step
            );
            grown += 1;
        }
    }
    assert!(grown >= 1);
}

// A run that cannot pass an increment returns, with its error, why each
// attempt at that increment failed (the reports of accepted increments
// never see those): one per predictor and step, the last one the reason.
#[test]
fn a_failed_run_returns_the_attempts_of_its_last_increment() {
    let s = IncrementSettings {
        min_step: 1e-3,
        ..settings()
    };
    let newton = NewtonSettings {
        stagnation_iterations: 5,
        ..NewtonSettings::default()
    };
    let mut toy = Toy::new(Trouble::FailingPass);
    let mut all = |_: &Toy, _: &[f64], _: &IncrementReport| Control::Continue;
    let err = solve_incrementally(&mut toy, &mut Scalar(1.0), vec![0.0], &newton, &s, &mut all)
        .expect_err("no increment passes the window");
    let SolveError::NoConvergence {
        load_factor,
        step,
        failure,
        attempts,
    } = err
    else {
        panic!("{err:?}");
    };
    assert!(
        load_factor < toy.window.0 && step < s.min_step,
        "{load_factor} {step}"
    );
    // Steps from at most max_step down to below min_step, cut by 4 each time.
    let levels = (s.max_step / s.min_step).log(4.0).ceil() as usize;
    assert!(
        attempts.len() >= 2 && attempts.len() <= 2 * levels,
        "{attempts:?}"
    );
    assert!(
        attempts.iter().all(|a| a.starts_with("lambda 0.")),
        "{attempts:?}"
    );
    assert!(attempts.last().unwrap().contains(&failure.to_string()));
}

/// The scalar solve, failing with `error` from factorization `from` on
/// (`once`: at that one only).
struct Failing {
    inner: Scalar,
    calls: usize,
    from: usize,
    once: bool,
    error: LinearSolverError,
}

impl LinearSolver for Failing {
    fn name(&self) -> &'static str {
        "failing"
    }
    fn analyze(&mut self, p: &Arc<CscPattern>) -> Result<(), LinearSolverError> {
        self.inner.analyze(p)
    }
    fn factorize(&mut self, m: &CscMatrix) -> Result<(), LinearSolverError> {
        self.calls += 1;
        if self.calls == self.from || (!self.once && self.calls > self.from) {
            return Err(self.error);
        }
        self.inner.factorize(m)
    }
    fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolverError> {
        self.inner.solve_in_place(rhs)
    }
}

fn failing(from: usize, once: bool, error: LinearSolverError) -> Failing {
    Failing {
        inner: Scalar(1.0),
        calls: 0,
        from,
        once,
        error,
    }
}

// A linear solver out of memory (or of METIS's index range) fails the same
// way at any step: the run stops at that factorization with the typed
// error, instead of cutting the step back to `min_step`.
#[test]
fn a_failure_of_the_linear_solver_s_resources_stops_the_run() {
    let mut linear = failing(10, false, LinearSolverError::OutOfMemory { n: 1 });
    let mut all = |_: &Toy, _: &[f64], _: &IncrementReport| Control::Continue;
    let err = solve_incrementally(
        &mut Toy::new(Trouble::None),
        &mut linear,
        vec![0.0],
        &NewtonSettings::default(),
        &settings(),
        &mut all,
    )
    .expect_err("factorization 10 fails");
    assert!(
        matches!(
            err,
            SolveError::Linear {
                error: LinearSolverError::OutOfMemory { n: 1 },
                ..
            }
        ),
        "{err:?}"
    );
    assert_eq!(err.code(), "linear_solver");
    assert_eq!(linear.calls, 10, "no factorization after the fatal one");
}

// A singular matrix is the matrix's, not the solver's: the increment is
// tried again (from the last state, then shorter) and the run goes on.
#[test]
fn a_singular_matrix_is_tried_again() {
    let error = LinearSolverError::Singular {
        n: 1,
        solver: "failing",
    };
    let mut linear = failing(10, true, error);
    let mut all = |_: &Toy, _: &[f64], _: &IncrementReport| Control::Continue;
    let sol = solve_incrementally(
        &mut Toy::new(Trouble::None),
        &mut linear,
        vec![0.0],
        &NewtonSettings::default(),
        &settings(),
        &mut all,
    )
    .expect("one singular factorization is passed");
    assert!((sol.u[0] - exact_end()).abs() < 1e-10, "{}", sol.u[0]);
    let failed: Vec<&String> = sol.increments.iter().flat_map(|r| &r.failures).collect();
    assert_eq!(failed.len(), 1, "{failed:?}");
    assert!(failed[0].contains("singular"), "{failed:?}");
}

// The retry rule by kind: a stagnated attempt went far from its predictor,
// so the increment is cut back without a second attempt from the last
// state (even with `retry_below_iterations` unlimited): every failed
// attempt of the run has a target of its own. The error carries the
// stagnation's numbers.
#[test]
fn a_stagnated_attempt_is_cut_back_without_a_retry_from_the_last_state() {
    let s = IncrementSettings {
        min_step: 1e-3,
        retry_below_iterations: usize::MAX,
        ..settings()
    };
    let newton = NewtonSettings {
        stagnation_iterations: 5,
        ..NewtonSettings::default()
    };
    let mut toy = Toy::new(Trouble::Stagnating);
    let mut failed: Vec<String> = Vec::new();
    let mut collect = |_: &Toy, _: &[f64], r: &IncrementReport| {
        failed.extend(r.failures.iter().cloned());
        Control::Continue
    };
    let err = solve_incrementally(
        &mut toy,
        &mut Scalar(1.0),
        vec![0.0],
        &newton,
        &s,
        &mut collect,
    )
    .expect_err("no increment passes the window");
    let SolveError::NoConvergence {
        load_factor,
        failure:
            ConvergenceFailure::Stagnated {
                iterations,
                residual,
                bound,
            },
        attempts,
        ..
    } = &err
    else {
        panic!("{err:?}");
    };
    assert!(*iterations >= 5 && residual > bound, "{err}");
    assert!(*load_factor > 0.0, "the secant predictor was there: {err}");
    assert_eq!(err.code(), "stagnated");
    failed.extend(attempts.iter().cloned());
    let targets: Vec<&str> = failed
        .iter()
        .map(|a| a.split(':').next().unwrap())
        .collect();
    let mut distinct = targets.clone();
    distinct.dedup();
    assert!(targets.len() >= 3, "{failed:?}");
    assert!(failed.iter().all(|a| a.contains("stagnated")), "{failed:?}");
    assert_eq!(distinct, targets, "one attempt per target: {failed:?}");
}

// Newton's failures carry their numbers: out of iterations at a residual
// above the bound.
#[test]
fn newton_failures_carry_their_numbers() {
    let mut toy = Toy::new(Trouble::None);
    toy.tangent_factor = 1.25;
    let mut tangent = toy.new_tangent();
    let mut u = vec![0.0];
    let settings = NewtonSettings {
        max_iterations: 3,
        ..NewtonSettings::default()
    };
    let o = newton_solve(
        &mut toy,
        &mut Scalar(1.0),
        &mut tangent,
        1.0,
        &mut u,
        &settings,
    );
    let Some(ConvergenceFailure::IterationLimit {
        iterations,
        residual,
        bound,
    }) = o.failure
    else {
        panic!("{:?}", o.failure);
    };
    assert_eq!((iterations, o.iterations), (3, 3));
    assert!(residual > bound && bound > 0.0, "{residual} {bound}");
    assert_eq!(residual, *o.residual_history.last().unwrap());
    assert_eq!(o.failure.unwrap().code(), "iteration_limit");
}
