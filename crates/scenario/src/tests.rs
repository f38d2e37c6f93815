use super::*;
use proptest::prelude::*;

/// The keys the README and MODEL.md document, with exactly these names.
const CANONICAL_KEYS: &[&str] = &[
    "particle.radius",
    "particle.youngs_modulus",
    "particle.poisson_ratio",
    "particle.density",
    "substrate.youngs_modulus",
    "substrate.poisson_ratio",
    "tip.radius",
    "tip.youngs_modulus",
    "tip.poisson_ratio",
    "environment.hamaker_constant",
    "environment.work_of_adhesion",
    "environment.water_surface_tension",
    "environment.water_contact_angle_deg",
    "environment.relative_humidity",
    "environment.contact_separation",
    "cantilever.length",
    "cantilever.width",
    "cantilever.thickness",
    "cantilever.tip_height",
    "cantilever.youngs_modulus",
    "cantilever.poisson_ratio",
    "cantilever.density",
    "cantilever.quality_factor",
    "cantilever.tilt_deg",
    "push.speed",
    "push.contact_angle_deg",
    "friction.particle_substrate_static",
    "friction.particle_substrate_kinetic",
    "friction.tip_particle",
];

#[test]
fn embedded_defaults_are_model_md_section_12() {
    let s = defaults();
    assert_eq!(s.particle.radius, 242e-9);
    assert_eq!(s.tip.radius, 20e-9);
    assert_eq!(s.cantilever.thickness, 4e-6);
    assert_eq!(s.cantilever.tilt_deg, 10.0);
    assert_eq!(s.cantilever.orient, -1);
    assert_eq!(s.environment.relative_humidity, 0.45);
    assert_eq!(s.friction.particle_substrate_static, 0.4);
    assert_eq!(s.push.contact_angle_deg, 30.0);
}

#[test]
fn every_canonical_key_can_be_set_by_name() {
    for key in CANONICAL_KEYS {
        let default = lookup(&ScenarioBuilder::new().table, key).expect(key);
        let s = ScenarioBuilder::new()
            .set(&format!("{key}={default}"))
            .and_then(ScenarioBuilder::build);
        assert!(s.is_ok(), "{key}: {s:?}");
    }
}

fn lookup(table: &toml::Table, key: &str) -> Option<String> {
    crate::error::lookup(table, key)
}

#[test]
fn set_overrides_and_file_merges() {
    let s = ScenarioBuilder::new()
        .merge_toml("[particle]\nradius = 484e-9\n", "f.toml")
        .unwrap()
        .set("tip.radius=30e-9")
        .unwrap()
        .set("model.contact=dmt")
        .unwrap()
        .build()
        .unwrap();
    assert_eq!(s.particle.radius, 484e-9);
    assert_eq!(s.tip.radius, 30e-9);
    assert_eq!(s.model.contact, nanopush_physics::params::ContactModel::Dmt);
    // untouched keys keep their defaults
    assert_eq!(s.particle.density, 1050.0);
}

fn err(f: impl FnOnce(ScenarioBuilder) -> Result<ScenarioBuilder, ScenarioError>) -> String {
    match f(ScenarioBuilder::new()).and_then(ScenarioBuilder::build) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn unknown_key_is_named_with_the_allowed_keys() {
    let m = err(|b| b.set("particle.radiu=1e-7"));
    assert!(m.contains("`particle.radiu`"), "{m}");
    assert!(m.contains("radius"), "{m}");
    let m = err(|b| b.merge_toml("[partcle]\nradius = 1e-7\n", "x.toml"));
    assert!(m.contains("`partcle`"), "{m}");
}

#[test]
fn wrong_type_names_key_and_value() {
    let m = err(|b| b.set("particle.radius=abc"));
    assert!(m.contains("`particle.radius`") && m.contains("abc"), "{m}");
    let m = err(|b| b.set("model.contact=jkrr"));
    assert!(
        m.contains("`model.contact`") && m.contains("jkrr") && m.contains("dmt"),
        "{m}"
    );
}

#[test]
fn non_physical_values_name_key_value_and_range() {
    for (set, key, allowed) in [
        ("particle.radius=-1e-9", "particle.radius", "[1e-9, 1e-4] m"),
        (
            "particle.poisson_ratio=0.6",
            "particle.poisson_ratio",
            "(-1, 0.5)",
        ),
        (
            "environment.relative_humidity=1.5",
            "environment.relative_humidity",
            "[0, 1]",
        ),
        ("cantilever.orient=2", "cantilever.orient", "+1"),
        (
            "friction.particle_substrate_static=0.1",
            "friction.particle_substrate_static",
            ">=",
        ),
        (
            "push.contact_angle_deg=95",
            "push.contact_angle_deg",
            "[0, 90)",
        ),
        ("particle.radius=nan", "particle.radius", "finite"),
    ] {
        let m = err(|b| b.set(set));
        assert!(m.contains(&format!("`{key}`")), "{set}: {m}");
        assert!(m.contains(allowed), "{set}: {m}");
        assert!(!m.contains('\n'), "one line: {m}");
    }
}

#[test]
fn syntax_error_gives_line_and_column() {
    let m = err(|b| b.merge_toml("[particle]\nradius = = 3\n", "bad.toml"));
    assert!(m.starts_with("bad.toml: line 2, column"), "{m}");
    assert!(!m.contains('\n'), "{m}");
}

#[test]
fn show_round_trips() {
    let s = defaults();
    let text = to_toml(&s);
    let back = ScenarioBuilder::new()
        .merge_toml(&text, "show")
        .unwrap()
        .build()
        .unwrap();
    assert_eq!(s, back);
}

#[test]
fn schema_documents_units() {
    let schema = schema().to_string();
    assert!(schema.contains("Particle radius R, m"));
    assert!(schema.contains("relative_humidity"));
}

proptest! {
    #[test]
    fn random_set_values_never_panic_and_errors_name_the_key(
        idx in 0..CANONICAL_KEYS.len(),
        value in prop_oneof![
            any::<f64>().prop_map(|v| format!("{v:e}")),
            "[a-z\\[\\]\"{}=., 0-9-]{0,12}",
            any::<i64>().prop_map(|v| v.to_string()),
        ],
    ) {
        let key = CANONICAL_KEYS[idx];
        let result = ScenarioBuilder::new().set(&format!("{key}={value}")).and_then(ScenarioBuilder::build);
        if let Err(e) = result {
            let m = e.to_string();
            prop_assert!(m.contains(key) || m.starts_with("--set"), "{}", m);
            prop_assert!(!m.contains('\n'));
        }
    }

    #[test]
    fn malformed_toml_never_panics(text in "[\\[\\]a-z_.=\"0-9e\\- \n]{0,80}") {
        let result = ScenarioBuilder::new().merge_toml(&text, "fuzz.toml").and_then(ScenarioBuilder::build);
        if let Err(e) = result {
            prop_assert!(!e.to_string().contains('\n'));
        }
    }
}

/// The `[controller]` section: MODEL.md §5.4/§8/§12.1 defaults, and cross-field ranges.
#[test]
fn controller_section_defaults_and_ranges() {
    let c = defaults().controller;
    assert_eq!(c.contact_threshold, 3e-9);
    assert_eq!(c.max_force, 300e-9);
    assert_eq!((c.loss_samples, c.max_retries), (5, 5));
    assert_eq!((c.park_offset, c.park_step), (1e-6, 1e-9));
    assert_eq!((c.image_size, c.image_pixels), (2.5e-6, 50));
    for (set, key, allowed) in [
        (
            "controller.max_force=1e-9",
            "controller.max_force",
            "contact_threshold",
        ),
        (
            "controller.loss_samples=1",
            "controller.loss_samples",
            "[2, 10000] samples",
        ),
        (
            "controller.max_speed=1e-7",
            "controller.max_speed",
            "push.step",
        ),
        (
            "controller.park_step=1e-7",
            "controller.park_step",
            "(0, 1e-8]",
        ),
    ] {
        let m = err(|b| b.set(set));
        assert!(m.contains(&format!("`{key}`")), "{set}: {m}");
        assert!(m.contains(allowed), "{set}: {m}");
    }
}

#[test]
fn sample_and_imaging_sections_are_validated() {
    let s = defaults();
    assert_eq!(s.sample.particles.len(), 1);
    assert_eq!(s.sample.particles[0].radius, s.particle.radius);
    assert_eq!(s.imaging.pixels, [50, 50]);
    // overlapping explicit particles: the error names the later index and the earlier one
    let overlap = "[[sample.particles]]\nx = 1e-6\ny = 1e-6\nradius = 1e-7\nfixed = true\n\n\
                   [[sample.particles]]\nx = 3e-6\ny = 1e-6\nradius = 1e-7\nfixed = true\n\n\
                   [[sample.particles]]\nx = 1.1e-6\ny = 1.05e-6\nradius = 1e-7\nfixed = false\n";
    let m = err(|b| b.merge_toml(overlap, "o.toml"));
    assert!(
        m.contains("sample.particles[2]") && m.contains("sample.particles[0]"),
        "{m}"
    );
    assert!(!m.contains('\n'));
    for (set, key) in [
        ("imaging.setpoint_ratio=1.2", "imaging.setpoint_ratio"),
        ("imaging.pixels=[0, 10]", "imaging.pixels.x"),
        ("imaging.feedback_period=1", "imaging.feedback_period"),
        ("sample.field_size=[1e-6, -1e-6]", "sample.field_size.y"),
        ("sample.tilt_x_deg=60", "sample.tilt_x_deg"),
        (
            "sample.random_radius_spread=1",
            "sample.random_radius_spread",
        ),
        ("imaging.oversampling=0", "imaging.oversampling"),
    ] {
        let m = err(|b| b.set(set));
        assert!(m.contains(key), "{set}: {m}");
    }
}

/// The random seeds are the only numeric keys without a range (any u64 is a seed).
fn is_seed(key: &str) -> bool {
    key.ends_with(".seed")
}

/// Every numeric key of the schema has a range in the table, every table key is a numeric key
/// of the schema, and the schema's description of each states the range.
#[test]
fn range_table_covers_exactly_the_numeric_schema_keys() {
    let keys = numeric_keys();
    assert!(keys.len() > 120, "{} numeric keys", keys.len());
    for k in &keys {
        assert!(
            is_seed(&k.key) || range_of(&k.key).is_some(),
            "{} has no range",
            k.key
        );
    }
    for r in RANGES {
        assert!(
            keys.iter().any(|k| k.key == r.key),
            "{} is not a numeric schema key",
            r.key
        );
        assert!(r.lo < r.hi, "{}: empty range", r.key);
    }
    let schema = schema();
    let radius = &schema["$defs"]["ParticleParams"]["properties"]["radius"];
    let text = radius["description"].as_str().unwrap();
    assert!(text.contains("Allowed: [1e-9, 1e-4] m"), "{text}");
    assert_eq!(radius["minimum"], 1e-9);
    assert_eq!(radius["maximum"], 1e-4);
    let pixels = &schema["$defs"]["ImagingParams"]["properties"]["pixels"];
    assert_eq!(pixels["items"]["maximum"], 16384.0);
    let ratio = &schema["$defs"]["ParticleParams"]["properties"]["poisson_ratio"];
    assert_eq!(ratio["exclusiveMaximum"], 0.5);
}

/// The reported failures at the scenario boundary each name the key and the real reason.
#[test]
fn boundary_reproductions_name_the_key_and_the_reason() {
    for (set, key, reason) in [
        (
            "stage.servo_period=1e-12",
            "stage.servo_period",
            "[1e-6, 1] s",
        ),
        ("particle.radius=1e308", "particle.radius", "[1e-9, 1e-4] m"),
        (
            "particle.radius=1e-320",
            "particle.radius",
            "[1e-9, 1e-4] m",
        ),
        ("tip.radius=1e-3", "tip.radius", "[1e-9, 1e-4] m"),
        (
            "simulation.tolerance=1e-13",
            "simulation.tolerance",
            "[1e-12, 1e-3]",
        ),
        (
            "simulation.output_interval=1.5e-4",
            "simulation.output_interval",
            "multiple of stage.servo_period",
        ),
        (
            "imaging.oversampling=100000",
            "imaging.oversampling",
            "[1, 16]",
        ),
        (
            "imaging.pixels=[5000, 50]",
            "imaging.pixels.x",
            "imaging.oversampling (= 4)",
        ),
        (
            "simulation.seed=99999999999999999999",
            "simulation.seed",
            "exceeds u64",
        ),
        (
            "simulation.seed=9999999999999999999",
            "simulation.seed",
            "64-bit signed",
        ),
        (
            "sample.random_count=1000000",
            "sample.random_count",
            "[0, 1e5] particles",
        ),
        (
            "sample.field_size=[nan, 1e-6]",
            "sample.field_size[0]",
            "finite",
        ),
    ] {
        let m = err(|b| b.set(set));
        assert!(m.contains(&format!("`{key}`")), "{set}: {m}");
        assert!(m.contains(reason), "{set}: {m}");
        assert!(!m.contains('\n'), "{set}: {m}");
    }
    // 2e4 s of push at 0.1 ms would be 2e8 servo ticks
    let m = err(|b| b.set("push.speed=1e-9")?.set("simulation.distance=2e-5"));
    assert!(
        m.contains("`stage.servo_period`") && m.contains("push.speed"),
        "{m}"
    );
    let m = err(|b| {
        b.set("simulation.max_step=1e-12")?
            .set("simulation.distance=1e-4")
    });
    assert!(
        m.contains("`simulation.max_step`") && m.contains("simulation.distance / 1e7"),
        "{m}"
    );
    // the default output interval is 10 servo periods: accepted as a whole multiple
    assert!(
        ScenarioBuilder::new()
            .set("simulation.output_interval=3e-4")
            .unwrap()
            .build()
            .is_ok()
    );
}

/// A huge value is quoted cut to 80 characters and "…"; a huge file is refused by its size.
#[test]
fn huge_values_and_files_are_bounded() {
    let big = "9".repeat(50_000_000);
    let m = err(|b| b.set(&format!("particle.radius=\"{big}\"")));
    assert!(
        m.contains("`particle.radius`") && m.contains('…'),
        "{}",
        &m[..200.min(m.len())]
    );
    assert!(m.len() < 400, "{} bytes", m.len());
    let file = format!(
        "[particle]\nradius = 1e-7\n# {}\n",
        "x".repeat(MAX_SCENARIO_BYTES)
    );
    let m = err(|b| b.merge_toml(&file, "big.toml"));
    assert!(m.starts_with("big.toml:") && m.contains("1048576"), "{m}");
    assert_eq!(
        crate::error::clip(&"é".repeat(100)).chars().count(),
        MAX_QUOTED_CHARS + 1
    );
    assert_eq!(crate::error::clip("short"), "short");
}

/// A derived quantity that is not finite names itself and its inputs with their values
/// (here a zero-length lever, which the range check would refuse first).
#[test]
fn non_finite_derived_quantity_names_its_inputs() {
    let mut s = defaults();
    s.cantilever.length = 0.0;
    let m = crate::validate::derived::check(&s).unwrap_err().to_string();
    assert!(m.contains("lever normal stiffness"), "{m}");
    assert!(m.contains("cantilever.length = 0.0"), "{m}");
    assert!(crate::validate::derived::check(&defaults()).is_ok());
}

/// The cheap physics of a validated scenario: the force budget, lever and pushing height.
fn budget_is_finite(s: &Scenario) -> Result<(), String> {
    let b = nanopush_physics::budget::ForceBudget::compute(s);
    let mut values = vec![
        ("particle mass", b.particle_mass),
        ("k", b.cantilever.k_normal),
        ("f0", b.cantilever.resonance_frequency),
        ("lever mass", b.cantilever.effective_mass),
        ("no-pick-up ratio", b.checks.no_pick_up_ratio),
        ("push angle limit", b.checks.push_angle_limit_deg),
        (
            "pushing height",
            nanopush_physics::pushing::pushing_height(s),
        ),
    ];
    for (pair, p) in [("ps", &b.particle_substrate), ("tp", &b.tip_particle)] {
        for (name, v) in [
            ("vdw", p.vdw),
            ("capillary", p.capillary),
            ("electrostatic", p.electrostatic),
            ("adhesion", p.adhesion_total),
            ("jkr pull-off", p.jkr_pull_off),
            ("dmt pull-off", p.dmt_pull_off),
            ("E*", p.contact_modulus),
            ("tabor", p.tabor_parameter),
            ("break length", p.capillary_break_length),
        ] {
            values.push((if pair == "ps" { name } else { "tip-particle" }, v));
        }
    }
    match values.iter().find(|(_, v)| !v.is_finite()) {
        Some((name, v)) => Err(format!("{name} = {v}")),
        None => Ok(()),
    }
}

/// A value for a numeric key: in range (log- or linearly spaced), just outside, huge, tiny,
/// negative, or a NaN-ish text.
fn value_strategy() -> impl Strategy<Value = (u8, f64)> {
    (0u8..10, 0.0f64..1.0)
}

fn value_text(range: Option<&Range>, integer: bool, (kind, u): (u8, f64)) -> String {
    let (lo, hi) = range.map_or((0.0, 1e6), |r| (r.lo, r.hi));
    let v = match kind {
        0..=2 => {
            if lo > 0.0 && hi / lo > 1e3 {
                lo * (hi / lo).powf(u)
            } else {
                lo + (hi - lo) * u
            }
        }
        3 => hi + (hi.abs() + 1.0) * (1.0 + u),
        4 => lo - (lo.abs() + 1e-30) * (0.5 + u),
        5 => 1e308 * (1.0 + u),
        6 => 1e-320,
        7 => -1e300 * u,
        _ => {
            return ["nan", "inf", "-inf", "\"NaN\"", "1e999", "abc"][(u * 6.0) as usize % 6]
                .to_string();
        }
    };
    if integer {
        format!("{}", v.round().clamp(-9.2e18, 9.2e18) as i64)
    } else {
        format!("{v:e}")
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]
    /// For every numeric key of the schema and random values (in range, out of range, huge,
    /// tiny, negative, NaN-ish): either the scenario validates and its force budget is
    /// finite, or the error names the key (as itself, or as the other side of the
    /// cross-field condition it broke).
    #[test]
    fn every_numeric_key_validates_to_finite_physics_or_names_the_key(
        idx in 0..1000usize,
        value in value_strategy(),
    ) {
        let keys = numeric_keys();
        let k = &keys[idx % keys.len()];
        let text = value_text(range_of(&k.key), k.integer, value);
        let built = match k.shape {
            Shape::Scalar => ScenarioBuilder::new().set(&format!("{}={text}", k.key)),
            Shape::Pair => ScenarioBuilder::new().set(&format!("{}=[{text}, {text}]", k.key)),
            Shape::ListItem => {
                let field = k.key.rsplit('.').next().unwrap_or("");
                let mut item = vec![("x", "1.25e-6".to_string()), ("y", "1.25e-6".to_string()), ("radius", "242e-9".to_string())];
                for (name, v) in &mut item {
                    if *name == field {
                        *v = text.clone();
                    }
                }
                let body: String = item.iter().map(|(n, v)| format!("{n} = {v}\n")).collect();
                ScenarioBuilder::new().merge_toml(&format!("[[sample.particles]]\n{body}fixed = true\n"), "item.toml")
            }
        }
        .and_then(ScenarioBuilder::build);
        let named = match k.shape {
            Shape::ListItem => k.key.replacen("particles.", "particles[0].", 1),
            _ => k.key.clone(),
        };
        match built {
            Ok(s) => {
                if let Err(e) = budget_is_finite(&s) {
                    prop_assert!(false, "{}={}: validated, but {}", k.key, text, e);
                }
            }
            Err(e) => {
                let m = e.to_string();
                // a list item's value that is not even TOML is named by file line and column
                let located = matches!(e, ScenarioError::Syntax { .. }) && k.shape == Shape::ListItem;
                prop_assert!(m.contains(&named) || located, "{}={}: {}", k.key, text, m);
                prop_assert!(!m.contains('\n'));
            }
        }
    }
}
