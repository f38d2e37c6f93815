//! JSON outputs: the column description (the NPY and CSV sidecar) and any `Serialize` value.

use crate::atomic::write_atomically;
use crate::{ColumnData, IoError, Table};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The column description written beside a data file:
/// `{"columns": [{"name", "unit", "description", "labels"?}, ...]}`, columns in file order.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ColumnsDoc {
    /// One entry per column, in the data file's column order.
    pub columns: Vec<ColumnDoc>,
}

/// One column of a [`ColumnsDoc`].
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ColumnDoc {
    /// The column name (the CSV header).
    pub name: String,
    /// The unit of the values (empty for labels and dimensionless numbers).
    pub unit: String,
    /// What the column holds.
    pub description: String,
    /// For label columns only: `labels[code]` is the text of code `code` (in NPY files the
    /// code is stored as a float64 with an integer value).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub labels: Option<Vec<String>>,
}

impl ColumnsDoc {
    /// The description of `table`'s columns.
    pub fn of(table: &Table) -> Self {
        let columns = table
            .columns
            .iter()
            .map(|c| ColumnDoc {
                name: c.name.clone(),
                unit: c.unit.clone(),
                description: c.description.clone(),
                labels: match &c.data {
                    ColumnData::F64(_) => None,
                    ColumnData::Label { labels, .. } => Some(labels.clone()),
                },
            })
            .collect();
        ColumnsDoc { columns }
    }
}

/// Writes the column description of `table` ([`ColumnsDoc`]) to `path`, e.g. beside a CSV
/// file. Validates the table first. Atomic.
pub fn write_columns_json(table: &Table, path: impl AsRef<Path>) -> Result<(), IoError> {
    table.validate()?;
    write_json(&ColumnsDoc::of(table), path)
}

/// Reads a JSON file as a `T`; `what` names what the file should hold, for the message (which
/// also names the line and column the decoder stopped at).
pub fn read_json<T: serde::de::DeserializeOwned>(
    path: impl AsRef<Path>,
    what: &str,
) -> Result<T, IoError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| IoError::io(path, e))?;
    serde_json::from_str(&text).map_err(|source| IoError::JsonRead {
        path: path.to_owned(),
        what: what.to_owned(),
        source,
    })
}

/// Writes `value` as pretty-printed JSON with a trailing newline. Atomic.
pub fn write_json<T: Serialize + ?Sized>(value: &T, path: impl AsRef<Path>) -> Result<(), IoError> {
    let path = path.as_ref();
    write_atomically(path, |out| {
        serde_json::to_writer_pretty(&mut *out, value).map_err(|source| IoError::Json {
            path: path.to_owned(),
            source,
        })?;
        out.write_all(b"\n").map_err(|e| IoError::io(path, e))
    })
}
