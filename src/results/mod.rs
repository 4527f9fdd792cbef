//! HDF5 result files, one per simulation job, schema `spp-result/2`
//! ([`schema`], `docs/results.md`).
//!
//! [`ResultWriter`](writer::ResultWriter) streams the per-increment records of a run into
//! `<final>.partial` and renames it to the final name in
//! [`finish`](writer::ResultWriter::finish), so a file under the final name is always
//! complete. [`read_history`](reader::read_history) reads the f64 history columns back.
//!
//! HDF5 calls are serialized by the library: use the writer from one thread
//! (the worker that owns the run).

pub mod bundle;
mod h5;
pub mod reader;
pub mod schema;
mod steps;
pub mod timestamp;
pub mod writer;

#[cfg(test)]
mod tests;

use std::path::PathBuf;

/// Errors of writing or reading a result file; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum ResultError {
    #[error("result file {}: HDF5: {source}", path.display())]
    Hdf5 { path: PathBuf, source: hdf5::Error },
    #[error("result file {}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("result file {}: params are not valid JSON: {source}", path.display())]
    Params {
        path: PathBuf,
        source: serde_json::Error,
    },
    #[error(
        "result file {}: mesh has {n_elements} elements but {n_body} body ids",
        path.display()
    )]
    MeshBody {
        path: PathBuf,
        n_elements: usize,
        n_body: usize,
    },
    #[error(
        "result file {}: displacement of increment {increment} has {len} values, \
         expected 3 x {n_nodes} nodes",
        path.display()
    )]
    DisplacementLength {
        path: PathBuf,
        increment: usize,
        len: usize,
        n_nodes: usize,
    },
    #[error(
        "result file {}: schema is {found:?}, this build reads {}",
        path.display(),
        schema::SCHEMA
    )]
    Schema { path: PathBuf, found: String },
    #[error(
        "result file {}: dataset {dataset} has {len} rows, expected {expected}",
        path.display()
    )]
    Rows {
        path: PathBuf,
        dataset: String,
        len: usize,
        expected: usize,
    },
}

pub type Result<T, E = ResultError> = std::result::Result<T, E>;
