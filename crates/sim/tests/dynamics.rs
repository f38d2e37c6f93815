//! Dynamic-simulator checks against closed forms: energy conservation of the free lever and
//! the spring-block stick–slip estimate (MODEL.md §6.4, §7.3).

use nalgebra::Vector2;
use nanopush_scenario::ScenarioBuilder;
use nanopush_sim::plant::Plant;
use nanopush_sim::{EventKind, simulate};

fn scenario(sets: &[&str]) -> nanopush_scenario::Scenario {
    let mut b = ScenarioBuilder::new();
    for s in sets {
        b = b.set(s).unwrap();
    }
    b.build().unwrap()
}

/// An undamped cantilever conserves E = ½mv² + ½(c−b)ᵀK(c−b) to 1e-6 over 1000 periods.
#[test]
fn undamped_cantilever_conserves_energy_over_1000_periods() {
    let setup = scenario(&["cantilever.quality_factor=1e18"]);
    let plant = Plant::new(&setup).unwrap();
    let base = Vector2::new(0.0, 0.0);
    let tip0 = Vector2::new(3e-9, -5e-9);
    let energy = |tip: Vector2<f64>, vel: Vector2<f64>| {
        0.5 * plant.tip_mass * vel.norm_squared()
            + 0.5 * (tip - base).dot(&(plant.stiffness * (tip - base)))
    };
    let e0 = energy(tip0, Vector2::zeros());
    let f0 = plant.lever.resonance_frequency();
    let out = nanopush_sim::dynamic::free_oscillation(
        &plant,
        base,
        tip0,
        Vector2::zeros(),
        1000.0 / f0,
        1e-12,
    );
    assert!(out.len() > 1000);
    let worst = out
        .iter()
        .map(|(_, x, v)| ((energy(*x, *v) - e0) / e0).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-6, "relative energy error {worst:e}");
}

/// Spring-block stick–slip (MODEL.md §6.4): with a step drop from μ′ to μ, an underdamped
/// spring of stiffness k_eq driven at V drops the force from μ′N to (2μ − μ′)N and repeats
/// with the period 2(μ′ − μ)N/(k_eq·V).
///
/// The estimate is one-dimensional, so the set-up makes the push direction an eigenvector of
/// the lever compliance: the tilt where C_yz = 0, tan 2φ = −2b_yz/(1 − a_y) (MODEL.md §3.3),
/// the push at the equator (θ₀ = 0) with a frictionless tip so N = F_ad,s stays constant, a
/// lever 250 times softer than the contacts, a high Q and an ideal stage. Then
/// k_eq = 1/(C_yy + 1/k_tn + 1/k_s) with the contact stiffnesses at the mean load.
#[test]
fn spring_block_stick_slip_matches_period_and_force_drop() {
    let base = scenario(&[]);
    let lever = nanopush_physics::cantilever::Cantilever::from_params(&base.cantilever);
    let t = lever.body_terms();
    let tilt = (0.5 * (-2.0 * t.b_yz).atan2(1.0 - t.a_y)).to_degrees();
    let setup = scenario(&[
        "push.contact_angle_deg=0",
        "friction.tip_particle=0",
        "friction.tip_particle_static=0",
        "friction.transition=step",
        // the spring-block estimate is of instant healing: static friction back on each stick
        "friction.healing=instant",
        "particle.youngs_modulus=1e13",
        "substrate.youngs_modulus=1e13",
        "tip.youngs_modulus=1e13",
        "cantilever.normal_stiffness=1e-3",
        "cantilever.quality_factor=1e6",
        &format!("cantilever.tilt_deg={tilt}"),
        "stage.resolution=0",
        "stage.hysteresis_ratio=0",
        "simulation.distance=2.5e-6",
    ]);
    let plant = Plant::new(&setup).unwrap();
    assert!(plant.compliance[(0, 1)].abs() < 1e-9 * plant.compliance[(0, 0)]);
    let r = simulate(&setup).unwrap();
    let (mu, mu_s) = plant.mu_substrate;
    let shear = r.events_of(EventKind::Shearing);
    let restick = r.events_of(EventKind::Restick);
    assert!(shear.len() >= 12, "{} shearing events", shear.len());
    let (i, j) = (4, 12);
    let n = shear[i].substrate_normal;
    let mean_load = (mu_s + (2.0 * mu - mu_s)) * 0.5 * n;
    let k_tn = plant.tip_pair.normal_stiffness(mean_load).unwrap();
    let k_s = plant.substrate_pair.tangential_stiffness(0.0).unwrap();
    let k_eq = 1.0 / (plant.compliance[(0, 0)] + 1.0 / k_tn + 1.0 / k_s);
    let v = setup.push.speed;
    let period_expected = 2.0 * (mu_s - mu) * n / (k_eq * v);
    let period = (shear[j].t - shear[i].t) / (j - i) as f64;
    assert!(
        ((period - period_expected) / period_expected).abs() < 0.01,
        "period {period:e} vs {period_expected:e}"
    );
    let after = restick.iter().find(|e| e.t > shear[i].t).unwrap();
    let drop_expected = 2.0 * (mu_s - mu) * n;
    let drop = shear[i].push_force - after.push_force;
    assert!(
        ((drop - drop_expected) / drop_expected).abs() < 0.01,
        "drop {drop:e} vs {drop_expected:e}"
    );
}
