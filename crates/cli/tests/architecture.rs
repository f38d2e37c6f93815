//! The crate graph is the architecture: check the layer order and that ARCHITECTURE.md's code
//! map names only paths that exist.

use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn dependencies(krate: &str) -> Vec<String> {
    let text = std::fs::read_to_string(root().join("crates").join(krate).join("Cargo.toml"))
        .expect("manifest");
    let manifest: toml::Table = text.parse().expect("manifest parses");
    manifest
        .get("dependencies")
        .and_then(|d| d.as_table())
        .map(|d| d.keys().cloned().collect())
        .unwrap_or_default()
}

#[test]
fn physics_has_no_io_or_upper_layer_dependencies() {
    let deps = dependencies("physics");
    let allowed = ["serde", "schemars", "nalgebra", "thiserror"];
    for d in &deps {
        assert!(
            allowed.contains(&d.as_str()),
            "nanopush-physics must stay pure; found `{d}`"
        );
    }
}

#[test]
fn simulator_is_pure_too() {
    let allowed = [
        "nanopush-physics",
        "nanopush-control",
        "nanopush-image",
        "nalgebra",
        "ode_solvers",
        "rayon",
        "rand",
        "rand_pcg",
        "rand_distr",
        "serde",
        "thiserror",
    ];
    for d in &dependencies("sim") {
        assert!(
            allowed.contains(&d.as_str()),
            "nanopush-sim must stay pure; found `{d}`"
        );
    }
}

#[test]
fn image_processing_is_pure() {
    for d in &dependencies("image") {
        assert!(
            ["nalgebra", "rayon"].contains(&d.as_str()),
            "nanopush-image must stay pure; found `{d}`"
        );
    }
}

#[test]
fn controller_never_depends_on_the_simulator() {
    // the controller drives any Instrument; the simulator is only one of them
    for krate in ["controller", "instrument"] {
        let deps = dependencies(krate);
        assert!(
            !deps.iter().any(|d| d == "nanopush-sim"),
            "nanopush-{krate} must not depend on nanopush-sim; found {deps:?}"
        );
    }
    assert!(dependencies("controller").contains(&"nanopush-instrument".to_string()));
}

#[test]
fn analysis_is_pure() {
    for d in &dependencies("analysis") {
        assert!(
            ["nanopush-physics", "nalgebra", "serde"].contains(&d.as_str()),
            "nanopush-analysis must stay pure; found `{d}`"
        );
    }
}

#[test]
fn dataset_generator_is_pure() {
    // io only for the plain-data PushTrace: the crate writes no files
    let allowed = [
        "nanopush-sim",
        "nanopush-analysis",
        "nanopush-scenario",
        "nanopush-physics",
        "nanopush-io",
        "rand",
        "rand_pcg",
        "serde",
        "thiserror",
    ];
    for d in &dependencies("dataset") {
        assert!(
            allowed.contains(&d.as_str()),
            "nanopush-dataset must stay pure; found `{d}`"
        );
    }
    let src = std::fs::read_to_string(root().join("crates/dataset/src/lib.rs")).expect("lib.rs");
    for io in [
        "std::fs",
        "write_csv",
        "write_npy",
        "write_json",
        "read_csv",
    ] {
        assert!(
            !src.contains(io),
            "nanopush-dataset must do no file I/O; found `{io}`"
        );
    }
}

#[test]
fn layers_point_down_only() {
    const ALL: [&str; 14] = [
        "nanopush-physics",
        "nanopush-scenario",
        "nanopush-plot",
        "nanopush-sim",
        "nanopush-io",
        "nanopush-sweep",
        "nanopush-control",
        "nanopush-image",
        "nanopush",
        "nanopush-instrument",
        "nanopush-controller",
        "nanopush-analysis",
        "nanopush-simafm",
        "nanopush-dataset",
    ];
    // the nanopush crates each crate may depend on
    for (krate, allowed) in [
        ("physics", &[][..]),
        ("scenario", &["nanopush-physics"][..]),
        ("plot", &[][..]),
        (
            "sim",
            &["nanopush-physics", "nanopush-control", "nanopush-image"][..],
        ),
        ("control", &[][..]),
        ("image", &[][..]),
        ("io", &[][..]),
        ("sweep", &["nanopush-plot"][..]),
        ("instrument", &["nanopush-image"][..]),
        (
            "controller",
            &[
                "nanopush-instrument",
                "nanopush-control",
                "nanopush-physics",
                "nanopush-image",
                "nanopush-analysis",
            ][..],
        ),
        ("analysis", &["nanopush-physics"][..]),
        (
            "dataset",
            &[
                "nanopush-sim",
                "nanopush-analysis",
                "nanopush-scenario",
                "nanopush-physics",
                "nanopush-io",
            ][..],
        ),
        (
            "simafm",
            &[
                "nanopush-physics",
                "nanopush-sim",
                "nanopush-instrument",
                "nanopush-controller",
                "nanopush-analysis",
                "nanopush-image",
                "nanopush-scenario",
            ][..],
        ),
    ] {
        for d in dependencies(krate) {
            let ours = ALL.contains(&d.as_str());
            assert!(
                !ours || allowed.contains(&d.as_str()),
                "{krate} must not depend on {d}"
            );
        }
    }
}

#[test]
fn architecture_md_names_only_existing_paths() {
    let text = std::fs::read_to_string(root().join("ARCHITECTURE.md")).expect("ARCHITECTURE.md");
    let mut checked = 0;
    for chunk in text.split('`').skip(1).step_by(2) {
        let looks_like_path =
            chunk.contains('/') && !chunk.contains(' ') && !chunk.starts_with("--");
        if looks_like_path {
            let p = root().join(chunk.trim_end_matches('/'));
            assert!(
                p.exists(),
                "ARCHITECTURE.md names `{chunk}`, which does not exist"
            );
            checked += 1;
        }
    }
    assert!(
        checked >= 10,
        "expected the code map to name paths, found {checked}"
    );
}
