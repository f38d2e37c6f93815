//! The closed-loop piezo stage, one axis at a time (MODEL.md §4, seed (12)).
//!
//! Each axis is a second-order plant ẍ + 2ζω·ẋ + ω²·x = ω²·u driven by a discrete servo of
//! period T_sv, with the imperfections of MODEL.md §4.3: sensor resolution q (a quantiser or a
//! noise floor, `stage.resolution_model`), a hysteresis in the position sensor (one play of
//! half-width b_h, or a Prandtl–Ishlinskii operator whose loop is η_h of every stroke,
//! `stage.hysteresis_model`), sensor noise, a drift of the true
//! tip–substrate position that the servo cannot see, and logarithmic creep in open loop.
//!
//! The model is deterministic and does no I/O: noise samples are passed in by the caller
//! (one stream per source, seeded outside), and time advances only through
//! [`StageAxisModel::step`].
//!
//! Timing of one call `step(state, x_cmd, n)` at time t_k: the servo compares x_cmd with the
//! measurement x_meas(t_k) taken at the end of the previous period, sets the actuator command u,
//! holds u while the plant is integrated exactly over [t_k, t_k + T_sv], and then samples
//! x_meas(t_k + T_sv) with the noise sample n. The returned value is that new measurement.

mod creep;
mod hysteresis;
mod plant;

use crate::params::{HysteresisModel, ResolutionModel, ServoLaw, StageLoop, StageParams};
use creep::{CreepKernel, CreepModes};
use hysteresis::{PLAYS, PrandtlIshlinskii};
use nalgebra::{Matrix3, Vector3};
use plant::ZohPlant;
use std::f64::consts::PI;

/// One stage axis: plant, servo and sensor (MODEL.md §4).
#[derive(Debug, Clone, PartialEq)]
pub struct StageAxisModel {
    /// Natural angular frequency ω = 2πf, rad/s.
    omega: f64,
    /// Damping ratio ζ, dimensionless.
    zeta: f64,
    /// Servo period T_sv, s.
    period: f64,
    /// Integral gain κ_I, 1/s.
    integral_gain: f64,
    /// Proportional gain K_P (0 unless `servo = pid`), dimensionless.
    proportional_gain: f64,
    /// Derivative gain K_D on the measurement (0 unless `servo = pid`), s.
    derivative_gain: f64,
    /// Closed or open position loop.
    loop_mode: StageLoop,
    /// Sensor resolution q (0: none), m.
    resolution: f64,
    /// What q means: a quantiser with a dead band, or a noise floor.
    resolution_model: ResolutionModel,
    /// Play half-width b_h = η_h·X_span/2, m.
    play_half_width: f64,
    /// The sensor hysteresis: one play of half-width b_h, or the Prandtl–Ishlinskii operator.
    hysteresis: Hysteresis,
    /// Travel range [min, max] of the actuator command, m.
    range: (f64, f64),
    /// Drift velocity v_d of the true tip–substrate position, m/s.
    drift_velocity: f64,
    /// Creep coefficient γ_c (open loop only), dimensionless.
    creep_coefficient: f64,
    plant: ZohPlant,
    creep: CreepKernel,
}

/// The sensor hysteresis of `stage.hysteresis_model`.
#[derive(Debug, Clone, PartialEq)]
enum Hysteresis {
    Play,
    PrandtlIshlinskii(Box<PrandtlIshlinskii>),
}

/// The evolving state of one stage axis. Build it at rest with [`StageAxisState::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StageAxisState {
    /// Plant (actuator) position x, m: what the position sensor looks at.
    pub position: f64,
    /// Plant velocity ẋ, m/s.
    pub velocity: f64,
    /// Actuator command u (static-equivalent position), m.
    pub command: f64,
    /// Servo integrator, m.
    pub integrator: f64,
    /// Play-operator output p (x_true + e_h), m.
    pub play: f64,
    /// Drift offset of the true tip–substrate position, invisible to the servo, m.
    pub drift: f64,
    /// Time since the state was created, s.
    pub time: f64,
    /// Latest measurement x_meas, m.
    pub measured: f64,
    /// The measurement before it (for the derivative term), m.
    pub measured_previous: f64,
    /// Open loop: the command at rest from which creep is counted, m.
    pub creep_origin: f64,
    /// Open loop: the creep filter modes, m.
    creep_modes: CreepModes,
    /// `prandtl_ishlinskii` hysteresis: the outputs of its plays, m.
    plays: [f64; PLAYS],
}

impl StageAxisState {
    /// An axis at rest at x0 (m): servo settled, play centred, no drift, no creep history.
    pub fn new(x0: f64) -> Self {
        Self {
            position: x0,
            velocity: 0.0,
            command: x0,
            integrator: x0,
            play: x0,
            drift: 0.0,
            time: 0.0,
            measured: x0,
            measured_previous: x0,
            creep_origin: x0,
            creep_modes: [0.0; _],
            plays: [x0; PLAYS],
        }
    }
}

impl StageAxisModel {
    /// Builds one axis from the stage parameters (shared by x, y and z).
    ///
    /// With `servo = i` the proportional and derivative gains are ignored. The hysteresis
    /// half-width is b_h = η_h·X_span/2 (MODEL.md §4.3).
    pub fn from_params(p: &StageParams) -> Self {
        let omega = 2.0 * PI * p.natural_frequency;
        let (proportional_gain, derivative_gain) = match p.servo {
            ServoLaw::I => (0.0, 0.0),
            ServoLaw::Pid => (p.servo_proportional_gain, p.servo_derivative_gain),
        };
        Self {
            omega,
            zeta: p.damping_ratio,
            period: p.servo_period,
            integral_gain: p.servo_integral_gain,
            proportional_gain,
            derivative_gain,
            loop_mode: p.loop_mode,
            resolution: p.resolution,
            resolution_model: p.resolution_model,
            play_half_width: 0.5 * p.hysteresis_ratio * p.hysteresis_span,
            hysteresis: match p.hysteresis_model {
                HysteresisModel::Play => Hysteresis::Play,
                HysteresisModel::PrandtlIshlinskii => Hysteresis::PrandtlIshlinskii(Box::new(
                    PrandtlIshlinskii::new(p.hysteresis_ratio, p.hysteresis_span),
                )),
            },
            range: (p.range_min, p.range_max),
            drift_velocity: p.drift_velocity,
            creep_coefficient: p.creep_coefficient,
            plant: ZohPlant::new(omega, p.damping_ratio, p.servo_period),
            creep: CreepKernel::new(p.creep_time, p.servo_period),
        }
    }

    /// Servo period T_sv, s: the time one [`Self::step`] advances.
    pub fn servo_period(&self) -> f64 {
        self.period
    }

    /// Hysteresis play half-width b_h = η_h·X_span/2, m.
    pub fn play_half_width(&self) -> f64 {
        self.play_half_width
    }

    /// Sensor resolution q, m (0: no quantisation).
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// What the resolution q means (`stage.resolution_model`).
    pub fn resolution_model(&self) -> ResolutionModel {
        self.resolution_model
    }

    /// Standard deviation of the white noise the caller must add to each sensor reading, m:
    /// σ = σ_pos with a quantised sensor, and σ = √(σ_pos² + q²/12) with a noise-equivalent
    /// one, where q²/12 is the variance of the rounding error of a quantiser of step q fed a
    /// signal that varies over many steps (Widrow & Kollár, *Quantization Noise*, 2008, ch. 4).
    ///
    /// Why "noise equivalent": the seed's stage is a closed-loop piezo stage with "10 nm
    /// resolution" (MODEL.md §12.2). Its position sensor (capacitive or strain gauge) is
    /// analogue; its resolution is the noise floor of the reading, and the servo acts on every
    /// fluctuation, so the stage moves smoothly with a small position jitter. Modelling it as a
    /// quantiser with a dead band instead makes the stage advance in move–hold jerks of q at
    /// every 10 ms set-point step, and the particle re-sticks at every hold (stick–slip the
    /// seed did not see). The same variance keeps the information per reading equal in both
    /// models; only the nonlinearity differs. `position_noise` is σ_pos, m.
    pub fn reading_noise(&self, position_noise: f64) -> f64 {
        match self.resolution_model {
            ResolutionModel::Quantised => position_noise,
            ResolutionModel::NoiseEquivalent => {
                (position_noise.powi(2) + self.resolution.powi(2) / 12.0).sqrt()
            }
        }
    }

    /// Advances the axis by one servo period T_sv and returns the new measurement
    /// x_meas = q·round((x + e_h + n)/q), m (no rounding when q = 0 or with
    /// `resolution_model = noise_equivalent`, where x_meas = x + e_h + n and n carries the
    /// resolution noise, see [`Self::reading_noise`]).
    ///
    /// Closed loop (MODEL.md §4.2), with e = x_cmd − x_meas: the integrator
    /// I ← I + κ_I·T_sv·e except in the dead band |e| < q/2 (quantised sensor only), and
    /// u = I + K_P·e − K_D·(x_meas − x_meas,prev)/T_sv (P and D only with `servo = pid`; D acts
    /// on the measurement). u is clamped to the travel range, and the integrator does not wind
    /// further while u is saturated in the direction of e (conditional-integration anti-windup).
    /// Open loop (MODEL.md §4.3): u = x_cmd + γ_c·Σ_j Δ_j·log10(1 + (t − t_j)/t_c), the creep of
    /// every command change Δ_j since the state was created, superposed.
    /// The plant is then integrated exactly with u held (zero-order hold), the sensor
    /// hysteresis is updated (`play`: the single play operator below; `prandtl_ishlinskii`:
    /// the weighted plays of `stage/hysteresis.rs`, a loop of η_h of every stroke; `play`:
    /// p ← min(x + b_h, max(x − b_h, p))), and the drift offset grows by v_d·T_sv.
    ///
    /// `x_cmd` is the commanded position, m; `position_noise_sample` the sensor noise n for this
    /// sample, m (0 for reference runs). Sources: seed (12) and its closed-loop stage; MODEL.md
    /// §4.1–4.3.
    pub fn step(&self, state: &mut StageAxisState, x_cmd: f64, position_noise_sample: f64) -> f64 {
        self.advance(state, x_cmd, position_noise_sample, self.drift_velocity)
    }

    /// [`Self::step`] with an explicit drift velocity (m/s), so that z can be drift-free.
    fn advance(&self, state: &mut StageAxisState, x_cmd: f64, noise: f64, drift: f64) -> f64 {
        let (lo, hi) = self.range;
        let u = match self.loop_mode {
            StageLoop::Closed => {
                let e = x_cmd - state.measured;
                let rate = (state.measured - state.measured_previous) / self.period;
                let pd = self.proportional_gain * e - self.derivative_gain * rate;
                if e.abs() >= 0.5 * self.dead_band() {
                    let next = state.integrator + self.integral_gain * self.period * e;
                    let winding = (next + pd > hi && e > 0.0) || (next + pd < lo && e < 0.0);
                    if !winding {
                        state.integrator = next;
                    }
                }
                state.integrator + pd
            }
            StageLoop::Open => {
                let creep = self.creep.creep(&state.creep_modes);
                self.creep
                    .advance(&mut state.creep_modes, x_cmd - state.creep_origin);
                x_cmd + self.creep_coefficient * creep
            }
        };
        state.command = u.clamp(lo, hi);
        (state.position, state.velocity) =
            self.plant
                .advance(state.position, state.velocity, state.command);
        state.time += self.period;
        state.drift += drift * self.period;
        state.play = match &self.hysteresis {
            Hysteresis::Play => {
                let b = self.play_half_width;
                (state.position + b).min((state.position - b).max(state.play))
            }
            Hysteresis::PrandtlIshlinskii(pi) => {
                state.position + pi.update(&mut state.plays, state.position)
            }
        };
        state.measured_previous = state.measured;
        state.measured = self.quantise(state.play + noise);
        state.measured
    }

    /// q·round(x/q), m; the identity when q = 0 or the sensor is noise-equivalent.
    fn quantise(&self, x: f64) -> f64 {
        let q = self.dead_band();
        if q > 0.0 { q * (x / q).round() } else { x }
    }

    /// The step of the reading and the width of the servo's dead band, m: q for a quantised
    /// sensor, 0 for a noise-equivalent one.
    fn dead_band(&self) -> f64 {
        match self.resolution_model {
            ResolutionModel::Quantised => self.resolution,
            ResolutionModel::NoiseEquivalent => 0.0,
        }
    }

    /// Advances the bare plant (x, ẋ) by one servo period with the command u held, exactly
    /// (zero-order hold; MODEL.md §4.1). Returns the new (x, ẋ) in m and m/s.
    pub fn plant_step(&self, x: f64, v: f64, u: f64) -> (f64, f64) {
        self.plant.advance(x, v, u)
    }

    /// True tip–substrate position x + drift, m: what the physics sees, never the servo.
    pub fn true_position(&self, state: &StageAxisState) -> f64 {
        state.position + state.drift
    }

    /// Steady following error of a ramp at speed V (m/s) under integral control, V/κ_I, m
    /// (6.4 nm at 1 µm/s by default). Source: MODEL.md §4.2.
    pub fn ramp_lag(&self, speed: f64) -> f64 {
        speed / self.integral_gain
    }

    /// Closed-loop bandwidth ≈ κ_I/(2π), Hz (25 Hz by default): the integrator crossover,
    /// valid while κ_I ≪ ω. Source: MODEL.md §4.2.
    pub fn bandwidth_hz(&self) -> f64 {
        self.integral_gain / (2.0 * PI)
    }

    /// Position jitter of the closed loop at rest, m rms: the true position's answer to white
    /// sensor noise of σ_n (m rms per servo sample, [`Self::reading_noise`]) through the
    /// servo, which acts on every fluctuation of the reading.
    ///
    /// Equation: per servo period, I' = I − g·(x + n), u = I' − K_P·(x + n) (g = κ_I·T_sv),
    /// (x, ẋ)' = Φ·(x, ẋ) + Γ·u (the exact ZOH plant), i.e. s' = A·s + B·n with s = (x, ẋ, I).
    /// The stationary covariance solves the discrete Lyapunov equation P = A·P·Aᵀ + B·Bᵀ·σ_n²
    /// (here by Smith's doubling), and σ_x = √P₁₁. With x following u (κ_I ≪ ω) it reduces to
    /// the AR(1) value σ_n·√(g/(2 − g)) = 0.089·σ_n by default; the plant's resonance adds
    /// ~15 % (0.102·σ_n). Symbols: κ_I integral gain, 1/s; K_P proportional gain; T_sv servo
    /// period, s; Φ, Γ the plant's ZOH matrices (MODEL.md §4.1).
    ///
    /// Why it matters: the jitter is invisible to the stage's own reading (the servo holds the
    /// reading on the set-point), and it decorrelates within a 10 ms control interval
    /// (ρ ≈ exp(−κ_I·T_c) = 0.21), so no controller at that interval can cancel it: a tip stuck
    /// on a particle turns σ_x of the z axis into a force error of |∂F/∂z|·σ_x per sample.
    /// Validity: closed loop with the servo's integral and P terms (the D term is ignored),
    /// no dead band (`resolution_model = noise_equivalent` or q = 0), a stable loop. Source:
    /// MODEL.md §4.1–4.3; the discrete Lyapunov equation and Smith's doubling, e.g. Åström &
    /// Wittenmark, *Computer-Controlled Systems* (1997) §10.4.
    pub fn closed_loop_jitter(&self, sensor_noise: f64) -> f64 {
        let (phi, gamma) = self.plant.matrices();
        let g = self.integral_gain * self.period;
        let gp = g + self.proportional_gain;
        let mut a = Matrix3::new(
            phi[(0, 0)] - gamma[0] * gp,
            phi[(0, 1)],
            gamma[0],
            phi[(1, 0)] - gamma[1] * gp,
            phi[(1, 1)],
            gamma[1],
            -g,
            0.0,
            1.0,
        );
        let b = Vector3::new(-gamma[0] * gp, -gamma[1] * gp, -g);
        let mut p = b * b.transpose();
        for _ in 0..64 {
            let next = p + a * p * a.transpose();
            a *= a;
            let done = (next[(0, 0)] - p[(0, 0)]).abs() <= 1e-15 * next[(0, 0)];
            p = next;
            if done {
                break;
            }
        }
        sensor_noise * p[(0, 0)].max(0.0).sqrt()
    }

    /// Gain margin of the integral loop against the plant resonance, 2ζω/κ_I, dimensionless
    /// (4 by default): the loop gain κ_I/(2ζω) at ω, where the phase is −180°. Valid for the
    /// continuous-time loop with κ_I·T_sv ≪ 1. Source: MODEL.md §4.2.
    pub fn gain_margin(&self) -> f64 {
        2.0 * self.zeta * self.omega / self.integral_gain
    }
}

/// The three axes of the stage, all built from the same [`StageAxisModel`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stage3 {
    /// x axis state.
    pub x: StageAxisState,
    /// y axis state.
    pub y: StageAxisState,
    /// z axis state.
    pub z: StageAxisState,
}

impl Stage3 {
    /// All three axes at rest at x0 (m, lab components).
    pub fn new(x0: Vector3<f64>) -> Self {
        Self {
            x: StageAxisState::new(x0.x),
            y: StageAxisState::new(x0.y),
            z: StageAxisState::new(x0.z),
        }
    }

    /// Steps every axis by one servo period; returns the measured positions, m.
    ///
    /// The drift velocity v_d applies to the lateral axes x and y only (it is the thermal drift
    /// of the tip over the substrate plane); z does not drift.
    pub fn step3(
        &mut self,
        model: &StageAxisModel,
        x_cmd: Vector3<f64>,
        position_noise: Vector3<f64>,
    ) -> Vector3<f64> {
        Vector3::new(
            model.step(&mut self.x, x_cmd.x, position_noise.x),
            model.step(&mut self.y, x_cmd.y, position_noise.y),
            model.advance(&mut self.z, x_cmd.z, position_noise.z, 0.0),
        )
    }

    /// True tip–substrate positions (plant position plus drift), m.
    pub fn true_position(&self, model: &StageAxisModel) -> Vector3<f64> {
        Vector3::new(
            model.true_position(&self.x),
            model.true_position(&self.y),
            model.true_position(&self.z),
        )
    }
}

#[cfg(test)]
mod tests;
