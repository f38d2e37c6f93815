//! The outputs of one simulated pushing task as plain data, no files: the `report.json` body
//! ([`ReportJson`]), the `report.md` text ([`report_md`]) and the `trace.csv` columns
//! ([`trace_columns`]): the controller's trace per control tick with the ground truth of the
//! pushed particle aligned to it ([`align_truth`]). The binary writes them.
//!
//! `trace.csv` columns, in file order (SI units):
//!
//! | column | unit | what |
//! | --- | --- | --- |
//! | `t_s` | s | instrument time of the control tick |
//! | `stage_x_m`, `stage_y_m`, `stage_z_m` | m | measured stage position |
//! | `setpoint_x_m`, `setpoint_y_m`, `setpoint_z_m` | m | stage set-point |
//! | `force_n` | N | tared measured force |
//! | `phase` | – | controller phase, one of the labels of [`PHASES`] |
//! | `true_particle_x_m`, `true_particle_y_m` | m | true centre of the pushed particle (only when known on every row) |
//! | `true_mode` | – | simulator motion mode of the pushed particle (`nanopush_sim::Mode` labels) |

use crate::TruthSample;
use crate::harness::{SimTask, TaskSpec};
use crate::monte_carlo::{outcome_name, strategy_name};
use nanopush_controller::park::Park;
use nanopush_controller::probe::{Phase, Sample};
use nanopush_controller::push::{ContactOutcome, PushEnd};
use nanopush_controller::task::{Attempt, Outcome};
use nanopush_imaging::tapping::{Column, ColumnValues};
use nanopush_physics::params::Strategy;
use nanopush_sim::Mode;
use serde::Serialize;

/// The controller phases with their labels in `trace.csv`, in code order.
pub const PHASES: [(Phase, &str); 5] = [
    (Phase::Tare, "tare"),
    (Phase::Approach, "approach"),
    (Phase::Travel, "travel"),
    (Phase::ContactSearch, "contact_search"),
    (Phase::Push, "push"),
];

/// The code of `phase` in the `phase` column: its index in [`PHASES`].
pub fn phase_code(phase: Phase) -> u8 {
    PHASES.iter().position(|(p, _)| *p == phase).unwrap_or(0) as u8
}

/// A ground-truth record at or before a tick's time `t` (s) within this margin, s, belongs to
/// that tick (the simulator and the controller compute the same times by different sums).
pub const TICK_TIME_TOLERANCE_S: f64 = 1e-12;

/// The ground truth of the pushed particle at the controller's ticks ([`align_truth`]).
#[derive(Debug, Clone, PartialEq)]
pub struct AlignedTruth {
    /// True centre x of the pushed particle at each tick, m (substrate frame: stage + drift).
    pub particle_x_m: Vec<f64>,
    /// True centre y, m.
    pub particle_y_m: Vec<f64>,
    /// The simulator's motion mode of the pushed particle at each tick.
    pub mode: Vec<Mode>,
}

/// Aligns the simulator's ground truth to the controller's ticks at times `ticks_s` (s,
/// non-decreasing). The records of `truth` (time-ordered) up to a tick's time (within
/// [`TICK_TIME_TOLERANCE_S`]) are consumed at that tick:
///
/// - the centre is `start_m` (x, y, m) until a record of the tip on `particle` gives the
///   particle's position, then it is carried to later ticks until the next such record (the
///   simulator reports a particle only while the tip touches it);
/// - the mode is that of the tick's last record if the record concerns `particle` (or both are
///   `None`), [`Mode::Free`] otherwise or when the tick has no record.
pub fn align_truth(
    ticks_s: &[f64],
    truth: &[TruthSample],
    particle: Option<usize>,
    start_m: [f64; 2],
) -> AlignedTruth {
    let mut centre = start_m;
    let mut k = 0;
    let mut out = AlignedTruth {
        particle_x_m: Vec::with_capacity(ticks_s.len()),
        particle_y_m: Vec::with_capacity(ticks_s.len()),
        mode: Vec::with_capacity(ticks_s.len()),
    };
    for &t in ticks_s {
        let mut mode = Mode::Free;
        while k < truth.len() && truth[k].t <= t + TICK_TIME_TOLERANCE_S {
            let g = &truth[k];
            if g.particle.is_some() && g.particle == particle {
                centre = [g.particle_position[0], g.particle_position[1]];
            }
            mode = if g.particle == particle {
                g.mode
            } else {
                Mode::Free
            };
            k += 1;
        }
        out.particle_x_m.push(centre[0]);
        out.particle_y_m.push(centre[1]);
        out.mode.push(mode);
    }
    out
}

/// The pushed particle's true centre (x, y), m, in the first scan's ground truth; NaN without
/// a pushed particle or a scan.
fn initial_centre(task: &SimTask) -> [f64; 2] {
    task.particle
        .and_then(|i| {
            task.scans
                .first()?
                .truth
                .particles
                .iter()
                .find(|p| p.index == i)
        })
        .map_or([f64::NAN; 2], |p| p.position)
}

/// The `trace.csv` columns of a task (the table in the module docs): the controller's trace,
/// one row per control tick, with the ground truth aligned to it ([`align_truth`], starting
/// from the pushed particle's centre in the first scan's truth). The true-centre columns are
/// left out when the centre is unknown on some row (no pushed particle).
pub fn trace_columns(task: &SimTask) -> Vec<Column> {
    let tr = &task.report.trace;
    let col = |f: &dyn Fn(&Sample) -> f64| tr.iter().map(f).collect::<Vec<f64>>();
    let mut cols = vec![Column::f64("t_s", "s", "instrument time", col(&|s| s.t_s))];
    let stage = [
        ("stage_x_m", "measured stage x"),
        ("stage_y_m", "measured stage y"),
        ("stage_z_m", "measured stage z"),
    ];
    for (i, (name, what)) in stage.into_iter().enumerate() {
        cols.push(Column::f64(name, "m", what, col(&|s| s.stage_m[i])));
    }
    let setpoint = [
        ("setpoint_x_m", "stage set-point x"),
        ("setpoint_y_m", "stage set-point y"),
        ("setpoint_z_m", "stage set-point z"),
    ];
    for (i, (name, what)) in setpoint.into_iter().enumerate() {
        cols.push(Column::f64(name, "m", what, col(&|s| s.setpoint_m[i])));
    }
    cols.push(Column::f64(
        "force_n",
        "N",
        "tared measured force",
        col(&|s| s.force_n),
    ));
    cols.push(Column {
        name: "phase",
        unit: "",
        description: "what the controller was doing",
        values: ColumnValues::Label {
            codes: tr.iter().map(|s| phase_code(s.phase)).collect(),
            labels: PHASES.iter().map(|(_, name)| *name).collect(),
        },
    });
    let times: Vec<f64> = tr.iter().map(|s| s.t_s).collect();
    let truth = align_truth(&times, &task.truth, task.particle, initial_centre(task));
    if truth
        .particle_x_m
        .iter()
        .chain(&truth.particle_y_m)
        .all(|v| v.is_finite())
    {
        cols.push(Column::f64(
            "true_particle_x_m",
            "m",
            "true centre x of the pushed particle (simulator, substrate frame: stage + drift)",
            truth.particle_x_m,
        ));
        cols.push(Column::f64(
            "true_particle_y_m",
            "m",
            "true centre y of the pushed particle (simulator, substrate frame: stage + drift)",
            truth.particle_y_m,
        ));
    }
    cols.push(Column {
        name: "true_mode",
        unit: "",
        description: "simulator motion mode of the pushed particle",
        values: ColumnValues::Label {
            codes: truth.mode.iter().map(|m| m.code()).collect(),
            labels: Mode::ALL.iter().map(|m| m.as_str()).collect(),
        },
    });
    cols
}

/// The definition of `force_tracking_pp_n` written into `report.json`
/// (`nanopush_controller::push::PushReport::tracking_pp_n`).
pub const FORCE_TRACKING: &str = "controller II's force tracking error, N, peak-to-peak: in each \
constant-force push, e_k = F_meas,k - F_ref over the control-tick samples (tared measured force, \
10 ms apart) from the first sample after the shearing point E on the other side of F_ref (the \
force first reaching F_ref; if it never crosses, the first sample within max(3 sigma_F, 1 nN) \
of F_ref) to the last sample \
of a tick that still advanced the path toward C (the push proper: not the stage's stop at C, nor \
the N_loss samples of a contact-loss run); the value is max(e) - min(e), and the \
task reports the largest over its pushes; null for controller I or when no push reached F_ref";

/// The `report.json` body of one task: the controller's report (SI, units in the key names)
/// and the simulator's ground truth.
#[derive(Debug, Clone, Serialize)]
pub struct ReportJson<'a> {
    /// `outcome` is success (the particle within the tolerance of T in the final image).
    pub success: bool,
    /// How the task ended.
    pub outcome: Outcome,
    /// |P_final − T| in the final image, m (NaN, written null, if the particle was lost).
    pub final_error_m: f64,
    /// |true final centre − T| in the stage frame (simulator), m.
    pub true_final_error_m: f64,
    /// Re-pushes after the first push (a count).
    pub retries: u32,
    /// Particle displacement between the first and the final image, m.
    pub push_distance_m: f64,
    /// Stage travel along û from E to the end, summed over the pushes, m.
    pub stage_push_distance_m: f64,
    /// Largest tared normal force of the task, N.
    pub max_normal_force_n: f64,
    /// Controller II's force tracking error, peak-to-peak, N ([`FORCE_TRACKING`]).
    pub force_tracking_pp_n: Option<f64>,
    /// Controller II's force reference F_ref, N (null for controller I).
    pub force_reference_n: Option<f64>,
    /// How `force_tracking_pp_n` is computed (text).
    pub force_tracking_description: &'static str,
    /// Instrument time of the whole task, s.
    pub instrument_time_s: f64,
    /// `height` (controller I) or `force` (controller II).
    pub strategy: &'static str,
    /// Target T, stage (x, y), m.
    pub target_m: [f64; 2],
    /// The particle chosen in the first image: stage (x, y) and its radius R_est, m.
    pub initial_particle_m: [f64; 3],
    /// The particle in the final image: (x, y, R_est), m (null if not found).
    pub final_particle_m: Option<[f64; 3]>,
    /// The pushed particle's true final centre, stage frame (x, y), m (null if picked up).
    pub true_final_particle_m: Option<[f64; 2]>,
    /// Every push attempt (positions m, forces N, times s).
    pub attempts: &'a [Attempt],
    /// Every auto-park (positions m, forces N).
    pub parks: &'a [Park],
}

/// The `report.json` body of `task`, run for `spec`.
pub fn report_json<'a>(spec: &TaskSpec, task: &'a SimTask) -> ReportJson<'a> {
    let r = &task.report;
    ReportJson {
        success: r.success,
        outcome: r.outcome,
        final_error_m: r.final_error_m,
        true_final_error_m: task.true_error_m,
        retries: r.retries,
        push_distance_m: r.push_distance_m,
        stage_push_distance_m: r.stage_push_distance_m,
        max_normal_force_n: r.max_normal_force_n,
        force_tracking_pp_n: r.force_tracking_pp_n,
        force_reference_n: r.force_reference_n,
        force_tracking_description: FORCE_TRACKING,
        instrument_time_s: r.instrument_time_s,
        strategy: strategy_name(spec.strategy),
        target_m: spec.target,
        initial_particle_m: r.initial_particle_m,
        final_particle_m: r.final_particle_m,
        true_final_particle_m: task.true_final_m,
        attempts: &r.attempts,
        parks: &r.parks,
    }
}

/// The `report.md` text of `task`, run for `spec`: outcome, errors, forces and time in
/// µm/nm/nN/s for people, the before/after images (`before.png`, `after.png`), the force
/// figure (`force.svg`) and a table of the attempts.
pub fn report_md(spec: &TaskSpec, task: &SimTask) -> String {
    let r = &task.report;
    let nm = nm_or_lost;
    let mut s = String::new();
    s.push_str("# nanopush pushing task\n\n");
    s.push_str(&format!(
        "- outcome: **{}** (success: {})\n- strategy: {}\n- target: ({:.4}, {:.4}) µm\n",
        outcome_name(r.outcome),
        r.success,
        strategy_name(spec.strategy),
        spec.target[0] * 1e6,
        spec.target[1] * 1e6
    ));
    s.push_str(&format!(
        "- final error (image): {}; true final error (simulator): {}\n",
        nm(r.final_error_m),
        nm(task.true_error_m)
    ));
    s.push_str(&format!(
        "- retries: {}; particle moved {} (image), stage push travel {}\n",
        r.retries,
        nm(r.push_distance_m),
        nm(r.stage_push_distance_m)
    ));
    s.push_str(&format!(
        "- largest normal force: {:.1} nN; force tracking (peak-to-peak): {}\n",
        r.max_normal_force_n * 1e9,
        match (r.force_tracking_pp_n, spec.strategy) {
            (Some(v), _) => format!(
                "{:.1} nN (F_ref {:.1} nN)",
                v * 1e9,
                r.force_reference_n.unwrap_or(f64::NAN) * 1e9
            ),
            (None, Strategy::Height) => "n/a (constant height)".to_string(),
            (None, Strategy::Force) => "not measured (F_ref never reached)".to_string(),
        }
    ));
    s.push_str(&format!(
        "- instrument time: {:.1} s (what the task would take on the instrument)\n\n",
        r.instrument_time_s
    ));
    s.push_str(
        "## Images\n\nBefore | After\n---|---\n![before](before.png) | ![after](after.png)\n\n",
    );
    s.push_str("## Force trace\n\n![force](force.svg)\n\n");
    s.push_str(
        "## Attempts\n\nP: the particle centre the push was planned on; A: the approach point; \
         B: the contact point (stage x, y, µm); travel: stage travel after the shearing point E.\n\n\
         | # | P (µm) | A (µm) | pushing height z (µm) | contact B | push end | travel (nm) | max force (nN) |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for (i, a) in r.attempts.iter().enumerate() {
        let um = |p: [f64; 2]| format!("({:.4}, {:.4})", p[0] * 1e6, p[1] * 1e6);
        let contact = match a.contact {
            ContactOutcome::Contact { b_m, force_n, .. } => {
                format!("{} at {:.1} nN", um(b_m), force_n * 1e9)
            }
            ContactOutcome::NoContact { travel_m } => {
                format!("none within {:.0} nm", travel_m * 1e9)
            }
        };
        let (end, travel, force) = match &a.push {
            None => ("-".to_string(), "-".to_string(), "-".to_string()),
            Some(p) => (
                push_end_text(&p.end),
                format!("{:.0}", p.travel_after_shear_m * 1e9),
                format!("{:.1}", p.max_force_n * 1e9),
            ),
        };
        s.push_str(&format!(
            "| {} | {} | {} | {:.4} | {} | {} | {} | {} |\n",
            i,
            um(a.particle_m),
            um(a.start_m),
            a.push_z_m * 1e6,
            contact,
            end,
            travel,
            force
        ));
    }
    s
}

/// The outputs of one task without the images ([`task_files`]).
#[derive(Debug, Clone)]
pub struct TaskFiles<'a> {
    /// The `report.json` body.
    pub json: ReportJson<'a>,
    /// The `report.md` text.
    pub markdown: String,
    /// The `trace.csv` columns.
    pub trace: Vec<Column>,
}

/// [`report_json`], [`report_md`] and [`trace_columns`] of `task`, run for `spec`.
pub fn task_files<'a>(spec: &TaskSpec, task: &'a SimTask) -> TaskFiles<'a> {
    TaskFiles {
        json: report_json(spec, task),
        markdown: report_md(spec, task),
        trace: trace_columns(task),
    }
}

/// How a push ended, for people (positions µm, forces nN, lengths nm, times s).
pub fn push_end_text(end: &PushEnd) -> String {
    match *end {
        PushEnd::Completed => "completed".to_string(),
        PushEnd::ContactLost { d_m, slipped_off } => format!(
            "contact lost at D ({:.4}, {:.4}) µm{}",
            d_m[0] * 1e6,
            d_m[1] * 1e6,
            if slipped_off { ", tip slipped off" } else { "" }
        ),
        PushEnd::ForceLimit { value_n, limit_n } => format!(
            "force limit: {:.1} nN > {:.1} nN",
            value_n * 1e9,
            limit_n * 1e9
        ),
        PushEnd::TravelLimit { travel_m, limit_m } => format!(
            "travel limit: {:.0} nm > {:.0} nm",
            travel_m * 1e9,
            limit_m * 1e9
        ),
        PushEnd::TimeLimit { t_s } => format!("time limit at {t_s:.1} s"),
    }
}

/// "1 retry" / "N retries".
pub fn retries_text(n: u32) -> String {
    if n == 1 {
        "1 retry".to_string()
    } else {
        format!("{n} retries")
    }
}

/// A length `v` (m) in nm with one decimal, or "not found" for a non-finite value (a
/// particle lost from the image).
pub fn nm_or_lost(v: f64) -> String {
    if v.is_finite() {
        format!("{:.1} nm", v * 1e9)
    } else {
        "not found".to_string()
    }
}

#[cfg(test)]
mod tests;
