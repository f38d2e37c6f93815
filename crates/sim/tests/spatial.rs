//! The spatial model (MODEL.md §6.4 "Spin about the vertical axis", §6.6 guards 1 and 8).

use nanopush_scenario::ScenarioBuilder;
use nanopush_sim::{ContactSession, EventKind, Mode, SimResult, simulate};

/// An ideal stage (no resolution steps, no hysteresis), so the push is smooth.
const IDEAL: [&str; 2] = ["stage.resolution=0", "stage.hysteresis_ratio=0"];

fn run(sets: &[&str]) -> SimResult {
    let mut b = ScenarioBuilder::new();
    for s in IDEAL.iter().chain(sets) {
        b = b.set(s).unwrap();
    }
    simulate(&b.build().unwrap()).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

/// The stage centre, where `simulate` puts the particle (x and y), m.
fn centre(r: &SimResult) -> f64 {
    r.samples[0].particle[0]
}

/// A frictionless tip pushing through the centre: no torque and no sideways force, so the
/// spatial model keeps x and the yaw at exactly their start values and reproduces the planar
/// model (normal force, push force, contact angle within 0.1 %) sample by sample.
#[test]
fn frictionless_centred_push_has_no_drift_no_yaw_and_matches_planar() {
    let tip = ["friction.tip_particle=0", "friction.tip_particle_static=0"];
    let planar = run(&[tip[0], tip[1], "simulation.model=planar"]);
    let spatial = run(&[tip[0], tip[1], "simulation.model=spatial"]);
    let x0 = centre(&spatial);
    for s in &spatial.samples {
        assert!((s.particle[0] - x0).abs() <= 1e-12, "x drift {s:?}");
        assert!((s.tip[0] - x0).abs() <= 1e-12, "tip x drift {s:?}");
        assert!(s.particle_yaw.abs() <= 1e-12, "yaw {s:?}");
    }
    assert_eq!(planar.samples.len(), spatial.samples.len());
    let mut compared = 0;
    for (p, s) in planar.samples.iter().zip(&spatial.samples) {
        if p.mode != Mode::Sliding || s.mode != Mode::Sliding {
            continue;
        }
        assert!(
            rel(p.normal_force_tp, s.normal_force_tp) < 1e-3,
            "{p:?}\n{s:?}"
        );
        assert!(rel(p.push_force, s.push_force) < 1e-3, "{p:?}\n{s:?}");
        assert!(rel(p.contact_angle, s.contact_angle) < 1e-3, "{p:?}\n{s:?}");
        compared += 1;
    }
    assert!(compared > 500, "only {compared} sliding samples compared");
    assert!(
        (planar.summary.particle_displacement - spatial.summary.particle_displacement).abs()
            < 1e-12
    );
}

/// Off-centre push (e_off = 0.3·R to the right): the sideways normal component drives the
/// particle off the push line away from the tip (−x), the tip friction torque beats the pivot
/// torque so the particle spins counter-clockwise (ψ > 0), and the push ends in contact loss.
#[test]
fn off_centre_push_drifts_spins_and_loses_contact() {
    let r = run(&[
        "simulation.model=spatial",
        "simulation.lateral_offset=75e-9",
    ]);
    let x0 = centre(&r);
    let end = r.samples.last().unwrap();
    assert!(
        end.particle[0] - x0 < -50e-9,
        "drift {:e} m",
        end.particle[0] - x0
    );
    assert!(end.particle_yaw > 0.5, "yaw {} rad", end.particle_yaw);
    assert_eq!(r.summary.outcome, "contact_lost");
    assert!(r.samples.iter().any(|s| s.mode == Mode::Spinning));
    let kinds: Vec<_> = r.events.iter().map(|e| e.kind).collect();
    let spin = kinds.iter().position(|k| *k == EventKind::SpinStart);
    let loss = kinds.iter().position(|k| *k == EventKind::ContactLoss);
    assert!(
        matches!((spin, loss), (Some(a), Some(b)) if a < b),
        "{kinds:?}"
    );
    // the yaw grows monotonically while spinning
    let spinning: Vec<_> = r
        .samples
        .iter()
        .filter(|s| s.mode == Mode::Spinning)
        .collect();
    assert!(
        spinning
            .windows(2)
            .all(|w| w[1].particle_yaw >= w[0].particle_yaw)
    );
}

/// Mirror symmetry: offset → −offset mirrors x about the push line through the centre and the
/// yaw, and leaves y, z and the forces unchanged.
#[test]
fn mirrored_offset_mirrors_x_and_yaw() {
    let a = run(&[
        "simulation.model=spatial",
        "simulation.lateral_offset=60e-9",
    ]);
    let b = run(&[
        "simulation.model=spatial",
        "simulation.lateral_offset=-60e-9",
    ]);
    let x0 = centre(&a);
    assert_eq!(a.samples.len(), b.samples.len());
    let ka: Vec<_> = a.events.iter().map(|e| e.kind).collect();
    let kb: Vec<_> = b.events.iter().map(|e| e.kind).collect();
    assert_eq!(ka, kb);
    for (p, q) in a.samples.iter().zip(&b.samples) {
        assert_eq!(p.mode, q.mode);
        assert!(
            ((p.particle[0] - x0) + (q.particle[0] - x0)).abs() < 1e-12,
            "{p:?}\n{q:?}"
        );
        assert!(
            ((p.tip[0] - x0) + (q.tip[0] - x0)).abs() < 1e-12,
            "{p:?}\n{q:?}"
        );
        assert!((p.particle[1] - q.particle[1]).abs() < 1e-12);
        assert!((p.tip[2] - q.tip[2]).abs() < 1e-12);
        assert!(
            (p.particle_yaw + q.particle_yaw).abs() < 1e-9,
            "{p:?}\n{q:?}"
        );
        assert!(
            (p.force_measured - q.force_measured).abs() < 1e-6 * p.force_measured.abs() + 1e-15
        );
    }
    assert!(a.samples.iter().any(|s| s.particle_yaw.abs() > 0.1));
}

/// Pushes 75 nm off-centre with a session along a straight path in steps of `step` (m) at
/// tolerance `tol`; returns the base travel at contact loss (m) and the contact forces there.
fn loss(step: f64, tol: f64) -> (f64, nanopush_sim::ContactForces) {
    let setup = ScenarioBuilder::new()
        .set("simulation.model=spatial")
        .unwrap()
        .set(&format!("simulation.tolerance={tol:e}"))
        .unwrap()
        .build()
        .unwrap();
    let z_b = nanopush_physics::pushing::pushing_height(&setup);
    let start = -(setup.particle.radius + setup.tip.radius) - 50e-9;
    let base = |u: f64| [75e-9, u, z_b];
    let mut s = ContactSession::new(&setup, [0.0, 0.0], base(start), 0.0).unwrap();
    let mut k = 0;
    while s.last_contact().is_none() && k < (2e-6 / step) as u64 {
        k += 1;
        s.advance(base(start + k as f64 * step), k as f64 * step / 1e-6);
    }
    let events = s.take_events();
    let d = events.iter().find(|e| e.kind == EventKind::ContactLoss);
    (
        d.expect("contact lost within 2 µm").travel,
        s.last_contact().unwrap(),
    )
}

/// Where the off-centre contact is lost. With the default adhesion the tip snaps off the side
/// of the particle (the lever–JKR equilibrium branch ends, MODEL.md §6.6 guard 1 "δ_t < δ_c")
/// before |e_off| reaches (R + r)·cosθ: the loss state keeps N_t > 0 and |e_off| below the
/// geometric limit, and the located point converges within the MODEL.md §7.3 contract:
/// halving the path step and tightening the tolerance 10× move it by less than 0.1 % (the
/// sliding direction is integrated by implicit Euler along the path, first order in the step).
#[test]
fn off_centre_contact_loss_is_located_at_the_end_of_the_branch() {
    let (d1, c) = loss(1e-9, 1e-9);
    let (d2, _) = loss(0.5e-9, 1e-10);
    println!("loss at travel {d1:e} / {d2:e} m: {c:?}");
    assert!((d1 - d2).abs() < 1e-3 * d1.abs(), "{d1:e} vs {d2:e}");
    assert!(c.tip_normal > 0.0, "{c:?}");
    assert!(c.lateral_offset.abs() < c.loss_offset, "{c:?}");
    assert!(c.lateral_offset.abs() > 0.9 * c.loss_offset, "{c:?}");
}

/// Options the spatial model does not implement are refused with the key and what is allowed.
#[test]
fn unsupported_spatial_options_are_errors() {
    for (set, key) in [
        ("friction.transition=step", "friction.transition"),
        ("push.rolling=on", "push.rolling"),
    ] {
        let setup = ScenarioBuilder::new()
            .set("simulation.model=spatial")
            .unwrap()
            .set(set)
            .unwrap()
            .build()
            .unwrap();
        let err = simulate(&setup).unwrap_err().to_string();
        assert!(err.contains(key) && err.contains("allowed"), "{err}");
    }
}

/// The planar model pushes through the particle centre, so it refuses a non-zero
/// `simulation.lateral_offset` instead of dropping it: the error names the key, the value and
/// the spatial model; zero is accepted, and the spatial model accepts the offset.
#[test]
fn planar_model_refuses_a_lateral_offset() {
    let build = |sets: &[&str]| {
        sets.iter()
            .try_fold(ScenarioBuilder::new(), |b, s| b.set(s))
            .and_then(ScenarioBuilder::build)
    };
    let err = build(&["simulation.model=planar", "simulation.lateral_offset=50e-9"])
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    for needle in [
        "simulation.lateral_offset",
        "5e-8",
        "simulation.model = \"spatial\"",
    ] {
        assert!(err.contains(needle), "{needle:?} missing from {err:?}");
    }
    assert!(build(&["simulation.model=planar", "simulation.lateral_offset=0"]).is_ok());
    assert!(
        build(&[
            "simulation.model=spatial",
            "simulation.lateral_offset=50e-9"
        ])
        .is_ok()
    );
}
