//! Direct solvers on faer's sparse factorizations.
//!
//! * [`SparseCholesky`]: symmetric factorization (supernodal, AMD ordering) for
//!   the symmetric tangents of hyperelasticity; only the lower triangle is
//!   read. It tries Cholesky LL^T first (the tangent is positive definite
//!   away from instabilities, and LL^T is the faster kernel) and falls back to
//!   LDL^T without pivoting when a pivot is not positive.
//! * [`SparseLu`]: LU with partial pivoting (COLAMD) for the unsymmetric
//!   tangents that friction produces; [`SparseLu::single_precision`] keeps
//!   f32 factors, for a preconditioner (the lagged GMRES of the SPP runs).
//!
//! The symbolic factorization is computed once per pattern; numeric storage
//! and scratch memory are kept between factorizations. Parallelism is set
//! explicitly by the caller through `threads` (1 = sequential).

use super::{CscMatrix, CscPattern, LinearSolver, LinearSolverError};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, LdltRef, LltRef, SymbolicCholesky,
};
use faer::sparse::linalg::lu::{factorize_symbolic_lu, NumericLu, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use std::sync::Arc;

fn par(threads: usize) -> Par {
    if threads <= 1 {
        Par::Seq
    } else {
        Par::rayon(threads)
    }
}

fn symbolic(p: &CscPattern) -> SymbolicSparseColMatRef<'_, usize> {
    SymbolicSparseColMatRef::new_checked(p.n, p.n, &p.col_ptr, None, &p.row_idx)
}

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

/// f32 factors with the matrix values and a right-hand side in f32.
type SingleLu = (NumericLu<usize, f32>, Vec<f32>, Vec<f32>);

/// Sparse LU with partial pivoting.
pub struct SparseLu {
    threads: usize,
    pattern: Option<Arc<CscPattern>>,
    symbolic: Option<SymbolicLu<usize>>,
    numeric: NumericLu<usize, f64>,
    /// Single-precision factors (a preconditioner needs no more): half the
    /// memory traffic of the triangular solves and twice the SIMD width.
    single: Option<SingleLu>,
    scratch: MemBuffer,
    factorized: bool,
}

impl SparseLu {
    pub fn new(threads: usize) -> Self {
        SparseLu {
            threads,
            pattern: None,
            symbolic: None,
            numeric: NumericLu::new(),
            single: None,
            scratch: MemBuffer::new(faer::dyn_stack::StackReq::EMPTY),
            factorized: false,
        }
    }

    /// Factors in single precision and solves through them (for use as a
    /// preconditioner only: the solution carries f32 round-off).
    pub fn single_precision(threads: usize) -> Self {
        let mut lu = Self::new(threads);
        lu.single = Some((NumericLu::new(), Vec::new(), Vec::new()));
        lu
    }
}

impl LinearSolver for SparseLu {
    fn name(&self) -> &'static str {
        "lu"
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
        let sym = factorize_symbolic_lu(symbolic(pattern), Default::default())
            .map_err(|_| LinearSolverError::OutOfMemory { n })?;
        let par = par(self.threads);
        let req = sym
            .factorize_numeric_lu_scratch::<f64>(par, Default::default())
            .or(sym.solve_in_place_scratch::<f64>(1, par));
        self.scratch = MemBuffer::try_new(req).map_err(|_| LinearSolverError::OutOfMemory { n })?;
        self.symbolic = Some(sym);
        self.pattern = Some(pattern.clone());
        self.factorized = false;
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
        self.factorized = false;
        let singular = LinearSolverError::Singular {
            n: p.n,
            solver: "lu",
        };
        if let Some((numeric, values, _)) = &mut self.single {
            values.clear();
            values.extend(matrix.values.iter().map(|&v| v as f32));
            let a = SparseColMatRef::new(symbolic(p), values.as_slice());
            sym.factorize_numeric_lu::<f32>(
                numeric,
                a,
                par(self.threads),
                MemStack::new(&mut self.scratch),
                Default::default(),
            )
            .map_err(|_| singular)?;
        } else {
            sym.factorize_numeric_lu::<f64>(
                &mut self.numeric,
                a,
                par(self.threads),
                MemStack::new(&mut self.scratch),
                Default::default(),
            )
            .map_err(|_| singular)?;
        }
        self.factorized = true;
        Ok(())
    }

    fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolverError> {
        let sym = self
            .symbolic
            .as_ref()
            .ok_or(LinearSolverError::NotAnalyzed)?;
        if !self.factorized {
            return Err(LinearSolverError::NotAnalyzed);
        }
        if let Some((numeric, _, x)) = &mut self.single {
            x.clear();
            x.extend(rhs.iter().map(|&v| v as f32));
            let n = x.len();
            let lu = faer::sparse::linalg::lu::LuRef::<'_, usize, f32>::new_unchecked(sym, numeric);
            lu.solve_in_place_with_conj(
                Conj::No,
                MatMut::from_column_major_slice_mut(x.as_mut_slice(), n, 1),
                Par::Seq,
                MemStack::new(&mut self.scratch),
            );
            rhs.iter_mut()
                .zip(x.iter())
                .for_each(|(r, &v)| *r = v as f64);
            return Ok(());
        }
        let lu =
            faer::sparse::linalg::lu::LuRef::<'_, usize, f64>::new_unchecked(sym, &self.numeric);
        // One right-hand side: the supernodal triangular solves run slower
        // on two threads than on one (measured, BENCHMARKS.md), so they stay
        // sequential; the factorization uses `threads`.
        lu.solve_in_place_with_conj(
            Conj::No,
            rhs_mat(rhs),
            Par::Seq,
            MemStack::new(&mut self.scratch),
        );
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
    fn ldlt_and_lu_solve_and_reuse_the_symbolic_factorization() {
        let m = test_tridiagonal(200, 0.0, 2.5);
        for threads in [1, 2] {
            let mut ldlt = SparseCholesky::new(threads);
            check(&mut ldlt, &m);
            // Same pattern, new values: no new analysis, still exact.
            let mut m2 = m.clone();
            m2.values.iter_mut().for_each(|v| *v *= 3.0);
            check(&mut ldlt, &m2);
        }
        let mut lu = SparseLu::new(1);
        check(&mut lu, &test_tridiagonal(200, 0.3, 2.5));
    }

    #[test]
    fn single_precision_lu_solves_to_f32_round_off() {
        let m = test_tridiagonal(200, 0.3, 2.5);
        let n = m.pattern.n;
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut b = vec![0.0; n];
        m.mul_vec(&x, &mut b);
        let mut lu = SparseLu::single_precision(2);
        lu.factorize(&m).unwrap();
        lu.solve_in_place(&mut b).unwrap();
        let err = max_abs_diff(&x, &b);
        // f32 round-off (6e-8) times a small condition number, not f64's.
        assert!(err < 1e-5 && err > 1e-12, "error {err:e}");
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
