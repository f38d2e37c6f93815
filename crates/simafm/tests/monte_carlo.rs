//! CI-sized Monte Carlo of the whole task with the realistic imperfections of MODEL.md §12.2
//! (`scenarios/realistic.toml`): 20 seeded trials per strategy on the 242 nm particle pushed
//! 0.87 µm, the ground truth of the simulator as the reference. The floors are what these 20
//! trials achieve (session 4, with `friction.healing = aging` and the scenario's 7.1 N/m lever:
//! 100 % success, force tracking at most 4.2 nN p-p; 21 nN with instant healing and the
//! 16.9 N/m lever) with a margin, so a regression of the controller or the stage, friction or
//! lever model fails the test: success ≥ 90 %, median ≤ 12 nm (the goal is 10 nm over
//! 200 trials), largest error ≤ 25 nm (inside the seed's 30 nm), and controller II's tracking
//! ≤ 6 nN (the goal is 5 nN; the 16.9 N/m lever gives 7.3 nN, instant healing 21 nN,
//! a z law on the steady-sliding gain ran away to 125 nN). The goals are
//! measured over 200 trials by `nanopush push --trials 200` and recorded in BENCHMARKS.md.

use nanopush_controller::task::ParticleSelector;
use nanopush_imaging::scan::AmplitudeLookup;
use nanopush_physics::params::{Setup, Strategy};
use nanopush_simafm::harness::{TaskSpec, run_simulated_task_with, trial};

const TRIALS: u64 = 20;

fn realistic() -> Setup {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/realistic.toml"
    );
    let text = std::fs::read_to_string(path).expect("scenarios/realistic.toml");
    nanopush_scenario::ScenarioBuilder::new()
        .merge_toml(&text, path)
        .and_then(|b| b.build())
        .expect("valid scenario")
}

/// (success, true final error in m, force tracking p-p in N or NaN) of each trial, two
/// worker threads.
fn run(setup: &Setup, strategy: Strategy) -> Vec<(bool, f64, f64)> {
    let p = &setup.sample.particles[0];
    let spec = TaskSpec {
        particle: ParticleSelector::Position([p.x, p.y]),
        target: [p.x, p.y + 0.87e-6],
        strategy,
    };
    let lookup = AmplitudeLookup::from_setup(setup).expect("lookup");
    let one = |i: u64| {
        let (s, t, seed) = trial(setup, &spec, 2026, i, 100e-9);
        match run_simulated_task_with(&s, &t, seed, Some(&lookup)) {
            Ok(task) => (
                task.report.success,
                task.true_error_m,
                task.report.force_tracking_pp_n.unwrap_or(f64::NAN),
            ),
            Err(_) => (false, f64::INFINITY, f64::NAN),
        }
    };
    std::thread::scope(|sc| {
        let odd = sc.spawn(|| (1..TRIALS).step_by(2).map(one).collect::<Vec<_>>());
        let mut all: Vec<_> = (0..TRIALS).step_by(2).map(one).collect();
        all.extend(odd.join().expect("worker"));
        all
    })
}

fn check(strategy: Strategy, min_success: f64, max_median: f64, max_error: f64) {
    let rows = run(&realistic(), strategy);
    let success = rows.iter().filter(|r| r.0).count() as f64 / rows.len() as f64;
    // a lost particle (NaN) counts as an infinite error
    let mut err: Vec<f64> = rows
        .iter()
        .map(|r| if r.1.is_finite() { r.1 } else { f64::INFINITY })
        .collect();
    err.sort_by(f64::total_cmp);
    let median = 0.5 * (err[err.len() / 2 - 1] + err[err.len() / 2]);
    eprintln!("{strategy:?}: success {success}, median {median:e} m, errors {err:?}");
    assert!(success >= min_success, "success rate {success}");
    assert!(median <= max_median, "median true error {median:e} m");
    let worst = err[err.len() - 1];
    assert!(worst <= max_error, "largest true error {worst:e} m");
    let tracking = rows.iter().map(|r| r.2).filter(|t| t.is_finite());
    if strategy == Strategy::Force {
        let pp = tracking.fold(0.0, f64::max);
        assert!(pp > 0.0 && pp <= 6e-9, "force tracking {pp:e} N p-p");
    } else {
        assert_eq!(tracking.count(), 0, "controller I reports no tracking");
    }
}

/// Controller I: at least 90 % of the trials succeed, the median true error is at most 12 nm
/// and none is off by more than 25 nm.
#[test]
fn constant_height_monte_carlo() {
    check(Strategy::Height, 0.9, 12e-9, 25e-9);
}

/// Controller II: the same floors, and the force tracks within 30 nN peak-to-peak.
#[test]
fn constant_force_monte_carlo() {
    check(Strategy::Force, 0.9, 12e-9, 25e-9);
}
