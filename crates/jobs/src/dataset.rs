//! A labelled benchmark set of force traces (`nanopush_dataset`: the variations per
//! behaviour, the labeller) into a folder, with progress and resume.
//!
//! The folder holds `dataset.json` (the set's spec: format version, seed, n, rotation) and per
//! trace `trace_NNNNN.csv` (the `nanopush simulate` columns) then `trace_NNNNN.json` (label,
//! landmark indices, the `--set` overrides), both atomically. Trace i's seed is the sweep's
//! SplitMix64 split `point_seed(seed, i)`, so a set does not depend on the thread count. A
//! re-run into the same folder resumes: a trace whose JSON exists is skipped; a larger `--n`
//! extends the set; another seed or rotation, a smaller `--n`, or trace files without a
//! `dataset.json` are refused, naming the difference.

use anyhow::{Context, bail};
use nanopush_dataset::{DatasetSpec, Resume, stem};
use nanopush_sweep::SweepError;
use nanopush_sweep::runner::{Indices, RunDir, RunOptions, RunSpec, Stop};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

pub use nanopush_dataset::folder::{SPEC_FILE, read_spec};

/// The table of finished traces inside a set's folder (one row per trace, in completion order).
pub const TABLE_FILE: &str = "traces.csv";

/// Trace files (`trace_*.csv` / `trace_*.json`) in `dir`, sorted.
fn trace_files(dir: &Path) -> anyhow::Result<Vec<String>> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read {}", dir.display()))?
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.starts_with("trace_") && (n.ends_with(".csv") || n.ends_with(".json")))
        .collect();
    names.sort();
    Ok(names)
}

/// One row of [`TABLE_FILE`]: the trace, its label, or why it failed.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct TraceRow {
    index: u64,
    /// The trace's CSV file, relative to the folder (empty when it failed).
    trace: String,
    /// Ground-truth label (empty when it failed).
    label: Option<String>,
    /// Why the trace failed (empty when it was written).
    error: Option<String>,
}

/// The set's spec as the runner's folder description: the same set, or the same set with more
/// traces, continues it ([`DatasetSpec::resume`]); anything else is a difference.
struct SetSpec(DatasetSpec);

impl RunSpec for SetSpec {
    fn file_name(&self) -> &str {
        SPEC_FILE
    }

    fn render(&self) -> Result<String, SweepError> {
        serde_json::to_string_pretty(&self.0)
            .map(|t| t + "\n")
            .map_err(|e| SweepError::Io {
                path: SPEC_FILE.into(),
                source: std::io::Error::other(e),
            })
    }

    fn difference(&self, stored: &str, path: &Path) -> Result<Option<String>, SweepError> {
        let existing: DatasetSpec = serde_json::from_str(stored).map_err(|e| SweepError::Io {
            path: path.to_path_buf(),
            source: std::io::Error::other(format!("not a dataset spec: {e}")),
        })?;
        Ok(self.0.resume(&existing).err().map(|m| m.to_string()))
    }
}

/// Checks that the run continues the set the folder holds (or that the folder holds none);
/// the runner writes the run's spec there. Returns the size of the set it extends, if any.
fn claim(dir: &Path, spec: &DatasetSpec) -> anyhow::Result<Option<usize>> {
    let path = dir.join(SPEC_FILE);
    match read_spec(dir)? {
        Some(existing) => match spec.resume(&existing) {
            Ok(Resume::Same) => return Ok(None),
            Ok(Resume::Extend { from }) => return Ok(Some(from)),
            Err(mismatch) => bail!(
                "{}: {mismatch}; refusing to mix sets: use a new folder or the folder's \
                 --seed {} --n {} or more{}",
                path.display(),
                existing.seed,
                existing.n,
                if existing.rotation {
                    ""
                } else {
                    " --no-rotation"
                }
            ),
        },
        None => {
            let stray = trace_files(dir)?;
            if let Some(first) = stray.first() {
                bail!(
                    "{}: holds {} trace files ({first}, ...) but no {SPEC_FILE}: they belong to \
                     no known set; use a new folder",
                    dir.display(),
                    stray.len()
                );
            }
        }
    }
    Ok(None)
}

/// Generates trace `i` and writes its CSV and JSON record; returns its row.
fn write_trace(dir: &Path, seed: u64, i: usize, rotation: bool) -> anyhow::Result<TraceRow> {
    let (record, trace) =
        nanopush_dataset::generate(nanopush_sweep::point_seed(seed, i), i, rotation)?;
    let write = || -> anyhow::Result<()> {
        trace.write_csv(dir.join(&record.trace))?;
        nanopush_io::write_json(&record, dir.join(format!("{}.json", stem(i))))?;
        Ok(())
    };
    write().with_context(|| format!("trace {i}"))?;
    Ok(TraceRow {
        index: i as u64,
        trace: record.trace,
        label: Some(record.label),
        error: None,
    })
}

/// The row of a trace that failed with `message`.
fn failed_row(i: u64, message: String) -> TraceRow {
    TraceRow {
        index: i,
        trace: String::new(),
        label: None,
        error: Some(message),
    }
}

/// A dataset to write.
#[derive(Debug, Clone)]
pub struct DatasetJob {
    /// Output folder.
    pub out: PathBuf,
    /// Number of traces.
    pub n: usize,
    /// Seed of the scenario variations and of the noise.
    pub seed: u64,
    /// Include the spatial rotation class.
    pub rotation: bool,
    /// Write even when the folder holds another kind of output.
    pub force: bool,
    /// Show a progress bar.
    pub progress: bool,
}

/// What a dataset run did.
#[derive(Debug, Clone, Copy)]
pub struct DatasetReport {
    /// Traces written by this run.
    pub written: u64,
    /// Traces already in the folder.
    pub resumed: u64,
    /// Traces that failed (their rows say why).
    pub failed: u64,
    /// Ctrl-C stopped the run before the end.
    pub interrupted: bool,
    /// The size of the smaller set this run extended.
    pub extended_from: Option<usize>,
}

/// Writes the set on the runner of `nanopush-sweep`: the folder is locked, the traces are
/// generated in parallel and each finished one is a row of [`TABLE_FILE`], so a killed or
/// interrupted run resumes where it stopped.
pub fn run(job: &DatasetJob) -> anyhow::Result<DatasetReport> {
    let work = Indices::all(job.n as u64)?;
    std::fs::create_dir_all(&job.out)
        .with_context(|| format!("cannot create {}", job.out.display()))?;
    let spec = DatasetSpec::new(job.seed, job.n, job.rotation);
    crate::claim_output(&job.out, "dataset", job.force)?;
    let extended_from = claim(&job.out, &spec)?;
    let header = ["index", "trace", "label", "error"]
        .map(String::from)
        .to_vec();
    let mut table = RunDir::<TraceRow>::open(&job.out, TABLE_FILE, header, &SetSpec(spec))?;
    let failed = AtomicU64::new(0);
    let report = table.run(
        &work,
        &RunOptions {
            progress: job.progress,
            stop: Stop::CtrlC,
        },
        |i| {
            write_trace(&job.out, job.seed, i as usize, spec.rotation).unwrap_or_else(|e| {
                failed.fetch_add(1, Ordering::Relaxed);
                eprintln!("error: {e:#}");
                failed_row(i, format!("{e:#}"))
            })
        },
        |i, message| {
            failed.fetch_add(1, Ordering::Relaxed);
            failed_row(i, message)
        },
    )?;
    let failed = failed.into_inner();
    Ok(DatasetReport {
        written: report.done - failed,
        resumed: report.skipped,
        failed,
        interrupted: report.interrupted,
        extended_from,
    })
}
