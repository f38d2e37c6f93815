//! `nanopush simulate` and `nanopush sweep`, run the way a user runs them.

mod common;
use common::*;
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nanopush-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn simulate_writes_trace_npy_summary_and_figure() {
    let dir = tmp("simulate");
    nanopush_ok(&[
        "simulate",
        "--out",
        s(&dir),
        "--set",
        "simulation.output_interval=2e-3",
    ]);
    let csv = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t_s,stage_x_m,stage_y_m,stage_z_m,tip_x_m,tip_y_m,tip_z_m,particle_x_m,particle_y_m,\
         particle_spin_rad_s,particle_yaw_rad,force_measured_n,normal_force_tp_n,friction_ps_n,mode"
    );
    let rows: Vec<&str> = lines.collect();
    // 1.15 s of simulated time sampled every 2 ms
    assert!((570..=580).contains(&rows.len()), "{} rows", rows.len());
    let modes: std::collections::BTreeSet<&str> =
        rows.iter().map(|r| r.rsplit(',').next().unwrap()).collect();
    assert!(
        modes.contains("free") && modes.contains("sliding"),
        "{modes:?}"
    );
    assert!(!csv.contains("NaN") && !csv.contains("inf"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let err = summary["summary"]["positioning_error_m"].as_f64().unwrap();
    let moved = summary["summary"]["particle_displacement_m"]
        .as_f64()
        .unwrap();
    assert!((moved - 1e-6 - err).abs() < 1e-15);
    assert!(
        summary["events"]
            .as_array()
            .unwrap()
            .iter()
            .any(|e| e["kind"] == "shearing")
    );
    let npy = std::fs::read(dir.join("trace.npy")).unwrap();
    assert_eq!(&npy[..6], b"\x93NUMPY");
    // the CSV reads back through the schema, and the NPY holds the same numbers in the same
    // order (row-major float64 after the header; the mode as its code)
    let trace = nanopush_io::PushTrace::read_csv(dir.join("trace.csv")).unwrap();
    assert_eq!(trace.len(), rows.len());
    let table = trace.to_table();
    let data = &npy[npy.len() - rows.len() * 15 * 8..];
    for (r, chunk) in data.chunks_exact(15 * 8).enumerate() {
        for (c, bytes) in chunk.chunks_exact(8).enumerate() {
            let v = f64::from_le_bytes(bytes.try_into().unwrap());
            let expected = match &table.columns[c].data {
                nanopush_io::ColumnData::F64(x) => x[r],
                nanopush_io::ColumnData::Label { codes, .. } => f64::from(codes[r]),
            };
            assert_eq!(v.to_bits(), expected.to_bits(), "row {r} column {c}");
        }
    }
    assert!(std::fs::metadata(dir.join("trace.svg")).unwrap().len() > 10_000);
}

#[test]
fn sweep_resumes_shards_merge_and_refuses_empty_ranges() {
    let grid = "cantilever.tilt_deg=0:20:6";
    let base = [
        "--set",
        "stage.resolution=0",
        "--set",
        "simulation.distance=200e-9",
        "--no-progress",
    ];
    let full = tmp("sweep-full");
    let run = |out: &Path, extra: &[&str]| {
        let mut args = vec!["sweep", "--param", grid, "--out", s(out)];
        args.extend_from_slice(&base);
        args.extend_from_slice(extra);
        nanopush(&args)
    };
    let o = run(&full, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("6 computed"));
    // a re-run skips every finished point
    let o = run(&full, &[]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("6 already done, 0 computed"));
    // two shards merged give the same rows as the full run
    let (a, b, merged) = (tmp("sweep-a"), tmp("sweep-b"), tmp("sweep-merged"));
    assert!(run(&a, &["--shard", "0/2"]).status.success());
    assert!(run(&b, &["--shard", "1/2"]).status.success());
    nanopush_ok(&["sweep", "merge", s(&a), s(&b), "--out", s(&merged)]);
    let sorted = |p: &Path| {
        let text = std::fs::read_to_string(p.join("results.csv")).unwrap();
        let mut rows: Vec<String> = text.lines().skip(1).map(String::from).collect();
        rows.sort();
        rows
    };
    assert_eq!(sorted(&full), sorted(&merged));
    // an empty range is a clear error naming the argument
    let o = nanopush(&[
        "sweep",
        "--param",
        "cantilever.tilt_deg=0:20:0",
        "--out",
        s(&tmp("sweep-empty")),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("cantilever.tilt_deg") && !err.contains("panicked"),
        "{err}"
    );
    // an unknown key fails before any point runs
    let o = nanopush(&[
        "sweep",
        "--param",
        "cantilever.tilt=0:20:3",
        "--out",
        s(&tmp("sweep-bad")),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cantilever.tilt"));
}
