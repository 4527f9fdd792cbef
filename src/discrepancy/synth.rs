//! Measured-like data from simulations (`spp synth`): for each
//! configuration one simulated run with the chosen effects, turned into
//! what a tribometer records (SPEC 8):
//!
//! - samples every `sample_step` mm of sliding (0.01 mm: a 5 Hz logger at
//!   the paper's 0.05 mm/s);
//! - an unknown displacement origin: the logger starts `origin` mm before
//!   the simulated driver's zero, origin drawn uniformly from
//!   `origin_range`; before the simulation's start the pillars are apart
//!   and the forces are zero;
//! - Gaussian noise of `noise` times the run's peak |force|, shear and
//!   normal separately, from a seeded generator (SplitMix64 + Box-Muller),
//!   so the same seed writes the same files;
//! - a header with what a tribometer file carries (`lx`, `hc`,
//!   `pillar_height`, `radius`, `speed`): nothing names the effect, the
//!   mesh or the friction coefficient.

use super::model::{ForceModel, ModelPoint, Request};
use crate::measured::{Configuration, MeasuredRun};
use std::collections::BTreeMap;

/// What to synthesize.
#[derive(Clone, Debug, PartialEq)]
pub struct SynthSpec {
    /// (l_x, H_c in mm) per file.
    pub configurations: Vec<(f64, f64)>,
    /// The hidden model.
    pub point: ModelPoint,
    /// Driver travel of the simulations (mm); they also end at the snap.
    pub u_max: f64,
    /// Noise standard deviation over the peak |force|.
    pub noise: f64,
    pub seed: u64,
    /// Range of the unknown origin (mm).
    pub origin_range: (f64, f64),
    /// Displacement between samples (mm).
    pub sample_step: f64,
    pub pillar_height: f64,
}

/// SplitMix64: a small, seedable generator (Steele, Lea, Flood 2014).
struct SplitMix(u64);

impl SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in (0, 1).
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// Standard normal (Box-Muller).
    fn normal(&mut self) -> f64 {
        let (a, b) = (self.uniform(), self.uniform());
        (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
    }
}

fn interpolate(x: &[f64], y: &[f64], at: f64) -> f64 {
    if at <= x[0] {
        return if at < x[0] { 0.0 } else { y[0] };
    }
    let i = x.partition_point(|&v| v < at).clamp(1, x.len() - 1);
    let f = ((at - x[i - 1]) / (x[i] - x[i - 1]).max(1e-300)).clamp(0.0, 1.0);
    y[i - 1] + f * (y[i] - y[i - 1])
}

/// Simulates `spec` with `model` and returns the runs (named
/// `run-01.txt`, ...), ready for [`MeasuredRun::to_text`].
pub fn synthesize(
    spec: &SynthSpec,
    model: &mut dyn ForceModel,
) -> anyhow::Result<Vec<MeasuredRun>> {
    let configs: Vec<Configuration> = spec
        .configurations
        .iter()
        .map(|&(lx, hc)| Configuration {
            lx,
            hc,
            pillar_height: spec.pillar_height,
            radius: 1.5,
            speed: 0.05,
        })
        .collect();
    let requests: Vec<Request> = configs
        .iter()
        .map(|&config| Request {
            config,
            point: spec.point,
            u_max: spec.u_max,
        })
        .collect();
    let sims = model.evaluate(&requests)?;
    let mut rng = SplitMix(spec.seed);
    let mut runs = Vec::new();
    for (k, (c, sim)) in configs.iter().zip(&sims).enumerate() {
        anyhow::ensure!(
            sim.u.len() >= 2,
            "the simulation of l_x = {}, H_c = {} has no increments",
            c.lx,
            c.hc
        );
        let (lo, hi) = spec.origin_range;
        let origin = lo + (hi - lo) * rng.uniform();
        let peak = |v: &[f64]| v.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
        let (ss, sn) = (
            spec.noise * peak(&sim.shear),
            spec.noise * peak(&sim.normal),
        );
        let end = origin + sim.u[sim.u.len() - 1];
        let n = (end / spec.sample_step).floor() as usize + 1;
        let mut run = MeasuredRun {
            name: format!("run-{:02}.txt", k + 1),
            header: BTreeMap::from([
                ("lx".to_string(), c.lx.to_string()),
                ("hc".to_string(), c.hc.to_string()),
                ("pillar_height".to_string(), c.pillar_height.to_string()),
                ("radius".to_string(), c.radius.to_string()),
                ("speed".to_string(), c.speed.to_string()),
            ]),
            displacement: Vec::with_capacity(n),
            shear: Vec::with_capacity(n),
            normal: Vec::with_capacity(n),
        };
        for i in 0..n {
            let d = i as f64 * spec.sample_step;
            let u = d - origin;
            run.displacement.push(d);
            run.shear
                .push(interpolate(&sim.u, &sim.shear, u) + ss * rng.normal());
            run.normal
                .push(interpolate(&sim.u, &sim.normal, u) + sn * rng.normal());
        }
        runs.push(run);
    }
    Ok(runs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::discrepancy::model::SimCurve;

    /// A linear ramp after u = 0.1, as a stand-in simulation.
    pub(super) struct Ramp;
    impl ForceModel for Ramp {
        fn evaluate(&mut self, r: &[Request]) -> anyhow::Result<Vec<SimCurve>> {
            Ok(r.iter()
                .map(|q| {
                    let u: Vec<f64> = (0..=50).map(|i| q.u_max * i as f64 / 50.0).collect();
                    let f: Vec<f64> = u.iter().map(|v| 0.1 * (v - 0.1).max(0.0)).collect();
                    SimCurve {
                        u,
                        normal: f.iter().map(|x| -0.5 * x).collect(),
                        shear: f,
                    }
                })
                .collect())
        }
    }

    // Same seed, same files; the origin is hidden and recovered by the rise
    // fit; the noise has the requested size; the header names no effect.
    #[test]
    fn synthetic_files_hide_the_origin_and_carry_seeded_noise() {
        let spec = SynthSpec {
            configurations: vec![(1.0, 2.8), (0.5, 1.8)],
            point: ModelPoint::baseline(0.4, 0.65).with(super::super::Effect::Adhesion, 1.0),
            u_max: 5.0,
            noise: 0.02,
            seed: 7,
            origin_range: (0.5, 2.0),
            sample_step: 0.01,
            pillar_height: 4.8,
        };
        let a = synthesize(&spec, &mut Ramp).unwrap();
        let b = synthesize(&spec, &mut Ramp).unwrap();
        assert_eq!(a, b);
        let text = a[0].to_text();
        assert!(
            !text.contains("adhesion") && !text.contains("mu"),
            "{}",
            &text[..200]
        );
        let back = MeasuredRun::parse("run-01.txt", &text).unwrap();
        let fit = crate::measured::curve::fit_rise(&back.displacement, &back.shear).unwrap();
        // The hidden origin (the seed's first uniform draw, plus the ramp's
        // 0.1 mm) is found within 0.1 mm (half the workflow's grid step); the
        // slope within 8% (2% noise over a 1.5 mm window: standard error 2%;
        // seeds 1 to 11 gave -5% to +2%, this seed the -5%).
        let origin = 0.5 + 1.5 * SplitMix(7).uniform() + 0.1;
        assert!((fit.origin - origin).abs() < 0.1, "{fit:?} vs {origin}");
        assert!((fit.slope / 0.1 - 1.0).abs() < 0.08, "{fit:?}");
        let noise = crate::measured::curve::noise_level(&back.shear);
        assert!((noise / (0.02 * 0.49) - 1.0).abs() < 0.15, "noise {noise}");
    }
}
