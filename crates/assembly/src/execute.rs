//! Executing a plan on any [`Instrument`]: each leg is one pushing task of
//! `nanopush_controller::run_task_with` (find the particle, push with its retry loop, verify
//! after each push: by a local scan of a few lines with `locate = "lines"`, the task's image
//! when the lines cannot decide), with every commanded coordinate corrected by the drift the
//! filter predicts for the moment it is used, a local scan of a reference particle after every
//! task to update the filter, and a correction task whenever the verified position misses the
//! target by more than the tolerance (re-planned around the others when the straight way is no
//! longer clear; a target whose particle is lost, stuck or cut off is offered to a spare). A
//! full overview image is taken only when the local looks lose the particle.
//!
//! The plan frame is the stage frame at the reference time t₀ (the first reference scan):
//! a point fixed on the substrate at plan position p appears at stage position p − Δd(t),
//! Δd(t) = d(t) − d(t₀) the drift since t₀ ([`crate::drift`]).
//!
//! The state between steps is [`Progress`] (serialisable): a front end saves it after every
//! step and a run resumes from it without redoing finished legs.

use nanopush_controller::task::{
    KeepClear, Looks, Outcome, ParticleSelector, PushSpec, TaskError, TaskReport, TaskRequest,
    find_particle, run_task_with,
};
use nanopush_controller::{ControllerParams, Phase, Probe};
use nanopush_image::{DetectOptions, Particle, detect};
use nanopush_instrument::{Instrument, InstrumentError, Scan, ScanRequest};
use nanopush_physics::params::Locate;
use serde::{Deserialize, Serialize};

pub use nanopush_analysis::Predictor;

use crate::drift::{DriftFilter, DriftModel};
use crate::plan::{Body, Order, Plan, PlanError, PlanSettings, leg_is_clear, plan};

/// A square frame: centre, side, pixels per line, time per pixel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// Side S, m.
    pub size_m: f64,
    /// Pixels N per line.
    pub pixels: usize,
    /// Time per pixel and direction, s.
    pub pixel_time_s: f64,
}

impl Frame {
    fn at(&self, centre: [f64; 2]) -> ScanRequest {
        ScanRequest::square(centre, self.size_m, self.pixels, self.pixel_time_s)
    }
}

/// How an assembly runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// Correct commands by the predicted drift (false: the filter still runs, for the report,
    /// but commands use the plan frame as stage coordinates).
    pub compensate: bool,
    /// A placed particle further than this from its target is pushed again, m.
    pub tolerance_m: f64,
    /// Correction tasks allowed per move.
    pub max_corrections: u32,
    /// Spare particles a target may be given after its own was lost, stuck or cut off.
    pub max_replacements: u32,
    /// The overview image: centre of the field, m, and its frame.
    pub field_centre_m: [f64; 2],
    /// The overview frame (the whole field).
    pub overview: Frame,
    /// The local scan of the reference particle.
    pub reference_scan: Frame,
    /// The drift filter.
    pub drift: DriftModel,
    /// Plan geometry.
    pub plan: PlanSettings,
    /// Assignment rule.
    pub order: Order,
    /// How each task finds its particle and verifies its pushes (`controller.locate` of the
    /// tasks): a local scan of a few lines, or the task's image.
    pub locate: Locate,
}

/// What a task needs besides the plan: the push settings and the controller parameters.
pub struct TaskContext<'a> {
    /// Push settings of every task.
    pub push: PushSpec,
    /// The controller.
    pub controller: &'a ControllerParams,
    /// The predictive display, if any.
    pub predictor: Option<&'a Predictor>,
}

impl TaskContext<'_> {
    /// The controller of the assembly's tasks: the context's, finding and verifying by the
    /// settings' `locate`.
    fn task_controller(&self, s: &Settings) -> ControllerParams {
        ControllerParams {
            locate: s.locate,
            ..self.controller.clone()
        }
    }

    /// Duration of one task image, s (2·N²·T_px of `controller.image_*`).
    fn image_time(&self) -> f64 {
        let n = self.controller.image_pixels as f64;
        2.0 * n * n * self.controller.image_pixel_time
    }
}

/// One executed task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Step {
    /// Index of the move in the plan.
    pub move_index: usize,
    /// Leg of the move (0-based; the last leg ends on the target).
    pub leg: usize,
    /// Particle index (the plan's).
    pub particle: usize,
    /// A correction of the same leg (the verification missed).
    pub correction: bool,
    /// The leg's end in the plan frame, m.
    pub goal_m: [f64; 2],
    /// The target commanded to the task (stage frame), m.
    pub commanded_m: [f64; 2],
    /// Where the particle was believed to be before the task (plan frame), m.
    pub before_m: [f64; 2],
    /// Where the verification placed it (plan frame), m; None when it was lost.
    pub after_m: Option<[f64; 2]>,
    /// |after − goal|, m (NaN when lost).
    pub error_m: f64,
    /// The task's outcome.
    pub outcome: Outcome,
    /// Push attempts of the task.
    pub pushes: u32,
    /// Re-pushes inside the task.
    pub retries: u32,
    /// Instrument time at the end of the step (after the reference scan), s.
    pub t_end_s: f64,
    /// The drift offset Δd the filter estimates at the end of the step, m.
    pub drift_offset_m: [f64; 2],
}

/// The state of an assembly between steps (what a run folder keeps).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    /// The targets, plan frame, m.
    pub targets_m: Vec<[f64; 2]>,
    /// The particles detected in the overview (plan frame, m) — updated as they move.
    pub bodies: Vec<Body>,
    /// The reference particle (index into `bodies`).
    pub reference: usize,
    /// The plan.
    pub plan: Plan,
    /// The drift filter.
    pub filter: DriftFilter,
    /// Next move.
    pub next_move: usize,
    /// Next leg of that move.
    pub next_leg: usize,
    /// Corrections spent on the current move.
    pub corrections: u32,
    /// Remaining legs of the current move when it was re-routed (plan frame, m).
    pub reroute_m: Option<Vec<[f64; 2]>>,
    /// Every executed task.
    pub steps: Vec<Step>,
    /// Instrument time at the start, s.
    pub t_start_s: f64,
    /// Time from a task's start to the middle of its first image, s (learnt).
    pub image_delay_s: f64,
    /// Time from a task's start to the end of its last push, s (learnt).
    pub push_delay_s: f64,
    /// Moves given up (blocked after a deviation, particle lost, task refused), with the
    /// reason.
    pub abandoned: Vec<(usize, String)>,
    /// Reference scans that did not find the reference.
    pub reference_misses: u32,
    /// Moves appended as the second try of a move that had no clear path (indices into the
    /// plan's moves; such a move is given up, not deferred again, if its way is still blocked).
    #[serde(default)]
    pub deferred: Vec<usize>,
}

/// Why an assembly stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum AssemblyError {
    /// The pattern cannot be built.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The overview shows no particle that can serve as the reference.
    #[error("the overview image shows {0} particles and none can serve as a drift reference")]
    NoReference(usize),
    /// The reference particle was not found in its local scan.
    #[error("the reference particle was not found in its local scan at ({x:.3e}, {y:.3e}) m")]
    ReferenceLost {
        /// Stage x, m.
        x: f64,
        /// Stage y, m.
        y: f64,
    },
    /// A task failed (not an outcome: an instrument fault).
    #[error(transparent)]
    Task(#[from] TaskError),
    /// The instrument failed outside a task.
    #[error(transparent)]
    Instrument(#[from] InstrumentError),
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn nearest(found: &[Particle], at: [f64; 2]) -> Option<&Particle> {
    found
        .iter()
        .min_by(|a, b| dist([a.x, a.y], at).total_cmp(&dist([b.x, b.y], at)))
}

/// Takes the overview image and detects the particles (stage frame).
pub fn overview<I: Instrument>(
    inst: &mut I,
    s: &Settings,
) -> Result<(Scan, Vec<Particle>), InstrumentError> {
    let scan = inst.scan(&s.overview.at(s.field_centre_m))?;
    let found = detect(&scan.map, &DetectOptions::default());
    Ok((scan, found))
}

/// The particle best suited as the drift reference: not touching the image border, its
/// local scan 1 µm inside the field with no other particle in it, at least 3 µm from every
/// target if possible (pushes stay clear of it), and of those the nearest the field centre.
fn choose_reference(found: &[Particle], targets: &[[f64; 2]], s: &Settings) -> Option<usize> {
    let lonely = |i: usize| {
        let p = &found[i];
        found.iter().enumerate().all(|(j, q)| {
            j == i
                || dist([p.x, p.y], [q.x, q.y])
                    > 0.5 * s.reference_scan.size_m * std::f64::consts::SQRT_2 + 2.0 * q.radius
        })
    };
    let margin = |i: usize| {
        targets
            .iter()
            .map(|t| dist([found[i].x, found[i].y], *t))
            .fold(f64::INFINITY, f64::min)
    };
    let half = 0.5 * s.reference_scan.size_m + 1e-6;
    let inside = |i: usize| {
        let p = &found[i];
        (0..2).all(|k| {
            let c = [p.x, p.y][k];
            c - half >= s.plan.field[0][k] && c + half <= s.plan.field[1][k]
        })
    };
    let centre = |i: usize| dist([found[i].x, found[i].y], s.field_centre_m);
    (0..found.len())
        .filter(|&i| !found[i].touches_border && lonely(i) && inside(i))
        .max_by(|&a, &b| {
            margin(a)
                .min(3e-6)
                .total_cmp(&margin(b).min(3e-6))
                .then(centre(b).total_cmp(&centre(a)))
        })
}

/// Moves the tip at its current height to `to` (x, y, m), at the controller's travel speed: off
/// the particle a scan left it over, so that the next task parks on bare substrate.
fn step_aside<I: Instrument>(
    inst: &mut I,
    to: [f64; 2],
    ctx: &TaskContext<'_>,
) -> Result<(), InstrumentError> {
    let mut probe = Probe::start(inst, ctx.push.interval)?;
    let z = probe.setpoint[2];
    let c = ctx.controller;
    probe.move_to(
        [to[0], to[1], z],
        c.travel_speed,
        c.settle_tolerance,
        1.0,
        Phase::Travel,
    )?;
    Ok(())
}

/// A free spot near the reference: the corner of its local scan frame (no other particle
/// within the frame, [`choose_reference`]), stage frame, m.
fn beside_reference(progress: &Progress, s: &Settings, t: f64) -> [f64; 2] {
    let r = progress.bodies[progress.reference].position;
    let o = progress.filter.offset_at(t);
    let h = 0.5 * s.reference_scan.size_m;
    [r[0] - o[0] - h, r[1] - o[1] - h]
}

/// Scans the reference around its predicted stage position and returns the measured offset
/// Δd = p_ref − s_ref (m) at the frame's middle time (s). With `locate = "lines"` a local scan
/// of the controller's few lines comes first (the reference's apex height `height`, m) and
/// the reference frame only when it cannot decide; otherwise the reference frame.
fn measure_reference<I: Instrument>(
    inst: &mut I,
    reference_m: [f64; 2],
    predicted_offset: [f64; 2],
    s: &Settings,
    controller: &ControllerParams,
    height: f64,
) -> Result<([f64; 2], f64, Particle), AssemblyError> {
    let at = [
        reference_m[0] - predicted_offset[0],
        reference_m[1] - predicted_offset[1],
    ];
    let lost = AssemblyError::ReferenceLost { x: at[0], y: at[1] };
    let (scan, p) = match s.locate {
        Locate::Lines => {
            // the fallback image of the look is the reference frame
            let c = ControllerParams {
                locate: Locate::Lines,
                image_size: s.reference_scan.size_m,
                image_pixels: s.reference_scan.pixels as u32,
                image_pixel_time: s.reference_scan.pixel_time_s,
                ..controller.clone()
            };
            let (scan, p, _) = find_particle(inst, &c, at, height)?;
            (scan, p.ok_or(lost)?)
        }
        Locate::Image => {
            let scan = inst.scan(&s.reference_scan.at(at))?;
            let found = detect(&scan.map, &DetectOptions::default());
            let p = *nearest(&found, at)
                .filter(|p| dist([p.x, p.y], at) < 0.5 * s.reference_scan.size_m)
                .ok_or(lost)?;
            (scan, p)
        }
    };
    let t = 0.5 * (scan.t_start + scan.t_end);
    Ok(([reference_m[0] - p.x, reference_m[1] - p.y], t, p))
}

/// Images the field, plans the assembly of `targets` (m, stage frame of the overview), takes
/// the first reference scan (t₀) and returns the progress at step 0 with the overview.
pub fn prepare<I: Instrument>(
    inst: &mut I,
    targets: &[[f64; 2]],
    ctx: &TaskContext<'_>,
    s: &Settings,
) -> Result<(Progress, Scan), AssemblyError> {
    let t_start = inst.now();
    let (scan, found) = overview(inst, s)?;
    let reference =
        choose_reference(&found, targets, s).ok_or(AssemblyError::NoReference(found.len()))?;
    let bodies: Vec<Body> = found
        .iter()
        .map(|p| Body {
            position: [p.x, p.y],
            radius: p.radius,
        })
        .collect();
    let plan = plan(&bodies, &[reference], targets, s.order, &s.plan)?;
    let mut bodies = bodies;
    // t₀: the plan frame is the stage frame when the reference is first scanned locally
    // t₀: measured as every later reference scan is, so that a difference between the ways of
    // locating does not enter the drift
    let height = 2.0 * bodies[reference].radius;
    let (_, t0, p) = measure_reference(
        inst,
        bodies[reference].position,
        [0.0; 2],
        s,
        ctx.controller,
        height,
    )?;
    bodies[reference].position = [p.x, p.y];
    let h = 0.5 * s.reference_scan.size_m;
    step_aside(inst, [p.x - h, p.y - h], ctx)?;
    let filter = DriftFilter::new(s.drift, t0);
    // first guesses (learnt from every task): a park, then the image; the push after it
    let image_delay = 10.0 + 0.5 * ctx.image_time();
    let push_delay = 20.0 + ctx.image_time();
    Ok((
        Progress {
            targets_m: targets.to_vec(),
            bodies,
            reference,
            plan,
            filter,
            next_move: 0,
            next_leg: 0,
            corrections: 0,
            reroute_m: None,
            steps: Vec::new(),
            t_start_s: t_start,
            image_delay_s: image_delay,
            push_delay_s: push_delay,
            abandoned: Vec::new(),
            reference_misses: 0,
            deferred: Vec::new(),
        },
        scan,
    ))
}

impl Progress {
    /// True when every move has been executed or abandoned.
    pub fn finished(&self) -> bool {
        self.next_move >= self.plan.moves.len()
    }

    /// The legs of the current move still to do (plan frame, m).
    fn legs(&self) -> Vec<[f64; 2]> {
        match &self.reroute_m {
            Some(r) => r.clone(),
            None => self.plan.moves[self.next_move].waypoints_m[self.next_leg..].to_vec(),
        }
    }

    /// The offset applied to a command used at time `t` (s): the filter's prediction, or 0
    /// without compensation, m.
    fn command_offset(&self, t: f64, s: &Settings) -> [f64; 2] {
        if s.compensate {
            self.filter.offset_at(t)
        } else {
            [0.0; 2]
        }
    }

    /// Puts the current move, its particle now at `from` (m), once more at the end of the plan
    /// with the single leg to `to` (its target, m; re-routed when its turn comes), and goes on
    /// to the next move. Refused (false, nothing changed) for a move that is itself such a
    /// second try, or the last move (nothing after it could clear the way).
    fn defer(&mut self, from: [f64; 2], to: [f64; 2]) -> bool {
        let k = self.next_move;
        if self.deferred.contains(&k) || k + 1 >= self.plan.moves.len() {
            return false;
        }
        let mut again = self.plan.moves[k].clone();
        again.from_m = from;
        again.waypoints_m = vec![to];
        self.deferred.push(self.plan.moves.len());
        self.plan.moves.push(again);
        self.advance_move();
        true
    }

    /// Gives the current move up with `reason` and, unless its target has had
    /// `max_replacements` spare particles already, appends a move that fills the target from
    /// the nearest spare that can reach it ([`crate::plan::spare_move`]; never a particle of
    /// the plan, the reference or one given up).
    fn give_up(&mut self, reason: String, s: &Settings) {
        let k = self.next_move;
        let target = self.plan.moves[k].target;
        self.abandoned.push((k, reason));
        self.advance_move();
        // the particles tried on this target (a deferred move's second try is the same one)
        let mut tried: Vec<usize> = self
            .plan
            .moves
            .iter()
            .filter(|m| m.target == target)
            .map(|m| m.particle)
            .collect();
        tried.sort_unstable();
        tried.dedup();
        if tried.len() > s.max_replacements as usize {
            return;
        }
        let mut taken = self.plan.assignment.clone();
        taken.push(self.reference);
        taken.extend(
            self.abandoned
                .iter()
                .map(|&(j, _)| self.plan.moves[j].particle),
        );
        let at = self.targets_m[target];
        if let Some(m) = crate::plan::spare_move(&self.bodies, &taken, target, at, &s.plan) {
            self.plan.assignment[target] = m.particle;
            self.plan.push_length_m += m.length_m();
            self.plan.moves.push(m);
        }
    }

    fn advance_move(&mut self) {
        self.next_move += 1;
        self.next_leg = 0;
        self.corrections = 0;
        self.reroute_m = None;
    }
}

/// Runs the next task of the plan (a leg, or a correction of it) and the reference scan after
/// it; `None` when the plan is finished. Returns the step and the task's report.
pub fn next_step<I: Instrument>(
    inst: &mut I,
    progress: &mut Progress,
    ctx: &TaskContext<'_>,
    s: &Settings,
) -> Result<Option<(Step, Option<TaskReport>)>, AssemblyError> {
    if progress.finished() {
        return Ok(None);
    }
    let mv = progress.plan.moves[progress.next_move].clone();
    let i = mv.particle;
    let mut legs = progress.legs();
    let before = progress.bodies[i].position;
    // re-plan on deviation: the straight way from where the particle is now must be clear
    if !leg_is_clear(&progress.bodies, i, legs[0], &s.plan) {
        match crate::plan::route_around(&progress.bodies, i, *legs.last().expect("legs"), &s.plan) {
            Some(r) => {
                legs = r;
                progress.reroute_m = Some(legs.clone());
            }
            None => {
                // the way may clear once the later moves have run
                if !progress.defer(before, *legs.last().expect("legs")) {
                    progress.give_up("no clear path after a deviation".into(), s);
                }
                return next_step(inst, progress, ctx, s);
            }
        }
    }
    let goal = legs[0];
    let last_leg = legs.len() == 1;
    let t = inst.now();
    let sel = progress.command_offset(t + progress.image_delay_s, s);
    let aim = progress.command_offset(t + progress.push_delay_s, s);
    let commanded = [goal[0] - aim[0], goal[1] - aim[1]];
    let request = TaskRequest {
        particle: ParticleSelector::Near {
            position_m: [before[0] - sel[0], before[1] - sel[1]],
            height_m: 2.0 * progress.bodies[i].radius,
        },
        target: commanded,
        push: ctx.push,
        // the other particles where the plan frame puts them now (stage frame at the push),
        // grown by the plan's margin: a retry that would sweep one ends the task instead
        keep_clear: progress
            .bodies
            .iter()
            .enumerate()
            .filter(|&(j, _)| j != i)
            .map(|(_, b)| KeepClear {
                centre_m: [b.position[0] - aim[0], b.position[1] - aim[1]],
                radius_m: b.radius + s.plan.margin,
            })
            .collect(),
    };
    let controller = ctx.task_controller(s);
    let task = run_task_with(inst, &request, &controller, ctx.predictor);
    let (report, after_stage) = match task {
        Ok(r) => {
            let f = r.final_particle_m.map(|q| {
                (
                    0.5 * (r.final_scan.t_start + r.final_scan.t_end),
                    [q[0], q[1]],
                )
            });
            (Some(r), f)
        }
        Err(TaskError::ParticleNotFound { .. }) => (None, None),
        Err(e) => {
            // a task that could not run (the drift took the push out of the stage's reach, a
            // park failed, the force limit tripped outside a push and the tip was retracted):
            // this move is given up with its reason, the others go on
            progress.give_up(e.to_string(), s);
            if let Err(e) = step_aside(inst, beside_reference(progress, s, inst.now()), ctx) {
                return Err(e.into());
            }
            return next_step(inst, progress, ctx, s);
        }
    };
    if let Some(r) = &report {
        // learn when a task uses its commands: the middle of its first image, the end of its
        // last push
        progress.image_delay_s = 0.5 * (r.initial_scan.t_start + r.initial_scan.t_end) - t;
        if let Some(last) = r.trace.iter().rev().find(|x| x.phase == Phase::Push) {
            progress.push_delay_s = last.t_s - t;
        }
    }
    // the reference scan updates the drift estimate
    let now = inst.now();
    let half = 0.5 * s.reference_scan.at([0.0; 2]).duration();
    let predicted = progress.filter.offset_at(now + half);
    let reference = progress.bodies[progress.reference];
    let height = 2.0 * reference.radius;
    match measure_reference(
        inst,
        reference.position,
        predicted,
        s,
        ctx.controller,
        height,
    ) {
        Ok((offset, t_ref, _)) => progress.filter.update(t_ref, offset),
        // the reference is not where the filter puts it (moved, or the estimate is off): the
        // filter keeps predicting from its last estimate
        Err(AssemblyError::ReferenceLost { .. }) => progress.reference_misses += 1,
        Err(e) => return Err(e),
    }
    let mut after = after_stage.map(|(tm, q)| {
        let o = progress.command_offset(tm, s);
        [q[0] + o[0], q[1] + o[1]]
    });
    let from_overview = after.is_none();
    if after.is_none() {
        // the local images lost the particle: one overview decides where it went
        let (scan, found) = overview(inst, s)?;
        // the slow axis steps +y: a row at y was imaged at t_start + (y − y_0)/S of the frame
        let row_time = |y: f64| {
            let f = ((y - scan.map.yoff) / s.overview.size_m).clamp(0.0, 1.0);
            scan.t_start + f * (scan.t_end - scan.t_start)
        };
        let o = progress.command_offset(row_time(before[1]), s);
        // not found before the push: where it was; lost after a push: toward the goal
        let from = if report.is_none() { before } else { goal };
        let expect = [from[0] - o[0], from[1] - o[1]];
        let claimed: Vec<[f64; 2]> = progress
            .bodies
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .map(|(_, b)| [b.position[0] - o[0], b.position[1] - o[1]])
            .collect();
        after = found
            .iter()
            .filter(|p| claimed.iter().all(|c| dist(*c, [p.x, p.y]) > p.radius))
            .filter(|p| dist([p.x, p.y], expect) <= 2.0 * p.radius + 100e-9)
            .min_by(|a, b| dist([a.x, a.y], expect).total_cmp(&dist([b.x, b.y], expect)))
            .map(|p| {
                let o = progress.command_offset(row_time(p.y), s);
                [p.x + o[0], p.y + o[1]]
            });
    }
    step_aside(inst, beside_reference(progress, s, inst.now()), ctx)?;
    let error = after.map_or(f64::NAN, |a| dist(a, goal));
    if let Some(a) = after {
        progress.bodies[i].position = a;
    }
    let step = Step {
        move_index: progress.next_move,
        leg: progress.next_leg,
        particle: i,
        correction: progress
            .steps
            .last()
            .is_some_and(|p| p.move_index == progress.next_move && p.leg == progress.next_leg),
        goal_m: goal,
        commanded_m: commanded,
        before_m: before,
        after_m: after,
        error_m: error,
        outcome: report.as_ref().map_or(Outcome::LostParticle, |r| r.outcome),
        pushes: report.as_ref().map_or(0, |r| r.attempts.len() as u32),
        retries: report.as_ref().map_or(0, |r| r.retries),
        t_end_s: inst.now(),
        drift_offset_m: progress.filter.offset_at(inst.now()),
    };
    progress.steps.push(step.clone());
    // a position from the overview (100 nm pixels) is not a verification: a correction task
    // images it locally (and pushes only if it misses)
    let missed = error.is_nan() || error > s.tolerance_m || (from_overview && last_leg);
    if step.outcome == Outcome::Stuck {
        // the force limit tripped and the particle did not move: pushing it again cannot help
        progress.give_up(
            "stuck: the force limit tripped and the particle did not move".into(),
            s,
        );
    } else if missed && after.is_some() && progress.corrections < s.max_corrections {
        progress.corrections += 1;
        // the leg again, from where the particle is (the next call checks the way)
    } else if missed && after.is_none() {
        progress.give_up("particle lost".into(), s);
    } else if last_leg {
        progress.advance_move();
    } else {
        // on to the next leg (an intermediate waypoint needs no more precision than the
        // clearance check of the next leg gives it)
        match &mut progress.reroute_m {
            Some(r) => {
                r.remove(0);
            }
            None => progress.next_leg += 1,
        }
        progress.corrections = 0;
    }
    Ok(Some((step, report)))
}

/// Looks again at the particle assigned to every target, the way the tasks look between
/// pushes (`locate` of the settings: a local scan of a few lines where the filter puts it, an
/// image when the lines cannot decide): its position in the plan frame (the detection
/// brought back by the drift offset at the frame's middle time), or `None` when it is not
/// found. The survey a driver's assembly is scored on: each look is as precise as a task's
/// verification, where an overview's 100 nm pixels are not.
pub fn survey<I: Instrument>(
    inst: &mut I,
    progress: &Progress,
    ctx: &TaskContext<'_>,
    s: &Settings,
) -> Result<Survey, AssemblyError> {
    let controller = ctx.task_controller(s);
    let mut looks = Looks::default();
    let mut found = Vec::with_capacity(progress.plan.assignment.len());
    for &b in &progress.plan.assignment {
        let body = progress.bodies[b];
        let o = progress.filter.offset_at(inst.now());
        let at = [body.position[0] - o[0], body.position[1] - o[1]];
        let (scan, q, l) = find_particle(inst, &controller, at, 2.0 * body.radius)?;
        looks += l;
        let o = progress.filter.offset_at(0.5 * (scan.t_start + scan.t_end));
        found.push(q.map(|q| [q.x + o[0], q.y + o[1]]));
    }
    Ok(Survey {
        found_m: found,
        looks,
    })
}

/// What [`survey`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct Survey {
    /// Per target, its particle in the plan frame (x, y, m), or `None` when not found.
    pub found_m: Vec<Option<[f64; 2]>>,
    /// The local scans and images it took.
    pub looks: Looks,
}

/// The placement of every target as the assembly believes it (plan frame): (target, particle,
/// distance from the target in m).
pub fn placements(progress: &Progress) -> Vec<(usize, usize, f64)> {
    progress
        .plan
        .assignment
        .iter()
        .enumerate()
        .map(|(t, &i)| {
            (
                t,
                i,
                dist(progress.bodies[i].position, progress.targets_m[t]),
            )
        })
        .collect()
}

/// Plans again from the overview positions (for callers that want a fresh plan on the
/// current layout).
pub fn replan(progress: &Progress, s: &Settings) -> Result<Plan, PlanError> {
    plan(
        &progress.bodies,
        &[progress.reference],
        &progress.targets_m,
        s.order,
        &s.plan,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::Move;

    fn progress(moves: usize) -> Progress {
        let mv = |k: usize| Move {
            particle: k,
            target: k,
            from_m: [k as f64 * 1e-6, 0.0],
            waypoints_m: vec![[k as f64 * 1e-6, 5e-6], [k as f64 * 1e-6, 6e-6]],
        };
        Progress {
            targets_m: (0..moves).map(|k| [k as f64 * 1e-6, 6e-6]).collect(),
            bodies: Vec::new(),
            reference: moves,
            plan: Plan {
                assignment: (0..moves).collect(),
                moves: (0..moves).map(mv).collect(),
                assignment_length_m: 0.0,
                push_length_m: 0.0,
            },
            filter: DriftFilter::new(
                DriftModel {
                    acceleration_noise: 1e-14,
                    measurement_noise: 3e-9,
                    velocity_prior: 1e-9,
                },
                0.0,
            ),
            next_move: 0,
            next_leg: 1,
            corrections: 2,
            reroute_m: None,
            steps: Vec::new(),
            t_start_s: 0.0,
            image_delay_s: 0.0,
            push_delay_s: 0.0,
            abandoned: Vec::new(),
            reference_misses: 0,
            deferred: Vec::new(),
        }
    }

    /// A move without a clear path goes once to the end of the plan, from where its particle
    /// is, straight to its target, and the next move runs; its second try, and a last move,
    /// are not deferred again.
    #[test]
    fn a_blocked_move_is_tried_once_more_after_the_others() {
        let mut p = progress(3);
        let (at, target) = ([0.1e-6, 5.2e-6], [0.0, 6e-6]);
        assert!(p.defer(at, target));
        assert_eq!((p.next_move, p.next_leg, p.corrections), (1, 0, 0));
        assert_eq!(p.plan.moves.len(), 4);
        let again = &p.plan.moves[3];
        assert_eq!((again.particle, again.target), (0, 0));
        assert_eq!(
            (again.from_m, again.waypoints_m.clone()),
            (at, vec![target])
        );
        assert_eq!(p.deferred, vec![3]);
        assert!(p.abandoned.is_empty());
        // moves 1 and 2 run; the second try of move 0 is not deferred again
        p.next_move = 3;
        assert!(!p.defer(at, target));
        assert_eq!((p.next_move, p.plan.moves.len()), (3, 4));
        // nor is the last move of a plan
        let mut last = progress(2);
        last.next_move = 1;
        assert!(!last.defer(at, target));
        assert_eq!(last.plan.moves.len(), 2);
    }
}
