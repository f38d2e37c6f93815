//! Physical parameters of a pushing set-up, in SI units.
//!
//! These structs are the typed, validated-by-construction view of a scenario file: the
//! `nanopush-scenario` crate parses TOML into them (the key `particle.radius` is the field
//! [`ParticleParams::radius`]) and checks their ranges. Every field is SI (m, N, Pa, J, kg, s)
//! unless its name ends in `_deg` (degrees, converted once by the accessor methods).
//! No field has a Rust default: the defaults live in one place, `scenarios/default.toml`
//! (MODEL.md §12), embedded by the scenario crate.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A complete pushing set-up: every parameter section of a scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Setup {
    /// The particle being pushed.
    pub particle: ParticleParams,
    /// The substrate.
    pub substrate: SubstrateParams,
    /// The tip apex.
    pub tip: TipParams,
    /// Medium and surface chemistry of both contacts.
    pub environment: EnvironmentParams,
    /// Friction at both contacts.
    pub friction: FrictionParams,
    /// The cantilever.
    pub cantilever: CantileverParams,
    /// The piezo stage (every axis).
    pub stage: StageParams,
    /// The push.
    pub push: PushParams,
    /// Model options (the MODEL.md `\[choice\]` items).
    pub model: ModelOptions,
    /// Dynamic simulation settings.
    pub simulation: SimulationParams,
    /// The sample: substrate topography and the particles on it (MODEL.md §9.3).
    pub sample: SampleParams,
    /// Tapping-mode imaging: setpoint, raster, z feedback, noise (MODEL.md §9.4).
    pub imaging: ImagingParams,
    /// The closed-loop pushing controller (MODEL.md §5.3–5.4, §8).
    pub controller: ControllerParams,
    /// Automated assembly of a pattern (MODEL.md §15; `nanopush assemble`).
    pub assembly: AssemblyParams,
}

/// The particle being pushed (MODEL.md §12.1: Au-coated polystyrene latex).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ParticleParams {
    /// Particle radius R, m. Seed: 242 nm and 484 nm.
    pub radius: f64,
    /// Young's modulus E_p, Pa (polystyrene 3.5 GPa; the Au shell is ignored).
    pub youngs_modulus: f64,
    /// Poisson ratio ν_p, dimensionless, in (-1, 0.5).
    pub poisson_ratio: f64,
    /// Mass density ρ_p, kg/m³ (polystyrene 1050).
    pub density: f64,
}

/// The flat substrate the particle rests on (Si by default).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SubstrateParams {
    /// Young's modulus E_s, Pa (Si 169 GPa).
    pub youngs_modulus: f64,
    /// Poisson ratio ν_s, dimensionless, in (-1, 0.5).
    pub poisson_ratio: f64,
}

/// The AFM tip apex (a sphere of radius r on a cone).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TipParams {
    /// Apex radius r, m. Seed: 10–30 nm (SEM: 20–30 nm).
    pub radius: f64,
    /// Young's modulus E_t, Pa (Si 169 GPa).
    pub youngs_modulus: f64,
    /// Poisson ratio ν_t, dimensionless, in (-1, 0.5).
    pub poisson_ratio: f64,
    /// Cone half-angle α of the tip flanks, degrees, in (0, 90). Used by imaging (MODEL.md §9.3).
    pub cone_half_angle_deg: f64,
}

/// The medium and the surface-chemistry parameters of both contacts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentParams {
    /// Effective Hamaker constant A_H across the water layer, J (used when `model.hamaker = "explicit"`).
    pub hamaker_constant: f64,
    /// Vacuum Hamaker constant of the particle material A_11, J (used when `model.hamaker = "combining"`).
    pub hamaker_particle: f64,
    /// Vacuum Hamaker constant of the substrate material A_22, J (`combining` only).
    pub hamaker_substrate: f64,
    /// Vacuum Hamaker constant of the tip material, J (`combining` only).
    pub hamaker_tip: f64,
    /// Vacuum Hamaker constant of the intervening medium A_33 (water), J (`combining` only).
    pub hamaker_medium: f64,
    /// Work of adhesion W of both contacts (particle–substrate and tip–particle), J/m².
    pub work_of_adhesion: f64,
    /// Surface tension γ of water, N/m (0.0728 at 20 °C).
    pub water_surface_tension: f64,
    /// Water contact angle θ_w on all surfaces, degrees, in [0, 180].
    pub water_contact_angle_deg: f64,
    /// Solid–liquid–solid interface term γ_SL of seed (4), N/m (usually 0).
    pub solid_liquid_tension: f64,
    /// Molar volume of water V_m, m³/mol (18.05e-6).
    pub water_molar_volume: f64,
    /// Relative humidity H, dimensionless, in [0, 1].
    pub relative_humidity: f64,
    /// Absolute temperature T, K.
    pub temperature: f64,
    /// Contact cut-off separation z₀ where contact adhesion values are taken, m (0.4 nm).
    pub contact_separation: f64,
    /// Water film thickness e_f, m (used when `model.film = "explicit"`).
    pub film_thickness: f64,
    /// Capillary meniscus break length d_b, m (used when `model.break_length = "explicit"`; must be ≥ 2·e_f).
    pub break_length: f64,
    /// Contact potential U = (Φ₁ − Φ₂)/q_e of both pairs, V.
    pub contact_potential: f64,
    /// Effective electrostatic gap z_el, m (1 nm).
    pub electrostatic_gap: f64,
    /// Relative permittivity ε_r of the gap, dimensionless, ≥ 1.
    pub relative_permittivity: f64,
}

/// Friction coefficients and laws at both contacts (MODEL.md §2.8).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FrictionParams {
    /// Static friction coefficient μ_s′ particle–substrate, dimensionless, ≥ the kinetic one.
    pub particle_substrate_static: f64,
    /// Kinetic friction coefficient μ_s particle–substrate, dimensionless.
    pub particle_substrate_kinetic: f64,
    /// Kinetic friction coefficient μ_t tip–particle, dimensionless.
    pub tip_particle: f64,
    /// Static friction coefficient μ_t′ tip–particle, dimensionless, ≥ `tip_particle`.
    pub tip_particle_static: f64,
    /// Interfacial shear strength τ_s for `model.friction = "bowden_tabor"`, Pa.
    pub shear_strength: f64,
    /// Static-to-kinetic transition: `slip_weakening` (default) or `step`.
    pub transition: FrictionTransition,
    /// Slip-weakening length D_c, m (5 nm).
    pub slip_weakening_length: f64,
    /// How the static friction of the particle–substrate contact recovers after a slip:
    /// `instant` (re-sticking restores μ_s′ at once, MODEL.md §2.8) or `aging` (it recovers
    /// over `healing_time`, `friction::slip_weakening::healed`).
    pub healing: FrictionHealing,
    /// Healing time τ_h of `healing = "aging"`, s (1 s).
    pub healing_time: f64,
    /// Rolling-resistance arm ξ, m (1 nm), used when `push.rolling = "on"`.
    pub rolling_arm: f64,
    /// Tangential contact damping ratio ζ_s at the substrate, dimensionless (1).
    pub substrate_damping_ratio: f64,
}

/// The rectangular Si cantilever with its tip (MODEL.md §3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CantileverParams {
    /// Beam length L from clamp to free end, m.
    pub length: f64,
    /// Beam width w, m.
    pub width: f64,
    /// Beam thickness t, m.
    pub thickness: f64,
    /// Tip height h from the beam to the tip-sphere centre, m.
    pub tip_height: f64,
    /// Young's modulus E_c, Pa (Si 169 GPa).
    pub youngs_modulus: f64,
    /// Poisson ratio ν_c, dimensionless, in (-1, 0.5).
    pub poisson_ratio: f64,
    /// Mass density ρ_c, kg/m³ (Si 2330).
    pub density: f64,
    /// Quality factor Q of the fundamental mode, dimensionless, > 0.
    pub quality_factor: f64,
    /// Tilt φ of the beam about x, degrees, in [−45, 45]; positive when the free end is lower
    /// than the base (the usual mounting, which keeps the chip off the substrate).
    pub tilt_deg: f64,
    /// Orientation flag o: +1 when the free end leads the push (+y), −1 when it trails.
    pub orient: i8,
    /// Optional normal stiffness k overriding the beam formula, N/m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal_stiffness: Option<f64>,
    /// Optional resonance frequency f₀ overriding the beam formula, Hz.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resonance_frequency: Option<f64>,
}

/// One axis of the closed-loop piezo stage, shared by x, y and z (MODEL.md §4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StageParams {
    /// Natural frequency f_i of each axis, Hz (500).
    pub natural_frequency: f64,
    /// Damping ratio ζ_i of each axis, dimensionless (0.1).
    pub damping_ratio: f64,
    /// Servo period T_sv, s (0.1 ms).
    pub servo_period: f64,
    /// Servo integral gain κ_I, 1/s. Default ζ·ω/2 = 157 s⁻¹.
    pub servo_integral_gain: f64,
    /// Servo proportional gain (only with `servo = "pid"`), dimensionless.
    pub servo_proportional_gain: f64,
    /// Servo derivative gain (only with `servo = "pid"`), s.
    pub servo_derivative_gain: f64,
    /// Servo law: `i` (integral, default) or `pid`.
    pub servo: ServoLaw,
    /// Position loop: `closed` (default) or `open` (then creep applies).
    #[serde(rename = "loop")]
    pub loop_mode: StageLoop,
    /// Sensor resolution q of the lateral (x, y) axes, m (10 nm, the seed's stage).
    pub resolution: f64,
    /// Sensor resolution q_z of the z axis, m (0.1 nm, \[choice\]: a capacitive z sensor; with
    /// q_z = 10 nm a 16.9 N/m lever would see 169 nN force steps).
    pub z_resolution: f64,
    /// What the resolution q (and q_z) means (MODEL.md §4.3): `quantised` (the sensor reads
    /// q·round(x/q) and the integrator holds in a dead band |e| < q/2) or `noise_equivalent`
    /// (an analogue sensor, e.g. capacitive, whose resolution is its noise floor: white noise
    /// of the quantiser's variance q²/12 is added to the reading, no rounding, no dead band).
    pub resolution_model: ResolutionModel,
    /// Hysteresis as a fraction η_h of the span, dimensionless (0.001).
    pub hysteresis_ratio: f64,
    /// Reference span X_span for the hysteresis play, m (10 µm).
    pub hysteresis_span: f64,
    /// Form of the sensor hysteresis (MODEL.md §4.3): `play` (one play operator of half-width
    /// b_h = η_h·X_span/2: a 2·b_h dead zone after every reversal, i.e. backlash) or
    /// `prandtl_ishlinskii` (plays with half-widths log-spaced from 0.1 nm to X_span/2: a loop
    /// of width η_h·s for every stroke s, equal to the play's at s = X_span).
    pub hysteresis_model: HysteresisModel,
    /// Lower end of the travel range of every axis, m (0).
    pub range_min: f64,
    /// Upper end of the travel range of every axis, m (100 µm).
    pub range_max: f64,
    /// White position-sensor noise σ_pos, m.
    pub position_noise: f64,
    /// Thermal drift speed v_d of the tip relative to the substrate (each lateral axis), m/s.
    pub drift_velocity: f64,
    /// White noise σ_F added to the measured force, N.
    pub force_noise: f64,
    /// Drift rate of the measured force dF_meas/dt, N/s.
    pub force_drift: f64,
    /// Creep coefficient γ_c of the open loop, dimensionless (0.01).
    pub creep_coefficient: f64,
    /// Creep time constant t_c of the open loop, s (0.1).
    pub creep_time: f64,
}

/// The push itself (MODEL.md §5, §8).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PushParams {
    /// Push speed V of the stage, m/s (1 µm/s).
    pub speed: f64,
    /// Contact angle θ₀ at first touch, degrees, in [0, 90).
    pub contact_angle_deg: f64,
    /// Motion step Δs per control interval, m (10 nm).
    pub step: f64,
    /// Control interval T_c, s (10 ms, seed).
    pub control_interval: f64,
    /// Rolling of the particle: `off` (default, pure sliding) or `on`.
    pub rolling: Switch,
    /// Pushing height rule: `fixed_angle` (from θ₀) or `fixed_height` (from `height`).
    pub geometry: PushGeometry,
    /// Tip-sphere centre height z_b above the substrate for `geometry = "fixed_height"`, m.
    pub height: f64,
}

/// Model options: every `\[choice\]` of MODEL.md that is not specific to one section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ModelOptions {
    /// Van der Waals form: `exact` Hamaker (default) or `derjaguin`.
    pub vdw: VdwModel,
    /// Hamaker constant source: `explicit` (default) or `combining` rules through water.
    pub hamaker: HamakerSource,
    /// Water film thickness: `kelvin` (e_f = r_K, default) or `explicit`.
    pub film: FilmModel,
    /// Capillary profile while the bridge exists: `linear_to_break` (default), `step` or `off`.
    pub capillary: CapillaryProfile,
    /// Meniscus break length: `jkr_load` (default), `jkr_displacement` or `explicit`.
    pub break_length: BreakLength,
    /// Electrostatic force: `parallel_plate` (default), `sphere_plane` or `off`.
    pub electrostatic: ElectrostaticModel,
    /// Elastic contact: `jkr` (default), `dmt` or `hertz`.
    pub contact: ContactModel,
    /// Friction law: `amontons_adhesion` (default) or `bowden_tabor`.
    pub friction: FrictionLaw,
    /// Deflection sensor: `piezo_moment` (default), `optical_lever` or `lab_z`.
    pub sensor: SensorModel,
    /// Steady-sliding geometry closure: `compliant` (default, the dynamic model's contact laws) or `rigid`.
    pub closure: Closure,
    /// Tip friction in the steady-sliding closed form: `from_history` (default), `up`, `down` or `ratio`.
    pub steady_tip: SteadyTip,
    /// Tip friction ratio λ = f_t/N_t for `steady_tip = "ratio"`, dimensionless, |λ| ≤ friction.tip_particle.
    pub steady_tip_ratio: f64,
    /// Pressure profile of the substrate contact disc for the pivot torque M_piv = χ·μ·N_s·a_s (spatial model, MODEL.md §6.4): `uniform` (χ = 2/3, default) or `hertzian` (χ = 3π/16).
    pub pivot_pressure: PivotPressure,
}

/// Settings of the dynamic push simulation (MODEL.md §6–7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SimulationParams {
    /// Commanded push distance d of the stage after first contact, m.
    pub distance: f64,
    /// Clearance ε_a between tip and particle at the start point A, m (100 nm).
    pub clearance: f64,
    /// Output sampling interval of the trace, s (independent of the internal step).
    pub output_interval: f64,
    /// Pushing strategy: `height` (constant height, controller I) or `force` (constant force, controller II).
    pub strategy: Strategy,
    /// Force reference F_ref of the constant-force strategy, N (80 nN).
    pub force_reference: f64,
    /// How controller II's F_ref is chosen (MODEL.md §8.2 `f_ref`): `explicit` uses
    /// `force_reference`; `from_trial` takes the measured sliding force of a simulated
    /// constant-height push at the pushing height (the seed sets F_ref from preliminary
    /// pushes; `nanopush_sim::trial_force`).
    pub force_reference_rule: ForceReference,
    /// Gain g_z of the incremental constant-force z law, dimensionless (0.3).
    pub force_gain: f64,
    /// How controller II's z law on the (simulated) instrument knows its plant gain
    /// ∂F_meas/∂z_b (MODEL.md §8.2): `fixed` (−k throughout) or `adaptive` (recursive least
    /// squares with forgetting from the law's own z steps, started at −k). `nanopush simulate`
    /// always uses the steady-sliding closed-form slope.
    pub force_law: ForceLawKind,
    /// Forgetting factor λ of the adaptive law's estimator per control interval,
    /// dimensionless, in (0, 1] (0.95: a memory of ≈ 20 intervals).
    pub force_forgetting: f64,
    /// Push model: `planar` (y–z with spin, default) or `spatial` (adds x and the vertical-axis spin).
    pub model: PushModel,
    /// Lateral offset e_off of the push line from the particle centre (spatial model), m.
    pub lateral_offset: f64,
    /// Relative tolerance of the solvers (Newton, event location, dynamic integration), dimensionless.
    pub tolerance: f64,
    /// Largest base travel between two equilibrium solutions while nothing switches, m.
    pub max_step: f64,
    /// Seed of the random streams (force and position noise); runs are reproducible from it.
    pub seed: u64,
}

/// The sample: a substrate (flat, optionally tilted and rough) carrying spherical particles
/// (MODEL.md §9.3). Positions are in the sample frame, m, with the field's corner at (0, 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SampleParams {
    /// Where the particles come from: `list` (the `particles` array, default) or `random`
    /// (`random_count` non-overlapping particles drawn from `seed` inside the field).
    pub source: SampleSource,
    /// Field size [x, y], m: the area random particles are placed in and the roughness tile.
    pub field_size: [f64; 2],
    /// Substrate tilt along x: slope angle of the plane z = tan(tilt_x)·x, degrees, in (−45, 45).
    pub tilt_x_deg: f64,
    /// Substrate tilt along y: slope angle of the plane z = tan(tilt_y)·y, degrees, in (−45, 45).
    pub tilt_y_deg: f64,
    /// RMS height σ_r of the substrate roughness (a Gaussian random field), m; 0 is flat.
    pub roughness_rms: f64,
    /// Correlation length ℓ of the roughness, m: C(ρ) = σ_r²·exp(−ρ²/ℓ²).
    pub roughness_correlation_length: f64,
    /// Seed of the sample's random streams (roughness, random particles).
    pub seed: u64,
    /// Number of random particles (`source = "random"`).
    pub random_count: u32,
    /// Mean radius of random particles, m.
    pub random_radius: f64,
    /// Relative spread of random radii, dimensionless in [0, 1): R uniform in R̄·(1 ± spread).
    pub random_radius_spread: f64,
    /// Smallest surface-to-surface gap between random particles, m (≥ 0).
    pub random_min_gap: f64,
    /// Whether random particles are semi-fixed (`true`: they stay put under imaging and
    /// move only when pushed) or free (`false`).
    pub random_fixed: bool,
    /// The explicit particle list (`source = "list"`), a TOML array of tables.
    pub particles: Vec<SampleParticleParams>,
    /// Stage z of the substrate plane on the simulated AFM, m (40 µm): where the tip-sphere
    /// centre would touch it with the apex, less r. Unknown to the controller until it parks.
    pub stage_height: f64,
}

/// One particle of an explicit sample list.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SampleParticleParams {
    /// Centre x in the sample frame, m.
    pub x: f64,
    /// Centre y in the sample frame, m.
    pub y: f64,
    /// Radius R, m.
    pub radius: f64,
    /// `true`: semi-fixed (stays put under imaging, moves only when pushed); `false`: free.
    pub fixed: bool,
}

/// Tapping-mode imaging (MODEL.md §9.2, §9.4). The scan field is a square or rectangle with
/// its corner at `origin` in the sample frame; the fast axis is x (trace +x, retrace −x).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ImagingParams {
    /// Free amplitude A₀ of the driven cantilever, m (seed Fig. 2: 100 nm).
    pub free_amplitude: f64,
    /// Setpoint ratio r_sp = A_sp/A₀, dimensionless in (0, 1) (0.9: close to the tapping onset).
    pub setpoint_ratio: f64,
    /// Scan origin [x, y] (the image's corner) in the sample frame, m.
    pub origin: [f64; 2],
    /// Scan size [x, y], m (2.5 µm).
    pub size: [f64; 2],
    /// Pixels [columns along x, rows along y] (50 × 50).
    pub pixels: [usize; 2],
    /// Dwell T_px per pixel and scan direction, s (10 ms: 50 s for 50 × 50, trace and retrace).
    pub dwell: f64,
    /// Period T_fb of the z feedback loop, s (0.1 ms).
    pub feedback_period: f64,
    /// First resonance f_z of the imaging z actuator (the fast z piezo the tapping loop drives,
    /// separate from the x–y–z positioning stage of `[stage]`), Hz.
    pub z_natural_frequency: f64,
    /// Damping ratio ζ_z of the imaging z actuator, dimensionless.
    pub z_damping_ratio: f64,
    /// Integral gain κ_img of the z loop, 1/s (ζ_z·ω_z/2: a gain margin of 4 on the actuator).
    pub integral_gain: f64,
    /// Proportional gain of the z loop (z_cmd += k_P·Δe), dimensionless (0: integral only).
    pub proportional_gain: f64,
    /// White height noise σ_h added to each pixel, m (0.3 nm).
    pub height_noise: f64,
    /// White offset σ_line added to each scan line (and direction), m (0).
    pub line_noise: f64,
    /// Oversampling factor of the dilated surface per axis (4), lowered where the fine pitch
    /// would fall below a quarter of the smallest tip or particle radius.
    pub oversampling: usize,
    /// Settling cycles per point of the amplitude–distance lookup curve (MODEL.md §9.2: 5·Q).
    pub curve_settle_cycles: u32,
    /// Grid step of the amplitude–distance lookup curve, m (0.5 nm).
    pub curve_step: f64,
    /// Seed of the imaging noise streams; a scan is reproducible from it.
    pub seed: u64,
    /// Image formation (MODEL.md §9.4): `lookup` (the z feedback on the amplitude–distance
    /// lookup, with its lag artefacts) or `direct` (the tip-dilated surface at the stage's
    /// true positions, with noise, drift and hysteresis but no z-loop dynamics).
    pub model: ImagingModel,
}

/// Settings of the closed-loop pushing controller (MODEL.md §5.3–5.4, §8; `nanopush push`).
/// The push plan itself takes `push.step`, `push.control_interval`, `push.geometry`,
/// `simulation.clearance`, `simulation.force_reference` and `simulation.force_gain`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ControllerParams {
    /// Contact threshold F_th on the tared force, N (3 nN): substrate contact while parking,
    /// tip–particle contact B (MODEL.md §5.3, §8.1).
    pub contact_threshold: f64,
    /// Safety limit F_max on the measured normal force, N (300 nN, MODEL.md §8.3).
    pub max_force: f64,
    /// N_loss: consecutive samples with |F| ≤ F_zero that make a contact loss (5; isolated
    /// zero samples are ignored, MODEL.md §8.1).
    pub loss_samples: u32,
    /// N_retry: re-pushes after a contact loss or a short push before giving up (5).
    pub max_retries: u32,
    /// Park offset: the park height above the substrate contact, m (1 µm, MODEL.md §5.4).
    pub park_offset: f64,
    /// Park step δz_p: z lowered per control interval while parking, m (1 nm).
    pub park_step: f64,
    /// Longest z travel of the parking approach before giving up, m (20 µm).
    pub park_search: f64,
    /// Samples averaged at a safe height to tare the force signal (20).
    pub tare_samples: u32,
    /// Set-point speed of moves at park height (travel to A, retract), m/s (5 µm/s).
    pub travel_speed: f64,
    /// Largest set-point speed of every stage axis the safety limits allow, m/s (20 µm/s).
    pub max_speed: f64,
    /// Proportional gain of the x–y positioning PID, dimensionless (0.5).
    pub xy_proportional_gain: f64,
    /// Integral gain of the x–y positioning PID, 1/s (5).
    pub xy_integral_gain: f64,
    /// Derivative gain of the x–y positioning PID, s (0).
    pub xy_derivative_gain: f64,
    /// Largest x–y correction the PID adds to the path point, m (50 nm).
    pub xy_correction_limit: f64,
    /// Position tolerance of a move's arrival and of the end of a push, m (15 nm).
    pub settle_tolerance: f64,
    /// Push-travel margin: abort when the travel exceeds d + margin, m (2 µm, MODEL.md §8.3).
    pub travel_margin: f64,
    /// Longest instrument time of a whole task, s (3600).
    pub max_time: f64,
    /// Largest z change of controller II's law per control interval, m (0.5 nm, \[choice\]).
    /// The lever answers a z step at once with the opposite sign of the steady-sliding gain
    /// (≈ −k while the particle sticks between stage steps, vs ≈ +0.2 N/m sliding), so a
    /// larger step (MODEL.md §8.2's ±Δs = 10 nm) makes the law limit-cycle.
    pub force_step_limit: f64,
    /// Final-error tolerance of a successful push, m (30 nm, the seed's accuracy).
    pub success_tolerance: f64,
    /// Aim of the retry loop, m (10 nm, \[choice\]): the task keeps re-pushing while the imaged
    /// error exceeds it (and retries remain), instead of stopping inside `success_tolerance`.
    /// About the localisation limit of the image: 3σ of the cap-fit centre on the 50 nm pixel
    /// grid with 0.3 nm height noise plus the 0.1 nm/s drift over a 50 s frame (≈ 5 nm).
    /// At most `success_tolerance`.
    pub aim_tolerance: f64,
    /// Side S of the square images, m (2.5 µm, MODEL.md §12.1).
    pub image_size: f64,
    /// Pixels N per image line (50, MODEL.md §12.1).
    pub image_pixels: u32,
    /// Time per pixel and scan direction T_px, s (10 ms, MODEL.md §12.1).
    pub image_pixel_time: f64,
    /// How a task finds its particle before the first push and after each push (MODEL.md
    /// §5.3): `image` (the seed's scheme: an `image_size` image each time) or `lines` (a local
    /// scan of a few lines around where the particle is expected, `line_scan_*`; the image
    /// only when the lines cannot decide).
    pub locate: Locate,
    /// The local scan of `locate = "lines"`: [width along the fast axis x, height along the
    /// slow axis y], m ([1.0 µm, 0.7 µm]: the cap of the 242 nm default particle and ±235 nm
    /// of position error in x, ±260 nm in y).
    pub line_scan_size: [f64; 2],
    /// [pixels per line, lines] of that local scan ([32, 8]: 2·32·8·10 ms = 5.1 s against the
    /// image's 50 s).
    pub line_scan_pixels: [u32; 2],
}

/// Automated assembly of many particles into a pattern (MODEL.md §15; `nanopush assemble`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AssemblyParams {
    /// Pitch of grid, lattice and text patterns: the distance of neighbouring targets, m
    /// (1.2 µm: at 0.8–1.0 µm the image of a neighbour biases a detected centre by 20–40 nm,
    /// MODEL.md §15.1).
    pub pitch: f64,
    /// Thermal drift v_d of the simulated stage during an assembly, m/s on each lateral axis
    /// (0.1 nm/s, the order reported for ambient AFMs, MODEL.md §15.3); an assembly runs for
    /// most of an hour, so the drift of single pushes (`stage.drift_velocity`) does not apply.
    pub drift_velocity: f64,
    /// Side of the square assembly field (the overview image and, in simulation, the random
    /// layout), m; its corner at the stage origin of the sample frame.
    pub field_size: f64,
    /// Pixels per line of the overview image.
    pub overview_pixels: u32,
    /// Particles of the random initial layout in simulation (the pattern's, extras and the
    /// drift reference).
    pub particles: u32,
    /// A placed particle farther than this from its target is pushed again, m.
    pub tolerance: f64,
    /// Correction pushes allowed per target.
    pub max_corrections: u32,
    /// Spare particles a target may be given when its own is lost, stuck (the force limit
    /// trips and it does not move) or left without a clear path (2).
    pub max_replacements: u32,
    /// Gap kept between a pushed particle (or the tip) and every other particle, m.
    pub margin: f64,
    /// Side of the local scan of the drift reference particle, m.
    pub reference_scan_size: f64,
    /// Pixels per line of that local scan.
    pub reference_scan_pixels: u32,
    /// Measurement noise σ_z of a reference position in the drift filter, m.
    pub measurement_noise: f64,
    /// Acceleration noise σ_a of the drift velocity in the filter, m/s².
    pub acceleration_noise: f64,
    /// Prior standard deviation of the drift velocity, m/s.
    pub velocity_prior: f64,
    /// How the assembly's tasks find their particle and verify each push (it sets
    /// `controller.locate` for them): `lines` (a few-line local scan, the default) or `image`.
    pub locate: Locate,
}

macro_rules! option_enum {
    ($(#[$m:meta])* $name:ident { $($(#[$vm:meta])* $variant:ident),+ $(,)? }) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
        #[serde(rename_all = "snake_case")]
        pub enum $name { $($(#[$vm])* $variant),+ }
    };
}

option_enum!(
    /// Van der Waals force form (MODEL.md §2.1).
    VdwModel {
        /// Hamaker's exact continuum result.
        Exact,
        /// Derjaguin limit, D ≪ R.
        Derjaguin
    }
);
option_enum!(
    /// Source of the Hamaker constant (MODEL.md §2.1).
    HamakerSource {
        /// `environment.hamaker_constant` as given.
        Explicit,
        /// Combining rules from the vacuum constants through the medium.
        Combining
    }
);
option_enum!(
    /// Water-film thickness model (MODEL.md §2.2).
    FilmModel {
        /// e_f = Kelvin radius r_K.
        Kelvin,
        /// `environment.film_thickness`.
        Explicit
    }
);
option_enum!(
    /// Capillary force profile while the bridge exists (MODEL.md §2.2).
    CapillaryProfile {
        /// F_cap,0·max(0, 1 − D/d_b).
        LinearToBreak,
        /// F_cap,0 until rupture.
        Step,
        /// No capillary force.
        Off
    }
);
option_enum!(
    /// Meniscus break length rule (MODEL.md §2.2).
    BreakLength {
        /// d_b = 2e_f + |δ_c| with the load-controlled JKR pull-off separation.
        JkrLoad,
        /// d_b = 2e_f + |δ_c| with the displacement-controlled JKR pull-off separation.
        JkrDisplacement,
        /// `environment.break_length`.
        Explicit
    }
);
option_enum!(
    /// Electrostatic force form (MODEL.md §2.3).
    ElectrostaticModel {
        /// ε₀ε_r·π·a₀²·U²/(2z_el²).
        ParallelPlate,
        /// π·ε₀ε_r·R_eff·U²/z_el.
        SpherePlane,
        /// No electrostatic force.
        Off
    }
);
option_enum!(
    /// Elastic contact model (MODEL.md §2.5–2.6).
    ContactModel {
        /// Johnson–Kendall–Roberts.
        Jkr,
        /// Derjaguin–Muller–Toporov.
        Dmt,
        /// Hertz, no adhesion in the contact law.
        Hertz
    }
);
option_enum!(
    /// Friction law (MODEL.md §2.8).
    FrictionLaw {
        /// μ·(load + adhesion).
        AmontonsAdhesion,
        /// τ_s·π·a².
        BowdenTabor
    }
);
option_enum!(
    /// Static-to-kinetic friction transition (MODEL.md §2.8).
    FrictionTransition {
        /// Linear slip weakening over D_c.
        SlipWeakening,
        /// Instant drop.
        Step
    }
);
option_enum!(
    /// Recovery of static friction while a contact is stuck (MODEL.md §2.8).
    FrictionHealing {
        /// Re-sticking restores the static coefficient at once.
        Instant,
        /// The lost static excess recovers as exp(−t/τ_h) with the stick time t.
        Aging
    }
);
option_enum!(
    /// What the deflection sensor reads (MODEL.md §3.4).
    SensorModel {
        /// Piezoresistor: base bending moment.
        PiezoMoment,
        /// Optical lever: end slope.
        OpticalLever,
        /// The lab-frame z row of the compliance.
        LabZ
    }
);
option_enum!(
    /// Stage servo law (MODEL.md §4.2).
    ServoLaw {
        /// Integral only.
        I,
        /// Proportional–integral–derivative.
        Pid
    }
);
option_enum!(
    /// Stage position loop (MODEL.md §4.3).
    StageLoop {
        /// Closed loop on the position sensor.
        Closed,
        /// Open loop with creep.
        Open
    }
);
option_enum!(
    /// Steady-sliding closure (MODEL.md §6.5).
    Closure {
        /// The dynamic model's contact laws (JKR indentations).
        Compliant,
        /// Zero-load substrate indentation and a rigid tip contact.
        Rigid
    }
);
option_enum!(
    /// Tip friction used by the steady-sliding closed form (MODEL.md §6.5).
    SteadyTip {
        /// The slip direction of the stick phase (or of the run).
        FromHistory,
        /// Tip slips up over the particle: λ = +μ_t.
        Up,
        /// Tip slips down: λ = −μ_t.
        Down,
        /// λ = `model.steady_tip_ratio`.
        Ratio
    }
);
option_enum!(
    /// Pushing strategy (MODEL.md §8).
    Strategy {
        /// Constant height (controller I).
        Height,
        /// Constant contact force (controller II).
        Force
    }
);
option_enum!(
    /// Push model (MODEL.md §6.1).
    PushModel {
        /// y–z plane with the spin about x.
        Planar,
        /// Adds x, the lateral offset and the spin about the vertical axis.
        Spatial
    }
);
option_enum!(
    /// Where the sample's particles come from (MODEL.md §9.3).
    SampleSource {
        /// The explicit `sample.particles` list.
        List,
        /// `sample.random_count` non-overlapping particles drawn from `sample.seed`.
        Random
    }
);
option_enum!(
    /// Pressure profile of the substrate contact disc for the pivot friction torque (MODEL.md §6.4).
    PivotPressure {
        /// Uniform pressure: χ = 2/3.
        Uniform,
        /// Hertzian pressure: χ = 3π/16.
        Hertzian
    }
);
option_enum!(
    /// Rule for the constant-force reference F_ref (MODEL.md §8.2).
    ForceReference {
        /// `simulation.force_reference` as given.
        Explicit,
        /// The sliding force of a preliminary constant-height push.
        FromTrial
    }
);
option_enum!(
    /// Plant-gain rule of the constant-force z law (MODEL.md §8.2).
    ForceLawKind {
        /// The caller's estimate of ∂F_meas/∂z_b throughout.
        Fixed,
        /// Estimated online (recursive least squares with forgetting).
        Adaptive
    }
);
option_enum!(
    /// How a task finds a particle it expects near a position (MODEL.md §5.3, §15.4).
    Locate {
        /// A square image of `controller.image_size` centred there, and detection.
        Image,
        /// A local scan of a few lines across the expected position (`controller.line_scan_*`)
        /// and a cap fit; the image only when the lines cannot decide.
        Lines
    }
);
option_enum!(
    /// An on/off switch.
    Switch {
        /// Disabled.
        Off,
        /// Enabled.
        On
    }
);
option_enum!(
    /// How a scan forms the image (MODEL.md §9.4).
    ImagingModel {
        /// The z feedback loop on the amplitude–distance lookup.
        Lookup,
        /// The tip-dilated surface itself, without z-loop dynamics.
        Direct
    }
);
option_enum!(
    /// Pushing-height rule (MODEL.md §5.4).
    PushGeometry {
        /// Height from the contact angle θ₀.
        FixedAngle,
        /// Height given by `push.height`.
        FixedHeight
    }
);
option_enum!(
    /// What the stage's position resolution q is (MODEL.md §4.3).
    ResolutionModel {
        /// A digital sensor: readings are multiples of q and the servo holds its integrator
        /// while |x_cmd − x_meas| < q/2, so the stage moves in move–hold steps.
        Quantised,
        /// An analogue sensor whose resolution is its noise floor: white noise of standard
        /// deviation q/√12 on the reading, no rounding and no dead band, so the stage moves
        /// smoothly.
        NoiseEquivalent
    }
);

impl TipParams {
    /// Cone half-angle α, rad.
    pub fn cone_half_angle(&self) -> f64 {
        self.cone_half_angle_deg.to_radians()
    }
}

impl EnvironmentParams {
    /// Water contact angle θ_w, rad.
    pub fn water_contact_angle(&self) -> f64 {
        self.water_contact_angle_deg.to_radians()
    }
}

impl CantileverParams {
    /// Tilt φ, rad.
    pub fn tilt(&self) -> f64 {
        self.tilt_deg.to_radians()
    }
}

impl PushParams {
    /// Contact angle at first touch θ₀, rad.
    pub fn contact_angle(&self) -> f64 {
        self.contact_angle_deg.to_radians()
    }
}

impl SampleParams {
    /// Substrate tilt along x, rad.
    pub fn tilt_x(&self) -> f64 {
        self.tilt_x_deg.to_radians()
    }

    /// Substrate tilt along y, rad.
    pub fn tilt_y(&self) -> f64 {
        self.tilt_y_deg.to_radians()
    }
}
option_enum!(
    /// Form of the stage sensor's hysteresis (MODEL.md §4.3).
    HysteresisModel {
        /// One play operator of half-width b_h = η_h·X_span/2 (backlash: a dead zone of 2·b_h
        /// after every reversal).
        Play,
        /// A Prandtl–Ishlinskii sum of plays whose loop is η_h of every stroke.
        PrandtlIshlinskii
    }
);
