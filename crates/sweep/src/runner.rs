//! The resumable, interruptible parallel runner behind every long nanopush run (parameter
//! sweeps, Monte Carlo trials): a streamed list of work-item indices is computed in parallel
//! (rayon) and each finished item's row is appended to a CSV table in an output folder and
//! flushed at once.
//!
//! - **Rows.** Any `R: Serialize + DeserializeOwned`, written with `csv`'s serde support (one
//!   record per row, no nesting); the table's first column must be `index` (the work item, a
//!   `u64`). `Option` fields write an empty cell for `None` and read it back as `None`.
//! - **Work list.** [`Indices`]: `start, start + step, ... < end`, never materialised; at most
//!   [`MAX_WORK_ITEMS`] items (refused up front, see [`LIMIT_REASON`]).
//! - **Resume.** A run into a folder that already holds the table skips the indices it lists.
//!   A last line without its newline (a kill while writing) is dropped and recomputed. The
//!   folder's spec file must describe the same run ([`RunSpec`]); otherwise the run is refused
//!   with the difference named.
//! - **One writer.** The folder is locked for the run ([`DirLock`]); a second
//!   writer is refused with the first one's pid.
//! - **Stop.** [`Stop::CtrlC`] uses the one process-wide Ctrl-C / SIGTERM handler of nanopush
//!   (first signal: no new item starts, the ones in flight finish and are written; second:
//!   exit with status 130). [`Stop::Flag`] uses the caller's flag instead (a GUI's cancel
//!   button, tests).
//! - **Failures.** A work item that panics becomes its failure row (`failure(index,
//!   "panicked: <message>")`), not a crash of the run.
//!
//! ```
//! use nanopush_sweep::runner::{Indices, RunDir, RunOptions, Stop, TextSpec};
//! use std::sync::atomic::AtomicBool;
//! #[derive(serde::Serialize, serde::Deserialize)]
//! struct Row { index: u64, square: Option<f64> }
//! # fn main() -> Result<(), nanopush_sweep::SweepError> {
//! let dir = std::env::temp_dir().join(format!("nanopush-runner-doc-{}", std::process::id()));
//! # let _ = std::fs::remove_dir_all(&dir);
//! let spec = TextSpec::new("spec.txt", vec![("n".into(), "5".into())]);
//! let header = vec!["index".to_string(), "square".to_string()];
//! let mut run = RunDir::<Row>::open(&dir, "rows.csv", header, &spec)?;
//! let stop = AtomicBool::new(false);
//! let options = RunOptions { progress: false, stop: Stop::Flag(&stop) };
//! let report = run.run(
//!     &Indices::all(5)?,
//!     &options,
//!     |i| Row { index: i, square: Some((i * i) as f64) },
//!     |i, _message| Row { index: i, square: None },
//! )?;
//! assert_eq!((report.total, report.done), (5, 5));
//! assert_eq!(run.rows()?.len(), 5);
//! # drop(run);
//! # std::fs::remove_dir_all(&dir).ok();
//! # Ok(())
//! # }
//! ```

use crate::error::SweepError;
use crate::lock::DirLock;
use crate::store::write_atomic;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::collections::HashSet;
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::marker::PhantomData;
use std::num::NonZeroU64;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Mutex, OnceLock};

/// The most work items one run may have (10⁷).
pub const MAX_WORK_ITEMS: u64 = 10_000_000;

/// Why [`MAX_WORK_ITEMS`] exists, for error messages.
pub const LIMIT_REASON: &str = "a run keeps the index of every finished item in memory to \
resume, and its table and statistics grow with it";

/// What to do when the spec differs, for error messages.
const NEW_OUT: &str = "use a new --out directory (or delete the old one)";

/// The work items of a run: `start, start + step, start + 2·step, ... < end`, streamed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Indices {
    start: u64,
    end: u64,
    step: u64,
}

impl Indices {
    /// Items `0..count`. Refuses `count > MAX_WORK_ITEMS` with [`SweepError::TooMany`],
    /// without allocating.
    pub fn all(count: u64) -> Result<Indices, SweepError> {
        Indices::strided(0, NonZeroU64::MIN, count)
    }

    /// Items `start, start + step, ... < end` (shard `start` of `step` shards of `0..end` when
    /// `start < step`). Refuses `end > MAX_WORK_ITEMS` with [`SweepError::TooMany`].
    pub fn strided(start: u64, step: NonZeroU64, end: u64) -> Result<Indices, SweepError> {
        if end > MAX_WORK_ITEMS {
            return Err(SweepError::TooMany {
                what: "work items",
                count: end,
            });
        }
        Ok(Indices {
            start,
            end,
            step: step.get(),
        })
    }

    /// Number of items.
    pub fn len(&self) -> u64 {
        if self.start >= self.end {
            0
        } else {
            (self.end - self.start).div_ceil(self.step)
        }
    }

    /// True when there are no items.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// True when `index` is one of the items.
    pub fn contains(&self, index: u64) -> bool {
        index >= self.start && index < self.end && (index - self.start).is_multiple_of(self.step)
    }

    /// The items in ascending order.
    pub fn iter(&self) -> impl Iterator<Item = u64> + use<> {
        (self.start..self.end).step_by(self.step as usize)
    }
}

/// A run's description, stored in its output folder and compared when a run resumes there.
pub trait RunSpec {
    /// File name of the description inside the output folder (e.g. `sweep.json`).
    fn file_name(&self) -> &str;
    /// The file's text.
    fn render(&self) -> Result<String, SweepError>;
    /// What differs between the description stored at `path` (its text `stored`) and this
    /// one, naming both values (the stored one as "there", this one as "now"); `None` when
    /// they describe the same run. Errors when `stored` cannot be read as a description.
    fn difference(&self, stored: &str, path: &Path) -> Result<Option<String>, SweepError>;
}

/// A spec as `key: value` lines (a value holding newlines is written on the lines after
/// `key:`), compared line by line: a difference names the key (and the `[section]` of a
/// multi-line TOML value) with both lines.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TextSpec {
    file: String,
    entries: Vec<(String, String)>,
}

impl TextSpec {
    /// A spec stored as `file`, with `entries` in order.
    pub fn new(file: impl Into<String>, entries: Vec<(String, String)>) -> TextSpec {
        TextSpec {
            file: file.into(),
            entries,
        }
    }

    /// The lines of the text, each with the key of the entry it belongs to.
    fn lines(&self) -> Vec<(&str, String)> {
        let mut out = Vec::new();
        for (key, value) in &self.entries {
            if value.contains('\n') {
                out.push((key.as_str(), format!("{key}:")));
                for line in value.split('\n') {
                    out.push((key.as_str(), line.to_string()));
                }
            } else {
                out.push((key.as_str(), format!("{key}: {value}")));
            }
        }
        out
    }
}

impl RunSpec for TextSpec {
    fn file_name(&self) -> &str {
        &self.file
    }

    fn render(&self) -> Result<String, SweepError> {
        let mut text = String::new();
        for (_, line) in self.lines() {
            text.push_str(&line);
            text.push('\n');
        }
        Ok(text)
    }

    fn difference(&self, stored: &str, _path: &Path) -> Result<Option<String>, SweepError> {
        let now = self.lines();
        let there: Vec<&str> = stored.split('\n').collect();
        let mut section = String::new();
        for (i, (key, line)) in now.iter().enumerate() {
            let old = there.get(i).copied();
            if line.starts_with('[') {
                section = line.clone();
            }
            if old == Some(line.as_str()) {
                continue;
            }
            let old = old.unwrap_or("(end of file)");
            let prefix = format!("{key}: ");
            return Ok(Some(
                match (old.strip_prefix(&prefix), line.strip_prefix(&prefix)) {
                    (Some(a), Some(b)) => format!("{key} `{a}` there, `{b}` now"),
                    _ if section.is_empty() => {
                        format!("{key}: line `{old}` there, `{line}` now")
                    }
                    _ => format!("{key} {section}: line `{old}` there, `{line}` now"),
                },
            ));
        }
        // the stored text has lines past ours (the final newline leaves one empty piece)
        Ok(there[now.len()..]
            .iter()
            .find(|l| !l.is_empty())
            .map(|l| format!("line `{l}` there, none now")))
    }
}

/// How a run stops early.
#[derive(Debug, Clone, Copy)]
pub enum Stop<'a> {
    /// The process-wide Ctrl-C / SIGTERM handler (installed on first use).
    CtrlC,
    /// The caller's flag: once true, no new item starts.
    Flag(&'a AtomicBool),
}

/// How a run shows progress and stops.
#[derive(Debug, Clone, Copy)]
pub struct RunOptions<'a> {
    /// A progress bar on stderr (done/total, elapsed, ETA); hidden when false.
    pub progress: bool,
    /// What stops the run early.
    pub stop: Stop<'a>,
}

/// What one [`RunDir::run`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunReport {
    /// Items in the work list.
    pub total: u64,
    /// Items of the list already in the table from an earlier run, not recomputed.
    pub skipped: u64,
    /// Items computed and written by this run (failure rows included).
    pub done: u64,
    /// True when a stop ended the run before every item was computed; running again resumes.
    pub interrupted: bool,
}

static INTERRUPTED: AtomicBool = AtomicBool::new(false);
static HANDLER: OnceLock<bool> = OnceLock::new();

/// The flag of the process-wide Ctrl-C / SIGTERM handler, installed on first use and the only
/// one nanopush installs: the first signal raises the flag, a second exits at once with
/// status 130. Clears the flag and returns it. If a handler was installed by other code, the
/// flag never rises (interruption is left to that handler).
pub fn interrupt_flag() -> &'static AtomicBool {
    HANDLER.get_or_init(|| {
        ctrlc::set_handler(|| {
            if INTERRUPTED.swap(true, Ordering::SeqCst) {
                eprintln!("\nnanopush: second interrupt, exiting now");
                std::process::exit(130);
            }
            eprintln!(
                "\nnanopush: interrupt, finishing the work in flight (Ctrl-C again to quit at once)"
            );
        })
        .is_ok()
    });
    INTERRUPTED.store(false, Ordering::SeqCst);
    &INTERRUPTED
}

/// An output folder opened for a run: locked, its spec checked and written, its table's torn
/// last line dropped and the finished indices read. The lock is released on drop.
#[derive(Debug)]
pub struct RunDir<R> {
    dir: PathBuf,
    table: PathBuf,
    header: Vec<String>,
    finished: HashSet<u64>,
    _lock: DirLock,
    _rows: PhantomData<fn() -> R>,
}

impl<R: Serialize + DeserializeOwned + Send> RunDir<R> {
    /// Opens `dir` (created if needed) for a run writing the table `table` with columns
    /// `header` (the first one `index`) and the description `spec`.
    ///
    /// Errors: [`SweepError::Locked`] when another writer holds the folder;
    /// [`SweepError::Mismatch`] when the table exists and the stored spec differs (or is
    /// missing); [`SweepError::Csv`] for a table whose header or rows do not read back as `R`
    /// (naming the line); [`SweepError::Io`].
    pub fn open(
        dir: &Path,
        table: &str,
        header: Vec<String>,
        spec: &dyn RunSpec,
    ) -> Result<RunDir<R>, SweepError> {
        if header.first().map(String::as_str) != Some("index") {
            return Err(SweepError::BadOutput {
                name: header.first().cloned().unwrap_or_default(),
                problem: "the first column of a run's table must be `index`".to_string(),
            });
        }
        std::fs::create_dir_all(dir).map_err(|e| SweepError::io(dir, e))?;
        let lock = DirLock::acquire(dir)?;
        let path = dir.join(table);
        let spec_path = dir.join(spec.file_name());
        if path.exists() {
            let stored = match std::fs::read_to_string(&spec_path) {
                Ok(text) => text,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                    return Err(SweepError::Mismatch {
                        path: dir.to_path_buf(),
                        difference: format!(
                            "`{table}` without `{}`, cannot check it",
                            spec.file_name()
                        ),
                        hint: NEW_OUT,
                    });
                }
                Err(e) => return Err(SweepError::io(&spec_path, e)),
            };
            if let Some(difference) = spec.difference(&stored, &spec_path)? {
                return Err(SweepError::Mismatch {
                    path: dir.to_path_buf(),
                    difference,
                    hint: NEW_OUT,
                });
            }
            drop_partial_last_line(&path)?;
        }
        write_atomic(&spec_path, spec.render()?.as_bytes())?;
        let mut file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .map_err(|e| SweepError::io(&path, e))?;
        let empty = file
            .seek(SeekFrom::End(0))
            .map_err(|e| SweepError::io(&path, e))?
            == 0;
        let mut finished = HashSet::new();
        if empty {
            let mut w = csv::Writer::from_writer(Vec::new());
            w.write_record(&header).map_err(|e| csv_io(&path, e))?;
            let bytes = w.into_inner().map_err(|e| csv_io(&path, e.into_error()))?;
            file.write_all(&bytes)
                .and_then(|()| file.flush())
                .map_err(|e| SweepError::io(&path, e))?;
        } else {
            for_each_row::<R>(&path, &header, |index, _| {
                finished.insert(index);
            })?;
        }
        Ok(RunDir {
            dir: dir.to_path_buf(),
            table: path,
            header,
            finished,
            _lock: lock,
            _rows: PhantomData,
        })
    }

    /// The output folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The table's path.
    pub fn table_path(&self) -> &Path {
        &self.table
    }

    /// True when the table already holds a row for `index`.
    pub fn is_finished(&self, index: u64) -> bool {
        self.finished.contains(&index)
    }

    /// Computes the items of `work` not yet in the table, in parallel, appending each row when
    /// it is ready (one flushed write per row, so a kill loses only the items in flight).
    ///
    /// `job(index)` gives an item's row; it must be deterministic given the index. When it
    /// panics, `failure(index, "panicked: <message>")` gives the row instead. Returns
    /// [`SweepError::Io`] when the table cannot be written (the run stops at once).
    pub fn run<F, G>(
        &mut self,
        work: &Indices,
        options: &RunOptions,
        job: F,
        failure: G,
    ) -> Result<RunReport, SweepError>
    where
        F: Fn(u64) -> R + Sync,
        G: Fn(u64, String) -> R + Sync,
    {
        let stop = match options.stop {
            Stop::CtrlC => interrupt_flag(),
            Stop::Flag(flag) => flag,
        };
        let total = work.len();
        let skipped = self.finished.iter().filter(|&&i| work.contains(i)).count() as u64;
        let todo = total - skipped;
        let bar = progress_bar(todo, skipped, options.progress);
        let path = &self.table;
        let file = Mutex::new(
            OpenOptions::new()
                .append(true)
                .open(path)
                .map_err(|e| SweepError::io(path, e))?,
        );
        let failure_slot: Mutex<Option<SweepError>> = Mutex::new(None);
        let abort = AtomicBool::new(false);
        let done = AtomicU64::new(0);
        let finished = &self.finished;
        let written = Mutex::new(Vec::new());
        // usize ranges split lazily (no list is built); the bounds fit: end <= MAX_WORK_ITEMS
        (work.start as usize..work.end as usize)
            .into_par_iter()
            .step_by(work.step as usize)
            .with_max_len(1)
            .for_each(|index| {
                let index = index as u64;
                if finished.contains(&index)
                    || stop.load(Ordering::SeqCst)
                    || abort.load(Ordering::SeqCst)
                {
                    return;
                }
                let row = match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    job(index)
                })) {
                    Ok(row) => row,
                    Err(payload) => failure(index, format!("panicked: {}", panic_text(&*payload))),
                };
                let result = encode(&row, path).and_then(|bytes| match file.lock() {
                    Ok(mut f) => f
                        .write_all(&bytes)
                        .and_then(|()| f.flush())
                        .map_err(|e| SweepError::io(path, e)),
                    Err(_) => Err(SweepError::io(
                        path,
                        std::io::Error::other("writer poisoned"),
                    )),
                });
                match result {
                    Ok(()) => {
                        done.fetch_add(1, Ordering::SeqCst);
                        if let Ok(mut w) = written.lock() {
                            w.push(index);
                        }
                        bar.inc(1);
                    }
                    Err(e) => {
                        abort.store(true, Ordering::SeqCst);
                        if let Ok(mut slot) = failure_slot.lock() {
                            slot.get_or_insert(e);
                        }
                    }
                }
            });
        self.finished
            .extend(written.into_inner().unwrap_or_default());
        if let Some(e) = failure_slot.into_inner().ok().flatten() {
            bar.abandon();
            return Err(e);
        }
        let done = done.into_inner();
        let interrupted = done < todo;
        if interrupted {
            bar.abandon_with_message("interrupted");
        } else {
            bar.finish();
        }
        Ok(RunReport {
            total,
            skipped,
            done,
            interrupted,
        })
    }

    /// Every row of the table, in file order.
    pub fn rows(&self) -> Result<Vec<R>, SweepError> {
        read_rows(&self.table, &self.header)
    }
}

/// Reads a run's table written with columns `header`: every row in file order. Errors name the
/// line (and the column for a bad index).
pub fn read_rows<R: DeserializeOwned>(
    path: &Path,
    header: &[String],
) -> Result<Vec<R>, SweepError> {
    let mut rows = Vec::new();
    for_each_row::<R>(path, header, |_, row| rows.push(row))?;
    Ok(rows)
}

/// Calls `each(index, row)` for every row of the table at `path` after checking its header.
fn for_each_row<R: DeserializeOwned>(
    path: &Path,
    header: &[String],
    mut each: impl FnMut(u64, R),
) -> Result<(), SweepError> {
    let names = csv::StringRecord::from(header.to_vec());
    for_each_record(path, header, |line, record| {
        let err = |column: Option<&str>, message: String| SweepError::Csv {
            path: path.to_path_buf(),
            line,
            column: column.map(str::to_string),
            message,
        };
        let index: u64 = record[0].parse().map_err(|_| {
            err(
                Some("index"),
                format!("`{}` is not a work-item index", &record[0]),
            )
        })?;
        let row: R = record.deserialize(Some(&names)).map_err(|e| {
            let column = match e.kind() {
                csv::ErrorKind::Deserialize { err, .. } => err.field(),
                _ => None,
            }
            .and_then(|f| header.get(f as usize))
            .map(String::as_str);
            err(column, e.to_string())
        })?;
        each(index, row);
        Ok(())
    })
}

/// Reads the CSV table at `path`, checks that its first line is `header` and that every
/// record has one field per column, and calls `each(line, record)` for every record after
/// the header (`line` 1-based). Errors name the line.
pub(crate) fn for_each_record(
    path: &Path,
    header: &[String],
    mut each: impl FnMut(u64, &csv::StringRecord) -> Result<(), SweepError>,
) -> Result<(), SweepError> {
    let file = File::open(path).map_err(|e| SweepError::io(path, e))?;
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(std::io::BufReader::new(file));
    let err = |line: u64, message: String| SweepError::Csv {
        path: path.to_path_buf(),
        line,
        column: None,
        message,
    };
    let mut record = csv::StringRecord::new();
    let mut first = true;
    loop {
        match reader.read_record(&mut record) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => {
                let line = e.position().map_or(0, |p| p.line());
                return Err(err(line, e.to_string()));
            }
        }
        let line = record.position().map_or(0, |p| p.line());
        if first {
            first = false;
            if record.iter().ne(header.iter().map(String::as_str)) {
                return Err(err(
                    line,
                    format!(
                        "header `{}`, expected `{}`",
                        record.iter().collect::<Vec<_>>().join(","),
                        header.join(",")
                    ),
                ));
            }
            continue;
        }
        if record.len() != header.len() {
            return Err(err(
                line,
                format!(
                    "{} fields, expected {} ({})",
                    record.len(),
                    header.len(),
                    header.join(",")
                ),
            ));
        }
        each(line, &record)?;
    }
    if first {
        return Err(err(1, "empty file, expected a header".to_string()));
    }
    Ok(())
}

/// One row as CSV bytes (one record and its newline).
fn encode<R: Serialize>(row: &R, path: &Path) -> Result<Vec<u8>, SweepError> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    w.serialize(row).map_err(|e| csv_io(path, e))?;
    w.into_inner().map_err(|e| csv_io(path, e.into_error()))
}

fn csv_io(path: &Path, e: impl std::fmt::Display) -> SweepError {
    SweepError::io(path, std::io::Error::other(e.to_string()))
}

/// The message of a panic payload.
fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown payload".to_string())
}

/// Truncates a file that does not end in a newline to its last complete line (a row cut off
/// by a kill; the item is recomputed).
fn drop_partial_last_line(path: &Path) -> Result<(), SweepError> {
    let io = |e| SweepError::io(path, e);
    let mut file = OpenOptions::new()
        .read(true)
        .write(true)
        .open(path)
        .map_err(io)?;
    let len = file.metadata().map_err(io)?.len();
    if len == 0 {
        return Ok(());
    }
    let mut last = [0u8; 1];
    file.seek(SeekFrom::End(-1)).map_err(io)?;
    file.read_exact(&mut last).map_err(io)?;
    if last[0] == b'\n' {
        return Ok(());
    }
    // read backwards in blocks to the last newline (rows are short; the file may be long)
    let mut end = len;
    let mut keep = 0;
    let mut block = vec![0u8; 64 * 1024];
    while end > 0 {
        let start = end.saturating_sub(block.len() as u64);
        let n = (end - start) as usize;
        file.seek(SeekFrom::Start(start)).map_err(io)?;
        file.read_exact(&mut block[..n]).map_err(io)?;
        if let Some(p) = block[..n].iter().rposition(|&b| b == b'\n') {
            keep = start + p as u64 + 1;
            break;
        }
        end = start;
    }
    file.set_len(keep).map_err(io)
}

fn progress_bar(len: u64, skipped: u64, visible: bool) -> ProgressBar {
    let target = if visible {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    };
    let bar = ProgressBar::with_draw_target(Some(len), target);
    if let Ok(style) = ProgressStyle::with_template(
        "{prefix}[{wide_bar}] {pos}/{len} {elapsed_precise} ETA {eta_precise} {msg}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    if skipped > 0 {
        bar.set_prefix(format!("({skipped} resumed) "));
    }
    bar
}

#[cfg(test)]
mod tests;
