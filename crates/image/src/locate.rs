//! Locating one particle in a local scan of a few lines (MODEL.md §10, item 9).
//!
//! A controller that knows roughly where a particle is (where a push should have left it)
//! does not need a whole image to find it: a frame of a few lines across the expected
//! position, wide enough for the particle's cap and the position error, gives its centre by
//! the same cap fit as [`mod@crate::detect`] (the image of a sphere through a spherical tip apex
//! is a sphere of radius R + r, MODEL.md §9.3, so a cap fitted to the pixels near its top
//! gives the centre on both axes, across the lines as well as along them). The general
//! detector's local background (a grey-scale opening with a disc larger than the particle)
//! does not exist in a frame of a few lines, so the substrate here is a plane through the
//! frame's lowest pixels.
//!
//! The scan decides only when the particle's top lies inside it with a line on each side and
//! its cap clear of both ends of the lines; otherwise [`locate_in_lines`] says why
//! ([`Undecided`]) and the caller takes a full image.

use nalgebra::{Matrix3, Vector3};

use crate::HeightMap;
use crate::detect::Particle;
use crate::detect::cap_fit::fit_cap;
use crate::detect::segment::components;

/// Pixels above this fraction of the expected apex height h_exp belong to a particle.
const PARTICLE_FRACTION: f64 = 0.5;
/// Substrate pixels: within this fraction of h_exp above the frame's low level.
const SUBSTRATE_FRACTION: f64 = 0.25;
/// The low level: this quantile of the frame's heights.
const LOW_QUANTILE: f64 = 0.1;
/// Cap-fit pixels: above this fraction of the particle's peak (as [`mod@crate::detect`]).
const CAP_FRACTION: f64 = 0.7;
/// Fewest lines crossing the cap (the centre across the lines needs a curvature).
pub const MIN_CAP_LINES: usize = 3;

/// A particle located in a local scan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Located {
    /// Centre x, m, in the map's coordinates ([`HeightMap::pixel_centre`]).
    pub x: f64,
    /// Centre y, m.
    pub y: f64,
    /// Apex height above the substrate plane, m (2R for a sphere).
    pub height: f64,
    /// Pixels above half the expected height (the particle's footprint in the frame).
    pub area_px: usize,
    /// Pixels of the cap fit.
    pub cap_pixels: usize,
    /// Lines that cross the cap.
    pub cap_lines: usize,
    /// Apparent lateral diameter, m: 2·√(A/π) of the footprint area A at half the height.
    pub apparent_diameter: f64,
}

impl Located {
    /// As a detection: R_est = h/2 (§10.4), not touching a border (the scan decided).
    pub fn particle(&self) -> Particle {
        Particle {
            x: self.x,
            y: self.y,
            radius: 0.5 * self.height,
            height: self.height,
            area_px: self.area_px,
            touches_border: false,
            apparent_diameter: self.apparent_diameter,
            corrected_diameter: None,
        }
    }
}

/// Why a local scan could not decide where the particle is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Undecided {
    /// The frame is too small to locate anything.
    TooSmall {
        /// Pixels per line.
        xres: usize,
        /// Lines.
        yres: usize,
    },
    /// The expected height is not a positive finite length.
    BadHeight {
        /// The given h_exp, m.
        expected: f64,
    },
    /// Nothing in the frame rises to half the expected height.
    NoParticle {
        /// The highest point above the substrate plane, m.
        highest: f64,
        /// The expected apex height h_exp, m.
        expected: f64,
    },
    /// The particle's top, or its cap, reaches an edge of the frame: it may be outside.
    AtEdge {
        /// `left`, `right` (the ends of the lines), `first line` or `last line`.
        edge: &'static str,
    },
    /// Too few lines cross the cap to fix its centre across the lines.
    TooFewLines {
        /// Lines through the cap.
        lines: usize,
    },
    /// The cap fit did not converge on a cap over the particle's pixels.
    FitFailed,
}

impl std::fmt::Display for Undecided {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Undecided::TooSmall { xres, yres } => write!(
                f,
                "a local scan of {xres} pixels × {yres} lines: at least 4 pixels per line and \
                 {MIN_CAP_LINES} lines are needed"
            ),
            Undecided::BadHeight { expected } => {
                write!(
                    f,
                    "expected height {expected:e} m: allowed a finite length > 0 m"
                )
            }
            Undecided::NoParticle { highest, expected } => write!(
                f,
                "no particle: the highest point is {:.1} nm above the substrate, below half \
                 the expected {:.1} nm",
                highest * 1e9,
                expected * 1e9
            ),
            Undecided::AtEdge { edge } => {
                write!(f, "the particle reaches the {edge} of the local scan")
            }
            Undecided::TooFewLines { lines } => write!(
                f,
                "{lines} lines cross the particle's cap; at least {MIN_CAP_LINES} are needed"
            ),
            Undecided::FitFailed => write!(f, "the cap fit found no cap over the particle"),
        }
    }
}

impl std::error::Error for Undecided {}

/// Locates the particle nearest the frame's centre in a local scan (MODEL.md §10, item 9):
///
/// 1. substrate: the least-squares plane z_s(x, y) through the pixels within
///    0.25·h_exp of the frame's 10 % height quantile; h = z − z_s;
/// 2. particles: 8-connected components of h > 0.5·h_exp; the one whose highest pixel is
///    nearest the frame centre;
/// 3. cap: its pixels above 0.7·h_peak, fitted by the spherical cap of [`mod@crate::detect`]
///    (Levenberg–Marquardt on z − z_s(x_c, y_c), so a tilt does not shear it);
/// 4. decided only if the highest pixel is on neither the first nor the last line, the cap
///    touches neither end of the lines, at least [`MIN_CAP_LINES`] lines cross it, and the fit's
///    centre lies within the cap's pixels' span (± a pixel).
///
/// `expected_height` h_exp is the apex height the particle had in the last image, m (2R).
/// Validity: a particle image that is a cap near its top (spheres, and rounded particles
/// generally); lines along x, any pitch.
pub fn locate_in_lines(map: &HeightMap, expected_height: f64) -> Result<Located, Undecided> {
    let (xres, yres) = (map.xres, map.yres);
    if !map.is_consistent() || xres < 4 || yres < MIN_CAP_LINES {
        return Err(Undecided::TooSmall { xres, yres });
    }
    if !(expected_height.is_finite() && expected_height > 0.0) {
        return Err(Undecided::BadHeight {
            expected: expected_height,
        });
    }
    let plane = substrate_plane(map, expected_height);
    let at = |k: usize| map.pixel_centre(k / xres, k % xres);
    let h: Vec<f64> = (0..map.data.len())
        .map(|k| {
            let (x, y) = at(k);
            map.data[k] - plane.dot(&Vector3::new(1.0, x, y))
        })
        .collect();
    let highest = h.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let threshold = PARTICLE_FRACTION * expected_height;
    let mask: Vec<bool> = h.iter().map(|&v| v > threshold).collect();
    let components = components(&mask, xres, yres);
    let centre = (map.xoff + 0.5 * map.xreal, map.yoff + 0.5 * map.yreal);
    let peak_of = |c: &[usize]| -> usize {
        *c.iter()
            .max_by(|&&a, &&b| h[a].total_cmp(&h[b]))
            .expect("components are not empty")
    };
    let Some(particle) = components.iter().min_by(|a, b| {
        let d = |c: &[usize]| {
            let (x, y) = at(peak_of(c));
            (x - centre.0).hypot(y - centre.1)
        };
        d(a).total_cmp(&d(b))
    }) else {
        return Err(Undecided::NoParticle {
            highest,
            expected: expected_height,
        });
    };
    let top = peak_of(particle);
    let peak = h[top];
    match top / xres {
        0 => return Err(Undecided::AtEdge { edge: "first line" }),
        i if i + 1 == yres => return Err(Undecided::AtEdge { edge: "last line" }),
        _ => {}
    }
    let cap: Vec<usize> = particle
        .iter()
        .copied()
        .filter(|&k| h[k] > CAP_FRACTION * peak)
        .collect();
    if cap.iter().any(|&k| k % xres == 0) {
        return Err(Undecided::AtEdge { edge: "left end" });
    }
    if cap.iter().any(|&k| k % xres + 1 == xres) {
        return Err(Undecided::AtEdge { edge: "right end" });
    }
    let mut lines: Vec<usize> = cap.iter().map(|&k| k / xres).collect();
    lines.sort_unstable();
    lines.dedup();
    if lines.len() < MIN_CAP_LINES {
        return Err(Undecided::TooFewLines { lines: lines.len() });
    }
    let z_top = map.data[top];
    let mut points: Vec<(f64, f64, f64)> = cap
        .iter()
        .map(|&k| {
            let (x, y) = at(k);
            (x, y, map.data[k] - z_top)
        })
        .collect();
    // start the fit at the highest pixel
    let first = cap.iter().position(|&k| k == top).unwrap_or(0);
    points.swap(0, first);
    let fit = fit_cap(&points, map.dx().max(map.dy())).ok_or(Undecided::FitFailed)?;
    let span = |f: fn(&(f64, f64, f64)) -> f64| {
        points
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            })
    };
    let (x_lo, x_hi) = span(|p| p.0);
    let (y_lo, y_hi) = span(|p| p.1);
    let inside = fit.x >= x_lo - map.dx()
        && fit.x <= x_hi + map.dx()
        && fit.y >= y_lo - map.dy()
        && fit.y <= y_hi + map.dy();
    let height = fit.top() + z_top - plane.dot(&Vector3::new(1.0, fit.x, fit.y));
    if !(inside && height > 0.0 && height <= 2.0 * peak) {
        return Err(Undecided::FitFailed);
    }
    let area_px = particle.iter().filter(|&&k| h[k] >= 0.5 * peak).count();
    Ok(Located {
        x: fit.x,
        y: fit.y,
        height,
        area_px,
        cap_pixels: cap.len(),
        cap_lines: lines.len(),
        apparent_diameter: 2.0
            * (area_px as f64 * map.dx() * map.dy() / std::f64::consts::PI).sqrt(),
    })
}

/// Coefficients (a, b, c) of the substrate plane z = a + b·x + c·y, m, m/m, m/m: least squares
/// through the pixels within 0.25·h_exp above the frame's 10 % quantile (their mean level
/// when they do not fix a plane).
fn substrate_plane(map: &HeightMap, expected: f64) -> Vector3<f64> {
    let mut sorted = map.data.clone();
    sorted.sort_unstable_by(f64::total_cmp);
    let low = sorted[((sorted.len() - 1) as f64 * LOW_QUANTILE) as usize];
    let limit = low + SUBSTRATE_FRACTION * expected;
    let xres = map.xres;
    let (mut ata, mut atz, mut sum, mut n) = (Matrix3::zeros(), Vector3::zeros(), 0.0, 0usize);
    // coordinates relative to the frame centre, for conditioning
    let (cx, cy) = (map.xoff + 0.5 * map.xreal, map.yoff + 0.5 * map.yreal);
    for (k, &z) in map.data.iter().enumerate() {
        if z > limit {
            continue;
        }
        let (x, y) = map.pixel_centre(k / xres, k % xres);
        let a = Vector3::new(1.0, x - cx, y - cy);
        ata += a * a.transpose();
        atz += a * z;
        sum += z;
        n += 1;
    }
    let local = ata
        .lu()
        .solve(&atz)
        .filter(|p| p.iter().all(|v| v.is_finite()))
        .unwrap_or_else(|| Vector3::new(sum / n.max(1) as f64, 0.0, 0.0));
    // back to absolute coordinates: a − b·cx − c·cy
    Vector3::new(local[0] - local[1] * cx - local[2] * cy, local[1], local[2])
}
