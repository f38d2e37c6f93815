//! # nanopush-testkit
//!
//! Helpers for the workspace's tests (a dev-dependency only). A cross-check against software
//! nanopush did not write (NumPy, the `gwyfile` package, a browser) proves something only when it
//! runs: on a developer's machine a missing tool skips the check with a note, but with the `CI`
//! environment variable set (as `.ci/run` runs) a missing tool fails the test, so a check can
//! never pass vacuously where it counts.

use std::process::Command;

/// Whether the tests run under CI: the `CI` environment variable is set to anything but
/// empty, `0` or `false`.
pub fn under_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| !matches!(v.trim(), "" | "0" | "false"))
}

/// Whether `python3` can import every module in `modules` (e.g. `["numpy"]`, `["gwyfile"]`).
///
/// Returns `false` with a note on stderr when one is missing on a developer's machine.
///
/// # Panics
/// Under CI ([`under_ci`]) when a module is missing: `.ci/run` installs them, so a missing one is
/// a broken CI set-up, not a reason to skip.
pub fn python_modules(modules: &[&str]) -> bool {
    let script = modules
        .iter()
        .map(|m| format!("import {m}"))
        .collect::<Vec<_>>()
        .join("; ");
    let ok = Command::new("python3")
        .args(["-c", &script])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    require(ok, &format!("python3 with {}", modules.join(", ")))
}

/// Whether the program `program` runs with `args` and exits 0 (e.g. `chromium --version`).
///
/// # Panics
/// Under CI when it does not, as [`python_modules`].
pub fn program_runs(program: &str, args: &[&str]) -> bool {
    let ok = Command::new(program)
        .args(args)
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    require(ok, &format!("`{program}`"))
}

/// The folder `shared/data/<what>` of real files written by other software (beside the
/// repository's checkout, as `/work/shared` beside `/work/<checkout>`), found from a crate's
/// `CARGO_MANIFEST_DIR` (`crates/<name>`), or `None` with a note when it is absent.
///
/// # Panics
/// Under CI when it is absent: CI runs beside a copy of `shared/`.
pub fn shared_data(manifest_dir: &str, what: &str) -> Option<std::path::PathBuf> {
    let dir = std::path::Path::new(manifest_dir)
        .join("../../../shared/data")
        .join(what);
    require(dir.is_dir(), &dir.display().to_string()).then_some(dir)
}

/// The common rule: `available`, or a skip note locally and a panic under CI.
fn require(available: bool, what: &str) -> bool {
    if available {
        return true;
    }
    assert!(
        !under_ci(),
        "{what} is not available, and CI is set: .ci/run must install it (this cross-check must \
         not be skipped)"
    );
    eprintln!("note: {what} is not available; this cross-check is skipped (it runs under CI)");
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_module_is_reported_missing() {
        // a module name Python cannot have (dashes are not identifiers); skip under CI, where a
        // missing tool panics by design
        if !under_ci() {
            assert!(!python_modules(&["no-such-module"]));
            assert!(!program_runs("/nonexistent/program", &[]));
        }
    }
}
