//! # nanopush-control
//!
//! Controller laws, pure and clock-free: each takes the measurement of one control interval
//! and returns the next command. The pushing controllers (constant height, constant force,
//! MODEL.md §8) and the simulator's constant-force mode use the same laws, so what is
//! simulated is what runs on the instrument.

pub mod force_law;

pub use force_law::{Adaptation, ForceController, ForceLaw};
