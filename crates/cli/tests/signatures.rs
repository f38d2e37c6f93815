//! The analysis on traces nanopush's simulator did not make: 400 traces of the seed-signature
//! generator (`nanopush_dataset::signatures`, written from the seed's descriptions of the
//! behaviours) with 0.5–1.5 nN of white force noise, on the report seed 2 (the rules were tuned
//! on seed 1), written as a set folder and scored by `nanopush analyze --evaluate` exactly as
//! the simulator's sets are.
//!
//! Targets: no contact reported more than 2 samples before the true one in more than 1 % of
//! the traces; per-class accuracy ≥ 90 % for sliding, rolling, rotation, stick–slip and
//! contact loss, an uncertain answer counting as wrong. Measured on seed 2: no early contact,
//! 92.5–100 % per class.

mod common;
use common::*;

#[test]
fn four_hundred_signature_traces_meet_the_targets() {
    let dir = std::env::temp_dir().join(format!("nanopush-signatures-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    nanopush_dataset::folder::write_signatures(&dir, 2, 400, (0.5e-9, 1.5e-9)).unwrap();
    let spec: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("dataset.json")).unwrap()).unwrap();
    assert_eq!(
        spec["generator"],
        serde_json::json!({"signatures": {"noise_min_pn": 500, "noise_max_pn": 1500}})
    );
    let v = json(&["analyze", "--evaluate", dir.to_str().unwrap(), "--json"]);
    assert_eq!(v["traces"], 400);
    let contact = &v["events"]["contact"];
    assert_eq!(contact["total"], 400);
    let early = contact["early"].as_u64().unwrap();
    assert!(
        early <= 4,
        "false early contacts: {early} of 400 ({contact})"
    );
    for label in [
        "sliding",
        "rolling",
        "rotation",
        "stick-slip",
        "contact-lost",
    ] {
        let a = &v["accuracy"][label];
        assert_eq!(a["traces"], 80, "{label}: {a}");
        assert!(a["accuracy"].as_f64().unwrap() >= 0.9, "{label}: {a}");
    }
    // the text form names the uncertain column and the early contacts
    let out = nanopush_ok(&["analyze", "--evaluate", dir.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("uncertain") && text.contains("early"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
