//! `nanopush image`: a simulated tapping-mode image of the scenario's sample (MODEL.md §9),
//! written as Gwyddion `.gwy` (trace and retrace channels), `.png` (colour map with a scale
//! bar) or `.npy`, with the ground truth as a JSON sidecar `<out>.truth.json`, and the
//! imaging-force check of §9.5 printed with a verdict.

use crate::scenario_args::ScenarioArgs;
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `nanopush image`.
#[derive(Args, Debug)]
pub struct ImageArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Output image: `.gwy` (trace and retrace channels, m), `.png` (trace, colour map and
    /// scale bar) or `.npy` (trace as a rows × columns float64 array, m; the retrace goes to
    /// `<stem>.retrace.npy`). The ground truth goes to `<out>.truth.json`.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Print the summary as one JSON object (SI units).
    #[arg(long)]
    pub json: bool,
    /// Overwrite FILE even when it is not an image nanopush wrote (one without its
    /// `<out>.truth.json`).
    #[arg(long)]
    pub force: bool,
}

/// Runs `nanopush image`.
pub fn run(args: &ImageArgs) -> anyhow::Result<ExitCode> {
    let setup = args.scenario.load()?;
    let out = nanopush_jobs::image::run(&setup, &args.out, args.force, true)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&out.json())?);
    } else {
        print!("{}", out.summary_text());
    }
    Ok(ExitCode::SUCCESS)
}
