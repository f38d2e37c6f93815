//! `nanopush check`: the design-check verdicts alone; exit 0 when both hold, 1 when not.

use crate::scenario_args::ScenarioArgs;
use clap::Args;
use nanopush_physics::budget::ForceBudget;
use std::process::ExitCode;

/// Arguments of `nanopush check`.
#[derive(Args, Debug)]
pub struct CheckArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Print the checks as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs `nanopush check`.
pub fn run(args: &CheckArgs) -> anyhow::Result<ExitCode> {
    let scenario = args.scenario.load()?;
    let b = ForceBudget::compute(&scenario);
    let c = &b.checks;
    if args.json {
        println!("{}", serde_json::to_string_pretty(c)?);
    } else {
        let v = |ok: bool| if ok { "holds" } else { "FAILS" };
        println!(
            "no pick-up (seed 8): {} (F_ad,t/F_ad,s = {:.4})",
            v(c.no_pick_up),
            c.no_pick_up_ratio
        );
        println!(
            "pushable   (seed 9): {} (θ0 = {:.2}°, limit {:.2}°, margin {:.2}°)",
            v(c.pushable),
            c.contact_angle_deg,
            c.push_angle_limit_deg,
            c.pushable_margin_deg
        );
        for why in &c.failure_reasons {
            println!("why: {why}");
        }
    }
    Ok(if c.no_pick_up && c.pushable {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
