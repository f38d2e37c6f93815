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
    fn ranged(&mut self, key: &str, value: f64, range: &Range) {
        if self.first.is_none() && !range.contains(value) {
            self.first = Some(out_of_range(key, value, range.text()));
        }
    }
}

macro_rules! key {
    ($sec:ident . $field:ident) => {
        concat!(stringify!($sec), ".", stringify!($field))
    };
}

/// The allowed interval of one numeric scenario key: `[lo, hi]` with either end open, in the
/// key's unit. One table ([`RANGES`]) drives both the load-time check and the range text of
/// the JSON Schema (`nanopush scenario schema`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Dotted key; `sample.field_size` covers both components (`.x`, `.y`) and
    /// `sample.particles.x` every list item (`sample.particles[i].x`).
    pub key: &'static str,
    /// Lower end, in the key's unit.
    pub lo: f64,
    /// Whether `lo` itself is excluded.
    pub lo_open: bool,
    /// Upper end, in the key's unit.
    pub hi: f64,
    /// Whether `hi` itself is excluded.
    pub hi_open: bool,
    /// The unit (empty when dimensionless).
    pub unit: &'static str,
    /// Why the range is what it is.
    pub note: &'static str,
}

impl Range {
    /// Whether `v` lies in the interval (NaN never does).
    pub fn contains(&self, v: f64) -> bool {
        let above = if self.lo_open {
            v > self.lo
        } else {
            v >= self.lo
        };
        let below = if self.hi_open {
            v < self.hi
        } else {
            v <= self.hi
        };
        above && below
    }

    /// The interval as text, e.g. `[1e-9, 1e-4] m (1 nm to 100 µm: ...)`.
    pub fn text(&self) -> String {
        let (l, r) = (
            if self.lo_open { '(' } else { '[' },
            if self.hi_open { ')' } else { ']' },
        );
        let mut t = format!("{l}{}, {}{r}", number(self.lo), number(self.hi));
        if !self.unit.is_empty() {
            t.push(' ');
            t.push_str(self.unit);
        }
        if !self.note.is_empty() {
            t.push_str(" (");
            t.push_str(self.note);
            t.push(')');
        }
        t
    }
}

/// A range end as short text: plain for 0 and moderate magnitudes, else exponent form.
fn number(v: f64) -> String {
    if v == 0.0 || (1e-2..1e5).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

const fn closed(
    key: &'static str,
    lo: f64,
    hi: f64,
    unit: &'static str,
    note: &'static str,
) -> Range {
    Range {
        key,
        lo,
        lo_open: false,
        hi,
        hi_open: false,
        unit,
        note,
    }
}

const fn open(
    key: &'static str,
    lo: f64,
    hi: f64,
    unit: &'static str,
    note: &'static str,
) -> Range {
    Range {
        key,
        lo,
        lo_open: true,
        hi,
        hi_open: true,
        unit,
        note,
    }
}

const fn open_lo(
    key: &'static str,
    lo: f64,
    hi: f64,
    unit: &'static str,
    note: &'static str,
) -> Range {
    Range {
        key,
        lo,
        lo_open: true,
        hi,
        hi_open: false,
        unit,
        note,
    }
}

const fn open_hi(
    key: &'static str,
    lo: f64,
    hi: f64,
    unit: &'static str,
    note: &'static str,
) -> Range {
    Range {
        key,
        lo,
        lo_open: false,
        hi,
        hi_open: true,
        unit,
        note,
    }
}

const RADIUS: &str = "1 nm to 100 µm: below 1 nm continuum contact mechanics fails, above 100 µm it is not a nanoparticle push";
const MODULUS: &str = "soft gels (0.1 MPa) to the rigid limit (diamond is 1.2e12 Pa)";
const POISSON: &str = "a Poisson ratio";
const DENSITY: &str = "aerogels to osmium (22.6e3)";
const HAMAKER: &str = "0 (off) to 1e-18 J; condensed phases lie between 1e-21 and 5e-19 J";
const MU: &str = "a friction coefficient, 0 to 10";
const GAIN: &str = "a loop gain";
const NOISE: &str = "0 (off) to 1 µm";

/// The allowed range of every numeric scenario key except the random seeds (any u64). Cross-
/// field conditions (static ≥ kinetic friction, `range_max > range_min`, ...) are checked
/// after these in [`validate`].
pub const RANGES: &[Range] = &[
    closed("particle.radius", 1e-9, 1e-4, "m", RADIUS),
    closed("particle.youngs_modulus", 1e5, 1e13, "Pa", MODULUS),
    open("particle.poisson_ratio", -1.0, 0.5, "", POISSON),
    closed("particle.density", 10.0, 3e4, "kg/m^3", DENSITY),
    closed("substrate.youngs_modulus", 1e5, 1e13, "Pa", MODULUS),
    open("substrate.poisson_ratio", -1.0, 0.5, "", POISSON),
    closed("tip.radius", 1e-9, 1e-4, "m", RADIUS),
    closed("tip.youngs_modulus", 1e5, 1e13, "Pa", MODULUS),
    open("tip.poisson_ratio", -1.0, 0.5, "", POISSON),
    open("tip.cone_half_angle_deg", 0.0, 90.0, "degrees", "a cone"),
    closed("environment.hamaker_constant", 0.0, 1e-18, "J", HAMAKER),
    closed("environment.hamaker_particle", 0.0, 1e-18, "J", HAMAKER),
    closed("environment.hamaker_substrate", 0.0, 1e-18, "J", HAMAKER),
    closed("environment.hamaker_tip", 0.0, 1e-18, "J", HAMAKER),
    closed("environment.hamaker_medium", 0.0, 1e-18, "J", HAMAKER),
    closed(
        "environment.work_of_adhesion",
        0.0,
        10.0,
        "J/m^2",
        "surface energies are below a few J/m^2",
    ),
    closed(
        "environment.water_surface_tension",
        0.0,
        1.0,
        "N/m",
        "liquids lie below 0.6 N/m (mercury)",
    ),
    closed(
        "environment.water_contact_angle_deg",
        0.0,
        180.0,
        "degrees",
        "a contact angle",
    ),
    closed(
        "environment.solid_liquid_tension",
        0.0,
        1.0,
        "N/m",
        "an interfacial tension",
    ),
    closed(
        "environment.water_molar_volume",
        1e-6,
        1e-3,
        "m^3/mol",
        "liquids; water is 18.05e-6",
    ),
    closed(
        "environment.relative_humidity",
        0.0,
        1.0,
        "",
        "a fraction, not percent",
    ),
    closed(
        "environment.temperature",
        200.0,
        400.0,
        "K",
        "around liquid water, where the capillary model holds",
    ),
    closed(
        "environment.contact_separation",
        1e-10,
        1e-8,
        "m",
        "an interatomic cut-off, 0.4 nm typically",
    ),
    closed(
        "environment.film_thickness",
        0.0,
        1e-7,
        "m",
        "adsorbed water films",
    ),
    closed(
        "environment.break_length",
        0.0,
        1e-6,
        "m",
        "a meniscus length",
    ),
    closed(
        "environment.contact_potential",
        -10.0,
        10.0,
        "V",
        "contact potentials are below a few volts",
    ),
    closed(
        "environment.electrostatic_gap",
        1e-10,
        1e-6,
        "m",
        "an effective gap",
    ),
    closed(
        "environment.relative_permittivity",
        1.0,
        100.0,
        "",
        "vacuum to water (80)",
    ),
    closed("friction.particle_substrate_static", 0.0, 10.0, "", MU),
    closed("friction.particle_substrate_kinetic", 0.0, 10.0, "", MU),
    closed("friction.tip_particle", 0.0, 10.0, "", MU),
    closed("friction.tip_particle_static", 0.0, 10.0, "", MU),
    closed(
        "friction.shear_strength",
        0.0,
        1e10,
        "Pa",
        "up to the ideal shear strength of solids",
    ),
    closed(
        "friction.slip_weakening_length",
        1e-12,
        1e-6,
        "m",
        "1 pm to 1 µm",
    ),
    closed("friction.healing_time", 1e-6, 1e6, "s", "1 µs to 11 days"),
    closed(
        "friction.rolling_arm",
        0.0,
        1e-6,
        "m",
        "a rolling-resistance arm",
    ),
    closed(
        "friction.substrate_damping_ratio",
        0.0,
        100.0,
        "",
        "a damping ratio",
    ),
    closed("cantilever.length", 1e-6, 1e-2, "m", "1 µm to 1 cm"),
    closed("cantilever.width", 1e-7, 1e-3, "m", "100 nm to 1 mm"),
    closed("cantilever.thickness", 1e-8, 1e-4, "m", "10 nm to 100 µm"),
    closed("cantilever.tip_height", 1e-7, 1e-3, "m", "100 nm to 1 mm"),
    closed("cantilever.youngs_modulus", 1e5, 1e13, "Pa", MODULUS),
    open("cantilever.poisson_ratio", -1.0, 0.5, "", POISSON),
    closed("cantilever.density", 10.0, 3e4, "kg/m^3", DENSITY),
    closed(
        "cantilever.quality_factor",
        0.1,
        1e18,
        "",
        "overdamped in liquid to the undamped limit",
    ),
    closed(
        "cantilever.tilt_deg",
        -45.0,
        45.0,
        "degrees",
        "positive: free end lower than the base",
    ),
    closed(
        "cantilever.orient",
        -1.0,
        1.0,
        "",
        "+1 (free end leads the push) or -1 (free end trails)",
    ),
    closed(
        "cantilever.normal_stiffness",
        1e-4,
        1e4,
        "N/m",
        "AFM levers span 1e-3 to 1e3 N/m",
    ),
    closed(
        "cantilever.resonance_frequency",
        1.0,
        1e9,
        "Hz",
        "1 Hz to 1 GHz",
    ),
    closed("stage.natural_frequency", 1.0, 1e6, "Hz", "piezo stages"),
    open_lo("stage.damping_ratio", 0.0, 100.0, "", "a damping ratio"),
    closed(
        "stage.servo_period",
        1e-6,
        1.0,
        "s",
        "1 µs to 1 s; faster servos are not built and would cost 1e6 ticks per second",
    ),
    open_lo("stage.servo_integral_gain", 0.0, 1e6, "1/s", GAIN),
    closed("stage.servo_proportional_gain", 0.0, 100.0, "", GAIN),
    closed("stage.servo_derivative_gain", 0.0, 1.0, "s", GAIN),
    closed("stage.resolution", 0.0, 1e-6, "m", "0 (ideal) to 1 µm"),
    closed("stage.z_resolution", 0.0, 1e-6, "m", "0 (ideal) to 1 µm"),
    open_hi(
        "stage.hysteresis_ratio",
        0.0,
        1.0,
        "",
        "a fraction of the span",
    ),
    closed("stage.hysteresis_span", 1e-9, 1e-2, "m", "1 nm to 1 cm"),
    closed("stage.range_min", -1e-2, 1e-2, "m", "a travel within ±1 cm"),
    closed("stage.range_max", -1e-2, 1e-2, "m", "a travel within ±1 cm"),
    closed("stage.position_noise", 0.0, 1e-6, "m", NOISE),
    closed(
        "stage.drift_velocity",
        -1e-6,
        1e-6,
        "m/s",
        "thermal drift is below 1 nm/s typically",
    ),
    closed("stage.force_noise", 0.0, 1e-6, "N", "0 (off) to 1 µN"),
    closed("stage.force_drift", -1e-6, 1e-6, "N/s", "±1 µN/s"),
    closed(
        "stage.creep_coefficient",
        0.0,
        1.0,
        "",
        "a fraction of the step",
    ),
    closed("stage.creep_time", 1e-6, 1e6, "s", "1 µs to 11 days"),
    closed("push.speed", 1e-9, 1e-3, "m/s", "1 nm/s to 1 mm/s"),
    open_hi(
        "push.contact_angle_deg",
        0.0,
        90.0,
        "degrees",
        "the tip touches above the substrate",
    ),
    closed("push.step", 1e-12, 1e-6, "m", "per control interval"),
    closed("push.control_interval", 1e-6, 10.0, "s", "1 µs to 10 s"),
    closed(
        "push.height",
        1e-10,
        2e-4,
        "m",
        "above the substrate, within twice the largest radii",
    ),
    closed(
        "model.steady_tip_ratio",
        -10.0,
        10.0,
        "",
        "and |λ| <= friction.tip_particle",
    ),
    closed("simulation.distance", 1e-10, 1e-4, "m", "0.1 nm to 100 µm"),
    closed("simulation.clearance", 1e-10, 1e-5, "m", "0.1 nm to 10 µm"),
    closed(
        "simulation.output_interval",
        1e-6,
        10.0,
        "s",
        "and a whole multiple of stage.servo_period",
    ),
    closed(
        "simulation.force_reference",
        1e-12,
        1e-5,
        "N",
        "1 pN to 10 µN",
    ),
    open_lo(
        "simulation.force_gain",
        0.0,
        1.0,
        "",
        "an incremental integral gain; above 1 the law overshoots",
    ),
    open_lo(
        "simulation.force_forgetting",
        0.0,
        1.0,
        "",
        "the adaptive force law's forgetting factor per control interval (1: no forgetting)",
    ),
    closed(
        "simulation.lateral_offset",
        -1e-4,
        1e-4,
        "m",
        "0 with simulation.model = \"planar\"",
    ),
    closed(
        "simulation.tolerance",
        1e-12,
        1e-3,
        "",
        "relative; below 1e-12 it is finer than the rounding of positions of ~1e-5 m",
    ),
    closed(
        "simulation.max_step",
        1e-12,
        1e-7,
        "m",
        "of base travel, and at least simulation.distance / 1e7",
    ),
    closed(
        "sample.field_size",
        1e-8,
        1e-3,
        "m",
        "10 nm to 1 mm per axis",
    ),
    open(
        "sample.tilt_x_deg",
        -45.0,
        45.0,
        "degrees",
        "a substrate slope",
    ),
    open(
        "sample.tilt_y_deg",
        -45.0,
        45.0,
        "degrees",
        "a substrate slope",
    ),
    closed("sample.roughness_rms", 0.0, 1e-6, "m", "0 (flat) to 1 µm"),
    closed(
        "sample.roughness_correlation_length",
        1e-10,
        1e-4,
        "m",
        "0.1 nm to 100 µm",
    ),
    closed(
        "sample.random_count",
        0.0,
        100_000.0,
        "particles",
        "a sample that can be imaged",
    ),
    closed("sample.random_radius", 1e-9, 1e-4, "m", RADIUS),
    open_hi(
        "sample.random_radius_spread",
        0.0,
        1.0,
        "",
        "a fraction of the mean radius",
    ),
    closed("sample.random_min_gap", 0.0, 1e-4, "m", "a surface gap"),
    closed(
        "sample.particles.x",
        -1e-2,
        1e-2,
        "m",
        "a position within ±1 cm",
    ),
    closed(
        "sample.particles.y",
        -1e-2,
        1e-2,
        "m",
        "a position within ±1 cm",
    ),
    closed("sample.particles.radius", 1e-9, 1e-4, "m", RADIUS),
    closed(
        "sample.stage_height",
        -1e-2,
        1e-2,
        "m",
        "and within [stage.range_min, stage.range_max]",
    ),
    closed("imaging.free_amplitude", 1e-10, 1e-6, "m", "0.1 nm to 1 µm"),
    open("imaging.setpoint_ratio", 0.0, 1.0, "", "A_sp / A0"),
    closed(
        "imaging.origin",
        -1e-2,
        1e-2,
        "m",
        "a position within ±1 cm per axis",
    ),
    closed("imaging.size", 1e-9, 1e-3, "m", "1 nm to 1 mm per axis"),
    closed(
        "imaging.pixels",
        1.0,
        16_384.0,
        "pixels",
        "per axis, and pixels * imaging.oversampling <= 16384",
    ),
    closed("imaging.dwell", 1e-6, 10.0, "s", "per pixel and direction"),
    closed(
        "imaging.feedback_period",
        1e-7,
        1.0,
        "s",
        "and within [imaging.dwell / 1e6, imaging.dwell]",
    ),
    closed(
        "imaging.z_natural_frequency",
        1.0,
        1e6,
        "Hz",
        "piezo actuators",
    ),
    open_lo("imaging.z_damping_ratio", 0.0, 100.0, "", "a damping ratio"),
    open_lo("imaging.integral_gain", 0.0, 1e6, "1/s", GAIN),
    closed("imaging.proportional_gain", 0.0, 100.0, "", GAIN),
    closed("imaging.height_noise", 0.0, 1e-7, "m", "0 (off) to 100 nm"),
    closed("imaging.line_noise", 0.0, 1e-7, "m", "0 (off) to 100 nm"),
    closed(
        "imaging.oversampling",
        1.0,
        16.0,
        "",
        "fine pixels per image pixel and axis",
    ),
    closed(
        "imaging.curve_settle_cycles",
        1.0,
        100_000.0,
        "drive cycles",
        "5 Q is the usual",
    ),
    closed(
        "imaging.curve_step",
        1e-12,
        1e-7,
        "m",
        "and at most imaging.free_amplitude / 10",
    ),
    closed(
        "controller.contact_threshold",
        1e-12,
        1e-6,
        "N",
        "1 pN to 1 µN",
    ),
    closed(
        "controller.max_force",
        1e-12,
        1e-5,
        "N",
        "above controller.contact_threshold",
    ),
    closed(
        "controller.loss_samples",
        2.0,
        10_000.0,
        "samples",
        "one sample cannot tell a loss from an isolated zero",
    ),
    closed("controller.max_retries", 0.0, 100.0, "retries", ""),
    closed("controller.park_offset", 1e-9, 1e-3, "m", "1 nm to 1 mm"),
    open_lo(
        "controller.park_step",
        0.0,
        1e-8,
        "m",
        "per control interval, finer than the contact's force rise",
    ),
    closed(
        "controller.park_search",
        1e-9,
        1e-2,
        "m",
        "above controller.park_offset",
    ),
    closed("controller.tare_samples", 2.0, 100_000.0, "samples", ""),
    closed(
        "controller.travel_speed",
        1e-9,
        1e-3,
        "m/s",
        "1 nm/s to 1 mm/s",
    ),
    closed(
        "controller.max_speed",
        1e-9,
        1e-2,
        "m/s",
        "and >= travel_speed and push.step / push.control_interval",
    ),
    closed("controller.xy_proportional_gain", 0.0, 100.0, "", GAIN),
    closed("controller.xy_integral_gain", 0.0, 1e4, "1/s", GAIN),
    closed("controller.xy_derivative_gain", 0.0, 1.0, "s", GAIN),
    closed(
        "controller.xy_correction_limit",
        0.0,
        1e-5,
        "m",
        "0 to 10 µm",
    ),
    closed(
        "controller.settle_tolerance",
        1e-12,
        1e-5,
        "m",
        "1 pm to 10 µm",
    ),
    closed("controller.travel_margin", 1e-9, 1e-3, "m", "1 nm to 1 mm"),
    closed("controller.max_time", 1e-3, 1e6, "s", "1 ms to 11 days"),
    closed(
        "controller.force_step_limit",
        1e-12,
        1e-7,
        "m",
        "per control interval",
    ),
    closed(
        "controller.success_tolerance",
        1e-10,
        1e-5,
        "m",
        "0.1 nm to 10 µm",
    ),
    closed(
        "controller.aim_tolerance",
        1e-10,
        1e-5,
        "m",
        "and at most controller.success_tolerance",
    ),
    closed("controller.image_size", 1e-8, 1e-3, "m", "10 nm to 1 mm"),
    closed("controller.image_pixels", 8.0, 4096.0, "pixels", "per line"),
    closed(
        "controller.image_pixel_time",
        1e-6,
        10.0,
        "s",
        "per pixel and direction",
    ),
    closed(
        "controller.line_scan_size",
        1e-8,
        1e-3,
        "m",
        "10 nm to 1 mm, width and height",
    ),
    closed(
        "controller.line_scan_pixels",
        1.0,
        4096.0,
        "pixels",
        "[pixels per line >= 2, lines >= 1]",
    ),
    closed("assembly.pitch", 1e-9, 1e-4, "m", "1 nm to 100 µm"),
    closed(
        "assembly.drift_velocity",
        -1e-6,
        1e-6,
        "m/s",
        "thermal drift is below 1 nm/s typically",
    ),
    closed("assembly.field_size", 1e-7, 1e-4, "m", "100 nm to 100 µm"),
    closed(
        "assembly.overview_pixels",
        8.0,
        4096.0,
        "pixels",
        "per line",
    ),
    closed("assembly.particles", 1.0, 1000.0, "particles", ""),
    closed("assembly.tolerance", 1e-10, 1e-5, "m", "0.1 nm to 10 µm"),
    closed("assembly.max_corrections", 0.0, 100.0, "pushes", ""),
    closed(
        "assembly.max_replacements",
        0.0,
        100.0,
        "particles",
        "per target",
    ),
    closed("assembly.margin", 0.0, 1e-5, "m", "0 to 10 µm"),
    closed(
        "assembly.reference_scan_size",
        1e-8,
        1e-4,
        "m",
        "10 nm to 100 µm",
    ),
    closed(
        "assembly.reference_scan_pixels",
        8.0,
        4096.0,
        "pixels",
        "per line",
    ),
    closed(
        "assembly.measurement_noise",
        1e-12,
        1e-6,
        "m",
        "1 pm to 1 µm",
    ),
    closed(
        "assembly.acceleration_noise",
        0.0,
        1e-9,
        "m/s^2",
        "0 (constant drift) to 1 nm/s²",
    ),
    closed(
        "assembly.velocity_prior",
        1e-15,
        1e-6,
        "m/s",
        "1 fm/s to 1 µm/s",
    ),
];

/// The range of a table key (`sample.particles.x` for any list item), if it has one.
pub fn range_of(key: &str) -> Option<&'static Range> {
    RANGES.iter().find(|r| r.key == key)
}

/// Most servo ticks a push may take (10⁸: ~3 h of push at 0.1 ms).
const MAX_SERVO_TICKS: f64 = 1e8;
/// Most equilibrium steps of `simulation.max_step` a push may take.
const MAX_BASE_STEPS: f64 = 1e7;

/// A serialized number; NaN for anything else (serde_json writes a NaN as null), which no
/// range contains.
fn number_of(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

/// Checks every table range against the scenario's values (serialized to a tree, so no key
/// can be missed), in table order.
fn check_table(r: &mut Rules, s: &Scenario) {
    let Ok(tree) = serde_json::to_value(s) else {
        return;
    };
    for range in RANGES {
        let mut parts = range.key.splitn(3, '.');
        let (Some(section), Some(name)) = (parts.next(), parts.next()) else {
            continue;
        };
        let field = parts.next();
        let Some(value) = tree.get(section).and_then(|t| t.get(name)) else {
            continue;
        };
        match (value, field) {
            (serde_json::Value::Array(items), Some(f)) => {
                for (i, item) in items.iter().enumerate() {
                    if let Some(v) = item.get(f).map(number_of) {
                        r.ranged(&format!("{section}.{name}[{i}].{f}"), v, range);
                    }
                }
            }
            (serde_json::Value::Array(items), None) => {
                for (axis, item) in ["x", "y"].iter().zip(items) {
                    r.ranged(&format!("{}.{axis}", range.key), number_of(item), range);
                }
            }
            (v, None) => r.ranged(range.key, number_of(v), range),
            _ => {}
        }
    }
}

/// Checks every physical range (the [`RANGES`] table, documented in the JSON Schema) and
/// every cross-field condition of a scenario, then that the derived quantities the physics
/// computes from them are finite.
///
/// Cross-field conditions: static ≥ kinetic friction, humidity < 1 with the Kelvin film,
/// `break_length ≥ 2·film_thickness`, |λ| ≤ μ_t, a zero lateral offset in the planar model,
/// `range_max > range_min`, the stage height inside the range, an output interval that is a
/// whole number of servo periods, a bounded number of servo ticks and base steps, the
/// imaging grid and feedback bounds and the controller's ordered thresholds.
pub fn validate(s: &Scenario) -> Result<(), ScenarioError> {
    let mut r = Rules { first: None };
    check_table(&mut r, s);
    let e = &s.environment;
    if s.model.film == FilmModel::Kelvin {
        r.check(
            key!(environment.relative_humidity),
            e.relative_humidity,
            e.relative_humidity < 1.0,
            "< 1 with model.film = \"kelvin\" (the Kelvin radius diverges at saturation)",
        );
    }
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
    let f = &s.friction;
    r.check(
        key!(friction.particle_substrate_static),
        f.particle_substrate_static,
        f.particle_substrate_static >= f.particle_substrate_kinetic,
        format!(
            ">= friction.particle_substrate_kinetic = {}",
            f.particle_substrate_kinetic
        ),
    );
    r.check(
        key!(friction.tip_particle_static),
        f.tip_particle_static,
        f.tip_particle_static >= f.tip_particle,
        format!(">= friction.tip_particle = {}", f.tip_particle),
    );
    let c = &s.cantilever;
    r.check(
        key!(cantilever.orient),
        f64::from(c.orient),
        c.orient == 1 || c.orient == -1,
        "+1 (free end leads the push) or -1 (free end trails)",
    );
    let st = &s.stage;
    r.check(
        key!(stage.range_max),
        st.range_max,
        st.range_max > st.range_min,
        format!("> stage.range_min = {:e} m", st.range_min),
    );
    let pu = &s.push;
    let m = &s.model;
    r.check(
        key!(model.steady_tip_ratio),
        m.steady_tip_ratio,
        m.steady_tip_ratio.abs() <= f.tip_particle,
        format!("|λ| <= friction.tip_particle = {}", f.tip_particle),
    );
    let sim = &s.simulation;
    let periods = sim.output_interval / st.servo_period;
    r.check(
        key!(simulation.output_interval),
        sim.output_interval,
        periods.round() >= 1.0 && (periods - periods.round()).abs() <= 1e-9 * periods,
        format!(
            "a whole multiple of stage.servo_period = {:e} s (nearest: {:e} s)",
            st.servo_period,
            periods.round().max(1.0) * st.servo_period
        ),
    );
    // the push lasts its travel (clearance, approach within the contact distance, distance)
    // over the speed plus the settling time the driver adds
    let travel = sim.clearance + 2.0 * (s.particle.radius + s.tip.radius) + sim.distance;
    let duration = travel / pu.speed + (5.0 * pu.control_interval).max(0.05);
    r.check(
        key!(stage.servo_period),
        st.servo_period,
        duration / st.servo_period <= MAX_SERVO_TICKS,
        format!(
            ">= {:e} s: a push of ~{duration:e} s (simulation.clearance + simulation.distance \
             at push.speed) may take at most {MAX_SERVO_TICKS:e} servo ticks",
            duration / MAX_SERVO_TICKS
        ),
    );
    r.check(
        key!(simulation.max_step),
        sim.max_step,
        sim.distance / sim.max_step <= MAX_BASE_STEPS,
        format!(
            ">= simulation.distance / {MAX_BASE_STEPS:e} = {:e} m",
            sim.distance / MAX_BASE_STEPS
        ),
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
        key!(controller.park_search),
        c.park_search,
        c.park_search > c.park_offset,
        format!("> controller.park_offset = {:e} m", c.park_offset),
    );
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
    r.check(
        key!(controller.aim_tolerance),
        c.aim_tolerance,
        c.aim_tolerance <= c.success_tolerance,
        "> 0 m and at most controller.success_tolerance",
    );
    r.check(
        "controller.line_scan_pixels.x",
        f64::from(c.line_scan_pixels[0]),
        c.line_scan_pixels[0] >= 2,
        ">= 2 pixels per line (a line of one pixel has no profile)",
    );

    match r.first {
        Some(err) => Err(err),
        None => derived::check(s),
    }
}

/// Largest number of particles a sample may hold (list or random).
const MAX_SAMPLE_PARTICLES: f64 = 100_000.0;
/// Largest side of the oversampled imaging grid, fine pixels per axis.
const MAX_IMAGING_GRID: f64 = 16_384.0;

pub(crate) mod derived;

/// `[sample]`: the list length and no two explicit particles overlapping (the error names
/// the particle index).
fn validate_sample(r: &mut Rules, sa: &nanopush_physics::params::SampleParams) {
    r.check(
        "sample.particles",
        sa.particles.len() as f64,
        sa.particles.len() as f64 <= MAX_SAMPLE_PARTICLES,
        format!("<= {MAX_SAMPLE_PARTICLES} particles"),
    );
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

/// `[imaging]`: the oversampled grid, the feedback period against the dwell, the lookup
/// curve step against the amplitude.
fn validate_imaging(r: &mut Rules, im: &nanopush_physics::params::ImagingParams) {
    // the oversampling's own range is checked first (table), so a product too large names
    // the pixels, with the oversampling in the message
    for (k, n) in ["x", "y"].iter().zip(im.pixels) {
        let fine = n as f64 * im.oversampling as f64;
        r.check(
            &format!("imaging.pixels.{k}"),
            n as f64,
            fine <= MAX_IMAGING_GRID,
            format!(
                "<= {MAX_IMAGING_GRID} / imaging.oversampling (= {}) = {} pixels",
                im.oversampling,
                (MAX_IMAGING_GRID / im.oversampling.max(1) as f64).floor()
            ),
        );
    }
    r.check(
        key!(imaging.feedback_period),
        im.feedback_period,
        im.feedback_period <= im.dwell && im.dwell / im.feedback_period <= 1e6,
        format!(
            "(0, imaging.dwell = {:e}] s and at least imaging.dwell / 1e6",
            im.dwell
        ),
    );
    r.check(
        key!(imaging.curve_step),
        im.curve_step,
        im.curve_step <= 0.1 * im.free_amplitude,
        format!(
            "(0, imaging.free_amplitude / 10 = {:e}] m",
            0.1 * im.free_amplitude
        ),
    );
}
