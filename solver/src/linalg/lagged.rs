//! A linear solver that reuses one factorization over many Newton
//! iterations: the systems K du = -r of later iterations (and increments)
//! are solved by GMRES on the CURRENT tangent, preconditioned by the stored
//! factorization, so Newton keeps its quadratic convergence while the
//! expensive numeric factorization runs only when GMRES starts to struggle.
//!
//! The factorization can be of K itself (LU) or of its symmetric part
//! (K + K^T)/2 (Cholesky / LDL^T): faster to factor, and friction makes only
//! a small unsymmetric part.
//!
//! Policy: `factorize` records the matrix; it refactors when there is no
//! factorization yet or the previous solve needed more than `refactor_above`
//! GMRES iterations. `solve_in_place` runs GMRES to `tolerance`; if it fails
//! within `lagged_iterations` (factors of an earlier matrix) or
//! `max_iterations` (factors of this one) it refactors with the current
//! matrix and solves again.
//!
//! A new sparsity pattern (contact coupling new nodes) does not by itself
//! force a factorization: the stored factors act on vectors of the same
//! dofs and stay a preconditioner of the new matrix, which differs from the
//! factored one only by the couplings that came or went. Such a stale
//! preconditioner gets `2 refactor_above` GMRES iterations before the solver
//! gives up on it and factors the current matrix.

use super::gmres::gmres;
use super::{CscMatrix, CscPattern, LinearSolver, LinearSolverError};
use std::sync::Arc;

/// Settings of the lagged solver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaggedSettings {
    /// Relative GMRES residual of a solve: the tightest allowed (the caller
    /// may ask for less with `set_relative_tolerance`).
    pub tolerance: f64,
    pub restart: usize,
    pub max_iterations: usize,
    pub refactor_above: usize,
    /// Factor (K + K^T)/2 instead of K.
    pub symmetric_part: bool,
    /// GMRES iterations a solve gets on factors of an earlier matrix before
    /// the current one is factored and the solve starts again (a fresh
    /// factorization gets `max_iterations`; factors of another pattern at
    /// most `2 refactor_above`).
    pub lagged_iterations: usize,
}

impl Default for LaggedSettings {
    fn default() -> Self {
        LaggedSettings {
            tolerance: 1e-10,
            restart: 60,
            max_iterations: 120,
            refactor_above: 30,
            symmetric_part: true,
            lagged_iterations: 120,
        }
    }
}

/// Counters for reports and benchmarks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LaggedStats {
    pub factorizations: usize,
    pub solves: usize,
    pub gmres_iterations: usize,
}

/// GMRES preconditioned by a lagged factorization from `inner`.
pub struct LaggedKrylov<F> {
    inner: F,
    pub settings: LaggedSettings,
    pub stats: LaggedStats,
    matrix: Option<CscMatrix>,
    /// For each entry, the index of its transpose (structurally symmetric
    /// patterns), to form (K + K^T)/2.
    transpose: Option<(Arc<CscPattern>, Vec<usize>)>,
    factored_pattern: Option<Arc<CscPattern>>,
    /// The stored factors are of a matrix with another pattern.
    stale_pattern: bool,
    /// The stored factors are of the current matrix.
    fresh: bool,
    refactor: bool,
    /// Tolerance asked for by the caller (None: `settings.tolerance`).
    requested: Option<f64>,
}

impl<F: LinearSolver> LaggedKrylov<F> {
    pub fn new(inner: F, settings: LaggedSettings) -> Self {
        LaggedKrylov {
            inner,
            settings,
            stats: LaggedStats::default(),
            matrix: None,
            transpose: None,
            factored_pattern: None,
            stale_pattern: false,
            fresh: false,
            refactor: true,
            requested: None,
        }
    }

    /// The solver whose factorizations precondition GMRES.
    pub fn inner(&self) -> &F {
        &self.inner
    }

    fn factor_now(&mut self) -> Result<(), LinearSolverError> {
        let m = self.matrix.as_ref().ok_or(LinearSolverError::NotAnalyzed)?;
        if self.settings.symmetric_part {
            let p = &m.pattern;
            if !self
                .transpose
                .as_ref()
                .is_some_and(|(tp, _)| Arc::ptr_eq(tp, p))
            {
                let mut t = vec![usize::MAX; p.nnz()];
                for c in 0..p.n {
                    for k in p.col_ptr[c]..p.col_ptr[c + 1] {
                        t[k] = p
                            .position(c, p.row_idx[k])
                            .expect("structurally symmetric pattern");
                    }
                }
                self.transpose = Some((p.clone(), t));
            }
            let t = &self.transpose.as_ref().unwrap().1;
            let sym = CscMatrix {
                pattern: p.clone(),
                values: m
                    .values
                    .iter()
                    .enumerate()
                    .map(|(k, v)| 0.5 * (v + m.values[t[k]]))
                    .collect(),
            };
            self.inner.factorize(&sym)?;
        } else {
            self.inner.factorize(m)?;
        }
        self.stats.factorizations += 1;
        self.factored_pattern = Some(m.pattern.clone());
        self.stale_pattern = false;
        self.fresh = true;
        self.refactor = false;
        Ok(())
    }
}

impl<F: LinearSolver> LinearSolver for LaggedKrylov<F> {
    fn name(&self) -> &'static str {
        "lagged-gmres"
    }

    fn analyze(&mut self, pattern: &Arc<CscPattern>) -> Result<(), LinearSolverError> {
        self.inner.analyze(pattern)
    }

    fn factorize(&mut self, matrix: &CscMatrix) -> Result<(), LinearSolverError> {
        match &mut self.matrix {
            Some(m) if Arc::ptr_eq(&m.pattern, &matrix.pattern) => {
                m.values.copy_from_slice(&matrix.values)
            }
            _ => self.matrix = Some(matrix.clone()),
        }
        let same_dofs = self
            .factored_pattern
            .as_ref()
            .is_some_and(|p| p.n == matrix.pattern.n);
        if self.refactor || !same_dofs {
            self.factor_now()?;
        } else {
            self.fresh = false;
            self.stale_pattern = !self
                .factored_pattern
                .as_ref()
                .is_some_and(|p| Arc::ptr_eq(p, &matrix.pattern));
        }
        Ok(())
    }

    fn set_relative_tolerance(&mut self, tolerance: f64) {
        self.requested = Some(tolerance.max(self.settings.tolerance));
    }

    fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolverError> {
        self.stats.solves += 1;
        let tolerance = self.requested.unwrap_or(self.settings.tolerance);
        let b = rhs.to_vec();
        for attempt in 0..2 {
            let m = self.matrix.as_ref().ok_or(LinearSolverError::NotAnalyzed)?;
            let inner = &mut self.inner;
            let mut failed = None;
            let s = self.settings;
            let max_iterations = if self.fresh {
                s.max_iterations
            } else if self.stale_pattern {
                s.max_iterations.min(2 * s.refactor_above)
            } else {
                s.max_iterations.min(s.lagged_iterations)
            };
            let outcome = gmres(
                &b,
                rhs,
                s.restart,
                max_iterations,
                tolerance,
                |x, y| m.mul_vec(x, y),
                |z| {
                    if let Err(e) = inner.solve_in_place(z) {
                        failed = Some(e);
                    }
                },
            );
            if let Some(e) = failed {
                return Err(e);
            }
            self.stats.gmres_iterations += outcome.iterations;
            if outcome.converged {
                if outcome.iterations > s.refactor_above {
                    self.refactor = true;
                }
                return Ok(());
            }
            if attempt == 0 {
                self.factor_now()?;
            }
        }
        Err(LinearSolverError::Singular {
            n: b.len(),
            solver: "lagged-gmres",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::{max_abs_diff, test_tridiagonal, Precision, SparseCholesky, SparseLu};
    use super::*;

    /// GMRES preconditioned by `inner`, factoring K itself (not its
    /// symmetric part).
    fn lagged_lu<T: Precision>(inner: SparseLu<T>) -> LaggedKrylov<SparseLu<T>> {
        LaggedKrylov::new(
            inner,
            LaggedSettings {
                symmetric_part: false,
                ..Default::default()
            },
        )
    }

    #[test]
    fn reuses_one_factorization_over_changing_unsymmetric_matrices() {
        let n = 300;
        let mut s = LaggedKrylov::new(SparseCholesky::new(1), LaggedSettings::default());
        let base = test_tridiagonal(n, 0.0, 2.5);
        for (i, skew) in [0.0, 0.1, 0.2, 0.25].iter().enumerate() {
            // Same pattern (same Arc), new values, as in Newton iterations.
            let mut m = base.clone();
            m.values
                .copy_from_slice(&test_tridiagonal(n, *skew, 2.5 + 0.05 * i as f64).values);
            let x: Vec<f64> = (0..n).map(|i| (0.1 * i as f64).sin()).collect();
            let mut b = vec![0.0; n];
            m.mul_vec(&x, &mut b);
            s.factorize(&m).unwrap();
            s.solve_in_place(&mut b).unwrap();
            let err = max_abs_diff(&x, &b);
            // GMRES to 1e-10 relative on a well-conditioned matrix.
            assert!(err < 1e-8, "skew {skew}: {err:e}");
        }
        assert_eq!(s.stats.factorizations, 1, "{:?}", s.stats);
        let mut lu = lagged_lu(SparseLu::new(1));
        let m = test_tridiagonal(n, 0.3, 2.5);
        let mut b = vec![1.0; n];
        lu.factorize(&m).unwrap();
        lu.solve_in_place(&mut b).unwrap();
        assert!(
            lu.stats.gmres_iterations <= 2,
            "a fresh LU solves in one step: {:?}",
            lu.stats
        );
    }

    #[test]
    fn a_new_pattern_reuses_the_factors_while_gmres_copes() {
        // Tridiagonal factors, then a matrix with two more diagonals (as
        // when contact couples new nodes): no refactorization, exact solve.
        let n = 300;
        let base = test_tridiagonal(n, 0.2, 2.5);
        let mut s = lagged_lu(SparseLu::new(1));
        s.factorize(&base).unwrap();
        let cols = (0..n)
            .map(|c| (c.saturating_sub(2)..(c + 3).min(n)).collect())
            .collect();
        let wider = Arc::new(CscPattern::from_columns(cols));
        let mut m = CscMatrix::zeros(wider.clone());
        for c in 0..n {
            for k in wider.col_ptr[c]..wider.col_ptr[c + 1] {
                let r = wider.row_idx[k];
                m.values[k] = match base.pattern.position(r, c) {
                    Some(kb) => base.values[kb],
                    None => 0.05,
                };
            }
        }
        let x: Vec<f64> = (0..n).map(|i| (0.2 * i as f64).sin()).collect();
        let mut b = vec![0.0; n];
        m.mul_vec(&x, &mut b);
        s.factorize(&m).unwrap();
        s.solve_in_place(&mut b).unwrap();
        assert_eq!(s.stats.factorizations, 1, "{:?}", s.stats);
        assert!(max_abs_diff(&x, &b) < 1e-8);
    }

    // Factors of a matrix far from the current one (diagonal 2.05 against
    // 4, skewed): with `lagged_iterations` = 5 the solve gives up on them
    // after 5 GMRES iterations, factors the current matrix and solves in a
    // step or two; with the default 120 it grinds on the old factors.
    #[test]
    fn a_poor_lagged_preconditioner_is_given_up_after_lagged_iterations() {
        let n = 300;
        let old = test_tridiagonal(n, 0.0, 2.05);
        let mut now = old.clone();
        now.values
            .copy_from_slice(&test_tridiagonal(n, 0.6, 4.0).values);
        let x: Vec<f64> = (0..n).map(|i| (0.3 * i as f64).sin()).collect();
        let mut b0 = vec![0.0; n];
        now.mul_vec(&x, &mut b0);
        let run = |lagged_iterations| {
            let mut s = LaggedKrylov::new(
                SparseLu::new(1),
                LaggedSettings {
                    symmetric_part: false,
                    lagged_iterations,
                    ..Default::default()
                },
            );
            s.factorize(&old).unwrap();
            s.factorize(&now).unwrap();
            let mut b = b0.clone();
            s.solve_in_place(&mut b).unwrap();
            assert!(max_abs_diff(&x, &b) < 1e-8);
            s.stats
        };
        let capped = run(5);
        assert_eq!(capped.factorizations, 2, "{capped:?}");
        assert!(capped.gmres_iterations <= 7, "{capped:?}");
        let patient = run(120);
        assert_eq!(patient.factorizations, 1, "{patient:?}");
        assert!(patient.gmres_iterations > 7, "{patient:?}");
    }

    #[test]
    fn a_single_precision_preconditioner_still_gives_double_precision_solves() {
        let n = 300;
        let m = test_tridiagonal(n, 0.3, 2.5);
        let x: Vec<f64> = (0..n).map(|i| (0.1 * i as f64).cos()).collect();
        let mut b = vec![0.0; n];
        m.mul_vec(&x, &mut b);
        let mut s = lagged_lu(SparseLu::single_precision(1));
        s.factorize(&m).unwrap();
        s.solve_in_place(&mut b).unwrap();
        let err = max_abs_diff(&x, &b);
        assert!(err < 1e-9, "GMRES to 1e-10 relative: {err:e}");
        assert!(s.stats.gmres_iterations <= 4, "{:?}", s.stats);
    }
}
