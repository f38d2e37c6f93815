//! Particle detection in a height map, above a local background (MODEL.md §10.2–10.4).

mod background;
pub(crate) mod cap_fit;
pub(crate) mod segment;

use rayon::prelude::*;

use crate::height_map::HeightMap;
use crate::level::{BACKGROUND_SAMPLES, Plane, background_plane, median, select_background};
use crate::morphology::erode;
use crate::tip::Tip;

/// How grains are cut out of the mask of significant pixels (`detect.segmentation`,
/// MODEL.md §10.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Segmentation {
    /// 8-connected components of the mask split at every saddle that lies at least
    /// [`PROMINENCE_FACTOR`]·σ_bg below the lower of the two peaks it joins (persistence of the
    /// lightly smoothed heights; the default). Splits touching particles of any size.
    #[default]
    Prominence,
    /// 8-connected components of the mask, unsplit.
    Threshold,
    /// Marker watershed of −h inside the mask, from local maxima at least `min_radius` apart.
    Watershed,
}

/// How a grain's sub-pixel centre is found (`detect.centre`, MODEL.md §10.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CentreMethod {
    /// Least-squares spherical cap on the pixels above 0.7·h_peak (the default). Near its top
    /// a sphere of radius R dilated by a tip of apex radius r is a sphere of radius R + r.
    #[default]
    CapFit,
    /// Centroid weighted by h − h_th over the grain.
    Centroid,
}

/// Detection options (algorithm settings, MODEL.md §10, \[choice\] defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectOptions {
    /// Grain segmentation; default [`Segmentation::Prominence`].
    pub segmentation: Segmentation,
    /// Centre method; default [`CentreMethod::CapFit`].
    pub centre: CentreMethod,
    /// R_min, m; default 50 nm. Grains smaller than π·R_min²/4 are dropped unless their
    /// estimated diameter 2R spans at least [`MIN_DIAMETER_PIXELS`] pixels; watershed
    /// markers are at least R_min apart.
    pub min_radius: f64,
    /// The tip, when known: then each particle also gets a tip-corrected diameter from the
    /// eroded image. Default `None`.
    pub tip: Option<Tip>,
    /// Background noise σ_bg, m. Default `None`: estimated as 1.4826·MAD of the background.
    pub noise: Option<f64>,
}

impl Default for DetectOptions {
    fn default() -> Self {
        Self {
            segmentation: Segmentation::Prominence,
            centre: CentreMethod::CapFit,
            min_radius: 50e-9,
            tip: None,
            noise: None,
        }
    }
}

/// A grain whose estimated diameter h_peak spans at least this many pixels is kept whatever
/// its area: a particle 3 pixels across must never be dropped, and the half pixel of margin
/// absorbs the error of the height estimate.
pub const MIN_DIAMETER_PIXELS: f64 = 2.5;

/// Significance: a pixel belongs to a grain when it stands more than NOISE_FACTOR·σ_bg above
/// the local background (MODEL.md §10.2).
pub const NOISE_FACTOR: f64 = 10.0;

/// Splitting: a saddle of the 3 × 3 binomially smoothed heights separates two particles when
/// the lower peak rises at least PROMINENCE_FACTOR·σ_bg above it (MODEL.md §10.2). The
/// smoothing leaves a noise of 0.375·σ_bg, so the depth is 5.3 smoothed σ: noise maxima on a
/// particle's top stay below it, while the tip-broadened saddle of two touching spheres 10
/// pixels across lies tens of σ_bg below their tops.
pub const PROMINENCE_FACTOR: f64 = 2.0;

/// Cap-fit pixels: those above CAP_FRACTION·h_peak (MODEL.md §10.3; at α = 20° the apex
/// sphere, not the cone, touches the particle there).
const CAP_FRACTION: f64 = 0.7;

/// σ of a normal distribution per unit MAD.
const MAD_TO_SIGMA: f64 = 1.482_602_218_505_602;

/// A detected particle. Lengths in m; heights above the substrate around it (the median of
/// its ring, MODEL.md §10.3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Particle {
    /// Centre x, m, in the map's coordinates ([`HeightMap::pixel_centre`]).
    pub x: f64,
    /// Centre y, m, in the map's coordinates.
    pub y: f64,
    /// R_est = h_peak/2, m: a sphere's apparent height is 2R whatever the tip (§10.4).
    pub radius: f64,
    /// h_peak, m: z_c + R_a of the cap fit, or the highest pixel for the centroid.
    pub height: f64,
    /// Pixels in the grain.
    pub area_px: usize,
    /// The grain reaches the first or last row or column.
    pub touches_border: bool,
    /// Apparent lateral diameter, m: 2·√(A/π) of the grain's area A at half its height
    /// (the equator of a sphere), which the tip broadens (§9.3).
    pub apparent_diameter: f64,
    /// The same measure on the image eroded by the known tip (Villarrubia's reconstruction),
    /// m; `None` without a tip.
    pub corrected_diameter: Option<f64>,
}

/// Find particles in a height map (MODEL.md §10.2–10.4).
///
/// 1. The map is levelled by its background plane ([`background_plane`]). A first pass takes the
///    8-connected grains of the pixels more than 10·σ₀ above the background median (σ₀ =
///    1.4826·MAD of the background); the largest grain's bounding box, E pixels on its longer
///    side, sets the half-width w = ⌊E/2⌋ + 2 of a flat square.
/// 2. Local background b = the opening of the map by that square (a relief narrower than the
///    square is removed, a plane or a substrate that varies slowly over 2w + 1 pixels is
///    kept). Heights h = z − b − m, with m the background median of z − b; σ_bg = `noise` or
///    1.4826·MAD of that background.
/// 3. Mask h > h_th = max(10·σ_bg, 10⁻³·h_max) (the second term only floors noise-free maps);
///    grains by [`Segmentation`], the default splitting at saddles [`PROMINENCE_FACTOR`]·σ_bg
///    deep in the 3 × 3 binomially smoothed heights.
/// 4. Each grain's heights are taken above the median of its substrate ring (the unmasked
///    pixels 2 to 5 pixels away), which follows a rough or tilted substrate under it. Centre
///    by [`CentreMethod`]; the cap fit is made with the plane of step 1 added back (the tilt
///    of the substrate does not tilt a sphere's image) and falls back to the centroid on fewer than five cap
///    pixels or a fit outside the grain.
/// 5. R = h_peak/2. Grains smaller than π·R_min²/4 are dropped unless h_peak ≥
///    [`MIN_DIAMETER_PIXELS`]·min(dx, dy). Border grains are kept and flagged.
///
/// Returns the particles in raster order of their first pixel; nothing for an inconsistent
/// or flat map.
pub fn detect(map: &HeightMap, options: &DetectOptions) -> Vec<Particle> {
    if !map.is_consistent() {
        return Vec::new();
    }
    let (xres, yres) = (map.xres, map.yres);
    let (dx, dy) = (map.dx(), map.dy());
    let plane = background_plane(map);
    // the plane row by row: its value at the row's first pixel plus a constant step per pixel
    let (x0, _) = map.pixel_centre(0, 0);
    let step = plane.at(x0 + dx, 0.0) - plane.at(x0, 0.0);
    let mut z = Vec::with_capacity(map.data.len());
    for (i, row) in map.data.chunks_exact(xres).enumerate() {
        let (x, y) = map.pixel_centre(i, 0);
        let start = plane.at(x, y);
        z.extend(
            row.iter()
                .enumerate()
                .map(|(j, v)| v - (start + j as f64 * step)),
        );
    }
    let Some((h, sigma)) = local_heights(&z, xres, yres, options.noise) else {
        return Vec::new();
    };
    let h_max = h.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if h_max.is_nan() || h_max <= 0.0 {
        return Vec::new();
    }
    let h_th = (NOISE_FACTOR * sigma).max(FLOOR_FRACTION * h_max);
    let mask: Vec<bool> = h.iter().map(|&v| v > h_th).collect();
    let mut grains = match options.segmentation {
        Segmentation::Prominence => {
            let smooth = binomial_3x3(&h, xres, yres);
            let depth = (PROMINENCE_FACTOR * sigma).max(FLOOR_FRACTION * h_max);
            segment::prominence(&smooth, &mask, xres, yres, depth)
        }
        Segmentation::Threshold => segment::components(&mask, xres, yres),
        Segmentation::Watershed => {
            segment::watershed(&h, &mask, xres, yres, (dx, dy), options.min_radius)
        }
    };
    let eroded = options
        .tip
        .map(|tip| erode(&map.with_data(h.clone()), &tip).data);
    let min_area_px = std::f64::consts::PI * options.min_radius.powi(2) / 4.0 / (dx * dy);
    let disc_diameter = |n: usize| 2.0 * (n as f64 * dx * dy / std::f64::consts::PI).sqrt();
    grains.sort_by_key(|g| g.first().copied());
    grains
        .par_iter()
        .filter_map(|grain| {
            let mut ring: Vec<f64> = background::ring(grain, &mask, xres, yres)
                .into_iter()
                .map(|k| h[k])
                .collect();
            let floor = median(&mut ring).unwrap_or(0.0);
            let (x, y, height) = match options.centre {
                CentreMethod::CapFit => cap_centre(map, &h, grain, floor, &plane)
                    .or_else(|| centroid(map, &h, grain, h_th, floor))?,
                CentreMethod::Centroid => centroid(map, &h, grain, h_th, floor)?,
            };
            let keep =
                grain.len() as f64 >= min_area_px || height >= MIN_DIAMETER_PIXELS * dx.min(dy);
            let half = floor + 0.5 * height;
            let touches_border = grain.iter().any(|&k| {
                let (i, j) = (k / xres, k % xres);
                i == 0 || j == 0 || i + 1 == yres || j + 1 == xres
            });
            keep.then(|| Particle {
                x,
                y,
                radius: 0.5 * height,
                height,
                area_px: grain.len(),
                touches_border,
                apparent_diameter: disc_diameter(grain.iter().filter(|&&k| h[k] >= half).count()),
                corrected_diameter: eroded
                    .as_ref()
                    .map(|e| disc_diameter(grain.iter().filter(|&&k| e[k] >= half).count())),
            })
        })
        .collect()
}

/// Numerical floor of the thresholds, as a fraction of h_max: it only matters on noise-free
/// maps (σ_bg = 0), where rounding would otherwise make the whole substrate significant.
const FLOOR_FRACTION: f64 = 1e-3;

/// Heights above the local background and σ_bg, m (steps 1–2 of [`detect`]), or `None`
/// for an empty map.
fn local_heights(
    z: &[f64],
    xres: usize,
    yres: usize,
    noise: Option<f64>,
) -> Option<(Vec<f64>, f64)> {
    let (base, mad) = background_level(z);
    let sigma = noise.unwrap_or(MAD_TO_SIGMA * mad).max(0.0);
    let z_max = z.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if z_max.is_nan() || z_max <= base {
        return None;
    }
    let cut = base + (NOISE_FACTOR * sigma).max(FLOOR_FRACTION * (z_max - base));
    let mask: Vec<bool> = z.iter().map(|&v| v > cut).collect();
    let extent = segment::components(&mask, xres, yres)
        .iter()
        .map(|g| {
            let (mut i0, mut i1, mut j0, mut j1) = (usize::MAX, 0, usize::MAX, 0);
            for &k in g {
                let (i, j) = (k / xres, k % xres);
                (i0, i1, j0, j1) = (i0.min(i), i1.max(i), j0.min(j), j1.max(j));
            }
            (i1 - i0 + 1).max(j1 - j0 + 1)
        })
        .max()
        .unwrap_or(0);
    let w = (extent / 2 + 2).min(xres.max(yres));
    let b = background::background(z, xres, yres, w);
    let r: Vec<f64> = z.iter().zip(&b).map(|(v, b)| v - b).collect();
    let (base, mad) = background_level(&r);
    let sigma = noise.unwrap_or(MAD_TO_SIGMA * mad).max(0.0);
    Some((r.iter().map(|v| v - base).collect(), sigma))
}

/// The 3 × 3 binomial smoothing (weights 1-2-1 by 1-2-1, renormalised at the borders) of an
/// `xres × yres` map: white noise of σ becomes 0.375·σ.
fn binomial_3x3(h: &[f64], xres: usize, yres: usize) -> Vec<f64> {
    let pass = |src: &[f64], step: usize, len: usize, pos: &dyn Fn(usize) -> usize| {
        let mut out = vec![0.0; src.len()];
        for k in 0..src.len() {
            let p = pos(k);
            let (mut s, mut w) = (2.0 * src[k], 2.0);
            if p > 0 {
                s += src[k - step];
                w += 1.0;
            }
            if p + 1 < len {
                s += src[k + step];
                w += 1.0;
            }
            out[k] = s / w;
        }
        out
    };
    let rows = pass(h, 1, xres, &|k| k % xres);
    pass(&rows, xres, yres, &|k| k / xres)
}

/// The particles of a scan given as one channel or as its trace and its retrace
/// (MODEL.md §10.3): [`detect`] on each map, and for a pair [`combine_trace_retrace`], which
/// cancels the feedback lag along the fast axis and keeps only particles seen both ways.
pub fn detect_scan(
    trace: &HeightMap,
    retrace: Option<&HeightMap>,
    options: &DetectOptions,
) -> Vec<Particle> {
    let found = detect(trace, options);
    match retrace {
        Some(r) => combine_trace_retrace(&found, &detect(r, options)),
        None => found,
    }
}

/// The final detections of a trace/retrace pair (MODEL.md §10.3): each trace particle is
/// paired with the nearest unpaired retrace particle whose centre lies within the trace
/// particle's diameter 2R (a feedback lag shifts the two images apart by up to about R on a
/// fast scan; touching neighbours are 2R apart), and the pair is replaced by its mean
/// (centre, radius, height, sizes).
/// Averaging cancels the first-order feedback lag along the fast axis, which shifts the
/// trace and the retrace by equal and opposite amounts. Unpaired detections are dropped:
/// a particle must be seen in both directions. Returns the pairs in trace order.
pub fn combine_trace_retrace(trace: &[Particle], retrace: &[Particle]) -> Vec<Particle> {
    let mut used = vec![false; retrace.len()];
    let mean = |a: f64, b: f64| 0.5 * (a + b);
    trace
        .iter()
        .filter_map(|t| {
            let (k, r) = retrace
                .iter()
                .enumerate()
                .filter(|(k, r)| !used[*k] && (r.x - t.x).hypot(r.y - t.y) <= 2.0 * t.radius)
                .min_by(|a, b| {
                    let da = (a.1.x - t.x).hypot(a.1.y - t.y);
                    let db = (b.1.x - t.x).hypot(b.1.y - t.y);
                    da.total_cmp(&db)
                })?;
            used[k] = true;
            Some(Particle {
                x: mean(t.x, r.x),
                y: mean(t.y, r.y),
                radius: mean(t.radius, r.radius),
                height: mean(t.height, r.height),
                area_px: (t.area_px + r.area_px).div_ceil(2),
                touches_border: t.touches_border || r.touches_border,
                apparent_diameter: mean(t.apparent_diameter, r.apparent_diameter),
                corrected_diameter: t
                    .corrected_diameter
                    .zip(r.corrected_diameter)
                    .map(|(a, b)| mean(a, b)),
            })
        })
        .collect()
}

/// Median and MAD of the background (values ≤ median + 3·MAD, three rounds), m, from at
/// most [`BACKGROUND_SAMPLES`] pixels taken at a fixed stride.
fn background_level(data: &[f64]) -> (f64, f64) {
    let stride = data.len().div_ceil(BACKGROUND_SAMPLES).max(1);
    let sampled: Vec<f64>;
    let data = if stride > 1 {
        sampled = data.iter().step_by(stride).copied().collect();
        &sampled[..]
    } else {
        data
    };
    let mut background = vec![true; data.len()];
    for _ in 0..3 {
        select_background(data, &mut background);
    }
    let mut bg: Vec<f64> = data
        .iter()
        .zip(&background)
        .filter_map(|(v, b)| b.then_some(*v))
        .collect();
    let m = median(&mut bg).unwrap_or(0.0);
    let mut dev: Vec<f64> = bg.iter().map(|v| (v - m).abs()).collect();
    (m, median(&mut dev).unwrap_or(0.0))
}

/// Cap fit on the grain's pixels above 0.7·h_peak, heights taken above `floor` (m) with the
/// background `plane` added back (a sphere's image on a tilted substrate is a sphere, which
/// levelling shears): (x_c, y_c, z_c + R_a − plane(x_c, y_c)), or `None` when the fit fails
/// or its centre leaves the grain's bounding box.
fn cap_centre(
    map: &HeightMap,
    h: &[f64],
    grain: &[usize],
    floor: f64,
    plane: &Plane,
) -> Option<(f64, f64, f64)> {
    let peak = grain
        .iter()
        .map(|&k| h[k] - floor)
        .fold(f64::NEG_INFINITY, f64::max);
    let mut points: Vec<(f64, f64, f64)> = grain
        .iter()
        .filter(|&&k| h[k] - floor > CAP_FRACTION * peak)
        .map(|&k| {
            let (x, y) = map.pixel_centre(k / map.xres, k % map.xres);
            (x, y, h[k] - floor + plane.at(x, y))
        })
        .collect();
    // start the fit at the highest pixel
    let top = (0..points.len()).max_by(|&a, &b| points[a].2.total_cmp(&points[b].2))?;
    points.swap(0, top);
    let cap = cap_fit::fit_cap(&points, map.dx().max(map.dy()))?;
    let (lo_x, hi_x, lo_y, hi_y) = points.iter().fold(
        (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ),
        |(a, b, c, d), p| (a.min(p.0), b.max(p.0), c.min(p.1), d.max(p.1)),
    );
    let inside = cap.x >= lo_x - map.dx()
        && cap.x <= hi_x + map.dx()
        && cap.y >= lo_y - map.dy()
        && cap.y <= hi_y + map.dy();
    let top = cap.top() - plane.at(cap.x, cap.y);
    (inside && top > 0.0 && top <= 2.0 * peak).then_some((cap.x, cap.y, top))
}

/// Centroid weighted by h − h_th: (x̄, ȳ, highest pixel above `floor`), m.
fn centroid(
    map: &HeightMap,
    h: &[f64],
    grain: &[usize],
    h_th: f64,
    floor: f64,
) -> Option<(f64, f64, f64)> {
    let (mut w, mut sx, mut sy, mut peak) = (0.0, 0.0, 0.0, f64::NEG_INFINITY);
    for &k in grain {
        let (x, y) = map.pixel_centre(k / map.xres, k % map.xres);
        let wk = (h[k] - h_th).max(0.0);
        w += wk;
        sx += wk * x;
        sy += wk * y;
        peak = peak.max(h[k]);
    }
    (w > 0.0).then(|| (sx / w, sy / w, peak - floor))
}

#[cfg(test)]
mod tests;
