//! `nanopush approach-curve`: the tapping-mode amplitude–distance curve A(d) (MODEL.md §9.2,
//! the seed's Fig. 2), written as approach.csv, approach.json (landmarks) and a figure.

use crate::scenario_args::ScenarioArgs;
use clap::Args;
use nanopush_imaging::tapping::{self, TappingParams};
use nanopush_jobs::approach;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `nanopush approach-curve`.
#[derive(Args, Debug)]
pub struct ApproachArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Settling cycles per grid point (default 5·Q): with `--settle` every point's; otherwise
    /// the most a point settles where shooting finds no stable periodic orbit.
    #[arg(long, value_name = "N")]
    pub cycles: Option<u32>,
    /// Grid step of the rest separation, nm.
    #[arg(long, value_name = "NM", default_value_t = tapping::GRID_STEP * 1e9)]
    pub step_nm: f64,
    /// Free amplitude A₀, nm.
    #[arg(long, value_name = "NM", default_value_t = tapping::FREE_AMPLITUDE * 1e9)]
    pub amplitude_nm: f64,
    /// Settle every point for the full `--cycles` (MODEL.md §9.2 as written, ~20× slower)
    /// instead of solving for its periodic orbit by shooting.
    #[arg(long)]
    pub settle: bool,
    /// Output folder: approach.csv, approach.json, approach.svg/.png.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Write into DIR even when it holds another kind of output or files nanopush did not write.
    #[arg(long)]
    pub force: bool,
}

/// Runs `nanopush approach-curve`.
pub fn run(args: &ApproachArgs) -> anyhow::Result<ExitCode> {
    let scenario = args.scenario.load()?;
    let params = TappingParams {
        free_amplitude: args.amplitude_nm * 1e-9,
        grid_step: args.step_nm * 1e-9,
        settle_cycles: args.cycles,
        settling: if args.settle {
            tapping::Settling::Cycles
        } else {
            tapping::Settling::Shooting
        },
        ..TappingParams::model_defaults()
    };
    let (curve, marks) = approach::run(&scenario, &params, &args.out, args.force, true)?;
    print!("{}", approach::summary_text(&curve, &marks, &args.out));
    Ok(ExitCode::SUCCESS)
}
