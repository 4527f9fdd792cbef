//! Reading a result file back: [`read_history`] returns every dataset of
//! `/history`: the f64 columns of [`schema::HISTORY_F64`] (in that order,
//! with their units), the counts `n_contact` and `newton_iterations` and the
//! `reaction` vectors, for CSV export, the sweep file, plots and tests.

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

/// The history of a run, one value (or row) per increment in each field.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct History {
    /// The f64 columns, in the order of [`schema::HISTORY_F64`].
    pub columns: Vec<HistoryColumn>,
    /// `/history/n_contact`: contact points in stick or slip.
    pub n_contact: Vec<u32>,
    /// `/history/newton_iterations`.
    pub newton_iterations: Vec<u32>,
    /// `/history/reaction`: [x, y, z] (N).
    pub reaction: Vec<[f64; 3]>,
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

/// Reads `/history` of the finished result file `path`; fails on another
/// schema or on datasets of unequal length.
pub fn read_history(path: &Path) -> Result<History> {
    let h5 = |source| ResultError::Hdf5 {
        path: path.to_path_buf(),
        source,
    };
    let file = hdf5::File::open(path).map_err(h5)?;
    let found = read_string_attr(&file, attr::SCHEMA).map_err(h5)?;
    if found != schema::SCHEMA && !schema::HISTORY_COMPATIBLE.contains(&found.as_str()) {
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
    let counts = |spec: schema::DatasetSpec| group.dataset(spec.name)?.read_raw::<u32>();
    let n_contact = counts(schema::N_CONTACT).map_err(h5)?;
    let newton_iterations = counts(schema::NEWTON_ITERATIONS).map_err(h5)?;
    let reaction: Vec<[f64; 3]> = group
        .dataset(schema::REACTION.name)
        .and_then(|ds| ds.read_2d::<f64>())
        .map_err(h5)?
        .rows()
        .into_iter()
        .map(|r| [r[0], r[1], r[2]])
        .collect();
    let expected = columns[0].values.len();
    let lengths = columns
        .iter()
        .map(|c| (c.name.as_str(), c.values.len()))
        .chain([
            (schema::N_CONTACT.name, n_contact.len()),
            (schema::NEWTON_ITERATIONS.name, newton_iterations.len()),
            (schema::REACTION.name, reaction.len()),
        ]);
    for (name, len) in lengths {
        if len != expected {
            return Err(ResultError::Rows {
                path: path.to_path_buf(),
                dataset: format!("/{}/{name}", schema::HISTORY),
                len,
                expected,
            });
        }
    }
    Ok(History {
        columns,
        n_contact,
        newton_iterations,
        reaction,
    })
}

/// A variable-length string attribute, as the writer stores them.
pub(super) fn read_string_attr(loc: &hdf5::Location, name: &str) -> hdf5::Result<String> {
    Ok(loc
        .attr(name)?
        .read_scalar::<VarLenUnicode>()?
        .as_str()
        .to_string())
}
