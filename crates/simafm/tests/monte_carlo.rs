//! CI-sized Monte Carlo of the whole task with the realistic imperfections of MODEL.md §12.2
//! (`scenarios/realistic.toml`): 20 seeded trials per strategy on the 242 nm particle pushed
//! 0.87 µm, the ground truth of the simulator as the reference. The floors are what these 20
//! trials achieve (with `friction.healing = aging` and the scenario's 7.1 N/m lever:
//! 100 % success, force tracking at most 4.2 nN p-p; 21 nN with instant healing and the
//! 16.9 N/m lever) with a margin, so a regression of the controller or the stage, friction or
//! lever model fails the test: success ≥ 90 %, median ≤ 12 nm (the goal is 10 nm over
//! 200 trials), largest error ≤ 25 nm (inside the seed's 30 nm), and controller II's tracking
//! ≤ 6 nN (the goal is 5 nN; the 16.9 N/m lever gives 7.3 nN, instant healing 21 nN,
//! a z law on the steady-sliding gain ran away to 125 nN). The goals are
//! measured over 200 trials by `nanopush push --trials 200` and recorded in BENCHMARKS.md.

use nanopush_controller::task::ParticleSelector;
use nanopush_physics::params::{Setup, Strategy};
use nanopush_simafm::harness::TaskSpec;
use nanopush_simafm::monte_carlo::{McSummary, MonteCarlo, TrialRow, summarise};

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

/// The rows of the trials (two worker threads) and the summary `nanopush push --trials`
/// reports for them.
fn run(setup: &Setup, strategy: Strategy) -> (Vec<TrialRow>, McSummary) {
    let p = &setup.sample.particles[0];
    let spec = TaskSpec {
        particle: ParticleSelector::Position([p.x, p.y]),
        target: [p.x, p.y + 0.87e-6],
        strategy,
    };
    let mc = MonteCarlo::new(setup, spec, 2026, 100e-9).expect("lookup");
    let one = |i: u64| mc.trial_row(i).0;
    let rows = std::thread::scope(|sc| {
        let odd = sc.spawn(|| (1..TRIALS).step_by(2).map(one).collect::<Vec<_>>());
        let mut all: Vec<_> = (0..TRIALS).step_by(2).map(one).collect();
        all.extend(odd.join().expect("worker"));
        all
    });
    let summary = summarise(&rows, strategy);
    (rows, summary)
}

fn check(strategy: Strategy, min_success: f64, max_median: f64, max_error: f64) {
    let (rows, s) = run(&realistic(), strategy);
    eprintln!("{strategy:?}: {s:?}");
    // a lost particle makes the reported statistics infinite (None): the floors then fail
    assert!(
        s.success_rate >= min_success,
        "success rate {}",
        s.success_rate
    );
    let median = s.true_error_median_m.expect("median true error finite");
    assert!(median <= max_median, "median true error {median:e} m");
    let worst = s.true_error_max_m.expect("no lost trial");
    assert!(worst <= max_error, "largest true error {worst:e} m");
    assert_eq!(s.lost_trials, 0);
    if strategy == Strategy::Force {
        let pp = s
            .force_tracking_pp_max_n
            .expect("controller II reports tracking");
        assert!(pp > 0.0 && pp <= 6e-9, "force tracking {pp:e} N p-p");
    } else {
        assert_eq!(
            s.force_tracking_trials, 0,
            "controller I reports no tracking"
        );
        assert!(rows.iter().all(|r| r.force_tracking_pp_n.is_none()));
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
