//! `nanopush steady`, run the way a user runs it.

mod common;
use common::*;
use serde_json::Value;

fn num(v: &Value, path: &str) -> f64 {
    let mut x = v;
    for p in path.split('.') {
        x = &x[p];
    }
    x.as_f64()
        .unwrap_or_else(|| panic!("{path} missing or not a number in {v}"))
}

fn flag(v: &Value, path: &str) -> bool {
    let (section, key) = path.split_once('.').expect("section.key");
    v[section][key]
        .as_bool()
        .unwrap_or_else(|| panic!("{path} missing or not a bool in {v}"))
}

/// A soft 2 µm lever whose tip slips down: it climbs over the particle before shearing it.
const SOFT_LEVER_TIP_DOWN: [&str; 6] = [
    "steady",
    "--json",
    "--set",
    "cantilever.thickness=2e-6",
    "--set",
    "model.steady_tip=down",
];

#[test]
fn default_json_has_the_keys_in_si_and_is_consistent() {
    let v = json(&["steady", "--json"]);
    for key in [
        "shearing.contact_angle_deg",
        "shearing.normal_force_n",
        "shearing.push_force_n",
        "shearing.stage_travel_m",
        "sliding.contact_angle_deg",
        "sliding.normal_force_n",
        "sliding.push_force_n",
        "sliding.tip_lag_y_m",
        "sliding.deflection_z_m",
    ] {
        num(&v, key);
    }
    assert!(flag(&v, "sliding.exists") && flag(&v, "shearing.exists"));
    // SI magnitudes: angles in degrees near θ0 = 30°, forces of tens of nN, nm deflections.
    for section in ["shearing", "sliding"] {
        let theta = num(&v, &format!("{section}.contact_angle_deg"));
        assert!((30.0..40.0).contains(&theta), "{section}: θ = {theta}°");
        let f_n = num(&v, &format!("{section}.normal_force_n"));
        assert!((1e-9..1e-6).contains(&f_n), "{section}: F_n = {f_n} N");
    }
    let travel = num(&v, "shearing.stage_travel_m");
    assert!((1e-10..1e-7).contains(&travel), "travel {travel} m");
    let lag = num(&v, "sliding.tip_lag_y_m");
    assert!((1e-11..1e-7).contains(&lag), "lag {lag} m");
    assert_eq!(lag, -num(&v, "sliding.deflection_y_m"));
    let dz = num(&v, "sliding.deflection_z_m");
    assert!((1e-10..1e-7).contains(&dz), "δz {dz} m");
    // The substrate limits: F_p,y = μ_s′·N_s at E (0.4) and μ_s·N_s in sliding (0.3).
    for (section, mu) in [("shearing", 0.4), ("sliding", 0.3)] {
        let fy = num(&v, &format!("{section}.push_force_n"));
        let ns = num(&v, &format!("{section}.substrate_normal_force_n"));
        assert!(
            (fy - mu * ns).abs() <= 1e-12 * fy,
            "{section}: {fy} vs {mu}·{ns}"
        );
    }
    // N_s = F_ad,s − F_p,z: the same adhesion at E and in sliding.
    let ad = |s: &str| {
        num(&v, &format!("{s}.substrate_normal_force_n")) + num(&v, &format!("{s}.push_force_z_n"))
    };
    assert!((ad("shearing") - ad("sliding")).abs() <= 1e-12 * ad("sliding"));
    // Sliding needs less force than breaking loose (μ_s < μ_s′).
    assert!(num(&v, "sliding.push_force_n") < num(&v, "shearing.push_force_n"));
}

#[test]
fn soft_lever_with_the_tip_slipping_down_climbs_over() {
    let v = json(&SOFT_LEVER_TIP_DOWN);
    assert_eq!(num(&v, "tip_friction_ratio"), -0.3);
    assert!(!flag(&v, "shearing.exists"));
    assert!(!flag(&v, "sliding.exists"));
    assert_eq!(num(&v, "sliding.normal_force_n"), 0.0);
}

#[test]
fn table_prints_both_states() {
    let out = nanopush(&["steady"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("Shearing point E"), "{text}");
    assert!(text.contains("Steady sliding"), "{text}");
    assert!(text.contains("tip lag"), "{text}");
}

/// `steady --json` writes the library's `SteadyReport`: exactly these keys, in this order (the
/// `exists` flag first in each state), and without a shearing point every shearing value 0.
#[test]
fn json_keys_in_order_and_zeros_without_a_shearing_point() {
    let keys = |out: &std::process::Output| -> Vec<String> {
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter_map(|l| {
                l.trim()
                    .strip_prefix('"')?
                    .split_once("\":")
                    .map(|(k, _)| k.to_owned())
            })
            .collect()
    };
    let expected: Vec<&str> = vec![
        "tip_friction_ratio",
        "tip_slip",
        "pushing_height_m",
        "initial_contact_angle_deg",
        "shearing",
        "exists",
        "contact_angle_deg",
        "normal_force_n",
        "tip_friction_n",
        "push_force_n",
        "push_force_z_n",
        "substrate_normal_force_n",
        "stage_travel_m",
        "stage_travel_linear_m",
        "deflection_y_m",
        "deflection_z_m",
        "sliding",
        "exists",
        "contact_angle_deg",
        "normal_force_n",
        "tip_friction_n",
        "substrate_normal_force_n",
        "push_force_n",
        "push_force_z_n",
        "tip_lag_y_m",
        "deflection_y_m",
        "deflection_z_m",
        "measured_force_n",
        "particle_offset_m",
        "particle_deficit_m",
    ];
    assert_eq!(keys(&nanopush_ok(&["steady", "--json"])), expected);
    assert_eq!(keys(&nanopush_ok(&SOFT_LEVER_TIP_DOWN)), expected);
    let v = json(&SOFT_LEVER_TIP_DOWN);
    assert_eq!(v["tip_slip"].as_f64(), Some(-1.0));
    for (key, value) in v["shearing"].as_object().expect("shearing is an object") {
        if key != "exists" {
            assert_eq!(value.as_f64(), Some(0.0), "shearing.{key}");
        }
    }
}
