//! Constant-force pushing in the simulator (MODEL.md §8.2) with the shared z law of
//! `nanopush-control`.

use nanopush_scenario::ScenarioBuilder;
use nanopush_sim::{EventKind, Mode, SimResult, simulate};

/// Measured forces (N) of the sliding samples after 0.5 s and before the end of the stage
/// travel: the settled part of a constant-force push.
fn late_sliding_forces(r: &SimResult) -> Vec<f64> {
    let end = r
        .events
        .iter()
        .find(|e| e.kind == EventKind::TravelEnd)
        .unwrap()
        .t;
    r.samples
        .iter()
        .filter(|s| s.t > 0.5 && s.t < end && s.mode == Mode::Sliding)
        .map(|s| s.force_measured)
        .collect()
}

/// With a reachable reference and an ideal stage the z law settles the measured force on
/// F_ref while the particle keeps sliding: after the transient the force stays within 1 nN.
#[test]
fn constant_force_settles_on_a_reachable_reference() {
    let setup = ideal_force_push(&[
        "simulation.force_reference=50e-9",
        "simulation.force_reference_rule=explicit",
    ]);
    let r = simulate(&setup).unwrap();
    assert_eq!(r.summary.outcome, "completed");
    let late = late_sliding_forces(&r);
    assert!(late.len() > 400, "{} late sliding samples", late.len());
    let (lo, hi) = late
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &f| (a.min(f), b.max(f)));
    assert!(
        hi - lo < 1e-9,
        "tracking {:.3} nN peak-to-peak",
        (hi - lo) * 1e9
    );
    assert!(
        (0.5 * (hi + lo) - 50e-9).abs() < 0.5e-9,
        "mean {:.2} nN",
        0.5 * (hi + lo) * 1e9
    );
    // the height moved: the law worked, not the constant-height push
    let z: Vec<f64> = r.samples.iter().map(|s| s.stage[2]).collect();
    assert!(z.iter().cloned().fold(f64::MAX, f64::min) < z[0] - 10e-9);
}

/// `force_reference_rule = from_trial`: F_ref is 1.2× the seed-(19) steady force of a
/// constant-height push at the pushing height, and the law settles there (ideal stage).
#[test]
fn from_trial_reference_is_reached() {
    let setup = ideal_force_push(&[]);
    let f_ref = nanopush_sim::force_reference_of(&setup);
    let lambda = nanopush_physics::pushing::tip_friction_ratio(&setup).lambda;
    let steady =
        nanopush_physics::pushing::steady_sliding(&setup, lambda, setup.push.contact_angle());
    assert!(steady.exists);
    assert!((f_ref / (1.2 * steady.measured_force) - 1.0).abs() < 1e-12);
    let r = simulate(&setup).unwrap();
    let late = late_sliding_forces(&r);
    assert!(late.len() > 100, "{} late sliding samples", late.len());
    let mean = late.iter().sum::<f64>() / late.len() as f64;
    assert!(
        (mean - f_ref).abs() < 0.5e-9,
        "mean {:.2} nN vs F_ref {:.2} nN",
        mean * 1e9,
        f_ref * 1e9
    );
}

/// The default scenario as a constant-force push on an ideal stage (no resolution, no
/// hysteresis), with the extra `KEY=VALUE` settings applied in order.
fn ideal_force_push(extra: &[&str]) -> nanopush_physics::params::Setup {
    let mut b = ScenarioBuilder::new();
    for kv in [
        "simulation.strategy=force",
        "stage.resolution=0",
        "stage.hysteresis_ratio=0",
    ]
    .iter()
    .chain(extra)
    {
        b = b.set(kv).unwrap();
    }
    b.build().unwrap()
}
