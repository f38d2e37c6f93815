//! Errors at the command line: one line, each cause once, exit 2.

mod common;
use common::*;

#[test]
fn a_missing_or_corrupt_file_names_its_cause_once() {
    let dir = tempfile_dir("errors");
    let bad = dir.join("bad.gwy");
    std::fs::write(&bad, b"not a gwyddion file at all").unwrap();
    let missing = dir.join("missing.gwy");
    for (path, cause) in [
        (&missing, "No such file or directory"),
        (&bad, "expected the magic `GWYP` or `GWYO`"),
    ] {
        let out = nanopush(&["detect", path.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2));
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.lines().count(), 1, "{err}");
        assert_eq!(err.matches(cause).count(), 1, "{err}");
        assert!(err.contains(path.to_str().unwrap()), "{err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A fresh folder under the system temp dir for one test.
fn tempfile_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("nanopush-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
