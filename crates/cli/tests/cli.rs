//! The `nanopush` binary, run the way a user runs it.

mod common;
use common::*;
use serde_json::Value;

fn close(v: &Value, path: &str, expected: f64, rel: f64) {
    let mut x = v;
    for p in path.split('.') {
        x = &x[p];
    }
    let got = x
        .as_f64()
        .unwrap_or_else(|| panic!("{path} missing in {v}"));
    assert!(
        ((got - expected) / expected).abs() <= rel,
        "{path}: got {got:e}, expected {expected:e}"
    );
}

/// MODEL.md §13 parameter set P0 (θw = 0, γ = 0.072 N/m) and cantilever C0 (t = 2 µm),
/// reached from the defaults through `--set`.
#[test]
fn forces_json_with_set_reproduces_model_md_check_values() {
    let v = json(&[
        "forces",
        "--json",
        "--set",
        "environment.water_contact_angle_deg=0",
        "--set",
        "environment.water_surface_tension=0.072",
        "--set",
        "cantilever.thickness=2e-6",
    ]);
    let ps = "particle_substrate";
    let tp = "tip_particle";
    close(&v, &format!("{ps}.jkr_pull_off_n"), 114.040e-9, 1e-4); // check 1
    close(&v, &format!("{tp}.jkr_pull_off_n"), 8.70533e-9, 1e-4); // check 2
    close(&v, &format!("{ps}.dmt_pull_off_n"), 152.053e-9, 1e-4); // check 3
    close(&v, &format!("{tp}.dmt_pull_off_n"), 11.6071e-9, 1e-4); // check 3
    close(&v, &format!("{ps}.capillary_n"), 218.956e-9, 1e-4); // check 4
    close(&v, &format!("{tp}.capillary_n"), 16.7142e-9, 1e-4); // check 5
    close(&v, &format!("{ps}.vdw_n"), 25.1667e-9, 1e-4); // check 7
    close(&v, &format!("{tp}.vdw_n"), 1.88327e-9, 1e-4); // check 8
    close(
        &v,
        &format!("{ps}.jkr_contact_radius_zero_load_m"),
        27.6816e-9,
        1e-4,
    ); // check 11
    close(
        &v,
        &format!("{tp}.jkr_contact_radius_zero_load_m"),
        4.98131e-9,
        1e-4,
    ); // check 15
    close(
        &v,
        &format!("{ps}.lateral_contact_stiffness_n_per_m"),
        170.498,
        1e-4,
    ); // check 16
    close(&v, &format!("{ps}.tabor_parameter"), 1.354, 1e-3); // check 30
    close(&v, "cantilever.k_normal_n_per_m", 2.1125, 1e-4); // check 19
    close(&v, "cantilever.k_lateral_n_per_m", 1320.31, 1e-4); // check 20
    close(&v, "cantilever.k_torsion_apex_n_per_m", 1774.28, 1e-4); // check 20
    close(&v, "cantilever.resonance_frequency_hz", 68.771e3, 1e-4); // check 21
    close(&v, "cantilever.effective_mass_kg", 1.1314e-11, 1e-4); // check 21
    close(&v, "cantilever.k_push_free_z_n_per_m", 47.16, 1e-3); // check 24
    assert_eq!(v["checks"]["no_pick_up"], Value::Bool(true));
    assert_eq!(v["checks"]["pushable"], Value::Bool(true));
    close(&v, "checks.push_angle_limit_deg", 68.20, 1e-4); // check 31
}

#[test]
fn check_exit_codes_follow_the_verdicts() {
    assert_eq!(nanopush(&["check"]).status.code(), Some(0));
    // θ0 = 70° is beyond atan(1/0.4) = 68.2°: not pushable.
    let out = nanopush(&["check", "--set", "push.contact_angle_deg=70"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stdout).contains("FAILS"));
}

#[test]
fn bad_input_is_one_clear_line_and_no_panic() {
    for (args, key) in [
        (
            vec!["forces", "--set", "particle.radius=-1"],
            "particle.radius",
        ),
        (
            vec!["forces", "--set", "particle.radiuss=1e-7"],
            "particle.radiuss",
        ),
        (
            vec!["forces", "--set", "environment.relative_humidity=2"],
            "environment.relative_humidity",
        ),
        (
            vec!["forces", "--set", "tip.poisson_ratio=0.5"],
            "tip.poisson_ratio",
        ),
        (
            vec!["forces", "--set", "cantilever.tilt_deg=abc"],
            "cantilever.tilt_deg",
        ),
        (
            vec!["forces", "--scenario", "/nonexistent/x.toml"],
            "/nonexistent/x.toml",
        ),
    ] {
        let out = nanopush(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(key), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    }
}

#[test]
fn scenario_show_and_schema() {
    let out = nanopush(&["scenario", "show", "--set", "particle.radius=484e-9"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let table: toml::Table = text.parse().expect("show prints TOML");
    assert_eq!(table["particle"]["radius"].as_float(), Some(484e-9));
    let schema = json(&["scenario", "schema"]);
    assert!(
        schema["$defs"]["ParticleParams"]["properties"]["radius"]["description"]
            .as_str()
            .is_some_and(|d| d.contains(", m"))
    );
}

#[test]
fn seed_scenarios_load() {
    for f in ["seed-242nm.toml", "seed-484nm.toml", "realistic.toml"] {
        let path = format!("{}/../../scenarios/{f}", env!("CARGO_MANIFEST_DIR"));
        let out = nanopush(&["check", "--scenario", &path]);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{f}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn forces_plot_writes_svg_and_png() {
    let dir = std::env::temp_dir().join(format!("nanopush-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for ext in ["svg", "png"] {
        let path = dir.join(format!("f.{ext}"));
        nanopush_ok(&["forces", "--plot", path.to_str().unwrap()]);
        assert!(std::fs::metadata(&path).unwrap().len() > 1000);
    }
}

/// Every number in a JSON document, with its path.
fn numbers(v: &Value, path: &str, out: &mut Vec<(String, Option<f64>)>) {
    match v {
        Value::Number(n) => out.push((path.to_string(), n.as_f64())),
        Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                numbers(item, &format!("{path}[{i}]"), out);
            }
        }
        Value::Object(map) => {
            for (k, item) in map {
                numbers(item, &format!("{path}.{k}"), out);
            }
        }
        _ => {}
    }
}

/// A bounded end-to-end sample of scenario keys through `check` and `simulate`, each under a
/// 120 s `timeout`: either exit 0 with a finite summary, or exit 2 with one line naming the key
/// (never a hang, a panic or an error without the key).
#[test]
fn scenario_keys_end_to_end_exit_clean_or_name_the_key() {
    let dir = std::env::temp_dir().join(format!("nanopush-keys-{}", std::process::id()));
    let bin = env!("CARGO_BIN_EXE_nanopush");
    for (set, ok) in [
        ("simulation.tolerance=1e-12", true),
        ("tip.radius=50e-9", true),
        ("simulation.output_interval=2e-4", true),
        ("stage.servo_period=1e-12", false),
        ("particle.radius=1e308", false),
        ("particle.radius=1e-320", false),
        ("simulation.output_interval=1.5e-4", false),
        ("imaging.oversampling=100000", false),
        ("simulation.seed=99999999999999999999", false),
        ("tip.radius=1e-3", false),
    ] {
        let key = set.split('=').next().unwrap();
        for command in ["check", "simulate"] {
            let out_dir = dir.join(format!("{command}-{key}"));
            let mut args = vec!["120", bin, command, "--set", set];
            let out_arg = out_dir.to_string_lossy().to_string();
            if command == "simulate" {
                args.extend(["--out", &out_arg]);
            }
            let out = std::process::Command::new("timeout")
                .args(&args)
                .output()
                .expect("timeout runs nanopush");
            let err = String::from_utf8_lossy(&out.stderr);
            assert_ne!(out.status.code(), Some(124), "{command} {set}: timed out");
            assert!(!err.contains("panicked"), "{command} {set}: {err}");
            if ok {
                // check exits 1 when a design check fails; both verdicts are a clean run
                assert!(
                    matches!(out.status.code(), Some(0 | 1)),
                    "{command} {set}: {err}"
                );
                if command == "simulate" {
                    let text = std::fs::read_to_string(out_dir.join("summary.json")).unwrap();
                    let summary: Value = serde_json::from_str(&text).unwrap();
                    let mut all = Vec::new();
                    numbers(&summary, "", &mut all);
                    assert!(!all.is_empty());
                    for (path, v) in all {
                        assert!(v.is_some_and(f64::is_finite), "{set}: {path} = {v:?}");
                    }
                    assert!(text.contains("completed"), "{set}: {text}");
                }
            } else {
                assert_eq!(out.status.code(), Some(2), "{command} {set}: {err}");
                assert!(err.contains(key), "{command} {set}: {err}");
                assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
