//! # nanopush-image
//!
//! Height maps with their physical extent, tip–sample morphology and particle detection
//! (MODEL.md §9.3 and §10). Everything is pure: no files, no clock, no randomness.
//!
//! - [`height_map`]: [`HeightMap`], Gwyddion's data-field layout and pixel-centre convention.
//! - [`tip`]: the sphere-on-cone [`Tip`] profile and its discrete structuring element
//!   [`Kernel`].
//! - [`morphology`]: the true surface of spheres on a flat, tip dilation (the image) and
//!   Villarrubia's erosion (the surface reconstruction).
//! - [`level`]: plane and row levelling on robustly selected background pixels, and the
//!   removal of line offsets that keeps the tilt (what detection should be given).
//! - [`mod@detect`]: a local background (grey-scale opening), segmentation (prominence,
//!   threshold or watershed), sub-pixel centres (cap fit or
//!   centroid), size from height.
//! - [`locate`]: one particle in a local scan of a few lines (the cap fit across lines),
//!   or why the scan cannot decide.
//! - [`mod@score`]: matching detections to ground truth (Hungarian assignment) and error metrics.
//!
//! All lengths are metres; heights are metres above the substrate plane.
//!
//! ## References
//! - J. S. Villarrubia, "Algorithms for scanned probe microscope image simulation, surface
//!   reconstruction, and tip estimation", J. Res. Natl. Inst. Stand. Technol. 102, 425 (1997).
//! - D. Nečas, P. Klapetek, "Gwyddion: an open-source software for SPM data analysis",
//!   Cent. Eur. J. Phys. 10, 181 (2012) (data-field conventions, grain marking).

pub mod detect;
pub mod height_map;
pub mod level;
pub mod locate;
pub mod morphology;
pub mod score;
pub mod tip;

pub use detect::{
    CentreMethod, DetectOptions, Particle, Segmentation, combine_trace_retrace, detect, detect_scan,
};
pub use height_map::HeightMap;
pub use level::{Plane, background_plane, level_plane, level_rows, remove_line_offsets};
pub use locate::{Located, Undecided, locate_in_lines};
pub use morphology::{dilate, erode, true_surface};
pub use score::{Score, score};
pub use tip::{Kernel, Tip};
