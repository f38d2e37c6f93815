//! The force budget, the design checks and the closed forms of a constant-height push as
//! tables and figures (MODEL.md §2, §3, §6.3, §6.5).

use crate::text::eng;
use anyhow::Context;
use nanopush_physics::budget::{ForceBudget, PairBudget, force_curves};
use nanopush_physics::pushing::SteadyReport;
use nanopush_plot::{Figure, Panel, Scale, Series, Style};
use nanopush_scenario::Scenario;
use std::fmt::Write as _;
use std::path::Path;

/// Writes `forces.json` (the budget, SI units) and the force-vs-separation figure
/// (`forces.svg`, `forces.png`) into `dir`.
pub fn write_budget(s: &Scenario, budget: &ForceBudget, dir: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    nanopush_io::write_json(budget, dir.join("forces.json"))?;
    let fig = figure(s);
    for ext in ["svg", "png"] {
        fig.save(&dir.join(format!("forces.{ext}")))?;
    }
    Ok(())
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

/// Each interaction against surface separation (log–log, nm and nN), with the contact
/// separation z₀ marked.
pub fn figure(s: &Scenario) -> Figure {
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
}

/// The human-readable closed forms of a constant-height push (MODEL.md §6.3, §6.5): the
/// shearing point E and the steady sliding state.
pub fn steady_table(r: &SteadyReport) -> String {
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
