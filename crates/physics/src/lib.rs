//! # nanopush-physics
//!
//! The pure physics of AFM nanoparticle pushing, after M. Sitti and H. Hashimoto, "Controlled
//! Pushing of Nanoparticles: Modeling and Experiments", IEEE/ASME Trans. Mechatronics 5(2),
//! 2000 (the *seed*), as fixed by the project's reference model `MODEL.md`.
//!
//! Everything here is SI (m, N, Pa, J, kg, s, rad), takes plain numbers or validated parameter
//! structs, and does no I/O: no files, no terminal, no clock. Adhesion forces are positive
//! magnitudes of attraction; contact loads are positive when compressive (MODEL.md §1.2).
//!
//! Layout, by physical noun:
//! - [`vdw`]: van der Waals sphere–sphere and sphere–plane, Hamaker combining rules;
//! - [`capillary`]: Kelvin radius, water film, meniscus force and its hysteresis;
//! - [`electrostatic`]: contact-potential forces;
//! - [`contact`]: JKR, DMT and Hertz contact, Mindlin stiffness, Tabor parameter;
//! - [`friction`]: Amontons-with-adhesion, Bowden–Tabor, slip weakening;
//! - [`checks`]: the seed's design conditions (8) and (9) and the pushability limits;
//! - [`cantilever`]: beam stiffnesses, resonance, tilted 3-D compliance, sensor signal;
//! - [`stage`]: the per-axis piezo stage with servo and imperfections;
//! - [`materials`]: a small materials library with sources;
//! - [`budget`]: the force budget of a whole set-up;
//! - [`pushing`]: closed forms of pushing: pushing height, shearing point, steady sliding;
//! - [`tip_surface`]: the tip apex on the bare substrate: the pair's constants and force laws;
//! - [`params`]: the parameter structs a scenario file fills.

pub mod budget;
pub mod cantilever;
pub mod capillary;
pub mod checks;
pub mod consts;
pub mod contact;
pub mod electrostatic;
pub mod friction;
pub mod materials;
pub mod params;
pub mod pushing;
pub mod roots;
pub mod stage;
pub mod tip_surface;
pub mod vdw;
