//! The whole pushing task on the simulated AFM: the controllers (which know only the
//! `Instrument` trait) push a particle of the simulated sample, and the simulator's ground truth
//! says where it really went.

use nanopush_controller::task::{Outcome, ParticleSelector};
use nanopush_physics::params::{Setup, Strategy};
use nanopush_simafm::harness::{TaskSpec, run_simulated_task};

fn push(
    setup: &Setup,
    strategy: Strategy,
    distance: [f64; 2],
) -> nanopush_simafm::harness::SimTask {
    let p = &setup.sample.particles[0];
    let spec = TaskSpec {
        particle: ParticleSelector::Position([p.x, p.y]),
        target: [p.x + distance[0], p.y + distance[1]],
        strategy,
    };
    run_simulated_task(setup, &spec, 11).expect("task runs")
}

/// Controller I on the default scenario: the particle really ends within the seed's 30 nm of
/// the target, the image agrees with the truth, and the force stays far below F_max.
#[test]
fn constant_height_task_reaches_the_target() {
    let setup = nanopush_scenario::defaults();
    let task = push(&setup, Strategy::Height, [0.0, 0.87e-6]);
    let r = &task.report;
    assert_eq!(r.outcome, Outcome::Success, "{:?}", r.attempts);
    assert!(
        task.true_error_m < 30e-9,
        "true error {:e} m",
        task.true_error_m
    );
    assert!((r.final_error_m - task.true_error_m).abs() < 20e-9);
    assert!(r.max_normal_force_n < setup.controller.max_force);
    assert!(r.instrument_time_s > 100.0, "three 50 s images at least");
    // the controller's predictive display (model + stage + force) against the simulator's truth
    let (pred, sigma) = r
        .attempts
        .last()
        .and_then(|a| a.push)
        .and_then(|p| p.predicted_particle_m)
        .expect("controller I with the model predicts the particle");
    let truth = task.true_final_m.expect("on the substrate");
    let miss = (pred[0] - truth[0]).hypot(pred[1] - truth[1]);
    eprintln!(
        "predicted display error {:.2} nm (1σ {:.2} nm)",
        miss * 1e9,
        sigma * 1e9
    );
    assert!(miss < 10e-9, "predictive display off by {miss:e} m");
}

/// A glued particle (static friction far beyond what the force limit can overcome) does not
/// move; the task ends `Stuck` and the force never passes F_max by more than one step's rise.
#[test]
fn glued_particle_is_reported_stuck() {
    let mut setup = nanopush_scenario::defaults();
    setup.friction.particle_substrate_static = 50.0;
    setup.friction.particle_substrate_kinetic = 50.0;
    let task = push(&setup, Strategy::Height, [0.0, 0.87e-6]);
    assert_eq!(
        task.report.outcome,
        Outcome::Stuck,
        "{:?}",
        task.report.attempts
    );
    let p0 = &setup.sample.particles[0];
    let fin = task.true_final_m.expect("still on the substrate");
    assert!(
        (fin[0] - p0.x).hypot(fin[1] - p0.y) < 5e-9,
        "moved to {fin:?}"
    );
    assert!(task.report.max_normal_force_n < 1.2 * setup.controller.max_force);
}

/// Records what a task tells its observer.
#[derive(Default)]
struct Recorder {
    starts: Vec<nanopush_controller::PushStart>,
    ticks: Vec<Vec<nanopush_controller::PushTick>>,
    ends: usize,
}

impl nanopush_controller::TaskObserver for Recorder {
    fn push_started(&mut self, start: &nanopush_controller::PushStart) {
        self.starts.push(*start);
        self.ticks.push(Vec::new());
    }
    fn push_tick(&mut self, tick: &nanopush_controller::PushTick) {
        if let Some(t) = self.ticks.last_mut() {
            t.push(*tick);
        }
    }
    fn push_ended(&mut self, _report: &nanopush_controller::PushReport) {
        self.ends += 1;
    }
}

/// A display watching the task sees every control tick of every push as the controller saw
/// it, the online landmarks and the predictive display as they happen, and changes nothing:
/// the report is the unobserved task's to the last sample.
#[test]
fn an_observer_sees_every_push_tick_and_changes_nothing() {
    use nanopush_analysis::EventKind;
    let setup = nanopush_scenario::defaults();
    let plain = push(&setup, Strategy::Height, [0.0, 0.87e-6]);
    let p = &setup.sample.particles[0];
    let spec = TaskSpec {
        particle: ParticleSelector::Position([p.x, p.y]),
        target: [p.x, p.y + 0.87e-6],
        strategy: Strategy::Height,
    };
    let mut rec = Recorder::default();
    let watched = nanopush_simafm::harness::SimSession::new(&setup, 11, None)
        .unwrap()
        .run_observed(&spec, None, |afm| Box::new(afm), &mut rec)
        .unwrap();
    assert_eq!(watched.report, plain.report, "an observer changed the task");
    let r = &watched.report;
    let pushes: Vec<_> = r.attempts.iter().filter_map(|a| a.push).collect();
    assert_eq!(rec.starts.len(), pushes.len());
    assert_eq!(rec.ends, pushes.len());
    for ((start, ticks), push) in rec.starts.iter().zip(&rec.ticks).zip(&pushes) {
        assert_eq!(start.contact_m, push.b_m);
        let (a, b) = push.samples;
        assert_eq!(ticks.len(), b - a, "one tick per push sample");
        for (tick, sample) in ticks.iter().zip(&r.trace[a..b]) {
            assert_eq!(tick.force_n, sample.force_n);
            assert_eq!(tick.stage_m, sample.stage_m);
        }
        // the online detector confirmed the contact the contact search stopped at
        let kinds: Vec<EventKind> = ticks
            .iter()
            .filter_map(|t| t.detection)
            .map(|d| d.kind)
            .collect();
        assert!(kinds.contains(&EventKind::Contact), "{kinds:?}");
        // the last live estimate of a completed push is the report's
        if push.end == nanopush_controller::PushEnd::Completed {
            let last = ticks.last().and_then(|t| t.particle_estimate_m);
            assert_eq!(last, push.predicted_particle_m);
        }
    }
    // the first push slides the particle: the detector found E on the way
    let kinds: Vec<EventKind> = rec.ticks[0]
        .iter()
        .filter_map(|t| t.detection)
        .map(|d| d.kind)
        .collect();
    assert!(kinds.contains(&EventKind::Shearing), "{kinds:?}");
}

/// `controller.locate = "lines"` on the tapping-mode simulator: a task that knows its particle
/// finds it and verifies every push with local scans of 8 lines (5.1 s each) instead of 50 s
/// images, ends where the image-verified task ends (within the seed's tolerance, by the
/// simulator's truth), and the located centres agree with the truth.
#[test]
fn a_task_that_locates_by_lines_pushes_as_the_image_task_does_in_a_fraction_of_the_time() {
    use nanopush_physics::params::Locate;
    let image = nanopush_scenario::defaults();
    let mut lines = image.clone();
    lines.controller.locate = Locate::Lines;
    let p = &image.sample.particles[0];
    let spec = TaskSpec {
        particle: ParticleSelector::Near {
            position_m: [p.x, p.y],
            height_m: 2.0 * p.radius,
        },
        target: [p.x, p.y + 0.87e-6],
        strategy: Strategy::Height,
    };
    let by_image = run_simulated_task(&image, &spec, 11).expect("task runs");
    let by_lines = run_simulated_task(&lines, &spec, 11).expect("task runs");
    for t in [&by_image, &by_lines] {
        assert_eq!(
            t.report.outcome,
            Outcome::Success,
            "{:?}",
            t.report.attempts
        );
        assert!(t.true_error_m < 30e-9, "true error {:e} m", t.true_error_m);
    }
    let (ri, rl) = (&by_image.report, &by_lines.report);
    assert_eq!(
        (ri.looks.line_scans, ri.looks.images),
        (0, ri.attempts.len() as u32 + 1)
    );
    // one look before the first push and one after each push, every one decided by the lines
    assert_eq!(rl.looks.images, 0, "{:?}", rl.looks);
    assert_eq!(rl.looks.undecided_line_scans, 0);
    assert_eq!(rl.looks.line_scans, rl.attempts.len() as u32 + 1);
    let (fx, fy) = (rl.final_scan.map.xres, rl.final_scan.map.yres);
    assert_eq!((fx, fy), (32, 8), "the verification is the local scan");
    // each look saves 2·(50² − 32·8)·10 ms = 44.9 s of scanning
    let saved = ri.instrument_time_s - rl.instrument_time_s;
    let looks = f64::from(rl.looks.line_scans);
    eprintln!(
        "instrument time: image {:.1} s, lines {:.1} s over {} looks",
        ri.instrument_time_s, rl.instrument_time_s, rl.looks.line_scans
    );
    assert!(saved > 0.8 * 44.9 * looks, "saved {saved:.1} s");
    // the last local scan's centre against where the particle really is
    let located = rl.final_particle_m.expect("located");
    let truth = by_lines.true_final_m.expect("on the substrate");
    let off = (located[0] - truth[0]).hypot(located[1] - truth[1]);
    eprintln!("located {:.2} nm from the truth", off * 1e9);
    assert!(off < 10e-9, "located {off:e} m from the truth");
}

/// A particle farther from where the caller expects it than the local scan reaches: the
/// lines cannot decide, the task takes its image and goes on.
#[test]
fn a_local_scan_that_misses_the_particle_falls_back_to_the_image() {
    use nanopush_physics::params::Locate;
    let mut setup = nanopush_scenario::defaults();
    setup.controller.locate = Locate::Lines;
    let p = &setup.sample.particles[0];
    let spec = TaskSpec {
        // 450 nm off along the lines: the cap reaches the end of the 1 µm lines
        particle: ParticleSelector::Near {
            position_m: [p.x - 450e-9, p.y],
            height_m: 2.0 * p.radius,
        },
        target: [p.x, p.y + 0.87e-6],
        strategy: Strategy::Height,
    };
    let task = run_simulated_task(&setup, &spec, 11).expect("task runs");
    let r = &task.report;
    assert_eq!(r.outcome, Outcome::Success, "{:?}", r.attempts);
    assert!(
        r.looks.undecided_line_scans >= 1 && r.looks.images >= 1,
        "{:?}",
        r.looks
    );
    assert_eq!((r.initial_scan.map.xres, r.initial_scan.map.yres), (50, 50));
    assert!(task.true_error_m < 30e-9);
}
