//! Convergence study of the dynamic phase (`dynamic.rs`, Radau IIA): the L-stable method damps
//! the stiff lever modes in contact (periods ~0.1–0.2 µs) instead of resolving them, so the
//! slip outputs must not depend on how finely the slow slip is followed. Tightening
//! `simulation.tolerance` 100× (the dynamic phase's relative tolerance 1e-6 → 1e-8) must leave
//! the stick–slip outputs unchanged to 0.1 %.

use nanopush_scenario::ScenarioBuilder;
use nanopush_sim::{EventKind, SimResult, simulate};

fn run(tolerance: &str) -> SimResult {
    let sets = [
        "friction.transition=step",
        // the reference stick-slip: static friction back at once on each stick, and the
        // single play of the backlash stage (MODEL.md 2.8, 4.3)
        "friction.healing=instant",
        "stage.hysteresis_model=play",
        "stage.resolution=0",
        &format!("simulation.tolerance={tolerance}"),
    ];
    let mut b = ScenarioBuilder::new();
    for s in sets {
        b = b.set(s).unwrap();
    }
    simulate(&b.build().unwrap()).unwrap()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Stick–slip outputs of one push: (median force drop N, median period s, mean slip length m,
/// final particle displacement m). Medians over the slips in the middle of the travel (away
/// from the static first slip and the end of travel, where the count of slips may differ by
/// one between runs).
fn outputs(r: &SimResult) -> (f64, f64, f64, f64) {
    let shear = r.events_of(EventKind::Shearing);
    let restick = r.events_of(EventKind::Restick);
    assert!(shear.len() > 100, "{} slips", shear.len());
    let middle = &shear[10..shear.len() - 10];
    let drop = median(
        middle
            .iter()
            .filter_map(|s| {
                let after = restick.iter().find(|e| e.t > s.t)?;
                Some(s.push_force - after.push_force)
            })
            .collect(),
    );
    let period = median(middle.windows(2).map(|w| w[1].t - w[0].t).collect());
    let slip = r.summary.particle_displacement / restick.len() as f64;
    (drop, period, slip, r.summary.particle_displacement)
}

#[test]
fn stick_slip_outputs_converge_under_100x_tighter_tolerance() {
    let (a, b) = (outputs(&run("1e-9")), outputs(&run("1e-11")));
    for (what, x, y) in [
        ("force drop", a.0, b.0),
        ("period", a.1, b.1),
        ("slip length", a.2, b.2),
        ("final position", a.3, b.3),
    ] {
        assert!(x > 0.0 && y > 0.0, "{what}: {x:e}, {y:e}");
        assert!(((x - y) / y).abs() < 1e-3, "{what}: {x:e} vs {y:e}");
    }
}
