//! # nanopush-sim
//!
//! The dynamic simulator of an AFM push (MODEL.md §6–7): the stage drives the cantilever base,
//! the tip pushes a particle across the substrate, and the simulator reports the force trace,
//! the motion mode and the located mode switches (contact, tip slip, shearing, stick–slip,
//! contact loss).
//!
//! ## Integrator: `hybrid_quasistatic` (MODEL.md §7.2)
//! The time scales span ~10⁹ rad/s (the particle on its substrate contact) to ~1 rad/s (the
//! push). The design is a singular-perturbation split:
//! - the particle, both compliant contacts and, while an equilibrium branch exists, the
//!   cantilever deflection are algebraic: solved by Newton along the base path
//!   ([`equilibrium`]);
//! - the stage and its servo are stepped exactly at the servo period (zero-order hold on the
//!   plant, `nanopush_physics::stage`);
//! - mode switches (the guards of MODEL.md §6.6) are located by bisection on the base path,
//!   to 0.1 pm of base travel;
//! - where the equilibrium branch ends (an unstable friction drop: stick–slip), the cantilever
//!   point mass is integrated in time with the particle still algebraic ([`dynamic`]) until
//!   the particle sticks again.
//!
//! Imaging (MODEL.md §9: the sample, the tapping-mode curve, the raster scan) is the crate
//! `nanopush-imaging`.
//!
//! Everything is pure: no I/O, randomness only from the seeded generator of the scenario.

pub mod driver;
pub mod dynamic;
pub mod equilibrium;
pub mod plant;
mod radau;
pub mod session;
pub mod spatial;
pub mod study;
pub mod trace;

pub use driver::{SimError, force_reference_of, force_sensitivity_of, simulate, trial_force};
pub use session::{ContactForces, ContactSession};
pub use trace::{Event, EventKind, Mode, Sample, SimResult, Stats, Summary};
