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
    // the law did it: at constant height the late force is elsewhere, and the height moved
    let mut height = setup.clone();
    height.simulation.strategy = nanopush_physics::params::Strategy::Height;
    let h = late_sliding_forces(&simulate(&height).unwrap());
    let h_mean = h.iter().sum::<f64>() / h.len() as f64;
    assert!(
        (h_mean - 50e-9).abs() > 3e-9,
        "height mode {:.2} nN",
        h_mean * 1e9
    );
    let z: Vec<f64> = r.samples.iter().map(|s| s.stage[2]).collect();
    let dz = z.iter().map(|v| (v - z[0]).abs()).fold(0.0, f64::max);
    assert!(dz > 0.1e-9, "z moved {dz:e} m");
}

/// `force_reference_rule = from_trial`: F_ref is the force of the seed's preliminary
/// constant-height push, the median F_meas of its sliding samples in the second half of the
/// travel after the shearing point (recomputed here from the height-mode trace), and the
/// constant-force push at the pushing height reaches it: its late sliding force averages
/// within 0.5 nN of F_ref (ideal stage).
#[test]
fn from_trial_reference_is_reached() {
    let setup = ideal_force_push(&[]);
    let f_ref = nanopush_sim::force_reference_of(&setup);
    let mut height = setup.clone();
    height.simulation.strategy = nanopush_physics::params::Strategy::Height;
    let trial = simulate(&height).unwrap();
    let t_shear = trial
        .events
        .iter()
        .find(|e| e.kind == EventKind::Shearing)
        .unwrap()
        .t;
    let t_half = 0.5 * (t_shear + trial.samples.last().unwrap().t);
    let mut f: Vec<f64> = trial
        .samples
        .iter()
        .filter(|s| s.t >= t_half && s.mode == Mode::Sliding)
        .map(|s| s.force_measured)
        .collect();
    assert!(f.len() > 100, "{} trial samples", f.len());
    f.sort_by(f64::total_cmp);
    assert!((f_ref / f[f.len() / 2] - 1.0).abs() < 1e-12);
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
