//! Reading a result file back: [`read_history`] returns the f64 columns of
//! `/history` (the columns of [`schema::HISTORY_F64`], in that order, with
//! their units), for CSV export, plots and tests.

use super::schema::{self, attr};
use super::{Result, ResultError};
use hdf5::types::VarLenUnicode;
use serde::Serialize;
use std::path::Path;

/// One `/history` column.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HistoryColumn {
    pub name: String,
    pub units: String,
    pub values: Vec<f64>,
}

/// The f64 history of a run: every column has one value per increment.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct History {
    pub columns: Vec<HistoryColumn>,
}

impl History {
    /// Rows (increments) of the history.
    pub fn n_increments(&self) -> usize {
        self.columns.first().map_or(0, |c| c.values.len())
    }

    /// The column called `name` (a [`schema::HISTORY_F64`] name).
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns
            .iter()
            .find(|c| c.name == name)
            .map(|c| c.values.as_slice())
    }
}

/// Reads the f64 `/history` columns of the finished result file `path`;
/// fails on another schema or on columns of unequal length.
pub fn read_history(path: &Path) -> Result<History> {
    let h5 = |source| ResultError::Hdf5 {
        path: path.to_path_buf(),
        source,
    };
    let file = hdf5::File::open(path).map_err(h5)?;
    let found = read_string_attr(&file, attr::SCHEMA).map_err(h5)?;
    if found != schema::SCHEMA {
        return Err(ResultError::Schema {
            path: path.to_path_buf(),
            found,
        });
    }
    let group = file.group(schema::HISTORY).map_err(h5)?;
    let mut columns = Vec::with_capacity(schema::HISTORY_F64.len());
    for c in &schema::HISTORY_F64 {
        let ds = match group.dataset(c.name) {
            Ok(ds) => ds,
            // Files written before a column was added still read.
            Err(_) if schema::ADDED_HISTORY_F64.contains(&c.name) => continue,
            Err(e) => return Err(h5(e)),
        };
        columns.push(HistoryColumn {
            name: c.name.to_string(),
            units: read_string_attr(&ds, attr::DATASET_UNITS).map_err(h5)?,
            values: ds.read_raw::<f64>().map_err(h5)?,
        });
    }
    let expected = columns[0].values.len();
    if let Some(bad) = columns.iter().find(|c| c.values.len() != expected) {
        return Err(ResultError::Rows {
            path: path.to_path_buf(),
            dataset: format!("/{}/{}", schema::HISTORY, bad.name),
            len: bad.values.len(),
            expected,
        });
    }
    Ok(History { columns })
}

/// A variable-length string attribute, as the writer stores them.
pub(super) fn read_string_attr(loc: &hdf5::Location, name: &str) -> hdf5::Result<String> {
    Ok(loc
        .attr(name)?
        .read_scalar::<VarLenUnicode>()?
        .as_str()
        .to_string())
}
