//! The pushing task on the simulated AFM, and the seeded trials of its Monte Carlo
//! ([`crate::monte_carlo`]): the glue between the
//! controllers (`nanopush-controller`, which know only the `Instrument` trait) and
//! [`SimulatedAfm`], with the ground truth a real instrument cannot give.
//!
//! A task starts with the stage at rest at the sample-field corner plus a quarter of the field
//! (away from the default particle at the field centre) at `sample.stage_height` +
//! 5 µm, so the first auto-park lands on the bare substrate.

use crate::{ParticleEvent, SimulatedAfm, TruthSample};
use nanopush_controller::task::{
    ParticleSelector, PushSpec, TaskError, TaskReport, TaskRequest, run_task_observed,
    safety_limits,
};
use nanopush_controller::{TaskObserver, Unobserved};
use nanopush_imaging::sample::{Sample, SampleError};
use nanopush_imaging::scan::{AmplitudeLookup, ScanError, ScanResult};
use nanopush_instrument::{Capabilities, Instrument, InstrumentError, Range, SafetyLimits};
use nanopush_physics::params::{Setup, Strategy};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

/// What to push where, and how.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskSpec {
    /// The particle: by stage position (x, y), m, or by detection index in the first image.
    pub particle: ParticleSelector,
    /// Target T, stage (x, y), m.
    pub target: [f64; 2],
    /// Constant height (controller I) or constant force (controller II).
    pub strategy: Strategy,
}

/// Why a simulated task could not run.
#[derive(Debug, thiserror::Error)]
pub enum HarnessError {
    /// The scenario's sample cannot be built.
    #[error(transparent)]
    Sample(#[from] SampleError),
    /// The instrument refused to start.
    #[error(transparent)]
    Instrument(#[from] InstrumentError),
    /// The task refused the request or failed.
    #[error(transparent)]
    Task(#[from] TaskError),
    /// The imaging model cannot be set up.
    #[error(transparent)]
    Scan(#[from] ScanError),
}

/// A finished simulated task: the controller's report and the ground truth.
#[derive(Debug, Clone)]
pub struct SimTask {
    /// The controller's report (what a real instrument session would give).
    pub report: TaskReport,
    /// Sample index of the pushed particle (the one nearest the first image's choice).
    pub particle: Option<usize>,
    /// Its true final centre in the stage frame at the end of the task (the sample position
    /// minus the accumulated drift: where a perfect image would show it), (x, y), m; None if it
    /// was picked up.
    pub true_final_m: Option<[f64; 2]>,
    /// |true final centre − T| in that frame, m (NaN without a particle).
    pub true_error_m: f64,
    /// Ground-truth samples (one per control tick).
    pub truth: Vec<TruthSample>,
    /// Located push-simulator events.
    pub events: Vec<ParticleEvent>,
    /// Ground truth of each scan.
    pub scans: Vec<ScanResult>,
}

impl SimTask {
    /// A task run on an instrument other than the simulated AFM (a driver): its report, and
    /// no ground truth.
    pub fn without_truth(report: TaskReport) -> Self {
        Self {
            report,
            particle: None,
            true_final_m: None,
            true_error_m: f64::NAN,
            truth: Vec::new(),
            events: Vec::new(),
            scans: Vec::new(),
        }
    }
}

/// Runs the task of `spec` on a simulated AFM over the scenario's sample, every random draw
/// from `seed`; the controller runs behind [`SafetyLimits`] built from `[controller]`.
pub fn run_simulated_task(
    setup: &Setup,
    spec: &TaskSpec,
    seed: u64,
) -> Result<SimTask, HarnessError> {
    run_simulated_task_with(setup, spec, seed, None)
}

/// [`run_simulated_task`] with a precomputed amplitude–distance lookup of the same scenario
/// (the lookup takes most of a task's wall time; Monte Carlo trials share one).
pub fn run_simulated_task_with(
    setup: &Setup,
    spec: &TaskSpec,
    seed: u64,
    lookup: Option<&AmplitudeLookup>,
) -> Result<SimTask, HarnessError> {
    run_simulated_task_through(setup, spec, seed, lookup, |afm| Box::new(afm))
}

/// [`run_simulated_task_with`] with the controller talking to `wrap(&mut afm)` (inside the
/// [`SafetyLimits`]) instead of the simulated AFM itself: an [`Instrument`] wrapper that
/// perturbs what the instrument does or reports (adversarial tests: a particle moved behind
/// the image's back, spikes on the force signal). The ground truth is read from the AFM after
/// the task.
pub fn run_simulated_task_through<F>(
    setup: &Setup,
    spec: &TaskSpec,
    seed: u64,
    lookup: Option<&AmplitudeLookup>,
    wrap: F,
) -> Result<SimTask, HarnessError>
where
    F: for<'b> FnOnce(&'b mut SimulatedAfm) -> Box<dyn Instrument + 'b>,
{
    SimSession::new(setup, seed, lookup)?.run_through(spec, wrap)
}

/// One simulated AFM that keeps its state between tasks: the particles stay where the pushes
/// left them, the stage where the last task parked it, the drift and the clock run on. What an
/// interactive front end holds for an operator's session; a one-off task is a session with one
/// task.
pub struct SimSession {
    setup: Setup,
    afm: SimulatedAfm,
    limits: nanopush_instrument::Limits,
    start: [f64; 3],
}

impl SimSession {
    /// A session over the scenario's sample with every random draw from `seed` and, when given,
    /// a precomputed amplitude–distance lookup of the same scenario. The stage starts at rest
    /// at the sample-field corner plus a quarter of the field at `sample.stage_height` + 5 µm.
    pub fn new(
        setup: &Setup,
        seed: u64,
        lookup: Option<&AmplitudeLookup>,
    ) -> Result<Self, HarnessError> {
        let sample = Sample::from_setup(setup)?;
        let f = sample.field_size;
        let z0 = setup.sample.stage_height;
        let start = [0.25 * f[0], 0.25 * f[1], z0 + 5e-6];
        let mut afm = SimulatedAfm::new(setup, sample, start, z0, seed)?;
        if let Some(l) = lookup {
            afm = afm.with_lookup(l.clone());
        }
        Ok(Self::over(setup, afm, start))
    }

    /// A session that continues a saved one: `sample` as it was (ground truth), the stage at
    /// rest at `at` (x, y, z, m), the clock at `t` (s) and the drift at `drift` (m), every
    /// further random draw from `seed`.
    pub fn resumed(
        setup: &Setup,
        sample: Sample,
        at: [f64; 3],
        t: f64,
        drift: [f64; 2],
        seed: u64,
    ) -> Result<Self, HarnessError> {
        let z0 = setup.sample.stage_height;
        let afm = SimulatedAfm::new(setup, sample, at, z0, seed)?.with_clock(t, drift);
        Ok(Self::over(setup, afm, at))
    }

    fn over(setup: &Setup, afm: SimulatedAfm, start: [f64; 3]) -> Self {
        let limits = task_limits(setup, &afm.capabilities());
        Self {
            setup: setup.clone(),
            afm,
            limits,
            start,
        }
    }

    /// The push settings of a task of this session with `strategy` (what [`SimSession::run`]
    /// sends, see [`task_request`]; for callers that run `run_task` themselves, e.g. an
    /// assembly).
    pub fn push_spec(&self, strategy: Strategy) -> PushSpec {
        push_spec(&self.setup, &self.afm.capabilities(), strategy)
    }

    /// Where the stage started, x, y, z, m.
    pub fn start_m(&self) -> [f64; 3] {
        self.start
    }

    /// The simulated AFM (its sample, ground truth, clock).
    pub fn afm(&self) -> &SimulatedAfm {
        &self.afm
    }

    /// The simulated AFM itself, outside the session's safety limits: for serving it to a
    /// client that applies its own (a protocol-level server).
    pub fn afm_mut(&mut self) -> &mut SimulatedAfm {
        &mut self.afm
    }

    /// The scenario of the session.
    pub fn setup(&self) -> &Setup {
        &self.setup
    }

    /// The session's safety limits (the scenario's, on the simulated AFM's capabilities).
    pub fn limits(&self) -> nanopush_instrument::Limits {
        self.limits
    }

    /// The instrument behind the session's safety limits, for work outside a task (an image
    /// between pushes, a retraction after a stop).
    pub fn instrument(&mut self) -> SafetyLimits<&mut SimulatedAfm> {
        SafetyLimits::new(&mut self.afm, self.limits)
    }

    /// Runs the task of `spec` on the session's instrument.
    pub fn run(&mut self, spec: &TaskSpec) -> Result<SimTask, HarnessError> {
        self.run_through(spec, |afm| Box::new(afm))
    }

    /// [`SimSession::run`] with the controller talking to `wrap(&mut afm)` inside the
    /// [`SafetyLimits`] (see [`run_simulated_task_through`]). The returned ground truth, events
    /// and scans are this task's only.
    pub fn run_through<F>(&mut self, spec: &TaskSpec, wrap: F) -> Result<SimTask, HarnessError>
    where
        F: for<'b> FnOnce(&'b mut SimulatedAfm) -> Box<dyn Instrument + 'b>,
    {
        self.run_observed(spec, None, wrap, &mut Unobserved)
    }

    /// [`SimSession::run_through`] with each push told to `observer` as it happens
    /// ([`TaskObserver`]) and, when given, the controller's settings (`[push]`,
    /// `[simulation]`'s force law, `[controller]`) taken from `controller_setup` instead of the
    /// session's scenario: the instrument, its sample and its safety limits stay the session's.
    pub fn run_observed<F>(
        &mut self,
        spec: &TaskSpec,
        controller_setup: Option<&Setup>,
        wrap: F,
        observer: &mut dyn TaskObserver,
    ) -> Result<SimTask, HarnessError>
    where
        F: for<'b> FnOnce(&'b mut SimulatedAfm) -> Box<dyn Instrument + 'b>,
    {
        let setup = controller_setup.unwrap_or(&self.setup);
        let afm = &mut self.afm;
        let (truth0, events0, scans0) = (afm.truth().len(), afm.events().len(), afm.scans().len());
        let report = {
            let mut inner = wrap(afm);
            run_task_observed_on(&mut *inner, setup, spec, self.limits, observer)?
        };
        let chosen = [report.initial_particle_m[0], report.initial_particle_m[1]];
        let particle = nearest_truth(afm, scans0, chosen);
        let drift = afm.drift();
        let true_final_m = particle.map(|i| {
            let p = afm.sample().particles[i].position;
            [p[0] - drift[0], p[1] - drift[1]]
        });
        let true_error_m = true_final_m.map_or(f64::NAN, |p| {
            (p[0] - spec.target[0]).hypot(p[1] - spec.target[1])
        });
        Ok(SimTask {
            report,
            particle,
            true_final_m,
            true_error_m,
            truth: afm.truth()[truth0..].to_vec(),
            events: afm.events()[events0..].to_vec(),
            scans: afm.scans()[scans0..].to_vec(),
        })
    }
}

/// The controller's request for the task of `spec` on an instrument with capabilities `caps`:
/// the scenario's push (controller I or II, its force reference) with the plant gain of
/// controller II from the lever. The same request drives the simulated AFM and a real
/// instrument behind a driver.
pub fn task_request(setup: &Setup, spec: &TaskSpec, caps: &Capabilities) -> TaskRequest {
    // Controller II's plant gain S = ∂F_meas/∂z_b within a push: −k, the law of MODEL.md §8.2
    // as written ("raise the tip when the force is too high"). During the push the tip sticks
    // on the particle, so a z step deflects the lever and F_meas answers at once with ≈ −k
    // (−12 N/m measured on the simulated task, k = 16.9 N/m). The steady-sliding slope
    // (`nanopush_sim::force_sensitivity_of`, +0.37 N/m) holds only after the tip has slipped
    // to its steady position, hundreds of nm of travel later; a law on it moves z the wrong
    // way within a tick and drove the force from 40 to 125 nN (a measured trace).
    // With `simulation.force_law = adaptive` −k is the prior of the online estimate, which
    // follows the slope to its positive steady value when the tip slips over the particle.
    TaskRequest {
        particle: spec.particle,
        target: spec.target,
        push: push_spec(setup, caps, spec.strategy),
        keep_clear: Vec::new(),
    }
}

/// The push settings of a task with `strategy`: the scenario's, controller II's plant-gain prior
/// −k of the lever (see [`task_request`]) and the force reference of the scenario's rule.
pub fn push_spec(setup: &Setup, caps: &Capabilities, strategy: Strategy) -> PushSpec {
    let mut push = PushSpec::from_setup(setup, strategy, -caps.lever_stiffness);
    push.force_reference = nanopush_sim::force_reference_of(setup);
    push
}

/// Runs the task of `spec` on `inst` behind [`SafetyLimits`] `limits` (see [`task_limits`]),
/// with the request of [`task_request`] and the scenario's predictive display: the task any
/// instrument is given, the simulated AFM or a real one behind a driver.
pub fn run_task_on<I: Instrument + ?Sized>(
    inst: &mut I,
    setup: &Setup,
    spec: &TaskSpec,
    limits: nanopush_instrument::Limits,
) -> Result<TaskReport, TaskError> {
    run_task_observed_on(inst, setup, spec, limits, &mut Unobserved)
}

/// [`run_task_on`] with each push told to `observer` as it happens ([`TaskObserver`]).
pub fn run_task_observed_on<I: Instrument + ?Sized>(
    inst: &mut I,
    setup: &Setup,
    spec: &TaskSpec,
    limits: nanopush_instrument::Limits,
    observer: &mut dyn TaskObserver,
) -> Result<TaskReport, TaskError> {
    let request = task_request(setup, spec, &inst.capabilities());
    // the predictive display of the scenario's model (the seed's proposal)
    let predictor = nanopush_analysis::Predictor::new(setup);
    let mut safe = SafetyLimits::new(inst, limits);
    run_task_observed(
        &mut safe,
        &request,
        &setup.controller,
        predictor.as_ref(),
        observer,
    )
}

/// The instrument-level safety limits of a task on an instrument with capabilities `caps`
/// ([`safety_limits`] of the scenario's `[controller]`, control interval and stage range).
pub fn task_limits(setup: &Setup, caps: &Capabilities) -> nanopush_instrument::Limits {
    let st = &setup.stage;
    safety_limits(
        caps,
        &setup.controller,
        setup.push.control_interval,
        Range {
            min: st.range_min,
            max: st.range_max,
        },
    )
}

/// The sample particle whose position in the ground truth of scan `first` (a task's first
/// image) is nearest `at`.
fn nearest_truth(afm: &SimulatedAfm, first: usize, at: [f64; 2]) -> Option<usize> {
    let first = afm.scans().get(first)?;
    first
        .truth
        .particles
        .iter()
        .min_by(|a, b| {
            let da = (a.position[0] - at[0]).hypot(a.position[1] - at[1]);
            let db = (b.position[0] - at[0]).hypot(b.position[1] - at[1]);
            da.total_cmp(&db)
        })
        .map(|p| p.index)
        .filter(|&i| i < afm.sample().particles.len())
}

/// The scenario of Monte Carlo trial `index` of a run seeded with `seed`: its own streams
/// (`simulation.seed`, `imaging.seed`, `sample.seed` for roughness and random layouts) and,
/// for an explicit particle list, the whole layout translated by a uniform random offset of
/// at most `jitter` m per axis (the target moves with it, returned as the second value).
/// Reproducible: the same (seed, index) gives the same trial.
pub fn trial(
    base: &Setup,
    spec: &TaskSpec,
    seed: u64,
    index: u64,
    jitter: f64,
) -> (Setup, TaskSpec, u64) {
    let mut rng = Pcg64::seed_from_u64(seed ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let mut s = base.clone();
    s.simulation.seed = rng.random();
    s.imaging.seed = rng.random();
    s.sample.seed = rng.random();
    let shift = [
        rng.random_range(-jitter..=jitter),
        rng.random_range(-jitter..=jitter),
    ];
    for p in &mut s.sample.particles {
        p.x += shift[0];
        p.y += shift[1];
    }
    let mut t = *spec;
    t.target = [spec.target[0] + shift[0], spec.target[1] + shift[1]];
    if let ParticleSelector::Position(at) = spec.particle {
        t.particle = ParticleSelector::Position([at[0] + shift[0], at[1] + shift[1]]);
    }
    (s, t, rng.random())
}
