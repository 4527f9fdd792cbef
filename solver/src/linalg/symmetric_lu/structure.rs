//! The symbolic side of [`super::SymmetricLu`]: faer's supernodal Cholesky
//! structure of the pattern, its supernodes renumbered into two groups of
//! whole subtrees (one per thread) followed by the supernodes above them,
//! and where every entry of A lands in the factor storage.

use super::super::{symbolic, CscPattern, LinearSolverError};
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::Side;
use std::ops::Range;
use std::sync::Arc;

/// The supernodal structure of one pattern and where A's entries go.
pub(super) struct Structure {
    pub pattern: Arc<CscPattern>,
    /// Permuted unknown i is unknown `fwd[i]` of A.
    pub fwd: Vec<usize>,
    /// Columns of supernode s: begin[s]..begin[s + 1].
    pub begin: Vec<usize>,
    /// Rows of supernode s below its diagonal block (permuted, ascending):
    /// rows[rows_ptr[s]..rows_ptr[s + 1]].
    pub rows_ptr: Vec<usize>,
    pub rows: Vec<usize>,
    /// Start of supernode s's L panel in the factor values; its U12^T
    /// panel follows it.
    pub val_ptr: Vec<usize>,
    /// Supernodes whose rows meet the columns of s (they update s):
    /// desc[desc_ptr[s]..desc_ptr[s + 1]], ascending.
    pub desc_ptr: Vec<usize>,
    pub desc: Vec<usize>,
    /// Entry k of A is added to factor value `target[k]`.
    pub target: Vec<usize>,
    /// Supernode boundaries of the groups: [0, a, b, ns]: supernodes 0..a
    /// and a..b are disjoint unions of subtrees (independent of each
    /// other), b..ns are above them. Columns and values follow the same
    /// order.
    pub groups: [usize; 4],
}

impl Structure {
    pub fn n(&self) -> usize {
        self.fwd.len()
    }

    pub fn n_supernodes(&self) -> usize {
        self.begin.len() - 1
    }

    /// (first column, columns k, rows below m) of supernode s.
    pub fn shape(&self, s: usize) -> (usize, usize, usize) {
        (
            self.begin[s],
            self.begin[s + 1] - self.begin[s],
            self.rows_ptr[s + 1] - self.rows_ptr[s],
        )
    }

    pub fn rows_of(&self, s: usize) -> &[usize] {
        &self.rows[self.rows_ptr[s]..self.rows_ptr[s + 1]]
    }

    pub fn descendants(&self, s: usize) -> &[usize] {
        &self.desc[self.desc_ptr[s]..self.desc_ptr[s + 1]]
    }

    /// Supernodes of group g (0, 1: the subtrees; 2: the top).
    pub fn group(&self, g: usize) -> Range<usize> {
        self.groups[g]..self.groups[g + 1]
    }

    /// First column of group g (g = 3: n).
    pub fn group_column(&self, g: usize) -> usize {
        self.begin[self.groups[g]]
    }

    /// First factor value of group g (g = 3: all values).
    pub fn group_value(&self, g: usize) -> usize {
        self.val_ptr[self.groups[g]]
    }

    pub fn len_values(&self) -> usize {
        self.val_ptr[self.n_supernodes()]
    }

    /// The structure of pattern `p` in the fill-reducing order `ordering`
    /// (new unknown i is unknown ordering[i]; faer may postorder it), split
    /// for `threads` threads; supernodes are cut
    /// where the order passes from one class of `classes` (per unknown of
    /// A, when given) to the next.
    pub fn analyze(
        p: &Arc<CscPattern>,
        ordering: &[usize],
        classes: Option<&[u8]>,
        threads: usize,
    ) -> Result<Self, LinearSolverError> {
        let mut sn = Supernodes::of(p, ordering)?;
        if let Some(classes) = classes {
            sn.cut_between_classes(classes);
        }
        let (order, groups) = if threads > 1 {
            sn.split_in_two()
        } else {
            let ns = sn.n_supernodes();
            ((0..ns).collect(), [0, ns, ns, ns])
        };
        sn.renumbered(&order).place(p, groups)
    }
}

/// Supernodes of faer's symbolic Cholesky factor, in some order.
struct Supernodes {
    fwd: Vec<usize>,
    begin: Vec<usize>,
    rows_ptr: Vec<usize>,
    rows: Vec<usize>,
}

impl Supernodes {
    fn n_supernodes(&self) -> usize {
        self.begin.len() - 1
    }

    fn rows_of(&self, s: usize) -> &[usize] {
        &self.rows[self.rows_ptr[s]..self.rows_ptr[s + 1]]
    }

    fn of(p: &CscPattern, fwd: &[usize]) -> Result<Self, LinearSolverError> {
        let n = p.n;
        let oom = LinearSolverError::OutOfMemory { n };
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        let mut inv = vec![0; n];
        for (k, &f) in fwd.iter().enumerate() {
            inv[f] = k;
        }
        let ord = SymmetricOrdering::Custom(PermRef::new_checked(fwd, &inv, n));
        let sym =
            factorize_symbolic_cholesky(symbolic(p), Side::Lower, ord, params).map_err(|_| oom)?;
        let fwd: Vec<usize> = match sym.perm() {
            Some(perm) => perm.arrays().0.to_vec(),
            None => (0..n).collect(),
        };
        let SymbolicCholeskyRaw::Supernodal(sn) = sym.raw() else {
            return Err(oom);
        };
        let ns = sn.n_supernodes();
        let mut begin = sn.supernode_begin().to_vec();
        begin.push(n);
        let rows_ptr = sn.col_ptr_for_row_idx().to_vec();
        let rows = sn.row_idx()[..rows_ptr[ns]].to_vec();
        Ok(Supernodes {
            fwd,
            begin,
            rows_ptr,
            rows,
        })
    }

    /// Cuts every supernode whose columns (in the factor's order) pass from
    /// one class to another at each such passage: faer's relaxed supernodes
    /// may merge the last supernode of one class with the first of the
    /// next, which would join subtrees that the order keeps apart. The
    /// upper piece of a cut supernode has the lower pieces' columns among
    /// its rows (their entries are dense in the merged supernode anyway).
    fn cut_between_classes(&mut self, classes: &[u8]) {
        let ns = self.n_supernodes();
        let mut begin = vec![0];
        let mut rows_ptr = vec![0];
        let mut rows = Vec::with_capacity(self.rows.len());
        for s in 0..ns {
            let (b, e) = (self.begin[s], self.begin[s + 1]);
            let mut cuts: Vec<usize> = (b + 1..e)
                .filter(|&c| classes[self.fwd[c]] != classes[self.fwd[c - 1]])
                .collect();
            cuts.push(e);
            for &end in &cuts {
                rows.extend(end..e);
                rows.extend_from_slice(self.rows_of(s));
                rows_ptr.push(rows.len());
                begin.push(end);
            }
        }
        self.begin = begin;
        self.rows_ptr = rows_ptr;
        self.rows = rows;
    }

    /// A new supernode order (`order[t]` = old supernode of new t) that
    /// puts two groups of whole subtrees of about equal size first and the
    /// supernodes above them last, and the group boundaries.
    ///
    /// Greedy: start from the roots; assign the current subtrees to two
    /// groups, largest first, each to the lighter group; while that is
    /// unbalanced, move the largest subtree's root to the top and its
    /// children into the pool. The split kept minimizes the larger group
    /// plus the top (the top runs on one thread at a time).
    fn split_in_two(&self) -> (Vec<usize>, [usize; 4]) {
        let ns = self.n_supernodes();
        let n = self.fwd.len();
        let mut super_of = vec![0; n];
        for s in 0..ns {
            super_of[self.begin[s]..self.begin[s + 1]].fill(s);
        }
        let mut children = vec![Vec::new(); ns];
        let mut roots = Vec::new();
        // Work of a subtree: the factor entries of its supernodes.
        let mut work = vec![0usize; ns];
        for s in 0..ns {
            let k = self.begin[s + 1] - self.begin[s];
            let m = self.rows_of(s).len();
            work[s] += k * k + 2 * k * m;
            match self.rows_of(s).first() {
                Some(&r) => {
                    let p = super_of[r];
                    work[p] += work[s];
                    children[p].push(s);
                }
                None => roots.push(s),
            }
        }
        let total: usize = roots.iter().map(|&r| work[r]).sum();
        let mut pool = roots;
        let mut top = Vec::new();
        let mut top_work = 0;
        // (cost, group roots a, group roots b, top supernodes)
        type Split = (usize, Vec<usize>, Vec<usize>, Vec<usize>);
        let mut best: Option<Split> = None;
        for _ in 0..256 {
            pool.sort_by_key(|&s| std::cmp::Reverse(work[s]));
            let (mut a, mut b) = (Vec::new(), Vec::new());
            let (mut wa, mut wb) = (0, 0);
            for &s in &pool {
                if wa <= wb {
                    a.push(s);
                    wa += work[s];
                } else {
                    b.push(s);
                    wb += work[s];
                }
            }
            let cost = wa.max(wb) + top_work;
            if best.as_ref().is_none_or(|b| cost < b.0) {
                best = Some((cost, a, b, top.clone()));
            }
            if wa.abs_diff(wb) * 50 < total || pool.is_empty() {
                break;
            }
            let r = pool.remove(0);
            top.push(r);
            let k = self.begin[r + 1] - self.begin[r];
            top_work += k * k + 2 * k * self.rows_of(r).len();
            pool.extend_from_slice(&children[r]);
        }
        let (_, a, b, top) = best.expect("at least one split is tried");
        // Whole subtrees under the group roots, each group ascending
        // (children before parents).
        let subtree = |roots: &[usize]| {
            let mut out = Vec::new();
            let mut stack = roots.to_vec();
            while let Some(s) = stack.pop() {
                out.push(s);
                stack.extend_from_slice(&children[s]);
            }
            out.sort_unstable();
            out
        };
        let (mut order, group_b) = (subtree(&a), subtree(&b));
        let na = order.len();
        order.extend(group_b);
        let nb = order.len();
        let mut top = top;
        top.sort_unstable();
        order.extend(top);
        debug_assert_eq!(order.len(), ns);
        (order, [0, na, nb, ns])
    }

    /// The same factor with supernodes (and their columns) in `order`.
    fn renumbered(&self, order: &[usize]) -> Supernodes {
        let n = self.fwd.len();
        let mut new_col = vec![0; n];
        let mut begin = vec![0];
        let mut fwd = Vec::with_capacity(n);
        for &s in order {
            for c in self.begin[s]..self.begin[s + 1] {
                new_col[c] = fwd.len();
                fwd.push(self.fwd[c]);
            }
            begin.push(fwd.len());
        }
        let mut rows_ptr = vec![0];
        let mut rows = Vec::with_capacity(self.rows.len());
        for &s in order {
            let start = rows.len();
            rows.extend(self.rows_of(s).iter().map(|&r| new_col[r]));
            rows[start..].sort_unstable();
            rows_ptr.push(rows.len());
        }
        Supernodes {
            fwd,
            begin,
            rows_ptr,
            rows,
        }
    }

    /// Factor storage, descendant lists and the destination of every entry
    /// of A.
    fn place(
        self,
        p: &Arc<CscPattern>,
        groups: [usize; 4],
    ) -> Result<Structure, LinearSolverError> {
        let n = p.n;
        let ns = self.n_supernodes();
        let mut super_of = vec![0; n];
        let mut val_ptr = Vec::with_capacity(ns + 1);
        let mut len = 0;
        for s in 0..ns {
            super_of[self.begin[s]..self.begin[s + 1]].fill(s);
            val_ptr.push(len);
            let (k, m) = (self.begin[s + 1] - self.begin[s], self.rows_of(s).len());
            len += (k + m) * k + m * k;
        }
        val_ptr.push(len);
        // Supernode d updates every supernode holding one of its rows (rows
        // ascend, so each such supernode is met in one run).
        let mut lists: Vec<Vec<usize>> = vec![Vec::new(); ns];
        for d in 0..ns {
            let mut last = usize::MAX;
            for &r in self.rows_of(d) {
                let s = super_of[r];
                if s != last {
                    lists[s].push(d);
                    last = s;
                }
            }
        }
        let mut desc_ptr = vec![0];
        let mut desc = Vec::new();
        for l in &lists {
            desc.extend_from_slice(l);
            desc_ptr.push(desc.len());
        }
        let mut inv = vec![0; n];
        for (i, &f) in self.fwd.iter().enumerate() {
            inv[f] = i;
        }
        let mut st = Structure {
            pattern: p.clone(),
            fwd: self.fwd,
            begin: self.begin,
            rows_ptr: self.rows_ptr,
            rows: self.rows,
            val_ptr,
            desc_ptr,
            desc,
            target: Vec::with_capacity(p.nnz()),
            groups,
        };
        let asymmetric = LinearSolverError::Singular {
            n,
            solver: "symmetric lu (pattern not structurally symmetric)",
        };
        // Entry (i, j) of the permuted matrix lives in the supernode of
        // min(i, j): in its L panel (its columns, and the diagonal block)
        // or in its U12^T panel.
        let mut target = Vec::with_capacity(p.nnz());
        for c in 0..n {
            for &r in &p.row_idx[p.col_ptr[c]..p.col_ptr[c + 1]] {
                let (i, j) = (inv[r], inv[c]);
                let s = super_of[i.min(j)];
                let (first, k, m) = st.shape(s);
                let base = st.val_ptr[s];
                let local = |x: usize| -> Option<usize> {
                    if x < first + k {
                        Some(x - first)
                    } else {
                        st.rows_of(s).binary_search(&x).ok().map(|t| k + t)
                    }
                };
                let t = if i >= j {
                    base + (j - first) * (k + m) + local(i).ok_or(asymmetric)?
                } else {
                    match local(j).ok_or(asymmetric)? {
                        col if col < k => base + col * (k + m) + (i - first),
                        row => base + (k + m) * k + (i - first) * m + (row - k),
                    }
                };
                target.push(t);
            }
        }
        st.target = target;
        Ok(st)
    }
}
