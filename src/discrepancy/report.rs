//! The workflow's report: `report.json` (the required fields: `verdict`,
//! `ranking`, `parameters`, `gap_before`, `gap_after`, and the same per
//! configuration), `report.md` for people, and SVG plots (measured vs
//! baseline vs improved per configuration, the residual map, each
//! configuration's best mu against l_x).

use super::interval::Interval;
use super::model::Effect;
use super::observed::Phase;
use crate::plot::{line_plot, Series, PALETTE};
use crate::text;
use anyhow::Context;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::{self, Write as _};
use std::path::Path;

/// A fitted value with its standard error and 95% interval (None where
/// not estimated; see [`super::interval`] for how).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ParameterValue {
    pub value: f64,
    pub uncertainty: Option<f64>,
    pub units: String,
    pub interval: Option<Interval>,
    /// False when the interval spans the whole simulated range: the data
    /// do not determine the parameter.
    pub identifiable: bool,
}

impl ParameterValue {
    pub fn new(value: f64, uncertainty: f64, units: &str) -> ParameterValue {
        ParameterValue {
            value,
            uncertainty: uncertainty.is_finite().then_some(uncertainty),
            units: units.into(),
            interval: None,
            identifiable: true,
        }
    }

    pub fn with_interval(mut self, interval: Option<Interval>) -> ParameterValue {
        self.identifiable = interval.is_none_or(|i| i.identifiable());
        self.interval = interval;
        self
    }
}

/// One candidate's evidence.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Candidate {
    pub effect: Effect,
    /// Whether it could be tested on these data.
    pub applicable: bool,
    pub parameters: BTreeMap<String, ParameterValue>,
    /// Overall gap of the calibrated fit (RMS residual over RMS force).
    pub gap: f64,
    pub gap_per_configuration: Vec<f64>,
    pub aic: f64,
    pub bic: f64,
    /// BIC of the baseline minus this candidate's (> 0: better), both over
    /// the points both predict.
    pub delta_bic: f64,
    /// This candidate's gap over the baseline's, both over the points both
    /// predict (< 1: better).
    pub gap_ratio: f64,
    /// The optimum lies on the edge of the searched parameter box.
    pub at_edge: bool,
    pub note: String,
}

impl Candidate {
    #[allow(clippy::too_many_arguments)]
    pub fn fitted(
        effect: Effect,
        parameters: &BTreeMap<String, ParameterValue>,
        gap: f64,
        gap_per_configuration: Vec<f64>,
        aic: f64,
        bic: f64,
        delta_bic: f64,
        gap_ratio: f64,
        at_edge: bool,
    ) -> Candidate {
        Candidate {
            effect,
            applicable: true,
            parameters: parameters.clone(),
            gap,
            gap_per_configuration,
            aic,
            bic,
            delta_bic,
            gap_ratio,
            at_edge,
            note: if at_edge {
                "the optimum lies on the edge of the searched parameter range".into()
            } else {
                String::new()
            },
        }
    }

    pub fn not_applicable(effect: Effect, note: String) -> Candidate {
        Candidate {
            effect,
            applicable: false,
            parameters: BTreeMap::new(),
            gap: f64::NAN,
            gap_per_configuration: Vec::new(),
            aic: f64::NAN,
            bic: f64::NAN,
            delta_bic: f64::NEG_INFINITY,
            gap_ratio: f64::NAN,
            at_edge: false,
            note,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SignatureKind {
    BestMuTrendsWithLx,
    TensileNormalForceBeforeSeparation,
    ExcessForceOnlyAtLz1,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Signature {
    pub kind: SignatureKind,
    pub present: bool,
    pub value: f64,
    pub text: String,
}

/// Where the baseline disagrees.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Locate {
    /// The configuration and phase with the largest residual of the
    /// baseline at the configuration's own best mu (structural misfit).
    pub largest_configuration: String,
    pub largest_phase: Phase,
    pub largest_value: f64,
    /// Per configuration: RMS residual per phase (rise, A to B, past B,
    /// separation) over the configuration's RMS force; null = no data.
    pub phases: Vec<[Option<f64>; 4]>,
    /// Per configuration: the calibrated baseline's gap.
    pub gaps: Vec<f64>,
    /// The same at each configuration's own best mu.
    pub own_mu_phases: Vec<[Option<f64>; 4]>,
    pub own_mu_gaps: Vec<f64>,
    pub signatures: Vec<Signature>,
}

/// (shear, normal) on a grid.
pub type Curves = (Vec<Option<f64>>, Vec<Option<f64>>);

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ConfigReport {
    pub name: String,
    pub lx: f64,
    pub hc: f64,
    pub lz: f64,
    /// This configuration's own best mu at the calibrated G (diagnostic).
    pub best_mu: f64,
    pub best_mu_se: f64,
    pub gap_before: f64,
    pub gap_after: f64,
    /// Gap of the calibrated baseline surrogate (calibration mesh).
    pub calibrated_gap: f64,
    pub phase_residuals_before: [Option<f64>; 4],
    pub phase_residuals_after: [Option<f64>; 4],
    pub peak_reached: bool,
    pub masked_jumps: usize,
    #[serde(skip)]
    pub grid: Vec<f64>,
    #[serde(skip)]
    pub measured: Curves,
    #[serde(skip)]
    pub baseline: Curves,
    #[serde(skip)]
    pub improved: Curves,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    /// `adhesion`, `interfacial_shear_strength`, `tip_substrate_contact` or `none`.
    pub verdict: String,
    pub ranking: Vec<Candidate>,
    /// The final model's fitted values (the baseline's for `none`).
    pub parameters: BTreeMap<String, ParameterValue>,
    pub baseline_parameters: BTreeMap<String, ParameterValue>,
    /// Lag-1 autocorrelation of the final fit's residuals along the curves,
    /// behind its intervals (their variance inflation is (1 + r) / (1 - r)).
    pub residual_correlation: f64,
    /// The final surface's error at the reported optimum: a simulation
    /// there against the interpolation, RMS over the RMS measured force.
    pub surface_error: f64,
    /// Overall gap of the confirmed baseline and of the confirmed final model.
    pub gap_before: f64,
    pub gap_after: f64,
    /// Overall gap of the calibrated baseline surrogate.
    pub calibrated_gap: f64,
    /// The gap the measurement noise alone leaves (the floor no model can
    /// beat).
    pub noise_gap: f64,
    /// Why a candidate with evidence on the nodes was not named (empty when
    /// none was dismissed).
    pub verdict_note: String,
    /// The baseline's refinement steps (interpolated vs simulated gap).
    pub baseline_refinements: Vec<String>,
    pub locate: Locate,
    pub configurations: Vec<ConfigReport>,
    /// The workflow's settings.
    pub settings: String,
}

fn or_dash(v: Option<f64>) -> String {
    v.map_or("-".into(), |x| format!("{x:.3}"))
}

/// `report.md`.
pub fn markdown(r: &Report) -> String {
    text::build(|s| {
        summary(s, r)?;
        parameters(s, r)?;
        disagreement(s, r)?;
        candidates(s, r)?;
        gaps(s, r)?;
        writeln!(s, "\nSettings: `{}`", r.settings)
    })
}

/// The verdict, the overall gaps and the baseline's refinements.
fn summary(s: &mut String, r: &Report) -> fmt::Result {
    writeln!(s, "# Discrepancy report\n")?;
    writeln!(
        s,
        "**Verdict: {}.** Overall gap (RMS force residual over RMS force) {:.4} with the \
         baseline, {:.4} with the final model; the measurement noise alone leaves {:.4}.\n",
        r.verdict, r.gap_before, r.gap_after, r.noise_gap
    )?;
    if !r.verdict_note.is_empty() {
        writeln!(s, "{}\n", r.verdict_note)?;
    }
    for note in &r.baseline_refinements {
        writeln!(s, "- baseline refinement at {note}")?;
    }
    Ok(())
}

/// The fitted parameters with their 95% intervals and standard errors.
fn parameters(s: &mut String, r: &Report) -> fmt::Result {
    writeln!(
        s,
        "## Parameters\n\n| name | value | 95% interval | standard error | units |\n\
         |---|---|---|---|---|"
    )?;
    for (k, v) in &r.parameters {
        writeln!(
            s,
            "| {k} | {:.5} | {} | {} | {} |",
            v.value,
            interval_text(v),
            or_dash(v.uncertainty),
            v.units
        )?;
    }
    writeln!(
        s,
        "\nValues and 95% intervals come from a joint least-squares fit of mu, the effect's \
         parameter and G (one force scale over every point) on the named model's surface; \
         the intervals are profile-likelihood intervals with the residual variance inflated \
         for the residuals' correlation along each curve (the grid points are not \
         independent). An end marked < or > is the end of the simulated range: the bound \
         lies beyond it; a parameter open at both ends is not identifiable from these data. \
         The standard error is half the interval's width over 1.96. Residual correlation \
         {:.3}: variance inflated {:.1} times. The surface's error at the optimum (a \
         simulation there against the interpolation, which the fit corrects for): {:.4} of \
         the RMS force.\n",
        r.residual_correlation,
        (1.0 + r.residual_correlation) / (1.0 - r.residual_correlation),
        r.surface_error
    )?;
    Ok(())
}

/// "[lower, upper]", with "<" or ">" at an end that is the simulated
/// range's, and "(not identifiable)" when both are.
fn interval_text(v: &ParameterValue) -> String {
    let Some(i) = v.interval else {
        return "-".into();
    };
    let lower = if i.lower_open { "<" } else { "" };
    let upper = if i.upper_open { ">" } else { "" };
    let text = format!("[{lower}{:.5}, {upper}{:.5}]", i.lower, i.upper);
    if v.identifiable {
        text
    } else {
        format!("{text} (not identifiable)")
    }
}

/// Where the baseline disagrees: per configuration and phase, and the
/// signatures.
fn disagreement(s: &mut String, r: &Report) -> fmt::Result {
    writeln!(s, "## Where the baseline disagrees\n")?;
    writeln!(
        s,
        "Largest structural misfit (the baseline at each configuration's own best mu): {} in \
         phase `{}` ({:.3} of its RMS force). The table shows the calibrated baseline (one mu \
         for all) by phase, normalized by each configuration's RMS force.\n",
        r.locate.largest_configuration,
        r.locate.largest_phase.name(),
        r.locate.largest_value
    )?;
    writeln!(
        s,
        "| run | l_x | H_c | own best mu | gap at own mu | gap | rise to A | A to B | past B \
         | separation |\n|---|---|---|---|---|---|---|---|---|---|"
    )?;
    for (c, cfg) in r.configurations.iter().enumerate() {
        let p = &r.locate.phases[c];
        writeln!(
            s,
            "| {} | {} | {} | {:.3} | {:.4} | {:.4} | {} | {} | {} | {} |",
            cfg.name,
            cfg.lx,
            cfg.hc,
            cfg.best_mu,
            r.locate.own_mu_gaps[c],
            r.locate.gaps[c],
            or_dash(p[0]),
            or_dash(p[1]),
            or_dash(p[2]),
            or_dash(p[3])
        )?;
    }
    writeln!(s, "\nSignatures:\n")?;
    for sig in &r.locate.signatures {
        let mark = if sig.present { "present" } else { "absent" };
        writeln!(s, "- `{:?}` {mark}: {}", sig.kind, sig.text)?;
    }
    Ok(())
}

/// The ranked candidates.
fn candidates(s: &mut String, r: &Report) -> fmt::Result {
    writeln!(
        s,
        "\n## Candidates\n\nDelta BIC and the gap ratio compare each candidate with the baseline \
         on the points both predict.\n\n| rank | effect | gap | gap / baseline's | Delta BIC | \
         parameters | note |\n|---|---|---|---|---|---|---|"
    )?;
    for (i, c) in r.ranking.iter().enumerate() {
        let params: Vec<String> = c
            .parameters
            .iter()
            .map(|(k, v)| format!("{k} = {:.4}", v.value))
            .collect();
        writeln!(
            s,
            "| {} | {} | {:.4} | {:.3} | {:.1} | {} | {} |",
            i + 1,
            c.effect.name(),
            c.gap,
            c.gap_ratio,
            c.delta_bic,
            params.join(", "),
            c.note
        )?;
    }
    Ok(())
}

/// The gaps of the confirmation runs per configuration.
fn gaps(s: &mut String, r: &Report) -> fmt::Result {
    writeln!(
        s,
        "\n## Gap per configuration (confirmation runs)\n\n| run | before | after |\n|---|---|---|"
    )?;
    for cfg in &r.configurations {
        writeln!(
            s,
            "| {} | {:.4} | {:.4} |",
            cfg.name, cfg.gap_before, cfg.gap_after
        )?;
    }
    Ok(())
}

fn values(v: &[Option<f64>]) -> Vec<f64> {
    v.iter().map(|x| x.unwrap_or(f64::NAN)).collect()
}

/// Writes `report.json`, `report.md` and the SVG plots into `dir`.
pub fn write(dir: &Path, r: &Report) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let put = |name: &str, text: String| {
        let path = dir.join(name);
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))
    };
    put("report.json", serde_json::to_string_pretty(r)? + "\n")?;
    put("report.md", markdown(r))?;
    for (c, cfg) in r.configurations.iter().enumerate() {
        let data = [
            (values(&cfg.measured.0), "measured F_s", PALETTE[7], false),
            (values(&cfg.baseline.0), "baseline F_s", PALETTE[0], true),
            (values(&cfg.improved.0), "final F_s", PALETTE[1], false),
            (values(&cfg.measured.1), "measured F_n", PALETTE[5], false),
            (values(&cfg.baseline.1), "baseline F_n", PALETTE[2], true),
            (values(&cfg.improved.1), "final F_n", PALETTE[3], false),
        ];
        let series: Vec<Series> = data
            .iter()
            .map(|(y, label, color, dashed)| Series {
                label: label.to_string(),
                x: &cfg.grid,
                y,
                color,
                dashed: *dashed,
            })
            .collect();
        let title = format!("{}: l_x = {}, H_c = {} mm", cfg.name, cfg.lx, cfg.hc);
        put(
            &format!("config-{c}.svg"),
            line_plot(
                &title,
                "u from the aligned origin (mm)",
                "force (N)",
                &series,
            ),
        )?;
    }
    // Residual map: each configuration's phase residuals, one curve per
    // configuration over the phase index.
    let phase_x: Vec<f64> = (1..=4).map(f64::from).collect();
    let rows: Vec<Vec<f64>> = r
        .locate
        .phases
        .iter()
        .map(|p| p.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
        .collect();
    let series: Vec<Series> = rows
        .iter()
        .enumerate()
        .map(|(c, y)| Series {
            label: r.configurations[c].name.clone(),
            x: &phase_x,
            y,
            color: PALETTE[c % PALETTE.len()],
            dashed: false,
        })
        .collect();
    put(
        "residual-map.svg",
        line_plot(
            "baseline residuals by phase (1 rise to A, 2 A to B, 3 past B, 4 separation)",
            "phase",
            "RMS residual / RMS force",
            &series,
        ),
    )?;
    // Best mu against l_x.
    let mut pts: Vec<(f64, f64)> = r.configurations.iter().map(|c| (c.lx, c.best_mu)).collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (x, y): (Vec<f64>, Vec<f64>) = pts.into_iter().unzip();
    let common = vec![r.baseline_parameters["mu"].value; x.len()];
    put(
        "best-mu.svg",
        line_plot(
            "each configuration's best mu (baseline, calibrated G)",
            "l_x",
            "mu",
            &[
                Series {
                    label: "own best mu".into(),
                    x: &x,
                    y: &y,
                    color: PALETTE[1],
                    dashed: false,
                },
                Series {
                    label: "one mu for all".into(),
                    x: &x,
                    y: &common,
                    color: PALETTE[0],
                    dashed: true,
                },
            ],
        ),
    )?;
    Ok(())
}
