//! Physical range checks of a deserialized scenario. Each failure names the key, the value
//! and the allowed range with its unit.

use crate::{Scenario, ScenarioError};
use nanopush_physics::params::{BreakLength, FilmModel, PushModel};

fn out_of_range(key: &str, value: f64, allowed: String) -> ScenarioError {
    ScenarioError::OutOfRange {
        key: key.to_string(),
        value: format!("{value:e}"),
        allowed,
    }
}

struct Rules {
    first: Option<ScenarioError>,
}

impl Rules {
    fn check(&mut self, key: &str, value: f64, ok: bool, allowed: impl Into<String>) {
        if self.first.is_none() && !ok {
            self.first = Some(out_of_range(key, value, allowed.into()));
        }
    }
    fn positive(&mut self, key: &str, value: f64, unit: &str) {
        self.check(key, value, value > 0.0, format!("> 0 {unit}"));
    }
    fn non_negative(&mut self, key: &str, value: f64, unit: &str) {
        self.check(key, value, value >= 0.0, format!(">= 0 {unit}"));
    }
    fn poisson(&mut self, key: &str, value: f64) {
        self.check(
            key,
            value,
            value > -1.0 && value < 0.5,
            "a Poisson ratio in the open interval (-1, 0.5)",
        );
    }
    fn within(&mut self, key: &str, value: f64, lo: f64, hi: f64, what: &str) {
        self.check(
            key,
            value,
            value >= lo && value <= hi,
            format!("[{lo}, {hi}] {what}"),
        );
    }
}

macro_rules! key {
    ($sec:ident . $field:ident) => {
        concat!(stringify!($sec), ".", stringify!($field))
    };
}

/// Checks every physical range and cross-field condition of a scenario.
///
/// Ranges: lengths, moduli, densities, times and frequencies > 0; Poisson ratios in (−1, 0.5);
/// humidity in [0, 1] (and < 1 with the Kelvin film); angles within their geometric limits;
/// friction coefficients ≥ 0 with static ≥ kinetic; stage range non-empty.
pub fn validate(s: &Scenario) -> Result<(), ScenarioError> {
    let mut r = Rules { first: None };
    let p = &s.particle;
    r.positive(key!(particle.radius), p.radius, "m");
    r.positive(key!(particle.youngs_modulus), p.youngs_modulus, "Pa");
    r.poisson(key!(particle.poisson_ratio), p.poisson_ratio);
    r.positive(key!(particle.density), p.density, "kg/m^3");

    r.positive(
        key!(substrate.youngs_modulus),
        s.substrate.youngs_modulus,
        "Pa",
    );
    r.poisson(key!(substrate.poisson_ratio), s.substrate.poisson_ratio);

    let t = &s.tip;
    r.positive(key!(tip.radius), t.radius, "m");
    r.positive(key!(tip.youngs_modulus), t.youngs_modulus, "Pa");
    r.poisson(key!(tip.poisson_ratio), t.poisson_ratio);
    r.check(
        key!(tip.cone_half_angle_deg),
        t.cone_half_angle_deg,
        t.cone_half_angle_deg > 0.0 && t.cone_half_angle_deg < 90.0,
        "(0, 90) degrees",
    );

    let e = &s.environment;
    r.non_negative(key!(environment.hamaker_constant), e.hamaker_constant, "J");
    r.non_negative(key!(environment.hamaker_particle), e.hamaker_particle, "J");
    r.non_negative(
        key!(environment.hamaker_substrate),
        e.hamaker_substrate,
        "J",
    );
    r.non_negative(key!(environment.hamaker_tip), e.hamaker_tip, "J");
    r.non_negative(key!(environment.hamaker_medium), e.hamaker_medium, "J");
    r.non_negative(
        key!(environment.work_of_adhesion),
        e.work_of_adhesion,
        "J/m^2",
    );
    r.non_negative(
        key!(environment.water_surface_tension),
        e.water_surface_tension,
        "N/m",
    );
    r.within(
        key!(environment.water_contact_angle_deg),
        e.water_contact_angle_deg,
        0.0,
        180.0,
        "degrees",
    );
    r.positive(
        key!(environment.water_molar_volume),
        e.water_molar_volume,
        "m^3/mol",
    );
    r.within(
        key!(environment.relative_humidity),
        e.relative_humidity,
        0.0,
        1.0,
        "(a fraction, not percent)",
    );
    if s.model.film == FilmModel::Kelvin {
        r.check(
            key!(environment.relative_humidity),
            e.relative_humidity,
            e.relative_humidity < 1.0,
            "< 1 with model.film = \"kelvin\" (the Kelvin radius diverges at saturation)",
        );
    }
    r.positive(key!(environment.temperature), e.temperature, "K");
    r.positive(
        key!(environment.contact_separation),
        e.contact_separation,
        "m",
    );
    r.non_negative(key!(environment.film_thickness), e.film_thickness, "m");
    r.non_negative(key!(environment.break_length), e.break_length, "m");
    if s.model.film == FilmModel::Explicit && s.model.break_length == BreakLength::Explicit {
        r.check(
            key!(environment.break_length),
            e.break_length,
            e.break_length >= 2.0 * e.film_thickness,
            format!(
                ">= 2 * environment.film_thickness = {:e} m (the bridge forms when the films touch)",
                2.0 * e.film_thickness
            ),
        );
    }
    r.check(
        key!(environment.contact_potential),
        e.contact_potential,
        e.contact_potential.abs() <= 10.0,
        "|U| <= 10 V (contact potentials are below a few volts)",
    );
    r.positive(
        key!(environment.electrostatic_gap),
        e.electrostatic_gap,
        "m",
    );
    r.check(
        key!(environment.relative_permittivity),
        e.relative_permittivity,
        e.relative_permittivity >= 1.0,
        ">= 1",
    );

    let f = &s.friction;
    r.non_negative(
        key!(friction.particle_substrate_kinetic),
        f.particle_substrate_kinetic,
        "",
    );
    r.check(
        key!(friction.particle_substrate_static),
        f.particle_substrate_static,
        f.particle_substrate_static >= f.particle_substrate_kinetic,
        format!(
            ">= friction.particle_substrate_kinetic = {}",
            f.particle_substrate_kinetic
        ),
    );
    r.non_negative(key!(friction.tip_particle), f.tip_particle, "");
    r.check(
        key!(friction.tip_particle_static),
        f.tip_particle_static,
        f.tip_particle_static >= f.tip_particle,
        format!(">= friction.tip_particle = {}", f.tip_particle),
    );
    r.non_negative(key!(friction.shear_strength), f.shear_strength, "Pa");
    r.positive(
        key!(friction.slip_weakening_length),
        f.slip_weakening_length,
        "m",
    );
    r.positive(key!(friction.healing_time), f.healing_time, "s");
    r.non_negative(key!(friction.rolling_arm), f.rolling_arm, "m");
    r.non_negative(
        key!(friction.substrate_damping_ratio),
        f.substrate_damping_ratio,
        "",
    );

    let c = &s.cantilever;
    r.positive(key!(cantilever.length), c.length, "m");
    r.positive(key!(cantilever.width), c.width, "m");
    r.positive(key!(cantilever.thickness), c.thickness, "m");
    r.positive(key!(cantilever.tip_height), c.tip_height, "m");
    r.positive(key!(cantilever.youngs_modulus), c.youngs_modulus, "Pa");
    r.poisson(key!(cantilever.poisson_ratio), c.poisson_ratio);
    r.positive(key!(cantilever.density), c.density, "kg/m^3");
    r.positive(key!(cantilever.quality_factor), c.quality_factor, "");
    r.within(
        key!(cantilever.tilt_deg),
        c.tilt_deg,
        -45.0,
        45.0,
        "degrees (positive: free end lower than the base)",
    );
    r.check(
        key!(cantilever.orient),
        f64::from(c.orient),
        c.orient == 1 || c.orient == -1,
        "+1 (free end leads the push) or -1 (free end trails)",
    );
    if let Some(k) = c.normal_stiffness {
        r.positive(key!(cantilever.normal_stiffness), k, "N/m");
    }
    if let Some(f0) = c.resonance_frequency {
        r.positive(key!(cantilever.resonance_frequency), f0, "Hz");
    }

    let st = &s.stage;
    r.positive(key!(stage.natural_frequency), st.natural_frequency, "Hz");
    r.positive(key!(stage.damping_ratio), st.damping_ratio, "");
    r.positive(key!(stage.servo_period), st.servo_period, "s");
    r.positive(
        key!(stage.servo_integral_gain),
        st.servo_integral_gain,
        "1/s",
    );
    r.non_negative(
        key!(stage.servo_proportional_gain),
        st.servo_proportional_gain,
        "",
    );
    r.non_negative(
        key!(stage.servo_derivative_gain),
        st.servo_derivative_gain,
        "s",
    );
    r.non_negative(key!(stage.resolution), st.resolution, "m");
    r.non_negative(key!(stage.z_resolution), st.z_resolution, "m");
    r.check(
        key!(stage.hysteresis_ratio),
        st.hysteresis_ratio,
        (0.0..1.0).contains(&st.hysteresis_ratio),
        "[0, 1) (a fraction of the span)",
    );
    r.positive(key!(stage.hysteresis_span), st.hysteresis_span, "m");
    r.check(
        key!(stage.range_max),
        st.range_max,
        st.range_max > st.range_min,
        format!("> stage.range_min = {:e} m", st.range_min),
    );
    r.non_negative(key!(stage.position_noise), st.position_noise, "m");
    r.non_negative(key!(stage.force_noise), st.force_noise, "N");
    r.non_negative(key!(stage.creep_coefficient), st.creep_coefficient, "");
    r.positive(key!(stage.creep_time), st.creep_time, "s");

    let pu = &s.push;
    r.positive(key!(push.speed), pu.speed, "m/s");
    r.check(
        key!(push.contact_angle_deg),
        pu.contact_angle_deg,
        (0.0..90.0).contains(&pu.contact_angle_deg),
        "[0, 90) degrees",
    );
    r.positive(key!(push.step), pu.step, "m");
    r.positive(key!(push.control_interval), pu.control_interval, "s");
    r.positive(key!(push.height), pu.height, "m");

    let m = &s.model;
    r.check(
        key!(model.steady_tip_ratio),
        m.steady_tip_ratio,
        m.steady_tip_ratio.abs() <= f.tip_particle,
        format!("|λ| <= friction.tip_particle = {}", f.tip_particle),
    );

    let sim = &s.simulation;
    r.positive(key!(simulation.distance), sim.distance, "m");
    r.positive(key!(simulation.clearance), sim.clearance, "m");
    r.positive(key!(simulation.output_interval), sim.output_interval, "s");
    r.positive(key!(simulation.force_reference), sim.force_reference, "N");
    r.check(
        key!(simulation.force_gain),
        sim.force_gain,
        sim.force_gain > 0.0 && sim.force_gain <= 1.0,
        "(0, 1] (an incremental integral gain; above 1 the law overshoots)",
    );
    r.non_negative(
        key!(simulation.lateral_offset),
        sim.lateral_offset.abs(),
        "m",
    );
    if sim.model == PushModel::Planar {
        r.check(
            key!(simulation.lateral_offset),
            sim.lateral_offset,
            sim.lateral_offset == 0.0,
            "0 m with simulation.model = \"planar\" (it pushes through the particle centre); \
             for an off-centre push use simulation.model = \"spatial\"",
        );
    }
    r.check(
        key!(simulation.tolerance),
        sim.tolerance,
        sim.tolerance >= 1e-14 && sim.tolerance <= 1e-3,
        "[1e-14, 1e-3]",
    );
    r.positive(key!(simulation.max_step), sim.max_step, "m");

    validate_sample(&mut r, &s.sample);
    validate_imaging(&mut r, &s.imaging);
    let z0 = s.sample.stage_height;
    r.check(
        key!(sample.stage_height),
        z0,
        z0 >= s.stage.range_min && z0 <= s.stage.range_max,
        "[stage.range_min, stage.range_max] m",
    );
    let c = &s.controller;
    r.positive(key!(controller.contact_threshold), c.contact_threshold, "N");
    r.check(
        key!(controller.max_force),
        c.max_force,
        c.max_force > c.contact_threshold,
        format!(
            "> controller.contact_threshold = {:e} N",
            c.contact_threshold
        ),
    );
    r.check(
        key!(controller.loss_samples),
        f64::from(c.loss_samples),
        c.loss_samples >= 2,
        ">= 2 samples (one sample cannot tell a loss from an isolated zero)",
    );
    r.within(
        key!(controller.max_retries),
        f64::from(c.max_retries),
        0.0,
        100.0,
        "retries",
    );
    r.positive(key!(controller.park_offset), c.park_offset, "m");
    r.check(
        key!(controller.park_step),
        c.park_step,
        c.park_step > 0.0 && c.park_step <= 10e-9,
        "(0, 1e-8] m per control interval (finer than the contact's force rise)",
    );
    r.check(
        key!(controller.park_search),
        c.park_search,
        c.park_search > c.park_offset,
        format!("> controller.park_offset = {:e} m", c.park_offset),
    );
    r.check(
        key!(controller.tare_samples),
        f64::from(c.tare_samples),
        c.tare_samples >= 2,
        ">= 2 samples",
    );
    r.positive(key!(controller.travel_speed), c.travel_speed, "m/s");
    r.check(
        key!(controller.max_speed),
        c.max_speed,
        c.max_speed >= c.travel_speed && c.max_speed * pu.control_interval >= pu.step,
        format!(
            ">= controller.travel_speed = {:e} m/s and >= push.step/push.control_interval = {:e} m/s",
            c.travel_speed,
            pu.step / pu.control_interval
        ),
    );
    r.non_negative(
        key!(controller.xy_proportional_gain),
        c.xy_proportional_gain,
        "",
    );
    r.non_negative(key!(controller.xy_integral_gain), c.xy_integral_gain, "1/s");
    r.non_negative(
        key!(controller.xy_derivative_gain),
        c.xy_derivative_gain,
        "s",
    );
    r.non_negative(
        key!(controller.xy_correction_limit),
        c.xy_correction_limit,
        "m",
    );
    r.positive(key!(controller.settle_tolerance), c.settle_tolerance, "m");
    r.positive(key!(controller.travel_margin), c.travel_margin, "m");
    r.positive(key!(controller.max_time), c.max_time, "s");
    r.positive(key!(controller.force_step_limit), c.force_step_limit, "m");
    r.positive(key!(controller.success_tolerance), c.success_tolerance, "m");
    r.check(
        key!(controller.aim_tolerance),
        c.aim_tolerance,
        c.aim_tolerance > 0.0 && c.aim_tolerance <= c.success_tolerance,
        "> 0 m and at most controller.success_tolerance",
    );
    r.positive(key!(controller.image_size), c.image_size, "m");
    r.within(
        key!(controller.image_pixels),
        f64::from(c.image_pixels),
        8.0,
        4096.0,
        "pixels per line",
    );
    r.positive(key!(controller.image_pixel_time), c.image_pixel_time, "s");

    match r.first {
        Some(err) => Err(err),
        None => Ok(()),
    }
}

/// Largest number of particles a sample may hold (list or random).
const MAX_SAMPLE_PARTICLES: f64 = 100_000.0;
/// Largest side of the oversampled imaging grid, fine pixels per axis.
const MAX_IMAGING_GRID: f64 = 16_384.0;

/// `[sample]`: field and roughness ranges, particle radii, no two explicit particles
/// overlapping (the error names the particle index).
fn validate_sample(r: &mut Rules, sa: &nanopush_physics::params::SampleParams) {
    for (k, v) in ["x", "y"].iter().zip(sa.field_size) {
        r.check(
            &format!("sample.field_size.{k}"),
            v,
            v > 0.0 && v.is_finite(),
            "> 0 m (finite)",
        );
    }
    for (key, v) in [
        (key!(sample.tilt_x_deg), sa.tilt_x_deg),
        (key!(sample.tilt_y_deg), sa.tilt_y_deg),
    ] {
        r.check(key, v, v > -45.0 && v < 45.0, "(-45, 45) degrees");
    }
    r.non_negative(key!(sample.roughness_rms), sa.roughness_rms, "m");
    r.positive(
        key!(sample.roughness_correlation_length),
        sa.roughness_correlation_length,
        "m",
    );
    r.check(
        key!(sample.random_count),
        f64::from(sa.random_count),
        f64::from(sa.random_count) <= MAX_SAMPLE_PARTICLES,
        format!("<= {MAX_SAMPLE_PARTICLES} particles"),
    );
    r.positive(key!(sample.random_radius), sa.random_radius, "m");
    r.check(
        key!(sample.random_radius_spread),
        sa.random_radius_spread,
        (0.0..1.0).contains(&sa.random_radius_spread),
        "[0, 1) (a fraction of the mean radius)",
    );
    r.non_negative(key!(sample.random_min_gap), sa.random_min_gap, "m");
    r.check(
        "sample.particles",
        sa.particles.len() as f64,
        sa.particles.len() as f64 <= MAX_SAMPLE_PARTICLES,
        format!("<= {MAX_SAMPLE_PARTICLES} particles"),
    );
    for (i, p) in sa.particles.iter().enumerate() {
        r.check(
            &format!("sample.particles[{i}].x"),
            p.x,
            p.x.is_finite(),
            "a finite position in m",
        );
        r.check(
            &format!("sample.particles[{i}].y"),
            p.y,
            p.y.is_finite(),
            "a finite position in m",
        );
        r.check(
            &format!("sample.particles[{i}].radius"),
            p.radius,
            p.radius > 0.0 && p.radius.is_finite(),
            "> 0 m (finite)",
        );
    }
    if r.first.is_some() || sa.particles.len() < 2 {
        return;
    }
    // overlap: sort by x, compare only neighbours within the largest diameter
    let mut order: Vec<usize> = (0..sa.particles.len()).collect();
    order.sort_by(|&a, &b| sa.particles[a].x.total_cmp(&sa.particles[b].x));
    let r_max = sa.particles.iter().map(|p| p.radius).fold(0.0, f64::max);
    for (n, &a) in order.iter().enumerate() {
        let pa = &sa.particles[a];
        for &b in &order[n + 1..] {
            let pb = &sa.particles[b];
            if pb.x - pa.x > 2.0 * r_max {
                break;
            }
            let distance = (pb.x - pa.x).hypot(pb.y - pa.y);
            let contact = pa.radius + pb.radius;
            let (first, second) = (a.min(b), a.max(b));
            r.check(
                &format!("sample.particles[{second}]"),
                distance,
                distance >= contact * (1.0 - 1e-12),
                format!(
                    "a centre distance >= R + R' = {contact:e} m from sample.particles[{first}] \
                     (the particles overlap; the value is their centre distance in m)"
                ),
            );
        }
    }
}

/// `[imaging]`: setpoint, raster, loop and noise ranges.
fn validate_imaging(r: &mut Rules, im: &nanopush_physics::params::ImagingParams) {
    r.positive(key!(imaging.free_amplitude), im.free_amplitude, "m");
    r.check(
        key!(imaging.setpoint_ratio),
        im.setpoint_ratio,
        im.setpoint_ratio > 0.0 && im.setpoint_ratio < 1.0,
        "(0, 1) (A_sp / A0)",
    );
    for (k, v) in ["x", "y"].iter().zip(im.origin) {
        r.check(
            &format!("imaging.origin.{k}"),
            v,
            v.is_finite(),
            "a finite position in m",
        );
    }
    for (k, v) in ["x", "y"].iter().zip(im.size) {
        r.check(
            &format!("imaging.size.{k}"),
            v,
            v > 0.0 && v.is_finite(),
            "> 0 m (finite)",
        );
    }
    for (k, n) in ["x", "y"].iter().zip(im.pixels) {
        let fine = n as f64 * im.oversampling.max(1) as f64;
        r.check(
            &format!("imaging.pixels.{k}"),
            n as f64,
            n >= 1 && fine <= MAX_IMAGING_GRID,
            format!(
                "1 to {MAX_IMAGING_GRID} / imaging.oversampling = {} pixels",
                (MAX_IMAGING_GRID / im.oversampling.max(1) as f64).floor()
            ),
        );
    }
    r.positive(key!(imaging.dwell), im.dwell, "s");
    r.check(
        key!(imaging.feedback_period),
        im.feedback_period,
        im.feedback_period > 0.0
            && im.feedback_period <= im.dwell
            && im.dwell / im.feedback_period <= 1e6,
        format!(
            "(0, imaging.dwell = {:e}] s and at least imaging.dwell / 1e6",
            im.dwell
        ),
    );
    r.positive(key!(imaging.integral_gain), im.integral_gain, "1/s");
    r.non_negative(key!(imaging.proportional_gain), im.proportional_gain, "");
    r.non_negative(key!(imaging.height_noise), im.height_noise, "m");
    r.non_negative(key!(imaging.line_noise), im.line_noise, "m");
    r.check(
        key!(imaging.oversampling),
        im.oversampling as f64,
        (1..=16).contains(&im.oversampling),
        "1 to 16 (fine pixels per image pixel and axis)",
    );
    r.check(
        key!(imaging.curve_settle_cycles),
        f64::from(im.curve_settle_cycles),
        (1..=100_000).contains(&im.curve_settle_cycles),
        "1 to 100000 drive cycles",
    );
    r.check(
        key!(imaging.curve_step),
        im.curve_step,
        im.curve_step > 0.0 && im.curve_step <= 0.1 * im.free_amplitude,
        format!(
            "(0, imaging.free_amplitude / 10 = {:e}] m",
            0.1 * im.free_amplitude
        ),
    );
}
