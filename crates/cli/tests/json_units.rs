//! Every number in every JSON output carries its unit in its key (`normal_force_n`,
//! `stage_travel_m`, ...), or is a ratio, a count or a code named as such.

mod common;
use common::*;
use serde_json::Value;

/// Key endings that name an SI unit (or degrees).
const UNIT_SUFFIXES: &[&str] = &[
    "_m",
    "_n",
    "_s",
    "_pa",
    "_j",
    "_kg",
    "_hz",
    "_n_per_m",
    "_n_s_per_m",
    "_deg",
    "_rad",
    "_rad_s",
    "_m_per_s",
    "_m2",
    "_v",
    "_k",
];

/// Keys whose numbers are dimensionless (ratios, fractions, counts, indices, seeds) by name.
const DIMENSIONLESS: &[&str] = &[
    "tabor_parameter",
    "no_pick_up_ratio",
    "no_pick_up_margin",
    "tip_friction_ratio",
    "tip_slip",
    "mode_fractions",
    "servo_steps",
    "equilibrium_solves",
    "newton_iterations",
    "residual_evaluations",
    "events",
    "dynamic_phases",
    "dynamic_steps",
    "retries",
    "samples",
    "xres",
    "yres",
    "index",
    "seed",
    "confidence",
    "count",
    "area_px",
    "trials",
    "success_rate",
];

/// The keys of numeric leaves without a unit, as dotted paths.
fn unitless(v: &Value, path: &str, out: &mut Vec<String>) {
    match v {
        Value::Object(map) => {
            for (k, x) in map {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                unitless(x, &p, out);
            }
        }
        Value::Array(items) => {
            for x in items {
                unitless(x, path, out);
            }
        }
        Value::Number(_) => {
            let key = path.rsplit('.').next().unwrap_or(path);
            let named = UNIT_SUFFIXES.iter().any(|s| key.ends_with(s))
                || DIMENSIONLESS.contains(&key)
                || key.ends_with("_count")
                || key.starts_with("n_");
            if !named && !out.contains(&path.to_string()) {
                out.push(path.to_string());
            }
        }
        _ => {}
    }
}

fn assert_units(what: &str, v: &Value) {
    let mut bad = Vec::new();
    unitless(v, "", &mut bad);
    assert!(
        bad.is_empty(),
        "{what}: numbers without a unit in the key: {bad:?}"
    );
}

#[test]
fn the_printed_json_names_its_units() {
    for args in [
        &["forces", "--json"][..],
        &["check", "--json"][..],
        &["steady", "--json"][..],
    ] {
        assert_units(&args.join(" "), &json(args));
    }
}

#[test]
fn the_simulation_summary_names_its_units() {
    let dir = std::env::temp_dir().join(format!("nanopush-json-units-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    nanopush_ok(&["simulate", "--out", dir.to_str().unwrap()]);
    let v: Value = serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap())
        .expect("summary.json");
    assert_units("simulate summary.json", &v);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_checker_sees_a_unitless_key() {
    let mut bad = Vec::new();
    unitless(
        &serde_json::json!({"a": {"normal_force": 1.0, "normal_force_n": 2.0, "retries": 3}}),
        "",
        &mut bad,
    );
    assert_eq!(bad, ["a.normal_force"]);
}
