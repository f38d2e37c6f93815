//! `nanopush simulate`: one dynamic push, written as a trace (CSV, NPY: the schema of
//! `nanopush_io::trace`), a summary (JSON) and a figure (SVG, PNG).

use crate::scenario_args::ScenarioArgs;
use clap::Args;
use nanopush_jobs::simulate;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `nanopush simulate`.
#[derive(Args, Debug)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Output folder: trace.csv, trace.npy (+ trace.npy.json), summary.json, trace.svg/.png.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Write into DIR even when it holds another kind of output or files nanopush did not write.
    #[arg(long)]
    pub force: bool,
}

/// Runs `nanopush simulate`.
pub fn run(args: &SimulateArgs) -> anyhow::Result<ExitCode> {
    let scenario = args.scenario.load()?;
    let result = simulate::run(&scenario, &args.out, args.force)?;
    print!("{}", simulate::summary_text(&result, &args.out));
    Ok(ExitCode::SUCCESS)
}
