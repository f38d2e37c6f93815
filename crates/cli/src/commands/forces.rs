//! `nanopush forces`: the force budget as a table, JSON, and a force-vs-separation figure.

use crate::scenario_args::ScenarioArgs;
use anyhow::Context;
use clap::Args;
use nanopush_jobs::forces;
use nanopush_physics::budget::ForceBudget;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `nanopush forces`.
#[derive(Args, Debug)]
pub struct ForcesArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Print one JSON object (all values SI: N, m, N/m, Hz, kg) instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Draw each interaction against separation (log axes) to FILE (.svg or .png).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
}

/// Runs `nanopush forces`.
pub fn run(args: &ForcesArgs) -> anyhow::Result<ExitCode> {
    let scenario = args.scenario.load()?;
    let budget = ForceBudget::compute(&scenario);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&budget)?);
    } else {
        print!("{}", forces::table(&scenario, &budget));
    }
    if let Some(path) = &args.plot {
        forces::figure(&scenario)
            .save(path)
            .with_context(|| format!("writing {}", path.display()))?;
        if !args.json {
            println!("wrote {}", path.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}
