//! `nanopush push`: a Monte Carlo trial re-run alone (`--trial K`) is the same run as row K of
//! the Monte Carlo (reproducible from the seed), lost trials are failures in the reported
//! summary, and conflicting options, a changed spec and an oversized count are refused.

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

/// Trials 0 and 1 of `--seed 11 --jitter 2e-6` move the layout so far that the planned
/// approach leaves the stage range (a fault before anything moves); trial 2 succeeds. The
/// reported summary counts the two faults as lost failures: success 1/3, the largest and the
/// median true error infinite (`null`), and `trials.csv` leaves their unknown values empty.
#[test]
fn lost_trials_are_failures_with_infinite_errors_in_the_reported_summary() {
    let dir = std::env::temp_dir().join(format!("nanopush-push-lost-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let d = dir.to_string_lossy().into_owned();
    let sc = scenario();
    let mut a = args(&sc, &d);
    a.extend(["--trials", "3", "--jitter", "2e-6"]);
    let out = nanopush(&a);
    // faulted trials make the run exit 1, after writing every row and the summary
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("2 of 3 trials faulted"));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("success 33.3 %"), "{stdout}");
    assert!(stdout.contains("max n/a"), "{stdout}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["trials"], 3);
    assert_eq!(s["success_rate"].as_f64().unwrap(), 1.0 / 3.0);
    assert_eq!(s["lost_trials"], 2);
    assert_eq!(s["fault_trials"], 2);
    assert_eq!(s["outcomes"]["fault"], 2);
    for key in [
        "true_error_max_m",
        "true_error_p95_m",
        "true_error_median_m",
        "final_error_max_m",
    ] {
        assert!(s[key].is_null(), "{key}: {}", s[key]);
    }
    // the successful trial's force is still reported
    assert!(s["max_normal_force_n"].as_f64().unwrap() > 0.0);
    let table = std::fs::read_to_string(dir.join("trials.csv")).unwrap();
    let faults: Vec<&str> = table.lines().filter(|l| l.contains(",fault,")).collect();
    assert_eq!(faults.len(), 2, "{table}");
    for line in faults {
        assert!(line.ends_with(",fault,,,0,,,,"), "{line}");
    }

    // a re-run with another count is refused, naming it; the folder is unchanged
    let mut a = args(&sc, &d);
    a.extend(["--trials", "4", "--jitter", "2e-6"]);
    let out = nanopush(&a);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("trials `3` there, `4` now"), "{err}");
    assert_eq!(
        std::fs::read_to_string(dir.join("trials.csv")).unwrap(),
        table
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_trial_count_beyond_the_limit_is_refused_at_once() {
    let dir = std::env::temp_dir().join(format!("nanopush-push-huge-{}", std::process::id()));
    let d = dir.to_string_lossy().into_owned();
    let sc = scenario();
    let mut a = args(&sc, &d);
    a.extend(["--trials", "18446744073709551615"]);
    let t0 = std::time::Instant::now();
    let out = nanopush(&a);
    assert!(t0.elapsed() < std::time::Duration::from_secs(20));
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--trials 18446744073709551615") && err.contains("at most 10000000"),
        "{err}"
    );
    assert!(!dir.exists(), "nothing written");
}
