//! The sweep file (schema `spp-sweep/1`): every finished job of a sweep in
//! one HDF5 file, for analysis in one open. Built on request from the
//! jobs' result files by `GET /v1/sweeps/{id}/results.h5`.
//!
//! Layout: root attributes `schema`, `sweep_id`, `name`, `solver_version`,
//! `created`; one group `/jobs/<job id>` per succeeded job with attributes
//! `job_id`, `params` (the job's JSON) and one f64 attribute per numeric
//! parameter (`hc`, `lx`, ...), holding the job's `/history` columns as
//! datasets with their `units` attribute, exactly as in its result file.

use super::h5::{compressed, string_attr};
use super::reader::History;
use super::schema::{self, DatasetSpec};
use super::timestamp::rfc3339_utc;
use super::{Result, ResultError};
use ndarray::ArrayView1;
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

/// A sweep file being written: its root attributes at [`SweepBundle::create`],
/// then one job at a time (so only one job's history need be in memory).
pub struct SweepBundle {
    path: PathBuf,
    file: hdf5::File,
    jobs: hdf5::Group,
}

impl SweepBundle {
    fn h5(&self) -> impl Fn(hdf5::Error) -> ResultError + '_ {
        |source| ResultError::Hdf5 {
            path: self.path.clone(),
            source,
        }
    }

    /// Creates the file at `path` (truncating) with the sweep's attributes.
    pub fn create(path: &Path, sweep_id: i64, name: &str) -> Result<SweepBundle> {
        let h5 = |source| ResultError::Hdf5 {
            path: path.to_path_buf(),
            source,
        };
        let file = hdf5::File::create(path).map_err(h5)?;
        string_attr(&file, "schema", SWEEP_SCHEMA).map_err(h5)?;
        file.new_attr::<i64>()
            .create("sweep_id")
            .and_then(|a| a.write_scalar(&sweep_id))
            .map_err(h5)?;
        string_attr(&file, "name", name).map_err(h5)?;
        string_attr(&file, "solver_version", env!("CARGO_PKG_VERSION")).map_err(h5)?;
        string_attr(&file, "created", &rfc3339_utc(SystemTime::now())).map_err(h5)?;
        let jobs = file.create_group("jobs").map_err(h5)?;
        Ok(SweepBundle {
            path: path.to_path_buf(),
            file,
            jobs,
        })
    }

    /// Adds `/jobs/<job id>`.
    pub fn add(&mut self, job: &BundleJob<'_>) -> Result<()> {
        let h5 = self.h5();
        let g = self
            .jobs
            .create_group(&job.job_id.to_string())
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
        for c in &job.history.columns {
            // The reader returns exactly the columns of schema.rs.
            let Some(col) = schema::HISTORY_F64.iter().find(|s| s.name == c.name) else {
                continue;
            };
            let spec = DatasetSpec {
                name: col.name,
                units: col.units,
            };
            compressed(&g, spec, ArrayView1::from(c.values.as_slice())).map_err(&h5)?;
        }
        Ok(())
    }

    /// Closes the file.
    pub fn finish(self) -> Result<()> {
        let SweepBundle { path, file, jobs } = self;
        drop(jobs);
        file.close()
            .map_err(|source| ResultError::Hdf5 { path, source })
    }
}
