//! Detection on fields made here, independently of the simulator and of this crate's own
//! morphology: spheres of mixed sizes (3 to 40 pixels across) alone, in touching pairs, in
//! clusters and cut by the border, on a tilted, rough substrate, imaged by a spherical tip in
//! closed form, with white noise and scan-line offsets.
//!
//! The image of a sphere (centre (x_k, y_k, z_k), radius R) by a spherical tip of radius r:
//! the tip's centre rests at distance R + r from the sphere's centre, so its apex is at
//!
//! ```text
//! a_k(x, y) = z_k − r + √((R + r)² − d²)      for d = |(x, y) − (x_k, y_k)| < R + r
//! ```
//!
//! (the upper half of a sphere of radius R + r, lowered by r). On a plane of slope g the tip's
//! centre rests r·√(1 + g²) above it, so the apex is at s(x, y) + r·(√(1 + g²) − 1); a sphere
//! resting on it has its centre R·√(1 + g²) above the plane under it. The image of the union
//! is the highest of these contacts (dilation distributes over the union):
//!
//! ```text
//! I(x, y) = max( s(x, y) + r·(√(1 + g²) − 1),  max_k a_k(x, y) )
//! ```
//!
//! so a sphere lower than the tip (R < r) meets the substrate at d = 2√(R·r), and a larger
//! one ends in a step of R − r at d = R + r. The substrate s is a plane plus a few long
//! cosine waves (slopes below 0.3 %, where its curvature radius, over 50 µm, is far above
//! r, so the substrate's own image is s itself to 10⁻³ nm).

use nanopush_image::{DetectOptions, HeightMap, Particle, detect, remove_line_offsets};
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64;

const NM: f64 = 1e-9;

/// A true sphere: centre (x, y) and radius, m.
#[derive(Debug, Clone, Copy)]
struct Sphere {
    x: f64,
    y: f64,
    r: f64,
}

/// A field: the image, its spheres and, for each, whether its image reaches the border.
struct Field {
    map: HeightMap,
    spheres: Vec<Sphere>,
    border: Vec<bool>,
    pitch: f64,
    tip: f64,
}

/// The substrate: a plane of slopes (g_x, g_y) plus cosine waves (amplitude m, wave vector
/// rad/m, phase).
struct Substrate {
    slope: (f64, f64),
    waves: Vec<(f64, (f64, f64), f64)>,
}

impl Substrate {
    fn height(&self, x: f64, y: f64) -> f64 {
        self.slope.0 * x
            + self.slope.1 * y
            + self
                .waves
                .iter()
                .map(|&(a, (kx, ky), p)| a * (kx * x + ky * y + p).cos())
                .sum::<f64>()
    }

    /// |∇s|², dimensionless.
    fn slope_squared(&self, x: f64, y: f64) -> f64 {
        let (mut gx, mut gy) = self.slope;
        for &(a, (kx, ky), p) in &self.waves {
            let s = -a * (kx * x + ky * y + p).sin();
            gx += s * kx;
            gy += s * ky;
        }
        gx * gx + gy * gy
    }
}

/// A group of touching spheres to place: offsets from its centre (m) and radii (m).
type Group = Vec<(f64, f64, f64)>;

/// Spheres of radii `radii` touching in a ring around the group's centre (one sphere: alone;
/// two: a pair; three: a triangle; four: a square), turned by `angle`. Equal spheres of
/// radius R resting on a plane touch at centre distance 2R, unequal ones at 2√(R₁R₂).
fn group(radii: &[f64], angle: f64) -> Group {
    match radii.len() {
        1 => vec![(0.0, 0.0, radii[0])],
        2 => {
            let d = 2.0 * (radii[0] * radii[1]).sqrt();
            let (s, c) = angle.sin_cos();
            vec![
                (-0.5 * d * c, -0.5 * d * s, radii[0]),
                (0.5 * d * c, 0.5 * d * s, radii[1]),
            ]
        }
        n => {
            // equal radii on a regular polygon of side 2R
            let r = radii[0];
            let rho = r / (std::f64::consts::PI / n as f64).sin();
            (0..n)
                .map(|m| {
                    let t = angle + 2.0 * std::f64::consts::PI * m as f64 / n as f64;
                    (rho * t.cos(), rho * t.sin(), r)
                })
                .collect()
        }
    }
}

/// A random field of `n × n` pixels (seeded): four spheres cut by the border, two touching
/// pairs (10 to 24 pixels across, the second 0.8 to 1 times the first), a triangle and a
/// square cluster (8 to 14 pixels), and isolated spheres 3 to 40 pixels across (always
/// including 3-pixel and 40-pixel ones). Smaller touching spheres merge under the tip: their
/// saddle lies within noise of the lower top (MODEL.md §10, failure modes).
fn field(seed: u64, n: usize) -> Field {
    let mut rng = Pcg64::seed_from_u64(seed);
    let pitch = [5.0, 10.0, 20.0][rng.random_range(0..3)] * NM;
    let size = n as f64 * pitch;
    let tip = rng.random_range(10.0..25.0) * NM;
    let sigma = rng.random_range(0.2..0.5) * NM;
    let substrate = Substrate {
        slope: (rng.random_range(-0.02..0.02), rng.random_range(-0.02..0.02)),
        waves: (0..5)
            .map(|_| {
                let lambda = rng.random_range(1.5..3.0) * size;
                let t: f64 = rng.random_range(0.0..std::f64::consts::TAU);
                let k = std::f64::consts::TAU / lambda;
                (
                    rng.random_range(0.2..0.5) * NM,
                    (k * t.cos(), k * t.sin()),
                    rng.random_range(0.0..std::f64::consts::TAU),
                )
            })
            .collect(),
    };
    let diameter = |rng: &mut Pcg64, lo: f64, hi: f64| {
        (rng.random_range(f64::ln(lo)..f64::ln(hi))).exp() * pitch
    };
    // (centre, group, cut by the border)
    let mut placed: Vec<((f64, f64), Group, bool)> = Vec::new();
    let extent = |g: &Group| {
        g.iter()
            .map(|&(dx, dy, r)| dx.hypot(dy) + r + tip)
            .fold(0.0, f64::max)
    };
    let gap = 3.0 * pitch;
    let fits = |placed: &[((f64, f64), Group, bool)], c: (f64, f64), g: &Group| {
        placed
            .iter()
            .all(|(pc, pg, _)| (pc.0 - c.0).hypot(pc.1 - c.1) >= extent(pg) + extent(g) + gap)
    };
    // four spheres cut by the border, centres 0.3 to 0.9 radii inside
    for edge in 0..4 {
        let r = 0.5 * diameter(&mut rng, 8.0, 24.0);
        let along = rng.random_range(0.2..0.8) * size;
        let inside = rng.random_range(0.3..0.9) * r;
        let c = match edge {
            0 => (inside, along),
            1 => (size - inside, along),
            2 => (along, inside),
            _ => (along, size - inside),
        };
        let g = group(&[r], 0.0);
        if fits(&placed, c, &g) {
            placed.push((c, g, true));
        }
    }
    let mut groups: Vec<Group> = Vec::new();
    for _ in 0..2 {
        let r1 = 0.5 * diameter(&mut rng, 10.0, 24.0);
        let r2 = r1 * rng.random_range(0.8..1.0);
        groups.push(group(
            &[r1, r2],
            rng.random_range(0.0..std::f64::consts::TAU),
        ));
    }
    let r = 0.5 * diameter(&mut rng, 8.0, 14.0);
    groups.push(group(&[r; 3], rng.random_range(0.0..std::f64::consts::TAU)));
    let r = 0.5 * diameter(&mut rng, 8.0, 12.0);
    groups.push(group(&[r; 4], rng.random_range(0.0..std::f64::consts::TAU)));
    for d in [40.0, 3.0, 3.0, 3.0, 30.0] {
        groups.push(group(&[0.5 * d * pitch], 0.0));
    }
    for _ in 0..30 {
        let r = 0.5 * diameter(&mut rng, 3.0, 40.0);
        groups.push(group(&[r], 0.0));
    }
    for g in groups {
        let e = extent(&g) + gap;
        for _ in 0..400 {
            let c = (rng.random_range(e..size - e), rng.random_range(e..size - e));
            if fits(&placed, c, &g) {
                placed.push((c, g, false));
                break;
            }
        }
    }
    let mut spheres = Vec::new();
    let mut border = Vec::new();
    for (c, g, cut) in &placed {
        for &(dx, dy, r) in g {
            spheres.push(Sphere {
                x: c.0 + dx,
                y: c.1 + dy,
                r,
            });
            border.push(*cut);
        }
    }
    // the image: substrate contact, then each sphere's contact over its footprint
    let plane_lift = tip * ((1.0 + substrate.slope_squared(0.0, 0.0)).sqrt() - 1.0);
    let centre = |k: usize| {
        (
            (k % n) as f64 * pitch + 0.5 * pitch,
            (k / n) as f64 * pitch + 0.5 * pitch,
        )
    };
    let mut data: Vec<f64> = (0..n * n)
        .map(|k| {
            let (x, y) = centre(k);
            substrate.height(x, y) + plane_lift
        })
        .collect();
    for s in &spheres {
        let zc =
            substrate.height(s.x, s.y) + s.r * (1.0 + substrate.slope_squared(s.x, s.y)).sqrt();
        let reach = s.r + tip;
        let cols = ((s.x - reach) / pitch).floor().max(0.0) as usize
            ..(((s.x + reach) / pitch).ceil() as usize + 1).min(n);
        let rows = ((s.y - reach) / pitch).floor().max(0.0) as usize
            ..(((s.y + reach) / pitch).ceil() as usize + 1).min(n);
        for i in rows {
            for j in cols.clone() {
                let (x, y) = centre(i * n + j);
                let d2 = (x - s.x).powi(2) + (y - s.y).powi(2);
                if d2 < reach * reach {
                    let a = zc - tip + (reach * reach - d2).sqrt();
                    let v = &mut data[i * n + j];
                    *v = v.max(a);
                }
            }
        }
    }
    // scan-line offsets (2 nm RMS, far above the noise) and white noise
    let offsets = Normal::new(0.0, 2.0 * NM).expect("σ > 0");
    let noise = Normal::new(0.0, sigma).expect("σ > 0");
    for row in data.chunks_mut(n) {
        let o = offsets.sample(&mut rng);
        row.iter_mut()
            .for_each(|v| *v += o + noise.sample(&mut rng));
    }
    Field {
        map: HeightMap {
            xres: n,
            yres: n,
            xreal: size,
            yreal: size,
            xoff: 0.0,
            yoff: 0.0,
            data,
        },
        spheres,
        border,
        pitch,
        tip,
    }
}

/// Totals over fields: spheres, detections, matches, flag errors, interior matches, Σ|Δc|²
/// (px²), largest |ΔR|/R.
#[derive(Debug, Default)]
struct Tally {
    spheres: usize,
    found: usize,
    matched: usize,
    wrong_flags: usize,
    interior: usize,
    sum_sq_px: f64,
    max_radius: f64,
}

/// Each true sphere is matched to the nearest detection within half its radius (and at most
/// one pixel for the 3-pixel ones), each detection used once.
fn tally(fields: &[Field]) -> Tally {
    let mut t = Tally::default();
    for f in fields {
        let found: Vec<Particle> = detect(&remove_line_offsets(&f.map), &DetectOptions::default());
        t.spheres += f.spheres.len();
        t.found += found.len();
        let mut used = vec![false; found.len()];
        for (s, &cut) in f.spheres.iter().zip(&f.border) {
            let gate = (0.5 * s.r).max(f.pitch);
            let best = (0..found.len())
                .filter(|&k| !used[k])
                .map(|k| (k, (found[k].x - s.x).hypot(found[k].y - s.y)))
                .filter(|&(_, d)| d <= gate)
                .min_by(|a, b| a.1.total_cmp(&b.1));
            let Some((k, d)) = best else {
                eprintln!(
                    "missed sphere at ({:.1}, {:.1}) px, {:.1} px across (border {cut}, tip {:.0} nm)",
                    s.x / f.pitch,
                    s.y / f.pitch,
                    2.0 * s.r / f.pitch,
                    f.tip / NM
                );
                continue;
            };
            used[k] = true;
            t.matched += 1;
            t.wrong_flags += usize::from(found[k].touches_border != cut);
            if !cut {
                t.interior += 1;
                t.sum_sq_px += (d / f.pitch).powi(2);
                let e = (found[k].radius - s.r).abs() / s.r;
                if e > 0.02 {
                    eprintln!(
                        "radius {:.2} % at ({:.1}, {:.1}) px, {:.1} px across; centre {:.2} px off",
                        100.0 * e,
                        s.x / f.pitch,
                        s.y / f.pitch,
                        2.0 * s.r / f.pitch,
                        d / f.pitch
                    );
                }
                t.max_radius = t.max_radius.max(e);
            }
        }
        for (k, p) in found.iter().enumerate().filter(|(k, _)| !used[*k]) {
            eprintln!(
                "false detection {k} at ({:.1}, {:.1}) px, height {:.2} nm",
                p.x / f.pitch,
                p.y / f.pitch,
                p.height / NM
            );
        }
    }
    t
}

/// Recall and precision 1, every border flag right, centre RMS ≤ 0.2 px and radii within 3 %
/// on `fields` fields of the seeds from `first`.
fn check(first: u64, fields: u64) {
    let fields: Vec<Field> = (first..first + fields).map(|s| field(s, 256)).collect();
    let t = tally(&fields);
    let rms = (t.sum_sq_px / t.interior as f64).sqrt();
    eprintln!(
        "seeds {first}..: {} spheres, {} found, recall {:.4}, precision {:.4}, {} wrong border \
         flags; interior {}: centre RMS {rms:.3} px, radius max {:.2} %",
        t.spheres,
        t.found,
        t.matched as f64 / t.spheres as f64,
        t.matched as f64 / t.found.max(1) as f64,
        t.wrong_flags,
        t.interior,
        100.0 * t.max_radius
    );
    assert_eq!(t.matched, t.spheres, "recall");
    assert_eq!(t.found, t.matched, "precision");
    assert_eq!(t.wrong_flags, 0, "border flags");
    assert!(rms <= 0.2, "centre RMS {rms} px");
    assert!(t.max_radius <= 0.03, "radius error {}", t.max_radius);
}

#[test]
fn tuning_seed_fields() {
    check(1, 4);
}

#[test]
fn report_seed_fields() {
    check(1001, 4);
}

#[test]
fn fields_hold_what_they_promise() {
    // the generator itself: sizes from 3 to 40 px, touching spheres, border spheres, heights
    // differing at least 10×
    let f = field(1, 256);
    let d: Vec<f64> = f.spheres.iter().map(|s| 2.0 * s.r / f.pitch).collect();
    let (lo, hi) = d
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
    assert!(lo <= 3.0 + 1e-9 && hi >= 40.0 - 1e-9, "{lo} .. {hi}");
    assert!(f.border.iter().filter(|&&b| b).count() >= 3);
    let touching = f.spheres.iter().enumerate().any(|(a, s)| {
        f.spheres[a + 1..].iter().any(|t| {
            let d = (s.x - t.x).hypot(s.y - t.y);
            (d - 2.0 * (s.r * t.r).sqrt()).abs() < 1e-12
        })
    });
    assert!(touching);
    let big = f
        .spheres
        .iter()
        .find(|s| (2.0 * s.r / f.pitch - 40.0).abs() < 1e-9)
        .expect("a 40-px sphere");
    assert!(big.r >= 10.0 * f.spheres.iter().map(|s| s.r).fold(f64::INFINITY, f64::min) - 1e-15);
}
