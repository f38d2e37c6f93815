//! `nanopush image`: a simulated tapping-mode image written as .gwy/.png/.npy with its
//! ground-truth sidecar, read back (ours and, where installed, Python `gwyfile`), and detected.

mod common;
use common::*;

use nanopush_io::gwy::read_path;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A reduced amplitude–distance curve keeps the test fast (the default one takes seconds).
const FAST: [&str; 4] = [
    "--set",
    "imaging.curve_settle_cycles=50",
    "--set",
    "imaging.curve_step=1e-9",
];

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("nanopush-image-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run_image(out: &Path, extra: &[&str]) -> String {
    let mut args = vec!["image", "--out", out.to_str().unwrap()];
    args.extend(FAST);
    args.extend(extra);
    let o = nanopush_ok(&args);
    String::from_utf8(o.stdout).unwrap()
}

#[test]
fn gwy_image_reads_back_with_size_units_and_the_particle() {
    let dir = temp_dir("gwy");
    let out = dir.join("scan.gwy");
    let stdout = run_image(&out, &["--set", "imaging.pixels=[40, 30]"]);
    assert!(stdout.contains("24.0 s of scan time"), "{stdout}");
    assert!(stdout.contains("verdict:"), "{stdout}");
    let file = read_path(&out).unwrap();
    assert_eq!(file.channels.len(), 2);
    assert_eq!(file.channels[0].title, "Height (trace)");
    assert_eq!(file.channels[1].title, "Height (retrace)");
    for c in &file.channels {
        let f = &c.field;
        assert_eq!((f.xres, f.yres), (40, 30));
        assert_eq!((f.xreal, f.yreal), (2.5e-6, 2.5e-6));
        assert_eq!((f.si_unit_xy.as_str(), f.si_unit_z.as_str()), ("m", "m"));
        // the default particle (R = 242 nm) stands 2R above the flat
        let max = f.data.iter().copied().fold(f64::MIN, f64::max);
        assert!((max - 484e-9).abs() < 0.03 * 484e-9, "{max:e}");
    }
    // truth sidecar
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("scan.gwy.truth.json")).unwrap())
            .unwrap();
    let p = &truth["truth"]["particles"][0];
    assert_eq!(p["radius"].as_f64(), Some(242e-9));
    assert_eq!(p["position"][0].as_f64(), Some(1.25e-6));
    assert_eq!(truth["scan_time_s"].as_f64(), Some(24.0));
    // `nanopush detect` finds it near the apparent position
    let found = json(&["detect", out.to_str().unwrap(), "--json"]);
    let q = &found["particles"][0];
    let dx = q["x_m"].as_f64().unwrap() - p["apparent_position"][0].as_f64().unwrap();
    let dy = q["y_m"].as_f64().unwrap() - p["apparent_position"][1].as_f64().unwrap();
    // both scan directions are combined, which cancels the feedback lag along x: within
    // half a pixel
    assert_eq!(
        found["channels"],
        serde_json::json!(["Height (trace)", "Height (retrace)"])
    );
    assert!(
        dx.abs() < 0.5 * 2.5e-6 / 40.0 && dy.abs() < 0.5 * 2.5e-6 / 30.0,
        "{dx:e} {dy:e}"
    );
    // the trace alone carries that lag: within 3 pixels
    let trace = json(&["detect", out.to_str().unwrap(), "--json", "--channel", "0"]);
    let q = &trace["particles"][0];
    let dx = q["x_m"].as_f64().unwrap() - p["apparent_position"][0].as_f64().unwrap();
    assert!(dx.abs() < 3.0 * 2.5e-6 / 40.0, "{dx:e}");
    // the Python gwyfile package reads the same shape, size, units and values
    if !nanopush_testkit::python_modules(&["gwyfile"]) {
        return;
    }
    let script = r#"
import sys, gwyfile
obj = gwyfile.load(sys.argv[1])
for title, f in sorted(gwyfile.util.get_datafields(obj).items()):
    print(title, f.data.shape[0], f.data.shape[1], repr(f.xreal), repr(f.yreal),
          f.si_unit_xy.unitstr, f.si_unit_z.unitstr, repr(float(f.data[7, 11])), sep='|')
"#;
    let o = Command::new("python3")
        .args(["-c", script])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let v = |c: usize| file.channels[c].field.data[7 * 40 + 11];
    assert_eq!(
        lines,
        [
            format!("Height (retrace)|30|40|2.5e-06|2.5e-06|m|m|{:?}", v(1)),
            format!("Height (trace)|30|40|2.5e-06|2.5e-06|m|m|{:?}", v(0)),
        ]
    );
}

#[test]
fn png_and_npy_outputs() {
    let dir = temp_dir("png");
    let png = dir.join("scan.png");
    run_image(&png, &["--set", "imaging.pixels=[20, 20]"]);
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    assert!(dir.join("scan.png.truth.json").exists());
    let npy = dir.join("scan.npy");
    run_image(&npy, &["--set", "imaging.pixels=[24, 16]"]);
    for path in [npy.clone(), dir.join("scan.retrace.npy")] {
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[..6], b"\x93NUMPY");
        let header = String::from_utf8_lossy(&bytes[10..128]);
        assert!(header.contains("'shape': (16, 24)"), "{header}");
        // 16 × 24 float64 after the header
        let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!(bytes.len(), 10 + header_len + 16 * 24 * 8);
    }
}

#[test]
fn json_summary_and_bad_input() {
    let dir = temp_dir("json");
    let out = dir.join("s.gwy");
    let mut args = vec!["image", "--json", "--out", out.to_str().unwrap()];
    args.extend(FAST);
    args.extend(["--set", "imaging.pixels=[10, 10]"]);
    let v = json(&args);
    assert_eq!(v["scan_time_s"].as_f64(), Some(2.0));
    let f = &v["forces"];
    assert_eq!(
        v["setpoint_safe"].as_bool(),
        Some(f["setpoint_peak_force"].as_f64() < f["threshold"].as_f64())
    );
    // unknown extension
    let o = nanopush(&[
        "image",
        "--out",
        dir.join("s.tiff").to_str().unwrap(),
        "--set",
        "imaging.curve_settle_cycles=5",
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains(".gwy, .png or .npy"));
    // overlapping particles: the error names the index
    let scenario = dir.join("overlap.toml");
    std::fs::write(
        &scenario,
        "[[sample.particles]]\nx = 1e-6\ny = 1e-6\nradius = 1e-7\nfixed = true\n\n\
         [[sample.particles]]\nx = 1.15e-6\ny = 1e-6\nradius = 1e-7\nfixed = false\n",
    )
    .unwrap();
    let o = nanopush(&[
        "image",
        "--scenario",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("sample.particles[1]") && err.contains("sample.particles[0]"),
        "{err}"
    );
}

#[test]
fn approach_curve_solves_periodic_orbits_unless_told_to_settle() {
    let read = |dir: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join("approach.json")).unwrap()).unwrap()
    };
    let shot = temp_dir("approach-shoot");
    let o = nanopush_ok(&[
        "approach-curve",
        "--step-nm",
        "5",
        "--out",
        shot.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("periodic orbits by shooting"), "{stdout}");
    assert!(shot.join("approach.csv").exists());
    let j = read(&shot);
    let points = 2 * 30 + 1;
    assert!(
        j["stats"]["shooting_points"].as_u64().unwrap() > points / 2,
        "{j}"
    );
    let d_sp = j["landmarks"]["setpoint_separation"].as_f64().unwrap();
    assert!((d_sp - 90e-9).abs() < 5e-9, "{d_sp}");
    // --settle: MODEL.md §9.2 as written, no shooting
    let settled = temp_dir("approach-settle");
    nanopush_ok(&[
        "approach-curve",
        "--step-nm",
        "5",
        "--settle",
        "--cycles",
        "20",
        "--out",
        settled.to_str().unwrap(),
    ]);
    let j = read(&settled);
    assert_eq!(j["stats"]["shooting_points"].as_u64(), Some(0), "{j}");
    assert_eq!(j["stats"]["cycles"].as_u64(), Some(points * 40), "{j}");
}
