//! Sparse LU in single precision without row exchanges, on the structure of
//! the Cholesky factor of the (structurally symmetric) pattern: the GMRES
//! preconditioner of the SPP runs.
//!
//! faer's sparse LU pivots by rows, so its structure is that of A^T A
//! (column elimination tree, COLAMD), and its solves run on one thread. The
//! SPP tangents have a positive definite symmetric part away from
//! instabilities (and the inertia term M/dt^2 in the snap), so elimination
//! in a symmetric fill-reducing order needs no row exchanges: L (unit lower)
//! and U share the structure of a supernodal Cholesky factor, from faer's
//! symbolic Cholesky. In an AMD order that is about as many entries as
//! faer's LU on the s = 0.3 SPP tangent, but the factorization is cheaper,
//! and the elimination tree splits into independent subtrees, so the
//! factorization and the triangular solves both run on two threads
//! (`structure.rs`). Without parts the order is METIS's nested dissection
//! of the whole pattern (`ordering.rs`).
//!
//! The split is only as good as the tree. AMD on two bodies in contact puts
//! a third of the factor in the supernodes above the subtrees, which run on
//! one thread; given the body of each unknown ([`SymmetricLu::with_parts`]),
//! the order eliminates each body on its own, with the unknowns of one body
//! coupled to the other (a few hundred) last, and the top shrinks to them.
//! Within each body the order is METIS's nested dissection (`metis-sys`,
//! built from its vendored C source), which on the s = 0.3 SPP mesh leaves
//! 29% fewer factor entries than AMD (18.4 M against 25.8 M): the solves read
//! that much less, and the factorization does fewer operations still.
//!
//! A pivot smaller than `PIVOT_FLOOR` times the largest entry of its column
//! in A is replaced by that floor (static pivoting) and counted in
//! [`SymmetricLu::floored_pivots`]; the factors are then those of a
//! nearby matrix, which a preconditioner may be.
//!
//! Storage, per supernode s with k columns and m rows below its diagonal
//! block: a (k + m) x k column-major panel holding L11 (strictly below the
//! diagonal), U11 (on and above it) and L21, then U12 transposed (m x k,
//! column-major). The numeric factorization (`numeric.rs`) is left-looking;
//! the solves are in `solve.rs`.
//!
//! The order of one pattern is kept for later patterns of the same size
//! (contact changes the couplings at the interface) while their factors stay
//! within `REORDER_FILL` of the entries it gave first and, with parts, while
//! its separator still holds every unknown coupled to the other body.

mod numeric;
mod ordering;
mod solve;
mod structure;
#[cfg(test)]
mod tests;

use super::{CscMatrix, CscPattern, LinearSolver, LinearSolverError, LuStats};
use numeric::{factor_supernodes, Scratch};
use solve::{backward, forward, Rows};
use std::sync::Arc;
use structure::Structure;

/// Pivots below this fraction of their column's largest entry in A are
/// floored.
const PIVOT_FLOOR: f32 = 1e-6;

/// A kept ordering is recomputed once its factors would hold more than
/// this times the entries it gave on the pattern it was computed for.
const REORDER_FILL: f64 = 1.1;

/// Sparse LU without pivoting in f32 on the symmetric structure (see the
/// module docs).
pub struct SymmetricLu {
    threads: usize,
    structure: Option<Structure>,
    /// The fill-reducing order in use and the factor entries it gave on
    /// its own pattern.
    ordering: Option<(Vec<usize>, usize)>,
    /// The part (0 or 1) of each unknown, when the caller knows two parts
    /// coupled by few entries, and the classes of the order in use (the
    /// part, or 2 on the separator; see `two_part_order`).
    parts: Option<Vec<u8>>,
    classes: Option<Vec<u8>>,
    factors: Vec<f32>,
    scratch: [Scratch; 2],
    rhs: Vec<f32>,
    top: [Vec<f32>; 2],
    tmp: [Vec<f32>; 2],
    factorized: bool,
    /// Symbolic analyses (one per new pattern) and fresh orderings.
    pub stats: LuStats,
    /// Pivots replaced by the floor, over all factorizations.
    pub floored_pivots: usize,
}

impl SymmetricLu {
    pub fn new(threads: usize) -> Self {
        SymmetricLu {
            threads,
            structure: None,
            ordering: None,
            parts: None,
            classes: None,
            factors: Vec::new(),
            scratch: Default::default(),
            rhs: Vec::new(),
            top: Default::default(),
            tmp: Default::default(),
            factorized: false,
            stats: LuStats::default(),
            floored_pivots: 0,
        }
    }

    /// For unknowns in two parts (`parts[i]` 0 or 1, such as two bodies)
    /// coupled only by few entries (contact): the ordering eliminates each
    /// part on its own (on a thread of its own when there are two) and the
    /// unknowns of part 1 coupled to part 0 last (see `two_part_order`).
    pub fn with_parts(threads: usize, parts: Vec<u8>) -> Self {
        SymmetricLu {
            parts: Some(parts),
            ..Self::new(threads)
        }
    }

    /// A fresh fill-reducing order for `pattern`: by parts when they are
    /// known, nested dissection of the whole pattern otherwise.
    fn fresh_structure(
        &mut self,
        pattern: &Arc<CscPattern>,
    ) -> Result<Structure, LinearSolverError> {
        self.stats.orderings += 1;
        self.classes = self
            .parts
            .as_ref()
            .filter(|p| p.len() == pattern.n)
            .map(|parts| ordering::classes(pattern, parts));
        let fwd = match &self.classes {
            Some(classes) => ordering::two_part_order(pattern, classes)?,
            None => {
                let all: Vec<usize> = (0..pattern.n).collect();
                ordering::dissection_of_subgraph(pattern, &all)?
            }
        };
        let st = Structure::analyze(pattern, &fwd, self.classes.as_deref(), self.threads)?;
        self.ordering = Some((st.fwd.clone(), st.len_values()));
        Ok(st)
    }

    /// Whether the order in use still separates the parts on `pattern`:
    /// its separator holds every unknown of part 1 coupled to part 0.
    fn separates(&self, pattern: &CscPattern) -> bool {
        match (&self.parts, &self.classes) {
            (Some(parts), Some(classes)) if classes.len() == pattern.n => (0..pattern.n)
                .all(|c| classes[c] == 2 || !ordering::on_separator(pattern, parts, c)),
            _ => true,
        }
    }

    /// Entries of the factors (L and U, with the diagonal blocks dense).
    pub fn factor_entries(&self) -> usize {
        self.factors.len()
    }

    /// Supernodes in the two subtree groups and in the top.
    #[cfg(test)]
    fn group_sizes(&self) -> [usize; 3] {
        let st = self.structure.as_ref().expect("analysed");
        [0, 1, 2].map(|g| st.group(g).len())
    }

    /// Factor entries in the two subtree groups and in the top.
    #[cfg(test)]
    fn group_entries(&self) -> [usize; 3] {
        let st = self.structure.as_ref().expect("analysed");
        [0, 1, 2].map(|g| st.group_value(g + 1) - st.group_value(g))
    }

    /// The two subtree groups run on two threads when both exist.
    fn split(&self, st: &Structure) -> bool {
        self.threads > 1 && !st.group(0).is_empty() && !st.group(1).is_empty()
    }
}

/// Runs `a` and `b` at once on the current pool when `split`, one after
/// the other otherwise (the two subtree groups are independent either way,
/// so the results are the same).
fn both<RA: Send, RB: Send>(
    split: bool,
    a: impl FnOnce() -> RA + Send,
    b: impl FnOnce() -> RB + Send,
) -> (RA, RB) {
    if split {
        rayon::join(a, b)
    } else {
        (a(), b())
    }
}

fn rows<T>(own: &mut [f32], start: usize, top: T, top_start: usize) -> Rows<'_, T> {
    Rows {
        own,
        start,
        top,
        top_start,
    }
}

impl LinearSolver for SymmetricLu {
    fn name(&self) -> &'static str {
        "symmetric lu"
    }

    fn analyze(&mut self, pattern: &Arc<CscPattern>) -> Result<(), LinearSolverError> {
        if self
            .structure
            .as_ref()
            .is_some_and(|s| Arc::ptr_eq(&s.pattern, pattern))
        {
            return Ok(());
        }
        self.factorized = false;
        self.structure = None;
        self.stats.analyses += 1;
        let n = pattern.n;
        let mut kept = None;
        if let Some((fwd, entries)) = self
            .ordering
            .as_ref()
            .filter(|o| o.0.len() == n && self.separates(pattern))
        {
            let st = Structure::analyze(pattern, fwd, self.classes.as_deref(), self.threads)?;
            if st.len_values() as f64 <= REORDER_FILL * *entries as f64 {
                kept = Some(st);
            }
        }
        let st = match kept {
            Some(st) => st,
            None => self.fresh_structure(pattern)?,
        };
        self.factors.clear();
        self.factors.resize(st.len_values(), 0.0);
        self.rhs.resize(n, 0.0);
        self.structure = Some(st);
        Ok(())
    }

    fn factorize(&mut self, matrix: &CscMatrix) -> Result<(), LinearSolverError> {
        self.analyze(&matrix.pattern)?;
        self.factorized = false;
        let st = self
            .structure
            .as_ref()
            .ok_or(LinearSolverError::NotAnalyzed)?;
        self.factors.fill(0.0);
        for (&t, &v) in st.target.iter().zip(&matrix.values) {
            self.factors[t] += v as f32;
        }
        // Pivot floors from the largest entry of each column of A.
        let p = &matrix.pattern;
        let col_max: Vec<f32> = (0..p.n)
            .map(|c| {
                matrix.values[p.col_ptr[c]..p.col_ptr[c + 1]]
                    .iter()
                    .fold(0.0f32, |a, &v| a.max(v.abs() as f32))
            })
            .collect();
        let floors: Vec<f32> = st
            .fwd
            .iter()
            .map(|&c| PIVOT_FLOOR * col_max[c].max(f32::MIN_POSITIVE))
            .collect();
        let split = self.split(st);
        let [sa, sb] = &mut self.scratch;
        // The two groups of subtrees (one thread each when split), then the
        // top.
        let (va, rest) = self.factors.split_at_mut(st.group_value(1));
        let vb = &mut rest[..st.group_value(2) - st.group_value(1)];
        let (pa, pb) = both(
            split,
            || factor_supernodes(st, va, 0, st.group(0), &floors, 1, sa),
            || factor_supernodes(st, vb, st.group_value(1), st.group(1), &floors, 1, sb),
        );
        let mut floored = pa + pb;
        floored += factor_supernodes(
            st,
            &mut self.factors,
            0,
            st.group(2),
            &floors,
            self.threads,
            sa,
        );
        self.floored_pivots += floored;
        self.factorized = true;
        Ok(())
    }

    fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolverError> {
        let st = match &self.structure {
            Some(st) if self.factorized => st,
            _ => return Err(LinearSolverError::NotAnalyzed),
        };
        let split = self.split(st);
        let f = &self.factors;
        for (yi, &k) in self.rhs.iter_mut().zip(&st.fwd) {
            *yi = rhs[k] as f32;
        }
        let (c1, c2) = (st.group_column(1), st.group_column(2));
        let (ya, rest) = self.rhs.split_at_mut(c1);
        let (yb, yt) = rest.split_at_mut(c2 - c1);
        let [ta, tb] = &mut self.top;
        let [ma, mb] = &mut self.tmp;
        for t in [&mut *ta, &mut *tb] {
            t.clear();
            t.resize(yt.len(), 0.0);
        }
        // L y = b: the subtree groups (at once when split), then the top.
        both(
            split,
            || forward(st, f, st.group(0), rows(ya, 0, &mut ta[..], c2), ma),
            || forward(st, f, st.group(1), rows(yb, c1, &mut tb[..], c2), mb),
        );
        for ((y, a), b) in yt.iter_mut().zip(ta.iter()).zip(tb.iter()) {
            *y -= a + b;
        }
        forward(st, f, st.group(2), rows(&mut *yt, c2, &mut [][..], c2), ma);
        // U x = y: the top, then the subtree groups.
        backward(st, f, st.group(2), rows(&mut *yt, c2, &[][..], c2), ma);
        let yt = &*yt;
        both(
            split,
            || backward(st, f, st.group(0), rows(ya, 0, yt, c2), ma),
            || backward(st, f, st.group(1), rows(yb, c1, yt, c2), mb),
        );
        for (&yi, &k) in self.rhs.iter().zip(&st.fwd) {
            rhs[k] = yi as f64;
        }
        Ok(())
    }
}
