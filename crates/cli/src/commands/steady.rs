//! `nanopush steady`: the closed forms of a constant-height push (MODEL.md §6.3, §6.5): the
//! shearing point E and the steady sliding state that continues from it.

use crate::scenario_args::ScenarioArgs;
use clap::Args;
use nanopush_physics::pushing::SteadyReport;
use std::process::ExitCode;

/// Arguments of `nanopush steady`.
#[derive(Args, Debug)]
pub struct SteadyArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Print one JSON object (SI: N, m; angles in `_deg` keys) instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// Runs `nanopush steady`: the closed forms of [`SteadyReport::new`] as a table or, with
/// `--json`, the report itself.
pub fn run(args: &SteadyArgs) -> anyhow::Result<ExitCode> {
    let scenario = args.scenario.load()?;
    let report = SteadyReport::new(&scenario);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", nanopush_jobs::forces::steady_table(&report));
    }
    Ok(ExitCode::SUCCESS)
}
