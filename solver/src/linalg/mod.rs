//! Sparse matrices in compressed-column form and the linear solvers behind
//! one small trait, so the Newton solver never sees faer directly.
//!
//! The pattern is analysed once (symbolic factorization, fill-reducing
//! ordering) and reused by every numeric factorization with the same pattern.

mod cholesky;
mod gmres;
mod lagged;
mod lu;
mod pattern;
mod symmetric_lu;

pub use cholesky::SparseCholesky;
pub use gmres::{gmres, GmresOutcome};
pub use lagged::{LaggedKrylov, LaggedSettings, LaggedStats};
pub use lu::{LuStats, Precision, SparseLu};
pub use pattern::CscPattern;
pub use symmetric_lu::SymmetricLu;

use std::sync::Arc;

/// A square sparse matrix: a shared pattern and its values.
#[derive(Clone, Debug)]
pub struct CscMatrix {
    pub pattern: Arc<CscPattern>,
    pub values: Vec<f64>,
}

impl CscMatrix {
    pub fn zeros(pattern: Arc<CscPattern>) -> Self {
        let nnz = pattern.nnz();
        CscMatrix {
            pattern,
            values: vec![0.0; nnz],
        }
    }

    /// y = A x; on the current rayon pool's threads when the matrix is
    /// large (column blocks of equal entry counts, each into its own
    /// vector, summed at the end: the order of the sums is fixed, so the
    /// result does not depend on scheduling).
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        use rayon::prelude::*;
        let p = &self.pattern;
        let threads = rayon::current_num_threads();
        if threads == 1 || p.nnz() < 200_000 {
            self.mul_columns(0..p.n, x, y);
            return;
        }
        // Column ranges with about nnz / threads entries each.
        let mut bounds = vec![0];
        for t in 1..threads {
            let target = p.nnz() * t / threads;
            bounds.push(p.col_ptr.partition_point(|&k| k < target).min(p.n));
        }
        bounds.push(p.n);
        let (first, rest) = (bounds[0]..bounds[1], &bounds[1..]);
        let mut parts: Vec<Vec<f64>> = vec![Vec::new(); rest.len() - 1];
        rayon::join(
            || self.mul_columns(first, x, y),
            || {
                parts.par_iter_mut().enumerate().for_each(|(i, part)| {
                    part.resize(p.n, 0.0);
                    self.mul_columns(rest[i]..rest[i + 1], x, part);
                })
            },
        );
        for part in &parts {
            y.iter_mut().zip(part).for_each(|(a, b)| *a += b);
        }
    }

    /// y = A[:, cols] x[cols] (y overwritten).
    fn mul_columns(&self, cols: std::ops::Range<usize>, x: &[f64], y: &mut [f64]) {
        y.fill(0.0);
        let p = &self.pattern;
        let rows = p.rows32();
        for c in cols {
            let xc = x[c];
            let (a, b) = (p.col_ptr[c], p.col_ptr[c + 1]);
            for (&r, &v) in rows[a..b].iter().zip(&self.values[a..b]) {
                y[r as usize] += v * xc;
            }
        }
    }
}

/// faer's parallelism for `threads` threads (1 = sequential).
fn par(threads: usize) -> faer::Par {
    if threads <= 1 {
        faer::Par::Seq
    } else {
        faer::Par::rayon(threads)
    }
}

/// A pattern as faer's symbolic matrix view.
fn symbolic(p: &CscPattern) -> faer::sparse::SymbolicSparseColMatRef<'_, usize> {
    faer::sparse::SymbolicSparseColMatRef::new_checked(p.n, p.n, &p.col_ptr, None, &p.row_idx)
}

/// Why a linear solve failed.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum LinearSolverError {
    #[error("the matrix of {n} equations is singular or not factorizable ({solver})")]
    Singular { n: usize, solver: &'static str },
    #[error("out of memory factorizing {n} equations")]
    OutOfMemory { n: usize },
    /// METIS's nested dissection returned an error status.
    #[error("METIS failed to order {n} equations (status {status})")]
    Metis { n: usize, status: i32 },
    /// A graph too large for METIS's 32-bit indices.
    #[error("{entries} graph entries of {n} equations exceed METIS's 32-bit index range")]
    IndexRange { n: usize, entries: usize },
    #[error("factorize() or solve() called before analyze() on a matching pattern")]
    NotAnalyzed,
}

impl LinearSolverError {
    /// Whether the failure depends on the matrix's values (a singular or
    /// unfactorizable matrix, which another matrix may not be), rather than
    /// on resources or the pattern, which a retry does not change.
    pub fn is_numerical(&self) -> bool {
        matches!(self, LinearSolverError::Singular { .. })
    }
}

/// A direct sparse solver with symbolic reuse.
pub trait LinearSolver: Send {
    /// Short name for reports ("ldlt", "lu").
    fn name(&self) -> &'static str;
    /// Symbolic analysis of a pattern; repeated calls with the same pattern
    /// (same `Arc`) are free.
    fn analyze(&mut self, pattern: &Arc<CscPattern>) -> Result<(), LinearSolverError>;
    /// Numeric factorization of a matrix on the analysed pattern.
    fn factorize(&mut self, matrix: &CscMatrix) -> Result<(), LinearSolverError>;
    /// Overwrites `rhs` with the solution of A x = rhs.
    fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolverError>;
    /// The relative residual the next solves need (inexact Newton); direct
    /// solvers are exact and ignore it.
    fn set_relative_tolerance(&mut self, _tolerance: f64) {}
}

/// Largest |a_i - b_i| (test error measure).
#[cfg(test)]
pub(crate) fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// A tridiagonal test matrix: `diag` on the diagonal, -1 -/+ `skew` off it
/// (unsymmetric when `skew` != 0).
#[cfg(test)]
pub(crate) fn test_tridiagonal(n: usize, skew: f64, diag: f64) -> CscMatrix {
    let cols = (0..n)
        .map(|c| (c.saturating_sub(1)..(c + 2).min(n)).collect())
        .collect();
    let pattern = Arc::new(CscPattern::from_columns(cols));
    let mut m = CscMatrix::zeros(pattern.clone());
    for c in 0..n {
        for k in pattern.col_ptr[c]..pattern.col_ptr[c + 1] {
            let r = pattern.row_idx[k];
            m.values[k] = if r == c {
                diag
            } else if r < c {
                -1.0 + skew
            } else {
                -1.0 - skew
            };
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parallel_product_equals_the_sequential_one() {
        let m = test_tridiagonal(120_000, 0.3, 2.5);
        let x: Vec<f64> = (0..m.pattern.n).map(|i| (i as f64 * 0.1).sin()).collect();
        let mut seq = vec![0.0; x.len()];
        m.mul_columns(0..m.pattern.n, &x, &mut seq);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let mut par = vec![1.0; x.len()];
        pool.install(|| m.mul_vec(&x, &mut par));
        let err = max_abs_diff(&seq, &par);
        assert!(err < 1e-14, "{err:e}");
    }
}
