//! `nanopush analyze` on simulator traces and on malformed CSV, and the predictive display
//! against the simulator's truth.

mod common;
use common::*;
use nanopush_analysis::{Behaviour, ClassifierParams, DetectorParams, Predictor, analyze};
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nanopush-analyze-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn params(radius: f64) -> ClassifierParams {
    ClassifierParams {
        detector: DetectorParams::new(3e-9, 5).unwrap(),
        particle_radius: radius,
    }
}

/// The predictive display (the height closure inverted for the measured force) follows the
/// simulator's particle centre within 10 nm over the whole contact of the default sliding push
/// (B to the end of the 1 µm travel), with the stage position and F_meas as its only inputs.
#[test]
fn predictive_display_tracks_the_default_sliding_push_within_10_nm() {
    // on the ideal stage (see analyze_json_of_a_simulated_push: the noise-floor stage's
    // force jitter is not the pushing mechanics the display models)
    let mut setup = nanopush_scenario::defaults();
    setup.stage.resolution = 0.0;
    let r = nanopush_sim::simulate(&setup).unwrap();
    let y: Vec<f64> = r.samples.iter().map(|s| s.stage[1]).collect();
    let f: Vec<f64> = r.samples.iter().map(|s| s.force_measured).collect();
    let a = analyze(&y, &f, params(setup.particle.radius)).unwrap();
    assert_eq!(a.behaviour, Behaviour::Sliding);
    let b = a.events.contact.unwrap().index;
    let predictor = Predictor::new(&setup).unwrap();
    let mut worst: f64 = 0.0;
    let mut worst_sigma: f64 = 0.0;
    for s in &r.samples[b..] {
        let e = predictor
            .estimate(s.stage[1], s.force_measured - a.events.baseline_n, 0.0)
            .unwrap();
        worst = worst.max((e.position_m - s.particle[1]).abs());
        worst_sigma = worst_sigma.max(e.sigma_m);
    }
    assert!(r.samples.len() - b > 900);
    assert!(worst <= 10e-9, "worst error {:.2} nm", worst * 1e9);
    assert!(
        worst_sigma > 0.0 && worst_sigma < 50e-9,
        "sigma {worst_sigma:e}"
    );
}

/// `analyze --json` on the simulator's own trace: the documented keys, the landmarks where the
/// simulator put them (within 2 samples), and the plot file.
#[test]
fn analyze_json_of_a_simulated_push() {
    let dir = tmp("json");
    nanopush_ok(&[
        "simulate",
        "--out",
        s(&dir),
        "--set",
        "stage.force_noise=0.3e-9",
        // the ideal stage: the default's noise-floor resolution (2.9 nm rms reading noise)
        // jitters the sliding force by ~3.6 nN rms, which the classifier's flat-plateau test
        // (5 % of the mean) does not take as sliding
        "--set",
        "stage.resolution=0",
    ]);
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    let time_of = |kind: &str| {
        summary["events"]
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e["kind"] == kind)
            .map(|e| e["t_s"].as_f64().unwrap())
    };
    let plot = dir.join("analysis.svg");
    let v = json(&[
        "analyze",
        s(&dir.join("trace.csv")),
        "--json",
        "--plot",
        s(&plot),
    ]);
    assert_eq!(v["behaviour"], "sliding");
    let c = v["confidence"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&c));
    // samples every 1 ms from t = 0: the truth index is the first sample at or after the event
    let dt = 1e-3;
    for (key, kind) in [("contact", "contact"), ("shearing", "shearing")] {
        let truth = (time_of(kind).unwrap() / dt).ceil() as i64;
        let found = v["events"][key]["index"].as_i64().unwrap();
        assert!((found - truth).abs() <= 2, "{key}: {found} vs {truth}");
        assert!(v["events"][key]["position_m"].as_f64().is_some());
    }
    assert!(v["events"]["contact_loss"].is_null());
    let mu = v["friction"]["static_coefficient"].as_f64().unwrap();
    assert!(mu > 0.0 && mu < 2.0, "{mu}");
    assert!(std::fs::metadata(&plot).unwrap().len() > 1000);
}

fn analyze_error(name: &str, text: &str, extra: &[&str]) -> String {
    let dir = tmp(name);
    let path = dir.join("trace.csv");
    std::fs::write(&path, text).unwrap();
    let mut args = vec!["analyze", s(&path)];
    args.extend_from_slice(extra);
    let out = nanopush(&args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{name}: {err}");
    assert!(!err.contains("panicked"), "{name}: {err}");
    err
}

/// Malformed CSV: each error names the line and column.
#[test]
fn malformed_csv_names_line_and_column() {
    let generic = ["--columns", "0,1,2"];
    let e = analyze_error("missing", "t_s,stage_y_m\n0,0\n0.001,1e-9\n", &[]);
    assert!(
        e.contains("line 1")
            && e.contains("no column named `stage_x_m`")
            && e.contains("`t_s`, `stage_y_m`"),
        "{e}"
    );
    let e = analyze_error("short", "0,0\n1e-9,1e-9\n", &generic);
    assert!(
        e.contains("`--columns` entry `2`") && e.contains("has 2 columns (0 to 1)"),
        "{e}"
    );
    let e = analyze_error("text", "0,0,0\n1e-9,abc,1e-3\n", &generic);
    assert!(e.contains("line 2, column 2") && e.contains("abc"), "{e}");
    let e = analyze_error("nan", "0,0,0\n1e-9,nan,1e-3\n", &generic);
    assert!(
        e.contains("line 2, column 2") && e.contains("not a finite number"),
        "{e}"
    );
    let e = analyze_error("time", "0,0,0\n1e-9,0,2e-3\n2e-9,0,1e-3\n", &generic);
    assert!(
        e.contains("line 3, column 3") && e.contains("increase"),
        "{e}"
    );
    let e = analyze_error("empty", "", &generic);
    assert!(e.contains("line 1") && e.contains("empty"), "{e}");
    let e = analyze_error("unit", "0,0\n", &["--columns", "0,1", "--force-unit", "kg"]);
    assert!(e.contains("force-unit") && e.contains("nN"), "{e}");
}

/// `n` rows of a generic trace `position,force,time` (header `pos,force,time`): 1 nm and 1 ms
/// per sample, a contact at 20 rising 8 nN per sample to a 38 nN plateau.
fn rows(n: usize, position: impl Fn(usize) -> f64) -> String {
    let mut text = String::from("pos,force,time\n");
    for i in 0..n {
        let f = match i {
            0..20 => 0.0,
            20..25 => 8e-9 * (i - 19) as f64,
            _ => 38e-9,
        };
        text.push_str(&format!("{:e},{f:e},{:e}\n", position(i), i as f64 * 1e-3));
    }
    text
}

/// `--columns`: header names when the file has one (each must exist), else 0-based numbers;
/// both forms select the same data, in any column order.
#[test]
fn columns_are_header_names_or_zero_based_numbers() {
    let dir = tmp("columns");
    let path = dir.join("t.csv");
    std::fs::write(&path, rows(100, |i| i as f64 * 1e-9)).unwrap();
    let by_name = json(&["analyze", s(&path), "--columns", "pos,force,time", "--json"]);
    let by_number = json(&["analyze", s(&path), "--columns", "0,1,2", "--json"]);
    assert_eq!(by_name, by_number);
    assert_eq!(by_name["behaviour"], "sliding");
    assert_eq!(by_name["events"]["contact"]["index"], 20);
    assert!((by_name["sample_interval_s"].as_f64().unwrap() - 1e-3).abs() < 1e-15);
    // the same columns in another order, picked by name
    let swapped: String = std::fs::read_to_string(&path)
        .unwrap()
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            format!("{},{},{}\n", f[2], f[0], f[1])
        })
        .collect();
    std::fs::write(dir.join("swapped.csv"), swapped).unwrap();
    let v = json(&[
        "analyze",
        s(&dir.join("swapped.csv")),
        "--columns",
        "pos,force,time",
        "--json",
    ]);
    assert_eq!(v, by_name);
    let v = json(&[
        "analyze",
        s(&dir.join("swapped.csv")),
        "--columns",
        "1,2",
        "--json",
    ]);
    assert_eq!(v["events"], by_name["events"]);

    let text = rows(100, |i| i as f64 * 1e-9);
    let e = analyze_error("unknown-name", &text, &["--columns", "position,force"]);
    assert!(
        e.contains("`--columns` entry `position`")
            && e.contains("no column named `position`")
            && e.contains("it has 0: `pos`, 1: `force`, 2: `time`"),
        "{e}"
    );
    let e = analyze_error("one-unknown", &text, &["--columns", "pos,f"]);
    assert!(e.contains("entry `f`") && e.contains("1: `force`"), "{e}");
    let headerless: String = text.lines().skip(1).map(|l| format!("{l}\n")).collect();
    let e = analyze_error("headerless", &headerless, &["--columns", "pos,force"]);
    assert!(
        e.contains("no header") && e.contains("--columns 0,1"),
        "{e}"
    );
    let e = analyze_error("twice", &text, &["--columns", "pos,0"]);
    assert!(e.contains("column 0 (`pos`) is named twice"), "{e}");
    let e = analyze_error("twice-headerless", &headerless, &["--columns", "1,1"]);
    assert!(e.contains("column 1 (`column_2`) is named twice"), "{e}");
    let e = analyze_error("count", &text, &["--columns", "0"]);
    assert!(e.contains("give 2 or 3 entries"), "{e}");
    let e = analyze_error("count4", &text, &["--columns", "0,1,2,0"]);
    assert!(e.contains("give 2 or 3 entries"), "{e}");
}

/// Traces the detectors cannot interpret are refused with the reason and exit 2, not
/// classified: a constant or non-monotonic position axis, too few samples.
#[test]
fn uninterpretable_traces_are_refused() {
    let cols = ["--columns", "pos,force,time"];
    let e = analyze_error("constant", &rows(100, |_| 2e-6), &cols);
    assert!(e.contains("position is constant (2e-6 m"), "{e}");
    let e = analyze_error("decreasing", &rows(100, |i| -(i as f64) * 1e-9), &cols);
    assert!(e.contains("position decreases"), "{e}");
    // rows out of order: sample 60 jumps back to 10 nm (line 62 of the file)
    let e = analyze_error(
        "shuffled",
        &rows(100, |i| if i == 60 { 10e-9 } else { i as f64 * 1e-9 }),
        &cols,
    );
    assert!(
        e.contains("(line 62)") && e.contains("sample 60") && e.contains("not monotonic"),
        "{e}"
    );
    let e = analyze_error("one-row", &rows(1, |i| i as f64 * 1e-9), &cols);
    assert!(e.contains("1 samples") && e.contains("at least 25"), "{e}");
    let e = analyze_error("24-rows", &rows(24, |i| i as f64 * 1e-9), &cols);
    assert!(e.contains("24 samples") && e.contains("at least 25"), "{e}");
    // the minimum follows N_loss when that is the longer window
    let e = analyze_error(
        "loss-window",
        &rows(40, |i| i as f64 * 1e-9),
        &["--columns", "0,1", "--loss-samples", "30"],
    );
    assert!(e.contains("at least 43"), "{e}");
    // 25 rows are enough
    let dir = tmp("25-rows");
    std::fs::write(dir.join("t.csv"), rows(25, |i| i as f64 * 1e-9)).unwrap();
    let v = json(&[
        "analyze",
        s(&dir.join("t.csv")),
        "--columns",
        "0,1",
        "--json",
    ]);
    assert_eq!(v["events"]["contact"]["index"], 20);
}

/// A simulator trace whose stage column was overwritten with a constant is refused too.
#[test]
fn simulator_trace_with_a_constant_stage_is_refused() {
    let dir = tmp("sim-constant");
    nanopush_ok(&[
        "simulate",
        "--out",
        s(&dir),
        "--set",
        "simulation.distance=100e-9",
    ]);
    let text = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let flat: String = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            let mut f: Vec<String> = l.split(',').map(String::from).collect();
            if i > 0 {
                f[2] = "1e-6".to_owned();
            }
            f.join(",") + "\n"
        })
        .collect();
    let e = analyze_error("sim-constant-file", &flat, &[]);
    assert!(e.contains("position is constant (1e-6 m"), "{e}");
}

/// A generic two-column CSV in nm and nN gives the same landmarks as the same trace in SI.
#[test]
fn generic_csv_with_units() {
    let dir = tmp("generic");
    let mut si = String::new();
    let mut scaled = String::from("# position (nm), force (nN)\n");
    for i in 0..200 {
        let f = match i {
            0..50 => 0.0,
            50..55 => 8.0 * (i - 49) as f64,
            150.. => 0.0,
            _ => 38.0,
        };
        si.push_str(&format!("{:e},{:e}\n", i as f64 * 1e-9, f * 1e-9));
        scaled.push_str(&format!("{},{}\n", i, f));
    }
    std::fs::write(dir.join("si.csv"), si).unwrap();
    std::fs::write(dir.join("nm.csv"), scaled).unwrap();
    let a = json(&[
        "analyze",
        s(&dir.join("si.csv")),
        "--columns",
        "0,1",
        "--json",
    ]);
    let b = json(&[
        "analyze",
        s(&dir.join("nm.csv")),
        "--columns",
        "0,1",
        "--position-unit",
        "nm",
        "--force-unit",
        "nN",
        "--json",
    ]);
    // an abrupt loss from the sliding level after E
    assert_eq!(a["behaviour"], "rotation");
    assert_eq!(a["behaviour"], b["behaviour"]);
    for key in ["contact", "shearing", "contact_loss"] {
        assert_eq!(
            a["events"][key]["index"], b["events"][key]["index"],
            "{key}"
        );
    }
    assert_eq!(a["events"]["contact"]["index"], 50);
    assert_eq!(a["events"]["shearing"]["index"], 54);
    assert_eq!(a["events"]["contact_loss"]["index"], 150);
}
