//! `nanopush dataset`: writes a labelled benchmark set (`nanopush_dataset`: the variations per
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
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use nanopush_dataset::{DatasetSpec, Resume, stem};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The spec file of a set folder.
pub const SPEC_FILE: &str = "dataset.json";

/// Arguments of `nanopush dataset`.
#[derive(Args, Debug)]
pub struct DatasetArgs {
    /// Output folder (dataset.json, then trace_NNNNN.csv + trace_NNNNN.json per trace). A folder
    /// holding a set is resumed or extended (a larger --n); another --seed, --no-rotation or a
    /// smaller --n is refused.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Number of traces.
    #[arg(long)]
    pub n: usize,
    /// Seed of the scenario variations and of the noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Leave rotation out (the planar behaviours only).
    #[arg(long)]
    pub no_rotation: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Reads `DIR/dataset.json`; `None` when the folder has none.
pub fn read_spec(dir: &Path) -> anyhow::Result<Option<DatasetSpec>> {
    let path = dir.join(SPEC_FILE);
    if !path.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    let spec = serde_json::from_str(&text).with_context(|| {
        format!(
            "{}: not a dataset spec (keys format_version, seed, n, rotation)",
            path.display()
        )
    })?;
    Ok(Some(spec))
}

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

/// Checks that the run continues the set the folder holds (or that the folder holds none) and
/// writes the run's spec there.
fn claim(dir: &Path, spec: &DatasetSpec) -> anyhow::Result<()> {
    let path = dir.join(SPEC_FILE);
    match read_spec(dir)? {
        Some(existing) => match spec.resume(&existing) {
            Ok(Resume::Same) => return Ok(()),
            Ok(Resume::Extend { from }) => {
                println!(
                    "extending the set in {} from {from} to {} traces",
                    dir.display(),
                    spec.n
                );
            }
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
    nanopush_io::write_json(spec, &path)?;
    Ok(())
}

fn write_trace(dir: &Path, seed: u64, i: usize, rotation: bool) -> anyhow::Result<()> {
    let (record, trace) =
        nanopush_dataset::generate(nanopush_sweep::point_seed(seed, i), i, rotation)?;
    let write = || -> anyhow::Result<()> {
        trace.write_csv(dir.join(&record.trace))?;
        nanopush_io::write_json(&record, dir.join(format!("{}.json", stem(i))))?;
        Ok(())
    };
    write().with_context(|| format!("trace {i}"))
}

/// Runs `nanopush dataset`.
pub fn run(args: &DatasetArgs) -> anyhow::Result<ExitCode> {
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let spec = DatasetSpec::new(args.seed, args.n, !args.no_rotation);
    claim(&args.out, &spec)?;
    let todo: Vec<usize> = (0..args.n)
        .filter(|i| !args.out.join(format!("{}.json", stem(*i))).exists())
        .collect();
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(args.n as u64)
    };
    if let Ok(style) =
        ProgressStyle::with_template("[{wide_bar}] {pos}/{len} {elapsed_precise} ETA {eta_precise}")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_position((args.n - todo.len()) as u64);
    let failures: Vec<String> = todo
        .par_iter()
        .filter_map(|&i| {
            let r = write_trace(&args.out, args.seed, i, spec.rotation);
            bar.inc(1);
            r.err().map(|e| format!("{e:#}"))
        })
        .collect();
    bar.finish_and_clear();
    for f in &failures {
        eprintln!("error: {f}");
    }
    println!(
        "wrote {} traces to {} ({} resumed, {} failed)",
        todo.len() - failures.len(),
        args.out.display(),
        args.n - todo.len(),
        failures.len()
    );
    Ok(if failures.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
