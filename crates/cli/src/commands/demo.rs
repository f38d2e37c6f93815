//! `nanopush demo`: the main job on the embedded default scenario.
//!
//! It prints the force budget and design-check verdicts of the default scenario, writes the
//! force-vs-separation figure, then simulates the default constant-height push of a 242 nm
//! particle (1 µm at 1 µm/s) and writes its trace. Then it runs the seed's experiment on the
//! simulated AFM: a 242 nm particle pushed about 0.87 µm with constant force and a 484 nm one
//! with constant height, each in its own subfolder with `report.json`.

use crate::scenario_args::ScenarioArgs;
use anyhow::Context;
use clap::Args;
use nanopush_controller::task::ParticleSelector;
use nanopush_physics::budget::ForceBudget;
use nanopush_physics::params::Strategy;
use nanopush_simafm::harness::{TaskSpec, run_simulated_task};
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
    nanopush_sweep::claim_output(&args.out, "demo", args.force)?;
    let budget = ForceBudget::compute(&scenario);
    print!("{}", super::forces::table(&scenario, &budget));
    std::fs::write(
        args.out.join("forces.json"),
        serde_json::to_string_pretty(&budget)? + "\n",
    )?;
    for ext in ["svg", "png"] {
        super::forces::write_plot(&scenario, &args.out.join(format!("forces.{ext}")))?;
    }
    println!(
        "\nwrote {0}/forces.json, {0}/forces.svg, {0}/forces.png",
        args.out.display()
    );
    println!("\nSimulated constant-height push of the default scenario:");
    let result = nanopush_sim::simulate(&scenario)?;
    // the subfolders belong to the demo folder claimed above
    let dir = args.out.join("simulate");
    nanopush_sweep::claim_output(&dir, "simulate", true)?;
    super::simulate::write_outputs(&result, &dir)?;
    super::simulate::print_summary(&result, &dir);
    println!("\nThe seed's experiment on the simulated AFM (image, detect, push, re-image):");
    let big = args
        .scenario
        .builder(Some(include_str!("../../../../scenarios/seed-484nm.toml")))?
        .build()?;
    for (name, setup, strategy) in [
        ("push-242nm-force", &scenario, Strategy::Force),
        ("push-484nm-height", &big, Strategy::Height),
    ] {
        let p = setup
            .sample
            .particles
            .first()
            .map(|p| [p.x, p.y])
            .context("the demo needs a particle in the scenario's sample list")?;
        let spec = TaskSpec {
            particle: ParticleSelector::Position(p),
            target: [p[0], p[1] + DEMO_DISTANCE],
            strategy,
        };
        let task = run_simulated_task(setup, &spec, setup.simulation.seed)?;
        let dir = args.out.join(name);
        nanopush_sweep::claim_output(&dir, "push", true)?;
        super::push::write_task(setup, &spec, &task, &dir)?;
        println!("\n{name}:");
        super::push::print_task(&task, &dir);
    }
    // a push that misses is a result of the demo, reported above, not a failure of the program
    Ok(ExitCode::SUCCESS)
}

/// The seed's push distance, m (its Fig. 21: about 0.87 µm).
const DEMO_DISTANCE: f64 = 0.87e-6;
