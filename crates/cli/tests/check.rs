//! `nanopush check`: a failed design check says why, with the numbers of the inequality that
//! fails and the term that caused it.

mod common;
use common::*;

/// `nanopush check --json` for a failing scenario: exit 1 and one JSON object.
fn failing_json(args: &[&str]) -> serde_json::Value {
    let out = nanopush(args);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

#[test]
fn a_repulsive_meniscus_is_named_as_the_reason_seed_8_fails() {
    // θ_w = 180°: cos θ_w = −1, so F_cap,0 = 4πRγ·cosθ_w = −4π·242 nm·0.0728 N/m ≈ −221.4 nN
    // (seed 4) outweighs van der Waals (25.2 nN): the substrate adhesion is repulsive.
    let out = nanopush(&["check", "--set", "environment.water_contact_angle_deg=180"]);
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("FAILS"), "{text}");
    assert!(text.contains("not attractive"), "{text}");
    assert!(text.contains("cos θ_w < 0"), "{text}");
    let v = failing_json(&[
        "check",
        "--json",
        "--set",
        "environment.water_contact_angle_deg=180",
    ]);
    let reasons = v["failure_reasons"].as_array().expect("failure_reasons");
    assert_eq!(reasons.len(), 1, "{v}");
    let reason = reasons[0].as_str().unwrap();
    let named: f64 = reason
        .split("capillary ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no capillary value in {reason}"));
    let expected_nn = -4.0 * std::f64::consts::PI * 242e-9 * 0.0728 * 1e9;
    assert!(
        (named - expected_nn).abs() < 0.01 * expected_nn.abs(),
        "{named} nN vs {expected_nn} nN"
    );
}

#[test]
fn a_steep_contact_angle_is_named_against_the_frictionless_limit() {
    // atan(1/0.4) = 68.20°: θ0 = 70° is beyond it.
    let v = failing_json(&["check", "--json", "--set", "push.contact_angle_deg=70"]);
    let reasons = v["failure_reasons"].as_array().expect("failure_reasons");
    assert_eq!(reasons.len(), 1, "{v}");
    let r = reasons[0].as_str().unwrap();
    assert!(r.contains("70.00°") && r.contains("68.20°"), "{r}");
    // both checks hold by default: no reasons
    let v = json(&["check", "--json"]);
    assert_eq!(v["failure_reasons"].as_array().map(Vec::len), Some(0));
}
