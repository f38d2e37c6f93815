//! The crate's error type. Every message names the file (when known), the 1-based line and
//! column, the column name and the text found, on one line.

use std::fmt;
use std::path::{Path, PathBuf};

/// Where in a delimited text input a problem was found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// The file, when the input was read from a path.
    pub source: Option<PathBuf>,
    /// 1-based line number in the input.
    pub line: u64,
    /// 1-based field (column) number, when a single field is at fault.
    pub column: Option<usize>,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(source) = &self.source {
            write!(f, "{}: ", source.display())?;
        }
        write!(f, "line {}", self.line)?;
        if let Some(column) = self.column {
            write!(f, ", column {column}")?;
        }
        Ok(())
    }
}

/// What is wrong with a delimited text input (see [`IoError::Csv`] for where).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CsvProblem {
    /// No rows at all (the file is empty, blank or only comments).
    #[error("empty input: no header and no data rows")]
    Empty,
    /// A header but no data rows.
    #[error("a header but no data rows")]
    NoDataRows,
    /// A column asked for by name is not in the header.
    #[error("no column named `{name}` (the header has {})", quoted(available))]
    MissingColumn {
        /// The name asked for.
        name: String,
        /// The names the header has.
        available: Vec<String>,
    },
    /// A column asked for by position is beyond the end of the row.
    #[error(
        "no field for column `{name}`: the row has {fields} fields, {wanted} columns were asked for"
    )]
    MissingField {
        /// The name given to the missing column.
        name: String,
        /// Fields in the row.
        fields: usize,
        /// Columns asked for.
        wanted: usize,
    },
    /// A row with a different number of fields than the first row.
    #[error("ragged row: {fields} fields, but line {first_line} has {expected}")]
    Ragged {
        /// Fields in this row.
        fields: usize,
        /// Fields in the first row.
        expected: usize,
        /// Line of the first row.
        first_line: u64,
    },
    /// A cell of a numeric column that is not a number.
    #[error("`{column}`: expected a number, found `{found}`")]
    NotANumber {
        /// Column name.
        column: String,
        /// The cell's text.
        found: String,
    },
    /// A cell that parses as NaN or infinity.
    #[error("`{column}`: `{found}` is not a finite number (NaN and infinity are rejected)")]
    NonFinite {
        /// Column name.
        column: String,
        /// The cell's text.
        found: String,
    },
    /// Two selected columns share a name.
    #[error("column name `{name}` appears more than once")]
    DuplicateColumn {
        /// The repeated name.
        name: String,
    },
    /// A label column with more distinct labels than a `u8` code holds.
    #[error("`{column}`: more than {} distinct labels", crate::MAX_LABELS)]
    TooManyLabels {
        /// Column name.
        column: String,
    },
    /// Malformed text the CSV parser rejected (bad quoting, invalid UTF-8).
    #[error("{message}")]
    Syntax {
        /// The parser's description.
        message: String,
    },
}

/// What is wrong with a column of a [`crate::Table`] (see [`IoError::Column`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ColumnProblem {
    /// The column's length differs from the first column's.
    #[error("has {len} rows, but column `{first}` has {expected}")]
    Length {
        /// Rows in this column.
        len: usize,
        /// Rows in the first column.
        expected: usize,
        /// Name of the first column.
        first: String,
    },
    /// Another column has the same name.
    #[error("appears more than once")]
    Duplicate,
    /// A label code without a label.
    #[error("row {row}: code {code} has no label (the column has {labels} labels)")]
    LabelCode {
        /// 1-based row.
        row: usize,
        /// The code found.
        code: u8,
        /// Number of labels.
        labels: usize,
    },
    /// More labels than a `u8` code holds.
    #[error("has {labels} labels; at most {} fit a u8 code", crate::MAX_LABELS)]
    TooManyLabels {
        /// Number of labels.
        labels: usize,
    },
    /// The same label text twice.
    #[error("label `{label}` appears more than once")]
    DuplicateLabel {
        /// The repeated label.
        label: String,
    },
    /// A NaN or infinite value, which CSV and NPY outputs do not hold.
    #[error("row {row}: {value} is not finite; files hold finite numbers only")]
    NonFinite {
        /// 1-based row.
        row: usize,
        /// The value.
        value: f64,
    },
    /// A numeric operation was asked of a label column.
    #[error("is a label column, not numbers")]
    NotNumeric,
}

/// Errors of this crate.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum IoError {
    /// The operating system refused a read or write.
    #[error("{}{source}", prefix(.path.as_deref()))]
    Io {
        /// The file (the final path, also when the temporary file failed).
        path: Option<PathBuf>,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// Malformed delimited text.
    #[error("{at}: {problem}")]
    Csv {
        /// Where.
        at: Location,
        /// What.
        problem: CsvProblem,
    },
    /// A table column that cannot be written or checked.
    #[error("column `{column}` {problem}")]
    Column {
        /// Column name.
        column: String,
        /// What.
        problem: ColumnProblem,
    },
    /// A column name not in the table.
    #[error("no column named `{column}` (the table has {})", quoted(available))]
    NoSuchColumn {
        /// The name asked for.
        column: String,
        /// The table's column names.
        available: Vec<String>,
    },
    /// A column that should increase strictly does not.
    #[error(
        "column `{column}` is not strictly increasing at row {row}{}: {value:e} follows {previous:e}",
        line_suffix(*.line)
    )]
    NotIncreasing {
        /// Column name.
        column: String,
        /// 1-based data row of the offending value.
        row: usize,
        /// 1-based line in the source file, for tables read from one.
        line: Option<u64>,
        /// The value before.
        previous: f64,
        /// The offending value.
        value: f64,
    },
    /// The NPY encoder failed.
    #[error("{}: cannot write NPY: {source}", .path.display())]
    Npy {
        /// The file.
        path: PathBuf,
        /// The encoder's error.
        source: ndarray_npy::WriteNpyError,
    },
    /// The JSON encoder failed.
    #[error("{}: cannot write JSON: {source}", .path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// The encoder's error.
        source: serde_json::Error,
    },
    /// A JSON file that is not what the reader expects (the decoder's message names the line
    /// and column, and what was expected there).
    #[error("{}: not {what}: {source}", .path.display())]
    JsonRead {
        /// The file.
        path: PathBuf,
        /// What the file should hold (`a dataset spec`, ...).
        what: String,
        /// The decoder's error.
        source: serde_json::Error,
    },
}

impl IoError {
    /// An I/O error on `path`.
    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        IoError::Io {
            path: Some(path.to_owned()),
            source,
        }
    }
}

fn prefix(path: Option<&Path>) -> String {
    path.map(|p| format!("{}: ", p.display()))
        .unwrap_or_default()
}

fn line_suffix(line: Option<u64>) -> String {
    line.map(|l| format!(" (line {l})")).unwrap_or_default()
}

fn quoted(names: &[String]) -> String {
    if names.is_empty() {
        return "no columns".to_owned();
    }
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}
