//! Comparing two force histories of the same SPP job (spp and a peer code):
//! peaks, the RMS difference over the common range of u, and a markdown
//! table with the wall times.
//!
//! Curves are piecewise linear in the driver displacement u (mm) through the
//! recorded increments, with the origin (u = 0, no force: nothing is loaded
//! yet) added in front. The RMS difference of F over [u_a, u_b] (the common
//! range: from 0 to the smaller last u) is sqrt(1/(u_b - u_a) int (F_peer -
//! F_spp)^2 du), evaluated on `SAMPLES` equally spaced points, and reported
//! as a percentage of spp's peak of that force on the common range. Peaks
//! are given on the common range (the fair comparison when one code stopped
//! early, at a snap it could not pass) and over each whole run. Forces in N.

use crate::text;
use std::fmt::{self, Write};

/// Points of the RMS quadrature over the common range.
pub const SAMPLES: usize = 2001;

/// One code's history: u increasing (mm), F_s and F_n (N).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Curve {
    pub u: Vec<f64>,
    pub shear_force: Vec<f64>,
    pub normal_force: Vec<f64>,
}

impl Curve {
    /// The curve through the recorded increments, the origin put in front
    /// if the record does not start at u = 0, increments not moving u
    /// forward dropped.
    pub fn new(u: &[f64], shear_force: &[f64], normal_force: &[f64]) -> Curve {
        let mut c = Curve {
            u: vec![0.0],
            shear_force: vec![0.0],
            normal_force: vec![0.0],
        };
        for i in 0..u.len().min(shear_force.len()).min(normal_force.len()) {
            if u[i] > *c.u.last().unwrap() {
                c.u.push(u[i]);
                c.shear_force.push(shear_force[i]);
                c.normal_force.push(normal_force[i]);
            }
        }
        c
    }

    /// Linear interpolation of `f` at `x` within the curve's range.
    fn at(&self, f: &[f64], x: f64) -> f64 {
        let k = self
            .u
            .partition_point(|&v| v <= x)
            .clamp(1, self.u.len() - 1);
        let (u0, u1) = (self.u[k - 1], self.u[k]);
        let t = if u1 > u0 { (x - u0) / (u1 - u0) } else { 0.0 };
        f[k - 1] + t.clamp(0.0, 1.0) * (f[k] - f[k - 1])
    }

    pub fn last_u(&self) -> f64 {
        *self.u.last().unwrap()
    }

    /// (peak, u at the peak) of `f`.
    fn peak(&self, f: &[f64]) -> (f64, f64) {
        let (i, v) =
            f.iter().enumerate().fold(
                (0, f64::NEG_INFINITY),
                |a, (i, &v)| if v > a.1 { (i, v) } else { a },
            );
        (v, self.u[i])
    }

    /// The curve up to `u_end` (the last point interpolated there).
    pub fn up_to(&self, u_end: f64) -> Curve {
        let n = self.u.partition_point(|&v| v < u_end);
        let mut c = Curve {
            u: self.u[..n].to_vec(),
            shear_force: self.shear_force[..n].to_vec(),
            normal_force: self.normal_force[..n].to_vec(),
        };
        if n < self.u.len() && u_end > 0.0 {
            c.u.push(u_end);
            c.shear_force.push(self.at(&self.shear_force, u_end));
            c.normal_force.push(self.at(&self.normal_force, u_end));
        }
        c
    }

    pub fn stats(&self) -> CurveStats {
        let (peak_shear_force, u_at_peak_shear) = self.peak(&self.shear_force);
        let (peak_normal_force, u_at_peak_normal) = self.peak(&self.normal_force);
        CurveStats {
            peak_shear_force,
            u_at_peak_shear,
            peak_normal_force,
            u_at_peak_normal,
            last_u: self.last_u(),
            increments: self.u.len() - 1,
        }
    }
}

/// Figures of one curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurveStats {
    pub peak_shear_force: f64,
    pub u_at_peak_shear: f64,
    pub peak_normal_force: f64,
    pub u_at_peak_normal: f64,
    pub last_u: f64,
    pub increments: usize,
}

/// spp against the peer code on the common range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Comparison {
    /// Whole curves.
    pub spp: CurveStats,
    pub peer: CurveStats,
    /// The curves on the common range only (the fair peaks when one code
    /// stopped early, e.g. at a snap it could not pass).
    pub spp_common: CurveStats,
    pub peer_common: CurveStats,
    /// Common range of u (mm).
    pub u_common: (f64, f64),
    /// RMS difference of F_s, % of spp's peak F_s.
    pub rms_shear_percent: f64,
    /// RMS difference of F_n, % of spp's peak F_n.
    pub rms_normal_percent: f64,
    /// (peer - spp) / spp of the peak F_s on the common range, %.
    pub peak_shear_difference_percent: f64,
}

/// Compares `peer` with `spp` over their common range of u.
pub fn compare(spp: &Curve, peer: &Curve) -> Comparison {
    let (a, b) = (0.0, spp.last_u().min(peer.last_u()));
    let rms = |fs: &[f64], fp: &[f64]| -> f64 {
        if b <= a {
            return f64::NAN;
        }
        let sum: f64 = (0..SAMPLES)
            .map(|k| {
                let x = a + (b - a) * k as f64 / (SAMPLES - 1) as f64;
                (peer.at(fp, x) - spp.at(fs, x)).powi(2)
            })
            .sum();
        (sum / SAMPLES as f64).sqrt()
    };
    let (s, p) = (spp.up_to(b).stats(), peer.up_to(b).stats());
    Comparison {
        spp: spp.stats(),
        peer: peer.stats(),
        spp_common: s,
        peer_common: p,
        u_common: (a, b),
        rms_shear_percent: 100.0 * rms(&spp.shear_force, &peer.shear_force) / s.peak_shear_force,
        rms_normal_percent: 100.0 * rms(&spp.normal_force, &peer.normal_force)
            / s.peak_normal_force,
        peak_shear_difference_percent: 100.0 * (p.peak_shear_force - s.peak_shear_force)
            / s.peak_shear_force,
    }
}

/// Wall time, CPU time and machine load of one run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Timing {
    /// Wall time (s); None if not measured.
    pub seconds: Option<f64>,
    /// CPU time, user + system (s); None if not measured. Less disturbed
    /// than the wall time by other work on a shared machine.
    pub cpu_seconds: Option<f64>,
    /// Load averages when the run started, as `uptime` prints them.
    pub load: String,
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("-".into(), |v| format!("{v:.digits$}"))
}

/// The comparison as a markdown table (one column per code).
pub fn markdown(
    title: &str,
    c: &Comparison,
    spp: &Timing,
    peer: &Timing,
    peer_name: &str,
) -> String {
    text::build(|o| {
        writeln!(o, "### {title}\n")?;
        writeln!(o, "| | spp | {peer_name} | difference |")?;
        writeln!(o, "|---|---|---|---|")?;
        forces(o, c)?;
        timings(o, spp, peer, peer_name)
    })
}

/// The rows of the forces: peaks, how far each code got, RMS differences.
fn forces(o: &mut String, c: &Comparison) -> fmt::Result {
    let pct = |p: f64, s: f64| 100.0 * (p - s) / s;
    let (sc, pc) = (&c.spp_common, &c.peer_common);
    writeln!(
        o,
        "| peak F_s on the common range (N) | {:.4} | {:.4} | {:+.1}% |",
        sc.peak_shear_force, pc.peak_shear_force, c.peak_shear_difference_percent
    )?;
    writeln!(
        o,
        "| u at that peak (mm) | {:.3} | {:.3} | {:+.3} mm |",
        sc.u_at_peak_shear,
        pc.u_at_peak_shear,
        pc.u_at_peak_shear - sc.u_at_peak_shear
    )?;
    writeln!(
        o,
        "| peak F_n on the common range (N) | {:.4} | {:.4} | {:+.1}% |",
        sc.peak_normal_force,
        pc.peak_normal_force,
        pct(pc.peak_normal_force, sc.peak_normal_force)
    )?;
    writeln!(
        o,
        "| u at that peak (mm) | {:.3} | {:.3} | {:+.3} mm |",
        sc.u_at_peak_normal,
        pc.u_at_peak_normal,
        pc.u_at_peak_normal - sc.u_at_peak_normal
    )?;
    writeln!(
        o,
        "| peak F_s, F_n of the whole run (N) at u (mm) | {:.4} at {:.3}, {:.4} at {:.3} | {:.4} at {:.3}, {:.4} at {:.3} | |",
        c.spp.peak_shear_force,
        c.spp.u_at_peak_shear,
        c.spp.peak_normal_force,
        c.spp.u_at_peak_normal,
        c.peer.peak_shear_force,
        c.peer.u_at_peak_shear,
        c.peer.peak_normal_force,
        c.peer.u_at_peak_normal
    )?;
    writeln!(
        o,
        "| last u reached (mm), increments | {:.3}, {} | {:.3}, {} | |",
        c.spp.last_u, c.spp.increments, c.peer.last_u, c.peer.increments
    )?;
    writeln!(
        o,
        "| RMS difference of F_s on u in [{:.2}, {:.2}] mm | | | {:.1}% of spp's peak |",
        c.u_common.0, c.u_common.1, c.rms_shear_percent
    )?;
    writeln!(
        o,
        "| RMS difference of F_n on the same range | | | {:.1}% of spp's peak |",
        c.rms_normal_percent
    )?;
    Ok(())
}

/// The rows of the timings and the load averages.
fn timings(o: &mut String, spp: &Timing, peer: &Timing, peer_name: &str) -> fmt::Result {
    let ratio = |s: Option<f64>, p: Option<f64>| match (s, p) {
        (Some(s), Some(p)) if s > 0.0 => format!("{peer_name} / spp = {:.2}", p / s),
        _ => "-".into(),
    };
    writeln!(
        o,
        "| wall time (s), 2 threads | {} | {} | {} |",
        opt(spp.seconds, 1),
        opt(peer.seconds, 1),
        ratio(spp.seconds, peer.seconds)
    )?;
    writeln!(
        o,
        "| CPU time, user + system (s) | {} | {} | {} |",
        opt(spp.cpu_seconds, 1),
        opt(peer.cpu_seconds, 1),
        ratio(spp.cpu_seconds, peer.cpu_seconds)
    )?;
    writeln!(
        o,
        "| load average at start | {} | {} | |",
        if spp.load.is_empty() { "-" } else { &spp.load },
        if peer.load.is_empty() {
            "-"
        } else {
            &peer.load
        }
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(slope: f64, n: usize, u_end: f64) -> Curve {
        let u: Vec<f64> = (1..=n).map(|k| u_end * k as f64 / n as f64).collect();
        let f: Vec<f64> = u.iter().map(|x| slope * x).collect();
        Curve::new(&u, &f, &f)
    }

    #[test]
    fn identical_curves_on_different_increments_do_not_differ() {
        // Straight lines are reproduced exactly by linear interpolation.
        let c = compare(&line(0.1, 7, 2.0), &line(0.1, 30, 3.0));
        assert!(c.rms_shear_percent < 1e-12, "{c:?}");
        assert_eq!(c.u_common, (0.0, 2.0));
        assert!((c.spp.peak_shear_force - 0.2).abs() < 1e-15);
        assert_eq!(c.spp.u_at_peak_shear, 2.0);
        // On the common range the peaks agree; the peer's run went further.
        assert!(c.peak_shear_difference_percent.abs() < 1e-9);
        assert!((c.peer.peak_shear_force - 0.3).abs() < 1e-15);
    }

    #[test]
    fn rms_of_a_proportional_difference_is_exact() {
        // F_peer = 1.1 F_spp = 0.11 u on [0, 1]: RMS of 0.01 u is
        // 0.01 / sqrt(3) (plus the trapezoid-like sampling error, tiny at
        // 2001 points), i.e. 5.77% of spp's peak 0.1.
        let c = compare(&line(0.1, 10, 1.0), &line(0.11, 10, 1.0));
        let expected = 100.0 * 0.01 / 3f64.sqrt() / 0.1;
        assert!((c.rms_shear_percent - expected).abs() < 2e-3, "{c:?}");
        assert!((c.rms_normal_percent - expected).abs() < 2e-3);
    }

    #[test]
    fn peaks_on_the_common_range_leave_out_what_only_one_code_reached() {
        // spp goes on to u = 2 with a spike at 1.5; the peer stops at 1.
        let spp = Curve::new(&[0.5, 1.0, 1.5, 2.0], &[1.0, 2.0, 9.0, 0.0], &[1.0; 4]);
        let peer = Curve::new(&[0.5, 1.0], &[1.1, 2.2], &[1.0, 1.0]);
        let c = compare(&spp, &peer);
        assert_eq!(c.spp.peak_shear_force, 9.0);
        assert_eq!(c.spp_common.peak_shear_force, 2.0);
        assert_eq!(c.spp_common.u_at_peak_shear, 1.0);
        assert!((c.peak_shear_difference_percent - 10.0).abs() < 1e-9);
        let cut = spp.up_to(1.25);
        assert_eq!(cut.u, vec![0.0, 0.5, 1.0, 1.25]);
        assert_eq!(cut.shear_force[3], 5.5);
    }

    #[test]
    fn origin_is_prepended_and_backward_increments_dropped() {
        let c = Curve::new(&[0.5, 0.4, 1.0], &[1.0, 9.0, 2.0], &[0.0, 0.0, 0.0]);
        assert_eq!(c.u, vec![0.0, 0.5, 1.0]);
        assert_eq!(c.shear_force, vec![0.0, 1.0, 2.0]);
        assert_eq!(c.at(&c.shear_force, 0.25), 0.5);
        assert_eq!(c.at(&c.shear_force, 0.75), 1.5);
        assert_eq!(c.stats().increments, 2);
    }

    #[test]
    fn table_has_the_ratio_only_when_both_times_are_measured() {
        let c = compare(&line(0.1, 10, 1.0), &line(0.1, 10, 1.0));
        let t = |s| Timing {
            seconds: s,
            cpu_seconds: None,
            load: "1.00, 1.00, 1.00".into(),
        };
        let md = markdown("x", &c, &t(Some(10.0)), &t(Some(25.0)), "CalculiX");
        assert!(md.contains("CalculiX / spp = 2.50"), "{md}");
        let md = markdown("x", &c, &t(None), &t(Some(25.0)), "CalculiX");
        assert!(
            md.contains("| wall time (s), 2 threads | - | 25.0 | - |"),
            "{md}"
        );
    }
}
