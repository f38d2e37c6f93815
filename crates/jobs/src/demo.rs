//! The main job on the embedded default scenario.
//!
//! The force budget and design-check verdicts of the scenario with the force-vs-separation
//! figure, the default constant-height push of a 242 nm particle (1 µm at 1 µm/s) with its
//! trace, then the seed's experiment on the simulated AFM: a 242 nm particle pushed about
//! 0.87 µm with constant force and a 484 nm one with constant height, each in its own
//! subfolder with `report.json`.

use anyhow::Context;
use nanopush_controller::task::ParticleSelector;
use nanopush_physics::budget::ForceBudget;
use nanopush_physics::params::Strategy;
use nanopush_scenario::Scenario;
use nanopush_simafm::harness::TaskSpec;
use std::path::Path;

/// The seed's 484 nm particle over the defaults (`scenarios/seed-484nm.toml`).
pub const SEED_484NM: &str = include_str!("../../../scenarios/seed-484nm.toml");

/// The seed's push distance, m (its Fig. 21: about 0.87 µm).
pub const DEMO_DISTANCE: f64 = 0.87e-6;

/// Runs the demo into `dir` (claimed as a `demo` folder; `force`: even when it holds another
/// kind of output) with `scenario` for the budget, the simulation and the 242 nm task and
/// `big` for the 484 nm task. `say` receives each part's summary text as it finishes. A push
/// that misses is a result, reported in the text, not an error.
pub fn run(
    scenario: &Scenario,
    big: &Scenario,
    dir: &Path,
    force: bool,
    say: &mut dyn FnMut(&str),
) -> anyhow::Result<()> {
    crate::claim_output(dir, "demo", force)?;
    let budget = ForceBudget::compute(scenario);
    say(&crate::forces::table(scenario, &budget));
    crate::forces::write_budget(scenario, &budget, dir)?;
    say(&format!(
        "\nwrote {0}/forces.json, {0}/forces.svg, {0}/forces.png\n",
        dir.display()
    ));
    say("\nSimulated constant-height push of the default scenario:\n");
    // the subfolders belong to the demo folder claimed above
    let sim_dir = dir.join("simulate");
    let result = crate::simulate::run(scenario, &sim_dir, true)?;
    say(&crate::simulate::summary_text(&result, &sim_dir));
    say("\nThe seed's experiment on the simulated AFM (image, detect, push, re-image):\n");
    for (name, setup, strategy) in [
        ("push-242nm-force", scenario, Strategy::Force),
        ("push-484nm-height", big, Strategy::Height),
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
        let task_dir = dir.join(name);
        let task = crate::task::run(setup, &spec, setup.simulation.seed, &task_dir, true)?;
        say(&format!("\n{name}:\n"));
        say(&crate::task::task_text(&task, &task_dir));
    }
    Ok(())
}
