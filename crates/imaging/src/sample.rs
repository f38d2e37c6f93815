//! The sample: a substrate (flat, optionally tilted and rough) carrying spherical particles
//! (MODEL.md §9.3), built from the `[sample]` scenario section. The simulated AFM images it
//! ([`crate::scan`]) and moves its particles when it pushes them: the particle list is plain,
//! public and mutable.
//!
//! Frame: the sample frame, m, with the field's corner at (0, 0), z up from the mean
//! substrate plane through the origin.
//!
//! - **Substrate**: z_s(x, y) = tan(φ_x)·x + tan(φ_y)·y + h_r(x, y), with φ_x, φ_y the tilts
//!   and h_r a stationary Gaussian random field of RMS σ_r and Gaussian correlation
//!   C(ρ) = σ_r²·exp(−ρ²/ℓ²).
//! - **Roughness synthesis** (the randomisation method, spectral synthesis without a grid):
//!   h_r(x) = σ_r·√(2/N)·Σ_n cos(k_n·x + ψ_n), n = 1..N (N = [`ROUGHNESS_MODES`]), with wave
//!   vectors k_n drawn from the normalised power spectrum of C — for the Gaussian correlation
//!   a normal law with σ_k = √2/ℓ per component — and phases ψ_n uniform in [0, 2π). Then
//!   E[h_r(x)·h_r(x + ρ)] = σ_r²·E[cos(k·ρ)] = σ_r²·exp(−ρ²/ℓ²) exactly, the spatial RMS of one
//!   realisation is σ_r, and the field is Gaussian to O(N^−½) (central limit). It can be
//!   evaluated anywhere, so images at any pitch see the same substrate. Source: R. H.
//!   Kraichnan, Phys. Fluids 13, 22 (1970); M. Shinozuka, G. Deodatis, Appl. Mech. Rev. 44,
//!   191 (1991).
//! - **Particles**: spheres resting on the substrate, centre height z_s(x_k, y_k) + R_k (the
//!   small-slope limit: exact on a flat, and off by R·(1/cosφ − 1) on a plane tilted by φ).
//!
//! Pure: randomness only from a Pcg64 seeded with `sample.seed`.

use nanopush_image::HeightMap;
use nanopush_physics::params::{SampleParams, SampleSource, Setup};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal, StandardUniform};
use rand_pcg::Pcg64;
use rayon::prelude::*;
use std::collections::HashMap;
use std::f64::consts::TAU;

/// Number of Fourier modes N of the roughness field.
pub const ROUGHNESS_MODES: usize = 512;
/// Random placement gives up after this many rejected draws per requested particle.
pub const PLACEMENT_ATTEMPTS: u32 = 1000;

/// One spherical particle on the sample. Lengths in m.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SampleParticle {
    /// Centre [x, y] in the sample frame, m.
    pub position: [f64; 2],
    /// Radius R, m.
    pub radius: f64,
    /// `true`: semi-fixed (stays put under imaging, moves only when pushed); `false`: free.
    pub fixed: bool,
}

/// One Fourier mode of the roughness: wave vector (rad/m) and phase (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Mode {
    kx: f64,
    ky: f64,
    phase: f64,
}

/// The substrate topography z_s(x, y), m (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct Substrate {
    /// Slopes [tan φ_x, tan φ_y], dimensionless.
    pub slope: [f64; 2],
    /// Mode amplitude σ_r·√(2/N), m (0 for a smooth substrate).
    amplitude: f64,
    modes: Vec<Mode>,
}

impl Substrate {
    /// A plane of slopes [tan φ_x, tan φ_y] through the origin, no roughness.
    pub fn plane(slope: [f64; 2]) -> Self {
        Self {
            slope,
            amplitude: 0.0,
            modes: Vec::new(),
        }
    }

    /// A plane with Gaussian roughness of RMS `rms` (m) and correlation length
    /// `correlation_length` (m), drawn from `rng` ([`ROUGHNESS_MODES`] modes).
    pub fn rough(
        slope: [f64; 2],
        rms: f64,
        correlation_length: f64,
        rng: &mut Pcg64,
    ) -> Result<Self, SampleError> {
        if !(rms.is_finite() && rms >= 0.0) {
            return Err(SampleError::Parameter {
                name: "sample.roughness_rms",
                value: rms,
                allowed: ">= 0 m",
            });
        }
        if rms == 0.0 {
            return Ok(Self::plane(slope));
        }
        let sigma_k = std::f64::consts::SQRT_2 / correlation_length;
        let normal = Normal::new(0.0, sigma_k).map_err(|_| SampleError::Parameter {
            name: "sample.roughness_correlation_length",
            value: correlation_length,
            allowed: "> 0 m",
        })?;
        let modes = (0..ROUGHNESS_MODES)
            .map(|_| Mode {
                kx: normal.sample(rng),
                ky: normal.sample(rng),
                phase: TAU * unit(rng),
            })
            .collect();
        Ok(Self {
            slope,
            amplitude: rms * (2.0 / ROUGHNESS_MODES as f64).sqrt(),
            modes,
        })
    }

    /// z_s(x, y) = tan φ_x·x + tan φ_y·y + σ_r·√(2/N)·Σ cos(k_n·(x, y) + ψ_n), m.
    pub fn height(&self, x: f64, y: f64) -> f64 {
        let rough: f64 = self
            .modes
            .iter()
            .map(|m| (m.kx * x + m.ky * y + m.phase).cos())
            .sum();
        self.slope[0] * x + self.slope[1] * y + self.amplitude * rough
    }

    /// z_s at the pixel centres of `grid`, row-major (row 0 first), m. The roughness is summed
    /// separably: cos(a + b) = cos a·cos b − sin a·sin b with a = k_x·x_j, b = k_y·y_i + ψ.
    fn on_grid(&self, grid: &Grid) -> Vec<f64> {
        let [nx, ny] = grid.pixels;
        let xs: Vec<f64> = (0..nx).map(|j| grid.centre_x(j)).collect();
        let ys: Vec<f64> = (0..ny).map(|i| grid.centre_y(i)).collect();
        let mut out = vec![0.0; nx * ny];
        out.par_chunks_mut(nx.max(1))
            .enumerate()
            .for_each(|(i, row)| {
                let y = ys[i];
                for (j, v) in row.iter_mut().enumerate() {
                    *v = self.slope[0] * xs[j] + self.slope[1] * y;
                }
                for m in &self.modes {
                    let (sb, cb) = (m.ky * y + m.phase).sin_cos();
                    for (j, v) in row.iter_mut().enumerate() {
                        let (sa, ca) = (m.kx * xs[j]).sin_cos();
                        *v += self.amplitude * (ca * cb - sa * sb);
                    }
                }
            });
        out
    }
}

/// A regular grid in the sample frame: `pixels` = [columns along x, rows along y] over
/// `size` (m) with its corner at `origin` (m); pixel centres follow Gwyddion's convention
/// (x = origin_x + (j + ½)·size_x/columns).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// Corner [x, y], m.
    pub origin: [f64; 2],
    /// Extent [x, y], m.
    pub size: [f64; 2],
    /// [columns, rows].
    pub pixels: [usize; 2],
}

impl Grid {
    /// x of column j's centre, m.
    pub fn centre_x(&self, j: usize) -> f64 {
        self.origin[0] + (j as f64 + 0.5) * self.size[0] / self.pixels[0] as f64
    }

    /// y of row i's centre, m.
    pub fn centre_y(&self, i: usize) -> f64 {
        self.origin[1] + (i as f64 + 0.5) * self.size[1] / self.pixels[1] as f64
    }
}

/// Errors of building a sample.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SampleError {
    /// A parameter is outside its valid range.
    #[error("sample parameter `{name}` = {value:e}: {allowed}")]
    Parameter {
        /// Scenario key.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
    /// Two particles of the explicit list overlap.
    #[error(
        "sample.particles[{second}] overlaps sample.particles[{first}]: centre distance {distance:e} m < R + R' = {contact:e} m"
    )]
    Overlap {
        /// Index of the earlier particle.
        first: usize,
        /// Index of the later particle.
        second: usize,
        /// Their centre distance, m.
        distance: f64,
        /// The sum of their radii, m.
        contact: f64,
    },
    /// Random placement could not fit the requested particles into the field.
    #[error(
        "sample.random_count = {requested}: only {placed} non-overlapping particles fit in the field after {attempts} draws; enlarge sample.field_size or lower the count, radius or gap"
    )]
    Crowded {
        /// Particles requested.
        requested: u32,
        /// Particles placed.
        placed: usize,
        /// Draws made.
        attempts: u64,
    },
}

/// A substrate with spherical particles (MODEL.md §9.3).
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Field size [x, y], m (random particles lie inside it).
    pub field_size: [f64; 2],
    /// The substrate topography.
    pub substrate: Substrate,
    /// The particles, in list order (explicit) or draw order (random). Mutable: the
    /// simulated AFM moves them.
    pub particles: Vec<SampleParticle>,
}

impl Sample {
    /// The sample of a scenario's `[sample]` section.
    pub fn from_setup(setup: &Setup) -> Result<Sample, SampleError> {
        Self::from_params(&setup.sample)
    }

    /// The sample of `[sample]` parameters: the explicit list (overlaps refused, naming the
    /// particle indices) or `random_count` particles placed uniformly, fully inside the field,
    /// at least `random_min_gap` apart surface to surface (rejection sampling, at most
    /// [`PLACEMENT_ATTEMPTS`] draws per particle). The roughness is drawn first, then the
    /// particles, from one Pcg64 seeded with `seed`.
    pub fn from_params(p: &SampleParams) -> Result<Sample, SampleError> {
        let mut rng = Pcg64::seed_from_u64(p.seed);
        for v in p.field_size {
            if !(v > 0.0 && v.is_finite()) {
                return Err(SampleError::Parameter {
                    name: "sample.field_size",
                    value: v,
                    allowed: "> 0 m (finite)",
                });
            }
        }
        let substrate = Substrate::rough(
            [p.tilt_x().tan(), p.tilt_y().tan()],
            p.roughness_rms,
            p.roughness_correlation_length,
            &mut rng,
        )?;
        let particles = match p.source {
            SampleSource::List => {
                let list: Vec<SampleParticle> = p
                    .particles
                    .iter()
                    .map(|q| SampleParticle {
                        position: [q.x, q.y],
                        radius: q.radius,
                        fixed: q.fixed,
                    })
                    .collect();
                for q in &list {
                    if !(q.radius > 0.0 && q.radius.is_finite()) {
                        return Err(SampleError::Parameter {
                            name: "sample.particles.radius",
                            value: q.radius,
                            allowed: "> 0 m (finite)",
                        });
                    }
                }
                if let Some((first, second, distance, contact)) = first_overlap(&list, 0.0) {
                    return Err(SampleError::Overlap {
                        first,
                        second,
                        distance,
                        contact,
                    });
                }
                list
            }
            SampleSource::Random => random_particles(p, &mut rng)?,
        };
        Ok(Sample {
            field_size: p.field_size,
            substrate,
            particles,
        })
    }

    /// Substrate height z_s(x, y) at a point of the sample frame, m.
    pub fn substrate_height(&self, x: f64, y: f64) -> f64 {
        self.substrate.height(x, y)
    }

    /// The true surface at the pixel centres of `grid` (MODEL.md §9.3), no tip:
    ///
    /// ```text
    /// s(x, y) = max( z_s(x, y),  max_k [ z_s(x_k, y_k) + R_k + √(R_k² − ρ_k²) ] )
    /// ```
    ///
    /// ρ_k = lateral distance to particle k's centre (m), R_k its radius (m), z_s the
    /// substrate. The map's offsets are the grid origin (Gwyddion's pixel-centre convention).
    pub fn true_surface(&self, grid: &Grid) -> HeightMap {
        let [nx, ny] = grid.pixels;
        let mut map = HeightMap {
            xres: nx,
            yres: ny,
            xreal: grid.size[0],
            yreal: grid.size[1],
            xoff: grid.origin[0],
            yoff: grid.origin[1],
            data: Vec::new(),
        };
        let extent_ok = [grid.size[0], grid.size[1]]
            .iter()
            .all(|v| *v > 0.0 && v.is_finite())
            && grid.origin.iter().all(|v| v.is_finite());
        if nx == 0 || ny == 0 || !extent_ok {
            return map;
        }
        map.data = self.substrate.on_grid(grid);
        let (dx, dy) = (map.dx(), map.dy());
        for q in &self.particles {
            let (xc, yc, r) = (q.position[0], q.position[1], q.radius);
            if !(r > 0.0 && xc.is_finite() && yc.is_finite()) {
                continue;
            }
            let base = self.substrate.height(xc, yc) + r;
            // indices whose centres can lie within r of the centre
            let span = |c: f64, o: f64, pitch: f64, n: usize| {
                let lo = ((c - r - o) / pitch - 0.5).floor().max(0.0);
                let hi = ((c + r - o) / pitch - 0.5).ceil() + 1.0;
                (lo.min(n as f64) as usize, hi.clamp(0.0, n as f64) as usize)
            };
            let (i0, i1) = span(yc, grid.origin[1], dy, ny);
            let (j0, j1) = span(xc, grid.origin[0], dx, nx);
            for i in i0..i1 {
                let y = grid.centre_y(i);
                for j in j0..j1 {
                    let rho2 = (grid.centre_x(j) - xc).powi(2) + (y - yc).powi(2);
                    if rho2 <= r * r {
                        let v = &mut map.data[i * nx + j];
                        *v = v.max(base + (r * r - rho2).sqrt());
                    }
                }
            }
        }
        map
    }
}

/// A uniform draw in [0, 1).
fn unit(rng: &mut Pcg64) -> f64 {
    StandardUniform.sample(rng)
}

/// The first overlapping pair (first index, second index, centre distance, R + R' + gap):
/// particles sorted by x, each compared with those within the largest contact distance.
fn first_overlap(list: &[SampleParticle], gap: f64) -> Option<(usize, usize, f64, f64)> {
    let mut order: Vec<usize> = (0..list.len()).collect();
    order.sort_by(|&a, &b| list[a].position[0].total_cmp(&list[b].position[0]));
    let r_max = list.iter().map(|q| q.radius).fold(0.0, f64::max);
    let mut worst: Option<(usize, usize, f64, f64)> = None;
    for (n, &a) in order.iter().enumerate() {
        for &b in &order[n + 1..] {
            let (pa, pb) = (list[a].position, list[b].position);
            if pb[0] - pa[0] > 2.0 * r_max + gap {
                break;
            }
            let distance = (pb[0] - pa[0]).hypot(pb[1] - pa[1]);
            let contact = list[a].radius + list[b].radius + gap;
            if distance < contact * (1.0 - 1e-12) {
                let pair = (a.min(b), a.max(b), distance, contact);
                if worst.is_none_or(|w| (pair.1, pair.0) < (w.1, w.0)) {
                    worst = Some(pair);
                }
            }
        }
    }
    worst
}

/// `random_count` particles by rejection sampling on a cell grid of pitch 2·R_max + gap.
fn random_particles(p: &SampleParams, rng: &mut Pcg64) -> Result<Vec<SampleParticle>, SampleError> {
    let spread = p.random_radius_spread;
    if !(p.random_radius > 0.0 && p.random_radius.is_finite()) {
        return Err(SampleError::Parameter {
            name: "sample.random_radius",
            value: p.random_radius,
            allowed: "> 0 m (finite)",
        });
    }
    if !(0.0..1.0).contains(&spread) {
        return Err(SampleError::Parameter {
            name: "sample.random_radius_spread",
            value: spread,
            allowed: "[0, 1)",
        });
    }
    let gap = p.random_min_gap.max(0.0);
    let r_max = p.random_radius * (1.0 + spread);
    let cell = 2.0 * r_max + gap;
    let [w, h] = p.field_size;
    let mut cells: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    let mut placed: Vec<SampleParticle> = Vec::with_capacity(p.random_count as usize);
    let budget = u64::from(PLACEMENT_ATTEMPTS) * u64::from(p.random_count.max(1));
    let mut attempts = 0u64;
    while placed.len() < p.random_count as usize {
        if attempts >= budget {
            return Err(SampleError::Crowded {
                requested: p.random_count,
                placed: placed.len(),
                attempts,
            });
        }
        attempts += 1;
        let r = if spread > 0.0 {
            p.random_radius * (1.0 - spread + 2.0 * spread * unit(rng))
        } else {
            p.random_radius
        };
        if 2.0 * r > w || 2.0 * r > h {
            continue;
        }
        let x = r + (w - 2.0 * r) * unit(rng);
        let y = r + (h - 2.0 * r) * unit(rng);
        let key = ((x / cell).floor() as i64, (y / cell).floor() as i64);
        let clear = (-1..=1).all(|di| {
            (-1..=1).all(|dj| {
                cells.get(&(key.0 + di, key.1 + dj)).is_none_or(|ids| {
                    ids.iter().all(|&k| {
                        let q = &placed[k];
                        (q.position[0] - x).hypot(q.position[1] - y) >= q.radius + r + gap
                    })
                })
            })
        });
        if clear {
            cells.entry(key).or_default().push(placed.len());
            placed.push(SampleParticle {
                position: [x, y],
                radius: r,
                fixed: p.random_fixed,
            });
        }
    }
    Ok(placed)
}

#[cfg(test)]
mod tests;
