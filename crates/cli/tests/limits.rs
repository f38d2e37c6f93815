//! Counts a user types are bounded before any work starts: a huge Monte Carlo, sweep grid or
//! dataset is refused at once, within a memory cap far below what the request would need, with
//! the limit and its reason named.

mod common;

use std::process::Command;

/// Runs `nanopush args` under a 1 GiB address-space cap (`ulimit -v`) and a 60 s time limit.
fn capped(args: &[&str]) -> std::process::Output {
    let bin = env!("CARGO_BIN_EXE_nanopush");
    let quoted: Vec<String> = args.iter().map(|a| format!("'{a}'")).collect();
    Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v 1048576; exec timeout 60 '{bin}' {}",
            quoted.join(" ")
        ))
        .output()
        .expect("sh runs")
}

#[test]
fn huge_counts_fail_fast_within_a_memory_cap() {
    let dir = std::env::temp_dir().join(format!("nanopush-limits-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let (trials, sweep, dataset) = (out("trials"), out("sweep"), out("dataset"));
    for args in [
        vec![
            "push",
            "--particle",
            "0",
            "--target",
            "1.25e-6,2.12e-6",
            "--trials",
            "4294967295",
            "--out",
            &trials,
        ],
        vec![
            "sweep",
            "--param",
            "particle.radius=1e-7:2e-7:4000000000",
            "--out",
            &sweep,
        ],
        vec!["dataset", "--n", "100000000", "--out", &dataset, "--quiet"],
    ] {
        let o = capped(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("at most 10000000") && !err.contains("panicked"),
            "{args:?}: {err}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
