//! `nanopush forces`: the force budget as a table, JSON, and a force-vs-separation figure.

use crate::format::eng;
use crate::scenario_args::ScenarioArgs;
use anyhow::Context;
use clap::Args;
use nanopush_physics::budget::{ForceBudget, PairBudget, force_curves};
use nanopush_plot::{Figure, Panel, Scale, Series, Style};
use nanopush_scenario::Scenario;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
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
        print!("{}", table(&scenario, &budget));
    }
    if let Some(path) = &args.plot {
        write_plot(&scenario, path)?;
        if !args.json {
            println!("wrote {}", path.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn row(out: &mut String, name: &str, ps: String, tp: String) {
    let _ = writeln!(out, "  {name:<34} {ps:>16}  {tp:>16}");
}

fn pair_rows(out: &mut String, ps: &PairBudget, tp: &PairBudget) {
    let both = |out: &mut String, name: &str, f: &dyn Fn(&PairBudget) -> String| {
        row(out, name, f(ps), f(tp));
    };
    both(out, "effective radius", &|p| eng(p.effective_radius, "m"));
    both(out, "van der Waals at z0", &|p| eng(p.vdw, "N"));
    both(out, "capillary F_cap,0 (seed 4)", &|p| {
        eng(p.capillary, "N")
    });
    both(out, "electrostatic (seed 5)", &|p| {
        eng(p.electrostatic, "N")
    });
    both(out, "adhesion total F_ad", &|p| eng(p.adhesion_total, "N"));
    both(out, "dominant", &|p| p.dominant.to_string());
    both(out, "JKR pull-off (3/2)πWR", &|p| eng(p.jkr_pull_off, "N"));
    both(out, "DMT pull-off 2πWR", &|p| eng(p.dmt_pull_off, "N"));
    both(out, "JKR contact radius a0", &|p| {
        eng(p.jkr_contact_radius_zero_load, "m")
    });
    both(out, "contact radius at P = 0 (model)", &|p| {
        eng(p.contact_radius_zero_load, "m")
    });
    both(out, "indentation at P = 0 (model)", &|p| {
        eng(p.indentation_zero_load, "m")
    });
    both(out, "lateral stiffness 8G*a (Mindlin)", &|p| {
        eng(p.lateral_contact_stiffness, "N/m")
    });
    both(out, "normal stiffness dP/dδ", &|p| {
        eng(p.normal_contact_stiffness, "N/m")
    });
    both(out, "contact modulus E*", &|p| eng(p.contact_modulus, "Pa"));
    both(out, "Tabor parameter", &|p| {
        format!("{:.3}", p.tabor_parameter)
    });
    both(out, "meniscus break length d_b", &|p| {
        eng(p.capillary_break_length, "m")
    });
}

/// The human-readable force budget.
pub fn table(s: &Scenario, b: &ForceBudget) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Force budget: R = {}, r = {}, H = {:.2}, θw = {}°, W = {} J/m², A_H = {:.3e} J",
        eng(s.particle.radius, "m"),
        eng(s.tip.radius, "m"),
        s.environment.relative_humidity,
        s.environment.water_contact_angle_deg,
        s.environment.work_of_adhesion,
        b.particle_substrate.hamaker_constant,
    );
    let _ = writeln!(out);
    row(
        &mut out,
        "interaction at contact",
        "particle–substrate".into(),
        "tip–particle".into(),
    );
    pair_rows(&mut out, &b.particle_substrate, &b.tip_particle);
    let _ = writeln!(out);
    let w = &b.water;
    let _ = writeln!(
        out,
        "Water: Kelvin length {}, Kelvin radius {}, film {}",
        eng(w.kelvin_length, "m"),
        w.kelvin_radius
            .map_or("none (H = 0)".to_string(), |r| eng(r, "m")),
        eng(w.film_thickness, "m"),
    );
    let _ = writeln!(
        out,
        "Particle: mass {:.4e} kg, weight {} (neglected)",
        b.particle_mass,
        eng(b.particle_weight, "N")
    );
    let c = &b.cantilever;
    let _ = writeln!(out);
    let _ = writeln!(out, "Cantilever (tilt {}°):", s.cantilever.tilt_deg);
    for (name, v) in [
        ("normal stiffness k", eng(c.k_normal, "N/m")),
        ("lateral bending k_lat", eng(c.k_lateral, "N/m")),
        ("torsion at apex k_tor", eng(c.k_torsion_apex, "N/m")),
        ("lateral at apex k_x", eng(c.k_lateral_apex, "N/m")),
        (
            "longitudinal at apex k_long",
            eng(c.k_longitudinal_apex, "N/m"),
        ),
        ("push direction, z free 1/C_yy", eng(c.k_push_free_z, "N/m")),
        ("resonance f0", eng(c.resonance_frequency, "Hz")),
        ("effective mass m_t", format!("{:.4e} kg", c.effective_mass)),
        ("damping c", eng(c.damping, "N·s/m")),
    ] {
        let _ = writeln!(out, "  {name:<34} {v:>16}");
    }
    let ch = &b.checks;
    let verdict = |ok: bool| if ok { "HOLDS" } else { "FAILS" };
    let _ = writeln!(out);
    let _ = writeln!(out, "Design checks:");
    let _ = writeln!(
        out,
        "  no pick-up, seed (8)     {}  F_ad,t/F_ad,s = {:.4} (margin {:.1} %)",
        verdict(ch.no_pick_up),
        ch.no_pick_up_ratio,
        100.0 * ch.no_pick_up_margin
    );
    let _ = writeln!(
        out,
        "  pushable, seed (9)       {}  θ0 = {:.1}° vs limit atan(1/μs′) = {:.2}° (margin {:.2}°); tip slipping down: limit {:.2}°",
        verdict(ch.pushable),
        ch.contact_angle_deg,
        ch.push_angle_limit_deg,
        ch.pushable_margin_deg,
        ch.push_angle_limit_tip_slip_down_deg,
    );
    if let (Some(n), Some(y)) = (ch.shear_normal_force, ch.shear_push_force) {
        let _ = writeln!(
            out,
            "  at the shearing point (frictionless tip, seed 16): F_n = {}, F_y = {}",
            eng(n, "N"),
            eng(y, "N")
        );
    }
    for why in &ch.failure_reasons {
        let _ = writeln!(out, "  why: {why}");
    }
    out
}

/// Writes the force-vs-separation figure (log–log, nm and nN) to `path`.
pub fn write_plot(s: &Scenario, path: &Path) -> anyhow::Result<()> {
    let n = 200;
    let (d0, d1): (f64, f64) = (s.environment.contact_separation * 0.75, 200e-9);
    let separations: Vec<f64> = (0..n)
        .map(|i| d0 * (d1 / d0).powf(i as f64 / (n - 1) as f64))
        .collect();
    let mut panel = Panel::new("surface separation D (nm)", "attractive force (nN)");
    panel.x_scale = Scale::Log;
    panel.y_scale = Scale::Log;
    for (i, c) in force_curves(s, &separations).into_iter().enumerate() {
        panel.series.push(Series {
            label: c.name,
            points: c.points.iter().map(|(d, f)| (d * 1e9, f * 1e9)).collect(),
            style: if i % 4 == 1 {
                Style::Dashed
            } else {
                Style::Line
            },
        });
    }
    panel.markers.push(nanopush_plot::Marker {
        x: s.environment.contact_separation * 1e9,
        label: " z0".into(),
    });
    let title = format!(
        "Force budget: R = {:.0} nm sphere, r = {:.0} nm tip, H = {:.2}",
        s.particle.radius * 1e9,
        s.tip.radius * 1e9,
        s.environment.relative_humidity
    );
    Figure::single(title, panel)
        .save(path)
        .with_context(|| format!("writing {}", path.display()))
}
