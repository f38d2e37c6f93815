//! Accuracy contract (MODEL.md §7.3) and bad-input behaviour of the simulator.

use nanopush_scenario::ScenarioBuilder;
use nanopush_sim::{EventKind, SimResult, simulate};

fn run(sets: &[&str]) -> SimResult {
    let mut b = ScenarioBuilder::new();
    for s in sets {
        b = b.set(s).unwrap();
    }
    simulate(&b.build().unwrap()).unwrap()
}

fn first(r: &SimResult, kind: EventKind) -> Option<f64> {
    r.events.iter().find(|e| e.kind == kind).map(|e| e.travel)
}

fn assert_close(what: &str, a: f64, b: f64, rel: f64, floor: f64) {
    assert!(
        (a - b).abs() <= rel * a.abs().max(b.abs()) + floor,
        "{what}: {a:e} vs {b:e}"
    );
}

/// Tightening every tolerance 10× (Newton, event location, dynamic integration and the
/// largest base step) changes the reported outputs by at most 0.1 % (floors 1 pm, 1 pN).
#[test]
fn tolerance_convergence_default_and_stick_slip() {
    for extra in [
        &[][..],
        &["friction.transition=step", "stage.resolution=0"][..],
    ] {
        let mut a_sets = vec!["simulation.tolerance=1e-9", "simulation.max_step=1e-9"];
        let mut b_sets = vec!["simulation.tolerance=1e-10", "simulation.max_step=1e-10"];
        a_sets.extend_from_slice(extra);
        b_sets.extend_from_slice(extra);
        let (a, b) = (run(&a_sets), run(&b_sets));
        for kind in [EventKind::Contact, EventKind::Shearing] {
            let (x, y) = (first(&a, kind).unwrap(), first(&b, kind).unwrap());
            assert_close(&format!("{kind:?} travel"), x, y, 1e-3, 1e-12);
        }
        assert_close(
            "peak force",
            a.summary.peak_force,
            b.summary.peak_force,
            1e-3,
            1e-12,
        );
        assert_close(
            "final particle position",
            a.summary.particle_displacement,
            b.summary.particle_displacement,
            1e-3,
            1e-12,
        );
    }
}

#[test]
fn outputs_are_finite_and_reproducible_from_the_seed() {
    let sets = [
        "stage.force_noise=0.3e-9",
        "stage.position_noise=1e-9",
        "simulation.seed=7",
    ];
    let (a, b) = (run(&sets), run(&sets));
    assert_eq!(a, b, "same seed, same run");
    let c = run(&[
        "stage.force_noise=0.3e-9",
        "stage.position_noise=1e-9",
        "simulation.seed=8",
    ]);
    assert_ne!(a.samples, c.samples, "another seed, another noise");
    for s in &a.samples {
        let values = [s.t, s.force_measured, s.normal_force_tp, s.friction_ps]
            .into_iter()
            .chain(s.stage)
            .chain(s.tip)
            .chain(s.particle);
        assert!(values.into_iter().all(f64::is_finite), "{s:?}");
    }
}

/// A tip above the particle never touches it: a well-defined 'no contact' result.
#[test]
fn tip_passing_above_gives_no_contact() {
    let r = run(&["push.geometry=fixed_height", "push.height=600e-9"]);
    assert_eq!(r.summary.outcome, "no_contact");
    assert!(!r.summary.contact);
    assert_eq!(r.summary.particle_displacement, 0.0);
    assert!(r.samples.iter().all(|s| s.force_measured == 0.0));
}

/// A start point outside the stage range is refused with the range in the message.
#[test]
fn start_outside_the_stage_range_is_an_error() {
    let setup = ScenarioBuilder::new()
        .set("stage.range_min=0")
        .unwrap()
        .set("stage.range_max=0.5e-6")
        .unwrap()
        .set("sample.stage_height=0")
        .unwrap()
        .build()
        .unwrap();
    let err = simulate(&setup).unwrap_err().to_string();
    assert!(err.contains("outside the stage range"), "{err}");
}

/// Work snapshot (MODEL.md §7.3 item 4): the solver statistics of a push, so a change that
/// doubles the work shows up in review (BENCHMARKS.md). The heaviest case is the quantised
/// stage with backlash and instant healing, whose move–hold jerks re-stick the particle at
/// every 10 nm step: with the Jacobian kept between solves (Broyden quasi-Newton iterations of
/// one residual each, converged to rounding, while the tip sticks) 4 624 solves, 28 103
/// iterations, 41 992 residuals, 204 events, no dynamic phase. The default stage (noise-floor
/// resolution, Prandtl–Ishlinskii hysteresis, ageing) slides smoothly: 1 583 solves, 11 134
/// iterations, 14 334 residuals, 8 events.
#[test]
fn default_push_work_snapshot() {
    let r = run(&[
        "stage.resolution_model=quantised",
        "stage.hysteresis_model=play",
        "friction.healing=instant",
    ]);
    let st = r.stats;
    assert!((3_000..=7_000).contains(&st.equilibrium_solves), "{st:?}");
    assert!(st.newton_iterations <= 8 * st.equilibrium_solves, "{st:?}");
    assert!(
        st.residual_evaluations <= 12 * st.equilibrium_solves,
        "{st:?}"
    );
    assert!((150..=260).contains(&st.events), "{st:?}");
    assert_eq!(st.dynamic_phases, 0, "{st:?}");
    let default = run(&[]).stats;
    assert!(
        (1_000..=2_500).contains(&default.equilibrium_solves) && default.events <= 16,
        "{default:?}"
    );
    assert!(
        default.residual_evaluations <= 12 * default.equilibrium_solves,
        "{default:?}"
    );
    let ideal = run(&["stage.resolution=0", "stage.hysteresis_ratio=0"]).stats;
    assert!(
        ideal.equilibrium_solves <= 1_500 && ideal.events <= 8,
        "{ideal:?}"
    );
}
