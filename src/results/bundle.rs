//! The sweep file (schema `spp-sweep/1`): every finished job of a sweep in
//! one HDF5 file, for analysis in one open. Built on request from the
//! jobs' result files by `GET /v1/sweeps/{id}/results.h5`.
//!
//! Layout: root attributes `schema`, `sweep_id`, `name`, `spec` (the sweep
//! spec as submitted, JSON), `solver_version`, `git_commit`, `created`; one
//! group `/jobs/<job id>` per succeeded job, the ids zero-padded to one
//! width so that readers listing groups by name (h5py) list them in job
//! order, with attributes `job_id`, `params` (the job's JSON) and one f64
//! attribute per numeric parameter (`hc`, `lx`, ...), holding every dataset
//! of the job's `/history` with its `units` attribute, exactly as in its
//! result file.

use super::h5::{compressed, string_attr};
use super::reader::History;
use super::schema::{self, attr};
use super::timestamp::rfc3339_utc;
use super::{Result, ResultError};
use ndarray::{ArrayView1, ArrayView2};
use std::path::{Path, PathBuf};
use std::time::SystemTime;

/// Value of the root `schema` attribute of a sweep file.
pub const SWEEP_SCHEMA: &str = "spp-sweep/1";

/// One finished job of the sweep.
pub struct BundleJob<'a> {
    pub job_id: i64,
    pub params_json: &'a str,
    pub history: &'a History,
}

/// The sweep the file is of: its root attributes.
pub struct BundleSweep<'a> {
    pub id: i64,
    pub name: &'a str,
    /// The spec as submitted (JSON).
    pub spec: &'a str,
    /// The largest job id the file will hold: sets the width of the
    /// zero-padded group names.
    pub last_job_id: i64,
}

/// A sweep file being written: its root attributes at [`SweepBundle::create`],
/// then one job at a time (so only one job's history need be in memory).
pub struct SweepBundle {
    path: PathBuf,
    file: hdf5::File,
    jobs: hdf5::Group,
    id_width: usize,
}

impl SweepBundle {
    fn h5(&self) -> impl Fn(hdf5::Error) -> ResultError + '_ {
        |source| ResultError::Hdf5 {
            path: self.path.clone(),
            source,
        }
    }

    /// Creates the file at `path` (truncating) with the sweep's attributes.
    pub fn create(path: &Path, sweep: &BundleSweep<'_>) -> Result<SweepBundle> {
        let h5 = |source| ResultError::Hdf5 {
            path: path.to_path_buf(),
            source,
        };
        let file = hdf5::File::create(path).map_err(h5)?;
        string_attr(&file, "schema", SWEEP_SCHEMA).map_err(h5)?;
        file.new_attr::<i64>()
            .create("sweep_id")
            .and_then(|a| a.write_scalar(&sweep.id))
            .map_err(h5)?;
        string_attr(&file, "name", sweep.name).map_err(h5)?;
        string_attr(&file, "spec", sweep.spec).map_err(h5)?;
        string_attr(&file, attr::SOLVER_VERSION, env!("CARGO_PKG_VERSION")).map_err(h5)?;
        string_attr(&file, attr::GIT_COMMIT, env!("SPP_GIT_COMMIT")).map_err(h5)?;
        string_attr(&file, attr::CREATED, &rfc3339_utc(SystemTime::now())).map_err(h5)?;
        let jobs = file.create_group("jobs").map_err(h5)?;
        Ok(SweepBundle {
            path: path.to_path_buf(),
            file,
            jobs,
            id_width: sweep.last_job_id.max(1).to_string().len(),
        })
    }

    /// The group name of job `id`: zero-padded to the file's width.
    pub fn group_name(&self, id: i64) -> String {
        format!("{id:0width$}", width = self.id_width)
    }

    /// Adds `/jobs/<job id>`.
    pub fn add(&mut self, job: &BundleJob<'_>) -> Result<()> {
        let h5 = self.h5();
        let g = self
            .jobs
            .create_group(&self.group_name(job.job_id))
            .map_err(&h5)?;
        g.new_attr::<i64>()
            .create("job_id")
            .and_then(|a| a.write_scalar(&job.job_id))
            .map_err(&h5)?;
        string_attr(&g, "params", job.params_json).map_err(&h5)?;
        let values: serde_json::Map<String, serde_json::Value> =
            serde_json::from_str(job.params_json).map_err(|source| ResultError::Params {
                path: self.path.clone(),
                source,
            })?;
        for (k, v) in &values {
            if let Some(x) = v.as_f64() {
                g.new_attr::<f64>()
                    .create(k.as_str())
                    .and_then(|a| a.write_scalar(&x))
                    .map_err(&h5)?;
            }
        }
        let history = job.history;
        for c in &history.columns {
            // The reader returns exactly the columns of schema.rs.
            let Some(col) = schema::HISTORY_F64.iter().find(|s| s.name == c.name) else {
                continue;
            };
            compressed(&g, col.spec(), ArrayView1::from(c.values.as_slice())).map_err(&h5)?;
        }
        for (spec, counts) in [
            (schema::N_CONTACT, &history.n_contact),
            (schema::NEWTON_ITERATIONS, &history.newton_iterations),
        ] {
            compressed(&g, spec, ArrayView1::from(counts.as_slice())).map_err(&h5)?;
        }
        let reaction = ArrayView2::from(history.reaction.as_slice());
        compressed(&g, schema::REACTION, reaction).map_err(&h5)?;
        Ok(())
    }

    /// Closes the file.
    pub fn finish(self) -> Result<()> {
        let SweepBundle {
            path, file, jobs, ..
        } = self;
        drop(jobs);
        file.close()
            .map_err(|source| ResultError::Hdf5 { path, source })
    }
}
