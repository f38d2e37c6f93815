//! # nanopush-sweep
//!
//! The parameter-sweep runner behind `nanopush sweep`: a cartesian [`Grid`] of
//! [`ParamRange`]s, split into [`Shard`]s for job arrays, evaluated in parallel by
//! [`run_sweep`] with resumable, incrementally flushed output, joined again by [`merge`], read
//! back by [`read_results`] and plotted by [`figures`].
//!
//! Sweeps run on [`runner`], the one resumable, interruptible parallel runner of nanopush
//! (also behind the Monte Carlo of `nanopush push --trials`): streamed work items, rows
//! appended and flushed as they finish, resume, a locked output folder ([`DirLock`]) and the
//! process's one Ctrl-C handler.
//!
//! This is an edge crate: it reads and writes files, draws a progress bar on stderr and installs
//! a Ctrl-C handler. It knows nothing of the physics: the caller passes a closure that maps a
//! [`GridPoint`] to output values and a fingerprint of the base scenario.
//!
//! ## Units
//! Parameter values are in the unit their key names by its suffix (`particle.radius_m`: metres);
//! output columns likewise (`tip_lag_y_m`, `peak_force_n`). SI throughout; the runner treats
//! them as plain numbers.
//!
//! ## Output directory
//! - `nanopush.lock`: present while a run writes into the directory (its pid).
//! - `sweep.json`: the [`SweepSpec`] (format `nanopush-sweep/1`: params, shard, outputs,
//!   fingerprint).
//! - `results.csv`: header `index,<param keys>,<outputs>,status`; one row per point, `status`
//!   `ok` or the error text (quoted by CSV rules when needed), outputs empty for failed points.
//!   Numbers are written in the shortest form that parses back to the same `f64`.
//!
//! ## Clusters
//! Run `--shard I/N` for `I = 0..N-1` (e.g. a Slurm array `--array=0-(N-1)` with
//! `I = $SLURM_ARRAY_TASK_ID`), each into its own directory, then [`merge`] them. Seeds from
//! [`point_seed`] make the results independent of the shard and thread counts.
//!
//! ## Example
//! ```
//! use nanopush_sweep::{Grid, SweepSpec, read_results, run_sweep};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let spec = SweepSpec {
//!     grid: Grid::new(vec!["particle.radius_m=1e-8:5e-8:5".parse()?, "mu=0.1,0.3".parse()?])?,
//!     shard: None,
//!     outputs: vec!["area_m2".to_string()],
//!     fingerprint: "base-scenario-hash".to_string(),
//! };
//! let dir = std::env::temp_dir().join(format!("nanopush-sweep-doc-{}", std::process::id()));
//! # let _ = std::fs::remove_dir_all(&dir);
//! let report = run_sweep(&spec, &dir, false, |p| {
//!     let radius_m = p.values[0].1;
//!     Ok(vec![std::f64::consts::PI * radius_m * radius_m])
//! })?;
//! assert_eq!((report.total, report.done, report.failed), (10, 10, 0));
//! assert_eq!(read_results(&dir)?.len(), 10);
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok(())
//! # }
//! ```

mod error;
mod figures;
mod grid;
mod lock;
mod merge;
mod outdir;
mod run;
pub mod runner;
mod store;

pub use error::{ParseError, SweepError};
pub use figures::figures;
pub use grid::{Grid, GridPoint, ParamRange, Shard, point_seed};
pub use lock::{DirLock, LOCK_FILE};
pub use merge::{MISSING_LISTED, MergeReport, merge};
pub use outdir::{KIND_FILE, claim_output};
pub use run::{SweepReport, run_sweep, run_sweep_until};
pub use store::{
    RESULTS_FILE, ResultRow, SPEC_FILE, SPEC_FORMAT, STATUS_OK, SweepSpec, format_f64,
    read_results, read_spec,
};
