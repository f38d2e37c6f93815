//! CSV and other delimited text: writing tables exactly, reading generic input with
//! line-and-column errors.

use crate::atomic::write_atomically;
use crate::{Column, ColumnData, CsvProblem, IoError, Location, MAX_LABELS, Table};
use std::io::Read;
use std::path::{Path, PathBuf};

/// Writes `table` as comma-separated text: one header row with the column names exactly as
/// given, then one row per table row. Floats are written with the shortest decimal text that
/// parses back to the same `f64` bits (ryu, e.g. `1e-300`, `0.1`, `-0.0`); label columns as
/// their label text. Fields are quoted only where needed (a comma, quote or newline inside).
///
/// Fails on an invalid table ([`Table::validate`]) or a NaN or infinite value, naming the
/// column and row. The write is atomic (`<path>.tmp`, then a rename).
pub fn write_csv(table: &Table, path: impl AsRef<Path>) -> Result<(), IoError> {
    let path = path.as_ref();
    table.validate_for_writing()?;
    write_atomically(path, |out| {
        let csv_err = |e: csv::Error| IoError::io(path, e.into());
        let mut writer = csv::Writer::from_writer(out);
        writer
            .write_record(table.columns.iter().map(|c| c.name.as_str()))
            .map_err(csv_err)?;
        let mut buffers: Vec<ryu::Buffer> =
            table.columns.iter().map(|_| ryu::Buffer::new()).collect();
        for row in 0..table.len() {
            let fields = table
                .columns
                .iter()
                .zip(buffers.iter_mut())
                .map(|(column, buffer)| cell_text(column, row, buffer));
            writer.write_record(fields).map_err(csv_err)?;
        }
        writer.flush().map_err(|e| IoError::io(path, e))
    })
}

/// The CSV text of one cell of a validated table.
fn cell_text<'a>(column: &'a Column, row: usize, buffer: &'a mut ryu::Buffer) -> &'a str {
    match &column.data {
        ColumnData::F64(values) => buffer.format_finite(values[row]),
        ColumnData::Label { codes, labels } => &labels[usize::from(codes[row])],
    }
}

/// How to read a delimited text file. `CsvSpec::default()` auto-detects everything.
///
/// Lines that are blank or start with `#` are skipped (instrument exports often carry comment
/// lines); a UTF-8 byte-order mark is ignored; fields are trimmed of surrounding whitespace.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct CsvSpec {
    /// Which columns to read, and their names in the table.
    /// - `None`: every column, named by the header (or `column_1`, `column_2`, ... without one).
    /// - `Some(names)` and the header contains at least one of `names`: select by name, in the
    ///   given order; a name the header lacks is an error.
    /// - `Some(names)` otherwise (no header, or a header with other names): the first
    ///   `names.len()` columns, renamed by position; extra columns are dropped.
    pub columns: Option<Vec<String>>,
    /// Whether the first row is a header. `None`: it is when any of its fields is not a number.
    pub has_header: Option<bool>,
    /// The field delimiter. `None`: detected from the first row: tab if it has one, else
    /// semicolon, else comma, else whitespace. `Some(b' ')` means runs of spaces and tabs.
    /// (Semicolon before comma: semicolon files often use decimal commas, which are rejected as
    /// text in a number rather than split.)
    pub delimiter: Option<u8>,
    /// Columns (by their table name) to read as categorical labels instead of numbers; codes
    /// are given in order of first appearance.
    pub label_columns: Vec<String>,
}

/// Reads a delimited text file into a table of `F64` columns (and label columns named in
/// `spec.label_columns`). Units and descriptions are left empty. Errors name the file, the
/// 1-based line and column, and the text found: empty input, a header without rows, missing
/// columns, ragged rows, text in a number, NaN or infinity.
pub fn read_csv(path: impl AsRef<Path>, spec: &CsvSpec) -> Result<Table, IoError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|e| IoError::io(path, e))?;
    parse(&bytes, spec, Some(path))
}

/// [`read_csv`] from any reader (errors carry no file name).
pub fn read_csv_reader(mut reader: impl Read, spec: &CsvSpec) -> Result<Table, IoError> {
    let mut bytes = Vec::new();
    reader
        .read_to_end(&mut bytes)
        .map_err(|source| IoError::Io { path: None, source })?;
    parse(&bytes, spec, None)
}

/// One input row: its 1-based line and its trimmed fields.
struct Record {
    line: u64,
    fields: Vec<String>,
}

/// Builds errors located in one input.
struct Errors<'a> {
    source: Option<&'a Path>,
}

impl Errors<'_> {
    fn at(&self, line: u64, column: Option<usize>, problem: CsvProblem) -> IoError {
        IoError::Csv {
            at: Location {
                source: self.source.map(PathBuf::from),
                line,
                column,
            },
            problem,
        }
    }
}

/// Whether `first` is a header row: as `spec.has_header` says, else when any field is not a
/// number.
fn is_header(first: &Record, spec: &CsvSpec) -> bool {
    spec.has_header
        .unwrap_or_else(|| first.fields.iter().any(|f| f.parse::<f64>().is_err()))
}

/// The rows of the input (BOM stripped, UTF-8 checked, split at the delimiter), or the error
/// of an empty input.
fn records(bytes: &[u8], spec: &CsvSpec, errors: &Errors) -> Result<Vec<Record>, IoError> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = 1 + bytes[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        errors.at(
            line as u64,
            None,
            CsvProblem::Syntax {
                message: "invalid UTF-8 text".to_owned(),
            },
        )
    })?;
    let delimiter = spec.delimiter.unwrap_or_else(|| detect_delimiter(text));
    let records = if delimiter == b' ' {
        split_whitespace(text)
    } else {
        split_delimited(text, delimiter, errors)?
    };
    if records.is_empty() {
        return Err(errors.at(1, None, CsvProblem::Empty));
    }
    Ok(records)
}

/// The header of a delimited text file as [`read_csv`] judges it with `spec` (its
/// `has_header` and `delimiter`): `Some(names)` when the first row is a header, `None` when it
/// is data. Errors name the file and line: unreadable or empty input, bad quoting.
pub fn read_csv_header(
    path: impl AsRef<Path>,
    spec: &CsvSpec,
) -> Result<Option<Vec<String>>, IoError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|e| IoError::io(path, e))?;
    let errors = Errors { source: Some(path) };
    let records = records(&bytes, spec, &errors)?;
    let first = &records[0];
    Ok(is_header(first, spec).then(|| first.fields.clone()))
}

fn parse(bytes: &[u8], spec: &CsvSpec, source: Option<&Path>) -> Result<Table, IoError> {
    let errors = Errors { source };
    let records = records(bytes, spec, &errors)?;
    let first = &records[0];
    let width = first.fields.len();
    if let Some(r) = records.iter().find(|r| r.fields.len() != width) {
        return Err(errors.at(
            r.line,
            Some(r.fields.len().min(width) + 1),
            CsvProblem::Ragged {
                fields: r.fields.len(),
                expected: width,
                first_line: first.line,
            },
        ));
    }
    let has_header = is_header(first, spec);
    let header = has_header.then_some(first);
    let rows = if has_header {
        &records[1..]
    } else {
        &records[..]
    };
    let selected = select_columns(first, header, spec, &errors)?;
    if rows.is_empty() {
        return Err(errors.at(first.line, None, CsvProblem::NoDataRows));
    }
    for label in &spec.label_columns {
        if !selected.iter().any(|(_, name)| name == label) {
            return Err(errors.at(
                first.line,
                None,
                CsvProblem::MissingColumn {
                    name: label.clone(),
                    available: selected.iter().map(|(_, n)| n.clone()).collect(),
                },
            ));
        }
    }
    let mut table = Table::new();
    for (index, name) in &selected {
        let data = if spec.label_columns.contains(name) {
            read_labels(rows, *index, name, &errors)?
        } else {
            ColumnData::F64(read_numbers(rows, *index, name, &errors)?)
        };
        table.columns.push(Column {
            name: name.clone(),
            unit: String::new(),
            description: String::new(),
            data,
        });
    }
    table.row_lines = Some(rows.iter().map(|r| r.line).collect());
    Ok(table)
}

/// Tab, else semicolon, else comma, else whitespace, judged on the first row.
fn detect_delimiter(text: &str) -> u8 {
    let first = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .unwrap_or("");
    [b'\t', b';', b',']
        .into_iter()
        .find(|&d| first.as_bytes().contains(&d))
        .unwrap_or(b' ')
}

fn split_whitespace(text: &str) -> Vec<Record> {
    text.lines()
        .zip(1u64..)
        .map(|(l, line)| (l.trim(), line))
        .filter(|(l, _)| !l.is_empty() && !l.starts_with('#'))
        .map(|(l, line)| Record {
            line,
            fields: l.split_whitespace().map(str::to_owned).collect(),
        })
        .collect()
}

fn split_delimited(text: &str, delimiter: u8, errors: &Errors) -> Result<Vec<Record>, IoError> {
    let mut reader = csv::ReaderBuilder::new()
        .delimiter(delimiter)
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    // The csv crate counts neither comment nor blank lines, and a record's byte position is
    // where the reader started looking for it, before any such lines; so lines are counted
    // here: the line holding that byte, then past skipped lines.
    let lines: Vec<&str> = text.lines().collect();
    let line_starts: Vec<usize> = std::iter::once(0)
        .chain(text.match_indices('\n').map(|(i, _)| i + 1))
        .collect();
    let line_of = |position: Option<&csv::Position>| {
        let byte = position.map_or(0, |p| usize::try_from(p.byte()).unwrap_or(usize::MAX));
        let mut line = line_starts.partition_point(|&start| start <= byte);
        while lines
            .get(line - 1)
            .is_some_and(|l| l.trim().is_empty() || l.starts_with('#'))
        {
            line += 1;
        }
        line as u64
    };
    let mut records = Vec::new();
    for result in reader.records() {
        let record = result.map_err(|e| {
            let line = line_of(e.position());
            errors.at(
                line,
                None,
                CsvProblem::Syntax {
                    message: e.to_string(),
                },
            )
        })?;
        // A line of only spaces reads as one empty field: treat it as blank.
        if record.len() == 1 && record[0].is_empty() {
            continue;
        }
        let line = line_of(record.position());
        records.push(Record {
            line,
            fields: record.iter().map(str::to_owned).collect(),
        });
    }
    Ok(records)
}

/// `(field index, table name)` of each column to read.
fn select_columns(
    first: &Record,
    header: Option<&Record>,
    spec: &CsvSpec,
    errors: &Errors,
) -> Result<Vec<(usize, String)>, IoError> {
    let header_names: Option<&[String]> = header.map(|h| &h.fields[..]);
    let selected: Vec<(usize, String)> = match (&spec.columns, header_names) {
        (None, Some(names)) => names.iter().cloned().enumerate().collect(),
        (None, None) => (0..first.fields.len())
            .map(|i| (i, format!("column_{}", i + 1)))
            .collect(),
        (Some(wanted), Some(names)) if wanted.iter().any(|w| names.contains(w)) => wanted
            .iter()
            .map(|w| {
                names
                    .iter()
                    .position(|n| n == w)
                    .map(|i| (i, w.clone()))
                    .ok_or_else(|| {
                        errors.at(
                            first.line,
                            None,
                            CsvProblem::MissingColumn {
                                name: w.clone(),
                                available: names.to_vec(),
                            },
                        )
                    })
            })
            .collect::<Result<_, _>>()?,
        (Some(wanted), _) => {
            if let Some(name) = wanted.get(first.fields.len()) {
                return Err(errors.at(
                    first.line,
                    Some(first.fields.len() + 1),
                    CsvProblem::MissingField {
                        name: name.clone(),
                        fields: first.fields.len(),
                        wanted: wanted.len(),
                    },
                ));
            }
            wanted.iter().cloned().enumerate().collect()
        }
    };
    for (k, (index, name)) in selected.iter().enumerate() {
        if selected[..k].iter().any(|(_, n)| n == name) {
            return Err(errors.at(
                first.line,
                Some(index + 1),
                CsvProblem::DuplicateColumn { name: name.clone() },
            ));
        }
    }
    Ok(selected)
}

fn read_numbers(
    rows: &[Record],
    index: usize,
    name: &str,
    errors: &Errors,
) -> Result<Vec<f64>, IoError> {
    rows.iter()
        .map(|r| {
            let text = &r.fields[index];
            let problem = match text.parse::<f64>() {
                Ok(value) if value.is_finite() => return Ok(value),
                Ok(_) => CsvProblem::NonFinite {
                    column: name.to_owned(),
                    found: text.clone(),
                },
                Err(_) => CsvProblem::NotANumber {
                    column: name.to_owned(),
                    found: text.clone(),
                },
            };
            Err(errors.at(r.line, Some(index + 1), problem))
        })
        .collect()
}

fn read_labels(
    rows: &[Record],
    index: usize,
    name: &str,
    errors: &Errors,
) -> Result<ColumnData, IoError> {
    let mut labels: Vec<String> = Vec::new();
    let mut codes = Vec::with_capacity(rows.len());
    for r in rows {
        let text = &r.fields[index];
        let position = labels
            .iter()
            .position(|l| l == text)
            .unwrap_or(labels.len());
        if position == labels.len() {
            labels.push(text.clone());
        }
        let code = u8::try_from(position)
            .ok()
            .filter(|_| labels.len() <= MAX_LABELS)
            .ok_or_else(|| {
                errors.at(
                    r.line,
                    Some(index + 1),
                    CsvProblem::TooManyLabels {
                        column: name.to_owned(),
                    },
                )
            })?;
        codes.push(code);
    }
    Ok(ColumnData::Label { codes, labels })
}
