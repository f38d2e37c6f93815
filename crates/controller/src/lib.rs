//! # nanopush-controller
//!
//! The closed-loop pushing controllers of nanopush, written against the
//! [`nanopush_instrument::Instrument`] trait only (never the simulator), so the same code
//! drives `SimulatedAfm` and a real AFM. Time advances only through the instrument: every
//! controller is a loop of "send a set-point, advance one control interval T_c, read".
//!
//! - [`park`]: auto-parking (MODEL.md §5.4): tare, approach by δz_p per T_c until the force
//!   passes F_th, deflection-corrected contact height, retract to the park height.
//! - [`push`](mod@push): tip–particle contact detection (§5.3 step 3) and pushing with controller I
//!   (constant height, x–y PID, the error generator: sticking offset Δ_st from B to the force
//!   peak E, contact loss D after N_loss samples at |F| ≤ F_zero) or controller II (constant
//!   force: the shared [`nanopush_control::ForceLaw`] on z after E) (§8.1–8.2).
//! - [`plan`](mod@plan): the push geometry of seed (14) and the pushing height (§5.2, §5.4).
//! - [`task`]: [`run_task`], the seed's five-step scheme with the retry loop, from the first
//!   image to the report.
//! - [`observe`]: what a running task tells a display: each push's plan and every tick with
//!   the online landmarks, the behaviour so far and the predictive display's estimate.
//! - [`pid`], [`signal`]: the PID block and the force-signal detectors.
//! - [`probe`]: ticking an instrument and keeping the trace.
//!
//! Scenario settings: `[controller]` ([`ControllerParams`]), plus `[push]` and
//! `[simulation]` through [`PushSpec::from_setup`].

pub mod observe;
pub mod park;
pub mod pid;
pub mod plan;
pub mod probe;
pub mod push;
pub mod signal;
pub mod task;

pub use nanopush_physics::params::{ControllerParams, Strategy};
pub use observe::{PushStart, PushTick, TaskObserver, Unobserved};
pub use park::{Park, ParkError, ParkSettings, auto_park};
pub use pid::Pid;
pub use plan::{Plan, PushHeight, plan};
pub use probe::{Phase, Probe, Sample};
pub use push::{ContactOutcome, PushEnd, PushReport, PushSettings, ZControl, find_contact, push};
pub use task::{
    Attempt, Looks, Outcome, ParticleSelector, PushSpec, TaskError, TaskReport, TaskRequest,
    find_particle, run_task, run_task_observed, safety_limits,
};
