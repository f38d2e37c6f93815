//! Derived quantities of a range-checked scenario that the physics computes before any push:
//! each must be finite. Ranges are checked one key at a time, so a combination of valid
//! inputs can still overflow or divide by zero; the error then names the quantity and the
//! inputs it comes from, with their values.

use crate::{Scenario, ScenarioError};
use nanopush_physics::budget::{ForceBudget, contact_pairs, water};
use nanopush_physics::cantilever::Cantilever;
use nanopush_physics::pushing::pushing_height;

/// One derived quantity: its name (with unit), its value and the keys it is computed from.
struct Derived {
    name: &'static str,
    value: f64,
    inputs: &'static [&'static str],
}

/// The derived quantities every command needs, in the order the physics computes them.
fn derived(s: &Scenario) -> Vec<Derived> {
    let lever = Cantilever::from_params(&s.cantilever);
    let (ps, tp) = contact_pairs(s);
    let w = water(s);
    let budget = ForceBudget::compute(s);
    const LEVER: &[&str] = &[
        "cantilever.length",
        "cantilever.width",
        "cantilever.thickness",
        "cantilever.tip_height",
        "cantilever.youngs_modulus",
        "cantilever.poisson_ratio",
        "cantilever.density",
        "cantilever.normal_stiffness",
        "cantilever.resonance_frequency",
    ];
    const WATER: &[&str] = &[
        "environment.water_surface_tension",
        "environment.water_molar_volume",
        "environment.temperature",
        "environment.relative_humidity",
    ];
    const ADHESION: &[&str] = &[
        "particle.radius",
        "tip.radius",
        "environment.work_of_adhesion",
        "environment.hamaker_constant",
        "environment.contact_separation",
        "environment.water_surface_tension",
        "environment.contact_potential",
        "environment.electrostatic_gap",
    ];
    vec![
        Derived {
            name: "lever normal stiffness k (N/m)",
            value: lever.normal_stiffness(),
            inputs: LEVER,
        },
        Derived {
            name: "lever resonance frequency f0 (Hz)",
            value: lever.resonance_frequency(),
            inputs: LEVER,
        },
        Derived {
            name: "lever effective mass (kg)",
            value: lever.effective_mass(),
            inputs: LEVER,
        },
        Derived {
            name: "particle-substrate contact modulus E* (Pa)",
            value: ps.e_star,
            inputs: &[
                "particle.youngs_modulus",
                "particle.poisson_ratio",
                "substrate.youngs_modulus",
                "substrate.poisson_ratio",
            ],
        },
        Derived {
            name: "tip-particle contact modulus E* (Pa)",
            value: tp.e_star,
            inputs: &[
                "tip.youngs_modulus",
                "tip.poisson_ratio",
                "particle.youngs_modulus",
                "particle.poisson_ratio",
            ],
        },
        Derived {
            name: "Kelvin radius r_K (m)",
            value: w.kelvin_radius.unwrap_or(w.kelvin_length),
            inputs: WATER,
        },
        Derived {
            name: "water film thickness e_f (m)",
            value: w.film_thickness,
            inputs: WATER,
        },
        Derived {
            name: "particle-substrate adhesion (N)",
            value: budget.particle_substrate.adhesion_total,
            inputs: ADHESION,
        },
        Derived {
            name: "tip-particle adhesion (N)",
            value: budget.tip_particle.adhesion_total,
            inputs: ADHESION,
        },
        Derived {
            name: "particle mass (kg)",
            value: budget.particle_mass,
            inputs: &["particle.radius", "particle.density"],
        },
        Derived {
            name: "pushing height z_b (m)",
            value: pushing_height(s),
            inputs: &[
                "push.geometry",
                "push.contact_angle_deg",
                "push.height",
                "particle.radius",
                "tip.radius",
            ],
        },
    ]
}

/// The first derived quantity that is not finite, as an error naming it and its inputs.
pub(crate) fn check(s: &Scenario) -> Result<(), ScenarioError> {
    let Ok(tree) = serde_json::to_value(s) else {
        return Ok(());
    };
    for d in derived(s) {
        if d.value.is_finite() {
            continue;
        }
        let inputs = d
            .inputs
            .iter()
            .filter_map(|key| {
                let (section, name) = key.split_once('.')?;
                let v = tree.get(section)?.get(name)?;
                Some(format!("{key} = {v}"))
            })
            .collect::<Vec<_>>()
            .join(", ");
        return Err(ScenarioError::NotFiniteDerived {
            quantity: d.name.to_string(),
            value: format!("{:e}", d.value),
            inputs,
        });
    }
    Ok(())
}
