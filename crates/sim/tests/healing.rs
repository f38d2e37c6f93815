//! Static-friction healing of a re-stuck particle (`friction.healing`, MODEL.md §2.8): the
//! substrate shear threshold after a brief stop of a sliding particle, against the closed
//! form μ_s + (μ_s′ − μ_s)·(1 − w₀·exp(−t/τ_h)).

use nanopush_physics::friction::{healed, static_coefficient};
use nanopush_physics::params::FrictionHealing;
use nanopush_scenario::ScenarioBuilder;
use nanopush_sim::{ContactSession, EventKind};

/// Pushes the default particle 300 nm at 1 µm/s (it slides far past D_c, so the contact is
/// fully weakened, w₀ = 1), backs the base off 3 nm (the particle re-sticks), holds it for
/// `hold` s and pushes on. Returns (t_restick, t_shear, F_p,y/N_s at the second shearing).
fn stop_and_go(healing: &str, healing_time: f64, hold: f64) -> (f64, f64, f64) {
    stop_and_go_in("planar", healing, healing_time, hold)
}

/// [`stop_and_go`] in `simulation.model = model`.
fn stop_and_go_in(model: &str, healing: &str, healing_time: f64, hold: f64) -> (f64, f64, f64) {
    let setup = ScenarioBuilder::new()
        .set(&format!("simulation.model=\"{model}\""))
        .unwrap()
        .set(&format!("friction.healing=\"{healing}\""))
        .unwrap()
        .set(&format!("friction.healing_time={healing_time}"))
        .unwrap()
        .build()
        .unwrap();
    let z_b = nanopush_physics::pushing::pushing_height(&setup);
    let p = [2e-6, 2e-6];
    let start = setup.particle.radius + setup.tip.radius + 50e-9;
    let base = |u: f64| [p[0], p[1] - start + u, z_b];
    let mut session = ContactSession::new(&setup, p, base(0.0), 0.0).unwrap();
    let (step, dt) = (1e-9, 1e-3);
    let mut t = 0.0;
    let mut u = 0.0;
    let go = |session: &mut ContactSession, du: f64, n: usize, t: &mut f64, u: &mut f64| {
        for _ in 0..n {
            *u += du;
            *t += dt;
            session.advance(base(*u), *t);
        }
    };
    go(&mut session, step, 350, &mut t, &mut u);
    go(&mut session, -step, 3, &mut t, &mut u);
    go(
        &mut session,
        0.0,
        (hold / dt).round() as usize,
        &mut t,
        &mut u,
    );
    go(&mut session, step, 60, &mut t, &mut u);
    let events = session.take_events();
    let first_shear = events
        .iter()
        .position(|e| e.kind == EventKind::Shearing)
        .expect("the particle shears");
    let restick = events[first_shear..]
        .iter()
        .find(|e| e.kind == EventKind::Restick)
        .expect("the particle re-sticks when the base backs off");
    let shear = events
        .iter()
        .find(|e| e.kind == EventKind::Shearing && e.t > restick.t)
        .expect("the particle shears again");
    (
        restick.t,
        shear.t,
        shear.push_force / shear.substrate_normal,
    )
}

#[test]
fn instant_healing_restores_the_static_coefficient() {
    let (_, _, mu) = stop_and_go("instant", 1.0, 0.1);
    assert!((mu - 0.4).abs() < 1e-4, "μ at the second shearing {mu}");
}

/// With ageing, the shear threshold after a stick of t is the closed form with w₀ = 1; for a
/// stop much shorter than τ_h it is close to the kinetic μ_s, and it approaches μ_s′ for a
/// stop much longer.
#[test]
fn ageing_heals_the_threshold_exponentially_with_the_stick_time() {
    for (tau, hold) in [(1.0, 0.0), (1.0, 0.5), (0.2, 0.5), (0.05, 1.0)] {
        let (t_stick, t_shear, mu) = stop_and_go("aging", tau, hold);
        let w = healed(FrictionHealing::Aging, 1.0, t_shear - t_stick, tau);
        let expected = static_coefficient(0.3, 0.4, w);
        assert!(
            (mu - expected).abs() < 1e-4,
            "τ_h {tau} s, stick {:.4} s: μ {mu} vs closed form {expected}",
            t_shear - t_stick
        );
    }
    let (_, _, brief) = stop_and_go("aging", 1.0, 0.0);
    assert!(brief < 0.31, "a millisecond stop barely heals: μ {brief}");
    let (_, _, long) = stop_and_go("aging", 0.05, 1.0);
    assert!(long > 0.399, "a stop of 20 τ_h heals fully: μ {long}");
}

/// The spatial model heals its substrate contact by the same law (a centred push).
#[test]
fn the_spatial_model_heals_by_the_same_law() {
    for (healing, tau, hold) in [
        ("instant", 1.0, 0.1),
        ("aging", 1.0, 0.0),
        ("aging", 0.2, 0.5),
    ] {
        let (t_stick, t_shear, mu) = stop_and_go_in("spatial", healing, tau, hold);
        let w = match healing {
            "instant" => 0.0,
            _ => healed(FrictionHealing::Aging, 1.0, t_shear - t_stick, tau),
        };
        let expected = static_coefficient(0.3, 0.4, w);
        assert!(
            (mu - expected).abs() < 1e-4,
            "{healing}, τ_h {tau} s: μ {mu} vs closed form {expected}"
        );
    }
}
