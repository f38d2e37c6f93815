//! Every numeric key of the scenario schema, fed random values at the command line: `nanopush
//! check --json` either exits 0 or 1 (the verdicts) with every number finite or null, or exits 2
//! with one line naming the key — within a time bound, never a panic or a hang.

mod common;

use nanopush_scenario::{Shape, numeric_keys, range_of};
use rand::{RngExt, SeedableRng};
use serde_json::Value;
use std::process::Command;

/// Values for `key`: one inside its documented range (log-uniform where the range spans
/// decades), one just outside each end, and hostile ones.
fn values(key: &str, integer: bool, rng: &mut rand_pcg::Pcg64) -> Vec<String> {
    let mut v: Vec<f64> = vec![-1e300, 1e300, -0.0];
    if let Some(r) = range_of(key) {
        let (lo, hi) = (r.lo, r.hi.min(1e300));
        let inside = if lo > 0.0 && hi / lo > 100.0 {
            (lo.ln() + rng.random::<f64>() * (hi.ln() - lo.ln())).exp()
        } else {
            lo + rng.random::<f64>() * (hi - lo)
        };
        v.extend([inside, lo - (lo.abs() + 1.0), hi * 2.0 + 1.0]);
    }
    let mut out: Vec<String> = v
        .into_iter()
        .filter(|x| x.is_finite())
        .map(|x| {
            if integer {
                format!("{}", x.clamp(-9e18, 9e18).round() as i64)
            } else {
                format!("{x:e}")
            }
        })
        .collect();
    out.push("nan".to_string());
    out.push("\"12\"".to_string());
    out
}

/// Whether every number in `v` is finite (JSON has no NaN: a missing value is `null`).
fn all_finite(v: &Value) -> bool {
    match v {
        Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
        Value::Array(a) => a.iter().all(all_finite),
        Value::Object(m) => m.values().all(all_finite),
        _ => true,
    }
}

#[test]
fn every_numeric_key_exits_cleanly_or_names_itself() {
    let bin = env!("CARGO_BIN_EXE_nanopush");
    let mut rng = rand_pcg::Pcg64::seed_from_u64(2026);
    let keys = numeric_keys();
    assert!(
        keys.len() > 50,
        "the schema lists {} numeric keys",
        keys.len()
    );
    let mut runs = 0;
    for k in keys.iter().filter(|k| k.shape == Shape::Scalar) {
        for value in values(&k.key, k.integer, &mut rng) {
            let set = format!("{}={value}", k.key);
            let out = Command::new("timeout")
                .args(["60", bin, "check", "--json", "--set", &set])
                .output()
                .expect("timeout runs nanopush");
            let err = String::from_utf8_lossy(&out.stderr);
            assert_ne!(out.status.code(), Some(124), "{set}: timed out");
            assert!(!err.contains("panicked"), "{set}: {err}");
            match out.status.code() {
                Some(0 | 1) => {
                    let v: Value = serde_json::from_slice(&out.stdout)
                        .unwrap_or_else(|e| panic!("{set}: stdout is not JSON: {e}"));
                    assert!(all_finite(&v), "{set}: a non-finite number in {v}");
                }
                Some(2) => {
                    assert!(
                        err.contains(&k.key),
                        "{set}: the error names another key: {err}"
                    );
                    assert_eq!(err.trim().lines().count(), 1, "{set}: one line: {err}");
                }
                code => panic!("{set}: exit {code:?}: {err}"),
            }
            runs += 1;
        }
    }
    assert!(runs > 300, "{runs} runs");
}
