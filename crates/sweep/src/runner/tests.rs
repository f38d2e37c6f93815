use super::*;
use std::sync::Barrier;
use std::time::{Duration, Instant};

/// A row with an optional value: `square = index²` (exact in f64 for these indices), `None`
/// for a failed item.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
struct Row {
    index: u64,
    square: Option<f64>,
    status: String,
}

fn header() -> Vec<String> {
    ["index", "square", "status"].map(String::from).to_vec()
}

fn spec(n: u64) -> TextSpec {
    TextSpec::new(
        "spec.txt",
        vec![
            ("seed".into(), "7".into()),
            ("trials".into(), n.to_string()),
            (
                "scenario".into(),
                "[particle]\nradius = 1e-7\n\n[friction]\nmu = 0.3\n".into(),
            ),
        ],
    )
}

fn ok(index: u64) -> Row {
    Row {
        index,
        square: Some((index * index) as f64),
        status: "ok".into(),
    }
}

fn failed(index: u64, message: String) -> Row {
    Row {
        index,
        square: None,
        status: message,
    }
}

fn never() -> AtomicBool {
    AtomicBool::new(false)
}

fn sorted(mut rows: Vec<Row>) -> Vec<Row> {
    rows.sort_by_key(|r| r.index);
    rows
}

fn options(stop: &AtomicBool) -> RunOptions<'_> {
    RunOptions {
        progress: false,
        stop: Stop::Flag(stop),
    }
}

/// A folder in `tmp` holding a finished run of items `0..done` under `spec(of)`.
fn completed(tmp: &std::path::Path, done: u64, of: u64) {
    let stop = never();
    let mut run = RunDir::<Row>::open(tmp, "rows.csv", header(), &spec(of)).unwrap();
    run.run(&Indices::all(done).unwrap(), &options(&stop), ok, failed)
        .unwrap();
}

#[test]
fn a_run_writes_every_row_once_and_a_rerun_skips_them() {
    let tmp = tempfile::tempdir().unwrap();
    let stop = never();
    let calls = AtomicU64::new(0);
    let job = |i| {
        calls.fetch_add(1, Ordering::SeqCst);
        ok(i)
    };
    let mut run = RunDir::<Row>::open(tmp.path(), "rows.csv", header(), &spec(10)).unwrap();
    let report = run
        .run(&Indices::all(10).unwrap(), &options(&stop), job, failed)
        .unwrap();
    assert_eq!(
        report,
        RunReport {
            total: 10,
            skipped: 0,
            done: 10,
            interrupted: false
        }
    );
    assert_eq!(
        sorted(run.rows().unwrap()),
        (0..10).map(ok).collect::<Vec<_>>()
    );
    drop(run);
    let text = std::fs::read_to_string(tmp.path().join("rows.csv")).unwrap();
    assert!(text.starts_with("index,square,status\n"), "{text}");
    assert!(text.contains("\n3,9.0,ok\n"), "{text}");
    assert_eq!(
        std::fs::read_to_string(tmp.path().join("spec.txt")).unwrap(),
        "seed: 7\ntrials: 10\nscenario:\n[particle]\nradius = 1e-7\n\n[friction]\nmu = 0.3\n\n"
    );
    assert!(!tmp.path().join(LOCK_FILE_NAME).exists(), "lock released");

    let mut again = RunDir::<Row>::open(tmp.path(), "rows.csv", header(), &spec(10)).unwrap();
    let report = again
        .run(&Indices::all(10).unwrap(), &options(&stop), job, failed)
        .unwrap();
    assert_eq!((report.skipped, report.done), (10, 0));
    assert_eq!(calls.load(Ordering::SeqCst), 10, "nothing recomputed");
}

use crate::lock::LOCK_FILE as LOCK_FILE_NAME;

#[test]
fn a_run_killed_mid_row_resumes_dropping_the_torn_line() {
    let tmp = tempfile::tempdir().unwrap();
    completed(tmp.path(), 4, 6);
    let stop = never();
    // a kill while writing index 4's row leaves a line without its newline
    let path = tmp.path().join("rows.csv");
    let mut text = std::fs::read_to_string(&path).unwrap();
    text.push_str("4,16.");
    std::fs::write(&path, &text).unwrap();

    let calls = AtomicU64::new(0);
    let mut run = RunDir::<Row>::open(tmp.path(), "rows.csv", header(), &spec(6)).unwrap();
    let report = run
        .run(
            &Indices::all(6).unwrap(),
            &options(&stop),
            |i| {
                calls.fetch_add(1, Ordering::SeqCst);
                ok(i)
            },
            failed,
        )
        .unwrap();
    assert_eq!((report.total, report.skipped, report.done), (6, 4, 2));
    assert_eq!(calls.load(Ordering::SeqCst), 2, "only 4 and 5 computed");
    assert_eq!(
        sorted(run.rows().unwrap()),
        (0..6).map(ok).collect::<Vec<_>>()
    );
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(
        !text.contains("4,16.\n") && !text.contains("16.4"),
        "{text}"
    );
}

#[test]
fn the_stop_flag_finishes_started_items_and_a_rerun_completes() {
    let tmp = tempfile::tempdir().unwrap();
    let stop = never();
    let calls = AtomicU64::new(0);
    let mut run = RunDir::<Row>::open(tmp.path(), "rows.csv", header(), &spec(50)).unwrap();
    let report = run
        .run(
            &Indices::all(50).unwrap(),
            &options(&stop),
            |i| {
                if calls.fetch_add(1, Ordering::SeqCst) + 1 >= 5 {
                    stop.store(true, Ordering::SeqCst);
                }
                ok(i)
            },
            failed,
        )
        .unwrap();
    let first = calls.load(Ordering::SeqCst);
    assert!(report.interrupted);
    assert!((5..50).contains(&first), "{first} calls");
    assert_eq!(report.done, first, "every started item is written");
    assert_eq!(run.rows().unwrap().len() as u64, first);

    stop.store(false, Ordering::SeqCst);
    let report = run
        .run(&Indices::all(50).unwrap(), &options(&stop), ok, failed)
        .unwrap();
    assert!(!report.interrupted);
    assert_eq!((report.skipped, report.done), (first, 50 - first));
    assert_eq!(
        sorted(run.rows().unwrap()),
        (0..50).map(ok).collect::<Vec<_>>()
    );
}

#[test]
fn a_panicking_item_becomes_its_failure_row() {
    let tmp = tempfile::tempdir().unwrap();
    let stop = never();
    let mut run = RunDir::<Row>::open(tmp.path(), "rows.csv", header(), &spec(5)).unwrap();
    let report = run
        .run(
            &Indices::all(5).unwrap(),
            &options(&stop),
            |i| {
                assert!(i != 3, "solver blew up at {i}");
                ok(i)
            },
            failed,
        )
        .unwrap();
    assert_eq!((report.done, report.interrupted), (5, false));
    let rows = sorted(run.rows().unwrap());
    assert_eq!(rows[3].status, "panicked: solver blew up at 3");
    assert_eq!(rows[3].square, None, "the empty cell reads back as missing");
    assert_eq!(rows[4], ok(4));
    let text = std::fs::read_to_string(run.table_path()).unwrap();
    assert!(
        text.contains("\n3,,panicked: solver blew up at 3\n"),
        "{text}"
    );
}

#[test]
fn two_writers_at_once_into_one_folder_one_refuses_and_no_row_is_duplicated() {
    let tmp = tempfile::tempdir().unwrap();
    let stop = never();
    let barrier = Barrier::new(2);
    let writer = || {
        barrier.wait();
        let mut run = RunDir::<Row>::open(tmp.path(), "rows.csv", header(), &spec(40))?;
        // hold the folder a while so the other writer meets the lock
        run.run(
            &Indices::all(40).unwrap(),
            &options(&stop),
            |i| {
                std::thread::sleep(Duration::from_millis(2));
                ok(i)
            },
            failed,
        )
    };
    let (a, b) = std::thread::scope(|s| {
        let a = s.spawn(writer);
        let b = s.spawn(writer);
        (a.join().unwrap(), b.join().unwrap())
    });
    let (winner, loser) = match (a, b) {
        (Ok(r), Err(e)) | (Err(e), Ok(r)) => (r, e),
        other => panic!("expected exactly one writer to refuse: {other:?}"),
    };
    assert_eq!(winner.done, 40);
    let m = loser.to_string();
    assert!(
        matches!(loser, SweepError::Locked { pid: Some(p), .. } if p == std::process::id()),
        "{m}"
    );
    assert!(
        m.contains(&format!("in use by process {}", std::process::id())),
        "{m}"
    );
    let rows = read_rows::<Row>(&tmp.path().join("rows.csv"), &header()).unwrap();
    assert_eq!(rows.len(), 40, "no row duplicated");
    assert_eq!(sorted(rows), (0..40).map(ok).collect::<Vec<_>>());
}

#[test]
fn a_resume_with_another_spec_is_refused_naming_the_difference() {
    let tmp = tempfile::tempdir().unwrap();
    completed(tmp.path(), 3, 3);
    let m = RunDir::<Row>::open(tmp.path(), "rows.csv", header(), &spec(4))
        .unwrap_err()
        .to_string();
    assert!(m.contains("trials `3` there, `4` now"), "{m}");
    assert!(m.contains("new --out"), "{m}");

    let mut changed = spec(3);
    changed.entries[2].1 = "[particle]\nradius = 1e-7\n\n[friction]\nmu = 0.4\n".into();
    let m = RunDir::<Row>::open(tmp.path(), "rows.csv", header(), &changed)
        .unwrap_err()
        .to_string();
    assert!(
        m.contains("scenario [friction]: line `mu = 0.3` there, `mu = 0.4` now"),
        "{m}"
    );
    // the refused runs left the folder as it was
    assert_eq!(
        read_rows::<Row>(&tmp.path().join("rows.csv"), &header())
            .unwrap()
            .len(),
        3
    );
    std::fs::remove_file(tmp.path().join("spec.txt")).unwrap();
    let m = RunDir::<Row>::open(tmp.path(), "rows.csv", header(), &spec(3))
        .unwrap_err()
        .to_string();
    assert!(m.contains("`rows.csv` without `spec.txt`"), "{m}");
}

#[test]
fn a_huge_count_is_refused_at_once_without_allocating() {
    let t0 = Instant::now();
    let err = Indices::all(u64::MAX).unwrap_err();
    assert!(t0.elapsed() < Duration::from_millis(50));
    let m = err.to_string();
    assert!(
        m.contains(&u64::MAX.to_string()) && m.contains("at most 10000000"),
        "{m}"
    );
    assert!(m.contains("in memory"), "{m}: says why");
    assert!(Indices::all(MAX_WORK_ITEMS).is_ok());
    assert!(Indices::all(MAX_WORK_ITEMS + 1).is_err());
}

#[test]
fn strided_indices_are_a_shard() {
    let w = Indices::strided(1, NonZeroU64::new(3).unwrap(), 10).unwrap();
    assert_eq!(w.iter().collect::<Vec<_>>(), vec![1, 4, 7]);
    assert_eq!(w.len(), 3);
    assert!(w.contains(7) && !w.contains(10) && !w.contains(2) && !w.contains(0));
    assert!(Indices::all(0).unwrap().is_empty());
    let past = Indices::strided(12, NonZeroU64::new(3).unwrap(), 10).unwrap();
    assert_eq!((past.len(), past.iter().count()), (0, 0));
}

#[test]
fn a_bad_row_in_the_table_is_an_error_naming_the_line_and_column() {
    let tmp = tempfile::tempdir().unwrap();
    completed(tmp.path(), 3, 3);
    let path = tmp.path().join("rows.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, text.replacen(",4.0,", ",four,", 1)).unwrap();
    let m = RunDir::<Row>::open(tmp.path(), "rows.csv", header(), &spec(3))
        .unwrap_err()
        .to_string();
    assert!(m.contains("column `square`"), "{m}");
    assert!(m.contains("rows.csv` line "), "{m}");
}
