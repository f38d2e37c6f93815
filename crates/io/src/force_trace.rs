//! Force traces for analysis: stage position, force and optionally time, read either from the
//! simulator's `trace.csv` (the schema of [`crate::trace`]) or from any delimited text by the
//! `POS,FORCE[,TIME]` column rule: each entry is a header name when the file has a header
//! (every name must be in it) or a 0-based column number (the only form for a file without a
//! header), scaled to SI by the caller's unit factors.
//!
//! Errors name the file, and the line and column where one is at fault: missing columns, text
//! in a number, a time column that does not increase, an empty file.

use crate::trace::{self, TraceError};
use crate::{CsvSpec, IoError, PushTrace, Table};
use std::path::{Path, PathBuf};

/// Position units a generic trace may use, with their factor to m.
pub const POSITION_UNITS: &[(&str, f64)] = &[("m", 1.0), ("um", 1e-6), ("nm", 1e-9)];
/// Force units a generic trace may use, with their factor to N.
pub const FORCE_UNITS: &[(&str, f64)] = &[("N", 1.0), ("uN", 1e-6), ("nN", 1e-9)];
/// Time units a generic trace may use, with their factor to s.
pub const TIME_UNITS: &[(&str, f64)] = &[("s", 1.0), ("ms", 1e-3)];

/// A force trace in SI units, one entry per sample.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ForceTrace {
    /// Stage position along the push, m.
    pub position_m: Vec<f64>,
    /// Measured force, N.
    pub force_n: Vec<f64>,
    /// Time of each sample, s, when the file has a time column.
    pub time_s: Option<Vec<f64>>,
    /// Mean sampling interval (t_last − t_first)/(n − 1), s, when there is a time column with at
    /// least two samples.
    pub sample_interval_s: Option<f64>,
    /// Particle centre along the push (ground truth of a simulator trace), m.
    pub particle_m: Option<Vec<f64>>,
    /// The 1-based file line of each sample, for messages.
    pub lines: Vec<u64>,
}

/// Why a force trace cannot be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ForceTraceError {
    /// Unreadable or malformed delimited text (the message names file, line and column).
    #[error(transparent)]
    Io(#[from] IoError),
    /// A malformed simulator trace.
    #[error(transparent)]
    Trace(#[from] TraceError),
    /// A time column that does not increase strictly.
    #[error(
        "{}: line {line}, column {column} (`{name}`): time must increase; {value:e} follows {previous:e}",
        .path.display()
    )]
    TimeNotIncreasing {
        /// The file.
        path: PathBuf,
        /// 1-based line of the offending sample.
        line: u64,
        /// 1-based column of the time in the file.
        column: usize,
        /// The time column's name.
        name: String,
        /// The time before, in the file's unit.
        previous: f64,
        /// The offending time, in the file's unit.
        value: f64,
    },
    /// Not 2 or 3 column entries.
    #[error(
        "`--columns` = `{given}`: give 2 or 3 entries, POS,FORCE or POS,FORCE,TIME (header names or 0-based column numbers)"
    )]
    ColumnCount {
        /// The entries as given, comma-separated.
        given: String,
    },
    /// Two entries pick the same file column.
    #[error(
        "`--columns` = `{given}`: column {column} (`{name}`) is named twice; position, force and time need their own columns"
    )]
    ColumnTwice {
        /// The entries as given, comma-separated.
        given: String,
        /// The 0-based file column.
        column: usize,
        /// Its name (header name, or `column_<k+1>` without a header).
        name: String,
    },
    /// A column number beyond the file's last column.
    #[error("`--columns` entry `{entry}`: {} has {count} columns ({available})", .path.display())]
    ColumnOutOfRange {
        /// The file.
        path: PathBuf,
        /// The 0-based number given.
        entry: usize,
        /// Columns in the file.
        count: usize,
        /// The columns there are (`0: \`pos\`, ...` or `0 to n-1`).
        available: String,
    },
    /// A name that is not in the header.
    #[error(
        "`--columns` entry `{entry}`: the header of {} has no column named `{entry}`; it has {available} (give a name or a 0-based number)",
        .path.display()
    )]
    NoSuchColumn {
        /// The file.
        path: PathBuf,
        /// The name given.
        entry: String,
        /// The header's columns (`0: \`pos\`, 1: \`force\``).
        available: String,
    },
    /// A name given for a file without a header.
    #[error(
        "`--columns` entry `{entry}` is a name, but {} has no header (its first row is numbers): give 0-based column numbers, e.g. `--columns 0,1`",
        .path.display()
    )]
    NameWithoutHeader {
        /// The file.
        path: PathBuf,
        /// The name given.
        entry: String,
    },
    /// A header name carrying a unit (`force (V)`, `pos [mm]`) that is not in the allowed list,
    /// with no unit flag to override it.
    #[error(
        "{}: line 1, column {} (`{}`): unit `{}` from the header is not allowed; allowed: {} (or give `--{}`)",
        .0.path.display(), .0.column, .0.name, .0.unit, .0.allowed.join(", "), .0.key
    )]
    HeaderUnit(Box<HeaderUnitError>),
    /// A unit not in the allowed list.
    #[error("`--{key}` = `{value}`: unknown unit; allowed: {}", .allowed.join(", "))]
    UnknownUnit {
        /// The setting that names the unit (`position-unit`, `force-unit`, `time-unit`).
        key: String,
        /// The unit given.
        value: String,
        /// The allowed units.
        allowed: Vec<String>,
    },
}

/// The details of [`ForceTraceError::HeaderUnit`].
#[derive(Debug)]
pub struct HeaderUnitError {
    /// The file.
    pub path: PathBuf,
    /// 1-based column.
    pub column: usize,
    /// The header name.
    pub name: String,
    /// The unit found in it.
    pub unit: String,
    /// The flag that sets it (`position-unit`, ...).
    pub key: String,
    /// The allowed units.
    pub allowed: Vec<String>,
}

/// The SI factor of `value` in the unit table `allowed` (e.g. [`POSITION_UNITS`]); the error
/// names the setting `key`, the value and the allowed units.
pub fn unit_factor(
    key: &str,
    value: &str,
    allowed: &[(&str, f64)],
) -> Result<f64, ForceTraceError> {
    allowed
        .iter()
        .find(|(u, _)| *u == value)
        .map(|(_, f)| *f)
        .ok_or_else(|| ForceTraceError::UnknownUnit {
            key: key.to_owned(),
            value: value.to_owned(),
            allowed: allowed.iter().map(|(u, _)| (*u).to_owned()).collect(),
        })
}

/// The unit a header name carries: the text in the last `(...)` or `[...]` (`force (nN)`,
/// `pos [um]`), or after the last `_` when that is one of `allowed` (`force_nN`, `z_nm`).
pub fn header_unit<'a>(name: &'a str, allowed: &[(&str, f64)]) -> Option<&'a str> {
    let name = name.trim();
    for (open, close) in [('(', ')'), ('[', ']')] {
        if let Some(inner) = name.strip_suffix(close)
            && let Some(k) = inner.rfind(open)
        {
            return Some(inner[k + 1..].trim());
        }
    }
    let (_, tail) = name.rsplit_once('_')?;
    allowed.iter().any(|(u, _)| *u == tail).then_some(tail)
}

/// The SI factor of one column: the flag's when given, else the header's unit
/// ([`header_unit`], which must be in `allowed`), else 1 (SI).
fn column_scale(
    path: &Path,
    flag: Option<f64>,
    header: Option<(&str, usize)>,
    key: &str,
    allowed: &[(&str, f64)],
) -> Result<f64, ForceTraceError> {
    if let Some(f) = flag {
        return Ok(f);
    }
    let Some((name, file_column)) = header else {
        return Ok(1.0);
    };
    match header_unit(name, allowed) {
        None => Ok(1.0),
        Some(unit) => allowed
            .iter()
            .find(|(u, _)| *u == unit)
            .map(|(_, f)| *f)
            .ok_or_else(|| {
                ForceTraceError::HeaderUnit(Box::new(HeaderUnitError {
                    path: path.to_owned(),
                    column: file_column + 1,
                    name: name.to_owned(),
                    unit: unit.to_owned(),
                    key: key.to_owned(),
                    allowed: allowed.iter().map(|(u, _)| (*u).to_owned()).collect(),
                }))
            }),
    }
}

fn column(table: &Table, name: &str) -> Vec<f64> {
    table
        .column(name)
        .and_then(|c| c.as_f64())
        .map(<[f64]>::to_vec)
        .unwrap_or_default()
}

/// The mean sampling interval of a time column in the file's unit, times `scale` (to s).
fn interval(t: &[f64], scale: f64) -> Option<f64> {
    (t.len() >= 2).then(|| scale * (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64)
}

/// Refuses a time column that does not increase, naming the line and the file's 1-based column.
fn check_time(
    path: &Path,
    table: &Table,
    name: &str,
    file_column: usize,
) -> Result<(), ForceTraceError> {
    crate::check_monotonic(table, name).map_err(|e| match e {
        IoError::NotIncreasing {
            line: Some(line),
            value,
            previous,
            ..
        } => ForceTraceError::TimeNotIncreasing {
            path: path.to_owned(),
            line,
            column: file_column,
            name: name.to_owned(),
            previous,
            value,
        },
        other => other.into(),
    })
}

impl ForceTrace {
    /// Reads the simulator's `trace.csv`: `stage_y_m`, `force_measured_n`, `t_s` (which must
    /// increase) and `particle_y_m` as the ground truth.
    pub fn read_sim(path: impl AsRef<Path>) -> Result<Self, ForceTraceError> {
        let path = path.as_ref();
        let (t, lines) = PushTrace::read_csv_with_lines(path)?;
        let mut time = Table::new();
        time.push_f64(trace::TIME, "s", "time", t.t_s.clone());
        time.row_lines = Some(lines.clone());
        let time_column = 1 + trace::COLUMNS
            .iter()
            .position(|c| c.name == trace::TIME)
            .unwrap_or(0);
        check_time(path, &time, trace::TIME, time_column)?;
        Ok(Self {
            sample_interval_s: interval(&t.t_s, 1.0),
            time_s: Some(t.t_s),
            position_m: t.stage_y_m,
            force_n: t.force_measured_n,
            particle_m: Some(t.particle_y_m),
            lines,
        })
    }

    /// Reads a generic delimited trace: `columns` is `POS,FORCE[,TIME]`, each a header name
    /// (when the file has a header) or a 0-based column number; `scale` the SI factors of
    /// position, force and time (see [`unit_factor`]), each `None` to take the unit from the
    /// header name ([`header_unit`]: `force (nN)`, `pos [um]`, `t_ms`; SI without one). A time
    /// column must increase.
    pub fn read_columns(
        path: impl AsRef<Path>,
        columns: &[String],
        scale: (Option<f64>, Option<f64>, Option<f64>),
    ) -> Result<Self, ForceTraceError> {
        let path = path.as_ref();
        let given = columns.join(",");
        if !(2..=3).contains(&columns.len()) {
            return Err(ForceTraceError::ColumnCount { given });
        }
        let number = |c: &str| {
            (!c.is_empty() && c.bytes().all(|b| b.is_ascii_digit()))
                .then(|| c.parse::<usize>().ok())
                .flatten()
        };
        let once = |picked: &[(String, usize)]| -> Result<(), ForceTraceError> {
            for (k, (name, file_column)) in picked.iter().enumerate() {
                if picked[..k].iter().any(|(_, c)| c == file_column) {
                    return Err(ForceTraceError::ColumnTwice {
                        given: given.clone(),
                        column: *file_column,
                        name: name.clone(),
                    });
                }
            }
            Ok(())
        };
        let header = crate::read_csv_header(path, &CsvSpec::default())?;
        // (table name, 0-based file column) of position, force, time
        let (table, picked): (Table, Vec<(String, usize)>) = match &header {
            Some(names) => {
                let listed = names
                    .iter()
                    .enumerate()
                    .map(|(k, n)| format!("{k}: `{n}`"))
                    .collect::<Vec<_>>()
                    .join(", ");
                let picked = columns
                    .iter()
                    .map(|c| match number(c) {
                        Some(k) if k < names.len() => Ok((names[k].clone(), k)),
                        Some(k) => Err(ForceTraceError::ColumnOutOfRange {
                            path: path.to_owned(),
                            entry: k,
                            count: names.len(),
                            available: listed.clone(),
                        }),
                        None => names
                            .iter()
                            .position(|n| n == c)
                            .map(|k| (c.clone(), k))
                            .ok_or_else(|| ForceTraceError::NoSuchColumn {
                                path: path.to_owned(),
                                entry: c.clone(),
                                available: listed.clone(),
                            }),
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                once(&picked)?;
                let spec = CsvSpec {
                    columns: Some(picked.iter().map(|(n, _)| n.clone()).collect()),
                    has_header: Some(true),
                    ..CsvSpec::default()
                };
                (crate::read_csv(path, &spec)?, picked)
            }
            None => {
                let spec = CsvSpec {
                    has_header: Some(false),
                    ..CsvSpec::default()
                };
                let table = crate::read_csv(path, &spec)?;
                let width = table.columns.len();
                let picked = columns
                    .iter()
                    .map(|c| match number(c) {
                        Some(k) if k < width => Ok((format!("column_{}", k + 1), k)),
                        Some(k) => Err(ForceTraceError::ColumnOutOfRange {
                            path: path.to_owned(),
                            entry: k,
                            count: width,
                            available: format!("0 to {}", width - 1),
                        }),
                        None => Err(ForceTraceError::NameWithoutHeader {
                            path: path.to_owned(),
                            entry: c.clone(),
                        }),
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                once(&picked)?;
                (table, picked)
            }
        };
        let named = |k: usize| {
            header
                .as_ref()
                .and(picked.get(k))
                .map(|(n, c)| (n.as_str(), *c))
        };
        let sy = column_scale(path, scale.0, named(0), "position-unit", POSITION_UNITS)?;
        let sf = column_scale(path, scale.1, named(1), "force-unit", FORCE_UNITS)?;
        let st = column_scale(path, scale.2, named(2), "time-unit", TIME_UNITS)?;
        let scaled = |name: &str, s: f64| -> Vec<f64> {
            column(&table, name).into_iter().map(|v| v * s).collect()
        };
        let time = picked.get(2);
        if let Some((name, file_column)) = time {
            check_time(path, &table, name, file_column + 1)?;
        }
        Ok(Self {
            position_m: scaled(&picked[0].0, sy),
            force_n: scaled(&picked[1].0, sf),
            time_s: time.map(|(name, _)| scaled(name, st)),
            sample_interval_s: time.and_then(|(name, _)| interval(&column(&table, name), st)),
            particle_m: None,
            lines: table.row_lines.clone().unwrap_or_default(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(dir: &tempfile::TempDir, name: &str, text: &str) -> PathBuf {
        let path = dir.path().join(name);
        std::fs::write(&path, text).expect("write the test file");
        path
    }

    fn cols(c: &[&str]) -> Vec<String> {
        c.iter().map(|s| (*s).to_owned()).collect()
    }

    /// Header names pick columns in any order; nm, nN and ms scale to m, N and s; the interval
    /// is (t_last − t_first)/(n − 1).
    #[test]
    fn header_names_scale_to_si() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = file(&dir, "t.csv", "time,force,pos\n0,2,10\n2,4,30\n4,8,50\n");
        let t = ForceTrace::read_columns(
            &path,
            &cols(&["pos", "force", "time"]),
            (Some(1e-9), Some(1e-9), Some(1e-3)),
        )
        .expect("a valid trace");
        assert_eq!(t.position_m, vec![10.0 * 1e-9, 30.0 * 1e-9, 50.0 * 1e-9]);
        assert_eq!(t.force_n, vec![2.0 * 1e-9, 4.0 * 1e-9, 8.0 * 1e-9]);
        assert_eq!(t.time_s, Some(vec![0.0, 2.0 * 1e-3, 4.0 * 1e-3]));
        assert_eq!(t.sample_interval_s, Some(1e-3 * 4.0 / 2.0));
        assert_eq!(t.lines, vec![2, 3, 4]);
    }

    /// Without a header only 0-based numbers work; a time that falls names line and column.
    #[test]
    fn headerless_numbers_and_time_errors() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = file(&dir, "h.csv", "1,5,0\n2,6,1\n3,7,1\n");
        let e = ForceTrace::read_columns(&path, &cols(&["0", "1", "2"]), (None, None, None))
            .expect_err("time does not increase")
            .to_string();
        assert!(
            e.contains("line 3, column 3 (`column_3`): time must increase"),
            "{e}"
        );
        let t = ForceTrace::read_columns(&path, &cols(&["1", "0"]), (None, None, None))
            .expect("no time column");
        assert_eq!(
            (t.position_m, t.force_n),
            (vec![5.0, 6.0, 7.0], vec![1.0, 2.0, 3.0])
        );
        assert_eq!(t.sample_interval_s, None);
        let e = ForceTrace::read_columns(&path, &cols(&["pos", "1"]), (None, None, None))
            .expect_err("names need a header");
        assert!(
            matches!(e, ForceTraceError::NameWithoutHeader { .. }),
            "{e}"
        );
        let e = ForceTrace::read_columns(&path, &cols(&["0", "3"]), (None, None, None))
            .expect_err("no column 3")
            .to_string();
        assert!(e.contains("has 3 columns (0 to 2)"), "{e}");
        let e = ForceTrace::read_columns(&path, &cols(&["1", "1"]), (None, None, None))
            .expect_err("one column twice");
        assert!(
            matches!(e, ForceTraceError::ColumnTwice { column: 1, .. }),
            "{e}"
        );
    }

    /// Units come from the header names when no flag is given (`(nm)`, `[nN]`, `_ms`); a
    /// flag overrides the header; a unit outside the table is refused naming line 1 and the
    /// column; comment lines are skipped.
    #[test]
    fn header_units_scale_to_si() {
        let dir = tempfile::tempdir().expect("tempdir");
        let text = "# instrument export\npos (nm),force [nN],t_ms\n10,2,0\n# marker\n20,4,5\n";
        let path = file(&dir, "u.csv", text);
        let t = ForceTrace::read_columns(&path, &cols(&["0", "1", "2"]), (None, None, None))
            .expect("header units");
        assert_eq!(t.position_m, vec![10.0 * 1e-9, 20.0 * 1e-9]);
        assert_eq!(t.force_n, vec![2.0 * 1e-9, 4.0 * 1e-9]);
        assert_eq!(t.time_s, Some(vec![0.0, 5.0 * 1e-3]));
        assert_eq!(t.lines, vec![3, 5]);
        let t = ForceTrace::read_columns(&path, &cols(&["0", "1"]), (Some(1e-6), None, None))
            .expect("a flag overrides");
        assert_eq!(t.position_m[0], 10.0 * 1e-6);
        let path = file(&dir, "v.csv", "pos (nm),force (V)\n1,2\n2,3\n");
        let e = ForceTrace::read_columns(&path, &cols(&["0", "1"]), (None, None, None))
            .expect_err("volts are no force")
            .to_string();
        assert!(
            e.contains("line 1, column 2 (`force (V)`): unit `V`") && e.contains("--force-unit"),
            "{e}"
        );
        assert_eq!(header_unit("z_nm", POSITION_UNITS), Some("nm"));
        assert_eq!(header_unit("stage_y", POSITION_UNITS), None);
    }

    #[test]
    fn units_are_looked_up_or_refused() {
        assert_eq!(
            unit_factor("force-unit", "nN", FORCE_UNITS).ok(),
            Some(1e-9)
        );
        let e = unit_factor("force-unit", "kg", FORCE_UNITS)
            .expect_err("kg is no force")
            .to_string();
        assert_eq!(e, "`--force-unit` = `kg`: unknown unit; allowed: N, uN, nN");
    }
}
