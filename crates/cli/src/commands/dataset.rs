//! `nanopush dataset`: writes a labelled benchmark set (`nanopush_jobs::dataset`: the folder's
//! layout, resume and refusal rules) into a folder, with progress and resume.

use clap::Args;
use nanopush_jobs::dataset::{self, DatasetJob};
use std::path::PathBuf;
use std::process::ExitCode;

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
    /// Write into DIR even when it holds another kind of output or files nanopush did not write.
    #[arg(long)]
    pub force: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `nanopush dataset`.
pub fn run(args: &DatasetArgs) -> anyhow::Result<ExitCode> {
    let report = dataset::run(&DatasetJob {
        out: args.out.clone(),
        n: args.n,
        seed: args.seed,
        rotation: !args.no_rotation,
        force: args.force,
        progress: !args.quiet,
    })?;
    if let Some(from) = report.extended_from {
        println!(
            "extended the set in {} from {from} to {} traces",
            args.out.display(),
            args.n
        );
    }
    println!(
        "wrote {} traces to {} ({} resumed, {} failed)",
        report.written,
        args.out.display(),
        report.resumed,
        report.failed
    );
    Ok(if report.interrupted {
        eprintln!("interrupted: re-run the same command to finish the set");
        ExitCode::from(130)
    } else if report.failed == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
