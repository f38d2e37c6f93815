//! `nanopush detect` on a simulated tip-dilated image written as a Gwyddion file, scored
//! against the particles that made it; and on corrupt input.

mod common;
use common::*;

use nanopush_image::{Tip, dilate, true_surface};
use nanopush_io::gwy::{Channel, DataField, GwyFile, write_path};

#[test]
fn detect_finds_simulated_particles_in_a_gwy_file() {
    // 256 × 256 px over 2.56 µm (10 nm/px), default particles R = 121 and 242 nm, Si tip
    let (n, size) = (256, 2.56e-6);
    let truth = [
        (0.6e-6, 0.7e-6, 121e-9),
        (1.8e-6, 0.8e-6, 242e-9),
        (1.2e-6, 1.9e-6, 121e-9),
    ];
    let surface = true_surface(n, n, size, size, &truth, 0.0);
    let tip = Tip {
        radius: 20e-9,
        cone_half_angle: 20f64.to_radians(),
    };
    let image = dilate(&surface, &tip);
    let field = DataField::new(n, n, size, size, image.data)
        .unwrap()
        .with_units("m", "m");
    let file = GwyFile {
        channels: vec![Channel {
            title: "Height".into(),
            field,
            mask: None,
        }],
        meta: Vec::new(),
    };
    let dir = std::env::temp_dir().join(format!("nanopush-detect-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("sim.gwy");
    write_path(&path, &file).unwrap();
    let png = dir.join("sim.png");
    let v = json(&[
        "detect",
        path.to_str().unwrap(),
        "--json",
        "--plot",
        png.to_str().unwrap(),
    ]);
    let found = v["particles"].as_array().unwrap();
    assert_eq!(found.len(), truth.len(), "{v}");
    let pixel = size / n as f64;
    for (x, y, r) in truth {
        let best = found
            .iter()
            .min_by(|a, b| {
                let d = |p: &serde_json::Value| {
                    (p["x_m"].as_f64().unwrap() - x).hypot(p["y_m"].as_f64().unwrap() - y)
                };
                d(a).total_cmp(&d(b))
            })
            .unwrap();
        let (fx, fy, fr) = (
            best["x_m"].as_f64().unwrap(),
            best["y_m"].as_f64().unwrap(),
            best["radius_m"].as_f64().unwrap(),
        );
        assert!(
            (fx - x).hypot(fy - y) < 0.2 * pixel,
            "centre ({fx}, {fy}) vs ({x}, {y})"
        );
        assert!(((fr - r) / r).abs() < 0.03, "radius {fr} vs {r}");
    }
    assert!(std::fs::metadata(&png).unwrap().len() > 10_000);
    // with the tip that made the image, the eroded (Villarrubia) surface is the sphere down to
    // where its slope reaches the cone flank's 90° − α, then that flank: at half height
    // (z = R) the half-width is R/cos α, so the corrected diameter is 2R/cos α (515 nm for
    // R = 242 nm, α = 20°), the closest a 20° cone can see; the apparent size is larger
    let v = json(&[
        "detect",
        path.to_str().unwrap(),
        "--json",
        "--tip-radius",
        "20e-9",
        "--tip-angle-deg",
        "20",
    ]);
    for p in v["particles"].as_array().unwrap() {
        let r = p["radius_m"].as_f64().unwrap();
        let apparent = p["apparent_diameter_m"].as_f64().unwrap();
        let corrected = p["corrected_diameter_m"].as_f64().unwrap();
        let seen = 2.0 * r / 20f64.to_radians().cos();
        assert!(
            ((corrected - seen) / seen).abs() < 0.02,
            "corrected {corrected} m vs 2R/cos α = {seen} m"
        );
        assert!(apparent > corrected + pixel, "{apparent} vs {corrected}");
    }
    // the options are checked
    for args in [
        ["--tip-radius", "nan"],
        ["--tip-radius", "-2e-8"],
        ["--min-radius", "inf"],
    ] {
        let out = nanopush(&["detect", path.to_str().unwrap(), args[0], args[1]]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains(args[0]) && err.contains("allowed"), "{err}");
    }
    let out = nanopush(&[
        "detect",
        path.to_str().unwrap(),
        "--tip-radius",
        "2e-8",
        "--tip-angle-deg",
        "90",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("[0, 90)"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn corrupt_files_give_an_error_with_a_byte_offset() {
    let dir = std::env::temp_dir().join(format!("nanopush-detect-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.gwy");
    std::fs::write(&path, b"GWYPGwyContainer\0\xff\xff\xff\x7f").unwrap();
    let out = nanopush(&["detect", path.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("byte") && !err.contains("panicked"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn detect_reads_every_real_gwyddion_file() {
    // files written by Gwyddion and instruments' exporters (shared/data/gwy/README.md)
    let Some(dir) = nanopush_testkit::shared_data(env!("CARGO_MANIFEST_DIR"), "gwy") else {
        return;
    };
    // (file, default channel titles, xres, xreal m)
    let files = [
        ("gwyfile-test.gwy", vec!["Test"], 128, 128.0),
        (
            "PTO_110_Virgin0001.gwy",
            vec!["HeightRetrace"],
            256,
            1.003921568627451e-05,
        ),
        ("GwiddionReader_chip.gwy", vec![""], 300, 8e-05),
        ("GwiddionReader_chip.gsf", vec!["Topography"], 300, 8e-05),
        ("GwiddionReader_bipm.gwy", vec![""], 500, 5e-06),
    ];
    for (name, titles, xres, xreal) in files {
        let path = dir.join(name);
        let v = json(&["detect", path.to_str().unwrap(), "--json"]);
        assert_eq!(v["channels"], serde_json::json!(titles), "{name}");
        assert_eq!(v["xres"].as_u64(), Some(xres), "{name}");
        let x = v["xreal_m"].as_f64().unwrap();
        assert!((x / xreal - 1.0).abs() < 1e-12, "{name}: {x}");
        for p in v["particles"].as_array().unwrap() {
            for key in ["x_m", "y_m", "radius_m", "height_m", "apparent_diameter_m"] {
                let value = p[key].as_f64().unwrap_or(f64::NAN);
                assert!(value.is_finite(), "{name}: {key} = {value}");
            }
            assert!(p["radius_m"].as_f64().unwrap() > 0.0, "{name}");
        }
    }
    // the four channels of the tapping-mode scan by title; a wrong title names the real ones
    let pto = dir.join("PTO_110_Virgin0001.gwy");
    for title in ["AmplitudeRetrace", "PhaseRetrace", "1"] {
        let v = json(&[
            "detect",
            pto.to_str().unwrap(),
            "--json",
            "--channel",
            title,
        ]);
        assert_eq!(v["channels"].as_array().unwrap().len(), 1, "{title}");
    }
    let out = nanopush(&["detect", pto.to_str().unwrap(), "--channel", "Height"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--channel") && err.contains("HeightRetrace") && err.contains("PhaseRetrace"),
        "{err}"
    );
}
