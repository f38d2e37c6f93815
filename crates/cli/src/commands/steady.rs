//! `nanopush steady`: the closed forms of a constant-height push (MODEL.md §6.3, §6.5): the
//! shearing point E and the steady sliding state that continues from it.

use crate::format::eng;
use crate::scenario_args::ScenarioArgs;
use clap::Args;
use nanopush_physics::pushing::SteadyReport;
use std::fmt::Write as _;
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
        print!("{}", table(&report));
    }
    Ok(ExitCode::SUCCESS)
}

fn table(r: &SteadyReport) -> String {
    let mut out = String::new();
    let slip = match r.tip.slip {
        Some(s) if s > 0.0 => "tip slips up",
        Some(_) => "tip slips down",
        None => "sticking ratio",
    };
    let _ = writeln!(
        out,
        "Constant-height push: z_b = {}, θ0 = {:.3}°, λ = f_t/N_t = {:+.4} ({slip})",
        eng(r.pushing_height, "m"),
        r.initial_contact_angle.to_degrees(),
        r.tip.lambda,
    );
    let line = |out: &mut String, name: &str, v: String| {
        let _ = writeln!(out, "  {name:<36} {v:>14}");
    };
    let _ = writeln!(out);
    if let Some(e) = &r.shearing {
        let _ = writeln!(out, "Shearing point E (μs′, seed 16–17):");
        line(
            &mut out,
            "contact angle θ_E",
            format!("{:.3}°", e.contact_angle.to_degrees()),
        );
        line(&mut out, "tip normal force F_n,E", eng(e.normal_force, "N"));
        line(&mut out, "tip friction f_t", eng(e.tip_friction, "N"));
        line(&mut out, "push force F_p,y", eng(e.push_force, "N"));
        line(&mut out, "vertical force F_p,z", eng(e.push_force_z, "N"));
        line(
            &mut out,
            "substrate normal force N_s",
            eng(e.substrate_normal_force, "N"),
        );
        line(&mut out, "stage travel B → E", eng(e.stage_travel, "m"));
        line(
            &mut out,
            "  linear Δ_st = F_n/(k_N cosθ)",
            eng(e.stage_travel_linear, "m"),
        );
        line(
            &mut out,
            "deflection δ_y, δ_z",
            format!("{}, {}", eng(e.deflection_y, "m"), eng(e.deflection_z, "m")),
        );
    } else {
        let _ = writeln!(
            out,
            "Shearing point E: none, the tip rides over the particle before it shears."
        );
    }
    let s = &r.sliding;
    let _ = writeln!(out);
    if s.exists {
        let _ = writeln!(out, "Steady sliding (μs, seed 19):");
        line(
            &mut out,
            "contact angle θ_ss",
            format!("{:.3}°", s.contact_angle.to_degrees()),
        );
        line(&mut out, "tip normal force F_n", eng(s.normal_force, "N"));
        line(&mut out, "tip friction f_t", eng(s.tip_friction, "N"));
        line(&mut out, "push force F_p,y", eng(s.push_force, "N"));
        line(&mut out, "vertical force F_p,z", eng(s.push_force_z, "N"));
        line(
            &mut out,
            "substrate normal force N_s",
            eng(s.substrate_normal_force, "N"),
        );
        line(&mut out, "tip lag −δ_y", eng(s.tip_lag_y, "m"));
        line(&mut out, "deflection δ_z", eng(s.deflection_z, "m"));
        line(
            &mut out,
            "measured force F_meas",
            eng(s.measured_force, "N"),
        );
        line(
            &mut out,
            "particle ahead of base y_p − y_b",
            eng(s.particle_offset, "m"),
        );
        line(
            &mut out,
            "particle deficit Δ_p",
            eng(s.particle_deficit, "m"),
        );
    } else {
        let _ = writeln!(
            out,
            "Steady sliding: none (the tip climbs over the particle: contact loss)."
        );
    }
    out
}
