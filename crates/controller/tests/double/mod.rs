//! A small physical test double of an AFM (an [`Instrument`]), with closed forms for what the
//! controllers should find.
//!
//! - Stage: ideal in z; in x–y the reading is the set-point pushed back by the tip's lateral
//!   load, p = p_set + c_s·F_h·ê (ê from the particle toward the tip; c_s = 0 by default).
//! - Lever of stiffness k over a substrate plane at stage z = `substrate_z`, with a linear
//!   apex contact of stiffness k_c and a constant adhesion F_ad: with h = z − substrate_z the
//!   undeflected tip-centre height, in contact the deflection is
//!   δ = (k_c·(r − h) − F_ad)/(k + k_c) and F = k·δ; snap-in at h ≤ r, pull-off at
//!   h > r + F_ad/k (where F = −F_ad).
//! - A spherical particle (x_p, y_p, R) on the substrate, touched by the tip sphere through a
//!   linear normal spring k_tp on the overlap R + r − D of the centres (D their distance):
//!   F_n = k_tp·(R + r − D), horizontal part F_h = F_n·ρ/D on the particle, vertical part
//!   F_v = F_n·(h − R)/D on the tip, which the lever reads (the lever is taken rigid against
//!   this contact). Coulomb friction on the substrate with an adhesion load L₀: the particle
//!   sticks while F_h ≤ μ_s·(L₀ + F_v); then it slides (μ_k) while the tip touches it, to the
//!   position where F_h = μ_k·(L₀ + F_v).
//! - Optional: white force noise σ_F from a seeded `Pcg64` (`with_noise`).
//! - Optional faults: an image offset (the particle is not where the image says), zero
//!   samples (drop-outs) at given sample numbers.
//! - Scans: the true surface of the particle (nanopush_image::true_surface), placed in stage
//!   coordinates, at the imaged position.

use nanopush_image::true_surface;
use nanopush_instrument::{
    Capabilities, Instrument, InstrumentError, Range, Reading, Scan, ScanRequest, check_duration,
    check_target,
};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64;

#[derive(Debug, Clone)]
pub struct Double {
    pub substrate_z: f64,
    pub k: f64,
    pub k_c: f64,
    pub adhesion: f64,
    pub r: f64,
    /// True particle (x, y, R), m.
    pub particle: Option<[f64; 3]>,
    pub k_tp: f64,
    pub mu_s: f64,
    pub mu_k: f64,
    pub load: f64,
    pub image_offset: [f64; 2],
    /// Advance numbers whose force reads exactly 0.
    pub dropouts: Vec<usize>,
    pub stage_compliance: f64,
    /// White force noise σ_F, N, from a seeded generator.
    pub force_noise: f64,
    rng: Pcg64,
    target: [f64; 3],
    pos: [f64; 3],
    t: f64,
    /// Number of advances so far.
    pub advances: usize,
    in_contact: bool,
    sliding: bool,
}

impl Double {
    /// The reference double: substrate at z = 10 µm, tip 3 µm above it at (20, 20) µm, a
    /// 242 nm particle at (20.3, 20.1) µm; k = 16.9 N/m, k_c = 1000 N/m, F_ad = 50 nN, r = 20
    /// nm, k_tp = 5 N/m, μ_s = 0.4, μ_k = 0.3, L₀ = 300 nN.
    pub fn reference() -> Self {
        let start = [20e-6, 20e-6, 13e-6];
        Self {
            substrate_z: 10e-6,
            k: 16.9,
            k_c: 1000.0,
            adhesion: 50e-9,
            r: 20e-9,
            particle: Some([20.3e-6, 20.1e-6, 242e-9]),
            k_tp: 5.0,
            mu_s: 0.4,
            mu_k: 0.3,
            load: 300e-9,
            image_offset: [0.0, 0.0],
            dropouts: Vec::new(),
            stage_compliance: 0.0,
            force_noise: 0.0,
            rng: Pcg64::seed_from_u64(1),
            target: start,
            pos: start,
            t: 0.0,
            advances: 0,
            in_contact: false,
            sliding: false,
        }
    }

    /// With white force noise σ_F (N) from generator seed `seed`.
    pub fn with_noise(mut self, sigma: f64, seed: u64) -> Self {
        self.force_noise = sigma;
        self.rng = Pcg64::seed_from_u64(seed);
        self
    }

    /// The true particle (x, y, R), m.
    pub fn particle(&self) -> Option<[f64; 3]> {
        self.particle
    }

    /// Tip–particle forces (F_h, F_v, unit ê from particle to tip) for the tip at `pos`.
    fn contact(&self, pos: [f64; 3], p: [f64; 3]) -> (f64, f64, [f64; 2]) {
        let h = pos[2] - self.substrate_z;
        let (dx, dy, dz) = (pos[0] - p[0], pos[1] - p[1], h - p[2]);
        let rho = dx.hypot(dy);
        let d = (rho * rho + dz * dz).sqrt();
        let ov = p[2] + self.r - d;
        if ov <= 0.0 || d == 0.0 {
            return (0.0, 0.0, [0.0, 0.0]);
        }
        let fn_ = self.k_tp * ov;
        let e = if rho > 0.0 {
            [dx / rho, dy / rho]
        } else {
            [0.0, 0.0]
        };
        (fn_ * rho / d, fn_ * dz / d, e)
    }

    /// Quasi-static particle update: slide along −ê until F_h = μ_k·(L₀ + F_v).
    fn slide(&mut self) {
        let Some(p) = self.particle else { return };
        let (fh, fv, e) = self.contact(self.pos, p);
        if fh <= 0.0 {
            self.sliding = false;
            return;
        }
        let mu = if self.sliding { self.mu_k } else { self.mu_s };
        if fh <= mu * (self.load + fv) {
            return;
        }
        self.sliding = true;
        let at = |s: f64| [p[0] - s * e[0], p[1] - s * e[1], p[2]];
        let g = |s: f64| {
            let (fh, fv, _) = self.contact(self.pos, at(s));
            fh - self.mu_k * (self.load + fv)
        };
        let (mut lo, mut hi) = (0.0, p[2] + self.r);
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            if g(mid) > 0.0 { lo = mid } else { hi = mid }
        }
        self.particle = Some(at(hi));
    }

    fn settle_stage(&mut self) {
        self.pos = self.target;
        if self.stage_compliance == 0.0 {
            return;
        }
        if let Some(p) = self.particle {
            for _ in 0..50 {
                let (fh, _, e) = self.contact(self.pos, p);
                self.pos[0] = self.target[0] + self.stage_compliance * fh * e[0];
                self.pos[1] = self.target[1] + self.stage_compliance * fh * e[1];
            }
        }
    }

    fn substrate_force(&mut self) -> f64 {
        let h = self.pos[2] - self.substrate_z;
        if !self.in_contact && h <= self.r {
            self.in_contact = true;
        }
        if self.in_contact && h > self.r + self.adhesion / self.k {
            self.in_contact = false;
        }
        if self.in_contact {
            self.k * (self.k_c * (self.r - h) - self.adhesion) / (self.k + self.k_c)
        } else {
            0.0
        }
    }

    /// The measured force for the current state, N.
    fn force(&mut self) -> f64 {
        let fs = self.substrate_force();
        let fv = self.particle.map_or(0.0, |p| self.contact(self.pos, p).1);
        fs + fv
    }
}

impl Instrument for Double {
    fn capabilities(&self) -> Capabilities {
        Capabilities {
            stage_range: [Range {
                min: 0.0,
                max: 100e-6,
            }; 3],
            max_speed: [50e-6; 3],
            stage_resolution: [1e-12; 3],
            servo_period: 1e-4,
            force_range: Range {
                min: -2e-6,
                max: 2e-6,
            },
            force_resolution: 1e-13,
            lever_stiffness: self.k,
            tip_radius: self.r,
            scan_max_size: 20e-6,
            scan_max_pixels: 512,
        }
    }
    fn now(&self) -> f64 {
        self.t
    }
    fn set_stage_target(&mut self, target: [f64; 3]) -> Result<(), InstrumentError> {
        check_target(&self.capabilities(), target)?;
        self.target = target;
        Ok(())
    }
    fn advance(&mut self, dt: f64) -> Result<Reading, InstrumentError> {
        check_duration(dt)?;
        self.t += dt;
        self.advances += 1;
        self.settle_stage();
        self.slide();
        self.settle_stage();
        let mut force = self.force();
        if self.force_noise > 0.0
            && let Ok(n) = Normal::new(0.0, self.force_noise)
        {
            force += n.sample(&mut self.rng);
        }
        if self.dropouts.contains(&self.advances) {
            force = 0.0;
        }
        Ok(Reading {
            t: self.t,
            stage: self.pos,
            force,
        })
    }
    fn scan(&mut self, request: &ScanRequest) -> Result<Scan, InstrumentError> {
        request.check(&self.capabilities())?;
        let t_start = self.t;
        self.t += request.duration();
        let ([nx, ny], [sx, sy]) = (request.pixels, request.size);
        let (x0, y0) = (request.centre[0] - sx / 2.0, request.centre[1] - sy / 2.0);
        let spheres: Vec<(f64, f64, f64)> = self
            .particle
            .iter()
            .map(|p| {
                (
                    p[0] + self.image_offset[0] - x0,
                    p[1] + self.image_offset[1] - y0,
                    p[2],
                )
            })
            .collect();
        let mut map = true_surface(nx, ny, sx, sy, &spheres, 0.0);
        map.xoff = x0;
        map.yoff = y0;
        self.target = [request.centre[0], request.centre[1], self.target[2]];
        self.pos = self.target;
        Ok(Scan {
            request: *request,
            t_start,
            t_end: self.t,
            map,
        })
    }
}
