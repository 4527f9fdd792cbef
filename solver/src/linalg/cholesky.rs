//! Direct symmetric solver on faer's sparse Cholesky factorizations.
//!
//! * [`SparseCholesky`]: symmetric factorization (supernodal, AMD ordering) for
//!   the symmetric tangents of hyperelasticity; only the lower triangle is
//!   read. It tries Cholesky LL^T first (the tangent is positive definite
//!   away from instabilities, and LL^T is the faster kernel) and falls back to
//!   LDL^T without pivoting when a pivot is not positive.
//!
//! The LU for the unsymmetric tangents that friction produces is
//! [`super::SparseLu`].
//!
//! The symbolic factorization is computed once per pattern; numeric storage
//! and scratch memory are kept between factorizations. Parallelism is set
//! explicitly by the caller through `threads` (1 = sequential).

use super::{par, symbolic, CscMatrix, CscPattern, LinearSolver, LinearSolverError};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, LdltRef, LltRef, SymbolicCholesky,
};
use faer::sparse::SparseColMatRef;
use faer::{Conj, MatMut, Side};
use std::sync::Arc;

fn rhs_mat(rhs: &mut [f64]) -> MatMut<'_, f64> {
    let n = rhs.len();
    MatMut::from_column_major_slice_mut(rhs, n, 1)
}

/// Which symmetric factorization holds the current values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Symmetric {
    None,
    Llt,
    Ldlt,
}

/// Sparse symmetric LL^T, or LDL^T when the matrix is not positive definite.
pub struct SparseCholesky {
    threads: usize,
    pattern: Option<Arc<CscPattern>>,
    symbolic: Option<SymbolicCholesky<usize>>,
    l_values: Vec<f64>,
    scratch: MemBuffer,
    factorized: Symmetric,
    /// Numeric factorizations that needed the LDL^T fallback.
    pub indefinite_count: usize,
}

impl SparseCholesky {
    pub fn new(threads: usize) -> Self {
        SparseCholesky {
            threads,
            pattern: None,
            symbolic: None,
            l_values: Vec::new(),
            scratch: MemBuffer::new(faer::dyn_stack::StackReq::EMPTY),
            factorized: Symmetric::None,
            indefinite_count: 0,
        }
    }
}

impl LinearSolver for SparseCholesky {
    fn name(&self) -> &'static str {
        "cholesky"
    }

    fn analyze(&mut self, pattern: &Arc<CscPattern>) -> Result<(), LinearSolverError> {
        if self
            .pattern
            .as_ref()
            .is_some_and(|p| Arc::ptr_eq(p, pattern))
        {
            return Ok(());
        }
        let n = pattern.n;
        let sym = factorize_symbolic_cholesky(
            symbolic(pattern),
            Side::Lower,
            Default::default(),
            Default::default(),
        )
        .map_err(|_| LinearSolverError::OutOfMemory { n })?;
        let par = par(self.threads);
        let req = sym
            .factorize_numeric_ldlt_scratch::<f64>(par, Default::default())
            .or(sym.factorize_numeric_llt_scratch::<f64>(par, Default::default()))
            .or(sym.solve_in_place_scratch::<f64>(1, par));
        self.scratch = MemBuffer::try_new(req).map_err(|_| LinearSolverError::OutOfMemory { n })?;
        self.l_values = vec![0.0; sym.len_val()];
        self.symbolic = Some(sym);
        self.pattern = Some(pattern.clone());
        self.factorized = Symmetric::None;
        Ok(())
    }

    fn factorize(&mut self, matrix: &CscMatrix) -> Result<(), LinearSolverError> {
        self.analyze(&matrix.pattern)?;
        let sym = self
            .symbolic
            .as_ref()
            .ok_or(LinearSolverError::NotAnalyzed)?;
        let p = &matrix.pattern;
        let a = SparseColMatRef::new(symbolic(p), &matrix.values);
        self.factorized = Symmetric::None;
        let llt = sym.factorize_numeric_llt::<f64>(
            &mut self.l_values,
            a,
            Side::Lower,
            LltRegularization::default(),
            par(self.threads),
            MemStack::new(&mut self.scratch),
            Default::default(),
        );
        if llt.is_ok() {
            self.factorized = Symmetric::Llt;
            return Ok(());
        }
        self.indefinite_count += 1;
        sym.factorize_numeric_ldlt::<f64>(
            &mut self.l_values,
            a,
            Side::Lower,
            LdltRegularization::default(),
            par(self.threads),
            MemStack::new(&mut self.scratch),
            Default::default(),
        )
        .map_err(|_| LinearSolverError::Singular {
            n: p.n,
            solver: "ldlt",
        })?;
        // LDL^T without pivoting can "succeed" with a zero or non-finite pivot.
        if !self.l_values.iter().all(|v| v.is_finite()) {
            return Err(LinearSolverError::Singular {
                n: p.n,
                solver: "ldlt",
            });
        }
        self.factorized = Symmetric::Ldlt;
        Ok(())
    }

    fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolverError> {
        let sym = self
            .symbolic
            .as_ref()
            .ok_or(LinearSolverError::NotAnalyzed)?;
        let (par, stack) = (par(self.threads), MemStack::new(&mut self.scratch));
        match self.factorized {
            Symmetric::None => return Err(LinearSolverError::NotAnalyzed),
            Symmetric::Llt => LltRef::<'_, usize, f64>::new(sym, &self.l_values)
                .solve_in_place_with_conj(Conj::No, rhs_mat(rhs), par, stack),
            Symmetric::Ldlt => LdltRef::<'_, usize, f64>::new(sym, &self.l_values)
                .solve_in_place_with_conj(Conj::No, rhs_mat(rhs), par, stack),
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::{max_abs_diff, test_tridiagonal};
    use super::*;

    fn check(solver: &mut dyn LinearSolver, m: &CscMatrix) {
        let n = m.pattern.n;
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut b = vec![0.0; n];
        m.mul_vec(&x, &mut b);
        solver.factorize(m).unwrap();
        solver.solve_in_place(&mut b).unwrap();
        // A well-conditioned (diagonally dominant) system: 1e-12 absolute.
        let err = max_abs_diff(&x, &b);
        assert!(err < 1e-12, "{} error {err:e}", solver.name());
    }

    #[test]
    fn cholesky_solves_and_reuses_the_symbolic_factorization() {
        let m = test_tridiagonal(200, 0.0, 2.5);
        for threads in [1, 2] {
            let mut ldlt = SparseCholesky::new(threads);
            check(&mut ldlt, &m);
            // Same pattern, new values: no new analysis, still exact.
            let mut m2 = m.clone();
            m2.values.iter_mut().for_each(|v| *v *= 3.0);
            check(&mut ldlt, &m2);
        }
    }

    #[test]
    fn indefinite_symmetric_matrices_fall_back_to_ldlt() {
        let mut m = test_tridiagonal(50, 0.0, 2.5);
        // Flip the sign of one diagonal entry far enough to lose definiteness.
        let k = m.pattern.position(10, 10).unwrap();
        m.values[k] = -2.5;
        let mut s = SparseCholesky::new(1);
        check(&mut s, &m);
        assert_eq!(s.indefinite_count, 1);
        check(&mut s, &test_tridiagonal(50, 0.0, 2.5));
        assert_eq!(
            s.indefinite_count, 1,
            "an SPD matrix takes the Cholesky path"
        );
    }
}
