//! The push-trace file schema (`trace.csv`, `trace.npy` + `trace.npy.json`): one row per
//! output sample of a simulated push, the columns below in this order, SI units.
//!
//! | column | unit | what |
//! | --- | --- | --- |
//! | `t_s` | s | time |
//! | `stage_x_m`, `stage_y_m`, `stage_z_m` | m | base (undeflected tip-sphere centre) in stage coordinates |
//! | `tip_x_m`, `tip_y_m`, `tip_z_m` | m | tip-sphere centre |
//! | `particle_x_m`, `particle_y_m` | m | particle centre |
//! | `particle_spin_rad_s` | rad/s | spin about the push-normal axis (forward rolling positive) |
//! | `particle_yaw_rad` | rad | rotation about the vertical axis |
//! | `force_measured_n` | N | measured force F_meas (sensor model, noise, drift) |
//! | `normal_force_tp_n` | N | tip–particle normal force F_n (compressive positive) |
//! | `friction_ps_n` | N | substrate friction on the particle along the push |
//! | `mode` | – | motion mode, one of [`MODE_LABELS`] (CSV: the text; NPY: the code) |
//!
//! [`PushTrace`] is the plain-data form; [`PushTrace::to_table`] / [`PushTrace::from_table`]
//! convert to and from a [`Table`], [`PushTrace::write_csv`], [`PushTrace::write_npy`] and
//! [`PushTrace::read_csv`] do the files. This crate knows nothing of the simulator: whoever
//! fills a `PushTrace` maps its own motion modes to the codes of [`MODE_LABELS`].

use crate::{ColumnData, CsvSpec, IoError, Table};
use std::fmt;
use std::path::{Path, PathBuf};

/// The motion-mode labels of the `mode` column, in code order (code `k` is `MODE_LABELS[k]`).
pub const MODE_LABELS: [&str; 6] = ["free", "stick", "sliding", "rolling", "spinning", "lost"];

/// One column of the schema: its name (the CSV header), unit and description.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ColumnSpec {
    /// Column name, ending with the unit (`t_s`, `stage_y_m`, ...).
    pub name: &'static str,
    /// Unit of the values (empty for the `mode` label column).
    pub unit: &'static str,
    /// What the column holds.
    pub description: &'static str,
}

const fn spec(name: &'static str, unit: &'static str, description: &'static str) -> ColumnSpec {
    ColumnSpec {
        name,
        unit,
        description,
    }
}

/// The columns of a push trace, in file order; the last one is the `mode` label column.
pub const COLUMNS: [ColumnSpec; 15] = [
    spec("t_s", "s", "time"),
    spec(
        "stage_x_m",
        "m",
        "base (undeflected tip-sphere centre) x in stage coordinates",
    ),
    spec(
        "stage_y_m",
        "m",
        "base (undeflected tip-sphere centre) y in stage coordinates",
    ),
    spec(
        "stage_z_m",
        "m",
        "base (undeflected tip-sphere centre) z in stage coordinates",
    ),
    spec("tip_x_m", "m", "tip-sphere centre x"),
    spec("tip_y_m", "m", "tip-sphere centre y"),
    spec("tip_z_m", "m", "tip-sphere centre z"),
    spec("particle_x_m", "m", "particle centre x"),
    spec("particle_y_m", "m", "particle centre y"),
    spec(
        "particle_spin_rad_s",
        "rad/s",
        "particle spin about the push-normal axis (forward rolling positive)",
    ),
    spec(
        "particle_yaw_rad",
        "rad",
        "particle rotation about the vertical axis",
    ),
    spec(
        "force_measured_n",
        "N",
        "measured force F_meas (sensor model, noise, drift); positive pushes the tip up",
    ),
    spec(
        "normal_force_tp_n",
        "N",
        "tip-particle normal force F_n (compressive positive)",
    ),
    spec(
        "friction_ps_n",
        "N",
        "substrate friction on the particle along the push",
    ),
    spec("mode", "", "motion mode"),
];

/// Name of the time column, s.
pub const TIME: &str = COLUMNS[0].name;
/// Name of the stage position along the push (the analysis's position axis), m.
pub const STAGE_Y: &str = COLUMNS[2].name;
/// Name of the particle centre along the push, m.
pub const PARTICLE_Y: &str = COLUMNS[8].name;
/// Name of the measured force column, N.
pub const FORCE_MEASURED: &str = COLUMNS[11].name;
/// Name of the motion-mode label column.
pub const MODE: &str = COLUMNS[14].name;

/// A push trace as plain data: one `Vec` per column of [`COLUMNS`], all of one length, SI
/// units (the field names are the column names).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PushTrace {
    /// Time, s.
    pub t_s: Vec<f64>,
    /// Base (undeflected tip-sphere centre) x in stage coordinates, m.
    pub stage_x_m: Vec<f64>,
    /// Base y (along the push), m.
    pub stage_y_m: Vec<f64>,
    /// Base z, m.
    pub stage_z_m: Vec<f64>,
    /// Tip-sphere centre x, m.
    pub tip_x_m: Vec<f64>,
    /// Tip-sphere centre y, m.
    pub tip_y_m: Vec<f64>,
    /// Tip-sphere centre z, m.
    pub tip_z_m: Vec<f64>,
    /// Particle centre x, m.
    pub particle_x_m: Vec<f64>,
    /// Particle centre y, m.
    pub particle_y_m: Vec<f64>,
    /// Particle spin about the push-normal axis (forward rolling positive), rad/s.
    pub particle_spin_rad_s: Vec<f64>,
    /// Particle rotation about the vertical axis, rad.
    pub particle_yaw_rad: Vec<f64>,
    /// Measured force F_meas (sensor model, noise, drift; positive pushes the tip up), N.
    pub force_measured_n: Vec<f64>,
    /// Tip–particle normal force F_n (compressive positive), N.
    pub normal_force_tp_n: Vec<f64>,
    /// Substrate friction on the particle along the push, N.
    pub friction_ps_n: Vec<f64>,
    /// Motion mode of each sample: an index into [`MODE_LABELS`].
    pub mode: Vec<u8>,
}

/// A trace file that does not hold a push trace (see [`PushTrace::read_csv`]).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TraceError {
    /// The file could not be read or is malformed text (missing column, text in a number, ...).
    #[error(transparent)]
    Io(#[from] IoError),
    /// A `mode` cell that is not one of [`MODE_LABELS`].
    #[error(
        "{}line {line}, column `{MODE}`: unknown mode `{found}`; allowed: {}",
        prefix(.path.as_deref()),
        MODE_LABELS.join(", ")
    )]
    UnknownMode {
        /// The file.
        path: Option<PathBuf>,
        /// 1-based line of the cell (its data row for a table built in memory).
        line: u64,
        /// The text found.
        found: String,
    },
    /// A table whose `mode` column holds numbers instead of labels.
    #[error("column `{MODE}` holds numbers; a push trace's mode column holds labels")]
    ModeNotLabels,
}

fn prefix(path: Option<&Path>) -> String {
    path.map(|p| format!("{}: ", p.display()))
        .unwrap_or_default()
}

impl PushTrace {
    /// Number of samples (rows).
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// The numeric columns in [`COLUMNS`] order (all but `mode`).
    fn numeric(&self) -> [&Vec<f64>; 14] {
        [
            &self.t_s,
            &self.stage_x_m,
            &self.stage_y_m,
            &self.stage_z_m,
            &self.tip_x_m,
            &self.tip_y_m,
            &self.tip_z_m,
            &self.particle_x_m,
            &self.particle_y_m,
            &self.particle_spin_rad_s,
            &self.particle_yaw_rad,
            &self.force_measured_n,
            &self.normal_force_tp_n,
            &self.friction_ps_n,
        ]
    }

    fn numeric_mut(&mut self) -> [&mut Vec<f64>; 14] {
        [
            &mut self.t_s,
            &mut self.stage_x_m,
            &mut self.stage_y_m,
            &mut self.stage_z_m,
            &mut self.tip_x_m,
            &mut self.tip_y_m,
            &mut self.tip_z_m,
            &mut self.particle_x_m,
            &mut self.particle_y_m,
            &mut self.particle_spin_rad_s,
            &mut self.particle_yaw_rad,
            &mut self.force_measured_n,
            &mut self.normal_force_tp_n,
            &mut self.friction_ps_n,
        ]
    }

    /// The trace as a [`Table`] with the [`COLUMNS`] names, units and descriptions, `mode` as a
    /// label column over [`MODE_LABELS`].
    pub fn to_table(&self) -> Table {
        let mut table = Table::new();
        for (spec, values) in COLUMNS.iter().zip(self.numeric()) {
            table.push_f64(spec.name, spec.unit, spec.description, values.clone());
        }
        let mode = &COLUMNS[14];
        table.push_label(mode.name, mode.description, self.mode.clone(), MODE_LABELS);
        table
    }

    /// The trace held by `table`: every column of [`COLUMNS`] by name (other columns are
    /// ignored), `mode` as labels from [`MODE_LABELS`]. Errors name the missing column (and
    /// list the table's), the column that is not numeric, or the row of an unknown mode
    /// (its source line when the table was read from a file).
    pub fn from_table(table: &Table) -> Result<Self, TraceError> {
        table.validate()?;
        let mut trace = PushTrace::default();
        for (spec, values) in COLUMNS.iter().zip(trace.numeric_mut()) {
            let column = table.require(spec.name)?;
            *values = column
                .as_f64()
                .ok_or_else(|| IoError::Column {
                    column: spec.name.to_owned(),
                    problem: crate::ColumnProblem::NotNumeric,
                })?
                .to_vec();
        }
        let column = table.require(MODE)?;
        let ColumnData::Label { codes, labels } = &column.data else {
            return Err(TraceError::ModeNotLabels);
        };
        // the file's own label order (first appearance) mapped to the schema's codes
        let map: Vec<Option<u8>> = labels
            .iter()
            .map(|l| MODE_LABELS.iter().position(|m| m == l).map(|k| k as u8))
            .collect();
        trace.mode = codes
            .iter()
            .enumerate()
            .map(|(row, &c)| {
                map[usize::from(c)].ok_or_else(|| TraceError::UnknownMode {
                    path: None,
                    line: table
                        .row_lines
                        .as_ref()
                        .and_then(|l| l.get(row).copied())
                        .unwrap_or(row as u64 + 1),
                    found: labels[usize::from(c)].clone(),
                })
            })
            .collect::<Result<_, _>>()?;
        Ok(trace)
    }

    /// Writes the trace as CSV ([`crate::write_csv`]: exact floats, atomic).
    pub fn write_csv(&self, path: impl AsRef<Path>) -> Result<(), IoError> {
        crate::write_csv(&self.to_table(), path)
    }

    /// Writes the trace as NPY with its JSON column sidecar ([`crate::write_npy`]).
    pub fn write_npy(&self, path: impl AsRef<Path>) -> Result<(), IoError> {
        crate::write_npy(&self.to_table(), path)
    }

    /// Reads a trace written by [`PushTrace::write_csv`] (any column order; extra columns are
    /// ignored). Errors name the file, line and column: a missing column (with the header's
    /// names), text in a number, NaN or infinity, an unknown mode.
    pub fn read_csv(path: impl AsRef<Path>) -> Result<Self, TraceError> {
        Self::read_csv_with_lines(path).map(|(trace, _)| trace)
    }

    /// [`PushTrace::read_csv`], with the 1-based file line of each sample (for messages about
    /// a sample).
    pub fn read_csv_with_lines(path: impl AsRef<Path>) -> Result<(Self, Vec<u64>), TraceError> {
        let path = path.as_ref();
        let spec = CsvSpec {
            columns: Some(COLUMNS.iter().map(|c| c.name.to_owned()).collect()),
            has_header: Some(true),
            delimiter: Some(b','),
            label_columns: vec![MODE.to_owned()],
        };
        let table = crate::read_csv(path, &spec)?;
        let trace = Self::from_table(&table).map_err(|e| match e {
            TraceError::UnknownMode { line, found, .. } => TraceError::UnknownMode {
                path: Some(path.to_owned()),
                line,
                found,
            },
            other => other,
        })?;
        Ok((trace, table.row_lines.unwrap_or_default()))
    }
}

impl fmt::Display for ColumnSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} ({})", self.name, self.unit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(n: usize) -> PushTrace {
        let mut t = PushTrace::default();
        for (k, values) in t.numeric_mut().into_iter().enumerate() {
            *values = (0..n).map(|i| (k * 100 + i) as f64 * 1e-9 + 0.1).collect();
        }
        t.mode = (0..n).map(|i| (5 - i % 6) as u8).collect();
        t
    }

    #[test]
    fn header_is_the_schema_in_order() {
        let names: Vec<String> = sample(1).to_table().names();
        assert_eq!(
            names.join(","),
            "t_s,stage_x_m,stage_y_m,stage_z_m,tip_x_m,tip_y_m,tip_z_m,particle_x_m,particle_y_m,\
             particle_spin_rad_s,particle_yaw_rad,force_measured_n,normal_force_tp_n,friction_ps_n,mode"
        );
        assert_eq!(
            (TIME, STAGE_Y, PARTICLE_Y, FORCE_MEASURED, MODE),
            (
                "t_s",
                "stage_y_m",
                "particle_y_m",
                "force_measured_n",
                "mode"
            )
        );
        for c in &COLUMNS[..14] {
            assert!(
                c.name
                    .ends_with(&format!("_{}", c.unit.replace('/', "_").to_lowercase())),
                "{c}"
            );
        }
    }

    #[test]
    fn csv_round_trips_bit_exact_with_modes() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("trace.csv");
        let t = sample(13);
        t.write_csv(&path).unwrap();
        let back = PushTrace::read_csv(&path).unwrap();
        assert_eq!(back, t);
        assert_eq!(back.len(), 13);
        // the modes are text in the file, starting with the code-5 label
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.lines().nth(1).unwrap().ends_with(",lost"));
    }

    #[test]
    fn unknown_mode_and_missing_column_name_line_and_column() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("trace.csv");
        sample(3).write_csv(&path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let bad = text.replacen(",rolling\n", ",skating\n", 1);
        std::fs::write(&path, &bad).unwrap();
        let msg = PushTrace::read_csv(&path).unwrap_err().to_string();
        assert!(
            msg.contains("line 4, column `mode`: unknown mode `skating`; allowed: free, stick"),
            "{msg}"
        );
        let cut: String = text
            .lines()
            .map(|l| l.rsplit_once(',').unwrap().0.to_owned() + "\n")
            .collect();
        std::fs::write(&path, cut).unwrap();
        let msg = PushTrace::read_csv(&path).unwrap_err().to_string();
        assert!(
            msg.contains("line 1") && msg.contains("no column named `mode`"),
            "{msg}"
        );
    }

    #[test]
    fn npy_sidecar_lists_the_mode_labels() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("trace.npy");
        sample(2).write_npy(&path).unwrap();
        let doc: crate::ColumnsDoc =
            serde_json::from_slice(&std::fs::read(crate::sidecar_path(&path)).unwrap()).unwrap();
        assert_eq!(doc.columns.len(), 15);
        assert_eq!(
            doc.columns[14].labels.as_deref().unwrap(),
            MODE_LABELS.map(String::from)
        );
        // 128-byte NPY header, then 2 rows x 15 float64
        assert_eq!(std::fs::metadata(&path).unwrap().len(), 128 + 2 * 15 * 8);
    }

    /// The header as `read_csv` judges it: past comments and a BOM, `None` for a numeric first
    /// row unless the spec says it is a header.
    #[test]
    fn csv_header_is_judged_like_the_reader() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.csv");
        std::fs::write(&path, "\u{feff}# exported\n\npos;force\n0;1\n").unwrap();
        let header = crate::read_csv_header(&path, &CsvSpec::default()).unwrap();
        assert_eq!(header, Some(vec!["pos".to_owned(), "force".to_owned()]));
        std::fs::write(&path, "0,1\n2,3\n").unwrap();
        assert_eq!(
            crate::read_csv_header(&path, &CsvSpec::default()).unwrap(),
            None
        );
        let forced = CsvSpec {
            has_header: Some(true),
            ..CsvSpec::default()
        };
        assert_eq!(
            crate::read_csv_header(&path, &forced).unwrap(),
            Some(vec!["0".to_owned(), "1".to_owned()])
        );
        std::fs::write(&path, "# nothing\n").unwrap();
        let msg = crate::read_csv_header(&path, &CsvSpec::default())
            .unwrap_err()
            .to_string();
        assert!(
            msg.ends_with("line 1: empty input: no header and no data rows"),
            "{msg}"
        );
    }
}
