//! Helpers shared by the binary's integration tests.
#![allow(dead_code)]

use serde_json::Value;
use std::process::{Command, Output};

/// Runs the `nanopush` binary with `args`.
pub fn nanopush(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_nanopush"))
        .args(args)
        .output()
        .expect("the nanopush binary runs")
}

/// Runs `nanopush` with `args` and asserts that it succeeded (panics with its stderr).
pub fn nanopush_ok(args: &[&str]) -> Output {
    let out = nanopush(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Runs `nanopush` and parses its stdout as one JSON object; panics with stderr on failure.
pub fn json(args: &[&str]) -> Value {
    let out = nanopush_ok(args);
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}
