//! Tapping-mode amplitude–distance curve A(d) (MODEL.md §9.1–9.2, the seed's Fig. 2).
//!
//! A point-mass cantilever driven at ω_d (default ω₀) above the flat substrate, with the tip
//! apex (radius r) at rest separation d. z is the tip deflection, positive up, so the surface
//! separation is D = d + z:
//!
//! ```text
//! m_t·z̈ + c·ż + k·z = (k·A₀/Q)·cos(ω_d·t) + F_ts(d + z)
//! F_ts(D) = −F_sp(D; r) − F_cap(D)                                      D ≥ z₀
//! F_ts(D) = (4/3)·E*_ts·√r·(z₀ − D)^(3/2) − F_sp(z₀; r) − F_cap(D)         D < z₀
//! ```
//!
//! F_ts is positive when repulsive; the law and the constants of the tip–substrate pair are
//! `nanopush_physics::tip_surface::TipSurface` (A_H by the `model.hamaker` rule). For each
//! rest separation on a grid (approach: d falling from 1.5·A₀ to 0; retract: back up),
//! starting from the previous point's final state and capillary-bridge flag, the lever is integrated for the settling cycles (default 5·Q), then
//! the first harmonic is locked in over 20 cycles: amplitude A, phase lag φ (z ≈ A·cos(ω_d·t − φ),
//! φ = π/2 free at resonance), the peak repulsive force and the mean force.
//!
//! **Steady state** ([`Settling`]). MODEL.md §9.2 settles each point for 5·Q cycles
//! ([`Settling::Cycles`], the reference: 520 cycles per point, ~10 s per default curve). The
//! default [`Settling::Shooting`] solves for the periodic orbit instead: Newton on the
//! one-period map from the previous point's orbit ([`steady_point`]), accepted when
//! converged to 10⁻⁷·A₀ and stable (Floquet multipliers inside the unit circle), then
//! locked in over one period; ~4–7 periods per point, ~20× less work. A point where it
//! fails falls back to settling. The two agree to 10⁻⁴·A₀ wherever A ≥ 0.1·A₀ (tested);
//! at the sticking transition the lever has coexisting stable oscillations (both persist
//! over 3000 further cycles), and a settled 1 nm jump of d may land on the other one, while
//! the shooting follows the orbit it came from (the quasi-static approach).
//!
//! Integrator: Dormand–Prince 5(4) (`ode_solvers`) in nm and µs. The tip–sample contact is only
//! ~50× stiffer than the lever (√50 ≈ 7·ω₀), so the problem is not stiff. The bridge flag is a
//! hybrid state: its switches (form at D ≤ 2e_f, break at D > max(d_b, 2e_f)) are located on the
//! cubic Hermite interpolant of each accepted step by bisection, and the integration restarts
//! there with the new flag, so the right-hand side is smooth within each segment.
//!
//! Pure: no I/O, no clock, no randomness. SI units at the interface.

use nanopush_physics::cantilever::Cantilever;
use nanopush_physics::capillary::Bridge;
use nanopush_physics::params::Setup;
use nanopush_physics::tip_surface::TipSurface;
use ode_solvers::{Dopri5, System, Vector2};
use serde::Serialize;
use std::cell::Cell;

const NM: f64 = 1e-9;
const US: f64 = 1e-6;

/// Free amplitude A₀ of the seed's Fig. 2, m (MODEL.md §12.1).
pub const FREE_AMPLITUDE: f64 = 100e-9;
/// Setpoint ratio r_sp = A_sp/A₀ (MODEL.md §9.2, §12.1).
pub const SETPOINT_RATIO: f64 = 0.9;
/// Grid step of the rest separation, m (MODEL.md §9.2).
pub const GRID_STEP: f64 = 0.5e-9;
/// The grid spans 0 to this multiple of A₀ (MODEL.md §9.2).
pub const RANGE_FACTOR: f64 = 1.5;
/// Settling cycles per point, as a multiple of Q (MODEL.md §9.2).
pub const SETTLE_PER_Q: f64 = 5.0;
/// Lock-in window, drive cycles (MODEL.md §9.2).
pub const LOCKIN_CYCLES: u32 = 20;
/// Relative tolerance of the integrator (absolute: this times A₀ in nm and nm/µs).
pub const TOLERANCE: f64 = 1e-8;
/// Sticking threshold: A < this fraction of A₀ (MODEL.md §9.2, d_B).
pub const STICK_RATIO: f64 = 0.05;
/// Tapping onset threshold: A < this fraction of A₀ (MODEL.md §9.2, d_A).
pub const ONSET_RATIO: f64 = 0.99;
/// The mid-range slope is fitted over approach points with A between these fractions of A₀.
pub const SLOPE_WINDOW: (f64, f64) = (0.3, 0.7);
/// Upper bound on the settling cycles derived from Q (a Q of 10¹⁸ stands for "undamped").
pub const MAX_SETTLE_CYCLES: u32 = 100_000;

/// Tapping parameters not (yet) in the scenario schema, with the MODEL.md defaults in
/// [`TappingParams::model_defaults`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TappingParams {
    /// Free amplitude A₀, m.
    pub free_amplitude: f64,
    /// Setpoint ratio r_sp (A_sp = r_sp·A₀).
    pub setpoint_ratio: f64,
    /// Drive frequency, Hz; `None` drives at the undamped resonance f₀.
    pub drive_frequency: Option<f64>,
    /// Grid step of the rest separation, m.
    pub grid_step: f64,
    /// Largest rest separation as a multiple of A₀.
    pub range_factor: f64,
    /// Settling cycles per point; `None` uses ⌈5·Q⌉ (at most [`MAX_SETTLE_CYCLES`]).
    pub settle_cycles: Option<u32>,
    /// Lock-in window, cycles.
    pub lockin_cycles: u32,
    /// Integrator relative tolerance.
    pub tolerance: f64,
    /// How each point reaches its steady oscillation.
    pub settling: Settling,
}

/// How a grid point reaches its steady oscillation (MODEL.md §9.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Settling {
    /// Integrate the settling cycles from the previous point's final state, then lock in
    /// over `lockin_cycles` (MODEL.md §9.2 as written; the reference).
    Cycles,
    /// Solve for the periodic orbit: Newton shooting on the one-period map from the previous
    /// point's orbit ([`steady_point`]); lock in over one period of it. Falls back to
    /// `Cycles` at a point where the shooting does not converge to a stable orbit.
    Shooting,
}

impl TappingParams {
    /// The MODEL.md §9.2 / §12.1 values: A₀ = 100 nm, r_sp = 0.9, drive at f₀, 0.5 nm grid to
    /// 1.5·A₀, 5·Q settling cycles, 20 lock-in cycles, tolerance 10⁻⁸; the periodic orbit by
    /// shooting ([`Settling::Shooting`]).
    pub fn model_defaults() -> Self {
        Self {
            free_amplitude: FREE_AMPLITUDE,
            setpoint_ratio: SETPOINT_RATIO,
            drive_frequency: None,
            grid_step: GRID_STEP,
            range_factor: RANGE_FACTOR,
            settle_cycles: None,
            lockin_cycles: LOCKIN_CYCLES,
            tolerance: TOLERANCE,
            settling: Settling::Shooting,
        }
    }

    /// Settling cycles for quality factor Q: the override, or ⌈5·Q⌉ capped.
    pub fn settle_cycles_for(&self, quality_factor: f64) -> u32 {
        self.settle_cycles.unwrap_or_else(|| {
            let n = (SETTLE_PER_Q * quality_factor).ceil();
            if n.is_finite() && n >= 1.0 {
                n.min(f64::from(MAX_SETTLE_CYCLES)) as u32
            } else {
                1
            }
        })
    }
}

/// Errors of the tapping simulation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TappingError {
    /// A parameter is outside its valid range.
    #[error("invalid tapping parameter {name} = {value}: {allowed}")]
    Parameter {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
    /// The integrator failed (step-size underflow or step limit).
    #[error("integrator failed at rest separation {separation:e} m: {message}")]
    Integration {
        /// Rest separation d, m.
        separation: f64,
        /// The solver's message.
        message: String,
    },
}

/// The driven point-mass lever of MODEL.md §9.2. All fields SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Oscillator {
    /// Effective mass m_t, kg.
    pub mass: f64,
    /// Damping c = m_t·ω₀/Q, N·s/m.
    pub damping: f64,
    /// Normal stiffness k, N/m.
    pub stiffness: f64,
    /// Drive angular frequency ω_d, rad/s.
    pub drive_angular_frequency: f64,
    /// Drive force amplitude k·A₀/Q, N.
    pub drive_force: f64,
}

impl Oscillator {
    /// The lever of a set-up driven for free amplitude A₀ at resonance: drive force k·A₀/Q
    /// at ω_d = ω₀ (or `drive_frequency`, Hz). Source: MODEL.md §3.1, §9.2.
    pub fn from_setup(setup: &Setup, free_amplitude: f64, drive_frequency: Option<f64>) -> Self {
        let lever = Cantilever::from_params(&setup.cantilever);
        let k = lever.normal_stiffness();
        Self {
            mass: lever.effective_mass(),
            damping: lever.damping(),
            stiffness: k,
            drive_angular_frequency: drive_frequency.map_or(lever.angular_resonance(), |f| {
                2.0 * std::f64::consts::PI * f
            }),
            drive_force: k * free_amplitude / setup.cantilever.quality_factor,
        }
    }

    /// Drive period 2π/ω_d, s.
    pub fn period(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.drive_angular_frequency
    }
}

/// The lever state carried from one grid point to the next.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeverState {
    /// Deflection z, m (positive up).
    pub deflection: f64,
    /// Velocity ż, m/s.
    pub velocity: f64,
    /// The capillary bridge.
    pub bridge: Bridge,
}

impl LeverState {
    /// The free steady state at t = 0 for amplitude A and drive ω: z = A·sin(ωt), i.e. z = 0,
    /// ż = A·ω, no bridge.
    pub fn free(amplitude: f64, angular_frequency: f64) -> Self {
        Self {
            deflection: 0.0,
            velocity: amplitude * angular_frequency,
            bridge: Bridge::default(),
        }
    }
}

/// Which sweep a point belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Branch {
    /// d decreasing.
    Approach,
    /// d increasing.
    Retract,
}

impl Branch {
    /// `approach` or `retract`.
    pub fn as_str(self) -> &'static str {
        match self {
            Branch::Approach => "approach",
            Branch::Retract => "retract",
        }
    }
}

/// One point of the curve. SI units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CurvePoint {
    /// Rest separation d of the apex, m.
    pub separation: f64,
    /// The sweep.
    pub branch: Branch,
    /// First-harmonic amplitude A, m.
    pub amplitude: f64,
    /// Phase lag φ of z behind the drive, rad (z ≈ A·cos(ω_d·t − φ)), in (−π, π].
    pub phase: f64,
    /// Peak repulsive tip–sample force over the lock-in window, N (0 if never repulsive).
    pub peak_force: f64,
    /// Mean tip–sample force over the lock-in window, N (positive repulsive).
    pub mean_force: f64,
}

/// Solver work of a curve.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct TappingStats {
    /// Accepted integrator steps.
    pub steps: u64,
    /// Rejected integrator steps.
    pub rejected: u64,
    /// Capillary-bridge switches located.
    pub bridge_switches: u64,
    /// Drive cycles integrated.
    pub cycles: u64,
    /// Points whose periodic orbit was found by shooting.
    pub shooting_points: u64,
    /// Points that fell back to settling cycles (shooting did not converge to a stable orbit).
    pub fallback_points: u64,
}

impl TappingStats {
    fn add(&mut self, o: &TappingStats) {
        self.steps += o.steps;
        self.rejected += o.rejected;
        self.bridge_switches += o.bridge_switches;
        self.cycles += o.cycles;
        self.shooting_points += o.shooting_points;
        self.fallback_points += o.fallback_points;
    }
}

/// An amplitude–distance curve: the approach then the retract points.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ApproachCurve {
    /// Free amplitude A₀ the drive was set for, m.
    pub free_amplitude: f64,
    /// Settling cycles per point.
    pub settle_cycles: u32,
    /// Lock-in cycles per point.
    pub lockin_cycles: u32,
    /// Approach points (d decreasing), then retract points (d increasing).
    pub points: Vec<CurvePoint>,
    /// Solver work.
    pub stats: TappingStats,
}

impl ApproachCurve {
    /// The points of one branch, in sweep order.
    pub fn branch(&self, branch: Branch) -> impl Iterator<Item = &CurvePoint> {
        self.points.iter().filter(move |p| p.branch == branch)
    }

    /// The curve as plain-data columns in file order (the `approach.csv` schema): one row per
    /// point, approach then retract.
    ///
    /// | column | unit | what |
    /// | --- | --- | --- |
    /// | `separation_m` | m | rest separation d of the apex above the substrate |
    /// | `branch` | – | `approach` or `retract` (label column) |
    /// | `amplitude_m` | m | first-harmonic amplitude A |
    /// | `phase_rad` | rad | phase lag φ of the deflection behind the drive |
    /// | `peak_force_n` | N | peak repulsive tip–sample force over the lock-in window |
    /// | `mean_force_n` | N | mean tip–sample force over the lock-in window (repulsive positive) |
    pub fn columns(&self) -> Vec<Column> {
        let col = |f: &dyn Fn(&CurvePoint) -> f64| self.points.iter().map(f).collect();
        vec![
            Column::f64(
                "separation_m",
                "m",
                "rest separation d of the tip apex above the substrate",
                col(&|p| p.separation),
            ),
            Column {
                name: "branch",
                unit: "",
                description: "sweep direction",
                values: ColumnValues::Label {
                    codes: self
                        .points
                        .iter()
                        .map(|p| u8::from(p.branch == Branch::Retract))
                        .collect(),
                    labels: vec![Branch::Approach.as_str(), Branch::Retract.as_str()],
                },
            },
            Column::f64(
                "amplitude_m",
                "m",
                "first-harmonic amplitude A",
                col(&|p| p.amplitude),
            ),
            Column::f64(
                "phase_rad",
                "rad",
                "phase lag of the deflection behind the drive (pi/2 free at resonance)",
                col(&|p| p.phase),
            ),
            Column::f64(
                "peak_force_n",
                "N",
                "peak repulsive tip-sample force over the lock-in window",
                col(&|p| p.peak_force),
            ),
            Column::f64(
                "mean_force_n",
                "N",
                "mean tip-sample force over the lock-in window (repulsive positive)",
                col(&|p| p.mean_force),
            ),
        ]
    }

    /// The curve's summary beside its columns (the `approach.json` body): the landmarks of
    /// `landmarks` (lengths m, forces N, slope dimensionless), the settling and lock-in cycles
    /// per point and the solver work.
    pub fn summary<'a>(&'a self, landmarks: &'a Landmarks) -> CurveSummary<'a> {
        CurveSummary {
            units: "SI: m, N, rad",
            landmarks,
            settle_cycles: self.settle_cycles,
            lockin_cycles: self.lockin_cycles,
            stats: &self.stats,
        }
    }
}

/// The summary of an amplitude–distance curve ([`ApproachCurve::summary`]), serialisable.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CurveSummary<'a> {
    /// The unit convention of the numbers (text): SI, m, N, rad.
    pub units: &'static str,
    /// The landmarks of the approach branch (lengths m, forces N).
    pub landmarks: &'a Landmarks,
    /// Settling cycles per point (a count of drive periods).
    pub settle_cycles: u32,
    /// Lock-in cycles per point (a count of drive periods).
    pub lockin_cycles: u32,
    /// Solver work (counts).
    pub stats: &'a TappingStats,
}

/// One column of a plain-data table, what a file writer turns into a CSV or NPY column
/// without knowing the schema: the name (ending with the unit by convention), the unit, a
/// description and the values. The tapping curve's [`ApproachCurve::columns`] and the
/// simulated task's trace are built of these.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Column name, the CSV header (`separation_m`, `t_s`, ...).
    pub name: &'static str,
    /// Unit of the values (`m`, `N`, `rad`, `s`); empty for labels and dimensionless numbers.
    pub unit: &'static str,
    /// What the column holds, for people.
    pub description: &'static str,
    /// The values, one per row.
    pub values: ColumnValues,
}

/// The values of a [`Column`].
#[derive(Debug, Clone, PartialEq)]
pub enum ColumnValues {
    /// Numbers in the column's unit.
    F64(Vec<f64>),
    /// A categorical column: row `i` is `labels[codes[i] as usize]`.
    Label {
        /// One code per row, an index into `labels`.
        codes: Vec<u8>,
        /// The distinct label texts, in code order.
        labels: Vec<&'static str>,
    },
}

impl Column {
    /// A numeric column of `values` in `unit`.
    pub fn f64(
        name: &'static str,
        unit: &'static str,
        description: &'static str,
        values: Vec<f64>,
    ) -> Self {
        Self {
            name,
            unit,
            description,
            values: ColumnValues::F64(values),
        }
    }

    /// The numbers of a numeric column; `None` for a label column.
    pub fn as_f64(&self) -> Option<&[f64]> {
        match &self.values {
            ColumnValues::F64(v) => Some(v),
            ColumnValues::Label { .. } => None,
        }
    }

    /// The label text of each row of a label column; `None` for a numeric column or a code
    /// without a label.
    pub fn label_texts(&self) -> Option<Vec<&'static str>> {
        match &self.values {
            ColumnValues::F64(_) => None,
            ColumnValues::Label { codes, labels } => codes
                .iter()
                .map(|&c| labels.get(usize::from(c)).copied())
                .collect(),
        }
    }
}

/// Scaled model: nm, µs; accelerations in nm/µs².
struct Scaled {
    ts: TipSurface,
    /// k/m, 1/µs².
    k_m: f64,
    /// c/m, 1/µs.
    c_m: f64,
    /// drive/m, nm/µs².
    drive: f64,
    /// ω_d, rad/µs.
    omega: f64,
    /// Force (N) to acceleration (nm/µs²).
    force_to_acc: f64,
}

impl Scaled {
    fn new(osc: &Oscillator, ts: &TipSurface) -> Self {
        Self {
            ts: *ts,
            k_m: osc.stiffness / osc.mass * US * US,
            c_m: osc.damping / osc.mass * US,
            drive: osc.drive_force / osc.mass * US * US / NM,
            omega: osc.drive_angular_frequency * US,
            force_to_acc: US * US / (NM * osc.mass),
        }
    }

    fn force(&self, d_nm: f64, z_nm: f64, bridge: Bridge) -> f64 {
        self.ts.force((d_nm + z_nm) * NM, bridge)
    }

    fn acceleration(&self, t: f64, d_nm: f64, z: f64, v: f64, bridge: Bridge) -> f64 {
        self.drive * (self.omega * t).cos() - self.c_m * v - self.k_m * z
            + self.force(d_nm, z, bridge) * self.force_to_acc
    }
}

/// The lock-in accumulators over the window.
#[derive(Debug, Clone, Copy, Default)]
struct LockIn {
    cos: f64,
    sin: f64,
    force: f64,
    peak: f64,
}

/// Cubic Hermite interpolant of one step (positions and slopes at both ends).
#[derive(Debug, Clone, Copy)]
struct Hermite {
    t0: f64,
    h: f64,
    y0: f64,
    y1: f64,
    d0: f64,
    d1: f64,
}

impl Hermite {
    fn at(&self, s: f64) -> f64 {
        let (s2, s3) = (s * s, s * s * s);
        (2.0 * s3 - 3.0 * s2 + 1.0) * self.y0
            + (s3 - 2.0 * s2 + s) * self.h * self.d0
            + (-2.0 * s3 + 3.0 * s2) * self.y1
            + (s3 - s2) * self.h * self.d1
    }
}

/// One integration segment between bridge switches (or to the end of a cycle).
struct Segment<'a> {
    model: &'a Scaled,
    d_nm: f64,
    bridge: Bridge,
    /// Thresholds (nm): forms at D ≤ form, breaks at D > brk.
    form: f64,
    brk: f64,
    /// Start of the current step: t, z, v, ż, v̇.
    prev: (f64, f64, f64, f64, f64),
    lock: Option<&'a mut LockIn>,
    /// A located bridge switch: t, z, v.
    event: &'a Cell<Option<(f64, f64, f64)>>,
}

const GAUSS3: [(f64, f64); 3] = [
    (0.112_701_665_379_258_3, 5.0 / 18.0),
    (0.5, 8.0 / 18.0),
    (0.887_298_334_620_741_7, 5.0 / 18.0),
];
/// Samples per step for switch detection and the force peak.
const STEP_SAMPLES: usize = 8;

impl Segment<'_> {
    fn switches(&self, z: f64) -> bool {
        let gap = self.d_nm + z;
        if self.bridge.formed {
            gap > self.brk
        } else {
            gap <= self.form
        }
    }

    /// Accumulates the lock-in integrals over the fraction [0, s_end] of the step.
    fn accumulate(&mut self, zh: &Hermite, s_end: f64) {
        let Some(lock) = self.lock.as_deref_mut() else {
            return;
        };
        let (m, d_nm, bridge) = (self.model, self.d_nm, self.bridge);
        let span = zh.h * s_end;
        for (node, w) in GAUSS3 {
            let s = node * s_end;
            let t = zh.t0 + s * zh.h;
            let z = zh.at(s);
            let (sn, cs) = (m.omega * t).sin_cos();
            lock.cos += w * span * z * cs;
            lock.sin += w * span * z * sn;
            lock.force += w * span * m.force(d_nm, z, bridge);
        }
        for i in 1..=STEP_SAMPLES {
            let s = s_end * i as f64 / STEP_SAMPLES as f64;
            lock.peak = lock.peak.max(m.force(d_nm, zh.at(s), bridge));
        }
    }
}

impl System<f64, Vector2<f64>> for Segment<'_> {
    fn system(&self, t: f64, y: &Vector2<f64>, dy: &mut Vector2<f64>) {
        dy[0] = y[1];
        dy[1] = self
            .model
            .acceleration(t, self.d_nm, y[0], y[1], self.bridge);
    }

    fn solout(&mut self, t: f64, y: &Vector2<f64>, dy: &Vector2<f64>) -> bool {
        let (t0, z0, v0, dz0, dv0) = self.prev;
        let h = t - t0;
        let zh = Hermite {
            t0,
            h,
            y0: z0,
            y1: y[0],
            d0: dz0,
            d1: dy[0],
        };
        let vh = Hermite {
            y0: v0,
            y1: y[1],
            d0: dv0,
            d1: dy[1],
            ..zh
        };
        let mut lo = 0.0;
        let mut found = None;
        for i in 1..=STEP_SAMPLES {
            let s = i as f64 / STEP_SAMPLES as f64;
            if self.switches(zh.at(s)) {
                found = Some(s);
                break;
            }
            lo = s;
        }
        let Some(mut hi) = found else {
            self.accumulate(&zh, 1.0);
            self.prev = (t, y[0], y[1], dy[0], dy[1]);
            return false;
        };
        // bisect to ~1e-12 of the step: the first sample where the switch condition holds
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if self.switches(zh.at(mid)) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        self.accumulate(&zh, hi);
        self.event.set(Some((t0 + hi * h, zh.at(hi), vh.at(hi))));
        true
    }
}

/// Integrates `count` whole drive cycles from t = 0 (so the drive phase carries over between
/// calls) at rest separation `d` (m) from `state`, accumulating the lock-in integrals when
/// `lock` is given. `state` is left at the end.
#[allow(clippy::too_many_arguments)]
fn run_cycles(
    model: &Scaled,
    d: f64,
    state: &mut LeverState,
    count: u32,
    tolerance: f64,
    atol: f64,
    mut lock: Option<&mut LockIn>,
    stats: &mut TappingStats,
) -> Result<(), TappingError> {
    let period = 2.0 * std::f64::consts::PI / model.omega;
    let d_nm = d / NM;
    let ts = &model.ts;
    let form = 2.0 * ts.film_thickness / NM;
    let brk = ts.break_length.max(2.0 * ts.film_thickness) / NM;
    let mut z = state.deflection / NM;
    let mut v = state.velocity * US / NM;
    let mut bridge = state.bridge;
    for cycle in 0..count {
        let t_end = f64::from(cycle + 1) * period;
        let mut t = f64::from(cycle) * period;
        // restarts at located bridge switches; bounded so a grazing orbit cannot spin forever
        let mut restarts = 0u32;
        while t < t_end - 1e-12 * period {
            let acc = model.acceleration(t, d_nm, z, v, bridge);
            let event = Cell::new(None);
            let seg = Segment {
                model,
                d_nm,
                bridge,
                form,
                brk,
                prev: (t, z, v, v, acc),
                lock: lock.as_deref_mut(),
                event: &event,
            };
            let mut stepper = Dopri5::from_param(
                seg,
                t,
                t_end,
                0.0,
                Vector2::new(z, v),
                tolerance,
                atol,
                0.9,
                0.04,
                0.2,
                10.0,
                period / 16.0,
                0.0,
                1_000_000,
                u32::MAX,
                ode_solvers::OutputType::Sparse,
            );
            let result = stepper.integrate();
            let solver_stats = result.map_err(|e| TappingError::Integration {
                separation: d,
                message: e.to_string(),
            })?;
            stats.steps += u64::from(solver_stats.accepted_steps);
            stats.rejected += u64::from(solver_stats.rejected_steps);
            let end = stepper.y_out().last().copied();
            drop(stepper);
            match event.get() {
                Some((te, ze, ve)) => {
                    t = te;
                    z = ze;
                    v = ve;
                    bridge.formed = !bridge.formed;
                    stats.bridge_switches += 1;
                    restarts += 1;
                    if restarts > 10_000 {
                        return Err(TappingError::Integration {
                            separation: d,
                            message: "more than 10000 bridge switches in one cycle".into(),
                        });
                    }
                }
                None => {
                    if let Some(y) = end {
                        z = y[0];
                        v = y[1];
                    }
                    t = t_end;
                }
            }
        }
        stats.cycles += 1;
    }
    state.deflection = z * NM;
    state.velocity = v * NM / US;
    state.bridge = bridge;
    Ok(())
}

/// One grid point: settles `settle` cycles at rest separation `d` (m) from `state`, then locks
/// in the first harmonic over `lockin` cycles. `state` is left at the end of the window.
///
/// Lock-in: X = (2/T_w)∫z·cos(ω_d t)dt, Y = (2/T_w)∫z·sin(ω_d t)dt over whole cycles,
/// A = √(X² + Y²), φ = atan2(Y, X) (Gauss–Legendre on each step's Hermite interpolant).
#[allow(clippy::too_many_arguments)]
pub fn run_point(
    osc: &Oscillator,
    ts: &TipSurface,
    d: f64,
    branch: Branch,
    state: &mut LeverState,
    settle: u32,
    lockin: u32,
    tolerance: f64,
    free_amplitude: f64,
) -> Result<(CurvePoint, TappingStats), TappingError> {
    let (model, atol, mut stats) = point_model(osc, ts, lockin, tolerance, free_amplitude)?;
    run_cycles(&model, d, state, settle, tolerance, atol, None, &mut stats)?;
    let point = lock_in(
        &model, d, branch, state, lockin, tolerance, atol, &mut stats,
    )?;
    Ok((point, stats))
}

/// The scaled model of a point, its absolute tolerance (tolerance·A₀ in nm) and empty work
/// counters, once the lock-in window and the tolerance are checked.
fn point_model(
    osc: &Oscillator,
    ts: &TipSurface,
    lockin: u32,
    tolerance: f64,
    free_amplitude: f64,
) -> Result<(Scaled, f64, TappingStats), TappingError> {
    check_point(lockin, tolerance)?;
    let atol = tolerance * free_amplitude / NM;
    Ok((Scaled::new(osc, ts), atol, TappingStats::default()))
}

/// Checks the lock-in window and the tolerance of a point.
fn check_point(lockin: u32, tolerance: f64) -> Result<(), TappingError> {
    if lockin == 0 {
        return Err(TappingError::Parameter {
            name: "lockin_cycles",
            value: 0.0,
            allowed: "at least 1",
        });
    }
    if !(tolerance > 0.0 && tolerance < 1e-2) {
        return Err(TappingError::Parameter {
            name: "tolerance",
            value: tolerance,
            allowed: "0 < tolerance < 1e-2",
        });
    }
    Ok(())
}

/// Integrates `cycles` drive cycles from `state` at rest separation `d` (m) with the lock-in
/// integrals (see [`run_point`]) and returns the point; `state` is left at the end.
#[allow(clippy::too_many_arguments)]
fn lock_in(
    model: &Scaled,
    d: f64,
    branch: Branch,
    state: &mut LeverState,
    cycles: u32,
    tolerance: f64,
    atol: f64,
    stats: &mut TappingStats,
) -> Result<CurvePoint, TappingError> {
    let mut lock = LockIn {
        peak: f64::NEG_INFINITY,
        ..LockIn::default()
    };
    run_cycles(
        model,
        d,
        state,
        cycles,
        tolerance,
        atol,
        Some(&mut lock),
        stats,
    )?;
    let window = f64::from(cycles) * 2.0 * std::f64::consts::PI / model.omega;
    let x = 2.0 * lock.cos / window;
    let y = 2.0 * lock.sin / window;
    Ok(CurvePoint {
        separation: d,
        branch,
        amplitude: x.hypot(y) * NM,
        phase: y.atan2(x),
        peak_force: lock.peak.max(0.0),
        mean_force: lock.force / window,
    })
}

/// Shooting converges when one period changes the state by less than this, in units of A₀
/// (deflection) and A₀·ω_d (velocity).
pub const SHOOTING_TOLERANCE: f64 = 1e-7;
/// Newton iterations of the shooting before falling back to settling cycles.
pub const SHOOTING_ITERATIONS: u32 = 12;
/// Finite-difference step of the period map's Jacobian, in the units of
/// [`SHOOTING_TOLERANCE`].
const SHOOTING_STEP: f64 = 1e-5;
/// Largest Newton step, in the units of [`SHOOTING_TOLERANCE`].
const SHOOTING_MAX_STEP: f64 = 0.5;
/// Cycles settled between shooting attempts when one fails.
pub const SHOOTING_RETRY_CYCLES: u32 = 25;

/// The steady oscillation at rest separation `d` (m) by shooting: the state x at drive phase
/// 0 with P(x) = x, P the one-period map (the lever ODE of [`run_point`] integrated over
/// 2π/ω_d), starting from `state` (the previous point's orbit: continuation).
///
/// Newton on r(x) = P(x) − x in the scaled state (z/A₀, ż/(A₀·ω_d)): x ← x − (J − I)⁻¹·r,
/// J = ∂P/∂x by forward differences (step 10⁻⁵), the step capped at 0.5; the bridge flag
/// is taken from the end of the period. Converged when |r| < 10⁻⁷ ([`SHOOTING_TOLERANCE`])
/// with the flag unchanged over the period, and accepted when the orbit is stable: both
/// eigenvalues of the monodromy matrix J inside the unit circle (a settled oscillation is
/// then this orbit, not an unstable one between two branches). The point is then locked in
/// over that one period (for a periodic orbit the same integrals as over 20) and `state` is
/// left on the orbit. Otherwise — no convergence in [`SHOOTING_ITERATIONS`], an unstable
/// orbit, e.g. where a branch ends — the lever settles [`SHOOTING_RETRY_CYCLES`] cycles
/// from `state` and the shooting starts again from there, until it succeeds or `settle`
/// cycles have passed; then the point is locked in over `lockin` cycles as [`run_point`]
/// does (a motion that is not a stable period-1 orbit). Source: periodic orbits by
/// shooting, Nayfeh & Balachandran, "Applied Nonlinear Dynamics" (1995) §6.2 (monodromy
/// matrix and Floquet stability) and §6.4; MODEL.md §9.2.
#[allow(clippy::too_many_arguments)]
pub fn steady_point(
    osc: &Oscillator,
    ts: &TipSurface,
    d: f64,
    branch: Branch,
    state: &mut LeverState,
    settle: u32,
    lockin: u32,
    tolerance: f64,
    free_amplitude: f64,
) -> Result<(CurvePoint, TappingStats), TappingError> {
    let (model, atol, mut stats) = point_model(osc, ts, lockin, tolerance, free_amplitude)?;
    let mut settled = 0;
    loop {
        if let Some((point, orbit)) = shoot(&model, d, branch, *state, tolerance, atol, &mut stats)?
        {
            *state = orbit;
            stats.shooting_points += 1;
            return Ok((point, stats));
        }
        if settled >= settle {
            break;
        }
        // let the transient decay a little and try again from there
        let block = SHOOTING_RETRY_CYCLES.min(settle - settled);
        run_cycles(&model, d, state, block, tolerance, atol, None, &mut stats)?;
        settled += block;
    }
    let point = lock_in(
        &model, d, branch, state, lockin, tolerance, atol, &mut stats,
    )?;
    stats.fallback_points += 1;
    Ok((point, stats))
}

/// Newton shooting from `start` (see [`steady_point`]): the locked-in point and the state on
/// the orbit, or `None` when it does not converge to a stable orbit.
fn shoot(
    model: &Scaled,
    d: f64,
    branch: Branch,
    start: LeverState,
    tolerance: f64,
    atol: f64,
    stats: &mut TappingStats,
) -> Result<Option<(CurvePoint, LeverState)>, TappingError> {
    // atol is tolerance·A₀ in nm; ω in rad/µs
    let a0 = atol / tolerance * NM;
    let (sz, sv) = (a0, a0 * model.omega / US);
    let scaled = |x: &LeverState| [x.deflection / sz, x.velocity / sv];
    let mut x = start;
    let mut jacobian = None;
    for _ in 0..SHOOTING_ITERATIONS {
        let mut y = x;
        let point = lock_in(model, d, branch, &mut y, 1, tolerance, atol, stats)?;
        let (xs, ys) = (scaled(&x), scaled(&y));
        let r = [ys[0] - xs[0], ys[1] - xs[1]];
        let converged = r[0].hypot(r[1]) < SHOOTING_TOLERANCE && y.bridge == x.bridge;
        if converged && let Some(j) = jacobian {
            return Ok((spectral_radius(j) < 1.0).then_some((point, y)));
        }
        // J at x by forward differences
        let mut j = [[0.0; 2]; 2];
        for (col, dx) in [
            (0, [SHOOTING_STEP * sz, 0.0]),
            (1, [0.0, SHOOTING_STEP * sv]),
        ] {
            let mut p = LeverState {
                deflection: x.deflection + dx[0],
                velocity: x.velocity + dx[1],
                ..x
            };
            run_cycles(model, d, &mut p, 1, tolerance, atol, None, stats)?;
            let ps = scaled(&p);
            j[0][col] = (ps[0] - ys[0]) / SHOOTING_STEP;
            j[1][col] = (ps[1] - ys[1]) / SHOOTING_STEP;
        }
        jacobian = Some(j);
        if converged {
            continue;
        }
        // (J − I)·δ = −r
        let (a, b, c, e) = (j[0][0] - 1.0, j[0][1], j[1][0], j[1][1] - 1.0);
        let det = a * e - b * c;
        if !(det.abs() > 1e-12 && det.is_finite()) {
            return Ok(None);
        }
        let mut step = [(-r[0] * e + r[1] * b) / det, (r[0] * c - r[1] * a) / det];
        let norm = step[0].hypot(step[1]);
        if norm > SHOOTING_MAX_STEP {
            step = [
                step[0] * SHOOTING_MAX_STEP / norm,
                step[1] * SHOOTING_MAX_STEP / norm,
            ];
        }
        x = LeverState {
            deflection: x.deflection + step[0] * sz,
            velocity: x.velocity + step[1] * sv,
            bridge: y.bridge,
        };
    }
    Ok(None)
}

/// Largest |λ| of a 2×2 matrix.
fn spectral_radius(j: [[f64; 2]; 2]) -> f64 {
    let (tr, det) = (j[0][0] + j[1][1], j[0][0] * j[1][1] - j[0][1] * j[1][0]);
    let disc = tr * tr - 4.0 * det;
    if disc >= 0.0 {
        let sq = disc.sqrt();
        (0.5 * (tr + sq)).abs().max((0.5 * (tr - sq)).abs())
    } else {
        det.abs().sqrt()
    }
}

/// The amplitude–distance curve of a set-up (MODEL.md §9.2): approach from
/// `range_factor·A₀` down to 0 in `grid_step` steps, then retract back up, each point starting
/// from the previous point's final state and bridge flag. The first point starts from the free
/// steady state.
pub fn approach_curve(
    setup: &Setup,
    params: &TappingParams,
) -> Result<ApproachCurve, TappingError> {
    approach_curve_with_progress(setup, params, &mut |_, _| {})
}

/// [`approach_curve`], calling `progress(done, total)` after each grid point (points of both
/// branches; the sim does no I/O, the caller shows it).
pub fn approach_curve_with_progress(
    setup: &Setup,
    params: &TappingParams,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<ApproachCurve, TappingError> {
    let a0 = params.free_amplitude;
    let check = |name, value: f64, ok: bool, allowed| {
        if ok {
            Ok(())
        } else {
            Err(TappingError::Parameter {
                name,
                value,
                allowed,
            })
        }
    };
    check("free_amplitude", a0, a0 > 0.0 && a0.is_finite(), "> 0 m")?;
    check(
        "grid_step",
        params.grid_step,
        params.grid_step > 0.0 && params.grid_step.is_finite(),
        "> 0 m",
    )?;
    check(
        "range_factor",
        params.range_factor,
        params.range_factor > 0.0 && params.range_factor.is_finite(),
        "> 0",
    )?;
    let n = (params.range_factor * a0 / params.grid_step).round();
    check(
        "grid points",
        n,
        (1.0..=1e6).contains(&n),
        "1 to 10^6 grid steps",
    )?;
    let n = n as u32;
    let osc = Oscillator::from_setup(setup, a0, params.drive_frequency);
    let ts = TipSurface::from_setup(setup);
    let settle = params.settle_cycles_for(setup.cantilever.quality_factor);
    let mut state = LeverState::free(a0, osc.drive_angular_frequency);
    let mut stats = TappingStats::default();
    let total = 2 * n as usize + 1;
    let mut points = Vec::with_capacity(total);
    let approach = (0..=n).rev().map(|i| (i, Branch::Approach));
    let retract = (1..=n).map(|i| (i, Branch::Retract));
    for (i, branch) in approach.chain(retract) {
        let d = f64::from(i) * params.grid_step;
        let solve = match params.settling {
            Settling::Cycles => run_point,
            Settling::Shooting => steady_point,
        };
        let (p, s) = solve(
            &osc,
            &ts,
            d,
            branch,
            &mut state,
            settle,
            params.lockin_cycles,
            params.tolerance,
            a0,
        )?;
        stats.add(&s);
        points.push(p);
        progress(points.len(), total);
    }
    Ok(ApproachCurve {
        free_amplitude: a0,
        settle_cycles: settle,
        lockin_cycles: params.lockin_cycles,
        points,
        stats,
    })
}

/// The landmarks of MODEL.md §9.2. SI units; `None` where the curve never gets there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Landmarks {
    /// Free amplitude A₀ the landmarks refer to, m.
    pub free_amplitude: f64,
    /// Amplitude at the farthest approach point, m.
    pub far_amplitude: f64,
    /// d_A: the first d on approach with A < 0.99·A₀, m.
    pub onset_separation: Option<f64>,
    /// Mid-range slope dA/dd: least squares over the approach points with
    /// 0.3·A₀ ≤ A ≤ 0.7·A₀ before sticking, dimensionless.
    pub slope: Option<f64>,
    /// d_B: the first d on approach with A < 0.05·A₀ (sticking), m.
    pub sticking_separation: Option<f64>,
    /// Setpoint amplitude A_sp = r_sp·A₀, m.
    pub setpoint_amplitude: f64,
    /// d_sp: where A = A_sp on approach (linear between grid points), m.
    pub setpoint_separation: Option<f64>,
    /// Peak tapping force at d_sp (linear between grid points), N.
    pub setpoint_peak_force: Option<f64>,
}

/// Landmarks of a curve for setpoint ratio r_sp (MODEL.md §9.2).
pub fn landmarks(curve: &ApproachCurve, setpoint_ratio: f64) -> Landmarks {
    let a0 = curve.free_amplitude;
    let app: Vec<&CurvePoint> = curve.branch(Branch::Approach).collect();
    let first_below = |ratio: f64| {
        app.iter()
            .find(|p| p.amplitude < ratio * a0)
            .map(|p| p.separation)
    };
    let sticking = first_below(STICK_RATIO);
    let (lo, hi) = SLOPE_WINDOW;
    let fit: Vec<(f64, f64)> = app
        .iter()
        .take_while(|p| p.amplitude >= STICK_RATIO * a0)
        .filter(|p| p.amplitude >= lo * a0 && p.amplitude <= hi * a0)
        .map(|p| (p.separation, p.amplitude))
        .collect();
    let slope = (fit.len() >= 2)
        .then(|| {
            let n = fit.len() as f64;
            let mx = fit.iter().map(|p| p.0).sum::<f64>() / n;
            let my = fit.iter().map(|p| p.1).sum::<f64>() / n;
            let sxy: f64 = fit.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
            let sxx: f64 = fit.iter().map(|p| (p.0 - mx).powi(2)).sum();
            (sxx > 0.0).then(|| sxy / sxx)
        })
        .flatten();
    let a_sp = setpoint_ratio * a0;
    let crossing = app
        .windows(2)
        .find(|w| w[0].amplitude >= a_sp && w[1].amplitude < a_sp)
        .map(|w| {
            let f = (w[0].amplitude - a_sp) / (w[0].amplitude - w[1].amplitude);
            (
                w[0].separation + f * (w[1].separation - w[0].separation),
                w[0].peak_force + f * (w[1].peak_force - w[0].peak_force),
            )
        });
    Landmarks {
        free_amplitude: a0,
        far_amplitude: app.first().map_or(f64::NAN, |p| p.amplitude),
        onset_separation: first_below(ONSET_RATIO),
        slope,
        sticking_separation: sticking,
        setpoint_amplitude: a_sp,
        setpoint_separation: crossing.map(|c| c.0),
        setpoint_peak_force: crossing.map(|c| c.1),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(separation: f64, branch: Branch, amplitude: f64) -> CurvePoint {
        CurvePoint {
            separation,
            branch,
            amplitude,
            phase: 1.0,
            peak_force: 2e-9,
            mean_force: -3e-10,
        }
    }

    /// Three hand-made points: the columns carry them in order, the branch as its label.
    #[test]
    fn columns_hold_the_points_in_order() {
        let curve = ApproachCurve {
            free_amplitude: 20e-9,
            settle_cycles: 40,
            lockin_cycles: 8,
            points: vec![
                point(30e-9, Branch::Approach, 20e-9),
                point(10e-9, Branch::Approach, 9e-9),
                point(12e-9, Branch::Retract, 11e-9),
            ],
            stats: TappingStats {
                steps: 7,
                ..TappingStats::default()
            },
        };
        let cols = curve.columns();
        let names: Vec<(&str, &str)> = cols.iter().map(|c| (c.name, c.unit)).collect();
        assert_eq!(
            names,
            [
                ("separation_m", "m"),
                ("branch", ""),
                ("amplitude_m", "m"),
                ("phase_rad", "rad"),
                ("peak_force_n", "N"),
                ("mean_force_n", "N")
            ]
        );
        assert_eq!(cols[0].as_f64().unwrap(), [30e-9, 10e-9, 12e-9]);
        assert_eq!(
            cols[1].label_texts().unwrap(),
            ["approach", "approach", "retract"]
        );
        assert!(cols[1].as_f64().is_none());
        assert_eq!(cols[2].as_f64().unwrap(), [20e-9, 9e-9, 11e-9]);
        assert_eq!(cols[3].as_f64().unwrap(), [1.0; 3]);
        assert_eq!(cols[4].as_f64().unwrap(), [2e-9; 3]);
        assert_eq!(cols[5].as_f64().unwrap(), [-3e-10; 3]);
        let marks = Landmarks {
            free_amplitude: 20e-9,
            far_amplitude: 20e-9,
            onset_separation: Some(10e-9),
            slope: None,
            sticking_separation: None,
            setpoint_amplitude: 16e-9,
            setpoint_separation: None,
            setpoint_peak_force: None,
        };
        let s = curve.summary(&marks);
        assert_eq!((s.settle_cycles, s.lockin_cycles), (40, 8));
        assert_eq!(s.stats.steps, 7);
        assert_eq!(s.landmarks.onset_separation, Some(10e-9));
        assert_eq!(s.units, "SI: m, N, rad");
    }

    #[test]
    fn a_code_without_a_label_has_no_texts() {
        let c = Column {
            name: "x",
            unit: "",
            description: "",
            values: ColumnValues::Label {
                codes: vec![0, 2],
                labels: vec!["a", "b"],
            },
        };
        assert!(c.label_texts().is_none());
    }
}
