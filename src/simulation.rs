//! One simulation job end to end: the SPP run of the solver crate, its
//! increments streamed into the HDF5 result file (written under a temporary
//! name and renamed when complete). Shared by `spp simulate` and the
//! service's workers.

use crate::params::{snap_begun, JobParams};
use crate::results::writer::ResultWriter;
use crate::results::ResultError;
use anyhow::Context;
use spp_solver::nonlinear::{Control, IncrementReport};
use spp_solver::spp::record::IncrementRecord;
use spp_solver::spp::{run_spp, SppError, SppSummary};
use std::path::Path;

/// The job's parameters fail their validation (the sentences of each).
#[derive(Debug, thiserror::Error)]
#[error("invalid parameters: {0}")]
pub struct InvalidParameters(pub String);

/// The machine-readable code of a failed job's error: the solver's kind of
/// failure (`SolveError::code`), or `invalid_parameters`,
/// `invalid_configuration` (no mesh for the geometry), `threads`,
/// `result_file`; `internal` for anything else.
pub fn error_code(e: &anyhow::Error) -> &'static str {
    if let Some(e) = e.downcast_ref::<SppError>() {
        return match e {
            SppError::Solve(s) => s.code(),
            SppError::Mesh(_) => "invalid_configuration",
            SppError::Threads(_) => "threads",
        };
    }
    if e.downcast_ref::<InvalidParameters>().is_some() {
        "invalid_parameters"
    } else if e.downcast_ref::<ResultError>().is_some() {
        "result_file"
    } else {
        "internal"
    }
}

/// Where and how often to write.
#[derive(Clone, Copy, Debug)]
pub struct Output<'a> {
    pub path: &'a Path,
    /// Store the displacement field every this many increments (and the last).
    pub frame_stride: usize,
}

/// Runs `params` on `threads` solver threads; `on_increment` sees each
/// record and the solver's report of the increment (progress, diagnostics,
/// cancellation). Returns the run's summary.
pub fn run_simulation(
    params: &JobParams,
    output: Option<Output<'_>>,
    threads: usize,
    mut on_increment: impl FnMut(&IncrementRecord, &IncrementReport) -> Control + Send,
) -> anyhow::Result<SppSummary> {
    if let Err(errors) = params.validate() {
        let text: Vec<String> = errors.iter().map(ToString::to_string).collect();
        return Err(InvalidParameters(text.join("; ")).into());
    }
    let spp = params.to_spp(threads);
    // The file is laid out at the first increment, from the run's own mesh.
    let mut writer: Option<ResultWriter> = None;
    let mut write_error: Option<anyhow::Error> = None;
    let json = params.to_json();
    let u_end = spp.u_max();
    let force_scale = params.shear_modulus * spp.geometry.radius * spp.geometry.radius;
    let mut peak_shear: f64 = 0.0;
    let run = run_spp(&spp, |rec, problem, report| {
        if let Some(o) = output {
            let w = match writer.as_mut() {
                Some(w) => Ok(w),
                None => ResultWriter::create(o.path, &json, &problem.mesh, o.frame_stride)
                    .map(|w| writer.insert(w)),
            };
            if let Err(e) = w.and_then(|w| w.append(rec, Some(problem.displacement()))) {
                write_error = Some(e.into());
                return Control::Cancel;
            }
        }
        peak_shear = peak_shear.max(rec.shear_force());
        let snapping = snap_begun(
            rec.kinetic_energy,
            rec.shear_force(),
            peak_shear,
            force_scale,
        );
        match on_increment(rec, report) {
            // At u_max the run is complete: finish rather than let the driver
            // try a last step of the round-off left in the load factor
            // (1 - 1e-16), which can fail (measured at l_z = 1 with tip
            // contact: inertia over a 1e-9 step).
            Control::Continue if rec.u >= u_end * (1.0 - 1e-12) => Control::Finish,
            Control::Continue if params.stop_at_snap && snapping => Control::Finish,
            verdict => verdict,
        }
    });
    if let Some(e) = write_error {
        return Err(e.context("writing the result file"));
    }
    let run = run?;
    if let Some(w) = writer {
        w.finish().context("finishing the result file")?;
    }
    Ok(run.summary)
}

#[cfg(test)]
mod tests {
    use super::*;
    use spp_solver::nonlinear::{ConvergenceFailure, SolveError};

    #[test]
    fn error_codes_name_the_kind_of_failure() {
        let stagnated = SppError::Solve(SolveError::NoConvergence {
            load_factor: 0.5,
            step: 1e-9,
            failure: ConvergenceFailure::Stagnated {
                iterations: 5,
                residual: 0.3,
                bound: 1e-8,
            },
            attempts: Vec::new(),
        });
        let e = anyhow::Error::from(stagnated).context("job 7");
        assert_eq!(error_code(&e), "stagnated");
        let e: anyhow::Error = InvalidParameters("lx = 5 is outside (0, 1]".into()).into();
        assert_eq!(error_code(&e), "invalid_parameters");
        let io = ResultError::Io {
            path: "x.h5".into(),
            source: std::io::Error::other("disk full"),
        };
        let e = anyhow::Error::from(io).context("writing the result file");
        assert_eq!(error_code(&e), "result_file");
        assert_eq!(error_code(&anyhow::anyhow!("anything else")), "internal");
    }
}
