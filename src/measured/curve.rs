//! Preparing force curves for comparison (SPEC 1 and 8), the same way for
//! measured and simulated runs:
//!
//! - Origin alignment, the paper's: a straight line F_s = k (u - u0) is
//!   fitted to the initial rise (between RISE_LOW and RISE_HIGH of the
//!   peak shear force, before the peak; see [`fit_rise`]) and
//!   the displacement is shifted by u0, so the fit passes through zero. k
//!   (N/mm) is the small-u slope.
//! - Resampling onto a common grid u = 0, h, 2h, ...: the mean over the
//!   window of h around each grid point, of the samples in it (a measured
//!   curve) or of the piecewise-linear interpolant (a sparse simulated
//!   curve, fewer than DENSE_BOX samples in the window); grid points
//!   outside the samples are absent.
//! - Masking stick-slip jumps near the peak: a drop of the shear force
//!   between neighbouring samples larger than JUMP_NOISE times the noise
//!   (estimated from second differences) and JUMP_PEAK of the peak, where
//!   the force is above NEAR_PEAK of the peak, and after which the force
//!   regains RECOVERY of the drop (measured to the lowest force after it),
//!   is masked from the drop to the recovery. A drop without recovery is the snap, not
//!   stick-slip, and stays.

/// Window of the initial rise, as fractions of the peak shear force.
pub const RISE_LOW: f64 = 0.1;
pub const RISE_HIGH: f64 = 0.4;
/// Jump detection thresholds (see the module docs).
pub const JUMP_NOISE: f64 = 6.0;
pub const JUMP_PEAK: f64 = 0.03;
pub const NEAR_PEAK: f64 = 0.7;
pub const RECOVERY: f64 = 0.9;

/// Why a curve cannot be aligned.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CurveError {
    #[error("the shear force never rises above zero")]
    NoRise,
    #[error("the initial rise (10% to 40% of the peak) is not resolved: {0} samples in it")]
    ShortRise(usize),
}

/// The straight-line fit of the initial rise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RiseFit {
    /// Slope k (N/mm).
    pub slope: f64,
    /// Displacement where the fitted line crosses zero (mm).
    pub origin: f64,
    /// Samples in the fit.
    pub samples: usize,
    /// The window's shear forces (N): the rise between them was fitted.
    pub levels: (f64, f64),
}

/// Samples in the window from which the fit is the least-squares line of
/// the samples themselves (a measured curve); with fewer (a simulated
/// curve: an increment every 0.1 to 0.2 mm) it is the least-squares line
/// of the piecewise-linear curve between the window's crossings, so both
/// kinds of curve get the same estimator (measured: the line through the
/// samples and the line through the two crossings of a simulated curve
/// put the origin of a bending rise, l_x = 0.5, in different places).
pub const DENSE_RISE: usize = 20;
/// Points at which the piecewise-linear curve is sampled for its fit.
const CONTINUOUS_POINTS: usize = 101;

/// Moving average over 2k + 1 samples (fewer at the ends).
fn smooth(y: &[f64], k: usize) -> Vec<f64> {
    (0..y.len())
        .map(|i| {
            let (lo, hi) = (i.saturating_sub(k), (i + k + 1).min(y.len()));
            y[lo..hi].iter().sum::<f64>() / (hi - lo) as f64
        })
        .collect()
}

/// Fits the initial rise of `shear` against `u` (see the module docs).
///
/// The window is chosen on a moving average (over about 1% of the
/// samples), in displacement: from the last crossing of RISE_LOW of the
/// peak before the first crossing of RISE_HIGH, to that crossing. Choosing
/// it on the raw forces would bias the slope (selecting on the noisy
/// variable truncates its noise). With at least [`DENSE_RISE`] samples in
/// it the line is a least-squares fit of the raw samples; with fewer (a
/// sparse, noiseless simulated curve) it is the least-squares line of the
/// piecewise-linear curve between the window's two crossings.
pub fn fit_rise(u: &[f64], shear: &[f64]) -> Result<RiseFit, CurveError> {
    fit_rise_between(u, shear, None)
}

/// [`fit_rise`] with the window given as shear forces `(low, high)` (N),
/// for a simulated curve compared with a measured one: both are then
/// aligned on the same stretch of force. None, or a `high` above this
/// curve's peak: RISE_LOW and RISE_HIGH of its own peak.
pub fn fit_rise_between(
    u: &[f64],
    shear: &[f64],
    levels: Option<(f64, f64)>,
) -> Result<RiseFit, CurveError> {
    let smooth = smooth(shear, shear.len() / 200);
    let (k_peak, peak) = smooth
        .iter()
        .copied()
        .enumerate()
        .fold((0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a });
    if peak <= 0.0 {
        return Err(CurveError::NoRise);
    }
    let (low, high) = match levels {
        Some((low, high)) if high < peak && low > 0.0 && low < high => (low, high),
        _ => (RISE_LOW * peak, RISE_HIGH * peak),
    };
    let end = (0..=k_peak).find(|&i| smooth[i] >= high).unwrap_or(k_peak);
    let start = (0..end)
        .rev()
        .find(|&i| smooth[i] < low)
        .map_or(0, |i| i + 1);
    let idx: Vec<usize> = (start..end).collect();
    if idx.len() >= DENSE_RISE {
        let points: Vec<(f64, f64)> = idx.iter().map(|&i| (u[i], shear[i])).collect();
        let (slope, origin) = line(&points).ok_or(CurveError::NoRise)?;
        return Ok(RiseFit {
            slope,
            origin,
            samples: idx.len(),
            levels: (low, high),
        });
    }
    if start == 0 || end <= start.saturating_sub(1) {
        return Err(CurveError::ShortRise(idx.len()));
    }
    // Crossings by linear interpolation between neighbouring samples.
    let cross = |i: usize, level: f64| {
        let (a, b) = (smooth[i - 1], smooth[i]);
        u[i - 1] + (level - a) / (b - a) * (u[i] - u[i - 1])
    };
    let (u_low, u_high) = (cross(start, low), cross(end, high));
    if u_high.is_nan() || u_high <= u_low {
        return Err(CurveError::ShortRise(idx.len()));
    }
    // The piecewise-linear curve between the crossings, sampled evenly.
    let points: Vec<(f64, f64)> = (0..CONTINUOUS_POINTS)
        .map(|j| {
            let x = u_low + (u_high - u_low) * j as f64 / (CONTINUOUS_POINTS - 1) as f64;
            (x, interpolate(u, &smooth, x))
        })
        .collect();
    let (slope, origin) = line(&points).ok_or(CurveError::ShortRise(idx.len()))?;
    Ok(RiseFit {
        slope,
        origin,
        samples: idx.len(),
        levels: (low, high),
    })
}

/// The piecewise-linear curve through (x, y) (x non-decreasing, at least
/// two points) at `at`, held at the end values outside; at a repeated x the
/// first of its samples.
fn interpolate(x: &[f64], y: &[f64], at: f64) -> f64 {
    let i = x.partition_point(|&v| v < at).clamp(1, x.len() - 1);
    let f = if x[i] > x[i - 1] {
        ((at - x[i - 1]) / (x[i] - x[i - 1])).clamp(0.0, 1.0)
    } else {
        1.0
    };
    y[i - 1] + f * (y[i] - y[i - 1])
}

/// Least-squares line through `points`: (slope, zero crossing); None
/// unless the slope is positive.
fn line(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p.0 / n, a.1 + p.1 / n));
    let (sxy, sxx) = points.iter().fold((0.0, 0.0), |a, p| {
        (a.0 + (p.0 - mx) * (p.1 - my), a.1 + (p.0 - mx).powi(2))
    });
    let slope = sxy / sxx;
    (slope > 0.0).then_some((slope, mx - my / slope))
}

/// Resamples `y(x)` (x non-decreasing) at `grid`; None outside the data.
pub fn resample(x: &[f64], y: &[f64], grid: &[f64]) -> Vec<Option<f64>> {
    let h = if grid.len() > 1 {
        grid[1] - grid[0]
    } else {
        f64::INFINITY
    };
    grid.iter()
        .map(|&g| {
            if x.is_empty() || g < x[0] || g > x[x.len() - 1] {
                return None;
            }
            let (a, b) = (g - 0.5 * h, g + 0.5 * h);
            let lo = x.partition_point(|&v| v < a);
            let hi = x.partition_point(|&v| v <= b);
            if hi - lo >= DENSE_BOX || x.len() == 1 {
                return Some(y[lo..hi].iter().sum::<f64>() / (hi - lo).max(1) as f64);
            }
            // A sparse curve (a simulation's increments): the mean of its
            // piecewise-linear interpolant over the same window, not the
            // one or two samples in it (those sit up to h/2 from g: a bias
            // of slope x h/2, 4% of the force on a 0.2 mm grid).
            let (a, b) = (a.max(x[0]), b.min(x[x.len() - 1]));
            let n = BOX_POINTS;
            let sum: f64 = (0..n)
                .map(|j| interpolate(x, y, a + (b - a) * (j as f64 + 0.5) / n as f64))
                .sum();
            Some(sum / n as f64)
        })
        .collect()
}

/// Samples within a grid point's window from which resampling takes their
/// mean (a measured curve); fewer: the interpolant's mean.
const DENSE_BOX: usize = 5;
/// Midpoints at which a sparse curve's interpolant is averaged.
const BOX_POINTS: usize = 20;

/// Noise level of `y`: 1.4826 median |second difference| / sqrt(6) (for
/// white noise of standard deviation s the second difference has 6 s^2).
pub fn noise_level(y: &[f64]) -> f64 {
    if y.len() < 3 {
        return 0.0;
    }
    let mut d: Vec<f64> = y
        .windows(3)
        .map(|w| (w[2] - 2.0 * w[1] + w[0]).abs())
        .collect();
    d.sort_by(f64::total_cmp);
    1.4826 * d[d.len() / 2] / 6f64.sqrt()
}

/// Displacement intervals [from, to] of stick-slip jumps (module docs).
pub fn stick_slip_jumps(u: &[f64], shear: &[f64]) -> Vec<(f64, f64)> {
    let peak = shear.iter().copied().fold(f64::MIN, f64::max);
    if peak <= 0.0 {
        return Vec::new();
    }
    let threshold = (JUMP_NOISE * noise_level(shear)).max(JUMP_PEAK * peak);
    let mut out: Vec<(f64, f64)> = Vec::new();
    let mut i = 1;
    while i < shear.len() {
        let before = shear[i - 1];
        if before >= NEAR_PEAK * peak && before - shear[i] > threshold {
            // Recovered once the force has regained RECOVERY of the drop
            // (measured to the lowest force after it).
            let mut low = shear[i];
            let recovered = (i..shear.len()).find(|&j| {
                low = low.min(shear[j]);
                shear[j] >= before - (1.0 - RECOVERY) * (before - low)
            });
            if let Some(j) = recovered {
                out.push((u[i - 1], u[j]));
                i = j;
                continue;
            }
        }
        i += 1;
    }
    out
}

/// A curve ready for comparison: aligned and resampled, with its mask.
#[derive(Clone, Debug, PartialEq)]
pub struct PreparedCurve {
    pub fit: RiseFit,
    /// Shear and normal force on the grid (None outside the data).
    pub shear: Vec<Option<f64>>,
    pub normal: Vec<Option<f64>>,
    /// Grid points inside a stick-slip jump (excluded from residuals).
    pub masked: Vec<bool>,
    /// The jumps found, in aligned displacement.
    pub jumps: Vec<(f64, f64)>,
}

/// Aligns `(u, shear, normal)` by its rise fit, resamples it onto `grid`
/// and masks its stick-slip jumps.
pub fn prepare(
    u: &[f64],
    shear: &[f64],
    normal: &[f64],
    grid: &[f64],
) -> Result<PreparedCurve, CurveError> {
    prepare_between(u, shear, normal, grid, None)
}

/// [`prepare`] with the rise window given as shear forces (see
/// [`fit_rise_between`]).
pub fn prepare_between(
    u: &[f64],
    shear: &[f64],
    normal: &[f64],
    grid: &[f64],
    levels: Option<(f64, f64)>,
) -> Result<PreparedCurve, CurveError> {
    let fit = fit_rise_between(u, shear, levels)?;
    let aligned: Vec<f64> = u.iter().map(|v| v - fit.origin).collect();
    let jumps = stick_slip_jumps(&aligned, shear);
    let masked = grid
        .iter()
        .map(|g| jumps.iter().any(|&(a, b)| *g >= a && *g <= b))
        .collect();
    Ok(PreparedCurve {
        fit,
        shear: resample(&aligned, shear, grid),
        normal: resample(&aligned, normal, grid),
        masked,
        jumps,
    })
}

/// The grid 0, h, 2h, ... up to `end`.
pub fn grid(h: f64, end: f64) -> Vec<f64> {
    let n = (end / h).floor().max(0.0) as usize;
    (0..=n).map(|i| i as f64 * h).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic pseudo-noise in [-1, 1].
    fn wiggle(i: usize) -> f64 {
        ((i as f64 * 12.9898).sin() * 43758.5453).rem_euclid(1.0) * 2.0 - 1.0
    }

    /// A rise k (u - u0) that bends over to a plateau after u0 + 2.
    fn curve(u0: f64, n: usize, noise: f64) -> (Vec<f64>, Vec<f64>) {
        let u: Vec<f64> = (0..n).map(|i| 0.05 * i as f64).collect();
        let f = u
            .iter()
            .enumerate()
            .map(|(i, &v)| {
                let s = (v - u0).max(0.0);
                0.2 * s.min(2.0) + 0.02 * (s - 2.0).max(0.0) + noise * wiggle(i)
            })
            .collect();
        (u, f)
    }

    // The rise of a noiseless ramp is linear: slope and origin exact to
    // round-off; with noise of 1% of the peak (16 samples), within 3%.
    #[test]
    fn rise_fit_finds_slope_and_origin() {
        let (u, f) = curve(1.3, 200, 0.0);
        let fit = fit_rise(&u, &f).unwrap();
        assert!((fit.slope - 0.2).abs() < 1e-12 && (fit.origin - 1.3).abs() < 1e-12);
        let (u, f) = curve(1.3, 200, 0.0045);
        let fit = fit_rise(&u, &f).unwrap();
        assert!((fit.slope / 0.2 - 1.0).abs() < 0.03, "{fit:?}");
        assert!((fit.origin - 1.3).abs() < 0.03, "{fit:?}");
        assert_eq!(fit_rise(&u, &vec![-1.0; u.len()]), Err(CurveError::NoRise));
    }

    // Each grid point gets the mean over its window of width h: of the
    // samples for dense data, of the piecewise-linear interpolant for sparse
    // data (not the one sample that happens to fall in the window).
    #[test]
    fn resampling_averages_samples_or_the_interpolant() {
        // Dense: 21 samples of 2x + 1 on [0, 1]; window [0.25, 0.75] holds 11.
        let x: Vec<f64> = (0..=20).map(|i| 0.05 * i as f64).collect();
        let y: Vec<f64> = x.iter().map(|v| 2.0 * v + 1.0).collect();
        let r = resample(&x, &y, &grid(0.5, 1.0));
        assert!((r[1].unwrap() - 2.0).abs() < 1e-12, "{r:?}");
        // Sparse: y = x on [0, 1], 1 + 3 (x - 1) on [1, 2]. At 1.0 the window
        // [0.75, 1.25] averages 0.875 and 1.375: 1.125 (the sample alone
        // would give 1.0); at 0 it is clipped to [0, 0.25]: 0.125; beyond
        // the data: absent.
        let (x, y) = ([0.0, 1.0, 2.0], [0.0, 1.0, 4.0]);
        let r = resample(&x, &y, &grid(0.5, 2.5));
        assert!((r[2].unwrap() - 1.125).abs() < 1e-12, "{r:?}");
        assert!((r[0].unwrap() - 0.125).abs() < 1e-12, "{r:?}");
        assert_eq!(r[5], None);
    }

    // A 10% drop near the peak that recovers is masked; the snap (a drop that
    // never recovers) and noise are not.
    #[test]
    fn stick_slip_jumps_are_masked_and_the_snap_is_not() {
        let (u, mut f) = curve(0.5, 120, 0.002);
        f[100] -= 0.04;
        f[101] -= 0.02;
        let n = f.len();
        f.extend((0..20).map(|i| 0.45 * (1.0 - i as f64 / 20.0)));
        let u: Vec<f64> = u
            .into_iter()
            .chain((0..20).map(|i| 6.0 + 0.05 * i as f64))
            .collect();
        let jumps = stick_slip_jumps(&u, &f);
        assert_eq!(jumps.len(), 1, "{jumps:?}");
        assert_eq!(jumps[0].0, u[99]);
        assert!(jumps[0].1 >= u[101] && jumps[0].1 < u[n]);
        let g = grid(0.05, 6.5);
        let p = prepare(&u, &f, &f, &g).unwrap();
        assert!(p.masked.iter().filter(|&&m| m).count() >= 2);
        assert!((p.fit.origin - 0.5).abs() < 0.02, "{:?}", p.fit);
    }
}
