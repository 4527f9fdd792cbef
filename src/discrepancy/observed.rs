//! The measured side of the comparison: each run aligned by its rise fit,
//! resampled onto its own grid u = 0, h, 2h, ... (aligned displacement, mm)
//! up to its last sample, its stick-slip jumps masked, and the grid split
//! into the phases of SPEC 5:
//!
//! - rise: from 0 to A, A the first point past the rise-fit window where
//!   the shear force falls below 90% of the fitted line k u;
//! - A to B: from A to B, the largest shear force;
//! - past B: after B while the shear force is above 10% of the peak;
//! - separation: from there on.
//!
//! A peak within the last two grid points counts as not reached (the data
//! end before B): then the last two phases are empty.

use super::misfit::Misfit;
use crate::measured::curve::{self, noise_level, CurveError, PreparedCurve};
use crate::measured::{Configuration, MeasuredRun};
use serde::Serialize;

/// Phases of a force curve.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    Rise,
    AToB,
    PastB,
    Separation,
}

impl Phase {
    pub const ALL: [Phase; 4] = [Phase::Rise, Phase::AToB, Phase::PastB, Phase::Separation];

    pub fn name(self) -> &'static str {
        match self {
            Phase::Rise => "rise to A",
            Phase::AToB => "A to B",
            Phase::PastB => "past B",
            Phase::Separation => "separation",
        }
    }
}

/// One measured run ready for comparison.
#[derive(Clone, Debug)]
pub struct Observed {
    pub name: String,
    pub config: Configuration,
    /// Aligned displacement grid (mm).
    pub grid: Vec<f64>,
    pub curve: PreparedCurve,
    /// Phase of each grid point.
    pub phase: Vec<Phase>,
    /// Whether the data reach B (the shear-force peak).
    pub peak_reached: bool,
    /// Noise of the shear and normal force samples (N), from second
    /// differences of the raw samples.
    pub noise: [f64; 2],
    /// Raw samples averaged into each grid point (h over the median sample
    /// spacing, at least 1).
    pub samples_per_point: f64,
    /// Driver travel a simulation of this run needs (mm): the aligned range
    /// plus a margin for the simulated curve's own origin, in steps of
    /// 0.1 mm so that repeated workflows ask for identical jobs.
    pub travel: f64,
}

/// Why the data cannot be compared.
#[derive(Debug, thiserror::Error)]
pub enum ObservedError {
    #[error("{file}: {source}")]
    Curve { file: String, source: CurveError },
    #[error("{file}: the aligned data span only {span:.2} mm; at least {needed} mm are needed")]
    Short {
        file: String,
        span: f64,
        needed: f64,
    },
    #[error(transparent)]
    Measured(#[from] crate::measured::MeasuredError),
}

/// Prepares `run` on a grid of step `h` (mm); `margin` (mm) is added to
/// the travel of its simulations.
pub fn observe(run: &MeasuredRun, h: f64, margin: f64) -> Result<Observed, ObservedError> {
    let config = run.configuration()?;
    let fit =
        curve::fit_rise(&run.displacement, &run.shear).map_err(|source| ObservedError::Curve {
            file: run.name.clone(),
            source,
        })?;
    let end = run.displacement.last().copied().unwrap_or(0.0) - fit.origin;
    if end < 5.0 * h {
        return Err(ObservedError::Short {
            file: run.name.clone(),
            span: end,
            needed: 5.0 * h,
        });
    }
    let grid = curve::grid(h, end);
    let curve =
        curve::prepare(&run.displacement, &run.shear, &run.normal, &grid).map_err(|source| {
            ObservedError::Curve {
                file: run.name.clone(),
                source,
            }
        })?;
    let (phase, peak_reached) = phases(&grid, &curve);
    Ok(Observed {
        name: run.name.clone(),
        config,
        travel: (10.0 * (end + margin)).ceil() / 10.0,
        grid,
        curve,
        phase,
        peak_reached,
        noise: [noise_level(&run.shear), noise_level(&run.normal)],
        samples_per_point: samples_per_point(&run.displacement, h),
    })
}

/// h over the median spacing of `u`, at least 1.
fn samples_per_point(u: &[f64], h: f64) -> f64 {
    let mut d: Vec<f64> = u.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    if d.is_empty() {
        return 1.0;
    }
    d.sort_by(f64::total_cmp);
    let spacing = d[d.len() / 2];
    if spacing > 0.0 {
        (h / spacing).max(1.0)
    } else {
        1.0
    }
}

impl Observed {
    /// The misfit that the measurement noise alone leaves on this run's
    /// grid: at each unmasked grid point with data, the variance of a mean
    /// of `samples_per_point` samples, shear and normal.
    pub fn noise_misfit(&self) -> Misfit {
        let k = self.samples_per_point;
        let var = [self.noise[0].powi(2) / k, self.noise[1].powi(2) / k];
        let mut m = Misfit::default();
        for i in 0..self.grid.len() {
            if self.curve.masked[i] {
                continue;
            }
            for (v, var) in [self.curve.shear[i], self.curve.normal[i]].iter().zip(var) {
                if let Some(f) = v {
                    m.sse += var;
                    m.norm += f * f;
                    m.n += 1;
                }
            }
        }
        m
    }
}

/// The phase of each grid point (module docs) and whether B is reached.
pub fn phases(grid: &[f64], c: &PreparedCurve) -> (Vec<Phase>, bool) {
    let shear: Vec<f64> = c.shear.iter().map(|v| v.unwrap_or(f64::NAN)).collect();
    let n = grid.len();
    let (b, peak) = shear
        .iter()
        .copied()
        .enumerate()
        .filter(|(_, v)| v.is_finite())
        .fold((0, f64::MIN), |a, x| if x.1 > a.1 { x } else { a });
    let window_end = (0..n)
        .find(|&i| shear[i] > curve::RISE_HIGH * peak)
        .unwrap_or(n);
    let a = (window_end..n)
        .find(|&i| shear[i] < 0.9 * c.fit.slope * grid[i])
        .unwrap_or(n)
        .min(b);
    let peak_reached = b + 2 < n;
    let separation = if peak_reached {
        (b..n).find(|&i| shear[i] < 0.1 * peak).unwrap_or(n)
    } else {
        n
    };
    let phase = (0..n)
        .map(|i| {
            if i < a {
                Phase::Rise
            } else if i <= b || !peak_reached {
                Phase::AToB
            } else if i < separation {
                Phase::PastB
            } else {
                Phase::Separation
            }
        })
        .collect();
    (phase, peak_reached)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measured::MeasuredRun;
    use std::collections::BTreeMap;

    // A rise of slope 0.2 N/mm from u = 1 that bends over at u = 3 to a peak
    // at u = 6, then falls to zero by u = 7: the four phases in order, A near
    // the bend, B at the peak.
    #[test]
    fn phases_follow_the_curve() {
        let u: Vec<f64> = (0..400).map(|i| 0.02 * i as f64).collect();
        let shear: Vec<f64> = u
            .iter()
            .map(|&v| {
                let s = v - 1.0;
                if s <= 0.0 {
                    0.0
                } else if s < 2.0 {
                    0.2 * s
                } else if s < 5.0 {
                    0.4 + 0.1 * (s - 2.0) - 0.01 * (s - 2.0).powi(2)
                } else {
                    (0.61 * (6.0 - s)).max(0.0)
                }
            })
            .collect();
        let run = MeasuredRun {
            name: "t.txt".into(),
            header: BTreeMap::from([("lx".into(), "1".into()), ("hc".into(), "2.8".into())]),
            normal: shear.clone(),
            displacement: u,
            shear,
        };
        let o = observe(&run, 0.1, 0.5).unwrap();
        assert!(o.peak_reached);
        assert!((o.curve.fit.origin - 1.0).abs() < 1e-9);
        let first = |p: Phase| o.phase.iter().position(|&q| q == p).map(|i| o.grid[i]);
        // A: the line 0.2 s is left at s = 2 (the force falls 10% below it
        // at s of about 2.6); B at s = 5; separation below 10% of the peak.
        let a = first(Phase::AToB).unwrap();
        assert!(a > 2.0 && a < 3.0, "A at {a}");
        let b = first(Phase::PastB).unwrap();
        // The bins average 5 samples: the grid's peak is at 4.9 or 5.0.
        assert!(b > 4.95 && b < 5.15, "past B from {b}");
        let s = first(Phase::Separation).unwrap();
        assert!(s > 5.8 && s < 6.0 + 1e-9, "separation from {s}");
        assert_eq!(o.travel, 7.5);
    }
}
