//! The discrepancy workflow:
//!
//! a. calibrate the baseline (Coulomb only): one mu for all
//!    configurations, G from the small-u slope at l_x = 1 (exact scaling,
//!    see [`super::surface`]); and each configuration's own best mu at that
//!    G, as a diagnostic;
//! b. locate the disagreement: per configuration and phase, normalized, the
//!    largest named, with the signatures of SPEC 5 and 6;
//! c. fit each candidate effect's parameter together with mu, and rank
//!    them by BIC = n ln(SSE / n) + k ln n (k = 2 for the baseline: G and
//!    mu; 3 for a candidate, a switch counted as a parameter). An effect is
//!    named only with clear evidence: Delta BIC against the baseline above
//!    `evidence_bic` AND a gap at least `min_gap_reduction` smaller AND a
//!    baseline gap above `noise_factor` times the gap the measurement
//!    noise alone leaves (a baseline that fits to the noise needs no
//!    effect); else the verdict is `none`;
//!    The candidates are fitted in two rounds, to spend simulations where
//!    the evidence is: a screen of every candidate on its largest
//!    parameter node only (the surface is linear in the parameter between
//!    0 and that node; each candidate's note says on which nodes it was
//!    fitted), then the best screened candidate, if its evidence is
//!    already clear, on all its nodes (quadratic in the parameter), refitted.
//!    A baseline that fits to the noise therefore costs only the screen;
//! d. confirm: run the baseline and the named model at the fitted values
//!    with the confirmation model (the user's mesh) and report the gaps
//!    before and after, per configuration and overall.
//!
//! The tip-substrate candidate is simulated only for configurations with
//! l_z above `tip_lz`: at and below it the switch changes nothing (the
//! verification test `tip_contact` measures no change at all at
//! l_z = 0.9), so those configurations keep the baseline's curves.

use super::candidates::{candidate, CandidateGrid, CandidateRuns};
use super::fit::{fit_parameters, fit_parameters_base, fit_surface, requests, Fit};
use super::interval::{joint_fit, surface_error, JointFit};
use super::locate::locate;
use super::misfit::{total, Misfit};
use super::model::{Effect, ForceModel, ModelPoint, Request, SimCurve};
use super::observed::Observed;
use super::report::{Candidate, ConfigReport, Report};
use super::settings::Settings;
use super::surface::{misfits, phase_residuals, Node, Prediction, Surface};
use crate::measured::curve::prepare_between;
use std::collections::BTreeMap;

/// Prediction straight from simulated curves (no scaling): the
/// confirmation runs, at the fitted G.
fn unscaled(obs: &[Observed], sims: &[SimCurve]) -> anyhow::Result<Prediction> {
    obs.iter()
        .zip(sims)
        .map(|(o, s)| {
            let c = prepare_between(&s.u, &s.shear, &s.normal, &o.grid, Some(o.curve.fit.levels))
                .map_err(|e| anyhow::anyhow!("confirmation run for {}: {e}", o.name))?;
            Ok((c.shear, c.normal))
        })
        .collect()
}

/// The calibrated baseline: its mu nodes (refined), the nodes and curves
/// there, the surface over them and its fit.
struct Baseline {
    mu_nodes: Vec<f64>,
    nodes: Vec<Node>,
    sims: Vec<Vec<SimCurve>>,
    surface: Surface,
    fit: Fit,
    refinement_notes: Vec<String>,
}

/// The screened and completed candidates: one report each, in
/// `Effect::ALL` order, and the fits of those evaluated.
struct Candidates {
    candidates: Vec<Candidate>,
    fitted: BTreeMap<Effect, (Fit, Surface)>,
}

/// The confirmation runs' predictions and misfits, before and after, and
/// the verdict they leave.
struct Confirmed {
    verdict: Option<Effect>,
    verdict_note: String,
    before_pred: Prediction,
    after_pred: Prediction,
    before: Vec<Misfit>,
    after: Vec<Misfit>,
}

/// The baseline's model point at (mu, G).
fn at(settings: &Settings, mu: f64, g: f64) -> ModelPoint {
    ModelPoint {
        adhesion_range: settings.adhesion_range,
        ..ModelPoint::baseline(mu, g)
    }
}

fn surface_of(mu: &[f64], nodes: &[Node]) -> Surface {
    Surface {
        mu: mu.to_vec(),
        p: vec![0.0],
        nodes: nodes.iter().map(|n| vec![n.clone()]).collect(),
    }
}

/// Runs the workflow on `obs`: calibration runs with `calibration`,
/// the final comparison with `confirmation`.
pub fn run(
    obs: &[Observed],
    settings: &Settings,
    calibration: &mut dyn ForceModel,
    confirmation: &mut dyn ForceModel,
) -> anyhow::Result<Report> {
    anyhow::ensure!(!obs.is_empty(), "no measured runs");
    let g_ref = settings.reference_shear_modulus;
    // (a) Calibrate.
    let baseline = calibrate_baseline(obs, settings, calibration)?;
    let own_mu = own_best_mu(obs, &baseline);
    // (b) Locate.
    calibration.progress(0.3, "locating the disagreement");
    let base = &baseline.fit;
    let own_pred: Prediction = (0..obs.len())
        .map(|c| baseline.surface.predict(own_mu[c].0, 0.0).swap_remove(c))
        .collect();
    let locate = locate(obs, &base.prediction, &base.per_config, &own_mu, &own_pred);
    // (c) Candidates.
    let base_gap = base.misfit.gap();
    let noise_gap = total(&obs.iter().map(Observed::noise_misfit).collect::<Vec<_>>()).gap();
    let above_noise = base_gap > settings.noise_factor * noise_gap;
    let clear = |c: &Candidate| {
        c.delta_bic > settings.evidence_bic
            && c.gap_ratio <= 1.0 - settings.min_gap_reduction
            && above_noise
    };
    let found = fit_candidates(obs, settings, calibration, &baseline, &clear)?;
    // Verdict: the best Delta BIC, if its evidence is clear.
    let mut order: Vec<usize> = (0..found.candidates.len()).collect();
    order.sort_by(|&a, &b| {
        found.candidates[b]
            .delta_bic
            .total_cmp(&found.candidates[a].delta_bic)
    });
    let ranking: Vec<Candidate> = order.iter().map(|&i| found.candidates[i].clone()).collect();
    let verdict = ranking.first().filter(|c| clear(c)).map(|c| c.effect);
    // (d) Confirm.
    let mut confirmed = confirm(
        obs,
        settings,
        calibration,
        confirmation,
        base,
        &found,
        verdict,
    )?;
    if !above_noise {
        confirmed.verdict_note = format!(
            "the baseline fits to the noise: its gap {base_gap:.4} is within {} times the \
             {noise_gap:.4} that the measurement noise alone leaves, so no effect is named",
            settings.noise_factor
        );
    }
    reject_unconfirmed(settings, &mut confirmed);
    let phases_after = phase_residuals(obs, &confirmed.after_pred);
    let (base_joint, final_joint, surface_error) =
        reported_fits(obs, settings, confirmation, &baseline, &found, &confirmed)?;
    let parameters = match confirmed.verdict {
        Some(e) => fit_parameters(e, &final_joint, g_ref),
        None => fit_parameters_base(&final_joint, g_ref),
    };
    let configurations = config_reports(obs, base, &own_mu, &locate, &phases_after, &confirmed);
    calibration.progress(1.0, "done");
    Ok(Report {
        verdict: confirmed.verdict.map_or("none", Effect::name).to_string(),
        ranking,
        parameters,
        baseline_parameters: fit_parameters_base(&base_joint, g_ref),
        residual_correlation: final_joint.correlation,
        surface_error,
        gap_before: total(&confirmed.before).gap(),
        gap_after: total(&confirmed.after).gap(),
        calibrated_gap: base_gap,
        noise_gap,
        verdict_note: confirmed.verdict_note,
        baseline_refinements: baseline.refinement_notes,
        locate,
        configurations,
        settings: format!("{settings:?}"),
    })
}

/// Step a: the baseline nodes, every mu node for every configuration, then
/// the refinement at the optimum.
fn calibrate_baseline(
    obs: &[Observed],
    settings: &Settings,
    calibration: &mut dyn ForceModel,
) -> anyhow::Result<Baseline> {
    let g_ref = settings.reference_shear_modulus;
    let nc = obs.len();
    calibration.progress(0.0, "baseline: simulating the mu nodes");
    let base_points: Vec<ModelPoint> = settings
        .mu_nodes
        .iter()
        .map(|&mu| at(settings, mu, g_ref))
        .collect();
    let sims = calibration.evaluate(&requests(obs, &base_points, |_| true))?;
    let mut mu_nodes = settings.mu_nodes.clone();
    let mut base_sims: Vec<Vec<SimCurve>> = sims.chunks(nc).map(<[SimCurve]>::to_vec).collect();
    let mut base_nodes = Vec::new();
    for chunk in &base_sims {
        base_nodes.push(Node::new(obs, chunk)?);
    }
    let mut baseline = surface_of(&mu_nodes, &base_nodes);
    let mut base = fit_surface(obs, &baseline);
    // Refinement: the forces need not be smooth in mu (the coarse runs can
    // change contact mode between nodes: measured at l_x = 1, H_c = 2.8,
    // where mu = 0.376 and 0.4 give normal forces 20% apart at u = 2.85),
    // so the optimum is simulated and becomes a node, and the fit is
    // repeated, until the interpolated gap there agrees with the simulated
    // one within `refine_tolerance` (relative), at most `refinements` times.
    let mut refinement_notes = Vec::new();
    for _ in 0..settings.refinements {
        let mu = (base.mu / 0.0025).round() * 0.0025;
        if mu_nodes
            .iter()
            .any(|m| (m - mu).abs() < settings.refine_spacing - 1e-9)
        {
            break;
        }
        calibration.progress(0.15, &format!("baseline: refining at mu = {mu:.4}"));
        let interpolated = baseline.misfit(obs, mu, 0.0).gap();
        let sims = calibration.evaluate(&requests(obs, &[at(settings, mu, g_ref)], |_| true))?;
        let node = Node::new(obs, &sims)?;
        let simulated = total(&misfits(obs, &node.prediction())).gap();
        refinement_notes.push(format!(
            "mu = {mu:.4}: interpolated gap {interpolated:.4}, simulated {simulated:.4}"
        ));
        let k = mu_nodes.partition_point(|&m| m < mu);
        mu_nodes.insert(k, mu);
        base_nodes.insert(k, node);
        base_sims.insert(k, sims);
        baseline = surface_of(&mu_nodes, &base_nodes);
        base = fit_surface(obs, &baseline);
        if (interpolated - simulated).abs() <= settings.refine_tolerance * simulated {
            break;
        }
    }
    Ok(Baseline {
        mu_nodes,
        nodes: base_nodes,
        sims: base_sims,
        surface: baseline,
        fit: base,
        refinement_notes,
    })
}

/// Each configuration's own best mu at the calibrated G, with its standard
/// error from the curvature of that run's SSE.
fn own_best_mu(obs: &[Observed], baseline: &Baseline) -> Vec<(f64, f64)> {
    let (surface, mu_nodes) = (&baseline.surface, &baseline.mu_nodes);
    (0..obs.len())
        .map(|c| {
            let one = |mu: f64| {
                let pred = surface.predict(mu, 0.0);
                misfits(&obs[c..=c], &pred[c..=c])[0].sse
            };
            let (mu, _, _) = surface.minimise(|mu, _| one(mu));
            let h = 0.01 * (mu_nodes[mu_nodes.len() - 1] - mu_nodes[0]);
            let curv = (one(mu + h) - 2.0 * one(mu) + one(mu - h)) / (h * h);
            let m = misfits(&obs[c..=c], &surface.predict(mu, 0.0)[c..=c])[0];
            let se = (2.0 * m.sse / (m.n.saturating_sub(1)).max(1) as f64 / curv).sqrt();
            (mu, se)
        })
        .collect()
}

/// Step c, in two rounds. Screen: every candidate on its screening values
/// only (module docs), all runs in one batch. Complete: the best screened
/// candidate, if its evidence is already `clear`, gets its remaining values
/// and is refitted. Both rounds use the mu nodes of `candidate_mu_indices`.
fn fit_candidates(
    obs: &[Observed],
    settings: &Settings,
    calibration: &mut dyn ForceModel,
    baseline: &Baseline,
    clear: &dyn Fn(&Candidate) -> bool,
) -> anyhow::Result<Candidates> {
    let g_ref = settings.reference_shear_modulus;
    let base_pred = &baseline.fit.prediction;
    calibration.progress(0.35, "candidates: screening");
    let cand = CandidateGrid::new(
        settings,
        &baseline.mu_nodes,
        &baseline.nodes,
        &baseline.sims,
    );
    let mut runs: Vec<CandidateRuns> = Effect::ALL.iter().map(|&e| CandidateRuns::new(e)).collect();
    let screen: Vec<Vec<f64>> = Effect::ALL
        .iter()
        .map(|&e| settings.candidate_values(e, true))
        .collect();
    let lists: Vec<Vec<Request>> = runs
        .iter()
        .zip(&screen)
        .map(|(r, v)| cand.requests(obs, settings, r.effect, v))
        .collect();
    let outcomes = calibration.evaluate_many(&lists);
    let mut found = Candidates {
        candidates: Vec::new(),
        fitted: BTreeMap::new(),
    };
    for ((r, values), (reqs, outcome)) in
        runs.iter_mut().zip(&screen).zip(lists.iter().zip(outcomes))
    {
        let effect = r.effect;
        if reqs.is_empty() {
            found.candidates.push(Candidate::not_applicable(
                effect,
                format!(
                    "no configuration has l_z above {}: the tips cannot reach the opposite \
                     substrate, and the switch changes nothing there (verified)",
                    settings.tip_lz
                ),
            ));
            continue;
        }
        match outcome {
            Ok(curves) => r.add(obs, settings, &cand, values, curves),
            Err(e) => {
                found.candidates.push(Candidate::not_applicable(
                    effect,
                    format!("not evaluated: its simulations failed: {e:#}"),
                ));
                continue;
            }
        }
        let (fit, surface) = r.fit(obs, &cand)?;
        found
            .candidates
            .push(candidate(obs, effect, &fit, &surface, base_pred, g_ref));
        found.fitted.insert(effect, (fit, surface));
    }
    complete_best(
        obs,
        settings,
        calibration,
        &cand,
        &mut runs,
        &screen,
        &mut found,
        clear,
        base_pred,
    )?;
    Ok(found)
}

/// Completes the best screened candidate, if its evidence is `clear`: its
/// remaining values, simulated, and the candidate refitted.
#[allow(clippy::too_many_arguments)]
fn complete_best(
    obs: &[Observed],
    settings: &Settings,
    calibration: &mut dyn ForceModel,
    cand: &CandidateGrid,
    runs: &mut [CandidateRuns],
    screen: &[Vec<f64>],
    found: &mut Candidates,
    clear: &dyn Fn(&Candidate) -> bool,
    base_pred: &Prediction,
) -> anyhow::Result<()> {
    let g_ref = settings.reference_shear_modulus;
    let candidates = &mut found.candidates;
    let best = (0..candidates.len())
        .max_by(|&a, &b| candidates[a].delta_bic.total_cmp(&candidates[b].delta_bic));
    let Some(b) = best.filter(|&b| clear(&candidates[b])) else {
        return Ok(());
    };
    let effect = candidates[b].effect;
    let k = Effect::ALL
        .iter()
        .position(|&e| e == effect)
        .expect("one of ALL");
    let rest: Vec<f64> = settings
        .candidate_values(effect, false)
        .into_iter()
        .filter(|v| !screen[k].contains(v))
        .collect();
    if rest.is_empty() {
        return Ok(());
    }
    calibration.progress(0.6, &format!("candidates: completing {}", effect.name()));
    let reqs = cand.requests(obs, settings, effect, &rest);
    let r = &mut runs[k];
    match calibration.evaluate(&reqs) {
        Ok(curves) => {
            r.add(obs, settings, cand, &rest, curves);
            let (fit, surface) = r.fit(obs, cand)?;
            candidates[b] = candidate(obs, effect, &fit, &surface, base_pred, g_ref);
            found.fitted.insert(effect, (fit, surface));
        }
        Err(e) => {
            candidates[b].note = format!(
                "{}; its remaining values {rest:?} were not evaluated: their \
                 simulations failed: {e:#}",
                candidates[b].note
            );
        }
    }
    Ok(())
}

/// Step d: the baseline and the named model at the fitted values with the
/// confirmation model.
fn confirm(
    obs: &[Observed],
    settings: &Settings,
    calibration: &mut dyn ForceModel,
    confirmation: &mut dyn ForceModel,
    base: &Fit,
    found: &Candidates,
    verdict: Option<Effect>,
) -> anyhow::Result<Confirmed> {
    let g_ref = settings.reference_shear_modulus;
    let nc = obs.len();
    calibration.progress(0.8, "confirming at the final mesh");
    let base_point = at(settings, base.mu, base.scale * g_ref);
    let improved_point = verdict.map(|e| {
        let (f, _) = &found.fitted[&e];
        at(settings, f.mu, f.scale * g_ref).with(e, f.scale * f.p)
    });
    let mut runs = requests(obs, &[base_point], |_| true);
    if let Some(p) = improved_point {
        runs.extend(requests(obs, &[p], |_| true));
    }
    let sims = confirmation.evaluate(&runs)?;
    let before_pred = unscaled(obs, &sims[..nc])?;
    let after_pred = match improved_point {
        Some(_) => unscaled(obs, &sims[nc..])?,
        None => before_pred.clone(),
    };
    Ok(Confirmed {
        verdict,
        verdict_note: String::new(),
        before: misfits(obs, &before_pred),
        after: misfits(obs, &after_pred),
        before_pred,
        after_pred,
    })
}

/// The joint fits the reported values come from (see [`super::interval`]),
/// of the baseline and of the final model (the baseline for no verdict),
/// and the final surface's error at the final optimum (RMS over the RMS
/// measured force).
///
/// Each is fitted on its surface corrected by the surface's error where a
/// simulation exists: first the confirmation run at the evidence fit's
/// optimum. The joint optimum lies elsewhere (on the hidden-adhesion data
/// W 1.43 against the evidence fit's 1.31 J/m^2) and the interpolation
/// error changes along the way, so the final model is simulated again at
/// its joint optimum and refitted with the error there, up to
/// `parameter_refinements` times (hidden adhesion, true W 1.5 and mu 0.4:
/// W 1.435 and mu 0.4045 with the confirmation run's correction alone,
/// whose intervals missed both truths; 1.475 and 0.4013 after two
/// refinements). Each refinement's step
/// widens the intervals, as the bound of what the next would remove.
fn reported_fits(
    obs: &[Observed],
    settings: &Settings,
    confirmation: &mut dyn ForceModel,
    baseline: &Baseline,
    found: &Candidates,
    c: &Confirmed,
) -> anyhow::Result<(JointFit, JointFit, f64)> {
    let base_error = surface_error(&c.before_pred, &baseline.fit.prediction);
    let base_joint = joint_fit(obs, &baseline.surface, 2, Some(&base_error));
    let (surface, k, mut error, effect) = match c.verdict {
        Some(e) => {
            let (fit, surface) = &found.fitted[&e];
            (
                surface,
                3,
                surface_error(&c.after_pred, &fit.prediction),
                Some(e),
            )
        }
        None => (&baseline.surface, 2, base_error, None),
    };
    let mut current = joint_fit(obs, surface, k, Some(&error));
    for _ in 0..settings.parameter_refinements {
        confirmation.progress(0.9, "refining the parameters at the joint optimum");
        error = error_at(obs, settings, confirmation, surface, &current, effect)?;
        let next = joint_fit(obs, surface, k, Some(&error));
        let moved = current.steps_to(&next);
        let settled = moved
            .iter()
            .zip(next.half_widths())
            .all(|(m, h)| *m <= 0.25 * h);
        current = next.widened(moved);
        if settled {
            break;
        }
    }
    let base_joint = if effect.is_none() {
        current
    } else {
        base_joint
    };
    Ok((base_joint, current, relative_rms(obs, &error)))
}

/// The surface's error at the joint optimum `j` of the final model
/// (`effect`, None for the baseline): a simulation there with the
/// confirmation model minus the surface's prediction. The run is at G =
/// lambda times the surface's; the surface's forces at its own scale are
/// the run's over lambda.
fn error_at(
    obs: &[Observed],
    settings: &Settings,
    confirmation: &mut dyn ForceModel,
    surface: &Surface,
    j: &JointFit,
    effect: Option<Effect>,
) -> anyhow::Result<Prediction> {
    let g_ref = settings.reference_shear_modulus;
    let mut point = at(settings, j.mu, j.scale * g_ref);
    if let Some(e) = effect {
        point = point.with(e, j.scale * j.p);
    }
    let sims = confirmation.evaluate(&requests(obs, &[point], |_| true))?;
    let simulated: Prediction = unscaled(obs, &sims)?
        .into_iter()
        .map(|(sh, no)| {
            let over = |v: Vec<Option<f64>>| -> Vec<Option<f64>> {
                v.into_iter().map(|x| x.map(|y| y / j.lambda)).collect()
            };
            (over(sh), over(no))
        })
        .collect();
    Ok(surface_error(&simulated, &surface.predict(j.mu, j.p)))
}

/// RMS of `error` over the RMS measured force at the same points.
fn relative_rms(obs: &[Observed], error: &Prediction) -> f64 {
    let mut m = Misfit::default();
    for (o, (es, en)) in obs.iter().zip(error) {
        for (e, f) in es
            .iter()
            .zip(&o.curve.shear)
            .chain(en.iter().zip(&o.curve.normal))
        {
            if let (Some(e), Some(f)) = (e, f) {
                m.sse += e * e;
                m.norm += f * f;
                m.n += 1;
            }
        }
    }
    m.gap()
}

/// The named effect must also shrink the simulated gap clearly; an
/// improvement seen only through the interpolation is not evidence.
fn reject_unconfirmed(settings: &Settings, c: &mut Confirmed) {
    let Some(e) = c.verdict else {
        return;
    };
    let (b, a) = (total(&c.before).gap(), total(&c.after).gap());
    if a > (1.0 - settings.min_gap_reduction) * b {
        c.verdict_note = format!(
            "{} looked better on the interpolated nodes, but its confirmation runs gave a \
             gap of {a:.4} against the baseline's {b:.4}: not confirmed",
            e.name()
        );
        c.verdict = None;
        c.after = c.before.clone();
        c.after_pred = c.before_pred.clone();
    }
}

/// The report's rows, one per configuration.
fn config_reports(
    obs: &[Observed],
    base: &Fit,
    own_mu: &[(f64, f64)],
    locate: &super::report::Locate,
    phases_after: &[[Option<f64>; 4]],
    c: &Confirmed,
) -> Vec<ConfigReport> {
    obs.iter()
        .enumerate()
        .map(|(k, o)| ConfigReport {
            name: o.name.clone(),
            lx: o.config.lx,
            hc: o.config.hc,
            lz: o.config.lz(),
            best_mu: own_mu[k].0,
            best_mu_se: own_mu[k].1,
            gap_before: c.before[k].gap(),
            gap_after: c.after[k].gap(),
            calibrated_gap: base.per_config[k].gap(),
            phase_residuals_before: locate.phases[k],
            phase_residuals_after: phases_after[k],
            peak_reached: o.peak_reached,
            masked_jumps: o.curve.jumps.len(),
            grid: o.grid.clone(),
            measured: (o.curve.shear.clone(), o.curve.normal.clone()),
            baseline: c.before_pred[k].clone(),
            improved: c.after_pred[k].clone(),
        })
        .collect()
}
