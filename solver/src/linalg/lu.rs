//! Sparse LU with partial pivoting (faer's supernodal LU) whose column
//! ordering outlives the pattern it was computed for.
//!
//! Contact changes the pattern many times in a run (couplings come and go
//! at the interface), and every new pattern needs a symbolic factorization.
//! faer's one-call `factorize_symbolic_lu` recomputes the COLAMD ordering
//! each time, three quarters of the analysis on the SPP meshes. Here the
//! analysis goes through faer's lower-level API (column elimination tree,
//! column counts of A^T A, symbolic supernodal LU), which takes any column
//! ordering: the COLAMD ordering of an earlier pattern of the same size is
//! reused as long as the factors it gives stay within `REORDER_FILL` of
//! the fill it gave on its own pattern; past that it is computed afresh.
//!
//! Precision `T` is f64, or f32 for a preconditioner (the lagged GMRES of
//! the SPP runs): the matrix is rounded to `T` before the factorization and
//! right-hand sides are solved in `T`, half the memory traffic of f64.
//! Patterns must be structurally symmetric (the tangents of this crate
//! are), so A^T has the pattern of A and its values are a gather.

use super::{par, symbolic, CscMatrix, CscPattern, LinearSolver, LinearSolverError};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::perm::PermRef;
use faer::sparse::linalg::colamd;
use faer::sparse::linalg::lu::supernodal::{
    factorize_supernodal_numeric_lu, factorize_supernodal_numeric_lu_scratch,
    factorize_supernodal_symbolic_lu, factorize_supernodal_symbolic_lu_scratch,
    solve_in_place_scratch, SupernodalLu, SymbolicSupernodalLu,
};
use faer::sparse::linalg::qr::{
    col_etree, col_etree_scratch, column_counts_aat_scratch, column_counts_ata, postorder,
    postorder_scratch,
};
use faer::sparse::SparseColMatRef;
use faer::traits::ComplexField;
use faer::{Conj, MatMut, Par};
use std::sync::Arc;

/// A reused ordering is recomputed once its factors would hold more than
/// this times the entries it gave on the pattern it was computed for.
const REORDER_FILL: f64 = 1.1;

/// Storage precision of the factors.
pub trait Precision: ComplexField + Copy + Send + Sync + 'static {
    fn from_f64(v: f64) -> Self;
    fn to_f64(self) -> f64;
}

impl Precision for f64 {
    fn from_f64(v: f64) -> Self {
        v
    }
    fn to_f64(self) -> f64 {
        self
    }
}

impl Precision for f32 {
    fn from_f64(v: f64) -> Self {
        v as f32
    }
    fn to_f64(self) -> f64 {
        self as f64
    }
}

/// A column ordering and the factor entries it gave on its own pattern.
struct Ordering {
    fwd: Vec<usize>,
    inv: Vec<usize>,
    entries: usize,
}

impl Ordering {
    fn colamd(p: &CscPattern) -> Result<Self, LinearSolverError> {
        let n = p.n;
        let (mut fwd, mut inv) = (vec![0; n], vec![0; n]);
        let req = colamd::order_scratch::<usize>(n, n, p.nnz());
        let mut mem = MemBuffer::try_new(req).map_err(|_| LinearSolverError::OutOfMemory { n })?;
        colamd::order(
            &mut fwd,
            &mut inv,
            symbolic(p),
            Default::default(),
            MemStack::new(&mut mem),
        )
        .map_err(|_| LinearSolverError::OutOfMemory { n })?;
        Ok(Ordering {
            fwd,
            inv,
            entries: 0,
        })
    }

    fn perm(&self) -> PermRef<'_, usize> {
        PermRef::new_checked(&self.fwd, &self.inv, self.fwd.len())
    }
}

/// Symbolic factorization of one pattern in the current ordering.
struct Analysis {
    pattern: Arc<CscPattern>,
    /// Entry k of A^T is entry `transpose[k]` of A.
    transpose: Vec<usize>,
    symbolic: SymbolicSupernodalLu<usize>,
    /// Column counts of the Cholesky factor of A^T A (which bounds L and
    /// U), summed.
    entries: usize,
}

/// Analyses that reused the ordering and that computed it afresh.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LuStats {
    pub analyses: usize,
    pub orderings: usize,
}

/// Sparse LU with partial pivoting in precision `T`.
pub struct SparseLu<T: Precision = f64> {
    threads: usize,
    ordering: Option<Ordering>,
    analysis: Option<Analysis>,
    numeric: SupernodalLu<usize, T>,
    row_fwd: Vec<usize>,
    row_inv: Vec<usize>,
    values: Vec<T>,
    values_t: Vec<T>,
    rhs: Vec<T>,
    scratch: MemBuffer,
    factorized: bool,
    pub stats: LuStats,
}

impl SparseLu<f64> {
    pub fn new(threads: usize) -> Self {
        Self::with_threads(threads)
    }
}

impl SparseLu<f32> {
    /// Factors in single precision and solves through them (for use as a
    /// preconditioner only: the solution carries f32 round-off).
    pub fn single_precision(threads: usize) -> Self {
        Self::with_threads(threads)
    }
}

impl<T: Precision> SparseLu<T> {
    fn with_threads(threads: usize) -> Self {
        SparseLu {
            threads,
            ordering: None,
            analysis: None,
            numeric: SupernodalLu::new(),
            row_fwd: Vec::new(),
            row_inv: Vec::new(),
            values: Vec::new(),
            values_t: Vec::new(),
            rhs: Vec::new(),
            scratch: MemBuffer::new(StackReq::EMPTY),
            factorized: false,
            stats: LuStats::default(),
        }
    }

    /// Entries of the factors' bound on the analysed pattern.
    #[cfg(test)]
    fn factor_entries(&self) -> Option<usize> {
        self.analysis.as_ref().map(|a| a.entries)
    }
}

/// Symbolic supernodal LU of `p` with columns in `ordering`.
fn analyze_with(p: &Arc<CscPattern>, ordering: &Ordering) -> Result<Analysis, LinearSolverError> {
    let n = p.n;
    let oom = LinearSolverError::OutOfMemory { n };
    let perm = ordering.perm();
    let a = symbolic(p);
    let req = StackReq::any_of(&[
        col_etree_scratch::<usize>(n, n),
        postorder_scratch::<usize>(n),
        column_counts_aat_scratch::<usize>(n, n),
        factorize_supernodal_symbolic_lu_scratch::<usize>(n, n),
    ]);
    let mut mem = MemBuffer::try_new(req).map_err(|_| oom)?;
    let mut etree = vec![0usize; n];
    let etree = col_etree(a, Some(perm), &mut etree, MemStack::new(&mut mem));
    let mut post = vec![0usize; n];
    postorder(&mut post, etree, MemStack::new(&mut mem));
    let (mut col_counts, mut min_col) = (vec![0usize; n], vec![0usize; n]);
    // It takes A^T, which has the pattern of A.
    column_counts_ata(
        &mut col_counts,
        &mut min_col,
        a,
        Some(perm),
        etree,
        &post,
        MemStack::new(&mut mem),
    );
    let symbolic = factorize_supernodal_symbolic_lu(
        a,
        Some(perm),
        &min_col,
        etree,
        &col_counts,
        MemStack::new(&mut mem),
        Default::default(),
    )
    .map_err(|_| oom)?;
    let mut transpose = vec![0; p.nnz()];
    for c in 0..n {
        for k in p.col_ptr[c]..p.col_ptr[c + 1] {
            transpose[k] = p
                .position(c, p.row_idx[k])
                .ok_or(LinearSolverError::Singular {
                    n,
                    solver: "lu (pattern not structurally symmetric)",
                })?;
        }
    }
    Ok(Analysis {
        pattern: p.clone(),
        transpose,
        symbolic,
        entries: col_counts.iter().sum(),
    })
}

impl<T: Precision> LinearSolver for SparseLu<T> {
    fn name(&self) -> &'static str {
        "lu"
    }

    fn analyze(&mut self, pattern: &Arc<CscPattern>) -> Result<(), LinearSolverError> {
        if self
            .analysis
            .as_ref()
            .is_some_and(|a| Arc::ptr_eq(&a.pattern, pattern))
        {
            return Ok(());
        }
        self.factorized = false;
        self.analysis = None;
        let n = pattern.n;
        self.stats.analyses += 1;
        let mut analysis = None;
        if let Some(o) = self.ordering.as_ref().filter(|o| o.fwd.len() == n) {
            let a = analyze_with(pattern, o)?;
            if a.entries as f64 <= REORDER_FILL * o.entries as f64 {
                analysis = Some(a);
            }
        }
        let analysis = match analysis {
            Some(a) => a,
            None => {
                let mut o = Ordering::colamd(pattern)?;
                self.stats.orderings += 1;
                let a = analyze_with(pattern, &o)?;
                o.entries = a.entries;
                self.ordering = Some(o);
                a
            }
        };
        let par = par(self.threads);
        let req = StackReq::any_of(&[
            factorize_supernodal_numeric_lu_scratch::<usize, T>(
                &analysis.symbolic,
                Default::default(),
            ),
            solve_in_place_scratch::<usize, T>(n, 1, par),
        ]);
        self.scratch = MemBuffer::try_new(req).map_err(|_| LinearSolverError::OutOfMemory { n })?;
        self.row_fwd.resize(n, 0);
        self.row_inv.resize(n, 0);
        self.analysis = Some(analysis);
        Ok(())
    }

    fn factorize(&mut self, matrix: &CscMatrix) -> Result<(), LinearSolverError> {
        self.analyze(&matrix.pattern)?;
        let (Some(a), Some(o)) = (&self.analysis, &self.ordering) else {
            return Err(LinearSolverError::NotAnalyzed);
        };
        let p = &matrix.pattern;
        self.factorized = false;
        self.values.clear();
        self.values
            .extend(matrix.values.iter().map(|&v| T::from_f64(v)));
        self.values_t.clear();
        self.values_t
            .extend(a.transpose.iter().map(|&k| self.values[k]));
        let sym = symbolic(p);
        factorize_supernodal_numeric_lu(
            &mut self.row_fwd,
            &mut self.row_inv,
            &mut self.numeric,
            SparseColMatRef::new(sym, &self.values),
            SparseColMatRef::new(sym, &self.values_t),
            o.perm(),
            &a.symbolic,
            par(self.threads),
            MemStack::new(&mut self.scratch),
            Default::default(),
        )
        .map_err(|_| LinearSolverError::Singular {
            n: p.n,
            solver: "lu",
        })?;
        self.factorized = true;
        Ok(())
    }

    fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolverError> {
        let Some(o) = self.ordering.as_ref().filter(|_| self.factorized) else {
            return Err(LinearSolverError::NotAnalyzed);
        };
        let n = rhs.len();
        self.rhs.clear();
        self.rhs.extend(rhs.iter().map(|&v| T::from_f64(v)));
        // One right-hand side: the supernodal triangular solves run no
        // faster on two threads than on one (measured, BENCHMARKS.md), so
        // they stay sequential; the factorization uses `threads`.
        self.numeric.solve_in_place_with_conj(
            PermRef::new_checked(&self.row_fwd, &self.row_inv, n),
            o.perm(),
            Conj::No,
            MatMut::from_column_major_slice_mut(self.rhs.as_mut_slice(), n, 1),
            Par::Seq,
            MemStack::new(&mut self.scratch),
        );
        rhs.iter_mut()
            .zip(&self.rhs)
            .for_each(|(r, &v)| *r = v.to_f64());
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::{max_abs_diff, test_tridiagonal};
    use super::*;

    fn solve_error(lu: &mut dyn LinearSolver, m: &CscMatrix) -> f64 {
        let n = m.pattern.n;
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut b = vec![0.0; n];
        m.mul_vec(&x, &mut b);
        lu.factorize(m).unwrap();
        lu.solve_in_place(&mut b).unwrap();
        max_abs_diff(&x, &b)
    }

    #[test]
    fn solves_unsymmetric_systems_in_f64_and_to_f32_round_off() {
        let m = test_tridiagonal(500, 0.3, 2.5);
        let e64 = solve_error(&mut SparseLu::new(2), &m);
        // A well-conditioned (diagonally dominant) system: 1e-12 absolute.
        assert!(e64 < 1e-12, "f64 error {e64:e}");
        let e32 = solve_error(&mut SparseLu::single_precision(2), &m);
        // f32 round-off (6e-8) times a small condition number, not f64's.
        assert!(e32 < 1e-5 && e32 > 1e-12, "f32 error {e32:e}");
    }

    /// A 2-D grid (5-point stencil) with `extra` couplings between far
    /// unknowns, unsymmetric values, diagonally dominant.
    fn grid(n: usize, extra: &[(usize, usize)]) -> CscMatrix {
        let id = |i: usize, j: usize| i + n * j;
        let mut cols = vec![Vec::new(); n * n];
        for j in 0..n {
            for i in 0..n {
                let c = &mut cols[id(i, j)];
                c.push(id(i, j));
                if i > 0 {
                    c.push(id(i - 1, j));
                }
                if i + 1 < n {
                    c.push(id(i + 1, j));
                }
                if j > 0 {
                    c.push(id(i, j - 1));
                }
                if j + 1 < n {
                    c.push(id(i, j + 1));
                }
            }
        }
        for &(a, b) in extra {
            cols[a].push(b);
            cols[b].push(a);
        }
        let pattern = Arc::new(CscPattern::from_columns(cols));
        let mut m = CscMatrix::zeros(pattern.clone());
        for c in 0..pattern.n {
            for k in pattern.col_ptr[c]..pattern.col_ptr[c + 1] {
                let r = pattern.row_idx[k];
                m.values[k] = if r == c {
                    6.0
                } else {
                    -0.5 - 0.3 * (r < c) as u8 as f64
                };
            }
        }
        m
    }

    #[test]
    fn an_ordering_is_reused_for_new_patterns_until_the_fill_grows() {
        let mut lu = SparseLu::new(1);
        let e = solve_error(&mut lu, &grid(30, &[]));
        assert!(e < 1e-12, "{e:e}");
        assert_eq!((lu.stats.analyses, lu.stats.orderings), (1, 1));
        let base = lu.factor_entries().unwrap();
        // A few local couplings (contact-like): the ordering is kept and
        // the solve is exact on the new pattern.
        let e = solve_error(&mut lu, &grid(30, &[(31, 62), (33, 64)]));
        assert!(e < 1e-12, "{e:e}");
        assert_eq!((lu.stats.analyses, lu.stats.orderings), (2, 1));
        assert!(lu.factor_entries().unwrap() as f64 <= REORDER_FILL * base as f64);
        // Couplings across the whole grid fill the old ordering's factors
        // by more than REORDER_FILL: a new ordering.
        let far: Vec<_> = (0..30).map(|i| (i, 899 - 30 * i)).collect();
        let e = solve_error(&mut lu, &grid(30, &far));
        assert!(e < 1e-12, "{e:e}");
        assert_eq!((lu.stats.analyses, lu.stats.orderings), (3, 2));
        // The same pattern again (the same Arc): no analysis at all.
        let m = grid(30, &[]);
        lu.factorize(&m).unwrap();
        lu.factorize(&m).unwrap();
        assert_eq!(lu.stats.analyses, 4);
    }
}
