//! A set's folder as `nanopush dataset` writes it and `nanopush analyze --evaluate` reads it:
//! `dataset.json` (the [`DatasetSpec`]) and per trace `trace_NNNNN.csv` (the `trace.csv`
//! schema of `nanopush_io::trace`) beside `trace_NNNNN.json` (a [`Record`]). All file access
//! goes through `nanopush-io`; this module only decides what is read and how it is scored.

use crate::{DatasetSpec, Record};
use nanopush_analysis::{
    Analysis, Behaviour, ClassifierParams, Confusion, DetectorParams, EventErrors, TraceError,
    analyze,
};
use nanopush_io::{ForceTrace, ForceTraceError, IoError};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The spec file of a set folder.
pub const SPEC_FILE: &str = "dataset.json";
/// Landmark tolerance of the scores, samples.
pub const TOLERANCE_SAMPLES: usize = 2;

/// Why a set folder or one of its traces cannot be scored.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FolderError {
    /// A file that cannot be read or decoded (the message names it, and line and column).
    #[error(transparent)]
    Io(#[from] IoError),
    /// A trace file that cannot be read (the message names file, line and column).
    #[error(transparent)]
    Trace(#[from] ForceTraceError),
    /// The folder holds no `dataset.json`.
    #[error("{}: no {SPEC_FILE} (write a set with `nanopush dataset --out {}`)", .dir.display(), .dir.display())]
    NoSpec {
        /// The folder.
        dir: PathBuf,
    },
    /// A set of no traces.
    #[error("{}: the set has no traces (n = 0)", .dir.display())]
    Empty {
        /// The folder.
        dir: PathBuf,
    },
    /// The folder holds another set.
    #[error("{}: holds another set: {mismatch}", .dir.display())]
    OtherSet {
        /// The folder.
        dir: PathBuf,
        /// The first difference.
        mismatch: crate::SpecMismatch,
    },
    /// A record the spec lists is not there.
    #[error("{}: missing; the set lists traces 0..{} (finish it with `nanopush dataset --out {} --n {} --seed {}{}`)",
        .path.display(), .spec.n, .dir.display(), .spec.n, .spec.seed,
        if .spec.rotation { "" } else { " --no-rotation" })]
    Missing {
        /// The missing record.
        path: PathBuf,
        /// The folder.
        dir: PathBuf,
        /// The set's spec.
        spec: DatasetSpec,
    },
    /// A record naming another trace file than its own.
    #[error("{}: `trace` = `{found}`; allowed: `{expected}`", .path.display())]
    TraceName {
        /// The record.
        path: PathBuf,
        /// The name it gives.
        found: String,
        /// Its own trace file.
        expected: String,
    },
    /// A label that is no behaviour.
    #[error("{}: unknown label `{label}`", .path.display())]
    Label {
        /// The record.
        path: PathBuf,
        /// The label.
        label: String,
    },
    /// A trace the analysis refuses, with the file line of the sample at fault.
    #[error("{}{}: cannot analyse this trace: {source}", .path.display(),
        .line.map_or(String::new(), |l| format!(" (line {l})")))]
    Analysis {
        /// The trace file.
        path: PathBuf,
        /// The 1-based line of the sample at fault.
        line: Option<u64>,
        /// Why.
        source: TraceError,
    },
}

/// Writes a set of `n` traces of the seed-signature generator ([`crate::signatures`]) into
/// `dir`: `dataset.json` (generator `signatures` with the noise range), then per trace the
/// `trace.csv` columns and the record, each file atomically. Trace i's seed is
/// [`crate::signatures::trace_seed`]`(seed, i)`. `noise_n` is the σ_F range, N (rounded to
/// whole pN in the spec). A folder that holds another set is refused.
pub fn write_signatures(
    dir: &Path,
    seed: u64,
    n: usize,
    noise_n: (f64, f64),
) -> Result<DatasetSpec, FolderError> {
    let pn = |v: f64| (v * 1e12).round().clamp(0.0, f64::from(u32::MAX)) as u32;
    let spec = DatasetSpec {
        generator: crate::Generator::Signatures {
            noise_min_pn: pn(noise_n.0),
            noise_max_pn: pn(noise_n.1),
        },
        ..DatasetSpec::new(seed, n, true)
    };
    if let Some(existing) = read_spec(dir)? {
        spec.resume(&existing)
            .map_err(|mismatch| FolderError::OtherSet {
                dir: dir.to_owned(),
                mismatch,
            })?;
    }
    nanopush_io::write_json(&spec, dir.join(SPEC_FILE))?;
    let range = (
        f64::from(pn(noise_n.0)) * 1e-12,
        f64::from(pn(noise_n.1)) * 1e-12,
    );
    for i in 0..n {
        let (record, trace) =
            crate::signatures::generate(crate::signatures::trace_seed(seed, i), i, range);
        trace.write_csv(dir.join(&record.trace))?;
        nanopush_io::write_json(&record, dir.join(format!("{}.json", crate::stem(i))))?;
    }
    Ok(spec)
}

/// Reads `DIR/dataset.json`; `None` when the folder has none.
pub fn read_spec(dir: &Path) -> Result<Option<DatasetSpec>, FolderError> {
    let path = dir.join(SPEC_FILE);
    if !path.exists() {
        return Ok(None);
    }
    Ok(Some(nanopush_io::read_json(
        &path,
        "a dataset spec (keys format_version, seed, n, rotation)",
    )?))
}

/// The analysis of `trace`, read from `path`: its push segment (a retrace after the turning
/// point left out, [`nanopush_analysis::push_segment`]); a refused trace names the file line of
/// the sample at fault.
pub fn analyze_file(
    path: &Path,
    trace: &ForceTrace,
    params: ClassifierParams,
) -> Result<Analysis, FolderError> {
    let n = nanopush_analysis::push_segment(&trace.position_m).min(trace.force_n.len());
    let (y, f) = if n < trace.position_m.len() {
        (&trace.position_m[..n], &trace.force_n[..n])
    } else {
        (&trace.position_m[..], &trace.force_n[..])
    };
    analyze(y, f, params).map_err(|source| FolderError::Analysis {
        path: path.to_owned(),
        line: source.sample().and_then(|k| trace.lines.get(k)).copied(),
        source,
    })
}

/// The analysis scored over a set: the behaviour confusion matrix and the landmark errors
/// within [`TOLERANCE_SAMPLES`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SetScore {
    /// Traces scored.
    pub traces: usize,
    /// Behaviour counts, `confusion.counts[truth][predicted]` in [`Behaviour::ALL`] order.
    pub confusion: Confusion,
    /// Landmark errors.
    pub events: EventErrors,
}

/// The JSON form of a [`SetScore`]: `traces`, `labels` (the row and column order), `confusion`
/// (`[truth][predicted]` counts), `accuracy` per label (`accuracy`, `traces`) and `events` (the
/// landmark errors with `tolerance_samples`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SetReport {
    /// Traces scored.
    pub traces: usize,
    /// The class labels, in row and column order.
    pub labels: [&'static str; 6],
    /// `confusion[truth][predicted]`.
    pub confusion: [[u32; 6]; 6],
    /// `uncertain[truth]`: traces reported as uncertain (wrong).
    pub uncertain: [u32; 6],
    /// Per label.
    pub accuracy: std::collections::BTreeMap<&'static str, ClassScore>,
    /// Landmark errors.
    pub events: EventErrors,
}

/// One class of a [`SetReport`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ClassScore {
    /// Fraction labelled correctly (`None` without traces).
    pub accuracy: Option<f64>,
    /// Traces of the class.
    pub traces: u32,
}

impl SetScore {
    /// The JSON form.
    pub fn report(&self) -> SetReport {
        SetReport {
            traces: self.traces,
            labels: Behaviour::ALL.map(Behaviour::as_str),
            confusion: self.confusion.counts,
            uncertain: self.confusion.uncertain,
            accuracy: self
                .accuracy()
                .into_iter()
                .map(|(l, accuracy, traces)| (l, ClassScore { accuracy, traces }))
                .collect(),
            events: self.events.clone(),
        }
    }

    /// Per class: (label, accuracy or `None` without traces, traces).
    pub fn accuracy(&self) -> Vec<(&'static str, Option<f64>, u32)> {
        Behaviour::ALL
            .iter()
            .map(|&b| {
                (
                    b.as_str(),
                    self.confusion.accuracy(b),
                    self.confusion.total(b),
                )
            })
            .collect()
    }
}

/// Scores the analysis over the set in `dir`: exactly the traces its `dataset.json` lists, each
/// analysed with `detector` and the record's particle radius.
pub fn evaluate(dir: &Path, detector: DetectorParams) -> Result<SetScore, FolderError> {
    let spec = read_spec(dir)?.ok_or_else(|| FolderError::NoSpec {
        dir: dir.to_owned(),
    })?;
    if spec.n == 0 {
        return Err(FolderError::Empty {
            dir: dir.to_owned(),
        });
    }
    let mut score = SetScore {
        traces: spec.n,
        confusion: Confusion::default(),
        events: EventErrors::new(TOLERANCE_SAMPLES),
    };
    for stem in spec.stems() {
        let path = dir.join(format!("{stem}.json"));
        if !path.exists() {
            return Err(FolderError::Missing {
                path,
                dir: dir.to_owned(),
                spec,
            });
        }
        let record: Record = nanopush_io::read_json(&path, "a dataset record")?;
        let expected = format!("{stem}.csv");
        if record.trace != expected {
            return Err(FolderError::TraceName {
                path,
                found: record.trace,
                expected,
            });
        }
        let truth = Behaviour::from_label(&record.label).ok_or_else(|| FolderError::Label {
            path: path.clone(),
            label: record.label.clone(),
        })?;
        let trace_path = dir.join(&record.trace);
        let trace = ForceTrace::read_sim(&trace_path)?;
        let params = ClassifierParams {
            detector,
            particle_radius: record.particle_radius_m,
        };
        let a = analyze_file(&trace_path, &trace, params)?;
        score.confusion.add_analysis(truth, &a);
        score.events.add(&record.events, &a.events);
    }
    Ok(score)
}
