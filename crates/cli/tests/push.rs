//! `nanopush push`: a Monte Carlo trial re-run alone (`--trial K`) is the same run as row K of
//! the Monte Carlo (reproducible from the seed), and conflicting options are refused.

mod common;
use common::{nanopush, nanopush_ok};
use std::path::PathBuf;

fn scenario() -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/realistic.toml")
        .to_string_lossy()
        .into_owned()
}

fn args<'a>(scenario: &'a str, out: &'a str) -> Vec<&'a str> {
    vec![
        "push",
        "--scenario",
        scenario,
        "--particle",
        "1.25e-6,1.25e-6",
        "--target",
        "1.25e-6,2.12e-6",
        "--strategy",
        "force",
        "--seed",
        "11",
        "--out",
        out,
    ]
}

#[test]
fn a_single_trial_reproduces_its_monte_carlo_row() {
    let dir = std::env::temp_dir().join(format!("nanopush-push-{}", std::process::id()));
    let (mc, one) = (dir.join("mc"), dir.join("one"));
    let (mc, one) = (mc.to_str().unwrap(), one.to_str().unwrap());
    let sc = scenario();
    let mut a = args(&sc, mc);
    a.extend(["--trials", "2"]);
    nanopush_ok(&a);
    let table = std::fs::read_to_string(dir.join("mc/trials.csv")).unwrap();
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<&str> = lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .find(|r| r[0] == "1")
        .expect("trial 1 in trials.csv");
    let col = |name: &str| row[header.iter().position(|h| *h == name).unwrap()];

    let mut a = args(&sc, one);
    a.extend(["--trial", "1"]);
    let out = nanopush(&a);
    assert!(
        out.status.code().is_some(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("one/report.json")).unwrap())
            .unwrap();
    assert_eq!(
        report["success"].as_bool().unwrap().to_string(),
        col("success")
    );
    for key in [
        "final_error_m",
        "true_final_error_m",
        "max_normal_force_n",
        "force_tracking_pp_n",
        "instrument_time_s",
    ] {
        let csv: f64 = col(key).parse().unwrap();
        let json = report[key].as_f64().unwrap();
        assert_eq!(
            csv, json,
            "{key}: trials.csv {csv} vs --trial report {json}"
        );
    }
    assert_eq!(
        report["retries"].as_u64().unwrap().to_string(),
        col("retries")
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn trial_and_trials_together_are_refused() {
    let dir = std::env::temp_dir().join(format!("nanopush-push-bad-{}", std::process::id()));
    let sc = scenario();
    let d = dir.to_string_lossy().into_owned();
    let mut a = args(&sc, &d);
    a.extend(["--trials", "5", "--trial", "2"]);
    let out = nanopush(&a);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--trial") && err.contains("--trials"), "{err}");
}
