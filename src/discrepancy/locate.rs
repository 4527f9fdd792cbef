//! Workflow step (b), locating the disagreement: residuals per
//! configuration and phase, the largest structural misfit, and the
//! signatures of SPEC 5 and 6.

use super::misfit::Misfit;
use super::observed::{Observed, Phase};
use super::report::{Locate, Signature, SignatureKind};
use super::surface::{misfits, phase_residuals, Prediction};
use std::collections::BTreeMap;

/// (b): per configuration and phase residuals, the largest, and the
/// signatures. `pred` is the calibrated baseline (one mu), `own_pred` each
/// configuration at its own best mu. The disagreement is located where the
/// baseline fails even with a configuration's own mu (the largest
/// structural misfit): one mu for all spreads a single configuration's
/// misfit over the others, so the common fit's map alone can point
/// elsewhere.
pub(super) fn locate(
    obs: &[Observed],
    pred: &Prediction,
    per_config: &[Misfit],
    own_mu: &[(f64, f64)],
    own_pred: &Prediction,
) -> Locate {
    let phases = phase_residuals(obs, pred);
    let own_phases = phase_residuals(obs, own_pred);
    let own_misfit = misfits(obs, own_pred);
    let mut largest = (0, Phase::Rise, f64::MIN);
    for (c, row) in own_phases.iter().enumerate() {
        for (k, v) in row.iter().enumerate() {
            if let Some(v) = v {
                if *v > largest.2 {
                    largest = (c, Phase::ALL[k], *v);
                }
            }
        }
    }
    let mut signatures: Vec<Signature> = best_mu_trend(obs, own_mu).into_iter().collect();
    signatures.push(tensile_before_separation(obs, pred));
    signatures.extend(excess_only_at_lz1(obs, own_pred, &own_misfit));
    let gaps: Vec<f64> = per_config.iter().map(Misfit::gap).collect();
    Locate {
        largest_configuration: obs[largest.0].name.clone(),
        largest_phase: largest.1,
        largest_value: largest.2,
        phases,
        gaps,
        own_mu_phases: own_phases,
        own_mu_gaps: own_misfit.iter().map(Misfit::gap).collect(),
        signatures,
    }
}

/// The rise of the best mu from the largest to the smallest l_x above
/// which a trend is reported. Measured on the acceptance cases (2% noise):
/// 0.0006 without an effect (four configurations), 0.050 with adhesion of
/// W = 1.5 J/m^2 and 0.059 with W = 2 (six configurations): the bound
/// lies halfway, a factor of two from either.
pub const BEST_MU_TREND: f64 = 0.025;

/// Best mu against l_x: mean per l_x; the trend is the mean at the
/// smallest l_x minus the mean at the largest.
fn best_mu_trend(obs: &[Observed], own_mu: &[(f64, f64)]) -> Option<Signature> {
    let mut by_lx: BTreeMap<i64, Vec<f64>> = BTreeMap::new();
    for (o, m) in obs.iter().zip(own_mu) {
        by_lx
            .entry((o.config.lx * 1000.0).round() as i64)
            .or_default()
            .push(m.0);
    }
    let means: Vec<(f64, f64)> = by_lx
        .iter()
        .map(|(k, v)| (*k as f64 / 1000.0, v.iter().sum::<f64>() / v.len() as f64))
        .collect();
    if means.len() < 2 {
        return None;
    }
    let (lo, hi) = (means[0], means[means.len() - 1]);
    let rise = lo.1 - hi.1;
    let text = means
        .iter()
        .map(|(lx, mu)| format!("{mu:.3} at l_x = {lx}"))
        .collect::<Vec<_>>()
        .join(", ");
    Some(Signature {
        kind: SignatureKind::BestMuTrendsWithLx,
        present: rise > BEST_MU_TREND,
        value: rise,
        text: format!("each configuration's best mu: {text} (rise as l_x falls {rise:+.3})"),
    })
}

/// Tensile normal force before separation where the baseline `pred` has
/// none.
fn tensile_before_separation(obs: &[Observed], pred: &Prediction) -> Signature {
    let mut tensile = (f64::MAX, 0.0, String::new(), 0.0);
    for (o, (_, pn)) in obs.iter().zip(pred) {
        for (i, p) in pn.iter().enumerate() {
            if o.phase[i] == Phase::Separation || o.curve.masked[i] {
                continue;
            }
            if let (Some(m), Some(p)) = (o.curve.normal[i], *p) {
                let margin = 3.0 * o.noise[1];
                if m < -margin && p > m + margin && m < tensile.0 {
                    tensile = (m, o.grid[i], o.name.clone(), p);
                }
            }
        }
    }
    let present = tensile.0 < f64::MAX;
    Signature {
        kind: SignatureKind::TensileNormalForceBeforeSeparation,
        present,
        value: if present { tensile.0 } else { 0.0 },
        text: if present {
            format!(
                "measured normal force {:.4e} N (tensile) at u = {:.2} mm in {}, where the \
                 baseline predicts {:+.4e} N",
                tensile.0, tensile.1, tensile.2, tensile.3
            )
        } else {
            "no tensile normal force beyond the noise before separation".into()
        },
    }
}

/// Excess force only at l_z = 1, each configuration at its own mu
/// (`pred`, with its misfits `per_config`).
fn excess_only_at_lz1(
    obs: &[Observed],
    pred: &Prediction,
    per_config: &[Misfit],
) -> Option<Signature> {
    let high: Vec<usize> = (0..obs.len())
        .filter(|&c| obs[c].config.lz() > 0.95)
        .collect();
    let low: Vec<usize> = (0..obs.len())
        .filter(|&c| obs[c].config.lz() <= 0.95)
        .collect();
    if high.is_empty() || low.is_empty() {
        return None;
    }
    let signed = |c: usize| {
        let (o, (ps, pn)) = (&obs[c], &pred[c]);
        let (mut s, mut n) = (0.0, 0);
        for i in 0..o.grid.len() {
            for (m, p) in [(o.curve.shear[i], ps[i]), (o.curve.normal[i], pn[i])] {
                if let (Some(m), Some(p), false) = (m, p, o.curve.masked[i]) {
                    s += m - p;
                    n += 1;
                }
            }
        }
        let m = per_config[c];
        s / n.max(1) as f64 / (m.norm / m.n.max(1) as f64).sqrt()
    };
    let gap_high = high
        .iter()
        .map(|&c| per_config[c].gap())
        .fold(0.0, f64::max);
    let gap_low = low.iter().map(|&c| per_config[c].gap()).fold(0.0, f64::max);
    let excess = high.iter().map(|&c| signed(c)).sum::<f64>() / high.len() as f64;
    Some(Signature {
        kind: SignatureKind::ExcessForceOnlyAtLz1,
        present: gap_high > 2.0 * gap_low && excess > 0.0,
        value: gap_high / gap_low,
        text: format!(
            "gap at l_z = 1 {gap_high:.3} against at most {gap_low:.3} elsewhere; mean \
             measured-minus-baseline force at l_z = 1 {excess:+.3} of its RMS force"
        ),
    })
}
