//! [`SimulatedAfm`]: the instrument the controllers drive in simulation.

use crate::tip_substrate::TipSubstrate;
use nalgebra::Vector3;
use nanopush_imaging::sample::Sample;
use nanopush_imaging::scan::{AmplitudeLookup, ScanResult, scan_with};
use nanopush_instrument::{
    Capabilities, Instrument, InstrumentError, Range, Reading, Scan, ScanRequest,
};
use nanopush_physics::cantilever::Cantilever;
use nanopush_physics::params::Setup;
use nanopush_physics::stage::{Stage3, StageAxisModel};
use nanopush_sim::session::ContactSession;
use nanopush_sim::trace::{Event, Mode};
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64;
use std::collections::VecDeque;

/// One ground-truth sample of the simulated instrument (what a real AFM cannot report).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthSample {
    /// Instrument time, s.
    pub t: f64,
    /// True base (undeflected tip-centre) position over the substrate, lab x, y, z above the
    /// substrate plane, m.
    pub base: [f64; 3],
    /// True tip-centre position, same frame, m.
    pub tip: [f64; 3],
    /// Index of the particle the tip interacts with, if any.
    pub particle: Option<usize>,
    /// That particle's centre, m (or `[NaN; 3]`).
    pub particle_position: [f64; 3],
    /// Motion mode of that interaction (`Free` without one).
    pub mode: Mode,
    /// Noise-free measured force, N.
    pub force: f64,
}

/// A located event of the push simulator, with the particle it concerns.
#[derive(Debug, Clone, PartialEq)]
pub struct ParticleEvent {
    /// Sample index of the particle.
    pub particle: usize,
    /// The simulator's event (time s, travel m, forces N).
    pub event: Event,
}

struct Engaged {
    index: usize,
    session: ContactSession,
}

/// A simulated AFM over one [`Sample`]: the piezo stage of MODEL.md §4 (three axes with servo,
/// resolution, hysteresis, drift and noise), the lever and its sensor (§3), the tip on the
/// substrate ([`TipSubstrate`]), the push simulator on whichever particle the tip meets
/// (`nanopush_sim::session`, §6) and the tapping-mode imaging model (§9). Particles the pushes
/// move stay moved: the next scan shows them where they are.
///
/// Frames: stage coordinates (x, y) are the substrate point under the undeflected tip centre
/// (plus the thermal drift the servo cannot see); stage z is the tip-centre height in the
/// stage's own coordinate, in which the substrate plane lies at `surface_z` — unknown to the
/// controller until it parks.
///
/// Deterministic: every random draw comes from one generator seeded at construction.
pub struct SimulatedAfm {
    setup: Setup,
    sample: Sample,
    /// Lateral (x, y) stage axes.
    axis: StageAxisModel,
    /// The z axis: `stage.z_resolution`, no drift.
    axis_z: StageAxisModel,
    stage: Stage3,
    target: Vector3<f64>,
    t: f64,
    rng: Pcg64,
    force_noise: Option<Normal<f64>>,
    /// Reading noise of the lateral axes (σ_pos, plus q/√12 for a noise-equivalent sensor).
    position_noise: Option<Normal<f64>>,
    /// Reading noise of the z axis (σ_pos, plus q_z/√12 for a noise-equivalent sensor).
    position_noise_z: Option<Normal<f64>>,
    lever: Cantilever,
    apex: TipSubstrate,
    engaged: Option<Engaged>,
    /// Base position (substrate frame) at the last contact solve, m.
    solved: Vector3<f64>,
    /// Recent base positions (substrate frame, m), one per servo period, the oldest at least
    /// `push.step` behind the newest: where the chord to a touch starts.
    recent: VecDeque<Vector3<f64>>,
    /// Stage z of the substrate plane, m.
    surface_z: f64,
    /// Noise-free measured force at the latest tick, N.
    signal: f64,
    truth: Vec<TruthSample>,
    events: Vec<ParticleEvent>,
    capabilities: Capabilities,
    lookup: Option<AmplitudeLookup>,
    scans: Vec<ScanResult>,
}

impl SimulatedAfm {
    /// An instrument over `sample`, the stage at rest at `start` (stage frame, m), the
    /// substrate plane at stage height `surface_z` (m), every random draw from `seed`.
    pub fn new(
        setup: &Setup,
        sample: Sample,
        start: [f64; 3],
        surface_z: f64,
        seed: u64,
    ) -> Result<Self, InstrumentError> {
        let st = &setup.stage;
        let axis = StageAxisModel::from_params(st);
        let mut z_params = st.clone();
        z_params.resolution = st.z_resolution;
        z_params.drift_velocity = 0.0;
        let axis_z = StageAxisModel::from_params(&z_params);
        let lever = Cantilever::from_params(&setup.cantilever);
        let range = Range {
            min: st.range_min,
            max: st.range_max,
        };
        let capabilities = Capabilities {
            stage_range: [range; 3],
            max_speed: [1e-4; 3],
            stage_resolution: [st.resolution, st.resolution, st.z_resolution],
            servo_period: axis.servo_period(),
            force_range: Range {
                min: -1e-6,
                max: 1e-6,
            },
            force_resolution: 1e-12,
            lever_stiffness: lever.normal_stiffness(),
            tip_radius: setup.tip.radius,
            scan_max_size: st.range_max - st.range_min,
            scan_max_pixels: 1024,
        };
        nanopush_instrument::check_target(&capabilities, start)?;
        let start = Vector3::from(start);
        let normal = |s: f64| (s > 0.0).then(|| Normal::new(0.0, s).ok()).flatten();
        let mut afm = Self {
            setup: setup.clone(),
            sample,
            stage: Stage3::new(start),
            target: start,
            t: 0.0,
            rng: Pcg64::seed_from_u64(seed),
            force_noise: normal(st.force_noise),
            position_noise: normal(axis.reading_noise(st.position_noise)),
            position_noise_z: normal(axis_z.reading_noise(st.position_noise)),
            axis,
            axis_z,
            apex: TipSubstrate::new(setup),
            lever,
            engaged: None,
            solved: Vector3::zeros(),
            recent: VecDeque::new(),
            surface_z,
            signal: 0.0,
            truth: Vec::new(),
            events: Vec::new(),
            capabilities,
            lookup: None,
            scans: Vec::new(),
        };
        let b = afm.base();
        afm.solved = b;
        afm.contact(b, true);
        Ok(afm)
    }

    /// Uses `lookup` as the amplitude–distance lookup of the scans (instead of computing it
    /// from the scenario at the first scan); it must come from the same scenario's imaging and
    /// lever settings (`AmplitudeLookup::from_setup`), e.g. shared by Monte Carlo trials.
    pub fn with_lookup(mut self, lookup: AmplitudeLookup) -> Self {
        self.lookup = Some(lookup);
        self
    }

    /// Sets the clock to `t` (s) and the accumulated lateral drift to `drift` (m): an
    /// instrument that continues a session saved at that time (a resumed assembly), the stage
    /// at rest where it was built.
    pub fn with_clock(mut self, t: f64, drift: [f64; 2]) -> Self {
        self.t = t;
        self.stage.x.drift = drift[0];
        self.stage.y.drift = drift[1];
        let b = self.base();
        self.solved = b;
        self.recent.clear();
        self
    }

    /// The sample with the particles where they are now (ground truth).
    pub fn sample(&self) -> &Sample {
        &self.sample
    }

    /// The sample, mutable (ground truth): adversarial tests move or glue a particle behind
    /// the controller's back. A particle the tip is engaged with keeps its push-simulator
    /// state until the next scan or disengagement.
    pub fn sample_mut(&mut self) -> &mut Sample {
        &mut self.sample
    }

    /// Ground-truth samples, one per `advance` call.
    pub fn truth(&self) -> &[TruthSample] {
        &self.truth
    }

    /// Every located push-simulator event so far.
    pub fn events(&self) -> &[ParticleEvent] {
        &self.events
    }

    /// The lateral drift accumulated so far, m: the true substrate point under the tip is the
    /// stage position plus this (ground truth; MODEL.md §4.3).
    pub fn drift(&self) -> [f64; 2] {
        [self.stage.x.drift, self.stage.y.drift]
    }

    /// Stage z of the substrate plane, m (ground truth).
    pub fn surface_z(&self) -> f64 {
        self.surface_z
    }

    /// True base position over the substrate: stage true position (with drift) with z measured
    /// from the substrate plane, m.
    fn base(&self) -> Vector3<f64> {
        let s = &self.stage;
        Vector3::new(
            self.axis.true_position(&s.x),
            self.axis.true_position(&s.y),
            self.axis_z.true_position(&s.z) - self.surface_z,
        )
    }

    /// The particle the base is close enough to touch, if any: within R + r + margin of its
    /// centre (3-D), margin = 2·`simulation.max_step` + 5 nm (m).
    fn near_particle(&self, b: Vector3<f64>) -> Option<usize> {
        let r = self.setup.tip.radius;
        let margin = 2.0 * self.setup.simulation.max_step + 5e-9;
        self.sample.particles.iter().position(|p| {
            let h = self.sample.substrate_height(p.position[0], p.position[1]);
            let c = Vector3::new(p.position[0], p.position[1], h + p.radius);
            (b - c).norm() < p.radius + r + margin
        })
    }

    /// The scenario seen by the push simulator for particle `i` (its radius).
    fn particle_setup(&self, i: usize) -> Setup {
        let mut s = self.setup.clone();
        s.particle.radius = self.sample.particles[i].radius;
        s
    }

    /// Updates the contact physics at base `b` (substrate frame, m); `force_solve` solves the
    /// particle contact even when the base moved less than `simulation.max_step`.
    ///
    /// Until the touch the session is advanced only along a chord of the base path at least
    /// `push.step` (10 nm) long, from a base of `recent` to the first base that
    /// touches (tried on a copy of the session each servo period): the planar contact model
    /// fixes its push direction at touch from the base motion of that call
    /// (`ContactSession::advance`), and the servo jitter of a noise-equivalent stage over one
    /// servo period (~0.3 nm of lateral noise against 0.1 nm of travel at 1 µm/s) is not a
    /// push direction; the motion over a control step is. The touch itself is still located
    /// on the chord to within the solver's tolerance.
    fn contact(&mut self, b: Vector3<f64>, force_solve: bool) {
        if self.engaged.is_none()
            && let Some(i) = self.near_particle(b)
        {
            let p = self.sample.particles[i].position;
            let h = self.sample.substrate_height(p[0], p[1]);
            let from = *self.recent.front().unwrap_or(&self.solved);
            let setup = self.particle_setup(i);
            if let Ok(session) =
                ContactSession::new(&setup, p, [from.x, from.y, from.z - h], self.t)
            {
                self.engaged = Some(Engaged { index: i, session });
                self.apex.release();
            }
        }
        let max_step = self.setup.simulation.max_step;
        if let Some(e) = &mut self.engaged {
            let p = self.sample.particles[e.index].position;
            let h = self.sample.substrate_height(p[0], p[1]);
            let advanced = if matches!(e.session.mode(), Mode::Free) {
                let mut trial = e.session.clone();
                trial.advance([b.x, b.y, b.z - h], self.t);
                let touched = !matches!(trial.mode(), Mode::Free);
                if touched {
                    e.session = trial;
                }
                touched
            } else if force_solve || (b - self.solved).norm() >= max_step {
                e.session.advance([b.x, b.y, b.z - h], self.t);
                true
            } else {
                false
            };
            if advanced {
                self.solved = b;
                for event in e.session.take_events() {
                    self.events.push(ParticleEvent {
                        particle: e.index,
                        event,
                    });
                }
            }
            self.signal = e.session.measured_force();
            let c = e.session.particle();
            let idx = e.index;
            let lifted = e.session.lifted();
            let free = matches!(e.session.mode(), Mode::Free | Mode::Lost);
            self.sample.particles[idx].position = [c[0], c[1]];
            if lifted {
                // picked up: the particle leaves the substrate with the tip (seed (8) violated)
                self.sample.particles.remove(idx);
                self.engaged = None;
            } else if free && self.near_particle(b) != Some(idx) {
                self.engaged = None;
            }
            if self.engaged.is_some() {
                return;
            }
        }
        self.solved = b;
        let h = self.sample.substrate_height(b.x, b.y);
        let apex = self.apex.update(b.z - h - self.setup.tip.radius);
        self.signal = self
            .lever
            .measured_force(self.setup.model.sensor, 0.0, apex.force_z);
    }

    fn tick(&mut self) {
        let mut noise = Vector3::zeros();
        for (k, n) in [
            self.position_noise,
            self.position_noise,
            self.position_noise_z,
        ]
        .into_iter()
        .enumerate()
        {
            if let Some(n) = n {
                noise[k] = n.sample(&mut self.rng);
            }
        }
        let s = &mut self.stage;
        self.axis.step(&mut s.x, self.target.x, noise.x);
        self.axis.step(&mut s.y, self.target.y, noise.y);
        self.axis_z.step(&mut s.z, self.target.z, noise.z);
        self.t += self.axis.servo_period();
        let b = self.base();
        self.recent.push_back(b);
        let step = self.setup.push.step;
        while self.recent.len() > 1
            && (self.recent.len() > 10_000 || (self.recent[1] - b).norm() >= step)
        {
            self.recent.pop_front();
        }
        self.contact(b, false);
    }

    fn record_truth(&mut self) {
        let b = self.base();
        let (particle, particle_position, mode, tip) = match &self.engaged {
            Some(e) => (
                Some(e.index),
                e.session.particle(),
                e.session.mode(),
                e.session.tip(),
            ),
            None => (None, [f64::NAN; 3], Mode::Free, [b.x, b.y, b.z]),
        };
        self.truth.push(TruthSample {
            t: self.t,
            base: [b.x, b.y, b.z],
            tip,
            particle,
            particle_position,
            mode,
            force: self.signal,
        });
    }
}

impl Instrument for SimulatedAfm {
    fn capabilities(&self) -> Capabilities {
        self.capabilities
    }

    fn now(&self) -> f64 {
        self.t
    }

    fn set_stage_target(&mut self, target: [f64; 3]) -> Result<(), InstrumentError> {
        nanopush_instrument::check_target(&self.capabilities, target)?;
        self.target = Vector3::from(target);
        Ok(())
    }

    fn advance(&mut self, dt: f64) -> Result<Reading, InstrumentError> {
        nanopush_instrument::check_duration(dt)?;
        let n = ((dt / self.axis.servo_period()).round() as u64).max(1);
        for _ in 0..n {
            self.tick();
        }
        let b = self.base();
        self.contact(b, true);
        self.record_truth();
        let noise = self.force_noise.map_or(0.0, |n| n.sample(&mut self.rng));
        let force = self.signal + noise + self.setup.stage.force_drift * self.t;
        Ok(Reading {
            t: self.t,
            stage: [
                self.stage.x.measured,
                self.stage.y.measured,
                self.stage.z.measured,
            ],
            force,
        })
    }

    fn scan(&mut self, request: &ScanRequest) -> Result<Scan, InstrumentError> {
        request.check(&self.capabilities)?;
        let result = self.image(request)?;
        let t_start = self.t;
        self.t += result.scan_time_s;
        // one channel: the mean of trace and retrace, whose feedback lags cancel to first order
        let mut map = result.trace.clone();
        for (m, r) in map.data.iter_mut().zip(&result.retrace.data) {
            *m = 0.5 * (*m + r);
        }
        self.scans.push(result);
        Ok(Scan {
            request: *request,
            t_start,
            t_end: self.t,
            map,
        })
    }
}

impl SimulatedAfm {
    /// The ground truth of every scan so far (true particle positions, scan forces).
    pub fn scans(&self) -> &[ScanResult] {
        &self.scans
    }

    /// Takes the image of `request` over the sample as it is now. The tip leaves any particle
    /// and the substrate (tapping mode), the frame is shifted by the stage drift accumulated so
    /// far (the image is in stage coordinates, the sample in substrate ones), drift keeps
    /// growing during the frame, and the stage ends at rest at the frame centre at the height
    /// it had before.
    fn image(&mut self, request: &ScanRequest) -> Result<ScanResult, InstrumentError> {
        let fault =
            |e: &dyn std::fmt::Display| InstrumentError::Hardware(format!("simulated scan: {e}"));
        if self.lookup.is_none() {
            self.lookup = Some(AmplitudeLookup::from_setup(&self.setup).map_err(|e| fault(&e))?);
        }
        // leave the particle where the last push put it, and the substrate
        if let Some(e) = self.engaged.take() {
            let c = e.session.particle();
            self.sample.particles[e.index].position = [c[0], c[1]];
        }
        self.apex.release();
        let drift = [self.stage.x.drift, self.stage.y.drift];
        let req = nanopush_imaging::scan::ScanRequest {
            origin: [
                request.centre[0] - request.size[0] / 2.0 + drift[0],
                request.centre[1] - request.size[1] / 2.0 + drift[1],
            ],
            size: request.size,
            pixels: request.pixels,
            dwell: request.pixel_time,
        };
        let seed = self.rng.random::<u64>();
        let lookup = self.lookup.as_ref().expect("set above");
        let mut result =
            scan_with(&self.setup, &self.sample, &req, lookup, seed).map_err(|e| fault(&e))?;
        for map in [&mut result.trace, &mut result.retrace] {
            map.xoff -= drift[0];
            map.yoff -= drift[1];
        }
        // the stage rests at the frame centre, its z unchanged; drift went on meanwhile
        let v = self.setup.stage.drift_velocity * result.scan_time_s;
        let z = self.stage.z;
        let mut stage = Stage3::new(Vector3::new(request.centre[0], request.centre[1], 0.0));
        stage.x.drift = drift[0] + v;
        stage.y.drift = drift[1] + v;
        stage.z = z;
        self.stage = stage;
        self.target = Vector3::new(request.centre[0], request.centre[1], self.target.z);
        let b = self.base();
        self.solved = b;
        self.recent.clear();
        Ok(result)
    }
}
