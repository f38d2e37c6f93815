//! Automated assembly on the simulated AFM (`nanopush assemble`): a random initial layout, the
//! pattern planned on the overview image and built by `nanopush_assembly` through the
//! `Instrument` trait, the run folder written step by step (and resumable from it), and the
//! result scored against the simulator's ground truth.
//!
//! The folder: `before.gwy/.png` and `after.gwy/.png` (overview images), `frames/step_NNN.png`
//! (each task's verification image), `progress.png` (the progress as an animated PNG),
//! `plan.json`, `progress.json` and `sim_state.json` (what a
//! resumed run continues from), `report.json`.

use anyhow::Context;
use nanopush_assembly::execute::Settings;
use nanopush_assembly::{
    DriftModel, Frame, Pattern, PlanSettings, TaskContext, next_step, prepare,
};
pub use nanopush_assembly::{FORMS, Order, Progress};
use nanopush_imaging::sample::Sample;
use nanopush_instrument::Instrument;
use nanopush_physics::params::{SampleParticleParams, SampleSource, Setup, Strategy};
use nanopush_simafm::harness::SimSession;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

/// What to assemble and how.
#[derive(Debug, Clone, PartialEq)]
pub struct AssembleOptions {
    /// The pattern (`nanopush_assembly::FORMS`); a file form is read relative to the working
    /// directory.
    pub pattern: String,
    /// Correct commands by the estimated drift.
    pub compensate: bool,
    /// Assignment rule.
    pub order: Order,
    /// Seed of the random layout and the instrument's random streams.
    pub seed: u64,
    /// Continue the run in the folder (its progress and simulator state) instead of starting.
    pub resume: bool,
    /// Write into a folder holding another kind of output.
    pub force: bool,
}

/// `report.json`: the assembly scored on the simulator's ground truth, or on a driver's final
/// overview image (`scored_on`). Units in the keys.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AssemblyReport {
    /// What the errors are measured on: `ground_truth` (the simulated AFM) or
    /// `final_local_scans` (a driver: each assigned particle found again by a local scan the
    /// way the tasks verify, brought to the plan frame by the drift estimate), or
    /// `controller_estimate` (a driver's run that was stopped).
    pub scored_on: String,
    /// The pattern as given.
    pub pattern: String,
    /// Drift compensation on.
    pub compensated: bool,
    /// Assignment rule (`optimal` or `nearest`).
    pub order: Order,
    /// Seed of the run.
    pub seed: u64,
    /// Targets.
    pub requested: usize,
    /// Targets whose particle ended within `placed_within_m` of them.
    pub placed: usize,
    /// The distance that counts a target as placed, m (`controller.success_tolerance`).
    pub placed_within_m: f64,
    /// RMS over the targets of |particle position − target| on the substrate, m.
    pub rms_error_m: f64,
    /// Largest of those errors, m.
    pub max_error_m: f64,
    /// RMS error after removing the pattern's mean offset (the shape alone), m.
    pub rms_shape_error_m: f64,
    /// Each target's error, m.
    pub errors_m: Vec<f64>,
    /// Push attempts of all tasks.
    pub pushes: u32,
    /// Re-pushes inside tasks plus correction tasks.
    pub retries: u32,
    /// Tasks run (legs and corrections).
    pub tasks: usize,
    /// Instrument time from the overview image to the last step, s.
    pub instrument_time_s: f64,
    /// The filter's drift velocity (x, y), m/s.
    pub drift_estimate_m_per_s: [f64; 2],
    /// The simulated stage's drift velocity (x, y), m/s (null on a driver).
    pub drift_true_m_per_s: Option<[f64; 2]>,
    /// Particles not being pushed that moved by more than 1 nm during a step (ground truth;
    /// 0 when no push swept over another particle; null on a driver).
    pub disturbed: Option<usize>,
    /// Moves abandoned, with the reason.
    pub abandoned: Vec<(usize, String)>,
    /// Total push length of the plan, m.
    pub plan_push_length_m: f64,
    /// The run was interrupted before the end (resume it with `--resume`).
    pub interrupted: bool,
}

/// The simulator state a resumed run starts from (ground truth: particle positions, clock,
/// drift), written after every step.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct SimState {
    particles: Vec<SampleParticleParams>,
    t_s: f64,
    drift_m: [f64; 2],
    /// Sample index of each planned body.
    body_particle: Vec<Option<usize>>,
    seed: u64,
    disturbed: usize,
}

/// A finished (or interrupted) assembly.
#[derive(Debug, Clone)]
pub struct Assembled {
    /// The report.
    pub report: AssemblyReport,
    /// A few lines for the terminal.
    pub summary: String,
}

/// The assembly settings of a scenario.
pub fn settings(setup: &Setup, compensate: bool, order: Order) -> Settings {
    let a = &setup.assembly;
    let c = &setup.controller;
    let f = a.field_size;
    Settings {
        compensate,
        tolerance_m: a.tolerance,
        max_corrections: a.max_corrections,
        max_replacements: a.max_replacements,
        field_centre_m: [0.5 * f, 0.5 * f],
        overview: Frame {
            size_m: f,
            pixels: a.overview_pixels as usize,
            pixel_time_s: c.image_pixel_time,
        },
        reference_scan: Frame {
            size_m: a.reference_scan_size,
            pixels: a.reference_scan_pixels as usize,
            pixel_time_s: c.image_pixel_time,
        },
        drift: DriftModel {
            acceleration_noise: a.acceleration_noise,
            measurement_noise: a.measurement_noise,
            velocity_prior: a.velocity_prior,
        },
        plan: PlanSettings {
            tip_radius: setup.tip.radius,
            clearance: setup.simulation.clearance,
            margin: a.margin,
            field: [[0.0, 0.0], [f, f]],
            tolerance: a.tolerance,
        },
        order,
        locate: a.locate,
    }
}

/// The targets of `pattern` placed at the field centre (a file form read from disk).
pub fn targets(setup: &Setup, pattern: &str) -> anyhow::Result<Vec<[f64; 2]>> {
    let p = match Pattern::parse_inline(pattern)? {
        Some(p) => p,
        None => {
            let text = std::fs::read_to_string(pattern)
                .with_context(|| format!("cannot read the pattern file `{pattern}`"))?;
            if pattern.to_ascii_lowercase().ends_with(".json") {
                Pattern::from_json(&text)
            } else {
                Pattern::from_csv(&text)
            }
            .with_context(|| format!("pattern file `{pattern}`"))?
        }
    };
    let f = setup.assembly.field_size;
    Ok(p.place(setup.assembly.pitch, [0.5 * f, 0.5 * f]))
}

/// The band along the field's border a random layout leaves empty, m: an assembly drifts by
/// up to ~1.5 µm (0.14 nm/s for 3 h), and a particle near the stage-range edge would drift
/// out of the stage's reach.
pub const LAYOUT_EDGE_M: f64 = 2e-6;

/// The scenario of the simulated assembly: the field of `[assembly]`, the stage drift of
/// `assembly.drift_velocity`, and `assembly.particles` random particles (seeded) of the
/// scenario's radius, at least 500 nm apart, with those on a target's footprint or within
/// [`LAYOUT_EDGE_M`] of the border removed (a random layout leaves the targets free).
pub fn layout(setup: &Setup, targets: &[[f64; 2]], seed: u64) -> anyhow::Result<Setup> {
    let a = &setup.assembly;
    let mut s = setup.clone();
    s.stage.drift_velocity = a.drift_velocity;
    s.sample.field_size = [a.field_size; 2];
    s.sample.source = SampleSource::Random;
    s.sample.random_count = a.particles;
    s.sample.random_radius = setup.particle.radius;
    // 500 nm surface to surface: the overview's 100 nm pixels resolve every particle (closer
    // pairs merge into one grain, which the plan would take for one particle)
    s.sample.random_min_gap = 500e-9;
    s.sample.seed = seed;
    s.simulation.seed = seed ^ 0x5a5a;
    s.imaging.seed = seed ^ 0xa5a5;
    let sample = Sample::from_setup(&s).context("random layout")?;
    let keep = 2.0 * setup.particle.radius + a.margin;
    let edge = LAYOUT_EDGE_M;
    let f = a.field_size;
    s.sample.source = SampleSource::List;
    s.sample.particles = sample
        .particles
        .iter()
        .filter(|p| {
            p.position.iter().all(|&c| c >= edge && c <= f - edge)
                && targets
                    .iter()
                    .all(|t| (p.position[0] - t[0]).hypot(p.position[1] - t[1]) >= keep)
        })
        .map(as_params)
        .collect();
    Ok(s)
}

/// A sample particle as a scenario list entry.
fn as_params(p: &nanopush_imaging::sample::SampleParticle) -> SampleParticleParams {
    SampleParticleParams {
        x: p.position[0],
        y: p.position[1],
        radius: p.radius,
        fixed: p.fixed,
    }
}

fn truth_positions(session: &SimSession) -> Vec<[f64; 2]> {
    session
        .afm()
        .sample()
        .particles
        .iter()
        .map(|p| p.position)
        .collect()
}

/// Runs (or resumes) an assembly in `dir`. `stop` ends it after the step in flight
/// (progress saved); `on_step` sees the plan before the first step and each step after it
/// (a front end's progress line).
pub fn run(
    setup: &Setup,
    opts: &AssembleOptions,
    dir: &Path,
    stop: &AtomicBool,
    on_step: &mut dyn FnMut(&Progress),
) -> anyhow::Result<Assembled> {
    let (targets, s) = begin(setup, opts, dir)?;
    let sim_setup = layout(setup, &targets, opts.seed)?;
    let (mut session, mut progress, mut state) = if opts.resume {
        let progress: Progress = nanopush_io::read_json(dir.join("progress.json"), "progress")?;
        let state: SimState =
            nanopush_io::read_json(dir.join("sim_state.json"), "simulator state")?;
        let mut r = sim_setup.clone();
        r.sample.particles = state.particles.clone();
        let sample = Sample::from_setup(&r)?;
        let f = setup.assembly.field_size;
        let at = [0.5 * f, 0.5 * f, r.sample.stage_height + 5e-6];
        let session = SimSession::resumed(
            &r,
            sample,
            at,
            state.t_s,
            state.drift_m,
            state.seed.wrapping_add(progress.steps.len() as u64),
        )?;
        (session, progress, state)
    } else {
        let mut session = SimSession::new(&sim_setup, opts.seed, None)?;
        let push = session.push_spec(Strategy::Height);
        let predictor = nanopush_analysis_predictor(&sim_setup);
        let ctx = TaskContext {
            push,
            controller: &sim_setup.controller,
            predictor: predictor.as_ref(),
        };
        let (progress, before) = {
            let mut inst = session.instrument();
            prepare(&mut inst, &targets, &ctx, &s)?
        };
        crate::task::write_scan(&before, &dir.join("before"), "before the assembly")?;
        nanopush_io::write_json(&progress.plan, dir.join("plan.json"))?;
        let truth = truth_positions(&session);
        let drift = session.afm().drift();
        let body_particle = progress
            .bodies
            .iter()
            .map(|b| {
                let at = [b.position[0] + drift[0], b.position[1] + drift[1]];
                truth
                    .iter()
                    .enumerate()
                    .map(|(k, q)| (k, (q[0] - at[0]).hypot(q[1] - at[1])))
                    .filter(|(_, d)| *d < 2.0 * setup.particle.radius)
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .map(|(k, _)| k)
            })
            .collect();
        let state = SimState {
            particles: Vec::new(),
            t_s: 0.0,
            drift_m: [0.0; 2],
            body_particle,
            seed: opts.seed,
            disturbed: 0,
        };
        (session, progress, state)
    };
    let push = session.push_spec(Strategy::Height);
    let predictor = nanopush_analysis_predictor(session.setup());
    let controller = session.setup().controller.clone();
    let ctx = TaskContext {
        push,
        controller: &controller,
        predictor: predictor.as_ref(),
    };
    on_step(&progress);
    let mut interrupted = false;
    loop {
        if stop.load(Ordering::SeqCst) {
            interrupted = true;
            break;
        }
        let before = truth_positions(&session);
        let step = {
            let mut inst = session.instrument();
            next_step(&mut inst, &mut progress, &ctx, &s)?
        };
        let Some((step, report)) = step else {
            break;
        };
        let pushed = state.body_particle.get(step.particle).copied().flatten();
        let after = truth_positions(&session);
        state.disturbed += before
            .iter()
            .zip(&after)
            .enumerate()
            .filter(|(k, (a, b))| Some(*k) != pushed && (a[0] - b[0]).hypot(a[1] - b[1]) > 1e-9)
            .count();
        write_frame(dir, &progress, report.as_ref())?;
        state.particles = session
            .afm()
            .sample()
            .particles
            .iter()
            .map(as_params)
            .collect();
        state.t_s = session.afm().now();
        state.drift_m = session.afm().drift();
        nanopush_io::write_json(&progress, dir.join("progress.json"))?;
        nanopush_io::write_json(&state, dir.join("sim_state.json"))?;
        on_step(&progress);
    }
    let report = score(&session, &progress, &state, opts, setup, interrupted);
    if !interrupted {
        let mut inst = session.instrument();
        let (after, _) = nanopush_assembly::overview(&mut inst, &s)?;
        crate::task::write_scan(&after, &dir.join("after"), "after the assembly")?;
    }
    end(dir, &progress, setup, report)
}

/// Frame time of the progress animation, ms (the last frame is held [`ANIMATION_HOLD_MS`]).
pub const ANIMATION_FRAME_MS: u16 = 400;
/// How long the progress animation holds its last frame, ms.
pub const ANIMATION_HOLD_MS: u16 = 3000;

/// The progress of an assembly as an animated PNG at `path`: the plan frame's field with the
/// targets (rings) and the particles where the controller believed them (disks: green on
/// their target within `controller.success_tolerance`, orange the one pushed), one frame
/// before the first step and one after each step with its push drawn. What the controller
/// knew, not the simulator's truth, so it reads the same on a real instrument. Frames are
/// rendered and written one at a time.
pub fn write_animation(progress: &Progress, setup: &Setup, path: &Path) -> anyhow::Result<()> {
    // the positions before the first step: undo each step's move, newest first
    let mut at: Vec<[f64; 2]> = progress.bodies.iter().map(|b| b.position).collect();
    for step in progress.steps.iter().rev() {
        if let Some(p) = at.get_mut(step.particle) {
            *p = step.before_m;
        }
    }
    let f = setup.assembly.field_size;
    let tolerance = setup.controller.success_tolerance;
    let targets: Vec<([f64; 2], f64)> = progress
        .targets_m
        .iter()
        .map(|t| (*t, setup.particle.radius))
        .collect();
    let owner: Vec<Option<usize>> = (0..at.len())
        .map(|b| progress.plan.assignment.iter().position(|&k| k == b))
        .collect();
    let scene = |at: &[[f64; 2]], moving: Option<usize>, title: String, push| {
        let particles = at
            .iter()
            .enumerate()
            .map(|(b, p)| {
                let placed = owner[b]
                    .and_then(|t| progress.targets_m.get(t))
                    .is_some_and(|t| (p[0] - t[0]).hypot(p[1] - t[1]) <= tolerance);
                let mark = if Some(b) == moving {
                    nanopush_plot::Mark::Moving
                } else if placed {
                    nanopush_plot::Mark::Placed
                } else {
                    nanopush_plot::Mark::Other
                };
                (
                    *p,
                    progress
                        .bodies
                        .get(b)
                        .map_or(setup.particle.radius, |x| x.radius),
                    mark,
                )
            })
            .collect();
        nanopush_plot::SceneFigure {
            title,
            field_m: [0.0, 0.0, f, f],
            targets: targets.clone(),
            particles,
            push,
        }
    };
    let n = progress.steps.len();
    let frames = u32::try_from(n + 1).context("too many steps for one animation")?;
    let mut a =
        nanopush_plot::Animation::create(path, frames, ANIMATION_FRAME_MS, ANIMATION_HOLD_MS)?;
    a.add(&scene(
        &at,
        None,
        format!(
            "plan: {} targets, {} particles",
            progress.targets_m.len(),
            at.len()
        ),
        None,
    ))?;
    for (i, step) in progress.steps.iter().enumerate() {
        if let (Some(p), Some(after)) = (at.get_mut(step.particle), step.after_m) {
            *p = after;
        }
        let error = if step.error_m.is_finite() {
            format!("{:.0} nm from its goal", step.error_m * 1e9)
        } else {
            "lost".to_string()
        };
        a.add(&scene(
            &at,
            Some(step.particle),
            format!("step {}/{n}: particle {} {error}", i + 1, step.particle),
            Some((step.before_m, step.goal_m)),
        ))?;
    }
    a.finish()?;
    Ok(())
}

/// The start of a run in `dir`: the folder claimed (or resumed) with its `frames/`, the
/// pattern's targets and the scenario's assembly settings.
fn begin(
    setup: &Setup,
    opts: &AssembleOptions,
    dir: &Path,
) -> anyhow::Result<(Vec<[f64; 2]>, Settings)> {
    crate::claim_output(dir, "assemble", opts.force || opts.resume)?;
    std::fs::create_dir_all(dir.join("frames"))?;
    let targets = targets(setup, &opts.pattern)?;
    Ok((targets, settings(setup, opts.compensate, opts.order)))
}

/// The end of a run: `report.json`, the progress animation and the summary lines.
fn end(
    dir: &Path,
    progress: &Progress,
    setup: &Setup,
    report: AssemblyReport,
) -> anyhow::Result<Assembled> {
    nanopush_io::write_json(&report, dir.join("report.json"))?;
    write_animation(progress, setup, &dir.join("progress.png"))?;
    let summary = summary_text(&report);
    Ok(Assembled { report, summary })
}

/// The verification image of the latest step, `frames/step_NNN.gwy/.png`, when its task ran.
fn write_frame(
    dir: &Path,
    progress: &Progress,
    report: Option<&nanopush_controller::task::TaskReport>,
) -> anyhow::Result<()> {
    if let Some(r) = report {
        let n = progress.steps.len();
        crate::task::write_scan(
            &r.final_scan,
            &dir.join("frames").join(format!("step_{n:03}")),
            &format!("step {n}"),
        )?;
    }
    Ok(())
}

/// Runs (or resumes, from `progress.json`) an assembly on `inst`, an instrument nanopush does
/// not simulate (a driver such as the Nanonis one), in `dir`, behind the scenario's safety
/// limits: the plan, steps and files of [`run`] (no `sim_state.json`: the instrument keeps its
/// own state). Without a ground truth, `report.json` is scored on a final local scan of each
/// target's particle ([`nanopush_assembly::execute::survey`], `scored_on =
/// final_local_scans`; the overview after them is the `after` image), or, when `stop` ended
/// the run, on where the controller last saw each particle (`controller_estimate`).
pub fn run_on(
    inst: &mut dyn Instrument,
    setup: &Setup,
    opts: &AssembleOptions,
    dir: &Path,
    stop: &AtomicBool,
    on_step: &mut dyn FnMut(&Progress),
) -> anyhow::Result<Assembled> {
    let (targets, s) = begin(setup, opts, dir)?;
    let caps = inst.capabilities();
    let limits = nanopush_simafm::harness::task_limits(setup, &caps);
    let mut inst = nanopush_instrument::SafetyLimits::new(inst, limits);
    let push = nanopush_simafm::harness::push_spec(setup, &caps, Strategy::Height);
    let predictor = nanopush_analysis_predictor(setup);
    let ctx = TaskContext {
        push,
        controller: &setup.controller,
        predictor: predictor.as_ref(),
    };
    let mut progress = if opts.resume {
        nanopush_io::read_json::<Progress>(dir.join("progress.json"), "progress")?
    } else {
        let (progress, before) = prepare(&mut inst, &targets, &ctx, &s)?;
        crate::task::write_scan(&before, &dir.join("before"), "before the assembly")?;
        nanopush_io::write_json(&progress.plan, dir.join("plan.json"))?;
        nanopush_io::write_json(&progress, dir.join("progress.json"))?;
        progress
    };
    on_step(&progress);
    let mut interrupted = false;
    loop {
        if stop.load(Ordering::SeqCst) {
            interrupted = true;
            break;
        }
        let Some((_, report)) = next_step(&mut inst, &mut progress, &ctx, &s)? else {
            break;
        };
        write_frame(dir, &progress, report.as_ref())?;
        nanopush_io::write_json(&progress, dir.join("progress.json"))?;
        on_step(&progress);
    }
    let report = if interrupted {
        let errors: Vec<[f64; 2]> = progress
            .plan
            .assignment
            .iter()
            .zip(&progress.targets_m)
            .map(|(&b, t)| {
                progress.bodies.get(b).map_or([f64::NAN; 2], |q| {
                    [q.position[0] - t[0], q.position[1] - t[1]]
                })
            })
            .collect();
        report_of(&errors, &progress, opts, setup, true, "controller_estimate")
    } else {
        let survey = nanopush_assembly::execute::survey(&mut inst, &progress, &ctx, &s)?;
        let errors: Vec<[f64; 2]> = survey
            .found_m
            .iter()
            .zip(&progress.targets_m)
            .map(|(q, t)| q.map_or([f64::NAN; 2], |q| [q[0] - t[0], q[1] - t[1]]))
            .collect();
        let (after, _) = nanopush_assembly::overview(&mut inst, &s)?;
        crate::task::write_scan(&after, &dir.join("after"), "after the assembly")?;
        report_of(&errors, &progress, opts, setup, false, "final_local_scans")
    };
    end(dir, &progress, setup, report)
}

fn nanopush_analysis_predictor(setup: &Setup) -> Option<nanopush_assembly::execute::Predictor> {
    nanopush_assembly::execute::Predictor::new(setup)
}

/// Scores the assembly on the ground truth: each target's intended substrate position is its
/// plan-frame position plus the true drift at the plan's reference time t₀.
fn score(
    session: &SimSession,
    progress: &Progress,
    state: &SimState,
    opts: &AssembleOptions,
    setup: &Setup,
    interrupted: bool,
) -> AssemblyReport {
    let afm = session.afm();
    let t = afm.now();
    let d = afm.drift();
    let v = if t > 0.0 {
        [d[0] / t, d[1] / t]
    } else {
        [0.0; 2]
    };
    let t0 = progress.filter.t0_s;
    let truth = truth_positions(session);
    let errors: Vec<[f64; 2]> = progress
        .plan
        .assignment
        .iter()
        .zip(&progress.targets_m)
        .map(|(&b, tgt)| {
            let want = [tgt[0] + v[0] * t0, tgt[1] + v[1] * t0];
            match state.body_particle.get(b).copied().flatten() {
                Some(k) => [truth[k][0] - want[0], truth[k][1] - want[1]],
                None => [f64::NAN; 2],
            }
        })
        .collect();
    let mut r = report_of(&errors, progress, opts, setup, interrupted, "ground_truth");
    r.drift_true_m_per_s = Some(v);
    r.disturbed = Some(state.disturbed);
    r
}

/// The report of per-target error vectors (m; NaN for a target without its particle).
fn report_of(
    errors: &[[f64; 2]],
    progress: &Progress,
    opts: &AssembleOptions,
    setup: &Setup,
    interrupted: bool,
    scored_on: &str,
) -> AssemblyReport {
    let n = errors.len().max(1) as f64;
    let norms: Vec<f64> = errors.iter().map(|e| e[0].hypot(e[1])).collect();
    let rms = (norms.iter().map(|e| e * e).sum::<f64>() / n).sqrt();
    let mean = [
        errors.iter().map(|e| e[0]).sum::<f64>() / n,
        errors.iter().map(|e| e[1]).sum::<f64>() / n,
    ];
    let shape = (errors
        .iter()
        .map(|e| (e[0] - mean[0]).powi(2) + (e[1] - mean[1]).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    let within = setup.controller.success_tolerance;
    let pushes = progress.steps.iter().map(|s| s.pushes).sum();
    let corrections = progress.steps.iter().filter(|s| s.correction).count() as u32;
    AssemblyReport {
        scored_on: scored_on.to_string(),
        pattern: opts.pattern.clone(),
        compensated: opts.compensate,
        order: opts.order,
        seed: opts.seed,
        requested: progress.targets_m.len(),
        placed: norms.iter().filter(|e| **e <= within).count(),
        placed_within_m: within,
        rms_error_m: rms,
        max_error_m: norms.iter().cloned().fold(0.0, f64::max),
        rms_shape_error_m: shape,
        errors_m: norms,
        pushes,
        retries: progress.steps.iter().map(|s| s.retries).sum::<u32>() + corrections,
        tasks: progress.steps.len(),
        instrument_time_s: progress
            .steps
            .last()
            .map_or(0.0, |s| s.t_end_s - progress.t_start_s),
        drift_estimate_m_per_s: progress.filter.velocity(),
        drift_true_m_per_s: None,
        disturbed: None,
        abandoned: progress.abandoned.clone(),
        plan_push_length_m: progress.plan.push_length_m,
        interrupted,
    }
}

/// One progress line: the plan before the first step, then the last step's move, error and
/// the drift estimate.
pub fn progress_line(p: &Progress) -> String {
    let Some(s) = p.steps.last() else {
        return format!(
            "plan: {} targets, {} moves, {:.2} µm of pushing",
            p.targets_m.len(),
            p.plan.moves.len(),
            p.plan.push_length_m * 1e6
        );
    };
    let v = p.filter.velocity();
    format!(
        "move {}/{} leg {}{}: error {:.1} nm ({:?}), t = {:.0} s, drift ({:.3}, {:.3}) nm/s",
        s.move_index + 1,
        p.plan.moves.len(),
        s.leg,
        if s.correction { " (correction)" } else { "" },
        s.error_m * 1e9,
        s.outcome,
        s.t_end_s,
        v[0] * 1e9,
        v[1] * 1e9
    )
}

/// The terminal lines of a report.
pub fn summary_text(r: &AssemblyReport) -> String {
    format!(
        "assembled {} of {} targets within {:.0} nm (pattern {}, {} order, drift compensation {}): \
         RMS error {:.1} nm, max {:.1} nm, shape RMS {:.1} nm; {} tasks, {} pushes, {} retries, \
         {:.0} s of instrument time; drift estimate ({:.3}, {:.3}) nm/s{}; scored on {}{}",
        r.placed,
        r.requested,
        r.placed_within_m * 1e9,
        r.pattern,
        match r.order {
            Order::Optimal => "optimal",
            Order::Nearest => "nearest-first",
        },
        if r.compensated { "on" } else { "off" },
        r.rms_error_m * 1e9,
        r.max_error_m * 1e9,
        r.rms_shape_error_m * 1e9,
        r.tasks,
        r.pushes,
        r.retries,
        r.instrument_time_s,
        r.drift_estimate_m_per_s[0] * 1e9,
        r.drift_estimate_m_per_s[1] * 1e9,
        r.drift_true_m_per_s.map_or(String::new(), |v| format!(
            ", true ({:.3}, {:.3}) nm/s",
            v[0] * 1e9,
            v[1] * 1e9
        )),
        r.scored_on.replace('_', " "),
        if r.interrupted {
            "; interrupted (continue with --resume)"
        } else {
            ""
        }
    )
}
