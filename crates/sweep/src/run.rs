//! Running a sweep on the [`runner`](crate::runner): the grid points of a shard as work
//! items, one `results.csv` row per point.

use crate::error::SweepError;
use crate::grid::GridPoint;
use crate::runner::{Indices, RunDir, RunOptions, Stop};
use crate::store::{self, RESULTS_FILE, STATUS_OK, SweepSpec, format_f64};
use serde::{Deserialize, Serialize};
use std::num::NonZeroU64;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// What a [`run_sweep`] call did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SweepReport {
    /// Points in this run's shard (the whole grid without a shard).
    pub total: usize,
    /// Points of the shard already in `results.csv` from an earlier run, not recomputed.
    pub skipped: usize,
    /// Points computed and written by this run, failed ones included.
    pub done: usize,
    /// Of `done`, the points whose computation returned an error (or panicked).
    pub failed: usize,
    /// True when an interrupt stopped the run before every point was computed; running again
    /// with the same arguments resumes.
    pub interrupted: bool,
}

/// Runs the points of `spec`'s shard through `f` in parallel, appending one row per finished
/// point to `out_dir/results.csv`, and resumes a previous run in the same directory.
///
/// - `f(point)` returns the outputs in [`SweepSpec::outputs`] order and units, or an error text.
///   It must be deterministic given the point (seed randomness with
///   [`point_seed`](crate::point_seed)`(global, point.index)`). An error, a panic or a wrong
///   number of outputs marks the point failed: its row has empty outputs and the message as
///   status. Failed rows are kept on resume; delete them from the file to retry them.
/// - Files: `out_dir/sweep.json` (the spec, see [`SweepSpec`]) and `out_dir/results.csv` with
///   header `index,<param keys>,<outputs>,status`, rows in completion order (sort by `index`, or
///   [`merge`](crate::merge), for grid order). Each row is flushed when written, so a killed run
///   loses only the points in flight.
/// - Resume: an existing `results.csv` is accepted only when `sweep.json` agrees in grid,
///   outputs and fingerprint (the shard may differ); its indices are skipped. A half-written
///   last line (from a kill) is dropped and recomputed.
/// - One writer: the folder is locked for the run (`nanopush.lock`, see
///   [`DirLock`](crate::DirLock)); a second concurrent run into it fails with
///   [`SweepError::Locked`] naming the first one's pid.
/// - `progress`: a progress bar on stderr (done/total, elapsed, ETA); hidden when false.
/// - Ctrl-C or SIGTERM (e.g. a Slurm time limit) stops starting new points, finishes the ones
///   in flight, flushes and returns with `interrupted: true`.
pub fn run_sweep<F>(
    spec: &SweepSpec,
    out_dir: &Path,
    progress: bool,
    f: F,
) -> Result<SweepReport, SweepError>
where
    F: Fn(&GridPoint) -> Result<Vec<f64>, String> + Sync,
{
    sweep_with(spec, out_dir, progress, Stop::CtrlC, f)
}

/// [`run_sweep`] with the caller's stop flag instead of the Ctrl-C handler: once `stop` is
/// true, no new point starts. For embedding (a GUI's cancel button) and tests.
pub fn run_sweep_until<F>(
    spec: &SweepSpec,
    out_dir: &Path,
    progress: bool,
    stop: &AtomicBool,
    f: F,
) -> Result<SweepReport, SweepError>
where
    F: Fn(&GridPoint) -> Result<Vec<f64>, String> + Sync,
{
    sweep_with(spec, out_dir, progress, Stop::Flag(stop), f)
}

/// One `results.csv` row as its cells: index, parameter values, outputs, status.
#[derive(Serialize, Deserialize)]
struct Cells(Vec<String>);

fn sweep_with<F>(
    spec: &SweepSpec,
    out_dir: &Path,
    progress: bool,
    stop: Stop,
    f: F,
) -> Result<SweepReport, SweepError>
where
    F: Fn(&GridPoint) -> Result<Vec<f64>, String> + Sync,
{
    spec.validate()?;
    let len = spec.grid.len() as u64;
    let work = match spec.shard {
        Some(s) => Indices::strided(
            s.index as u64,
            NonZeroU64::new(s.count as u64).unwrap_or(NonZeroU64::MIN),
            len,
        )?,
        None => Indices::all(len)?,
    };
    let mut run = RunDir::<Cells>::open(out_dir, RESULTS_FILE, spec.header(), spec)?;
    // every kept row must be a row of this grid (parameter values, numbers, status)
    store::read_raw(run.table_path(), spec)?;
    let failed = AtomicUsize::new(0);
    let failed_row = |index: u64, point: Option<&GridPoint>, error: &str| {
        failed.fetch_add(1, Ordering::SeqCst);
        let params = point.map_or_else(
            || vec![String::new(); spec.grid.params.len()],
            |p| p.values.iter().map(|(_, v)| format_f64(*v)).collect(),
        );
        row(
            index,
            params,
            vec![String::new(); spec.outputs.len()],
            status_text(error),
        )
    };
    let report = run.run(
        &work,
        &RunOptions { progress, stop },
        |index| {
            let Some(point) = spec.grid.point(index as usize) else {
                return failed_row(index, None, "index past the grid");
            };
            let params = point.values.iter().map(|(_, v)| format_f64(*v)).collect();
            match evaluate(spec, &point, &f) {
                Ok(outputs) => row(index, params, outputs, STATUS_OK.to_string()),
                Err(error) => failed_row(index, Some(&point), &error),
            }
        },
        |index, message| {
            let point = spec.grid.point(index as usize);
            failed_row(index, point.as_ref(), &message)
        },
    )?;
    Ok(SweepReport {
        total: report.total as usize,
        skipped: report.skipped as usize,
        done: report.done as usize,
        failed: failed.into_inner(),
        interrupted: report.interrupted,
    })
}

fn row(index: u64, params: Vec<String>, outputs: Vec<String>, status: String) -> Cells {
    Cells(
        std::iter::once(index.to_string())
            .chain(params)
            .chain(outputs)
            .chain(std::iter::once(status))
            .collect(),
    )
}

/// Calls `f` on one point: the output cells, or the error text of a failed point (an error
/// or a wrong number of outputs; a panic becomes the runner's failure row).
fn evaluate<F>(spec: &SweepSpec, point: &GridPoint, f: &F) -> Result<Vec<String>, String>
where
    F: Fn(&GridPoint) -> Result<Vec<f64>, String>,
{
    match f(point) {
        Ok(values) if values.len() == spec.outputs.len() => {
            Ok(values.iter().map(|v| format_f64(*v)).collect())
        }
        Ok(values) => Err(format!(
            "expected {} outputs ({}), got {}",
            spec.outputs.len(),
            spec.outputs.join(", "),
            values.len()
        )),
        Err(message) => Err(message),
    }
}

/// A status cell for an error: one line, never empty and never `ok`.
fn status_text(error: &str) -> String {
    let line: String = error
        .trim()
        .chars()
        .map(|c| if c == '\n' || c == '\r' { ' ' } else { c })
        .collect();
    if line.is_empty() {
        "error (no message)".to_string()
    } else if line == STATUS_OK {
        format!("error: {line}")
    } else {
        line
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_is_one_line_and_never_ok() {
        assert_eq!(status_text("a\nb"), "a b");
        assert_eq!(status_text(""), "error (no message)");
        assert_eq!(status_text("ok"), "error: ok");
    }
}
