//! The numeric factorization of [`super::SymmetricLu`]: left-looking
//! supernodal LU without row exchanges, and its dense kernels.

use super::super::par;
use super::structure::Structure;
use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve::solve_unit_lower_triangular_in_place;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, MatMut, MatRef, Par};
use std::ops::Range;

/// Column block of the dense panel factorization.
const BLOCK: usize = 32;

/// Dense operations below this many multiply-adds run on one thread.
const PARALLEL_FLOPS: usize = 1 << 21;

/// Per-thread scratch of the factorization.
#[derive(Default)]
pub(super) struct Scratch {
    /// Per permuted row of the current supernode: its row in the panel.
    local: Vec<usize>,
    work: Vec<f32>,
    map: Vec<usize>,
}

/// Factors supernodes `supers` whose values (and those of all their
/// descendants) lie in `values`, which starts at factor value `base`.
/// Returns the number of floored pivots.
pub(super) fn factor_supernodes(
    st: &Structure,
    values: &mut [f32],
    base: usize,
    supers: Range<usize>,
    floors: &[f32],
    threads: usize,
    scratch: &mut Scratch,
) -> usize {
    scratch.local.resize(st.n(), 0);
    let mut floored = 0;
    for s in supers {
        update_from_descendants(st, values, base, s, threads, scratch);
        let (first, k, m) = st.shape(s);
        let start = st.val_ptr[s] - base;
        let (panel, ut) = values[start..start + (k + m) * k + m * k].split_at_mut((k + m) * k);
        let par = par_for(threads, k * k * (k + m));
        floored += factor_panel(panel, k + m, k, &floors[first..first + k], par);
        // U12 = L11^-1 A12, held transposed.
        let l11 = MatRef::from_column_major_slice(panel, k + m, k).submatrix(0, 0, k, k);
        let u12t = MatMut::from_column_major_slice_mut(ut, m, k);
        solve_unit_lower_triangular_in_place(l11, u12t.transpose_mut(), par);
    }
    floored
}

/// Subtracts from supernode s's panels the products of the supernodes
/// below it: for descendant d with rows `mid` in s's columns and `bot`
/// below them, L[mid + bot, mid] -= L_d[mid + bot] U_d[mid]^T and
/// U12^T[bot, mid] -= U_d^T[bot] L_d[mid]^T.
fn update_from_descendants(
    st: &Structure,
    values: &mut [f32],
    base: usize,
    s: usize,
    threads: usize,
    scratch: &mut Scratch,
) {
    let (first, k, m) = st.shape(s);
    for (t, &r) in st.rows_of(s).iter().enumerate() {
        scratch.local[r] = t;
    }
    let (head, tail) = values.split_at_mut(st.val_ptr[s] - base);
    let (panel, ut) = tail[..(k + m) * k + m * k].split_at_mut((k + m) * k);
    for &d in st.descendants(s) {
        let (_, kd, md) = st.shape(d);
        let d_rows = st.rows_of(d);
        let a = d_rows.partition_point(|&r| r < first);
        let b = a + d_rows[a..].partition_point(|&r| r < first + k);
        let start = st.val_ptr[d] - base;
        let ld = MatRef::from_column_major_slice(&head[start..start + (kd + md) * kd], kd + md, kd)
            .subrows(kd, md);
        let udt = MatRef::from_column_major_slice(
            &head[start + (kd + md) * kd..start + (kd + md) * kd + md * kd],
            md,
            kd,
        );
        let (rows, cols) = (md - a, b - a);
        // L update: rows a.. of d against its U rows a..b.
        scratch.work.clear();
        scratch.work.resize(rows * cols, 0.0);
        matmul(
            MatMut::from_column_major_slice_mut(&mut scratch.work, rows, cols),
            Accum::Replace,
            ld.subrows(a, rows),
            udt.subrows(a, cols).transpose(),
            1.0f32,
            par_for(threads, rows * cols * kd),
        );
        let local = &scratch.local;
        scratch.map.clear();
        scratch.map.extend(d_rows[a..].iter().map(|&r| {
            if r < first + k {
                r - first
            } else {
                k + local[r]
            }
        }));
        for (jc, &cj) in scratch.map[..cols].iter().enumerate() {
            let dst = &mut panel[cj * (k + m)..(cj + 1) * (k + m)];
            let src = &scratch.work[jc * rows..(jc + 1) * rows];
            for (&ri, &v) in scratch.map.iter().zip(src) {
                dst[ri] -= v;
            }
        }
        // U update: U^T rows b.. of d against its L rows a..b.
        let below = md - b;
        if below == 0 {
            continue;
        }
        scratch.work.clear();
        scratch.work.resize(below * cols, 0.0);
        matmul(
            MatMut::from_column_major_slice_mut(&mut scratch.work, below, cols),
            Accum::Replace,
            udt.subrows(b, below),
            ld.subrows(a, cols).transpose(),
            1.0f32,
            par_for(threads, below * cols * kd),
        );
        for (jc, &cj) in scratch.map[..cols].iter().enumerate() {
            let dst = &mut ut[cj * m..(cj + 1) * m];
            let src = &scratch.work[jc * below..(jc + 1) * below];
            for (&ri, &v) in scratch.map[cols..].iter().zip(src) {
                dst[ri - k] -= v;
            }
        }
    }
}

/// Parallelism for a dense operation of `flops` multiply-adds.
fn par_for(threads: usize, flops: usize) -> Par {
    if flops >= PARALLEL_FLOPS {
        par(threads)
    } else {
        Par::Seq
    }
}

/// LU without row exchanges of the leading k columns of a column-major
/// panel with `rows` >= k rows: on return the top k x k block holds L11
/// (unit, strictly below the diagonal) and U11, the rows below L21. Pivots
/// of magnitude below `floors[j]` are replaced by it (sign kept); returns
/// how many.
pub(super) fn factor_panel(
    a: &mut [f32],
    rows: usize,
    k: usize,
    floors: &[f32],
    par: Par,
) -> usize {
    let mut floored = 0;
    let mut j0 = 0;
    while j0 < k {
        let nb = BLOCK.min(k - j0);
        // Unblocked on columns j0..j0 + nb (all rows below the diagonal).
        for j in j0..j0 + nb {
            let (left, right) = a.split_at_mut((j + 1) * rows);
            let col = &mut left[j * rows..];
            let mut p = col[j];
            if p.abs() < floors[j] {
                p = if p < 0.0 { -floors[j] } else { floors[j] };
                col[j] = p;
                floored += 1;
            }
            let inv = 1.0 / p;
            col[j + 1..].iter_mut().for_each(|v| *v *= inv);
            for c in j + 1..j0 + nb {
                let dst = &mut right[(c - j - 1) * rows..(c - j) * rows];
                let u = dst[j];
                if u != 0.0 {
                    for (x, &l) in dst[j + 1..].iter_mut().zip(&col[j + 1..]) {
                        *x -= l * u;
                    }
                }
            }
        }
        let rest = k - j0 - nb;
        if rest > 0 {
            let m = MatMut::from_column_major_slice_mut(a, rows, k);
            let (left, right) = m.split_at_col_mut(j0 + nb);
            let left = left.rb();
            let lbb = left.submatrix(j0, j0, nb, nb);
            let (top, bottom) = right.split_at_row_mut(j0 + nb);
            let mut urow = top.subrows_mut(j0, nb);
            solve_unit_lower_triangular_in_place(lbb, urow.rb_mut(), par);
            matmul(
                bottom,
                Accum::Add,
                left.submatrix(j0 + nb, j0, rows - j0 - nb, nb),
                urow.rb(),
                -1.0f32,
                par,
            );
        }
        j0 += nb;
    }
    floored
}
