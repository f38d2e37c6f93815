//! A simulated AFM (MODEL.md §4–§9): the stage, the lever and its sensor, the tip on the
//! substrate, the push simulator on each particle of one sample, and the imaging model,
//! behind the `nanopush_instrument::Instrument` trait the controllers drive.

mod afm;
pub mod harness;
pub mod monte_carlo;
pub mod report;
pub mod tip_substrate;

pub use afm::{ParticleEvent, SimulatedAfm, TruthSample};
