//! `nanopush steady`: the closed forms of a constant-height push (MODEL.md §6.3, §6.5): the
//! shearing point E and the steady sliding state that continues from it.

use crate::format::eng;
use crate::scenario_args::ScenarioArgs;
use clap::Args;
use nanopush_physics::pushing::{
    PushContext, ShearingPoint, SteadySliding, TipFriction, shearing_point_in, steady_sliding_in,
    tip_friction_ratio,
};
use serde::Serialize;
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

/// The shearing point as reported (SI; all 0 with `exists = false`).
#[derive(Debug, Serialize)]
struct ShearingReport {
    exists: bool,
    contact_angle_deg: f64,
    #[serde(rename = "normal_force_n")]
    normal_force: f64,
    #[serde(rename = "tip_friction_n")]
    tip_friction: f64,
    #[serde(rename = "push_force_n")]
    push_force: f64,
    #[serde(rename = "push_force_z_n")]
    push_force_z: f64,
    #[serde(rename = "substrate_normal_force_n")]
    substrate_normal_force: f64,
    #[serde(rename = "stage_travel_m")]
    stage_travel: f64,
    #[serde(rename = "stage_travel_linear_m")]
    stage_travel_linear: f64,
    #[serde(rename = "deflection_y_m")]
    deflection_y: f64,
    #[serde(rename = "deflection_z_m")]
    deflection_z: f64,
}

/// Steady sliding as reported (SI; all 0 with `exists = false`).
#[derive(Debug, Serialize)]
struct SlidingReport {
    exists: bool,
    contact_angle_deg: f64,
    #[serde(rename = "normal_force_n")]
    normal_force: f64,
    #[serde(rename = "tip_friction_n")]
    tip_friction: f64,
    #[serde(rename = "substrate_normal_force_n")]
    substrate_normal_force: f64,
    #[serde(rename = "push_force_n")]
    push_force: f64,
    #[serde(rename = "push_force_z_n")]
    push_force_z: f64,
    #[serde(rename = "tip_lag_y_m")]
    tip_lag_y: f64,
    #[serde(rename = "deflection_y_m")]
    deflection_y: f64,
    #[serde(rename = "deflection_z_m")]
    deflection_z: f64,
    #[serde(rename = "measured_force_n")]
    measured_force: f64,
    #[serde(rename = "particle_offset_m")]
    particle_offset: f64,
    #[serde(rename = "particle_deficit_m")]
    particle_deficit: f64,
}

#[derive(Debug, Serialize)]
struct Report {
    /// Tip friction ratio λ = f_t/N_t used by both closed forms.
    tip_friction_ratio: f64,
    /// Tip slip direction s (+1 up, −1 down) or null when λ is a sticking/given ratio.
    tip_slip: Option<f64>,
    /// Pushing height z_b of the tip-sphere centre, m.
    #[serde(rename = "pushing_height_m")]
    pushing_height: f64,
    /// Contact angle at first touch θ₀, degrees.
    initial_contact_angle_deg: f64,
    shearing: ShearingReport,
    sliding: SlidingReport,
}

fn shearing_report(e: Option<&ShearingPoint>) -> ShearingReport {
    match e {
        Some(e) => ShearingReport {
            exists: true,
            contact_angle_deg: e.contact_angle.to_degrees(),
            normal_force: e.normal_force,
            tip_friction: e.tip_friction,
            push_force: e.push_force,
            push_force_z: e.push_force_z,
            substrate_normal_force: e.substrate_normal_force,
            stage_travel: e.stage_travel,
            stage_travel_linear: e.stage_travel_linear,
            deflection_y: e.deflection_y,
            deflection_z: e.deflection_z,
        },
        None => ShearingReport {
            exists: false,
            contact_angle_deg: 0.0,
            normal_force: 0.0,
            tip_friction: 0.0,
            push_force: 0.0,
            push_force_z: 0.0,
            substrate_normal_force: 0.0,
            stage_travel: 0.0,
            stage_travel_linear: 0.0,
            deflection_y: 0.0,
            deflection_z: 0.0,
        },
    }
}

fn sliding_report(s: &SteadySliding) -> SlidingReport {
    SlidingReport {
        exists: s.exists,
        contact_angle_deg: s.contact_angle.to_degrees(),
        normal_force: s.normal_force,
        tip_friction: s.tip_friction,
        substrate_normal_force: s.substrate_normal_force,
        push_force: s.push_force,
        push_force_z: s.push_force_z,
        tip_lag_y: s.tip_lag_y,
        deflection_y: s.deflection_y,
        deflection_z: s.deflection_z,
        measured_force: s.measured_force,
        particle_offset: s.particle_offset,
        particle_deficit: s.particle_deficit,
    }
}

/// Runs `nanopush steady`.
///
/// The tip friction ratio follows `model.steady_tip`; the shearing point uses μ_s′ from the
/// first-touch angle, and steady sliding (μ_s) continues from θ_E. Without a shearing point the
/// tip rides over the particle before it shears, so sliding is reported as not existing.
pub fn run(args: &SteadyArgs) -> anyhow::Result<ExitCode> {
    let scenario = args.scenario.load()?;
    let ctx = PushContext::new(&scenario);
    let tip = tip_friction_ratio(&scenario);
    let shearing = shearing_point_in(&ctx, tip.lambda);
    let sliding = shearing.as_ref().map_or(SteadySliding::NONE, |e| {
        steady_sliding_in(&ctx, tip.lambda, e.contact_angle)
    });
    let report = Report {
        tip_friction_ratio: tip.lambda,
        tip_slip: tip.slip,
        pushing_height: ctx.height,
        initial_contact_angle_deg: ctx.initial_angle.to_degrees(),
        shearing: shearing_report(shearing.as_ref()),
        sliding: sliding_report(&sliding),
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", table(&tip, &report));
    }
    Ok(ExitCode::SUCCESS)
}

fn table(tip: &TipFriction, r: &Report) -> String {
    let mut out = String::new();
    let slip = match tip.slip {
        Some(s) if s > 0.0 => "tip slips up",
        Some(_) => "tip slips down",
        None => "sticking ratio",
    };
    let _ = writeln!(
        out,
        "Constant-height push: z_b = {}, θ0 = {:.3}°, λ = f_t/N_t = {:+.4} ({slip})",
        eng(r.pushing_height, "m"),
        r.initial_contact_angle_deg,
        r.tip_friction_ratio,
    );
    let line = |out: &mut String, name: &str, v: String| {
        let _ = writeln!(out, "  {name:<36} {v:>14}");
    };
    let e = &r.shearing;
    let _ = writeln!(out);
    if e.exists {
        let _ = writeln!(out, "Shearing point E (μs′, seed 16–17):");
        line(
            &mut out,
            "contact angle θ_E",
            format!("{:.3}°", e.contact_angle_deg),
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
            format!("{:.3}°", s.contact_angle_deg),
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
