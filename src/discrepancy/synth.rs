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
//!   mesh or the friction coefficient;
//! - optionally what a real tribometer adds and the model does not contain
//!   ([`Imperfections`]): load-cell drift, a stick-slip sawtooth near the
//!   shear peak, a true l_x off the stated one, uneven sampling. Their
//!   random draws come from a second stream of the seed, so that without
//!   them the files are those the same seed always wrote.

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
    pub imperfections: Imperfections,
}

/// What a real tribometer's runs hold that the model does not.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Imperfections {
    /// Load-cell drift: a linear trend on both channels, this fraction of
    /// the run's peak |force| per mm of logged displacement.
    pub drift: f64,
    /// Stick-slip near the shear peak B: a sawtooth (a linear rise over
    /// `stick_slip_period` mm, then a sudden drop) of this peak-to-peak
    /// fraction of each channel's peak |force|, within
    /// `stick_slip_window` mm of B on either side.
    pub stick_slip: f64,
    pub stick_slip_period: f64,
    pub stick_slip_window: f64,
    /// Each run's true l_x differs from the one its header states by up to
    /// this (uniform; reflected at l_x = 1): the simulation uses the true
    /// value.
    pub lx_error: f64,
    /// Uneven sampling: sample i lies at (i + jitter (v - 1/2))
    /// sample_step, v uniform in (0, 1); below 1 the samples stay in order.
    pub sample_jitter: f64,
}

impl Default for Imperfections {
    fn default() -> Self {
        Imperfections {
            drift: 0.0,
            stick_slip: 0.0,
            stick_slip_period: 0.2,
            stick_slip_window: 0.5,
            lx_error: 0.0,
            sample_jitter: 0.0,
        }
    }
}

impl Imperfections {
    /// The sawtooth's share of a channel's peak at simulated displacement
    /// `u`, B at `u_peak`.
    fn stick_slip_at(&self, u: f64, u_peak: f64) -> f64 {
        let w = self.stick_slip_window;
        if self.stick_slip == 0.0 || (u - u_peak).abs() > w {
            return 0.0;
        }
        let phase = ((u - (u_peak - w)) / self.stick_slip_period).fract();
        self.stick_slip * (phase - 0.5)
    }

    /// The true l_x of a run stated as `lx`, from `draw` in (0, 1).
    fn true_lx(&self, lx: f64, draw: f64) -> f64 {
        let v = lx + self.lx_error * (2.0 * draw - 1.0);
        if v > 1.0 {
            2.0 - v
        } else {
            v
        }
    }
}

/// The second stream of a seed (the imperfections' draws).
const IMPERFECTION_STREAM: u64 = 0x1A2B_3C4D_5E6F_7081;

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
    let imp = &spec.imperfections;
    let mut second = SplitMix(spec.seed ^ IMPERFECTION_STREAM);
    let requests: Vec<Request> = configs
        .iter()
        .map(|&config| Request {
            config: Configuration {
                lx: if imp.lx_error > 0.0 {
                    imp.true_lx(config.lx, second.uniform())
                } else {
                    config.lx
                },
                ..config
            },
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
        let (ps, pn) = (peak(&sim.shear), peak(&sim.normal));
        let (ss, sn) = (spec.noise * ps, spec.noise * pn);
        let u_peak =
            sim.u[sim
                .shear
                .iter()
                .enumerate()
                .fold(0, |b, (i, &v)| if v > sim.shear[b] { i } else { b })];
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
            let mut at = i as f64;
            if imp.sample_jitter > 0.0 {
                at += imp.sample_jitter * (second.uniform() - 0.5);
            }
            let d = at * spec.sample_step;
            let u = d - origin;
            // Drift and stick-slip, each channel at its own peak.
            let extra = imp.drift * d + imp.stick_slip_at(u, u_peak);
            run.displacement.push(d);
            run.shear
                .push(interpolate(&sim.u, &sim.shear, u) + ss * rng.normal() + extra * ps);
            run.normal
                .push(interpolate(&sim.u, &sim.normal, u) + sn * rng.normal() + extra * pn);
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
            imperfections: Default::default(),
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

    fn plain(configurations: Vec<(f64, f64)>) -> SynthSpec {
        SynthSpec {
            configurations,
            point: ModelPoint::baseline(0.4, 0.65),
            u_max: 3.0,
            noise: 0.0,
            seed: 11,
            origin_range: (1.0, 1.0),
            sample_step: 0.01,
            pillar_height: 4.8,
            imperfections: Default::default(),
        }
    }

    // Drift adds exactly its linear trend; the stick-slip sawtooth adds
    // nothing away from the shear peak (the ramp's end, u = 3) and its
    // whole peak-to-peak range within the window.
    #[test]
    fn drift_is_a_linear_trend_and_stick_slip_sits_at_the_shear_peak() {
        let clean = synthesize(&plain(vec![(1.0, 2.8)]), &mut Ramp).unwrap();
        let mut spec = plain(vec![(1.0, 2.8)]);
        spec.imperfections = Imperfections {
            drift: 0.01,
            stick_slip: 0.1,
            stick_slip_period: 0.1,
            stick_slip_window: 0.3,
            ..Imperfections::default()
        };
        let dirty = synthesize(&spec, &mut Ramp).unwrap();
        let (a, b) = (&clean[0], &dirty[0]);
        assert_eq!(a.displacement, b.displacement);
        let peak = 0.1 * (3.0 - 0.1);
        let mut saw = Vec::new();
        for i in 0..a.shear.len() {
            let d = a.displacement[i];
            let extra = (b.shear[i] - a.shear[i]) / peak - 0.01 * d;
            let normal = (b.normal[i] - a.normal[i]) / (0.5 * peak) - 0.01 * d;
            assert!((extra - normal).abs() < 1e-9, "both channels at {d}");
            if d - 1.0 < 3.0 - 0.3 - 1e-9 {
                assert!(extra.abs() < 1e-9, "no sawtooth at u = {}", d - 1.0);
            } else {
                assert!(extra.abs() <= 0.05 + 1e-9, "{extra} at u = {}", d - 1.0);
                saw.push(extra);
            }
        }
        let range = saw.iter().fold(f64::MIN, |m, &v| m.max(v))
            - saw.iter().fold(f64::MAX, |m, &v| m.min(v));
        assert!(
            saw.len() > 20 && range > 0.09,
            "{} samples, range {range}",
            saw.len()
        );
    }

    /// The ramp, recording the l_x of each request.
    struct Recording(Vec<f64>);
    impl ForceModel for Recording {
        fn evaluate(&mut self, r: &[Request]) -> anyhow::Result<Vec<SimCurve>> {
            self.0.extend(r.iter().map(|q| q.config.lx));
            Ramp.evaluate(r)
        }
    }

    // Each run is simulated at a true l_x within the error of the stated
    // one (and at most 1), the header keeps the stated one; jittered
    // samples stay in order within their bound and off the even grid.
    #[test]
    fn runs_carry_a_hidden_lx_error_and_uneven_samples() {
        let stated = [1.0, 1.0, 1.0, 1.0, 0.75, 0.5];
        let mut spec = plain(stated.iter().map(|&lx| (lx, 2.8)).collect());
        spec.imperfections.lx_error = 0.04;
        spec.imperfections.sample_jitter = 0.8;
        let mut model = Recording(Vec::new());
        let runs = synthesize(&spec, &mut model).unwrap();
        for ((run, &lx), &simulated) in runs.iter().zip(&stated).zip(&model.0) {
            assert_eq!(run.header["lx"], lx.to_string());
            assert!(
                simulated <= 1.0 && (simulated - lx).abs() <= 0.04,
                "{simulated} for {lx}"
            );
            let d = &run.displacement;
            assert!(d.windows(2).all(|w| w[1] > w[0]));
            let off: Vec<f64> = d
                .iter()
                .enumerate()
                .map(|(i, &x)| x / 0.01 - i as f64)
                .collect();
            assert!(off.iter().all(|o| o.abs() <= 0.4 + 1e-9));
            assert!(off.iter().filter(|o| o.abs() > 0.1).count() > d.len() / 2);
        }
        assert!(
            model.0.iter().zip(&stated).all(|(a, b)| a != b),
            "{:?}",
            model.0
        );
    }
}
