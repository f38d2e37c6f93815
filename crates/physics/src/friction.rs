//! Friction at the particle–substrate and tip–particle contacts, seed (7) (MODEL.md §2.8):
//! Amontons with adhesion (default), Bowden–Tabor, and the static-to-kinetic transition
//! (slip weakening or step) with the stick–slip estimates of §6.4.

pub mod amontons;
pub mod bowden_tabor;
pub mod slip_weakening;

pub use amontons::{kinetic_force, static_limit};
pub use bowden_tabor::{bowden_tabor_shear_strength_matching, friction_force};
pub use slip_weakening::{
    StickSlip, coefficient, equivalent_slip, healed, sliding_is_stable, spring_block_stick_slip,
    static_coefficient, weakened_fraction,
};

pub use crate::params::FrictionTransition;
