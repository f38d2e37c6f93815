//! The sweep runner through its public boundary: files written, resume, interruption, merge,
//! and errors on bad input files.

use nanopush_sweep::{
    Grid, GridPoint, Shard, SweepError, SweepSpec, merge, point_seed, read_results, run_sweep,
    run_sweep_until,
};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

const SEED: u64 = 42;

/// 3 × 4 = 12 points: `a_m` in {1, 2, 3}, `b_n` in {0, 10, 20, 30}.
fn spec(shard: Option<Shard>) -> SweepSpec {
    SweepSpec {
        grid: Grid::new(vec![
            "a_m=1:3:3".parse().unwrap(),
            "b_n=0,10,20,30".parse().unwrap(),
        ])
        .unwrap(),
        shard,
        outputs: vec!["sum_m".into(), "noise_n".into()],
        fingerprint: "scenario-hash-1".into(),
    }
}

/// Deterministic model: `sum = a + b`, `noise` from the point's seed; index 7 fails with a
/// message that needs CSV quoting.
fn model(p: &GridPoint) -> Result<Vec<f64>, String> {
    if p.index == 7 {
        return Err("solver diverged, \"step\" too small".into());
    }
    let noise = (point_seed(SEED, p.index) >> 11) as f64 / (1u64 << 53) as f64;
    Ok(vec![p.values[0].1 + p.values[1].1, noise])
}

fn counted<'a>(
    calls: &'a AtomicUsize,
) -> impl Fn(&GridPoint) -> Result<Vec<f64>, String> + Sync + 'a {
    move |p| {
        calls.fetch_add(1, Ordering::SeqCst);
        model(p)
    }
}

fn csv_lines(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("results.csv"))
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect()
}

#[test]
fn run_writes_every_row_and_a_second_run_skips_them_all() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("out");
    let calls = AtomicUsize::new(0);
    let report = run_sweep(&spec(None), &dir, false, counted(&calls)).unwrap();
    assert_eq!(
        (report.total, report.skipped, report.done, report.failed),
        (12, 0, 12, 1)
    );
    assert!(!report.interrupted);
    assert_eq!(calls.load(Ordering::SeqCst), 12);

    let lines = csv_lines(&dir);
    assert_eq!(lines[0], "index,a_m,b_n,sum_m,noise_n,status");
    assert_eq!(lines.len(), 13);
    let mut rows = read_results(&dir.join("results.csv")).unwrap();
    rows.sort_by_key(|r| r.index);
    assert_eq!(
        rows.iter().map(|r| r.index).collect::<Vec<_>>(),
        (0..12).collect::<Vec<_>>()
    );
    // Index 6 is (a = 2, b = 20): first parameter slowest.
    assert_eq!(rows[6].params, vec![2.0, 20.0]);
    assert_eq!(rows[6].outputs[0], 22.0);
    assert_eq!(rows[6].status, "ok");
    assert_eq!(rows[7].status, "solver diverged, \"step\" too small");
    assert!(rows[7].outputs.iter().all(|v| v.is_nan()));
    assert!(
        lines
            .iter()
            .any(|l| l.ends_with(",,,\"solver diverged, \"\"step\"\" too small\""))
    );

    let again = run_sweep(&spec(None), &dir, false, counted(&calls)).unwrap();
    assert_eq!((again.skipped, again.done), (12, 0));
    assert_eq!(calls.load(Ordering::SeqCst), 12, "nothing recomputed");
    assert_eq!(csv_lines(&dir).len(), 13);
}

#[test]
fn a_partial_run_resumes_without_recomputing() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("out");
    let calls = AtomicUsize::new(0);
    let part = run_sweep(
        &spec(Some("1/3".parse().unwrap())),
        &dir,
        false,
        counted(&calls),
    )
    .unwrap();
    assert_eq!((part.total, part.done), (4, 4));
    let full = run_sweep(&spec(None), &dir, false, counted(&calls)).unwrap();
    assert_eq!((full.total, full.skipped, full.done), (12, 4, 8));
    assert_eq!(calls.load(Ordering::SeqCst), 12);
    let mut idx: Vec<usize> = read_results(&dir)
        .unwrap()
        .iter()
        .map(|r| r.index)
        .collect();
    idx.sort_unstable();
    assert_eq!(idx, (0..12).collect::<Vec<_>>());
}

#[test]
fn an_interrupted_run_finishes_in_flight_points_and_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("out");
    let calls = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let report = run_sweep_until(&spec(None), &dir, false, &stop, |p| {
        if calls.fetch_add(1, Ordering::SeqCst) + 1 >= 3 {
            stop.store(true, Ordering::SeqCst);
        }
        model(p)
    })
    .unwrap();
    assert!(report.interrupted);
    let first = calls.load(Ordering::SeqCst);
    assert!((3..12).contains(&first), "{first} calls");
    assert_eq!(report.done, first, "every started point is written");
    assert_eq!(csv_lines(&dir).len(), 1 + first);

    let rest = run_sweep(&spec(None), &dir, false, counted(&calls)).unwrap();
    assert!(!rest.interrupted);
    assert_eq!((rest.skipped, rest.done), (first, 12 - first));
    assert_eq!(calls.load(Ordering::SeqCst), 12);
}

#[test]
fn a_row_cut_off_by_a_kill_is_recomputed() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("out");
    run_sweep(&spec(None), &dir, false, model).unwrap();
    let path = dir.join("results.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, &text[..text.len() - 5]).unwrap();
    let calls = AtomicUsize::new(0);
    let report = run_sweep(&spec(None), &dir, false, counted(&calls)).unwrap();
    assert_eq!((report.skipped, report.done), (11, 1));
    assert_eq!(read_results(&dir).unwrap().len(), 12);
    // Killed while writing the header: nothing to keep, everything is computed.
    std::fs::write(&path, "index,a_m,b").unwrap();
    let report = run_sweep(&spec(None), &dir, false, model).unwrap();
    assert_eq!((report.skipped, report.done), (0, 12));
    assert_eq!(csv_lines(&dir)[0], "index,a_m,b_n,sum_m,noise_n,status");
}

#[test]
fn a_changed_scenario_or_grid_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("out");
    run_sweep(&spec(None), &dir, false, model).unwrap();
    let changed = SweepSpec {
        fingerprint: "scenario-hash-2".into(),
        ..spec(None)
    };
    let calls = AtomicUsize::new(0);
    let err = run_sweep(&changed, &dir, false, counted(&calls)).unwrap_err();
    let m = err.to_string();
    assert!(matches!(err, SweepError::Mismatch { .. }), "{m}");
    assert!(
        m.contains("`scenario-hash-1` there") && m.contains("`scenario-hash-2` now"),
        "{m}"
    );
    assert!(m.contains("new --out"), "{m}");
    let regrid = SweepSpec {
        grid: Grid::new(vec![
            "a_m=1:3:5".parse().unwrap(),
            "b_n=0,10,20,30".parse().unwrap(),
        ])
        .unwrap(),
        ..spec(None)
    };
    let m = run_sweep(&regrid, &dir, false, counted(&calls))
        .unwrap_err()
        .to_string();
    assert!(m.contains("`a_m` takes 1:3:3 there, 1:3:5 now"), "{m}");
    assert_eq!(calls.load(Ordering::SeqCst), 0);
}

fn shards(tmp: &Path) -> Vec<PathBuf> {
    (0..3)
        .map(|i| {
            let dir = tmp.join(format!("shard{i}"));
            let shard = Shard { index: i, count: 3 };
            run_sweep(&spec(Some(shard)), &dir, false, model).unwrap();
            dir
        })
        .collect()
}

#[test]
fn merged_shards_equal_the_unsharded_run_byte_for_byte() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    run_sweep(&spec(None), &whole, false, model).unwrap();
    let dirs = shards(tmp.path());
    let merged = tmp.path().join("merged");
    let report = merge(&dirs, &merged).unwrap();
    assert_eq!((report.total, report.rows, report.missing), (12, 12, 0));

    let mut lines = csv_lines(&whole);
    let header = lines.remove(0);
    lines.sort_by_key(|l| l.split(',').next().unwrap().parse::<usize>().unwrap());
    let expected = format!("{header}\n{}\n", lines.join("\n"));
    let got = std::fs::read_to_string(merged.join("results.csv")).unwrap();
    assert_eq!(got, expected);
    assert_eq!(
        std::fs::read(merged.join("sweep.json")).unwrap(),
        std::fs::read(whole.join("sweep.json")).unwrap()
    );
}

#[test]
fn merge_reports_missing_points_and_accepts_identical_duplicates() {
    let tmp = tempfile::tempdir().unwrap();
    let dirs = shards(tmp.path());
    let out = tmp.path().join("merged");
    let report = merge(&[dirs[0].clone(), dirs[1].clone()], &out).unwrap();
    assert_eq!((report.rows, report.missing), (8, 4));
    assert_eq!(report.first_missing, vec![2, 5, 8, 11]);
    let again = tmp.path().join("merged-again");
    let report = merge(&[dirs[0].clone(), out.clone(), dirs[2].clone()], &again).unwrap();
    assert_eq!((report.rows, report.duplicates, report.missing), (12, 4, 0));
    // the output is never one of the inputs, and a foreign non-empty folder is refused
    let err = merge(&[dirs[0].clone(), out.clone()], &out).unwrap_err();
    assert!(matches!(err, SweepError::OutputIsInput { .. }), "{err}");
    let foreign = tmp.path().join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("notes.txt"), "mine").unwrap();
    let err = merge(&[dirs[0].clone()], &foreign).unwrap_err();
    assert!(matches!(err, SweepError::OutputNotEmpty { .. }), "{err}");
    assert_eq!(
        std::fs::read_to_string(foreign.join("notes.txt")).unwrap(),
        "mine"
    );
    // an earlier merge of the same sweep may be merged over
    merge(&[dirs[1].clone(), dirs[2].clone()], &again).unwrap();
}

#[test]
fn conflicting_rows_and_foreign_sweeps_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let dirs = shards(tmp.path());
    let copy = tmp.path().join("copy");
    std::fs::create_dir_all(&copy).unwrap();
    std::fs::copy(dirs[0].join("sweep.json"), copy.join("sweep.json")).unwrap();
    let text = std::fs::read_to_string(dirs[0].join("results.csv")).unwrap();
    // Index 3 is (a = 1, b = 30): sum 31, changed to 32.
    let edited: Vec<String> = text
        .lines()
        .map(|l| {
            if l.starts_with("3,") {
                l.replacen(",31,", ",32,", 1)
            } else {
                l.to_string()
            }
        })
        .collect();
    assert_ne!(edited.join("\n") + "\n", text);
    std::fs::write(copy.join("results.csv"), edited.join("\n") + "\n").unwrap();
    let out = tmp.path().join("merged");
    let err = merge(&[dirs[0].clone(), copy], &out).unwrap_err();
    assert!(
        matches!(err, SweepError::Conflict { index: 3, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("index 3"));

    let other = tmp.path().join("other");
    let foreign = SweepSpec {
        outputs: vec!["sum_m".into(), "other_n".into()],
        ..spec(Some(Shard { index: 1, count: 3 }))
    };
    run_sweep(&foreign, &other, false, model).unwrap();
    let m = merge(&[dirs[0].clone(), other], &out)
        .unwrap_err()
        .to_string();
    assert!(m.contains("outputs [sum_m, other_n] in `"), "{m}");
    assert!(m.contains("one sweep"), "{m}");
    assert!(matches!(merge(&[], &out), Err(SweepError::NothingToMerge)));
}

#[test]
fn a_corrupt_results_file_names_the_line_and_column() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("out");
    run_sweep(&spec(None), &dir, false, model).unwrap();
    let path = dir.join("results.csv");
    let mut lines = csv_lines(&dir);
    let good = lines.clone();
    let mut cells: Vec<String> = lines[3].split(',').map(str::to_string).collect();
    cells[4] = "abc".into();
    lines[3] = cells.join(",");
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    let m = read_results(&path).unwrap_err().to_string();
    assert!(
        m.contains("line 4, column `noise_n`: `abc` is not a number"),
        "{m}"
    );
    // Resume refuses it the same way rather than skipping or recomputing silently.
    let m = run_sweep(&spec(None), &dir, false, model)
        .unwrap_err()
        .to_string();
    assert!(m.contains("line 4"), "{m}");

    let mut short = good.clone();
    short[5] = "5,2,10".into();
    std::fs::write(&path, short.join("\n") + "\n").unwrap();
    let m = read_results(&path).unwrap_err().to_string();
    assert!(m.contains("line 6: 3 fields, expected 6"), "{m}");

    let mut off_grid = good;
    off_grid[2] = off_grid[2].replacen(',', ",9.5e3,", 1);
    let mut cells: Vec<&str> = off_grid[2].split(',').collect();
    cells.remove(2);
    off_grid[2] = cells.join(",");
    std::fs::write(&path, off_grid.join("\n") + "\n").unwrap();
    let m = read_results(&path).unwrap_err().to_string();
    assert!(
        m.contains("line 3, column `a_m`: 9.5e3 is not the grid value"),
        "{m}"
    );
}

#[test]
fn errors_panics_and_wrong_output_counts_mark_points_failed() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("out");
    let report = run_sweep(&spec(None), &dir, false, |p| match p.index {
        2 => Err("no contact".into()),
        4 => Ok(vec![1.0]),
        9 => panic!("boom at {}", p.index),
        _ => Ok(vec![1.0, 2.0]),
    })
    .unwrap();
    assert_eq!((report.done, report.failed), (12, 3));
    let mut rows = read_results(&dir).unwrap();
    rows.sort_by_key(|r| r.index);
    assert_eq!(rows[2].status, "no contact");
    assert_eq!(rows[4].status, "expected 2 outputs (sum_m, noise_n), got 1");
    assert_eq!(rows[9].status, "panicked: boom at 9");
    assert_eq!(rows.iter().filter(|r| r.is_ok()).count(), 9);
}
