//! The fitting engine: predictions on a small grid of model parameters,
//! interpolated between the grid's nodes, compared with the observations.
//!
//! - A node is one parameter set (mu and, for a candidate effect, its
//!   parameter p), simulated once per configuration at the reference shear
//!   modulus G_ref. Its curves are aligned like the measured ones.
//! - G: without adhesion the quasi-static forces scale exactly with G at
//!   fixed K/G and penalty/E (the penalty is a multiple of E / s), and with
//!   adhesion or tau0 they do so at fixed W / G and tau0 / G. So each node's
//!   curves are scaled by s = G / G_ref, s the mean over the l_x = 1 runs
//!   of (measured small-u slope) / (simulated small-u slope): G comes from
//!   the small-u slope at l_x = 1, one value for all configurations, with
//!   no extra runs; the node's physical W and tau0 are s times its own.
//! - Between nodes the scaled predictions are interpolated point by point
//!   with Lagrange polynomials in mu and in p (quadratic on three nodes).
//! - The misfit is the sum of squares of (measured - predicted) shear and
//!   normal force over the grid points where both exist and no stick-slip
//!   jump is masked; the gap is sqrt(SSE / sum of measured forces^2), the
//!   RMS force residual over the RMS force.
//! - The optimum is found by a search on a fine grid (mu steps of 1/200
//!   of the node span, p steps of 1/100) and refined by halving the steps
//!   around the best point five times.

use super::misfit::Misfit;
use super::observed::{Observed, Phase};
use crate::measured::curve::prepare_between;
use crate::measured::PreparedCurve;

/// The prediction of one node for every configuration, already scaled.
#[derive(Clone, Debug)]
pub struct Node {
    /// Scale s = G / G_ref of this node.
    pub scale: f64,
    /// Per configuration: shear and normal force on the configuration's grid.
    pub shear: Vec<Vec<Option<f64>>>,
    pub normal: Vec<Vec<Option<f64>>>,
    /// Per configuration: the rise-fit slope of the simulated curve (N/mm),
    /// before scaling.
    pub slopes: Vec<f64>,
}

/// Scale s of `curves` against `obs`: the mean over l_x = 1 runs (all runs
/// when there is none) of measured slope / simulated slope; and the ratios.
pub fn slope_scale(obs: &[Observed], curves: &[PreparedCurve]) -> (f64, Vec<f64>) {
    let ratios = |all: bool| -> Vec<f64> {
        obs.iter()
            .zip(curves)
            .filter(|(o, _)| all || (o.config.lx - 1.0).abs() < 1e-9)
            .map(|(o, c)| o.curve.fit.slope / c.fit.slope)
            .collect()
    };
    let mut r = ratios(false);
    if r.is_empty() {
        r = ratios(true);
    }
    (r.iter().sum::<f64>() / r.len() as f64, r)
}

impl Node {
    /// The node's prediction for every configuration.
    pub fn prediction(&self) -> Prediction {
        self.shear
            .iter()
            .cloned()
            .zip(self.normal.iter().cloned())
            .collect()
    }

    /// The node from simulated histories (one per configuration, in the
    /// order of `obs`); fails when a simulated curve cannot be aligned.
    ///
    /// Each simulated curve is aligned on the same stretch of force as its
    /// measured one: the window of the measured rise fit, divided by the
    /// scale (forces scale with G). The scale comes from a first alignment
    /// on each curve's own window; the slopes of the second give the
    /// node's scale.
    pub fn new(obs: &[Observed], sims: &[super::model::SimCurve]) -> anyhow::Result<Node> {
        let align = |scale: Option<f64>| -> anyhow::Result<Vec<PreparedCurve>> {
            obs.iter()
                .zip(sims)
                .map(|(o, s)| {
                    let levels = scale.map(|k| {
                        let (low, high) = o.curve.fit.levels;
                        (low / k, high / k)
                    });
                    prepare_between(&s.u, &s.shear, &s.normal, &o.grid, levels).map_err(|e| {
                        anyhow::anyhow!("the simulated curve for {} cannot be aligned: {e}", o.name)
                    })
                })
                .collect()
        };
        let (first, _) = slope_scale(obs, &align(None)?);
        let curves = align(Some(first))?;
        let (scale, _) = slope_scale(obs, &curves);
        let scaled = |v: &[Option<f64>]| v.iter().map(|x| x.map(|y| scale * y)).collect();
        Ok(Node {
            scale,
            shear: curves.iter().map(|c| scaled(&c.shear)).collect(),
            normal: curves.iter().map(|c| scaled(&c.normal)).collect(),
            slopes: curves.iter().map(|c| c.fit.slope).collect(),
        })
    }
}

/// Local quadratic interpolation weights of the sorted `nodes` at `x`: the
/// Lagrange weights of the three consecutive nodes nearest to `x` (all
/// nodes when there are three or fewer), zero for the others. Local, so
/// that added nodes sharpen the fit near them instead of making a global
/// polynomial oscillate.
pub fn local_weights(nodes: &[f64], x: f64) -> Vec<f64> {
    let n = nodes.len();
    if n <= 3 {
        return lagrange(nodes, x);
    }
    let i = nodes.partition_point(|&v| v < x).clamp(1, n - 1);
    // The window [k, k + 3) holding the bracket (i - 1, i) and the nearer
    // outer neighbour.
    let k = if i == 1 {
        0
    } else if i == n - 1 || (x - nodes[i - 2]) <= (nodes[i + 1] - x) {
        i - 2
    } else {
        i - 1
    };
    let mut w = vec![0.0; n];
    for (j, wj) in lagrange(&nodes[k..k + 3], x).into_iter().enumerate() {
        w[k + j] = wj;
    }
    w
}

/// Lagrange weights of `nodes` at `x`.
pub fn lagrange(nodes: &[f64], x: f64) -> Vec<f64> {
    (0..nodes.len())
        .map(|j| {
            (0..nodes.len())
                .filter(|&k| k != j)
                .map(|k| (x - nodes[k]) / (nodes[j] - nodes[k]))
                .product()
        })
        .collect()
}

/// A minimisation over a box: a grid of `steps` (the second ignored when
/// the box is flat in it), then `halvings` times the steps halved around
/// the best point, trying `reach` steps either way in each direction.
#[derive(Clone, Copy, Debug)]
pub struct BoxSearch {
    pub steps: (usize, usize),
    pub halvings: usize,
    pub reach: i32,
}

impl BoxSearch {
    /// The minimiser of `objective` over [a0, a1] x [b0, b1] and its value.
    pub fn minimise(
        &self,
        objective: impl Fn(f64, f64) -> f64,
        (a0, a1): (f64, f64),
        (b0, b1): (f64, f64),
    ) -> (f64, f64, f64) {
        let (na, nb) = (self.steps.0, if b1 > b0 { self.steps.1 } else { 0 });
        let mut best = (a0, b0, f64::INFINITY);
        for i in 0..=na {
            for j in 0..=nb {
                let a = a0 + (a1 - a0) * i as f64 / na as f64;
                let b = if nb > 0 {
                    b0 + (b1 - b0) * j as f64 / nb as f64
                } else {
                    b0
                };
                let f = objective(a, b);
                if f < best.2 {
                    best = (a, b, f);
                }
            }
        }
        let (mut ha, mut hb) = ((a1 - a0) / na as f64, (b1 - b0) / nb.max(1) as f64);
        for _ in 0..self.halvings {
            ha *= 0.5;
            hb *= 0.5;
            let centre = best;
            for di in -self.reach..=self.reach {
                for dj in -self.reach..=self.reach {
                    let a = (centre.0 + ha * di as f64).clamp(a0, a1);
                    let b = (centre.1 + hb * dj as f64).clamp(b0, b1);
                    let f = objective(a, b);
                    if f < best.2 {
                        best = (a, b, f);
                    }
                }
            }
        }
        best
    }
}

/// Predictions on a grid of nodes: `mu` x `p` (p has one node for the
/// baseline and for a switch). `nodes[i][j]` is at (mu[i], p[j]).
#[derive(Clone, Debug)]
pub struct Surface {
    pub mu: Vec<f64>,
    pub p: Vec<f64>,
    pub nodes: Vec<Vec<Node>>,
}

/// (shear, normal) force per grid point of one configuration.
pub type Curves = (Vec<Option<f64>>, Vec<Option<f64>>);

/// A prediction for every configuration.
pub type Prediction = Vec<Curves>;

/// Per grid point, shear and normal: (residual measured - predicted,
/// slope of the prediction), None where either is missing.
type PointResiduals = Vec<[Option<(f64, f64)>; 2]>;

/// Largest refinement of a run's displacement origin (mm) beyond the rise
/// fit: about the rise fit's own uncertainty (2% noise: a few 0.01 mm).
pub const MAX_ORIGIN_SHIFT: f64 = 0.1;

/// The measured origin is uncertain by the noise of the rise fit, and a
/// shift delta of the measured curve in u changes the residual by about
/// -delta dF/du (F the prediction): at 0.15 N/mm a 0.03 mm error is 1 to 2%
/// of the force, as much as the effects being looked for. So each run's
/// residual is taken after the least-squares shift (one Gauss-Newton step,
/// clamped to MAX_ORIGIN_SHIFT); returns the residual and slope per point
/// (None where they do not exist) and the shift.
fn shifted_residuals(
    obs: &Observed,
    shear: &[Option<f64>],
    normal: &[Option<f64>],
) -> (PointResiduals, f64) {
    let n = obs.grid.len();
    let h = if n > 1 {
        obs.grid[1] - obs.grid[0]
    } else {
        1.0
    };
    let slope = |p: &[Option<f64>], i: usize| -> Option<f64> {
        let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
        Some((p[b]? - p[a]?) / (h * (b - a).max(1) as f64))
    };
    let points: PointResiduals = (0..n)
        .map(|i| {
            let one = |m: Option<f64>, p: &[Option<f64>]| -> Option<(f64, f64)> {
                if obs.curve.masked[i] {
                    return None;
                }
                Some((m? - p[i]?, slope(p, i)?))
            };
            [
                one(obs.curve.shear[i], shear),
                one(obs.curve.normal[i], normal),
            ]
        })
        .collect();
    let (mut rd, mut dd) = (0.0, 0.0);
    for (r, d) in points.iter().flatten().flatten() {
        rd += r * d;
        dd += d * d;
    }
    // A measured curve shifted by +delta reads F(u + delta): residual
    // r + delta d; the best delta makes it orthogonal to d.
    let delta = if dd > 0.0 {
        (-rd / dd).clamp(-MAX_ORIGIN_SHIFT, MAX_ORIGIN_SHIFT)
    } else {
        0.0
    };
    (points, delta)
}

/// Misfit of configuration `c` of `pred`, over the points where `keep`
/// holds (and no jump is masked), after the origin refinement of
/// [`shifted_residuals`].
pub fn misfit_where(
    obs: &Observed,
    shear: &[Option<f64>],
    normal: &[Option<f64>],
    keep: impl Fn(usize) -> bool,
) -> Misfit {
    let (points, delta) = shifted_residuals(obs, shear, normal);
    let mut m = Misfit::default();
    for (i, pair) in points.iter().enumerate() {
        if !keep(i) {
            continue;
        }
        let measured = [obs.curve.shear[i], obs.curve.normal[i]];
        for (p, f) in pair.iter().zip(measured) {
            if let (Some((r, d)), Some(f)) = (p, f) {
                m.sse += (r + delta * d).powi(2);
                m.norm += f * f;
                m.n += 1;
            }
        }
    }
    m
}

/// Per configuration, the shear and normal residual series (measured -
/// predicted, after the origin refinement of [`shifted_residuals`]) along
/// the grid; None where a point is masked or either value is missing.
pub fn residual_series(obs: &[Observed], pred: &Prediction) -> Vec<[Vec<Option<f64>>; 2]> {
    obs.iter()
        .zip(pred)
        .map(|(o, (s, n))| {
            let (points, delta) = shifted_residuals(o, s, n);
            [0, 1].map(|k| {
                points
                    .iter()
                    .map(|pair| pair[k].map(|(r, d)| r + delta * d))
                    .collect()
            })
        })
        .collect()
}

/// The sum of squares of `lambda` times `pred` against the measured
/// forces as a quadratic in x = lambda - 1, C - 2 B x + A x^2, with each
/// run's origin shift refitted with lambda (shift and scale trade against
/// each other on a rising curve); the shift is unclamped here, unlike
/// [`shifted_residuals`]'s, so that the quadratic stays exact.
fn scale_quadratic(obs: &[Observed], pred: &Prediction) -> (f64, f64, f64) {
    let (mut a, mut b, mut c) = (0.0, 0.0, 0.0);
    for (o, (s, n)) in obs.iter().zip(pred) {
        let (points, _) = shifted_residuals(o, s, n);
        let (mut rr, mut rd, mut rp, mut dd, mut dp, mut pp) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for (i, pair) in points.iter().enumerate() {
            for (k, v) in pair.iter().enumerate() {
                if let (Some((r, d)), Some(p)) = (v, if k == 0 { s[i] } else { n[i] }) {
                    rr += r * r;
                    rd += r * d;
                    rp += r * p;
                    dd += d * d;
                    dp += d * p;
                    pp += p * p;
                }
            }
        }
        // Eliminating the shift delta = -(rd - x dp) / dd.
        let inv = if dd > 0.0 { 1.0 / dd } else { 0.0 };
        a += pp - dp * dp * inv;
        b += rp - rd * dp * inv;
        c += rr - rd * rd * inv;
    }
    (a, b, c)
}

/// Sum of squared residuals of `lambda` times `pred`, each run's origin
/// shift refitted.
pub fn scaled_sse(obs: &[Observed], pred: &Prediction, lambda: f64) -> f64 {
    let (a, b, c) = scale_quadratic(obs, pred);
    let x = lambda - 1.0;
    c - 2.0 * b * x + a * x * x
}

/// The force scale lambda that fits `pred` best (one for all
/// configurations: G is one value) and the sum of squares there, each
/// run's origin shift refitted: both enter linearly, so the optimum
/// follows in closed form.
pub fn free_scale_sse(obs: &[Observed], pred: &Prediction) -> (f64, f64) {
    let (a, b, c) = scale_quadratic(obs, pred);
    if a > 0.0 {
        (c - b * b / a, 1.0 + b / a)
    } else {
        (c, 1.0)
    }
}

/// Per configuration misfits of `pred`.
pub fn misfits(obs: &[Observed], pred: &[Curves]) -> Vec<Misfit> {
    obs.iter()
        .zip(pred)
        .map(|(o, (s, n))| misfit_where(o, s, n, |_| true))
        .collect()
}

/// Total misfits of two predictions over the points both of them predict.
/// Surfaces cover different points (a prediction exists only where every
/// node of its surface has one, and runs end at their own snap), and an
/// information criterion compares models on the same data only: with
/// n ln(SSE / n) of order -14 per point, 50 points fewer would cost a
/// model about 700 in BIC however well it fits.
pub fn common_misfits(obs: &[Observed], a: &Prediction, b: &Prediction) -> (Misfit, Misfit) {
    let both = |x: &[Option<f64>], y: &[Option<f64>]| -> Vec<Option<f64>> {
        x.iter().zip(y).map(|(x, y)| y.and(*x)).collect::<Vec<_>>()
    };
    let (mut ma, mut mb) = (Misfit::default(), Misfit::default());
    for (o, ((sa, na), (sb, nb))) in obs.iter().zip(a.iter().zip(b)) {
        let (sa2, na2) = (both(sa, sb), both(na, nb));
        let (sb2, nb2) = (both(sb, sa), both(nb, na));
        ma = ma + misfit_where(o, &sa2, &na2, |_| true);
        mb = mb + misfit_where(o, &sb2, &nb2, |_| true);
    }
    (ma, mb)
}

/// Per configuration and phase: RMS residual in the phase over the RMS
/// measured force of the whole configuration (None for an empty phase).
pub fn phase_residuals(obs: &[Observed], pred: &Prediction) -> Vec<[Option<f64>; 4]> {
    obs.iter()
        .zip(pred)
        .map(|(o, (s, n))| {
            let all = misfit_where(o, s, n, |_| true);
            let rms_force = (all.norm / all.n.max(1) as f64).sqrt();
            Phase::ALL.map(|ph| {
                let m = misfit_where(o, s, n, |i| o.phase[i] == ph);
                (m.n > 0).then(|| (m.sse / m.n as f64).sqrt() / rms_force)
            })
        })
        .collect()
}

impl Surface {
    /// Prediction at (mu, p), interpolated.
    pub fn predict(&self, mu: f64, p: f64) -> Prediction {
        let wm = local_weights(&self.mu, mu);
        let wp = local_weights(&self.p, p);
        let n_config = self.nodes[0][0].shear.len();
        (0..n_config)
            .map(|c| {
                let combine = |field: fn(&Node) -> &Vec<Vec<Option<f64>>>| {
                    let len = field(&self.nodes[0][0])[c].len();
                    (0..len)
                        .map(|k| {
                            let mut sum = 0.0;
                            for (i, row) in self.nodes.iter().enumerate() {
                                for (j, node) in row.iter().enumerate() {
                                    sum += wm[i] * wp[j] * field(node)[c][k]?;
                                }
                            }
                            Some(sum)
                        })
                        .collect::<Vec<_>>()
                };
                (combine(|n| &n.shear), combine(|n| &n.normal))
            })
            .collect()
    }

    /// Scale s = G / G_ref at (mu, p), interpolated.
    pub fn scale(&self, mu: f64, p: f64) -> f64 {
        let (wm, wp) = (local_weights(&self.mu, mu), local_weights(&self.p, p));
        let mut s = 0.0;
        for (i, row) in self.nodes.iter().enumerate() {
            for (j, node) in row.iter().enumerate() {
                s += wm[i] * wp[j] * node.scale;
            }
        }
        s
    }

    fn bounds(v: &[f64]) -> (f64, f64) {
        (v[0], v[v.len() - 1])
    }

    /// The (mu, p) minimising `objective` over the surface's box, with the
    /// objective's value there.
    pub fn minimise(&self, objective: impl Fn(f64, f64) -> f64) -> (f64, f64, f64) {
        let (mu, p) = (Self::bounds(&self.mu), Self::bounds(&self.p));
        let search = BoxSearch {
            steps: (200, 100),
            halvings: 5,
            reach: 2,
        };
        search.minimise(objective, mu, p)
    }

    /// Total misfit at (mu, p).
    pub fn misfit(&self, obs: &[Observed], mu: f64, p: f64) -> Misfit {
        misfits(obs, &self.predict(mu, p))
            .into_iter()
            .fold(Misfit::default(), |a, b| a + b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Lagrange weights sum to one and reproduce a quadratic exactly.
    #[test]
    fn lagrange_reproduces_quadratics() {
        let nodes = [0.3, 0.45, 0.6];
        let w = lagrange(&nodes, 0.52);
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        let q = |x: f64| 2.0 - 3.0 * x + 5.0 * x * x;
        let v: f64 = nodes.iter().zip(&w).map(|(x, w)| w * q(*x)).sum();
        assert!((v - q(0.52)).abs() < 1e-13);
        assert_eq!(lagrange(&[1.0], 7.0), vec![1.0]);
        // Local weights on five nodes: three consecutive non-zero weights,
        // exact for the quadratic, and the plain weights for three nodes.
        let five = [0.3, 0.4, 0.45, 0.5, 0.7];
        let w = local_weights(&five, 0.47);
        assert_eq!(w.iter().filter(|&&v| v != 0.0).count(), 3);
        let v: f64 = five.iter().zip(&w).map(|(x, w)| w * q(*x)).sum();
        assert!((v - q(0.47)).abs() < 1e-13);
        assert_eq!(local_weights(&nodes, 0.52), lagrange(&nodes, 0.52));
    }
}
