//! One-dimensional spacings for structured blocks: uniform, geometrically
//! graded from a first size `h0` to at most `h1`, and symmetric grading that is
//! finest at the middle. All lengths in mm; the returned points are either
//! absolute positions in [0, len] or fractions in [0, 1].

/// Points 0 = x_0 < x_1 < ... < x_k = `len`, element sizes growing
/// geometrically from about `h0` so that none exceeds `h1` (the fewest
/// elements that satisfy this). If `h1 <= h0` the spacing is uniform with
/// sizes at most `h1`.
pub(crate) fn graded(len: f64, h0: f64, h1: f64) -> Vec<f64> {
    assert!(
        len > 0.0 && h0 > 0.0 && h1 > 0.0,
        "graded({len}, {h0}, {h1})"
    );
    if h1 <= h0 * (1.0 + 1e-12) {
        let k = ((len / h1) - 1e-9).ceil().max(1.0) as usize;
        return uniform(len, k);
    }
    // Continuum estimate of the count for sizes h0 .. h1 over len.
    let estimate = len * (h1 / h0).ln() / (h1 - h0);
    let mut k = (estimate.floor() as usize).max(1);
    loop {
        let sizes: Vec<f64> = if k == 1 {
            vec![1.0]
        } else {
            let r = (h1 / h0).powf(1.0 / (k - 1) as f64);
            (0..k).map(|i| h0 * r.powi(i as i32)).collect()
        };
        let sum: f64 = sizes.iter().sum();
        let scale = len / sum;
        let largest = sizes.iter().cloned().fold(0.0, f64::max) * scale;
        if largest <= h1 * (1.0 + 1e-9) {
            let mut x = Vec::with_capacity(k + 1);
            let mut acc = 0.0;
            x.push(0.0);
            for h in &sizes[..k - 1] {
                acc += h * scale;
                x.push(acc);
            }
            x.push(len);
            return x;
        }
        k += 1;
    }
}

/// `k` equal intervals of [0, len].
pub(crate) fn uniform(len: f64, k: usize) -> Vec<f64> {
    (0..=k).map(|i| len * i as f64 / k as f64).collect()
}

/// Fractions in [-1, 1] for `k` intervals (k even, rounded up otherwise),
/// each half graded geometrically with ratio `ratio` from the middle out, so
/// the finest intervals are next to 0.
pub(crate) fn symmetric_graded(k: usize, ratio: f64) -> Vec<f64> {
    let half = k.div_ceil(2).max(1);
    let sizes: Vec<f64> = (0..half).map(|i| ratio.powi(i as i32)).collect();
    let sum: f64 = sizes.iter().sum();
    let mut right = vec![0.0];
    let mut acc = 0.0;
    for h in &sizes {
        acc += h / sum;
        right.push(acc);
    }
    *right.last_mut().unwrap() = 1.0;
    let mut out: Vec<f64> = right.iter().rev().map(|x| -x).collect();
    out.extend_from_slice(&right[1..]);
    out
}

/// Fractions in [0, 1] for `k` intervals growing with `ratio` from 0.
pub(crate) fn one_sided_graded(k: usize, ratio: f64) -> Vec<f64> {
    let sizes: Vec<f64> = (0..k.max(1)).map(|i| ratio.powi(i as i32)).collect();
    let sum: f64 = sizes.iter().sum();
    let mut out = vec![0.0];
    let mut acc = 0.0;
    for h in &sizes {
        acc += h / sum;
        out.push(acc);
    }
    *out.last_mut().unwrap() = 1.0;
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mesh_graded_sizes_grow_and_respect_the_cap() {
        let x = graded(9.0, 0.3, 1.0);
        let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
        // Sizes: exact end points (1e-12, rounding only), monotone, capped at h1.
        assert!(x[0] == 0.0 && (x.last().unwrap() - 9.0).abs() < 1e-12);
        assert!(h.windows(2).all(|w| w[1] >= w[0] - 1e-12));
        assert!(h.iter().all(|&v| v <= 1.0 + 1e-9));
        assert!(h[0] > 0.2 && h[0] < 0.31, "first size {}", h[0]);
        let u = graded(2.0, 0.5, 0.3);
        assert_eq!(u.len(), 8);
    }

    #[test]
    fn mesh_symmetric_grading_is_finest_in_the_middle() {
        let f = symmetric_graded(8, 1.2);
        assert_eq!(f.len(), 9);
        assert!((f[4]).abs() < 1e-15 && f[0] == -1.0 && f[8] == 1.0);
        assert!(f[5] - f[4] < f[8] - f[7]);
        let g = one_sided_graded(4, 1.5);
        assert!(g[1] - g[0] < g[4] - g[3]);
    }
}
