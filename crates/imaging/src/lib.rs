//! # nanopush-imaging
//!
//! Simulated tapping-mode imaging (MODEL.md §9): [`sample`] holds the substrate and the
//! particles (the object the simulated AFM images and pushes), [`tapping`] the
//! amplitude–distance curve A(d) of the driven lever over the substrate, and [`scan`] the
//! raster scan with its z feedback, stage imperfections, noise and ground truth.
//!
//! The tip–substrate force law of the tapping lever is
//! `nanopush_physics::tip_surface::TipSurface`, shared with the simulated AFM's parking model;
//! height maps, the tip and the grey-scale morphology are those of `nanopush-image`.
//!
//! Everything is pure: no I/O, randomness only from the seeded generators of the scenario.

pub mod sample;
pub mod scan;
pub mod tapping;
