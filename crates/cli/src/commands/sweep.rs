//! `nanopush sweep`: a parameter grid of dynamic pushes, in parallel, resumable, shardable;
//! `nanopush sweep merge` joins shards.

use crate::scenario_args::ScenarioArgs;
use anyhow::Context;
use clap::{Args, Subcommand};
use nanopush_jobs::sweep::{self, SweepJob};
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `nanopush sweep`.
#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    pub action: Option<SweepAction>,
    #[command(flatten)]
    pub run: SweepRun,
}

/// `nanopush sweep merge`.
#[derive(Subcommand, Debug)]
pub enum SweepAction {
    /// Join the results of shards (`--shard I/N` runs) into one folder.
    Merge {
        /// Shard output folders.
        #[arg(required = true, num_args = 1..)]
        dirs: Vec<PathBuf>,
        /// Merged output folder.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Write into DIR even when it holds another kind of output or files nanopush did not
        /// write.
        #[arg(long)]
        force: bool,
    },
}

/// A sweep run.
#[derive(Args, Debug)]
pub struct SweepRun {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// A swept key: `KEY=START:STOP:N` (N linearly spaced values) or `KEY=V1,V2,...`;
    /// repeatable (the grid is the product, first parameter slowest). `KEY1+KEY2=...` sets
    /// several keys to the same value.
    #[arg(long = "param", value_name = "KEY=START:STOP:N")]
    pub params: Vec<String>,
    /// Output folder: results.csv (one row per point, written as points finish), sweep.json,
    /// and one figure per swept parameter.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Run only shard I of N (0-based; e.g. `--shard $SLURM_ARRAY_TASK_ID/8`).
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Hide the progress bar.
    #[arg(long)]
    pub no_progress: bool,
    /// Write into DIR even when it holds another kind of output or files nanopush did not write.
    #[arg(long)]
    pub force: bool,
}

/// Runs `nanopush sweep`.
pub fn run(args: &SweepArgs) -> anyhow::Result<ExitCode> {
    if let Some(SweepAction::Merge { dirs, out, force }) = &args.action {
        let report = sweep::merge(dirs, out, *force)?;
        println!(
            "merged {} rows of {} points ({} duplicates); {} missing",
            report.rows, report.total, report.duplicates, report.missing
        );
        return Ok(ExitCode::from(u8::from(report.missing > 0)));
    }
    let run = &args.run;
    let job = SweepJob {
        builder: run.scenario.builder(None)?,
        params: run.params.clone(),
        shard: run.shard.clone(),
        out: run
            .out
            .clone()
            .context("--out DIR is required (where results.csv is written)")?,
        progress: !run.no_progress,
        force: run.force,
        title: None,
    };
    let report = sweep::run(&job)?;
    println!(
        "sweep: {} points, {} already done, {} computed, {} failed{}",
        report.total,
        report.skipped,
        report.done,
        report.failed,
        if report.interrupted {
            " (interrupted: re-run the same command to finish)"
        } else {
            ""
        }
    );
    println!(
        "wrote {}",
        job.out.join(nanopush_sweep::RESULTS_FILE).display()
    );
    Ok(if report.interrupted {
        ExitCode::from(130)
    } else {
        ExitCode::SUCCESS
    })
}
