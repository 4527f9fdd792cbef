//! A discrepancy workflow as it is posted (`POST /v1/discrepancy`): the
//! measured files' texts and the mesh options, checked in full before the
//! workflow is accepted, so that nothing that can be known at submission
//! fails later: every file parses and aligns ([`observe`]), its header
//! holds only values the model uses (`radius` must be the model's pillar
//! radius; `speed` becomes the jobs' driving speed), the meshes are in
//! range and consistent, every configuration's simulations are valid jobs,
//! and the most simulations the workflow can run is within the sweep limit.
//! The runner checks the stored request again the same way before it runs.

use super::model::{Effect, ModelPoint};
use super::observed::{observe, Observed};
use super::settings::Settings;
use crate::measured::{Configuration, MeasuredRun};
use crate::params::JobParams;
use crate::queue_model::job_params;
use serde::{Deserialize, Serialize};
use spp_solver::mesh::SppGeometry;
use utoipa::ToSchema;

/// Grid step (mm) and simulated travel margin (mm) of the observed runs.
const GRID_STEP: f64 = 0.2;
const TRAVEL_MARGIN: f64 = 0.6;

/// A posted measured file.
#[derive(Clone, Debug, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct MeasuredFile {
    /// At most 200 characters, no control characters, each name once.
    pub name: String,
    /// The tribometer file's text (SPEC section 8).
    pub text: String,
}

/// The body of `POST /v1/discrepancy`; meshes in mm (sizes in [0.1, 1],
/// substrate elements in [mesh size, 3]), defaults on [`Plan`].
#[derive(Clone, Debug, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct WorkflowRequest {
    pub files: Vec<MeasuredFile>,
    /// Element size of the calibration runs (default 0.75 mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh_size: Option<f64>,
    /// Largest substrate element of the calibration runs (default 2 mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub substrate_element: Option<f64>,
    /// Element size of the confirmation runs (default: the calibration's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub final_mesh_size: Option<f64>,
    /// Largest substrate element of the confirmation runs (default: the
    /// calibration's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub final_substrate_element: Option<f64>,
}

/// What one workflow may ask for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RequestLimits {
    /// Most measured files.
    pub max_files: usize,
    /// Most simulations (the sweep limit).
    pub max_jobs: usize,
}

/// A validated request: the observed runs and the two meshes
/// (element size in the pillars, largest substrate element; mm).
#[derive(Clone, Debug)]
pub struct Plan {
    pub observed: Vec<Observed>,
    pub calibration: (f64, f64),
    pub confirmation: (f64, f64),
    /// Most simulations the workflow can run.
    pub max_jobs: usize,
}

/// Why a request is refused.
#[derive(Debug, thiserror::Error)]
pub enum RequestError {
    #[error("`files` is empty: post at least one measured file")]
    NoFiles,
    #[error("{count} measured files, more than the limit of {max}")]
    TooManyFiles { count: usize, max: usize },
    #[error("files[{index}]: the name {reason}")]
    BadName { index: usize, reason: String },
    #[error("two files are named {name:?}: the name identifies a run in the report")]
    DuplicateName { name: String },
    #[error("{message}")]
    File { name: String, message: String },
    #[error(
        "{name}: header `radius = {radius}` mm, but the simulated pillars have R = {model} mm \
         (the model's geometry); only files of R = {model} mm can be compared"
    )]
    Radius {
        name: String,
        radius: f64,
        model: f64,
    },
    #[error("{field} = {value} is outside the allowed range {allowed}")]
    Mesh {
        field: &'static str,
        value: f64,
        allowed: String,
    },
    #[error("{name}: its simulations would not be valid jobs: {errors}")]
    Job { name: String, errors: String },
    #[error(
        "the workflow could run up to {count} simulations ({per_file} per file), more than the \
         limit of {max}: post fewer files"
    )]
    TooManyJobs {
        count: usize,
        per_file: usize,
        max: usize,
    },
}

impl RequestError {
    /// The request field the error is about, if one.
    pub fn field(&self) -> Option<String> {
        match self {
            RequestError::NoFiles | RequestError::TooManyFiles { .. } => Some("files".into()),
            RequestError::BadName { index, .. } => Some(format!("files[{index}].name")),
            RequestError::DuplicateName { name }
            | RequestError::File { name, .. }
            | RequestError::Radius { name, .. }
            | RequestError::Job { name, .. } => Some(format!("files[{name}]")),
            RequestError::Mesh { field, .. } => Some((*field).to_string()),
            RequestError::TooManyJobs { .. } => None,
        }
    }
}

/// Most simulations the workflow runs per configuration (measured file):
/// the baseline's mu nodes and refinements, on each of them every
/// candidate's screening values and the completion of the best one, the
/// two confirmation runs, and the final model's runs at its joint optimum.
/// Candidates run on a subset of the baseline's nodes, so this is an upper
/// bound.
pub fn max_jobs_per_configuration(s: &Settings) -> usize {
    let nodes = s.mu_nodes.len() + s.refinements;
    let screen: usize = Effect::ALL
        .iter()
        .map(|&e| s.candidate_values(e, true).len())
        .sum();
    let complete = Effect::ALL
        .iter()
        .map(|&e| {
            let all = s.candidate_values(e, false).len();
            all.saturating_sub(s.candidate_values(e, true).len())
        })
        .max()
        .unwrap_or(0);
    // The confirmation runs (baseline and named model) and the final
    // model's runs at its joint optimum.
    nodes + nodes * (screen + complete) + 2 + s.parameter_refinements
}

/// Why `name` cannot name a run: the rule of sweep names (reports are
/// Markdown and SVG; a NUL or an escape would break them).
pub fn name_problem(name: &str) -> Option<String> {
    crate::sweep::name_problem(name)
}

fn mesh_value(
    value: Option<f64>,
    default: f64,
    field: &'static str,
    lo: f64,
    hi: f64,
) -> Result<f64, RequestError> {
    let v = value.unwrap_or(default) + 0.0;
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(RequestError::Mesh {
            field,
            value: v,
            allowed: format!("[{lo}, {hi}] mm"),
        })
    }
}

/// A mesh pair: the pillar element size in [0.1, 1] mm, the substrate's
/// largest element in [size, 3] mm (as jobs require).
fn mesh_pair(
    size: (Option<f64>, f64, &'static str),
    substrate: (Option<f64>, f64, &'static str),
) -> Result<(f64, f64), RequestError> {
    let s = mesh_value(size.0, size.1, size.2, 0.1, 1.0)?;
    let h = mesh_value(substrate.0, substrate.1, substrate.2, s, 3.0)?;
    Ok((s, h))
}

/// The model points a configuration's jobs take at their extremes: the
/// smallest and largest mu node with every candidate at its largest value.
fn extreme_points(s: &Settings) -> Vec<ModelPoint> {
    let g = s.reference_shear_modulus;
    let lo = s.mu_nodes.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = s.mu_nodes.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    [lo, hi]
        .into_iter()
        .flat_map(|mu| {
            let base = ModelPoint {
                adhesion_range: s.adhesion_range,
                ..ModelPoint::baseline(mu, g)
            };
            let mut all = base;
            for e in Effect::ALL {
                if let Some(&v) = s.candidate_values(e, false).last() {
                    all = all.with(e, v);
                }
            }
            [base, all]
        })
        .collect()
}

fn check_jobs(o: &Observed, s: &Settings, meshes: [(f64, f64); 2]) -> Result<(), RequestError> {
    let mut errors: Vec<String> = Vec::new();
    for mesh in meshes {
        for point in extreme_points(s) {
            let job: JobParams = job_params(&o.config, &point, o.travel, mesh);
            if let Err(e) = job.validate() {
                for e in e {
                    let text = e.to_string();
                    if !errors.contains(&text) {
                        errors.push(text);
                    }
                }
            }
        }
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(RequestError::Job {
            name: o.name.clone(),
            errors: errors.join("; "),
        })
    }
}

/// The run's `radius` header must be the model's pillar radius: the
/// simulations cannot take another.
pub fn check_model_geometry(name: &str, c: &Configuration) -> Result<(), RequestError> {
    let model = SppGeometry::default().radius;
    if (c.radius - model).abs() > 1e-9 * model {
        return Err(RequestError::Radius {
            name: name.to_string(),
            radius: c.radius,
            model,
        });
    }
    Ok(())
}

/// One measured file parsed, checked against the model, and aligned.
pub fn observe_file(name: &str, text: &str) -> Result<Observed, RequestError> {
    let bad = |message: String| RequestError::File {
        name: name.to_string(),
        message,
    };
    let run = MeasuredRun::parse(name, text).map_err(|e| bad(e.to_string()))?;
    let config = run.configuration().map_err(|e| bad(e.to_string()))?;
    check_model_geometry(name, &config)?;
    observe(&run, GRID_STEP, TRAVEL_MARGIN).map_err(|e| bad(e.to_string()))
}

impl WorkflowRequest {
    fn check_files(&self, limits: &RequestLimits) -> Result<(), RequestError> {
        if self.files.is_empty() {
            return Err(RequestError::NoFiles);
        }
        if self.files.len() > limits.max_files {
            return Err(RequestError::TooManyFiles {
                count: self.files.len(),
                max: limits.max_files,
            });
        }
        let mut seen = std::collections::BTreeSet::new();
        for (index, f) in self.files.iter().enumerate() {
            if let Some(reason) = name_problem(&f.name) {
                return Err(RequestError::BadName { index, reason });
            }
            if !seen.insert(f.name.as_str()) {
                return Err(RequestError::DuplicateName {
                    name: f.name.clone(),
                });
            }
        }
        Ok(())
    }

    fn meshes(&self) -> Result<[(f64, f64); 2], RequestError> {
        let calibration = mesh_pair(
            (self.mesh_size, 0.75, "mesh_size"),
            (self.substrate_element, 2.0, "substrate_element"),
        )?;
        let confirmation = mesh_pair(
            (self.final_mesh_size, calibration.0, "final_mesh_size"),
            (
                self.final_substrate_element,
                calibration
                    .1
                    .max(self.final_mesh_size.unwrap_or(calibration.0)),
                "final_substrate_element",
            ),
        )?;
        Ok([calibration, confirmation])
    }

    /// Checks everything that can be known before the workflow runs.
    pub fn plan(&self, settings: &Settings, limits: &RequestLimits) -> Result<Plan, RequestError> {
        self.check_files(limits)?;
        let per_file = max_jobs_per_configuration(settings);
        let count = per_file * self.files.len();
        if count > limits.max_jobs {
            return Err(RequestError::TooManyJobs {
                count,
                per_file,
                max: limits.max_jobs,
            });
        }
        let meshes = self.meshes()?;
        let observed = self
            .files
            .iter()
            .map(|f| observe_file(&f.name, &f.text))
            .collect::<Result<Vec<_>, _>>()?;
        for o in &observed {
            check_jobs(o, settings, meshes)?;
        }
        Ok(Plan {
            observed,
            calibration: meshes[0],
            confirmation: meshes[1],
            max_jobs: count,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: RequestLimits = RequestLimits {
        max_files: 20,
        max_jobs: 1000,
    };

    fn ramp(header: &str) -> String {
        let mut s = format!("# lx = 1\n# hc = 1.8\n{header}");
        for i in 0..=200 {
            let d = 0.01 * i as f64;
            let f = (d - 0.5).max(0.0);
            s.push_str(&format!("{d:.3}, {:.5}, {:.5}\n", 0.2 * f, 0.1 * f));
        }
        s
    }

    fn request(files: &[(&str, String)]) -> WorkflowRequest {
        WorkflowRequest {
            files: files
                .iter()
                .map(|(n, t)| MeasuredFile {
                    name: n.to_string(),
                    text: t.clone(),
                })
                .collect(),
            mesh_size: Some(1.0),
            substrate_element: Some(3.0),
            final_mesh_size: None,
            final_substrate_element: None,
        }
    }

    fn plan(r: &WorkflowRequest) -> Result<Plan, RequestError> {
        r.plan(&Settings::default(), &LIMITS)
    }

    #[test]
    fn the_default_bound_is_34_jobs_per_file() {
        assert_eq!(max_jobs_per_configuration(&Settings::default()), 34);
    }

    #[test]
    fn a_good_request_plans_its_meshes_and_uses_the_speed() {
        let p = plan(&request(&[("a.txt", ramp("# speed = 0.05\n"))])).unwrap();
        assert_eq!((p.calibration, p.confirmation), ((1.0, 3.0), (1.0, 3.0)));
        assert_eq!(p.observed[0].config.speed, 0.05);
        let job = job_params(
            &p.observed[0].config,
            &ModelPoint::baseline(0.4, 0.65),
            1.0,
            p.calibration,
        );
        assert_eq!(job.speed, 0.05);
    }

    #[test]
    fn everything_is_checked_before_acceptance() {
        let good = ramp("");
        let e = plan(&request(&[])).unwrap_err();
        assert!(matches!(e, RequestError::NoFiles));
        let many: Vec<(&str, String)> = (0..21).map(|_| ("x", good.clone())).collect();
        assert!(matches!(
            plan(&request(&many)).unwrap_err(),
            RequestError::TooManyFiles { count: 21, max: 20 }
        ));
        let dup = [("a", good.clone()), ("a", good.clone())];
        assert!(matches!(
            plan(&request(&dup)).unwrap_err(),
            RequestError::DuplicateName { .. }
        ));
        let e = plan(&request(&[("a\0b", good.clone())])).unwrap_err();
        assert_eq!(e.field().as_deref(), Some("files[0].name"), "{e}");
        assert!(e.to_string().contains("U+0000"), "{e}");
        let e = plan(&request(&[("r", ramp("# radius = 2\n"))])).unwrap_err();
        assert!(matches!(e, RequestError::Radius { .. }), "{e}");
        let e = plan(&request(&[("s", ramp("# speed = 500\n"))])).unwrap_err();
        assert!(
            matches!(&e, RequestError::Job { errors, .. } if errors.contains("speed")),
            "{e}"
        );
        let mut r = request(&[("a", good.clone())]);
        r.final_mesh_size = Some(0.5);
        r.final_substrate_element = Some(0.2);
        let e = plan(&r).unwrap_err();
        assert_eq!(e.field().as_deref(), Some("final_substrate_element"), "{e}");
        let limits = RequestLimits {
            max_files: 20,
            max_jobs: 67,
        };
        let two = request(&[("a", good.clone()), ("b", good)]);
        assert!(matches!(
            two.plan(&Settings::default(), &limits).unwrap_err(),
            RequestError::TooManyJobs { count: 68, .. }
        ));
    }
}
