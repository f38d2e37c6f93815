//! The done-when evaluation of issue 6: 500 seeded noisy simulated traces over all six
//! behaviours (rotation through the spatial model), scored
//! by `nanopush analyze --evaluate`: per-class accuracy ≥ 95 % and B, E, D within 2 samples of
//! the simulator's events in ≥ 95 % of the traces. Also: a killed run resumes.

mod common;
use common::*;

#[test]
fn five_hundred_noisy_traces_meet_the_accuracy_targets() {
    let dir = std::env::temp_dir().join(format!("nanopush-dataset-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let d = dir.to_str().unwrap();
    // a first, partial run, then the full set resumes from it
    nanopush_ok(&["dataset", "--out", d, "--n", "20", "--seed", "1", "--quiet"]);
    let first = std::fs::read(dir.join("trace_00007.csv")).unwrap();
    let out = nanopush_ok(&[
        "dataset", "--out", d, "--n", "500", "--seed", "1", "--quiet",
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("480 traces") && text.contains("20 resumed"),
        "{text}"
    );
    assert_eq!(std::fs::read(dir.join("trace_00007.csv")).unwrap(), first);
    let v = json(&["analyze", "--evaluate", d, "--json"]);
    assert_eq!(v["traces"], 500);
    for label in [
        "sliding",
        "rolling",
        "stick-slip",
        "no-motion",
        "contact-lost",
    ] {
        let a = &v["accuracy"][label];
        assert!(a["traces"].as_u64().unwrap() >= 40, "{label}: {a}");
        assert!(a["accuracy"].as_f64().unwrap() >= 0.95, "{label}: {a}");
    }
    for key in ["contact", "shearing", "contact_loss"] {
        let e = &v["events"][key];
        let within = e["within"].as_f64().unwrap() / e["total"].as_f64().unwrap();
        assert!(within >= 0.95, "{key}: {e}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
