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

/// An instrument's CSV shape: comment lines, units in the header names, a non-uniform axis and
/// a retrace after the push. A signature trace written that way is analysed like its set
/// folder (the push segment only: the retrace is left out), and a unit the tables lack is
/// refused naming line 1 and the column.
#[test]
fn an_instrument_csv_with_a_retrace_is_analysed() {
    let (record, t) = nanopush_dataset::signatures::generate(
        nanopush_dataset::signatures::trace_seed(2, 0),
        0,
        (1e-9, 1e-9),
    );
    assert_eq!(record.label, "sliding");
    let mut text = String::from("# exported by an AFM\n# trace then retrace\n");
    text.push_str("z (nm),deflection force [nN],time (ms)\n");
    let n = t.stage_y_m.len();
    let t_end = t.t_s[n - 1];
    let mut rows: Vec<(f64, f64, f64)> = (0..n)
        .map(|k| (t.stage_y_m[k], t.force_measured_n[k], t.t_s[k]))
        .collect();
    // the retrace: back over the same positions with the tip off the particle
    rows.extend((0..n - 1).rev().enumerate().map(|(j, k)| {
        (
            t.stage_y_m[k],
            t.force_measured_n[0],
            t_end + (j + 1) as f64 * 1e-3,
        )
    }));
    for (k, (y, f, s)) in rows.iter().enumerate() {
        if k == 40 {
            text.push_str("# marker\n");
        }
        text.push_str(&format!("{},{},{}\n", y * 1e9, f * 1e9, s * 1e3));
    }
    let dir = std::env::temp_dir().join(format!("nanopush-instrument-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("export.csv");
    std::fs::write(&path, &text).unwrap();
    let p = path.to_str().unwrap();
    let v = json(&["analyze", p, "--columns", "0,1,2", "--json"]);
    assert_eq!(v["behaviour"], "sliding", "{v}");
    assert_eq!(v["samples_analysed"], n);
    let b = v["events"]["contact"]["index"].as_u64().unwrap() as usize;
    let truth = record.events.contact.unwrap();
    assert!(b + 2 >= truth && b <= truth + 2, "B {b}, truth {truth}");
    let sigma = v["force_noise_n"].as_f64().unwrap();
    // (σ_F from the free part only, 40–150 samples here, whose last differences may reach into
    // the snap-in: measured 1.38 nN for the drawn 1 nN)
    assert!((sigma - 1e-9).abs() < 0.5e-9, "{sigma:e}");
    std::fs::write(&path, "pos (nm),force (V)\n1,2\n").unwrap();
    let out = nanopush(&["analyze", p, "--columns", "0,1"]);
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("line 1, column 2 (`force (V)`)"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
