//! The triangular solves of [`super::SymmetricLu`], supernode by
//! supernode, on the vector in the factor's order.
//!
//! A run of supernodes owns a slice of that vector (its columns, and the
//! rows of its supernodes that fall in the same slice); rows beyond it lie
//! in the top group, held in `top`. The two subtree groups so run on two
//! threads: forward, each collects what it subtracts from the top rows in
//! a vector of its own; backward, both read the solved top rows.

use super::structure::Structure;
use std::ops::Range;

/// The rows of one run: its own slice (from column `start`) and the top
/// group's (from column `top_start`).
pub(super) struct Rows<'a, T> {
    pub own: &'a mut [f32],
    pub start: usize,
    pub top: T,
    pub top_start: usize,
}

/// Forward substitution L y = b over `supers`; the products of rows past
/// `rows.own` are added to `rows.top` (the caller subtracts them).
pub(super) fn forward(
    st: &Structure,
    f: &[f32],
    supers: Range<usize>,
    rows: Rows<&mut [f32]>,
    tmp: &mut Vec<f32>,
) {
    let end = rows.start + rows.own.len();
    for s in supers {
        let (first, k, m) = st.shape(s);
        let panel = &f[st.val_ptr[s]..st.val_ptr[s] + (k + m) * k];
        let (lo, hi) = rows.own.split_at_mut(first + k - rows.start);
        let ys = &mut lo[first - rows.start..];
        for c in 0..k {
            let yc = ys[c];
            let col = &panel[c * (k + m)..(c + 1) * (k + m)];
            for (yr, &l) in ys[c + 1..].iter_mut().zip(&col[c + 1..k]) {
                *yr -= l * yc;
            }
        }
        if m == 0 {
            continue;
        }
        tmp.clear();
        tmp.resize(m, 0.0);
        for (c, &yc) in ys.iter().enumerate() {
            let col = &panel[c * (k + m) + k..(c + 1) * (k + m)];
            tmp.iter_mut().zip(col).for_each(|(t, &l)| *t += l * yc);
        }
        for (&r, &t) in st.rows_of(s).iter().zip(tmp.iter()) {
            if r < end {
                hi[r - first - k] -= t;
            } else {
                rows.top[r - rows.top_start] += t;
            }
        }
    }
}

/// Back substitution U x = y over `supers`, in reverse; rows past
/// `rows.own` are read from `rows.top`.
pub(super) fn backward(
    st: &Structure,
    f: &[f32],
    supers: Range<usize>,
    rows: Rows<&[f32]>,
    tmp: &mut Vec<f32>,
) {
    let end = rows.start + rows.own.len();
    for s in supers.rev() {
        let (first, k, m) = st.shape(s);
        let base = st.val_ptr[s];
        let panel = &f[base..base + (k + m) * k];
        let ut = &f[base + (k + m) * k..base + (k + m) * k + m * k];
        let (lo, hi) = rows.own.split_at_mut(first + k - rows.start);
        let ys = &mut lo[first - rows.start..];
        if m > 0 {
            tmp.clear();
            tmp.extend(st.rows_of(s).iter().map(|&r| {
                if r < end {
                    hi[r - first - k]
                } else {
                    rows.top[r - rows.top_start]
                }
            }));
            for (c, yc) in ys.iter_mut().enumerate() {
                *yc -= dot(&ut[c * m..(c + 1) * m], tmp);
            }
        }
        for c in (0..k).rev() {
            let col = &panel[c * (k + m)..c * (k + m) + k];
            ys[c] /= col[c];
            let yc = ys[c];
            for (yr, &u) in ys[..c].iter_mut().zip(&col[..c]) {
                *yr -= u * yc;
            }
        }
    }
}

/// Dot product in eight lanes (the compiler does not reorder a float sum).
fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0.0f32; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for l in 0..8 {
            acc[l] += x[l] * y[l];
        }
    }
    let tail: f32 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    acc.iter().sum::<f32>() + tail
}
