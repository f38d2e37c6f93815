//! Stage tests against closed forms and MODEL.md §4 / §12.1 values.
use super::*;

/// The MODEL.md §12.1 stage defaults (noise, drift and creep off; loop closed; servo i).
fn defaults() -> StageParams {
    StageParams {
        natural_frequency: 500.0,
        damping_ratio: 0.1,
        servo_period: 1e-4,
        servo_integral_gain: 157.08,
        servo_proportional_gain: 0.0,
        servo_derivative_gain: 0.0,
        servo: ServoLaw::I,
        loop_mode: StageLoop::Closed,
        resolution: 10e-9,
        z_resolution: 10e-9,
        resolution_model: ResolutionModel::Quantised,
        hysteresis_ratio: 1e-3,
        hysteresis_span: 10e-6,
        hysteresis_model: HysteresisModel::Play,
        range_min: 0.0,
        range_max: 100e-6,
        position_noise: 0.0,
        drift_velocity: 0.0,
        force_noise: 0.0,
        force_drift: 0.0,
        creep_coefficient: 0.01,
        creep_time: 0.1,
    }
}

/// Defaults with an ideal sensor: no quantisation, no hysteresis.
fn ideal() -> StageParams {
    StageParams {
        resolution: 0.0,
        z_resolution: 0.0,
        hysteresis_ratio: 0.0,
        ..defaults()
    }
}

fn close(actual: f64, expected: f64, tol: f64) {
    assert!(
        (actual - expected).abs() <= tol,
        "actual {actual:e}, expected {expected:e} ± {tol:e}"
    );
}

#[test]
fn default_gains_give_margin_4_and_25_hz() {
    let m = StageAxisModel::from_params(&defaults());
    // 2·0.1·2π·500/157.08 and 157.08/2π.
    close(m.gain_margin(), 4.0, 1e-4);
    close(m.bandwidth_hz(), 25.0, 1e-4 * 25.0);
    close(m.play_half_width(), 5e-9, 1e-18);
    close(m.ramp_lag(1e-6), 6.4e-9, 0.1e-9);
}

/// Free response of ẍ + 2ζω·ẋ + ω²·(x − u) = 0 from rest at x0, in closed form.
fn analytic(zeta: f64, omega: f64, x0: f64, u: f64, t: f64) -> f64 {
    let a = x0 - u;
    if zeta < 1.0 {
        let wd = omega * (1.0 - zeta * zeta).sqrt();
        let env = (-zeta * omega * t).exp();
        u + a * env * ((wd * t).cos() + zeta * omega / wd * (wd * t).sin())
    } else {
        let root = omega * (zeta * zeta - 1.0).sqrt();
        let (r1, r2) = (-zeta * omega + root, -zeta * omega - root);
        u + a * (r2 * (r1 * t).exp() - r1 * (r2 * t).exp()) / (r2 - r1)
    }
}

#[test]
fn zoh_plant_is_exact() {
    for zeta in [0.1, 0.7, 2.0] {
        let p = StageParams {
            damping_ratio: zeta,
            ..defaults()
        };
        let m = StageAxisModel::from_params(&p);
        let omega = 2.0 * PI * 500.0;
        let (x0, u) = (10e-6, 11e-6);
        let (mut x, mut v) = (x0, 0.0);
        for n in 1..=200 {
            (x, v) = m.plant_step(x, v, u);
            let t = f64::from(n) * 1e-4;
            let want = analytic(zeta, omega, x0, u, t);
            assert!(
                (x - want).abs() <= 1e-9 * (u - x0).abs(),
                "ζ = {zeta}, t = {t}: {x:e} vs {want:e}"
            );
        }
    }
}

#[test]
fn step_settles_on_the_command_within_the_dead_band() {
    // Default sensor, command off the sensor grid: the measurement lands on the nearest bin
    // (|e| = 3 nm < q/2) and the integrator then holds instead of hunting between bins; the
    // true position is off by at most the dead band plus the play.
    let m = StageAxisModel::from_params(&defaults());
    let mut s = StageAxisState::new(10e-6);
    let cmd = 11.003e-6;
    let mut last = 0.0;
    for _ in 0..3000 {
        last = m.step(&mut s, cmd, 0.0);
    }
    close(last, 11.0e-6, 1e-12);
    assert!((m.true_position(&s) - cmd).abs() <= 5e-9 + 5e-9 + 1e-12);
    let frozen = s.integrator;
    for _ in 0..1000 {
        close(m.step(&mut s, cmd, 0.0), 11.0e-6, 1e-12);
    }
    assert_eq!(
        s.integrator, frozen,
        "the integrator holds in the dead band"
    );

    // Ideal sensor: integral action removes the error completely.
    let m = StageAxisModel::from_params(&ideal());
    let mut s = StageAxisState::new(10e-6);
    let cmd = 11e-6;
    for _ in 0..3000 {
        m.step(&mut s, cmd, 0.0);
    }
    close(m.true_position(&s), cmd, 1e-15);
}

#[test]
fn ramp_lags_by_v_over_kappa() {
    let m = StageAxisModel::from_params(&ideal());
    let speed = 1e-6;
    let mut s = StageAxisState::new(10e-6);
    for _ in 0..3000 {
        let cmd = 10e-6 + speed * s.time;
        m.step(&mut s, cmd, 0.0);
    }
    let lag = 10e-6 + speed * s.time - m.true_position(&s);
    // V/κ_I = 1e-6/157.08 = 6.36618e-9 m; MODEL.md quotes 6.4 nm.
    close(lag, 6.36618e-9, 1e-3 * 6.36618e-9);
    close(lag, 6.4e-9, 0.02 * 6.4e-9);
}

#[test]
fn hysteresis_loop_has_half_width_b_h() {
    let m = StageAxisModel::from_params(&StageParams {
        resolution: 0.0,
        z_resolution: 0.0,
        ..defaults()
    });
    let (centre, amp, speed) = (50e-6, 1e-6, 2e-6);
    let mut s = StageAxisState::new(centre);
    let period = 4.0 * amp / speed;
    let triangle = |t: f64| {
        let ph = (t / period).fract();
        let up = if ph < 0.5 {
            4.0 * ph - 1.0
        } else {
            3.0 - 4.0 * ph
        };
        centre + amp * up
    };
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let steps = (3.0 * period / 1e-4) as usize;
    for n in 0..steps {
        let cmd = triangle(s.time);
        let meas = m.step(&mut s, cmd, 0.0);
        if n * 3 >= steps {
            let e = meas - m.true_position(&s);
            lo = lo.min(e);
            hi = hi.max(e);
        }
    }
    close(hi, 5e-9, 1e-14);
    close(lo, -5e-9, 1e-14);
    close(0.5 * (hi - lo), 5e-9, 1e-14);
}

#[test]
fn measurements_are_multiples_of_q() {
    let m = StageAxisModel::from_params(&defaults());
    let mut s = StageAxisState::new(20e-6);
    for n in 0..5000_u32 {
        // A deterministic, irrational-looking noise sequence of ±3 nm.
        let noise = 3e-9 * (f64::from(n) * 1.618_034).sin();
        let meas = m.step(&mut s, 20e-6 + 1e-9 * f64::from(n), noise);
        let bins = meas / 10e-9;
        assert!(
            (bins - bins.round()).abs() <= 1e-6,
            "{meas:e} is not a multiple of q"
        );
    }
}

#[test]
fn drift_moves_the_true_position_only() {
    let m = StageAxisModel::from_params(&StageParams {
        drift_velocity: 1e-9,
        ..ideal()
    });
    let mut st = Stage3::new(Vector3::new(30e-6, 30e-6, 30e-6));
    let cmd = Vector3::new(30e-6, 30e-6, 30e-6);
    let mut meas = Vector3::zeros();
    for _ in 0..10_000 {
        meas = st.step3(&m, cmd, Vector3::zeros());
    }
    // 1 s at 1 nm/s on x and y, none on z; the servo holds the measurement on the command.
    let drift = st.true_position(&m) - meas;
    close(drift.x, 1e-9, 1e-15);
    close(drift.y, 1e-9, 1e-15);
    close(drift.z, 0.0, 1e-15);
    close((meas - cmd).norm(), 0.0, 1e-15);
}

#[test]
fn open_loop_creeps_logarithmically() {
    let m = StageAxisModel::from_params(&StageParams {
        loop_mode: StageLoop::Open,
        ..ideal()
    });
    let (x0, delta) = (0.0, 1e-6);
    let mut s = StageAxisState::new(x0);
    let mut next = 0;
    let checks = [0.5, 1.0, 10.0];
    while next < checks.len() {
        m.step(&mut s, x0 + delta, 0.0);
        if s.time >= checks[next] - 1e-9 {
            let t = s.time;
            // Δ·(1 + γ_c·log10(1 + t/t_c)), MODEL.md §4.3.
            let creep = delta * 0.01 * (1.0 + t / 0.1).log10();
            close(m.true_position(&s) - (x0 + delta), creep, 1e-3 * creep);
            next += 1;
        }
    }
}

#[test]
fn pid_converges_and_saturates_without_windup() {
    let m = StageAxisModel::from_params(&StageParams {
        servo: ServoLaw::Pid,
        servo_proportional_gain: 0.5,
        servo_derivative_gain: 1e-5,
        ..ideal()
    });
    let mut s = StageAxisState::new(50e-6);
    for _ in 0..3000 {
        m.step(&mut s, 60e-6, 0.0);
    }
    close(m.true_position(&s), 60e-6, 1e-15);
    // A command beyond the range saturates u at the limit; the integrator stays bounded, so
    // coming back is as fast as from inside the range.
    for _ in 0..3000 {
        m.step(&mut s, 150e-6, 0.0);
    }
    close(s.command, 100e-6, 0.0);
    assert!(s.integrator <= 100e-6);
    for _ in 0..3000 {
        m.step(&mut s, 60e-6, 0.0);
    }
    close(m.true_position(&s), 60e-6, 1e-15);
}

/// The true-position speeds of a stage following the controllers' set-point staircase (Δs =
/// 10 nm held for T_c = 10 ms, 1 µm/s on average, MODEL.md §8), over 1 ms windows once the
/// motion is periodic: (slowest, fastest), m/s.
fn staircase_speeds(p: &StageParams) -> (f64, f64) {
    let m = StageAxisModel::from_params(p);
    let (step, hold, window) = (10e-9, 100usize, 10usize);
    let mut s = StageAxisState::new(20e-6);
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    let mut cmd = 20e-6;
    let mut last = m.true_position(&s);
    for n in 0..(200 * hold) {
        if n % hold == 0 {
            cmd += step;
        }
        m.step(&mut s, cmd, 0.0);
        if (n + 1) % window == 0 {
            let x = m.true_position(&s);
            if n > 100 * hold {
                let v = (x - last) / (window as f64 * m.servo_period());
                lo = lo.min(v);
                hi = hi.max(v);
            }
            last = x;
        }
    }
    (lo, hi)
}

/// Regression for the MODEL.md §4.3 finding: a quantised sensor with the dead
/// band stops the stage for part of every set-point step (move–hold; the integrator's holds
/// ring the 500 Hz resonance, so in some 1 ms windows it even runs backwards at ~1 µm/s),
/// while a noise-equivalent
/// (analogue) sensor lets the integral loop follow the staircase as the first-order lag it is
/// (time constant τ = 1/κ_I): after each step of Δ the speed decays as Δ/τ·e^(−t/τ) from
/// v_max = (Δ/τ)/(1 − e^(−T/τ)) to v_min = (Δ/τ)/(e^(T/τ) − 1): 1.98 and 0.41 µm/s for
/// Δ = 10 nm, T = 10 ms, τ = 6.37 ms. The 1 ms windows average over the 500 Hz resonance and
/// smooth the peaks (≈ 10 %).
#[test]
fn noise_equivalent_sensor_moves_smoothly_where_the_quantised_one_holds() {
    let no_play = StageParams {
        hysteresis_ratio: 0.0,
        ..defaults()
    };
    let (q_lo, _) = staircase_speeds(&no_play);
    assert!(q_lo < 0.1e-6, "quantised: slowest window {q_lo:e} m/s");
    let smooth = StageParams {
        resolution_model: ResolutionModel::NoiseEquivalent,
        ..no_play
    };
    let (lo, hi) = staircase_speeds(&smooth);
    let (delta, t, tau): (f64, f64, f64) = (10e-9, 10e-3, 1.0 / 157.08);
    let v_max = delta / tau / (1.0 - (-t / tau).exp());
    let v_min = delta / tau / ((t / tau).exp() - 1.0);
    close(lo, v_min, 0.15 * v_min);
    close(hi, v_max, 0.15 * v_max);
}

/// A noise-equivalent sensor is never rounded, and the noise it asks for is the quantiser's
/// rms q/√12 added in quadrature to σ_pos.
#[test]
fn noise_equivalent_readings_are_not_rounded() {
    let p = StageParams {
        resolution_model: ResolutionModel::NoiseEquivalent,
        hysteresis_ratio: 0.0,
        ..defaults()
    };
    let m = StageAxisModel::from_params(&p);
    close(m.reading_noise(0.0), 10e-9 / 12f64.sqrt(), 1e-20);
    close(
        m.reading_noise(1e-9),
        (1e-18 + 1e-16 / 12.0f64).sqrt(),
        1e-20,
    );
    let q = StageAxisModel::from_params(&defaults());
    assert_eq!(q.reading_noise(1e-9), 1e-9);
    let mut s = StageAxisState::new(20e-6);
    let meas = m.step(&mut s, 20e-6, 3.3e-9);
    close(meas, 20e-6 + 3.3e-9, 1e-15);
}

/// The loop of sensor error e = x_meas − x_true traced by a triangle command of stroke
/// `stroke` (m) around 50 µm with a 0.2 s period (slow against the 25 Hz servo), ideal
/// resolution: (half the separation of its rising and falling branches where the true position
/// crosses the centre, interpolated, over the last periods; the true stroke), m.
fn loop_half_width(p: &StageParams, stroke: f64) -> (f64, f64) {
    let m = StageAxisModel::from_params(&StageParams {
        resolution: 0.0,
        ..p.clone()
    });
    let (centre, amp) = (50e-6, 0.5 * stroke);
    let period = 0.2;
    let mut s = StageAxisState::new(centre);
    let steps = (3.0 * period / m.servo_period()) as usize;
    let (mut rising, mut falling) = (f64::NAN, f64::NAN);
    let (mut x_lo, mut x_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut x0, mut e0) = (centre, 0.0);
    for n in 0..steps {
        let ph = (n as f64 * m.servo_period() / period).fract();
        let up = if ph < 0.5 {
            4.0 * ph - 1.0
        } else {
            3.0 - 4.0 * ph
        };
        let meas = m.step(&mut s, centre + amp * up, 0.0);
        let (x, e) = (m.true_position(&s), meas - m.true_position(&s));
        if 3 * n >= steps {
            x_lo = x_lo.min(x);
            x_hi = x_hi.max(x);
            if (x0 - centre) * (x - centre) < 0.0 {
                let at = e0 + (e - e0) * (centre - x0) / (x - x0);
                if x > x0 { rising = at } else { falling = at }
            }
        }
        (x0, e0) = (x, e);
    }
    (0.5 * (falling - rising).abs(), x_hi - x_lo)
}

/// The Prandtl–Ishlinskii sensor hysteresis separates its branches at the centre of every
/// stroke s by η_h·s (half-width η_h·s/2, the closed form of `stage/hysteresis.rs`), equal to
/// the single play's 2·b_h at the span X_span; the single play opens its full b_h = 5 nm
/// already on a 20 nm stroke (backlash: its separation at the centre is min(2·b_h, s − 2·b_h)).
/// Tolerance 15 %: the 32 plays make W(s) a staircase.
#[test]
fn prandtl_ishlinskii_loop_is_a_fixed_fraction_of_the_stroke() {
    let pi = StageParams {
        hysteresis_model: HysteresisModel::PrandtlIshlinskii,
        ..defaults()
    };
    for stroke in [20e-9, 1e-6, 10e-6] {
        let (w, s) = loop_half_width(&pi, stroke);
        assert!((s - stroke).abs() < 0.1 * stroke, "true stroke {s:e} m");
        let expected = 0.5 * 1e-3 * s;
        assert!(
            (w - expected).abs() < 0.15 * expected,
            "stroke {stroke:e}: half-width {w:e} m, expected {expected:e} m"
        );
    }
    let (play, _) = loop_half_width(&defaults(), 20e-9);
    close(play, 5e-9, 0.05 * 5e-9);
}

/// The true position of a closed-loop axis at rest under white sensor noise (σ_n = 1 nm per
/// servo sample, the realistic σ_pos) jitters by `closed_loop_jitter` (the discrete Lyapunov
/// solution), to the statistical error of 2·10⁶ samples (~1 %); the reading itself stays on
/// the set-point to σ_n. With a plant far faster than the servo (x = u), the Lyapunov value is
/// the AR(1) closed form σ_n·√(κT/(2 − κT)).
#[test]
fn closed_loop_jitter_matches_simulation_and_the_ar1_limit() {
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let p = StageParams {
        resolution_model: ResolutionModel::NoiseEquivalent,
        ..ideal()
    };
    let m = StageAxisModel::from_params(&p);
    let sigma = 1e-9;
    let x0 = 50e-6;
    let mut s = StageAxisState::new(x0);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
    let noise = Normal::new(0.0, sigma).unwrap();
    let n = 2_000_000;
    let (mut sum, mut sum2, mut read) = (0.0, 0.0, 0.0);
    for _ in 0..20_000 {
        m.step(&mut s, x0, noise.sample(&mut rng));
    }
    for _ in 0..n {
        let r = m.step(&mut s, x0, noise.sample(&mut rng));
        let d = m.true_position(&s) - x0;
        sum += d;
        sum2 += d * d;
        read += (r - x0).powi(2);
    }
    let mean = sum / n as f64;
    let rms = (sum2 / n as f64 - mean * mean).sqrt();
    let expected = m.closed_loop_jitter(sigma);
    assert!(
        (rms / expected - 1.0).abs() < 0.03,
        "jitter {rms:e} m vs Lyapunov {expected:e} m"
    );
    let read_rms = (read / n as f64).sqrt();
    assert!(
        (read_rms / sigma - 1.0).abs() < 0.02,
        "reading {read_rms:e} m"
    );
    // x = u limit: a 20 kHz, critically damped plant under the same 157 1/s servo
    let fast = StageAxisModel::from_params(&StageParams {
        natural_frequency: 20e3,
        damping_ratio: 1.0,
        ..p.clone()
    });
    let g: f64 = 157.08 * 1e-4;
    let ar1 = sigma * (g / (2.0 - g)).sqrt();
    let lyap = fast.closed_loop_jitter(sigma);
    assert!((lyap / ar1 - 1.0).abs() < 0.01, "{lyap:e} vs AR(1) {ar1:e}");
}
