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

#[test]
fn one_output_folder_holds_one_kind_of_run() {
    let dir = tempfile_dir("kinds");
    let run = dir.join("run");
    let r = run.to_str().unwrap();
    nanopush_ok(&["simulate", "--out", r]);
    // the same command again refreshes it
    nanopush_ok(&["simulate", "--out", r]);
    // another kind of run is refused, naming what the folder holds, and writes nothing
    let before = std::fs::read(run.join("summary.json")).unwrap();
    let out = nanopush(&[
        "sweep",
        "--param",
        "cantilever.tilt_deg=0,5",
        "--out",
        r,
        "--no-progress",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("`simulate` output") && err.contains("--force"),
        "{err}"
    );
    assert!(!run.join("results.csv").exists());
    assert_eq!(std::fs::read(run.join("summary.json")).unwrap(), before);
    // a folder of someone else's files is refused too
    let theirs = dir.join("theirs");
    std::fs::create_dir_all(&theirs).unwrap();
    std::fs::write(theirs.join("notes.txt"), "keep me").unwrap();
    let out = nanopush(&["simulate", "--out", theirs.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("notes.txt"));
    // --force writes anyway
    nanopush_ok(&["simulate", "--out", theirs.to_str().unwrap(), "--force"]);
    assert!(theirs.join("summary.json").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn image_replaces_its_own_file_but_not_a_foreign_one() {
    let dir = tempfile_dir("image-overwrite");
    let theirs = dir.join("theirs.gwy");
    std::fs::write(&theirs, b"a file someone else made").unwrap();
    let out = nanopush(&[
        "image",
        "--set",
        "imaging.model=direct",
        "--out",
        theirs.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("--force"), "{err}");
    assert_eq!(std::fs::read(&theirs).unwrap(), b"a file someone else made");
    let ours = dir.join("ours.gwy");
    for _ in 0..2 {
        nanopush_ok(&[
            "image",
            "--set",
            "imaging.model=direct",
            "--out",
            ours.to_str().unwrap(),
        ]);
    }
    let _ = std::fs::remove_dir_all(&dir);
}
