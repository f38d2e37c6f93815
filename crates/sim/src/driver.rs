//! The push driver: stage servo ticks, noise and drift, sampling and the constant-force z law
//! (MODEL.md §4, §8.2) around a [`ContactSession`] that does the contact mechanics along the
//! true base path (equilibrium, guards located by bisection, dynamic phases; §6.6, §7.2).

use crate::plant::Plant;
use crate::session::ContactSession;
use crate::trace::{Event, EventKind, Mode, Sample, SimResult, Stats, Summary};
use nalgebra::Vector2;
use nanopush_physics::params::{PushModel, Setup, Strategy};
use nanopush_physics::stage::{StageAxisModel, StageAxisState};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64;

/// Why a simulation could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The cantilever compliance is singular.
    #[error(
        "cantilever compliance is singular (tip height 0 at zero tilt); allowed: cantilever.tip_height > 0"
    )]
    SingularCompliance,
    /// An option the spatial model does not implement.
    #[error(
        "simulation.model = \"spatial\" does not support {key} = \"{value}\"; allowed: {allowed}"
    )]
    SpatialUnsupported {
        /// The scenario key.
        key: &'static str,
        /// Its value.
        value: &'static str,
        /// What is allowed.
        allowed: &'static str,
    },
    /// A push that would take more work than one push can: more servo ticks than
    /// [`MAX_SERVO_TICKS`], or a contact session past its event or solve budget
    /// ([`crate::session::MAX_EVENTS`], [`crate::session::MAX_SOLVES`]).
    #[error("push needs more than {limit} {what} (reached {value}); allowed: {hint}")]
    WorkLimit {
        /// What ran over: servo ticks, events or equilibrium solves.
        what: &'static str,
        /// How many there were (or would be).
        value: u64,
        /// The limit.
        limit: u64,
        /// Which scenario keys set the work.
        hint: &'static str,
    },
    /// The start point lies outside the stage range.
    #[error("stage position {value:e} m is outside the stage range [{min:e}, {max:e}] m")]
    OutOfRange {
        /// The position, m.
        value: f64,
        /// Range minimum, m.
        min: f64,
        /// Range maximum, m.
        max: f64,
    },
}

/// Most servo ticks one push may take: 10⁸ ticks are ~3 h of push at the default 0.1 ms
/// servo period (the default push takes 11 500).
pub const MAX_SERVO_TICKS: u64 = 100_000_000;

/// Steady measured force (seed 19 closed form, the scenario's tip rule) with the base at
/// height `z_b`, N; `None` without steady sliding.
fn steady_force_at(setup: &Setup, lambda: f64, z_b: f64) -> Option<f64> {
    let mut s = setup.clone();
    s.push.geometry = nanopush_physics::params::PushGeometry::FixedHeight;
    s.push.height = z_b;
    let cf = nanopush_physics::pushing::steady_sliding(&s, lambda, setup.push.contact_angle());
    cf.exists.then_some(cf.measured_force)
}

/// The plant gain S = ∂F_meas/∂z_b of constant-force pushing, N/m: from the steady-sliding
/// closed form at the height where the steady force equals F_ref (found by bisection), or at
/// the pushing height when F_ref is out of reach; −k (MODEL.md §8.2's law) when no steady
/// sliding exists at all.
fn force_sensitivity(setup: &Setup, z_b: f64, k_lever: f64) -> f64 {
    force_sensitivity_at(setup, z_b, k_lever)
}

/// Controller II's force reference F_ref, N (MODEL.md §8.2): `simulation.force_reference`, or
/// with `force_reference_rule = from_trial` the force of the seed's preliminary
/// constant-height push, [`trial_force`], which the law meets at the pushing height (a higher
/// reference drives the tip down the particle into tip–particle slips); the explicit value
/// when the trial push does not slide.
pub fn force_reference_of(setup: &Setup) -> f64 {
    use nanopush_physics::params::ForceReference;
    match setup.simulation.force_reference_rule {
        ForceReference::Explicit => setup.simulation.force_reference,
        ForceReference::FromTrial => trial_force(setup).unwrap_or(setup.simulation.force_reference),
    }
}

/// The preliminary push of `force_reference_rule = from_trial` (MODEL.md §8.2): this
/// simulator's constant-height push of the scenario at its pushing height, and the median of
/// its measured force F_meas over the sliding samples of the second half of the travel after
/// the shearing point, N (the force a constant-force push at that height meets, rather than
/// the seed-(19) steady state, which a 1 µm push does not reach). `None` when the trial fails
/// or never slides.
pub fn trial_force(setup: &Setup) -> Option<f64> {
    let mut s = setup.clone();
    s.simulation.strategy = Strategy::Height;
    let r = simulate(&s).ok()?;
    let t_shear = r
        .events
        .iter()
        .find(|e| e.kind == EventKind::Shearing)
        .map(|e| e.t)?;
    let t_end = r.samples.last()?.t;
    let t_half = 0.5 * (t_shear + t_end);
    let mut f: Vec<f64> = r
        .samples
        .iter()
        .filter(|x| x.t >= t_half && x.mode == Mode::Sliding && x.force_measured.is_finite())
        .map(|x| x.force_measured)
        .collect();
    if f.is_empty() {
        return None;
    }
    f.sort_by(f64::total_cmp);
    Some(f[f.len() / 2])
}

/// The signed plant gain S = ∂F_meas/∂z_b (N/m) of constant-force pushing for the scenario
/// at its pushing height (MODEL.md §5.4), with the lever's normal stiffness k: what the
/// force-law controllers (`nanopush_control::ForceLaw`) need. See [`simulate`]'s force mode.
pub fn force_sensitivity_of(setup: &Setup) -> f64 {
    let z_b = nanopush_physics::pushing::pushing_height(setup);
    let k =
        nanopush_physics::cantilever::Cantilever::from_params(&setup.cantilever).normal_stiffness();
    force_sensitivity_at(setup, z_b, k)
}

fn force_sensitivity_at(setup: &Setup, z_b: f64, k_lever: f64) -> f64 {
    let lambda = nanopush_physics::pushing::tip_friction_ratio(setup).lambda;
    let f_ref = force_reference_of(setup);
    let f = |z: f64| steady_force_at(setup, lambda, z);
    let (mut lo, mut hi) = (
        z_b - 0.5 * setup.particle.radius,
        z_b + 0.9 * setup.particle.radius,
    );
    let mut z_op = z_b;
    if let (Some(a), Some(b)) = (f(lo), f(hi))
        && (a - f_ref) * (b - f_ref) < 0.0
    {
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            match f(mid) {
                Some(m) if (m - f_ref) * (a - f_ref) > 0.0 => lo = mid,
                Some(_) => hi = mid,
                None => break,
            }
        }
        z_op = 0.5 * (lo + hi);
    }
    let h = 1e-9;
    match (f(z_op + h), f(z_op - h)) {
        (Some(up), Some(down)) if up != down => (up - down) / (2.0 * h),
        _ => -k_lever,
    }
}

/// Simulates one push of the scenario (MODEL.md §6–8): the stage ramps the base along +y at
/// `push.speed` from the start point A (clearance `simulation.clearance` before first touch)
/// for `simulation.distance` beyond the first touch, at constant height or constant force.
/// In the spatial model the push line is offset by `simulation.lateral_offset` (m) along +x
/// from the particle centre; the planar model pushes through the centre (scenario validation
/// refuses a non-zero offset with it, naming the spatial model).
pub fn simulate(setup: &Setup) -> Result<SimResult, SimError> {
    let plant = Plant::new(setup).ok_or(SimError::SingularCompliance)?;
    let st = &setup.stage;
    let sim = &setup.simulation;
    let x_centre = 0.5 * (st.range_min + st.range_max);
    let particle0 = [
        x_centre,
        x_centre,
        plant.particle_radius - plant.substrate_indentation0,
    ];
    let z_b = nanopush_physics::pushing::pushing_height(setup);
    let rr = plant.contact_distance();
    let dz = z_b - particle0[2];
    // the spatial model pushes along a line offset by e_off to the right (+x) of the centre
    let offset = match sim.model {
        PushModel::Planar => 0.0,
        PushModel::Spatial => sim.lateral_offset,
    };
    let reach = rr * rr - dz * dz - offset * offset;
    let horizontal = if reach > 0.0 { reach.sqrt() } else { 0.0 };
    let start_y = particle0[1] - horizontal - sim.clearance;
    let end_y = particle0[1] - horizontal + sim.distance;
    for v in [start_y, end_y, z_b] {
        if v < st.range_min || v > st.range_max {
            return Err(SimError::OutOfRange {
                value: v,
                min: st.range_min,
                max: st.range_max,
            });
        }
    }
    let axis = StageAxisModel::from_params(st);
    let mut ys = StageAxisState::new(start_y);
    let mut zs = StageAxisState::new(z_b);
    let speed = setup.push.speed;
    let ramp_time = (end_y - start_y) / speed;
    let settle = (5.0 * setup.push.control_interval).max(0.05);
    let t_end = ramp_time + settle;
    let t_sv = axis.servo_period();
    let ticks = (t_end / t_sv).ceil();
    if ticks.is_nan() || ticks > MAX_SERVO_TICKS as f64 {
        return Err(SimError::WorkLimit {
            what: "servo ticks",
            value: if ticks.is_finite() {
                ticks as u64
            } else {
                u64::MAX
            },
            limit: MAX_SERVO_TICKS,
            hint: "a shorter push ((simulation.clearance + simulation.distance) / push.speed) or a longer stage.servo_period",
        });
    }
    let n_ticks = ticks as u64;
    let output_every = ((sim.output_interval / t_sv).round() as u64).max(1);
    let control_every = ((setup.push.control_interval / t_sv).round() as u64).max(1);
    let session = ContactSession::new(
        setup,
        [particle0[0], particle0[1]],
        [x_centre + offset, start_y, z_b],
        0.0,
    )?;
    let mut run = Run {
        setup,
        session,
        events: Vec::new(),
        samples: Vec::new(),
        particle0,
        rng: Pcg64::seed_from_u64(sim.seed),
        force_noise: (st.force_noise > 0.0)
            .then(|| Normal::new(0.0, st.force_noise).ok())
            .flatten(),
        // σ of the stage reading: σ_pos, plus the resolution's q/√12 when it is modelled as a
        // noise floor (`stage.resolution_model = noise_equivalent`, MODEL.md §4.3)
        position_noise: Some(axis.reading_noise(st.position_noise))
            .filter(|s| *s > 0.0)
            .and_then(|s| Normal::new(0.0, s).ok()),
        peak_force: 0.0,
    };
    let mut z_cmd = z_b;
    let k_lever = plant.lever.normal_stiffness();
    let mut force_law = (sim.strategy == Strategy::Force).then(|| {
        nanopush_control::ForceLaw {
            reference: force_reference_of(setup),
            gain: sim.force_gain,
            sensitivity: force_sensitivity(setup, z_b, k_lever),
            max_step: setup.push.step,
            // the closed-form slope at the operating point is the steady regime this law
            // brings the push to in 10 nm steps; `simulation.force_law` is the instrument
            // controller's (MODEL.md §8.2)
            adaptation: nanopush_control::Adaptation::Fixed,
        }
        .start()
    });
    let mut travel_end_logged = false;
    run.record(0.0, [x_centre + offset, start_y, z_b]);
    for k in 1..=n_ticks {
        let t_prev = (k - 1) as f64 * t_sv;
        let t = k as f64 * t_sv;
        let cmd_y = (start_y + speed * t_prev).min(end_y);
        let noise_y = run.position_noise.map_or(0.0, |n| n.sample(&mut run.rng));
        let noise_z = run.position_noise.map_or(0.0, |n| n.sample(&mut run.rng));
        axis.step(&mut ys, cmd_y, noise_y);
        axis.step(&mut zs, z_cmd, noise_z);
        let drift = st.drift_velocity * t;
        let b = [
            x_centre + offset,
            axis.true_position(&ys) + drift,
            axis.true_position(&zs),
        ];
        let output_due = k % output_every == 0;
        let control_due = k % control_every == 0;
        let last = run.session.base();
        let moved = Vector2::new(b[1] - last[1], b[2] - last[2]).norm();
        let in_contact = run.session.contact().is_some();
        if moved >= sim.max_step || output_due || control_due || !in_contact {
            run.session.advance(b, t);
            run.events.extend(run.session.take_events());
        }
        if !travel_end_logged && cmd_y >= end_y {
            travel_end_logged = true;
            let e = run.session.event_at(EventKind::TravelEnd, t, b);
            run.events.push(e);
        }
        // The law acts once the particle moves (after the shearing point E): before it the
        // contact is elastic and the plant gain has the opposite sign (see ForceLaw).
        let sheared = run
            .events
            .iter()
            .any(|e| e.kind == EventKind::Shearing || e.kind == EventKind::RollStart);
        if let (true, Some(law), true, true) = (
            control_due,
            force_law.as_mut(),
            sheared,
            run.session.contact().is_some(),
        ) {
            let f = run.measured(t);
            z_cmd += law.step(f);
        }
        if output_due {
            run.record(t, b);
        }
        if run.session.exhausted() {
            let st = run.session.stats();
            return Err(if st.equilibrium_solves > crate::session::MAX_SOLVES {
                SimError::WorkLimit {
                    what: "equilibrium solves",
                    value: st.equilibrium_solves,
                    limit: crate::session::MAX_SOLVES,
                    hint: "a larger simulation.max_step or a shorter simulation.distance",
                }
            } else {
                SimError::WorkLimit {
                    what: "located events",
                    value: run.events.len() as u64,
                    limit: crate::session::MAX_EVENTS as u64,
                    hint: "a coarser simulation.tolerance or a shorter simulation.distance",
                }
            });
        }
        if run.session.lifted() {
            // the particle left the substrate: record the final sample and stop
            if !output_due {
                run.record(t, b);
            }
            break;
        }
    }
    Ok(run.finish(servo_steps(n_ticks)))
}

fn servo_steps(n: u64) -> u64 {
    2 * n
}

/// The state of one [`simulate`] run around its contact session: the noise streams, the
/// trace and the event log.
struct Run<'a> {
    setup: &'a Setup,
    session: ContactSession,
    events: Vec<Event>,
    samples: Vec<Sample>,
    /// Particle centre at the start, lab, m.
    particle0: [f64; 3],
    rng: Pcg64,
    force_noise: Option<Normal<f64>>,
    position_noise: Option<Normal<f64>>,
    peak_force: f64,
}

impl Run<'_> {
    /// Measured force at time t: the session's sensor force plus noise and drift, N.
    fn measured(&mut self, t: f64) -> f64 {
        let f = self.session.measured_force();
        let noise = match self.force_noise {
            Some(n) => n.sample(&mut self.rng),
            None => 0.0,
        };
        f + noise + self.setup.stage.force_drift * t
    }

    fn record(&mut self, t: f64, b: [f64; 3]) {
        let force = self.measured(t);
        self.peak_force = self.peak_force.max(force);
        let state = self.session.contact();
        let (f_n, f_fs) = state.map_or((0.0, 0.0), |s| (s.normal_force, s.substrate_friction));
        let (theta, f_t, n_t, n_s) = state.map_or((0.0, 0.0, 0.0, 0.0), |s| {
            (s.theta, s.tip_friction, s.tip_normal, s.substrate_normal)
        });
        let mode = self.session.mode();
        let tip = self.session.tip();
        let particle = self.session.particle();
        let spin = match (mode, self.samples.last()) {
            (Mode::Rolling, Some(prev)) if t > prev.t => {
                (particle[1] - prev.particle[1])
                    / (self.session.plant().particle_radius * (t - prev.t))
            }
            _ => 0.0,
        };
        self.samples.push(Sample {
            t,
            stage: b,
            tip,
            particle: [particle[0], particle[1]],
            particle_spin: spin,
            particle_yaw: self.session.particle_yaw(),
            force_measured: force,
            normal_force_tp: f_n,
            friction_ps: f_fs,
            mode,
            contact_angle: theta,
            tip_friction: f_t,
            tip_normal: n_t,
            substrate_normal: n_s,
            push_force: -f_fs,
        });
    }

    fn finish(self, servo_steps: u64) -> SimResult {
        let fp = self.session.particle();
        let displacement = fp[1] - self.particle0[1];
        let n = self.samples.len().max(1) as f64;
        let mode_fractions = Mode::ALL
            .iter()
            .map(|m| {
                (
                    *m,
                    self.samples.iter().filter(|s| s.mode == *m).count() as f64 / n,
                )
            })
            .filter(|(_, f)| *f > 0.0)
            .collect();
        // the push ended without the tip on the particle: the last contact was lost
        let outcome = if self.session.first_contact_time().is_none() {
            "no_contact"
        } else if self.session.lifted() {
            "lifted"
        } else if self.session.lost() {
            "contact_lost"
        } else {
            "completed"
        };
        let distance = self.setup.simulation.distance;
        let work = self.session.stats();
        SimResult {
            summary: Summary {
                contact: self.session.first_contact_time().is_some(),
                final_particle: [fp[0], fp[1]],
                particle_displacement: displacement,
                commanded_distance: distance,
                positioning_error: displacement - distance,
                mode_fractions,
                peak_force: self.peak_force,
                duration: self.samples.last().map_or(0.0, |s| s.t),
                outcome,
            },
            stats: Stats {
                servo_steps,
                events: self.events.len() as u64,
                ..work
            },
            samples: self.samples,
            events: self.events,
        }
    }
}
