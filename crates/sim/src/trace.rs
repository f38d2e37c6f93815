//! What a simulation returns: the sampled trace, the located events, a summary and the
//! solver's work counters. SI units throughout.

use serde::Serialize;

/// Motion label of a trace sample (the `mode` column of `trace.csv`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Tip not touching the particle.
    Free,
    /// Tip in contact, particle held by static friction.
    Stick,
    /// Particle sliding on the substrate.
    Sliding,
    /// Particle rolling.
    Rolling,
    /// Particle spinning about the vertical axis.
    Spinning,
    /// Contact lost (the tip slipped off or climbed over).
    Lost,
}

impl Mode {
    /// All modes, in the order of their integer codes (used by `trace.npy`).
    pub const ALL: [Mode; 6] = [
        Mode::Free,
        Mode::Stick,
        Mode::Sliding,
        Mode::Rolling,
        Mode::Spinning,
        Mode::Lost,
    ];

    /// Lower-case label as written in traces.
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Free => "free",
            Mode::Stick => "stick",
            Mode::Sliding => "sliding",
            Mode::Rolling => "rolling",
            Mode::Spinning => "spinning",
            Mode::Lost => "lost",
        }
    }

    /// Integer code (index in [`Mode::ALL`]).
    pub fn code(self) -> u8 {
        Mode::ALL.iter().position(|m| *m == self).unwrap_or(0) as u8
    }
}

/// One output sample. Positions are stage coordinates (the substrate frame), m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// Base (undeflected tip-sphere centre) position x, y, z, m.
    pub stage: [f64; 3],
    /// Tip-sphere centre x, y, z, m.
    pub tip: [f64; 3],
    /// Particle centre x, y, m.
    pub particle: [f64; 2],
    /// Particle spin about the push-normal axis Ω (forward rolling positive), rad/s.
    pub particle_spin: f64,
    /// Particle rotation about the vertical axis, rad.
    pub particle_yaw: f64,
    /// Measured force F_meas (sensor model, noise, drift), N.
    pub force_measured: f64,
    /// Tip–particle normal force F_n, N.
    pub normal_force_tp: f64,
    /// Particle–substrate friction force on the particle along the push, N.
    pub friction_ps: f64,
    /// Motion label.
    pub mode: Mode,
    /// Contact angle θ (0 without contact), rad.
    pub contact_angle: f64,
    /// Tip friction on the particle along τ̂, f_t, N.
    pub tip_friction: f64,
    /// Tip friction normal force N_t = F_n + F_ad,t, N.
    pub tip_normal: f64,
    /// Substrate friction normal force N_s, N.
    pub substrate_normal: f64,
    /// Horizontal push force of the tip on the particle F_p,y, N.
    pub push_force: f64,
}

/// Kinds of located events.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// First tip–particle touch (gap = 0): point B.
    Contact,
    /// The tip starts slipping up over the particle.
    TipSlipUp,
    /// The tip starts slipping down.
    TipSlipDown,
    /// The tip sticks to the particle again.
    TipStick,
    /// The substrate reaches its static limit: shearing point E.
    Shearing,
    /// The particle starts rolling (the rolling torque beats the resistance first).
    RollStart,
    /// A dynamic slip of the particle begins (unstable friction drop).
    SlipStart,
    /// The sliding particle sticks again.
    Restick,
    /// The tip loses the particle: point D.
    ContactLoss,
    /// The particle would be lifted off the substrate (N_s ≤ 0).
    Lifted,
    /// The stage reached the end of the commanded travel.
    TravelEnd,
    /// The particle starts spinning about the vertical axis (spatial model, guard 8).
    SpinStart,
    /// The particle stops spinning about the vertical axis (spatial model).
    SpinStop,
}

/// A located event.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Event {
    /// What happened.
    pub kind: EventKind,
    /// Time, s.
    #[serde(rename = "t_s")]
    pub t: f64,
    /// Stage travel along the push since the start, m.
    #[serde(rename = "travel_m")]
    pub travel: f64,
    /// Measured force at the event, N.
    #[serde(rename = "force_measured_n")]
    pub force_measured: f64,
    /// Horizontal push force of the tip on the particle F_p,y at the event, N.
    #[serde(rename = "push_force_n")]
    pub push_force: f64,
    /// Substrate friction normal force N_s at the event, N.
    #[serde(rename = "substrate_normal_force_n")]
    pub substrate_normal: f64,
}

/// Solver work of one run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Stats {
    /// Stage servo periods stepped.
    pub servo_steps: u64,
    /// Quasi-static equilibrium solves (accepted base steps and event bisection).
    pub equilibrium_solves: u64,
    /// Newton iterations.
    pub newton_iterations: u64,
    /// Residual evaluations.
    pub residual_evaluations: u64,
    /// Events located.
    pub events: u64,
    /// Dynamic phases integrated.
    pub dynamic_phases: u64,
    /// Accepted steps of the dynamic integrator.
    pub dynamic_steps: u64,
}

/// Summary of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Whether the tip ever touched the particle.
    pub contact: bool,
    /// Final particle centre x, y, m.
    #[serde(rename = "final_particle_m")]
    pub final_particle: [f64; 2],
    /// Particle displacement along the push, m.
    #[serde(rename = "particle_displacement_m")]
    pub particle_displacement: f64,
    /// Commanded push distance after first contact, m.
    #[serde(rename = "commanded_distance_m")]
    pub commanded_distance: f64,
    /// Positioning error: particle displacement minus commanded distance, m.
    #[serde(rename = "positioning_error_m")]
    pub positioning_error: f64,
    /// Fraction of the samples in each mode, keyed by label.
    pub mode_fractions: Vec<(Mode, f64)>,
    /// Peak measured force, N.
    #[serde(rename = "peak_force_n")]
    pub peak_force: f64,
    /// Simulated time, s.
    #[serde(rename = "duration_s")]
    pub duration: f64,
    /// How the run ended: `completed`, `contact_lost`, `lifted` or `no_contact`.
    pub outcome: &'static str,
}

/// Everything a run produces.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimResult {
    /// Samples at the output interval.
    pub samples: Vec<Sample>,
    /// Located events in time order.
    pub events: Vec<Event>,
    /// Summary.
    pub summary: Summary,
    /// Solver work.
    pub stats: Stats,
}

impl SimResult {
    /// The located events of one kind, in time order.
    pub fn events_of(&self, kind: EventKind) -> Vec<&Event> {
        self.events.iter().filter(|e| e.kind == kind).collect()
    }
}
