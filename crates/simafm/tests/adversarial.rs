//! Adversarial cases of the whole pushing task on the simulated AFM: each ends in a
//! clear reported outcome without the normal force passing the safety limit F_max
//! (`controller.max_force`). The glued particle is in `task.rs`.

use nanopush_controller::push::{ContactOutcome, PushEnd};
use nanopush_controller::task::{Outcome, ParticleSelector, TaskError};
use nanopush_instrument::{Capabilities, Instrument, InstrumentError, Reading, Scan, ScanRequest};
use nanopush_physics::params::{
    ForceLawKind, ForceReference, FrictionHealing, HysteresisModel, ResolutionModel, Setup,
    Strategy,
};
use nanopush_simafm::SimulatedAfm;
use nanopush_simafm::harness::{
    HarnessError, SimTask, TaskSpec, run_simulated_task, run_simulated_task_through,
};

/// The default particle pushed 0.87 µm along +y.
fn spec(setup: &Setup, strategy: Strategy) -> TaskSpec {
    let p = &setup.sample.particles[0];
    TaskSpec {
        particle: ParticleSelector::Position([p.x, p.y]),
        target: [p.x, p.y + 0.87e-6],
        strategy,
    }
}

/// Moves sample particle 0 by `shift` (m) right after the first scan: the image shows it where
/// it no longer is.
struct MovedAfterImage<'a> {
    afm: &'a mut SimulatedAfm,
    shift: [f64; 2],
    scans: usize,
}

/// Adds `spike` (N) to every `every`-th force reading: isolated spikes on the signal.
struct Spiky<'a> {
    afm: &'a mut SimulatedAfm,
    spike: f64,
    every: u64,
    n: u64,
}

macro_rules! delegate_motion {
    () => {
        fn capabilities(&self) -> Capabilities {
            self.afm.capabilities()
        }
        fn now(&self) -> f64 {
            self.afm.now()
        }
        fn set_stage_target(&mut self, target: [f64; 3]) -> Result<(), InstrumentError> {
            self.afm.set_stage_target(target)
        }
    };
}

impl Instrument for MovedAfterImage<'_> {
    delegate_motion!();
    fn advance(&mut self, dt: f64) -> Result<Reading, InstrumentError> {
        self.afm.advance(dt)
    }
    fn scan(&mut self, request: &ScanRequest) -> Result<Scan, InstrumentError> {
        let scan = self.afm.scan(request)?;
        self.scans += 1;
        if self.scans == 1 {
            let p = &mut self.afm.sample_mut().particles[0].position;
            p[0] += self.shift[0];
            p[1] += self.shift[1];
        }
        Ok(scan)
    }
}

impl Instrument for Spiky<'_> {
    delegate_motion!();
    fn advance(&mut self, dt: f64) -> Result<Reading, InstrumentError> {
        let mut r = self.afm.advance(dt)?;
        self.n += 1;
        if self.n.is_multiple_of(self.every) {
            r.force += self.spike;
        }
        Ok(r)
    }
    fn scan(&mut self, request: &ScanRequest) -> Result<Scan, InstrumentError> {
        self.afm.scan(request)
    }
}

fn assert_below_limit(setup: &Setup, task: &SimTask) {
    let f_max = setup.controller.max_force;
    let true_max = task.truth.iter().map(|t| t.force).fold(0.0, f64::max);
    assert!(
        task.report.max_normal_force_n < f_max && true_max < f_max,
        "measured {:e} N, true {true_max:e} N, limit {f_max:e} N",
        task.report.max_normal_force_n
    );
}

/// The particle is 400 nm to the side of where the image shows it (more than R + r = 262 nm
/// from the push line): the contact search along the line finds nothing, the task ends
/// `NoContact`, the re-image finds the particle where it really is, and it was not moved.
#[test]
fn particle_not_where_the_image_says_ends_without_contact() {
    let setup = nanopush_scenario::defaults();
    let shift = [400e-9, 0.0];
    let task =
        run_simulated_task_through(&setup, &spec(&setup, Strategy::Height), 11, None, |afm| {
            Box::new(MovedAfterImage {
                afm,
                shift,
                scans: 0,
            })
        })
        .expect("task runs");
    let r = &task.report;
    assert_eq!(r.outcome, Outcome::NoContact, "{:?}", r.attempts);
    assert!(matches!(
        r.attempts[0].contact,
        ContactOutcome::NoContact { .. }
    ));
    let p0 = &setup.sample.particles[0];
    let moved_to = [p0.x + shift[0], p0.y + shift[1]];
    let fin = task.true_final_m.expect("on the substrate");
    assert!(
        (fin[0] - moved_to[0]).hypot(fin[1] - moved_to[1]) < 5e-9,
        "the untouched particle is at {fin:?}, expected {moved_to:?}"
    );
    let found = r.attempts[0].found_m.expect("re-imaged");
    assert!(
        (found[0] - moved_to[0]).hypot(found[1] - moved_to[1]) < 30e-9,
        "re-image found {found:?}, truth {moved_to:?}"
    );
    assert_below_limit(&setup, &task);
}

/// Controller II (fixed law, stick–slip stage) with a force reference (200 nN) far above the force the particle can take
/// at the pushing height and a fast z law (5 nm per interval instead of 0.5 nm): the law
/// drives the tip down the particle until it slips off it. The push ends in a reported
/// contact loss, the retry loop pushes the rest (at constant height after a slip-off), the
/// outcome agrees with the ground truth, and the force stays below F_max.
#[test]
fn tip_slipping_off_is_reported() {
    let mut setup = nanopush_scenario::defaults();
    setup.simulation.force_reference_rule = ForceReference::Explicit;
    setup.simulation.force_reference = 200e-9;
    setup.controller.force_step_limit = 5e-9;
    // the fixed −k law on the quantised stage with backlash and instant healing: the law
    // keeps lowering the tip while the force stays below F_ref and the stick–slip lets it slip
    // off (on the default stage the particle takes at most ~120 nN and the tip stays on it)
    setup.simulation.force_law = ForceLawKind::Fixed;
    setup.stage.resolution_model = ResolutionModel::Quantised;
    setup.stage.hysteresis_model = HysteresisModel::Play;
    setup.friction.healing = FrictionHealing::Instant;
    let task = run_simulated_task(&setup, &spec(&setup, Strategy::Force), 11).expect("task runs");
    let r = &task.report;
    let lost = r
        .attempts
        .iter()
        .filter(|a| matches!(a.push.map(|p| p.end), Some(PushEnd::ContactLost { .. })))
        .count();
    assert!(lost >= 1, "{:?}", r.attempts);
    assert!(r.retries >= 1, "the rest was pushed again");
    let tol = setup.controller.success_tolerance;
    match r.outcome {
        Outcome::Success => assert!(task.true_error_m <= tol + 10e-9, "{:e}", task.true_error_m),
        Outcome::RetriesExhausted | Outcome::MissedTarget => {
            assert!(task.true_error_m > tol - 10e-9, "{:e}", task.true_error_m)
        }
        other => panic!("unexpected outcome {other:?}: {:?}", r.attempts),
    }
    assert_below_limit(&setup, &task);
}

/// A target outside the stage range is refused before anything moves, with an error naming
/// the axis, the value and the range.
#[test]
fn target_outside_the_stage_range_is_refused() {
    let setup = nanopush_scenario::defaults();
    let mut s = spec(&setup, Strategy::Height);
    s.target = [setup.stage.range_max + 1e-6, s.target[1]];
    let err = run_simulated_task(&setup, &s, 11).expect_err("refused");
    match &err {
        HarnessError::Task(TaskError::TargetOutOfRange {
            axis, value, max, ..
        }) => {
            assert_eq!(*axis, 'x');
            assert_eq!(*value, s.target[0]);
            assert_eq!(*max, setup.stage.range_max);
        }
        other => panic!("unexpected {other:?}"),
    }
    assert!(err.to_string().contains("nothing was moved"), "{err}");
}

/// Isolated 20 nN spikes (far above F_th = 3 nN, below F_max) on every 97th force reading:
/// the task still ends in a reported outcome that agrees with the ground truth (success only
/// if the particle really is within the tolerance, 10 nm for the image), and the force stays
/// below F_max.
#[test]
fn force_spikes_are_survived() {
    let setup = nanopush_scenario::defaults();
    let task =
        run_simulated_task_through(&setup, &spec(&setup, Strategy::Height), 11, None, |afm| {
            Box::new(Spiky {
                afm,
                spike: 20e-9,
                every: 97,
                n: 0,
            })
        })
        .expect("task runs");
    let r = &task.report;
    let tol = setup.controller.success_tolerance;
    assert_eq!(
        r.success,
        task.true_error_m <= tol + 10e-9,
        "{:?}: true error {:e} m",
        r.outcome,
        task.true_error_m
    );
    assert_below_limit(&setup, &task);
}
