//! The reported parameters and their 95% intervals: a joint fit of mu, the
//! effect's parameter p and G on a fitted surface, with profile-likelihood
//! intervals.
//!
//! G: the surface's nodes are scaled by the G of the small-u slopes at
//! l_x = 1 (see [`super::surface`]), which is what the evidence and the
//! ranking use. The reported values refit G with the other parameters as
//! one force scale lambda over every point (forces scale exactly with G at
//! fixed W / G and tau0 / G): two or three slopes determine G to about 1%,
//! and mu and W trade against that error (measured on surrogate data: G
//! 0.8% high put mu at 0.3979 and W at 1.047 for 0.4 and 1.0, outside
//! intervals that held G fixed; the joint fit gives 0.4002 and 0.996).
//!
//! Intervals: where a parameter's profile (the sum of squares minimised
//! over the other parameters) lies within `chi2(1, 0.95) sigma_eff^2` of
//! the optimum, with sigma^2 = SSE / (n - k - runs) per grid point (each
//! run's origin shift is fitted too) and
//! sigma_eff^2 = sigma^2 (1 + rho) / (1 - rho), rho the lag-1
//! autocorrelation of the residuals along the curves. Residuals along a
//! curve are strongly correlated (what the fit leaves is mostly the model's
//! smooth misfit, and each grid point averages many raw samples' noise),
//! so the points are not independent: (1 + rho) / (1 - rho) is the
//! variance inflation of an AR(1) series. Treating the points as
//! independent gave intervals that missed the truth by several widths
//! (measured: mu 0.4042 +- 0.0027 on null data made with mu = 0.4).
//!
//! Why not a bootstrap: over runs there are only 3 to 9 of them (four runs
//! have 35 distinct resamples, too few for percentiles), and over points it
//! assumes the independence the residuals lack. The profile uses every
//! point and follows a skewed misfit (the interval need not be symmetric).
//!
//! Identifiability: an interval that reaches an end of the simulated range
//! is open there (the bound lies beyond what was simulated, and the range's
//! end is reported); a parameter whose interval is open at both ends is not
//! identifiable from these data.

use super::observed::Observed;
use super::surface::{
    free_scale_sse, misfits, residual_series, scaled_sse, BoxSearch, Prediction, Surface,
};
use serde::Serialize;

/// chi-squared quantile of one degree of freedom at 0.95.
const CHI2_1_95: f64 = 3.841_458_820_694_124;

/// Largest residual correlation used: at 0.99 the inflation is 199, and a
/// fit whose residuals are closer to a constant than that says nothing
/// about its parameters.
const MAX_CORRELATION: f64 = 0.99;

/// Range of the force scale lambda searched for G's interval.
const LAMBDA_RANGE: (f64, f64) = (0.5, 2.0);

/// A 95% interval, and whether each end is the simulated range's.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Interval {
    pub lower: f64,
    pub upper: f64,
    /// The lower (upper) end is the end of the searched range: the true
    /// bound lies beyond it.
    pub lower_open: bool,
    pub upper_open: bool,
}

impl Interval {
    /// Not identifiable: open at both ends.
    pub fn identifiable(&self) -> bool {
        !(self.lower_open && self.upper_open)
    }

    /// The interval of `factor` times the parameter.
    pub fn scaled(self, factor: f64) -> Interval {
        Interval {
            lower: factor * self.lower,
            upper: factor * self.upper,
            ..self
        }
    }

    /// Whether `v` is consistent with the interval: inside it, or beyond
    /// an open end.
    pub fn admits(&self, v: f64) -> bool {
        (self.lower <= v || self.lower_open) && (v <= self.upper || self.upper_open)
    }
}

/// The joint fit of (mu, p, lambda) on a surface, with its intervals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointFit {
    pub mu: f64,
    /// The effect's parameter on the surface's nodes (at G_ref).
    pub p: f64,
    /// The force scale over the surface's own (its nodes' G from the
    /// slopes), and G / G_ref: lambda times the surface's scale at (mu, p).
    pub lambda: f64,
    pub scale: f64,
    pub mu_interval: Interval,
    /// None for a surface with one p node (the baseline, a switch).
    pub p_interval: Option<Interval>,
    /// Of G / G_ref.
    pub scale_interval: Interval,
    /// Lag-1 autocorrelation of the residuals at the optimum (clamped to
    /// [0, MAX_CORRELATION]) and the variance inflation it implies.
    pub correlation: f64,
    pub inflation: f64,
}

impl JointFit {
    /// How far (mu, p, scale) moved from this fit to `next`.
    pub fn steps_to(&self, next: &JointFit) -> [f64; 3] {
        [
            (next.mu - self.mu).abs(),
            (next.p - self.p).abs(),
            (next.scale - self.scale).abs(),
        ]
    }

    /// Half the widths of the intervals of (mu, p, scale); 0 for no p.
    pub fn half_widths(&self) -> [f64; 3] {
        let half = |i: &Interval| 0.5 * (i.upper - i.lower);
        [
            half(&self.mu_interval),
            self.p_interval.as_ref().map_or(0.0, half),
            half(&self.scale_interval),
        ]
    }

    /// The intervals widened on both sides by `by` (of mu, p, scale): the
    /// surface's error the last refinement removed, kept as the bound of
    /// what the next would (the refinements converge, each moving the
    /// values less than the one before).
    pub fn widened(mut self, by: [f64; 3]) -> JointFit {
        let widen = |i: Interval, d: f64| Interval {
            lower: i.lower - d,
            upper: i.upper + d,
            ..i
        };
        self.mu_interval = widen(self.mu_interval, by[0]);
        self.p_interval = self.p_interval.map(|i| widen(i, by[1]));
        self.scale_interval = widen(self.scale_interval, by[2]);
        self
    }
}

/// Pooled lag-1 autocorrelation of residual series: sum of r_i r_(i+1)
/// over sum of r_i^2, over consecutive points that both exist. Not
/// centred: a residual that keeps its sign along a curve is the
/// correlation this measures.
pub fn lag1_correlation<'a>(series: impl IntoIterator<Item = &'a [Option<f64>]>) -> f64 {
    let (mut cross, mut square) = (0.0, 0.0);
    for s in series {
        for w in s.windows(2) {
            if let (Some(a), Some(b)) = (w[0], w[1]) {
                cross += a * b;
                square += 0.5 * (a * a + b * b);
            }
        }
    }
    if square > 0.0 {
        cross / square
    } else {
        0.0
    }
}

/// The minimiser of `f` over [a, b] and its value: a grid of 20 steps,
/// then six halvings of the step around the best point (to 1/1280 of the
/// range). The profiles evaluate the surface through this some ten
/// thousand times per fit, so it is kept short.
fn argmin(f: impl Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    if b <= a {
        return (a, f(a));
    }
    let n = 20;
    let mut h = (b - a) / n as f64;
    let (mut x, mut best) = (a, f64::INFINITY);
    for i in 0..=n {
        let t = a + h * i as f64;
        let v = f(t);
        if v < best {
            (x, best) = (t, v);
        }
    }
    for _ in 0..6 {
        h *= 0.5;
        let centre = x;
        for d in [-1.0, 1.0] {
            let t = (centre + d * h).clamp(a, b);
            let v = f(t);
            if v < best {
                (x, best) = (t, v);
            }
        }
    }
    (x, best)
}

/// The interval of {x in [lo, hi] : excess(x) <= bound} around `x0`, where
/// excess(x0) = 0: a scan of 10 steps outwards on each side, then 30
/// bisections of the first step that crosses the bound (the profiles are
/// single-valleyed near their optimum).
fn interval_of(excess: impl Fn(f64) -> f64, x0: f64, (lo, hi): (f64, f64), bound: f64) -> Interval {
    let side = |end: f64| -> (f64, bool) {
        let steps = 10;
        let h = (end - x0) / steps as f64;
        if h == 0.0 {
            return (end, true);
        }
        let mut inside = x0;
        for i in 1..=steps {
            let x = if i == steps { end } else { x0 + h * i as f64 };
            if excess(x) > bound {
                let mut outside = x;
                for _ in 0..30 {
                    let mid = 0.5 * (inside + outside);
                    if excess(mid) > bound {
                        outside = mid;
                    } else {
                        inside = mid;
                    }
                }
                return (0.5 * (inside + outside), false);
            }
            inside = x;
        }
        (end, true)
    };
    let ((lower, lower_open), (upper, upper_open)) = (side(lo), side(hi));
    Interval {
        lower,
        upper,
        lower_open,
        upper_open,
    }
}

/// `pred` plus `correction` point by point (None where either is).
fn corrected(pred: Prediction, correction: &Prediction) -> Prediction {
    let add = |a: Vec<Option<f64>>, b: &[Option<f64>]| -> Vec<Option<f64>> {
        a.into_iter()
            .zip(b)
            .map(|(x, y)| Some(x? + (*y)?))
            .collect()
    };
    pred.into_iter()
        .zip(correction)
        .map(|((sh, no), (csh, cno))| (add(sh, csh), add(no, cno)))
        .collect()
}

/// The surface's error at a point: a simulation there minus the surface's
/// prediction there (None where either is missing).
pub fn surface_error(simulated: &Prediction, surface: &Prediction) -> Prediction {
    let sub = |a: &[Option<f64>], b: &[Option<f64>]| -> Vec<Option<f64>> {
        a.iter().zip(b).map(|(x, y)| Some((*x)? - (*y)?)).collect()
    };
    simulated
        .iter()
        .zip(surface)
        .map(|((sh, no), (bsh, bno))| (sub(sh, bsh), sub(no, bno)))
        .collect()
}

/// The joint fit of a `k`-parameter model (G counted) of `obs` on `s`,
/// the surface corrected by `correction` (its error at the optimum, from a
/// simulation there) when given: the interpolation between nodes is the
/// largest error the statistics alone do not see.
pub fn joint_fit(
    obs: &[Observed],
    s: &Surface,
    k: usize,
    correction: Option<&Prediction>,
) -> JointFit {
    let predict = |a: f64, b: f64| match correction {
        Some(c) => corrected(s.predict(a, b), c),
        None => s.predict(a, b),
    };
    let free = |a: f64, b: f64| free_scale_sse(obs, &predict(a, b));
    let mu_range = (s.mu[0], s.mu[s.mu.len() - 1]);
    let p_range = (s.p[0], s.p[s.p.len() - 1]);
    // Coarser than the evidence fit's search (200 x 100 steps, five
    // halvings), with more halvings: each evaluation here is a closed-form
    // scale fit, and the profiles below repeat the work many times.
    let search = BoxSearch {
        steps: (40, 20),
        halvings: 8,
        reach: 1,
    };
    let (mu, p, best) = search.minimise(|a, b| free(a, b).0, mu_range, p_range);
    let lambda = free(mu, p).1;
    let pred = predict(mu, p);
    let n = misfits(obs, &pred).iter().map(|m| m.n).sum::<usize>();
    // Degrees of freedom: the k parameters and each run's origin shift.
    let sigma2 = best / n.saturating_sub(k + obs.len()).max(1) as f64;
    let scaled: Vec<_> = pred
        .iter()
        .map(|(sh, no)| {
            let times = |v: &Vec<Option<f64>>| v.iter().map(|x| x.map(|y| lambda * y)).collect();
            (times(sh), times(no))
        })
        .collect();
    let residuals = residual_series(obs, &scaled);
    let correlation =
        lag1_correlation(residuals.iter().flatten().map(Vec::as_slice)).clamp(0.0, MAX_CORRELATION);
    let inflation = (1.0 + correlation) / (1.0 - correlation);
    let bound = CHI2_1_95 * sigma2 * inflation;
    let mu_interval = interval_of(
        |a| argmin(|b| free(a, b).0, p_range.0, p_range.1).1 - best,
        mu,
        mu_range,
        bound,
    );
    let p_interval = (s.p.len() > 1).then(|| {
        interval_of(
            |b| argmin(|a| free(a, b).0, mu_range.0, mu_range.1).1 - best,
            p,
            p_range,
            bound,
        )
    });
    // lambda's profile: (mu, p) by coordinate descent from the optimum
    // (mu, then p, then mu), each a one-dimensional search.
    let lambda_profile = |l: f64| -> f64 {
        let sse = |a: f64, b: f64| scaled_sse(obs, &predict(a, b), l);
        let (a, _) = argmin(|a| sse(a, p), mu_range.0, mu_range.1);
        let (b, _) = argmin(|b| sse(a, b), p_range.0, p_range.1);
        argmin(|a| sse(a, b), mu_range.0, mu_range.1).1
    };
    let lambda_interval = interval_of(|l| lambda_profile(l) - best, lambda, LAMBDA_RANGE, bound);
    let surface_scale = s.scale(mu, p);
    JointFit {
        mu,
        p,
        lambda,
        scale: lambda * surface_scale,
        mu_interval,
        p_interval,
        scale_interval: lambda_interval.scaled(surface_scale),
        correlation,
        inflation,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn correlation_of_white_and_of_smooth_residuals() {
        // Alternating signs: -1; a constant offset: 1; a slow sine: near 1.
        let alt: Vec<Option<f64>> = (0..100)
            .map(|i| Some(if i % 2 == 0 { 1.0 } else { -1.0 }))
            .collect();
        assert!((lag1_correlation([alt.as_slice()]) + 1.0).abs() < 1e-12);
        let flat = vec![Some(0.3); 50];
        assert!((lag1_correlation([flat.as_slice()]) - 1.0).abs() < 1e-12);
        let sine: Vec<Option<f64>> = (0..200).map(|i| Some((i as f64 * 0.05).sin())).collect();
        let r = lag1_correlation([sine.as_slice()]);
        assert!((r - 0.05f64.cos()).abs() < 0.01, "{r}");
        // Gaps break the pairs instead of joining across them.
        let gappy = [Some(1.0), None, Some(-1.0), Some(-1.0)];
        assert!((lag1_correlation([gappy.as_slice()]) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn interval_of_a_parabola_is_where_it_crosses_the_bound() {
        // excess = 4 (x - 0.5)^2 crosses 0.04 at 0.4 and 0.6.
        let f = |x: f64| 4.0 * (x - 0.5) * (x - 0.5);
        let i = interval_of(f, 0.5, (0.0, 1.0), 0.04);
        assert!(
            (i.lower - 0.4).abs() < 1e-9 && (i.upper - 0.6).abs() < 1e-9,
            "{i:?}"
        );
        assert!(!i.lower_open && !i.upper_open && i.identifiable());
        assert!(i.admits(0.45) && !i.admits(0.39) && !i.admits(0.61));
        // A range that ends inside: open there.
        let i = interval_of(f, 0.5, (0.45, 1.0), 0.04);
        assert_eq!((i.lower, i.lower_open, i.upper_open), (0.45, true, false));
        assert!(i.admits(0.3) && !i.admits(0.61));
        // A flat profile: open at both ends, not identifiable.
        let i = interval_of(|_| 0.0, 0.5, (0.0, 1.0), 0.04);
        assert!(!i.identifiable());
    }

    #[test]
    fn minimisers_find_the_minimum_of_a_paraboloid() {
        let (x, v) = argmin(|x| (x - 0.37).powi(2) + 2.0, 0.0, 1.0);
        assert!((x - 0.37).abs() < 1e-3 && (v - 2.0).abs() < 1e-6, "{x} {v}");
        // A tilted paraboloid with its minimum at (0.41, 1.2), inside the box.
        let f = |a: f64, b: f64| {
            let (x, y) = (a - 0.41, b - 1.2);
            x * x + 3.0 * y * y + 0.5 * x * y
        };
        let search = BoxSearch {
            steps: (40, 20),
            halvings: 8,
            reach: 1,
        };
        let (a, b, v) = search.minimise(f, (0.3, 0.7), (0.0, 1.5));
        assert!(
            (a - 0.41).abs() < 1e-3 && (b - 1.2).abs() < 1e-3 && v < 1e-6,
            "{a} {b}"
        );
    }
}
