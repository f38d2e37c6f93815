//! The whole pushing task: image → detect → select → push (with retries) → re-image → report
//! (MODEL.md §5.3, §8).

use nanopush_control::{Adaptation, ForceLaw};
use nanopush_image::{DetectOptions, Particle, detect, locate_in_lines};
use nanopush_instrument::{
    Capabilities, Instrument, InstrumentError, Range, Scan, ScanRequest, check_target,
};
use nanopush_physics::params::{
    ControllerParams, ForceLawKind, Locate, PushGeometry, Setup, Strategy,
};
use serde::{Deserialize, Serialize};

use crate::observe::{PushStart, TaskObserver, Unobserved};
use crate::park::{Park, ParkError, ParkSettings, auto_park};
use crate::plan::{PushHeight, plan, segment_distance};
use crate::probe::{Phase, Probe, Sample};
use crate::push::{
    ContactOutcome, PushEnd, PushReport, PushSettings, ZControl, find_contact, push_observed,
};
use nanopush_analysis::Predictor;

/// Which particle of the first image to push.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ParticleSelector {
    /// The detection nearest to this stage position (x, y), m, within 2·R_est + 100 nm.
    Position([f64; 2]),
    /// The detection with this index (raster order of `nanopush_image::detect`).
    Index(usize),
    /// A particle the caller has seen: apex height `height_m` (m, 2R), expected at
    /// `position_m` (stage x, y, m). Selected as [`ParticleSelector::Position`]; with
    /// `controller.locate = "lines"` a local scan of a few lines finds it, and the image is
    /// taken only when the lines cannot decide.
    Near {
        /// Expected stage position x, y, m.
        position_m: [f64; 2],
        /// Apex height above the substrate, m.
        height_m: f64,
    },
}

impl ParticleSelector {
    /// The position a particle is selected near, m, if the selector has one.
    fn position(&self) -> Option<[f64; 2]> {
        match *self {
            ParticleSelector::Position(at) | ParticleSelector::Near { position_m: at, .. } => {
                Some(at)
            }
            ParticleSelector::Index(_) => None,
        }
    }
}

/// The push settings a task takes from the scenario's `[push]` and `[simulation]` sections.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PushSpec {
    /// Pushing strategy: constant height (controller I) or constant force (controller II).
    pub strategy: Strategy,
    /// Path step Δs per control interval, m (`push.step`).
    pub step: f64,
    /// Control interval T_c, s (`push.control_interval`).
    pub interval: f64,
    /// Pushing-height rule (`push.geometry`).
    pub height: PushHeight,
    /// Clearance ε_a at the approach point A, m (`simulation.clearance`).
    pub clearance: f64,
    /// Force reference F_ref of controller II, N (`simulation.force_reference`).
    pub force_reference: f64,
    /// Gain g_z of controller II's z law, dimensionless (`simulation.force_gain`).
    pub force_gain: f64,
    /// Plant gain S = ∂F_meas/∂z_b of controller II in steady sliding, N/m, signed (see
    /// [`ForceLaw`]); the caller estimates it (e.g. from the steady-sliding closed form).
    pub force_sensitivity: f64,
    /// Forgetting factor λ of the online plant-gain estimate (`simulation.force_forgetting`
    /// with `simulation.force_law = adaptive`, MODEL.md §8.2), dimensionless; `None`: S fixed.
    /// The estimate is bounded by the instrument's lever stiffness.
    pub force_forgetting: Option<f64>,
}

impl PushSpec {
    /// From a scenario: `push.step`, `push.control_interval`, `push.geometry` (with δ_s0 of
    /// the scenario's particle, MODEL.md §5.4), `simulation.clearance`,
    /// `simulation.force_reference`, `simulation.force_gain`, `simulation.force_law` and
    /// `simulation.force_forgetting`; the strategy and S as given.
    pub fn from_setup(setup: &Setup, strategy: Strategy, force_sensitivity: f64) -> Self {
        let height = match setup.push.geometry {
            PushGeometry::FixedHeight => PushHeight::FixedHeight {
                height: setup.push.height,
            },
            PushGeometry::FixedAngle => {
                let (big_r, r) = (setup.particle.radius, setup.tip.radius);
                let theta = setup.push.contact_angle();
                let z_b = nanopush_physics::pushing::pushing_height(setup);
                PushHeight::FixedAngle {
                    contact_angle: theta,
                    indentation: big_r + (big_r + r) * theta.sin() - z_b,
                }
            }
        };
        Self {
            strategy,
            step: setup.push.step,
            interval: setup.push.control_interval,
            height,
            clearance: setup.simulation.clearance,
            force_reference: setup.simulation.force_reference,
            force_gain: setup.simulation.force_gain,
            force_sensitivity,
            force_forgetting: match setup.simulation.force_law {
                ForceLawKind::Fixed => None,
                ForceLawKind::Adaptive => Some(setup.simulation.force_forgetting),
            },
        }
    }
}

/// A disc a push must keep clear of (another particle the caller knows, its radius grown
/// by the caller's margin), stage coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KeepClear {
    /// Centre x, y, m.
    pub centre_m: [f64; 2],
    /// Radius, m.
    pub radius_m: f64,
}

/// A pushing task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskRequest {
    /// The particle to push.
    pub particle: ParticleSelector,
    /// Target T in stage coordinates (x, y), m.
    pub target: [f64; 2],
    /// How to push.
    pub push: PushSpec,
    /// Discs no push of the task may sweep: before each push, the particle's path P → T must
    /// stay R_est from each, and the tip's approach A → P r_tip from each; otherwise the task
    /// ends [`Outcome::Blocked`] without pushing (empty: no check).
    #[serde(default)]
    pub keep_clear: Vec<KeepClear>,
}

/// How a task ended (each a clear, reported outcome).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The final image shows the particle within `controller.success_tolerance` of T (the
    /// retry loop aims at `controller.aim_tolerance`).
    Success,
    /// Pushes ended without contact loss, but the particle is farther than the tolerance from
    /// T after the last allowed retry.
    MissedTarget,
    /// Contact losses (or short pushes) used up `controller.max_retries` re-pushes.
    RetriesExhausted,
    /// No tip–particle contact along the push line: the particle is not where the image says.
    NoContact,
    /// The force limit tripped and the particle did not move: it is stuck (glued).
    Stuck,
    /// The force limit tripped after the particle had moved.
    ForceLimit,
    /// The push travel exceeded d + `controller.travel_margin`.
    TravelLimit,
    /// The task's instrument time exceeded `controller.max_time`.
    TimeLimit,
    /// The particle was not found again in a later image.
    LostParticle,
    /// The next push from where the particle is would sweep a disc of
    /// [`TaskRequest::keep_clear`] (the particle or the tip): nothing more was pushed.
    Blocked,
}

/// One push attempt.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Attempt {
    /// Particle centre P used by the plan, m.
    pub particle_m: [f64; 2],
    /// Detected particle radius R, m.
    pub radius_m: f64,
    /// Approach point A, m.
    pub start_m: [f64; 2],
    /// Stage z of the pushing height, m.
    pub push_z_m: f64,
    /// The contact search.
    pub contact: ContactOutcome,
    /// The push (none without contact).
    pub push: Option<PushReport>,
    /// The particle as the next image found it (stage coordinates, m), if found.
    pub found_m: Option<[f64; 2]>,
}

/// The task's result. Units in the field names; the caller writes the trace and the scans.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskReport {
    /// How it ended.
    pub outcome: Outcome,
    /// `outcome == Success`.
    pub success: bool,
    /// |P_final − T| in the final image, m (NaN if the particle was lost).
    pub final_error_m: f64,
    /// Re-pushes after the first push.
    pub retries: u32,
    /// Particle displacement between the first and the final image, m.
    pub push_distance_m: f64,
    /// Stage travel along û from E to the end, summed over the pushes, m (the seed's "from
    /// stage data" distance).
    pub stage_push_distance_m: f64,
    /// Largest tared normal force of the task, N.
    pub max_normal_force_n: f64,
    /// Controller II: the largest peak-to-peak tracking error of a push, N (None for
    /// controller I).
    pub force_tracking_pp_n: Option<f64>,
    /// Controller II: the force reference F_ref its z law tracked, N (None for controller I).
    pub force_reference_n: Option<f64>,
    /// Instrument time of the whole task, s.
    pub instrument_time_s: f64,
    /// The particle chosen in the first image (stage x, y, m) and its radius R_est, m.
    pub initial_particle_m: [f64; 3],
    /// The particle in the final image (x, y, R_est in m), if found.
    pub final_particle_m: Option<[f64; 3]>,
    /// The parks of the task.
    pub parks: Vec<Park>,
    /// The push attempts.
    pub attempts: Vec<Attempt>,
    /// Every control-tick sample.
    pub trace: Vec<Sample>,
    /// The first image.
    pub initial_scan: Scan,
    /// The last image (or local scan of a few lines).
    pub final_scan: Scan,
    /// How the task looked for its particle: local scans of a few lines and images.
    pub looks: Looks,
}

/// Why a task could not run (nothing to report).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TaskError {
    /// The target is outside the stage range (refused before moving).
    #[error(
        "target {axis} = {value:e} m is outside the stage range [{min:e}, {max:e}] m; nothing was moved"
    )]
    TargetOutOfRange {
        /// `x` or `y`.
        axis: char,
        /// Requested coordinate, m.
        value: f64,
        /// Range, m.
        min: f64,
        /// Range, m.
        max: f64,
    },
    /// A request field out of its allowed range.
    #[error("task {what} = {value:e}: allowed {allowed}")]
    InvalidRequest {
        /// The field.
        what: String,
        /// Its value.
        value: f64,
        /// What is allowed.
        allowed: String,
    },
    /// The selected particle is not in the first image.
    #[error("no particle {selector} in the first image ({found} detected{detail})")]
    ParticleNotFound {
        /// The selector as text.
        selector: String,
        /// Number of detections.
        found: usize,
        /// Where the nearest detection is and what "near" means (text, may be empty).
        detail: String,
    },
    /// A planned point leaves the stage range.
    #[error("planned {what} ({x:e}, {y:e}) m leaves the stage range")]
    PlanOutOfRange {
        /// Which point.
        what: String,
        /// m.
        x: f64,
        /// m.
        y: f64,
    },
    /// Auto-parking failed.
    #[error(transparent)]
    Park(#[from] ParkError),
    /// The instrument failed outside a push (a fault, not an outcome).
    #[error(transparent)]
    Instrument(#[from] InstrumentError),
}

/// The instrument-level safety limits for a task: MODEL.md §8.3's F_max
/// (`controller.max_force`), the stage range, `controller.max_speed` on every axis (capped
/// by the instrument's), a `controller.park_offset` retraction, a force check every servo
/// period or at least every control interval.
pub fn safety_limits(
    caps: &Capabilities,
    p: &ControllerParams,
    interval: f64,
    range: Range,
) -> nanopush_instrument::Limits {
    let mut l = nanopush_instrument::Limits::within(
        caps,
        range,
        p.max_force,
        p.park_offset,
        interval.min(caps.servo_period.max(interval / 10.0)),
        1.0,
    );
    l.max_speed = caps.max_speed.map(|v| v.min(p.max_speed));
    l
}

struct Ctx<'p> {
    p: &'p ControllerParams,
    spec: PushSpec,
    caps: Capabilities,
    t0: f64,
}

impl Ctx<'_> {
    fn park_settings(&self) -> ParkSettings {
        ParkSettings::from_params(self.p, &self.caps)
    }

    fn travel<I: Instrument>(
        &self,
        probe: &mut Probe<'_, I>,
        to: [f64; 3],
    ) -> Result<(), InstrumentError> {
        probe.move_to(
            to,
            self.p.travel_speed,
            self.p.settle_tolerance,
            1.0,
            Phase::Travel,
        )?;
        Ok(())
    }
}

/// How a task (or a caller of [`find_particle`]) has looked for its particle.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Looks {
    /// Local scans of a few lines (`controller.locate = "lines"`).
    pub line_scans: u32,
    /// Those that could not decide (an image followed each).
    pub undecided_line_scans: u32,
    /// Images of `controller.image_size`.
    pub images: u32,
}

impl std::ops::AddAssign for Looks {
    fn add_assign(&mut self, other: Looks) {
        self.line_scans += other.line_scans;
        self.undecided_line_scans += other.undecided_line_scans;
        self.images += other.images;
    }
}

/// `centre` (stage x, y, m) moved the least so that a frame of `size` (m) lies inside the
/// stage range.
fn inside(caps: &Capabilities, centre: [f64; 2], size: [f64; 2]) -> [f64; 2] {
    [0, 1].map(|i| {
        let r = caps.stage_range[i];
        let half = size[i] / 2.0;
        centre[i].clamp(r.min + half, (r.max - half).max(r.min + half))
    })
}

/// Finds the particle expected at `seen` = (stage x, y in m; apex height in m): with
/// `controller.locate = "lines"` by a local scan of `controller.line_scan_*` there
/// ([`locate_in_lines`]), accepted when it locates a particle within 2·R_est + 100 nm of the
/// position; otherwise, or when the lines cannot decide, by a `controller.image_*` image
/// centred at `image_centre` (each clamped into the stage range) and `pick` on its
/// detections. `scan` takes the frames. Returns the last scan, the particle and the
/// detections it was picked from.
fn look(
    p: &ControllerParams,
    caps: &Capabilities,
    scan: &mut dyn FnMut(&ScanRequest) -> Result<Scan, InstrumentError>,
    looks: &mut Looks,
    seen: Option<([f64; 2], f64)>,
    image_centre: [f64; 2],
    pick: impl FnOnce(&[Particle]) -> Option<Particle>,
) -> Result<(Scan, Option<Particle>, Vec<Particle>), InstrumentError> {
    if let (Locate::Lines, Some((at, height))) = (p.locate, seen) {
        let size = p.line_scan_size;
        let frame = scan(&ScanRequest {
            centre: inside(caps, at, size),
            size,
            pixels: p.line_scan_pixels.map(|n| n as usize),
            pixel_time: p.image_pixel_time,
        })?;
        looks.line_scans += 1;
        let found = locate_in_lines(&frame.map, height).map(|l| l.particle());
        match found.ok().and_then(|q| nearest(&[q], at, 0.0)) {
            Some(q) => return Ok((frame, Some(q), vec![q])),
            None => looks.undecided_line_scans += 1,
        }
    }
    let size = p.image_size;
    let frame = scan(&ScanRequest::square(
        inside(caps, image_centre, [size; 2]),
        size,
        p.image_pixels as usize,
        p.image_pixel_time,
    ))?;
    looks.images += 1;
    let found = detect(&frame.map, &DetectOptions::default());
    let chosen = pick(&found);
    Ok((frame, chosen, found))
}

impl Ctx<'_> {
    /// [`look`] through the task's probe.
    fn look<I: Instrument>(
        &self,
        probe: &mut Probe<'_, I>,
        looks: &mut Looks,
        seen: Option<([f64; 2], f64)>,
        image_centre: [f64; 2],
        pick: impl FnOnce(&[Particle]) -> Option<Particle>,
    ) -> Result<(Scan, Option<Particle>, Vec<Particle>), InstrumentError> {
        look(
            self.p,
            &self.caps,
            &mut |r| probe.scan(r),
            looks,
            seen,
            image_centre,
            pick,
        )
    }
}

/// Finds a particle of apex height `height_m` (m) expected at `at_m` (stage x, y, m) the way a
/// task does between its pushes: a local scan of a few lines with `controller.locate =
/// "lines"`, the image when the lines cannot decide (or with `locate = "image"`), and the
/// detection nearest `at_m` within 2·R_est + 100 nm. Call it from a safe height: the scans
/// leave the tip at their frame centre (see [`Instrument::scan`]). Returns the last scan, the
/// particle if found, and the looks it took.
pub fn find_particle<I: Instrument>(
    inst: &mut I,
    p: &ControllerParams,
    at_m: [f64; 2],
    height_m: f64,
) -> Result<(Scan, Option<Particle>, Looks), InstrumentError> {
    let caps = inst.capabilities();
    let mut looks = Looks::default();
    let (frame, found, _) = look(
        p,
        &caps,
        &mut |r| inst.scan(r),
        &mut looks,
        Some((at_m, height_m)),
        at_m,
        |found| nearest(found, at_m, 0.0),
    )?;
    Ok((frame, found, looks))
}

fn nearest(found: &[Particle], at: [f64; 2], gate: f64) -> Option<Particle> {
    found
        .iter()
        .map(|p| (p, (p.x - at[0]).hypot(p.y - at[1])))
        .filter(|(p, d)| *d <= gate.max(2.0 * p.radius + 100e-9))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(p, _)| *p)
}

fn check_request(
    req: &TaskRequest,
    p: &ControllerParams,
    caps: &Capabilities,
) -> Result<(), TaskError> {
    for (i, axis) in ['x', 'y'].into_iter().enumerate() {
        let r = caps.stage_range[i];
        let v = req.target[i];
        if !r.contains(v) {
            return Err(TaskError::TargetOutOfRange {
                axis,
                value: v,
                min: r.min,
                max: r.max,
            });
        }
    }
    let bad = |what: &str, value: f64, allowed: &str| {
        Err(TaskError::InvalidRequest {
            what: what.into(),
            value,
            allowed: allowed.into(),
        })
    };
    let s = &req.push;
    if !(s.step > 0.0 && s.step.is_finite()) {
        return bad("push.step", s.step, "> 0 m");
    }
    if !(s.interval > 0.0 && s.interval.is_finite()) {
        return bad("push.interval", s.interval, "> 0 s");
    }
    if s.step / s.interval > p.max_speed {
        return bad(
            "push.step / push.interval",
            s.step / s.interval,
            "<= controller.max_speed (m/s)",
        );
    }
    if s.strategy == Strategy::Force
        && !(s.force_sensitivity.is_finite() && s.force_sensitivity != 0.0)
    {
        return bad(
            "push.force_sensitivity",
            s.force_sensitivity,
            "a finite, nonzero N/m",
        );
    }
    if let Some(at) = req.particle.position()
        && !(at[0].is_finite() && at[1].is_finite())
    {
        return bad("particle position", at[0] + at[1], "finite m");
    }
    if let ParticleSelector::Near { height_m, .. } = req.particle
        && !(height_m.is_finite() && height_m > 0.0)
    {
        return bad("particle height", height_m, "a finite length > 0 m");
    }
    Ok(())
}

/// Runs a whole pushing task on `inst` (MODEL.md §5.3 with the retry loop of §8.1):
///
/// 1. refuse a target outside the stage range before anything moves;
/// 2. auto-park where the tip is (§5.4), image (centred on the selected position, or where the
///    tip is), detect, select the particle;
/// 3. plan (§5.2), travel to A at park height, re-park there, lower to the pushing height at
///    the pushing speed, find contact B, push through C with controller I or II (§8.1–8.2),
///    retract, return to A;
/// 4. re-image (centred between P and T), re-detect the particle nearest to where the push
///    should have left it; while the imaged error exceeds `aim_tolerance` (after a contact
///    loss, a short push, an overshoot or a force-limit stop after the particle moved), push
///    the rest, up to `max_retries` times; the task succeeds when the last image shows the
///    particle within `success_tolerance`;
/// 5. report.
///
/// Wrap `inst` in [`nanopush_instrument::SafetyLimits`] (see [`safety_limits`]): a force-limit
/// violation ends a push as an outcome. Other instrument errors are faults ([`TaskError`]).
pub fn run_task<I: Instrument>(
    inst: &mut I,
    req: &TaskRequest,
    p: &ControllerParams,
) -> Result<TaskReport, TaskError> {
    run_task_with(inst, req, p, None)
}

/// [`run_task`] with the predictive display (`nanopush_analysis::Predictor` of the set-up's
/// model): each constant-height push reports where the model puts the particle from the stage
/// position and the force, and the task re-locates the particle in the next image around that
/// estimate (instead of the stage travel after E).
pub fn run_task_with<I: Instrument>(
    inst: &mut I,
    req: &TaskRequest,
    p: &ControllerParams,
    predictor: Option<&Predictor>,
) -> Result<TaskReport, TaskError> {
    run_task_observed(inst, req, p, predictor, &mut Unobserved)
}

/// [`run_task_with`] with each push told to `observer` as it happens: its plan at contact,
/// every control tick with the online landmarks, the behaviour so far and the predictive
/// display's estimate, and its report ([`TaskObserver`]).
pub fn run_task_observed<I: Instrument>(
    inst: &mut I,
    req: &TaskRequest,
    p: &ControllerParams,
    predictor: Option<&Predictor>,
    observer: &mut dyn TaskObserver,
) -> Result<TaskReport, TaskError> {
    let caps = inst.capabilities();
    check_request(req, p, &caps)?;
    let ctx = Ctx {
        p,
        spec: req.push,
        caps,
        t0: inst.now(),
    };
    let spec = ctx.spec;
    let r_tip = caps.tip_radius;
    let mut probe = Probe::start(inst, spec.interval)?;
    let mut parks = vec![auto_park(&mut probe, &ctx.park_settings())?];
    let here = [probe.setpoint[0], probe.setpoint[1]];
    let mut looks = Looks::default();
    let seen = match req.particle {
        ParticleSelector::Near {
            position_m,
            height_m,
        } => Some((position_m, height_m)),
        _ => None,
    };
    let centre = req.particle.position().unwrap_or(here);
    let (initial_scan, chosen, found) =
        ctx.look(&mut probe, &mut looks, seen, centre, |found| {
            match req.particle {
                ParticleSelector::Index(i) => found.get(i).copied(),
                _ => nearest(found, centre, 0.0),
            }
        })?;
    let chosen = chosen.ok_or_else(|| TaskError::ParticleNotFound {
        selector: match req.particle {
            ParticleSelector::Index(i) => format!("#{i}"),
            _ => format!("near ({:e}, {:e}) m", centre[0], centre[1]),
        },
        found: found.len(),
        detail: match req.particle {
            ParticleSelector::Index(_) => "; indices start at 0".to_string(),
            _ => nearest(&found, centre, f64::INFINITY)
                .map(|p| {
                    format!(
                        "; the nearest at ({:.4e}, {:.4e}) m is {:.0} nm away, and a particle is \
                         selected within 2·R_est + 100 nm = {:.0} nm of the position",
                        p.x,
                        p.y,
                        (p.x - centre[0]).hypot(p.y - centre[1]) * 1e9,
                        (2.0 * p.radius + 100e-9) * 1e9
                    )
                })
                .unwrap_or_default(),
        },
    })?;
    let initial = [chosen.x, chosen.y, chosen.radius];
    let mut current = chosen;
    let mut final_scan = initial_scan.clone();
    let mut attempts: Vec<Attempt> = Vec::new();
    let mut retries = 0u32;
    let mut stage_distance = 0.0;
    let mut tracking: Option<f64> = None;
    let deadline = ctx.t0 + p.max_time;
    let outcome = loop {
        let pos = [current.x, current.y];
        let err = (pos[0] - req.target[0]).hypot(pos[1] - req.target[1]);
        if err <= p.aim_tolerance {
            break Outcome::Success;
        }
        if probe.now() > deadline {
            break Outcome::TimeLimit;
        }
        let big_r = current.radius;
        let theta0 = spec.height.contact_angle(big_r, r_tip);
        let Some(pl) = plan(pos, req.target, big_r, r_tip, spec.clearance, theta0) else {
            break Outcome::Success;
        };
        let sweeps = |k: &KeepClear| {
            segment_distance(k.centre_m, pos, req.target) < big_r + k.radius_m
                || segment_distance(k.centre_m, pl.start_m, pos) < r_tip + k.radius_m
        };
        if req.keep_clear.iter().any(sweeps) {
            break Outcome::Blocked;
        }
        let last_park = *parks.last().unwrap_or(&parks[0]);
        let z_guess = last_park.substrate_z_m + spec.height.height(big_r, r_tip);
        for (what, pt) in [("start point A", pl.start_m), ("target", req.target)] {
            check_target(&caps, [pt[0], pt[1], z_guess]).map_err(|_| {
                TaskError::PlanOutOfRange {
                    what: what.into(),
                    x: pt[0],
                    y: pt[1],
                }
            })?;
        }
        let at = probe.setpoint;
        let safe_z = last_park.park_z_m.max(at[2]);
        ctx.travel(&mut probe, [at[0], at[1], safe_z])?;
        ctx.travel(&mut probe, [pl.start_m[0], pl.start_m[1], safe_z])?;
        // re-park at A before every push (MODEL.md §5.3 step 2): the substrate height and the
        // force offset under the pushing point, not where the last park was made (tilt, force
        // drift over the image's 50 s)
        let park = auto_park(&mut probe, &ctx.park_settings())?;
        parks.push(park);
        let z_push = park.substrate_z_m + spec.height.height(big_r, r_tip);
        // lower at the pushing speed, not the travel speed: a tip that meets something on the
        // way down (a particle not where the image says) then stops within one control step
        // of deflection, k·Δs, instead of k·(travel speed)·T_c
        probe.move_to(
            [pl.start_m[0], pl.start_m[1], z_push],
            spec.step / spec.interval,
            p.settle_tolerance,
            1.0,
            Phase::Travel,
        )?;
        let start = [pl.start_m[0], pl.start_m[1], z_push];
        let contact = find_contact(
            &mut probe,
            start,
            pl.direction,
            spec.step,
            pl.start_distance_m + big_r,
            p.contact_threshold,
        );
        let contact = match contact {
            Ok(c) => c,
            Err(InstrumentError::SafetyViolation { .. }) => {
                ContactOutcome::NoContact { travel_m: 0.0 }
            }
            Err(e) => return Err(e.into()),
        };
        let mut attempt = Attempt {
            particle_m: pos,
            radius_m: big_r,
            start_m: pl.start_m,
            push_z_m: z_push,
            contact,
            push: None,
            found_m: None,
        };
        let report = match contact {
            ContactOutcome::NoContact { .. } => None,
            ContactOutcome::Contact { b_m, .. } => {
                // after a slip-off in force mode the z law is not trusted again: the rest of the
                // task pushes at constant height (MODEL.md §8.2's failure mode)
                let slipped = attempts.iter().any(|a| {
                    matches!(
                        a.push.map(|p| p.end),
                        Some(PushEnd::ContactLost {
                            slipped_off: true,
                            ..
                        })
                    )
                });
                let z_control = match spec.strategy {
                    Strategy::Height => ZControl::Height,
                    Strategy::Force if slipped => ZControl::Height,
                    Strategy::Force => ZControl::Force(ForceLaw {
                        reference: spec.force_reference,
                        gain: spec.force_gain,
                        sensitivity: spec.force_sensitivity,
                        max_step: p.force_step_limit,
                        adaptation: spec.force_forgetting.map_or(Adaptation::Fixed, |f| {
                            Adaptation::Rls {
                                forgetting: f,
                                stiffness: caps.lever_stiffness,
                            }
                        }),
                    }),
                };
                let settings = PushSettings {
                    b: b_m,
                    u: pl.direction,
                    distance: pl.distance_m,
                    z: z_push,
                    z_floor: park.substrate_z_m + r_tip,
                    slip_depth: big_r,
                    max_sticking: big_r,
                    particle_radius: big_r,
                    z_control,
                    step: spec.step,
                    threshold: p.contact_threshold,
                    force_noise: park.force_noise_n,
                    loss_samples: p.loss_samples as usize,
                    xy_gains: [
                        p.xy_proportional_gain,
                        p.xy_integral_gain,
                        p.xy_derivative_gain,
                        p.xy_correction_limit,
                    ],
                    tolerance: p.settle_tolerance,
                    travel_margin: p.travel_margin,
                    deadline,
                };
                observer.push_started(&PushStart {
                    attempt: attempts.len() + 1,
                    particle_m: pos,
                    particle_radius_m: big_r,
                    target_m: req.target,
                    start_m: pl.start_m,
                    contact_m: b_m,
                    direction: pl.direction,
                    end_m: [
                        b_m[0] + pl.distance_m * pl.direction[0],
                        b_m[1] + pl.distance_m * pl.direction[1],
                    ],
                    stage_z_m: z_push,
                    force_reference_n: match z_control {
                        ZControl::Force(law) => Some(law.reference),
                        ZControl::Height => None,
                    },
                });
                let r = push_observed(&mut probe, &settings, predictor, observer)?;
                stage_distance += r.travel_after_shear_m.max(0.0);
                if let Some(pp) = r.tracking_pp_n {
                    tracking = Some(tracking.map_or(pp, |t: f64| t.max(pp)));
                }
                Some(r)
            }
        };
        attempt.push = report;
        // return: retract, back to A, re-park, re-image between P and T
        let up = [
            probe.setpoint[0],
            probe.setpoint[1],
            park.park_z_m.max(probe.setpoint[2]),
        ];
        ctx.travel(&mut probe, up)?;
        ctx.travel(&mut probe, [pl.start_m[0], pl.start_m[1], up[2]])?;
        let mid = [
            0.5 * (pos[0] + req.target[0]),
            0.5 * (pos[1] + req.target[1]),
        ];
        let expected = match report {
            // the predictive display, when the model gave one
            Some(PushReport {
                predicted_particle_m: Some((q, _)),
                ..
            }) => q,
            Some(r) => {
                // without a detected shearing point the tip was in contact from B on: the
                // particle went at most the whole travel
                let moved = r
                    .e_m
                    .map_or(r.travel_m, |_| r.travel_after_shear_m)
                    .max(0.0);
                [
                    pos[0] + moved * pl.direction[0],
                    pos[1] + moved * pl.direction[1],
                ]
            }
            None => pos,
        };
        let (scan, again, _) = ctx.look(
            &mut probe,
            &mut looks,
            Some((expected, current.height)),
            mid,
            |found| nearest(found, expected, 0.0),
        )?;
        final_scan = scan;
        attempt.found_m = again.map(|q| [q.x, q.y]);
        attempts.push(attempt);
        let Some(again) = again else {
            break Outcome::LostParticle;
        };
        let moved = (again.x - pos[0]).hypot(again.y - pos[1]);
        current = again;
        let err = (again.x - req.target[0]).hypot(again.y - req.target[1]);
        // a refinement push (aim < error <= success tolerance) that ends badly leaves the
        // particle where the image shows it: still a success
        let or_success = |o: Outcome| {
            if err <= p.success_tolerance {
                Outcome::Success
            } else {
                o
            }
        };
        let end = match report {
            None => break or_success(Outcome::NoContact),
            Some(r) => r.end,
        };
        match end {
            PushEnd::ForceLimit { .. } if moved <= p.success_tolerance => {
                break or_success(Outcome::Stuck);
            }
            PushEnd::TravelLimit { .. } => break or_success(Outcome::TravelLimit),
            PushEnd::TimeLimit { .. } => break or_success(Outcome::TimeLimit),
            _ if err <= p.aim_tolerance => break Outcome::Success,
            _ => {}
        }
        if retries >= p.max_retries {
            break or_success(match end {
                PushEnd::Completed => Outcome::MissedTarget,
                PushEnd::ForceLimit { .. } => Outcome::ForceLimit,
                _ => Outcome::RetriesExhausted,
            });
        }
        retries += 1;
    };
    let last = final_scan_particle(&attempts, &current, &initial);
    let final_error = last.map_or(f64::NAN, |q| {
        (q[0] - req.target[0]).hypot(q[1] - req.target[1])
    });
    let push_distance = last.map_or(f64::NAN, |q| (q[0] - initial[0]).hypot(q[1] - initial[1]));
    let max_force = probe.trace.iter().map(|s| s.force_n).fold(0.0, f64::max);
    let t_end = probe.now();
    Ok(TaskReport {
        outcome,
        success: outcome == Outcome::Success,
        final_error_m: final_error,
        retries,
        push_distance_m: push_distance,
        stage_push_distance_m: stage_distance,
        max_normal_force_n: max_force,
        force_tracking_pp_n: tracking,
        force_reference_n: (spec.strategy == Strategy::Force).then_some(spec.force_reference),
        instrument_time_s: t_end - ctx.t0,
        initial_particle_m: initial,
        final_particle_m: last,
        parks,
        attempts,
        trace: probe.trace,
        initial_scan,
        final_scan,
        looks,
    })
}

/// The particle in the final image: the last attempt's re-detection (or the first image's
/// when nothing was pushed).
fn final_scan_particle(
    attempts: &[Attempt],
    current: &Particle,
    initial: &[f64; 3],
) -> Option<[f64; 3]> {
    match attempts.last() {
        None => Some(*initial),
        Some(a) => a.found_m.map(|q| [q[0], q[1], current.radius]),
    }
}
