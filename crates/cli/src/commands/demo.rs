//! `nanopush demo`: the main job on the embedded default scenario (`nanopush_jobs::demo`).

use crate::scenario_args::ScenarioArgs;
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `nanopush demo`.
#[derive(Args, Debug)]
pub struct DemoArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Output folder.
    #[arg(long, default_value = "nanopush-demo")]
    pub out: PathBuf,
    /// Write into DIR even when it holds another kind of output or files nanopush did not write.
    #[arg(long)]
    pub force: bool,
}

/// Runs `nanopush demo`.
pub fn run(args: &DemoArgs) -> anyhow::Result<ExitCode> {
    let scenario = args.scenario.load()?;
    let big = args
        .scenario
        .builder(Some(nanopush_jobs::demo::SEED_484NM))?
        .build()?;
    nanopush_jobs::demo::run(&scenario, &big, &args.out, args.force, &mut |text| {
        print!("{text}")
    })?;
    Ok(ExitCode::SUCCESS)
}
