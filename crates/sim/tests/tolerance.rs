//! Event handling at tight solver tolerances (MODEL.md §6.6, §7.3) and the location of a
//! roll onset inside a step.

use nanopush_scenario::ScenarioBuilder;
use nanopush_sim::{EventKind, SimResult, simulate};

fn run(sets: &[&str]) -> SimResult {
    let mut b = ScenarioBuilder::new();
    for s in sets {
        b = b.set(s).unwrap();
    }
    simulate(&b.build().unwrap()).unwrap()
}

fn count(r: &SimResult, kind: EventKind) -> usize {
    r.events.iter().filter(|e| e.kind == kind).count()
}

/// From `simulation.tolerance` = 1e-8 down to 1e-12 the default push keeps its outcome, its
/// 100 shearing/re-stick cycles and its final particle position to 0.1 % of the default
/// tolerance's, without contact-loss events and with a bounded amount of solver work (the
/// Newton step test is floored at the rounding of the unknowns, so a tolerance below the
/// positions' ulps cannot make a solve fail and the contact chatter between loss and touch).
#[test]
fn tight_tolerances_converge_without_event_storms() {
    let reference = run(&[]);
    assert_eq!(reference.summary.outcome, "completed");
    let x_ref = reference.summary.particle_displacement;
    for tol in ["1e-8", "1e-10", "1e-11", "1e-12"] {
        let r = run(&[&format!("simulation.tolerance={tol}")]);
        assert_eq!(
            r.summary.outcome, reference.summary.outcome,
            "tolerance {tol}"
        );
        let x = r.summary.particle_displacement;
        assert!(
            (x - x_ref).abs() <= 1e-3 * x_ref.abs(),
            "tolerance {tol}: {x:e} m vs {x_ref:e} m"
        );
        assert_eq!(count(&r, EventKind::Contact), 1, "tolerance {tol}");
        assert_eq!(count(&r, EventKind::ContactLoss), 0, "tolerance {tol}");
        for kind in [EventKind::Shearing, EventKind::Restick] {
            assert_eq!(
                count(&r, kind),
                count(&reference, kind),
                "tolerance {tol}: {kind:?}"
            );
        }
        let (st, st_ref) = (r.stats, reference.stats);
        assert!(st.events <= st_ref.events + 10, "tolerance {tol}: {st:?}");
        assert!(
            st.equilibrium_solves <= 3 * st_ref.equilibrium_solves,
            "tolerance {tol}: {st:?} vs {st_ref:?}"
        );
        assert!(
            st.residual_evaluations <= 6 * st_ref.residual_evaluations,
            "tolerance {tol}: {st:?} vs {st_ref:?}"
        );
    }
}

/// A roll onset inside a long step is located like the other guards: with 5 nm between
/// solves its travel equals that of a reference stepping every servo tick (0.1 nm) to 1 pm,
/// and its push force to 0.1 % (the tip's stick–slip history differs between the two).
/// (Left out of the bisection, it would be reported at the end of the step that crossed it,
/// up to 5 nm late.)
#[test]
fn roll_onset_inside_a_step_is_located() {
    let rolling = [
        "stage.resolution=0",
        "stage.hysteresis_ratio=0",
        "push.rolling=on",
        "friction.rolling_arm=1e-9",
        "friction.particle_substrate_static=0.8",
        "simulation.output_interval=1e-2",
    ];
    let onset = |max_step: &str| {
        let mut sets = rolling.to_vec();
        let step = format!("simulation.max_step={max_step}");
        sets.push(&step);
        let r = run(&sets);
        let e = r
            .events
            .iter()
            .find(|e| e.kind == EventKind::RollStart)
            .copied()
            .expect("the particle rolls");
        (e, r)
    };
    let (coarse, r) = onset("5e-9");
    let (fine, reference) = onset("1e-11");
    // the coarse run really took long steps: far fewer solves than the reference
    assert!(
        3 * r.stats.equilibrium_solves < reference.stats.equilibrium_solves,
        "{:?} vs {:?}",
        r.stats,
        reference.stats
    );
    assert!(
        (coarse.travel - fine.travel).abs() < 1e-12,
        "roll onset at {:e} m (5 nm steps) vs {:e} m (0.1 nm steps)",
        coarse.travel,
        fine.travel
    );
    assert!(
        (coarse.push_force - fine.push_force).abs() < 1e-3 * fine.push_force.abs(),
        "{:e} N vs {:e} N",
        coarse.push_force,
        fine.push_force
    );
}
