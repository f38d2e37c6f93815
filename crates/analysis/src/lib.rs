//! # nanopush-analysis
//!
//! What the force signal says about a push (MODEL.md §8.1, §11): the tip cannot image while it
//! pushes, so the particle's fate is read from the measured force F_meas against the stage
//! position.
//!
//! - [`events`]: the landmarks B (contact), E (shearing: the end of the stick rise) and D
//!   (contact loss), online ([`OnlineDetector`], sample by sample, allocation-free, with the
//!   latency of each landmark in samples) and offline ([`detect_events`], the same state machine
//!   over a whole trace).
//! - [`behaviour`]: motion-behaviour recognition (sliding, rolling, rotation, stick–slip,
//!   no motion, contact lost) from features with a physical meaning, online
//!   ([`OnlineAnalyzer`]) and offline ([`analyze`]), each with a confidence.
//! - [`predict`]: the predictive display, the particle position from the stage position and the
//!   force through the model (the height closure of MODEL.md §6.5 inverted for the force).
//! - [`estimate`]: friction and adhesion estimates from the shearing and sliding forces.
//! - [`evaluate`]: confusion matrix and landmark-index errors against ground truth.
//! - [`validate`]: what the offline [`analyze`] accepts as a trace ([`check_trace`]); a trace
//!   it cannot interpret is a [`TraceError`] with the reason.
//!
//! Pure: no files, terminal, clock or randomness. SI units throughout (m, N, s).

pub mod behaviour;
pub mod estimate;
pub mod evaluate;
pub mod events;
pub mod predict;
pub mod validate;

pub use behaviour::{
    Analysis, Behaviour, ClassifierParams, Features, OnlineAnalyzer, Update, analyze,
};
pub use estimate::{FrictionEstimate, estimate_friction};
pub use evaluate::{Confusion, EventErrors, TruthEvents};
pub use events::{
    Detection, DetectorParams, EventKind, Events, Landmark, OnlineDetector, detect_events,
};
pub use predict::{ParticleEstimate, Predictor};
pub use validate::{MAX_BACKTRACK, TraceError, check_trace, min_samples, push_segment};
