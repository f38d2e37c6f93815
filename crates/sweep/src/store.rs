//! The on-disk formats: `sweep.json` (what was swept) and `results.csv` (one row per point).

use crate::error::SweepError;
use crate::grid::{Grid, ParamRange, Shard};
use crate::runner::RunSpec;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// File name of the sweep description inside an output directory.
pub const SPEC_FILE: &str = "sweep.json";
/// File name of the result table inside an output directory.
pub const RESULTS_FILE: &str = "results.csv";
/// The `format` tag written into `sweep.json`.
pub const SPEC_FORMAT: &str = "nanopush-sweep/1";
/// The status of a point that succeeded.
pub const STATUS_OK: &str = "ok";

/// What a sweep runs: the grid, which shard of it, the output columns and the scenario's
/// fingerprint.
///
/// Stored as `sweep.json`:
/// `{"format": "nanopush-sweep/1", "params": [{"key", "start", "stop", "n", "list"?}, ...],
/// "shard": {"index", "count"} | null, "outputs": [...], "fingerprint": "..."}`.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSpec {
    /// The swept parameters.
    pub grid: Grid,
    /// The part of the grid this run computes; `None` for all of it.
    pub shard: Option<Shard>,
    /// Output column names, each ending in its SI unit, e.g. `tip_lag_y_m`, `peak_force_n`.
    pub outputs: Vec<String>,
    /// The caller's hash of the base scenario, compared on resume and merge to detect a changed
    /// scenario.
    pub fingerprint: String,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecFile {
    format: String,
    params: Vec<ParamRange>,
    shard: Option<Shard>,
    outputs: Vec<String>,
    fingerprint: String,
}

impl SweepSpec {
    /// Checks the grid and that output names are non-empty, unique, free of CSV-breaking
    /// characters and distinct from the parameter keys and from `index` and `status`.
    pub fn validate(&self) -> Result<(), SweepError> {
        self.grid.validate()?;
        if let Some(s) = self.shard
            && s.index >= s.count
        {
            return Err(crate::error::ParseError::Shard {
                arg: s.to_string(),
                problem: format!("I = {} is not below N = {}", s.index, s.count),
            }
            .into());
        }
        for (i, name) in self.outputs.iter().enumerate() {
            let bad = |problem: &str| SweepError::BadOutput {
                name: name.clone(),
                problem: problem.to_string(),
            };
            if name.is_empty()
                || name
                    .chars()
                    .any(|c| c.is_whitespace() || matches!(c, ',' | '"'))
            {
                return Err(bad(
                    "must be non-empty, without spaces, `,` or `\"`, e.g. `tip_lag_y_m`",
                ));
            }
            if name == "index" || name == "status" {
                return Err(bad("`index` and `status` are reserved columns"));
            }
            if self.outputs[..i].contains(name) {
                return Err(bad("listed twice"));
            }
            if self.grid.params.iter().any(|p| &p.key == name) {
                return Err(bad("is also a swept parameter key"));
            }
        }
        for p in &self.grid.params {
            if p.key == "index" || p.key == "status" {
                return Err(SweepError::BadOutput {
                    name: p.key.clone(),
                    problem: "`index` and `status` are reserved columns".to_string(),
                });
            }
        }
        Ok(())
    }

    /// The `results.csv` header: `index`, the parameter keys, the outputs, `status`.
    pub fn header(&self) -> Vec<String> {
        std::iter::once("index".to_string())
            .chain(self.grid.params.iter().map(|p| p.key.clone()))
            .chain(self.outputs.iter().cloned())
            .chain(std::iter::once("status".to_string()))
            .collect()
    }

    /// Indices of the grid points this spec's shard covers, ascending.
    pub fn indices(&self) -> Vec<usize> {
        (0..self.grid.len())
            .filter(|&i| self.shard.is_none_or(|s| s.contains(i)))
            .collect()
    }

    /// What differs between two specs in grid, outputs or fingerprint (the shard is ignored),
    /// as text naming both values (`self`'s as "there", `other`'s as "now"); `None` when they
    /// describe the same sweep.
    pub fn difference(&self, other: &SweepSpec) -> Option<String> {
        self.difference_labelled(other, "there", "now")
    }

    /// [`SweepSpec::difference`] with the words that follow each side's value.
    pub(crate) fn difference_labelled(
        &self,
        other: &SweepSpec,
        mine: &str,
        theirs: &str,
    ) -> Option<String> {
        if self.fingerprint != other.fingerprint {
            return Some(format!(
                "scenario fingerprint `{}` {mine}, `{}` {theirs} (the base scenario changed)",
                self.fingerprint, other.fingerprint
            ));
        }
        if self.outputs != other.outputs {
            return Some(format!(
                "outputs [{}] {mine}, [{}] {theirs}",
                self.outputs.join(", "),
                other.outputs.join(", ")
            ));
        }
        let keys = |s: &SweepSpec| {
            s.grid
                .params
                .iter()
                .map(|p| p.key.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        };
        if keys(self) != keys(other) {
            return Some(format!(
                "parameters [{}] {mine}, [{}] {theirs}",
                keys(self),
                keys(other)
            ));
        }
        for (a, b) in self.grid.params.iter().zip(&other.grid.params) {
            if a.values() != b.values() {
                return Some(format!(
                    "parameter `{}` takes {} {mine}, {} {theirs}",
                    a.key,
                    describe(a),
                    describe(b)
                ));
            }
        }
        None
    }
}

fn describe(p: &ParamRange) -> String {
    match &p.list {
        Some(v) => v
            .iter()
            .map(|x| format_f64(*x))
            .collect::<Vec<_>>()
            .join(","),
        None => format!("{}:{}:{}", format_f64(p.start), format_f64(p.stop), p.n),
    }
}

/// Shortest text that parses back to the same `f64`: plain decimals for magnitudes in
/// `[1e-4, 1e16)`, exponent form (`2.5e-8`) otherwise; `NaN`, `inf`, `-inf` for non-finite values.
pub fn format_f64(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() || (1e-4..1e16).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Writes `bytes` to `path` through a temporary file in the same directory and a rename, so a
/// reader never sees a half-written file.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), SweepError> {
    let tmp = path.with_extension("tmp");
    let mut file = std::fs::File::create(&tmp).map_err(|e| SweepError::io(&tmp, e))?;
    file.write_all(bytes)
        .and_then(|()| file.sync_all())
        .map_err(|e| SweepError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| SweepError::io(path, e))
}

/// The text of `sweep.json` for `spec`.
fn spec_text(spec: &SweepSpec, path: &Path) -> Result<String, SweepError> {
    let file = SpecFile {
        format: SPEC_FORMAT.to_string(),
        params: spec.grid.params.clone(),
        shard: spec.shard,
        outputs: spec.outputs.clone(),
        fingerprint: spec.fingerprint.clone(),
    };
    let mut text = serde_json::to_string_pretty(&file).map_err(|e| SweepError::Spec {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    text.push('\n');
    Ok(text)
}

/// Writes `dir/sweep.json`.
pub(crate) fn write_spec(dir: &Path, spec: &SweepSpec) -> Result<(), SweepError> {
    let path = dir.join(SPEC_FILE);
    write_atomic(&path, spec_text(spec, &path)?.as_bytes())
}

/// Reads `dir/sweep.json`.
pub fn read_spec(dir: &Path) -> Result<SweepSpec, SweepError> {
    let path = dir.join(SPEC_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| SweepError::io(&path, e))?;
    parse_spec(&text, &path)
}

/// Parses the text of a `sweep.json` read from `path`.
fn parse_spec(text: &str, path: &Path) -> Result<SweepSpec, SweepError> {
    let spec_err = |message: String| SweepError::Spec {
        path: path.to_path_buf(),
        message,
    };
    let file: SpecFile = serde_json::from_str(text).map_err(|e| spec_err(e.to_string()))?;
    if file.format != SPEC_FORMAT {
        return Err(spec_err(format!(
            "format `{}`; allowed: `{SPEC_FORMAT}`",
            file.format
        )));
    }
    let spec = SweepSpec {
        grid: Grid {
            params: file.params,
        },
        shard: file.shard,
        outputs: file.outputs,
        fingerprint: file.fingerprint,
    };
    spec.validate().map_err(|e| spec_err(e.to_string()))?;
    Ok(spec)
}

/// `sweep.json` is the runner's spec of a sweep: a resumed sweep must agree in grid, outputs
/// and fingerprint (the shard may differ).
impl RunSpec for SweepSpec {
    fn file_name(&self) -> &str {
        SPEC_FILE
    }

    fn render(&self) -> Result<String, SweepError> {
        spec_text(self, Path::new(SPEC_FILE))
    }

    fn difference(&self, stored: &str, path: &Path) -> Result<Option<String>, SweepError> {
        Ok(parse_spec(stored, path)?.difference(self))
    }
}

/// One row of `results.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct ResultRow {
    /// The grid index.
    pub index: usize,
    /// Parameter values, in the grid's parameter order and the keys' units.
    pub params: Vec<f64>,
    /// Output values in [`SweepSpec::outputs`] order and their units; NaN where the cell is
    /// empty (a failed point).
    pub outputs: Vec<f64>,
    /// `ok`, or the error text of a failed point.
    pub status: String,
}

impl ResultRow {
    /// True when the point succeeded.
    pub fn is_ok(&self) -> bool {
        self.status == STATUS_OK
    }
}

/// A validated row with its original text, for resume and byte-exact merging.
pub(crate) struct RawRow {
    pub row: ResultRow,
    pub record: csv::StringRecord,
}

/// Reads and checks a `results.csv` against `spec`: the header, the field count, every number,
/// that the index is on the grid and that the parameter values are the grid's.
pub(crate) fn read_raw(path: &Path, spec: &SweepSpec) -> Result<Vec<RawRow>, SweepError> {
    let header = spec.header();
    let np = spec.grid.params.len();
    let no = spec.outputs.len();
    let mut rows = Vec::new();
    crate::runner::for_each_record(path, &header, |line, record| {
        let err = |column: Option<&str>, message: String| SweepError::Csv {
            path: path.to_path_buf(),
            line,
            column: column.map(str::to_string),
            message,
        };
        let index: usize = record[0].parse().map_err(|_| {
            err(
                Some("index"),
                format!("`{}` is not a grid index", &record[0]),
            )
        })?;
        let point = spec.grid.point(index).ok_or_else(|| {
            err(
                Some("index"),
                format!("{index} is past the grid's {} points", spec.grid.len()),
            )
        })?;
        let mut params = Vec::with_capacity(np);
        for (j, (key, value)) in point.values.iter().enumerate() {
            let cell = &record[1 + j];
            let v: f64 = cell
                .parse()
                .map_err(|_| err(Some(key), format!("`{cell}` is not a number")))?;
            if v != *value {
                return Err(err(
                    Some(key),
                    format!(
                        "{cell} is not the grid value {} of index {index}",
                        format_f64(*value)
                    ),
                ));
            }
            params.push(v);
        }
        let mut outputs = Vec::with_capacity(no);
        for (j, name) in spec.outputs.iter().enumerate() {
            let cell = &record[1 + np + j];
            let v = if cell.is_empty() {
                f64::NAN
            } else {
                cell.parse()
                    .map_err(|_| err(Some(name), format!("`{cell}` is not a number")))?
            };
            outputs.push(v);
        }
        let status = record[1 + np + no].to_string();
        if status.is_empty() {
            return Err(err(
                Some("status"),
                "empty; allowed: `ok` or an error text".to_string(),
            ));
        }
        rows.push(RawRow {
            row: ResultRow {
                index,
                params,
                outputs,
                status,
            },
            record: record.clone(),
        });
        Ok(())
    })?;
    Ok(rows)
}

/// The directory holding `sweep.json` for a `results.csv` path, or the path itself when it is
/// a directory.
fn sweep_dir(path: &Path) -> (PathBuf, PathBuf) {
    if path.is_dir() {
        (path.to_path_buf(), path.join(RESULTS_FILE))
    } else {
        let dir = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        (dir.to_path_buf(), path.to_path_buf())
    }
}

/// Reads a `results.csv` (or the one inside the directory `path`), using the `sweep.json` beside
/// it to split the columns into parameters and outputs. Rows come in file order. Errors name the
/// line and column at fault.
pub fn read_results(path: &Path) -> Result<Vec<ResultRow>, SweepError> {
    let (dir, csv_path) = sweep_dir(path);
    let spec = read_spec(&dir)?;
    Ok(read_raw(&csv_path, &spec)?
        .into_iter()
        .map(|r| r.row)
        .collect())
}

/// Writes the header and `rows` as a complete `results.csv` at `path` (atomically).
pub(crate) fn write_results(
    path: &Path,
    spec: &SweepSpec,
    rows: impl Iterator<Item = csv::StringRecord>,
) -> Result<(), SweepError> {
    let csv_err = |e: csv::Error| SweepError::io(path, std::io::Error::other(e.to_string()));
    let mut writer = csv::Writer::from_writer(Vec::new());
    writer.write_record(spec.header()).map_err(csv_err)?;
    for r in rows {
        writer.write_record(&r).map_err(csv_err)?;
    }
    let bytes = writer
        .into_inner()
        .map_err(|e| SweepError::io(path, std::io::Error::other(e.to_string())))?;
    write_atomic(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn number_text_is_compact() {
        assert_eq!(format_f64(2.5e-8), "2.5e-8");
        assert_eq!(format_f64(0.25), "0.25");
        assert_eq!(format_f64(-3.0), "-3");
        assert_eq!(format_f64(0.0), "0");
        assert_eq!(format_f64(1e20), "1e20");
        assert_eq!(format_f64(f64::NAN), "NaN");
        assert_eq!(format_f64(f64::NEG_INFINITY), "-inf");
    }

    proptest! {
        #[test]
        fn number_text_round_trips(bits: u64) {
            let v = f64::from_bits(bits);
            let back: f64 = format_f64(v).parse().unwrap();
            prop_assert!(back.to_bits() == v.to_bits() || (v.is_nan() && back.is_nan()));
        }
    }

    #[test]
    fn output_names_are_checked() {
        let spec = |outputs: &[&str]| SweepSpec {
            grid: Grid::new(vec!["a_m=1,2".parse().unwrap()]).unwrap(),
            shard: None,
            outputs: outputs.iter().map(|s| s.to_string()).collect(),
            fingerprint: String::new(),
        };
        assert!(spec(&["y_m", "f_n"]).validate().is_ok());
        for (outs, part) in [
            (&["y_m", "y_m"][..], "twice"),
            (&["a_m"][..], "parameter"),
            (&["status"][..], "reserved"),
            (&["y m"][..], "spaces"),
        ] {
            let m = spec(outs).validate().unwrap_err().to_string();
            assert!(m.contains(part), "{outs:?}: {m}");
        }
    }
}
