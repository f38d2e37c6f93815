//! The task over the Nanonis TCP interface against the simulated Nanonis: the same outcome
//! and errors as the in-process simulated AFM on the same scenario and seed, a clear
//! `connection lost` with the session kept when the server goes away mid-task, and the
//! vendor's own Python client (`nanonis_spm`) reading what the simulated AFM's ground truth
//! says.

use nanopush_controller::task::ParticleSelector;
use nanopush_jobs::nanonis;
use nanopush_physics::params::{Setup, Strategy};
use nanopush_simafm::harness::{SimSession, TaskSpec, run_simulated_task};
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;

fn setup() -> Setup {
    // frames of 48 pixels: the Nanonis scan module coerces pixels to multiples of 16
    nanopush_scenario::ScenarioBuilder::new()
        .set("controller.image_pixels=48")
        .unwrap()
        .build()
        .unwrap()
}

fn spec() -> TaskSpec {
    TaskSpec {
        particle: ParticleSelector::Position([1.25e-6, 1.25e-6]),
        target: [1.25e-6, 2.12e-6],
        strategy: Strategy::Height,
    }
}

/// Serves the simulated Nanonis while `body` runs with its URL; returns the session.
fn with_sim<T>(
    setup: &Setup,
    seed: u64,
    body: impl FnOnce(String, &AtomicBool) -> T,
) -> (SimSession, T) {
    let stop = AtomicBool::new(false);
    let (tx, rx) = mpsc::channel::<SocketAddr>();
    std::thread::scope(|s| {
        let server = s.spawn(|| {
            nanonis::serve_simulated(setup, seed, "127.0.0.1:0".parse().unwrap(), &stop, |a| {
                tx.send(a).unwrap();
            })
        });
        /// Stops the server also when the test body panics.
        struct StopOnDrop<'a>(&'a AtomicBool);
        impl Drop for StopOnDrop<'_> {
            fn drop(&mut self) {
                self.0.store(true, Ordering::Relaxed);
            }
        }
        let guard = StopOnDrop(&stop);
        let addr = rx.recv().expect("the server starts");
        let out = body(format!("nanonis://{addr}"), &stop);
        drop(guard);
        (server.join().unwrap().expect("served"), out)
    })
}

#[test]
fn the_task_over_tcp_ends_as_in_process() {
    let setup = setup();
    let seed = setup.simulation.seed;
    let local = run_simulated_task(&setup, &spec(), seed).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let config = nanonis::driver_config(&setup, None).unwrap();
    let (session, wire) = with_sim(&setup, seed, |url, _| {
        nanonis::run(&setup, &spec(), &url, config, dir.path(), false).unwrap()
    });
    let (a, b) = (&local.report, &wire.task.report);
    assert!(a.success, "in process: {:?}", a.outcome);
    assert_eq!(a.outcome, b.outcome);
    // the wire rounds the acquisition period to f32 (1 ms becomes 1.00000005 ms), and z and
    // frames too, so the served AFM's servo ticks and noise draws fall differently from the
    // in-process ones: two realisations of the same task, which may retry differently and
    // must each end inside the task's own tolerances
    let tolerance = setup.controller.success_tolerance;
    for (name, r) in [("in process", a), ("over TCP", b)] {
        assert!(
            r.final_error_m <= tolerance,
            "{name}: image error {} m",
            r.final_error_m
        );
        assert!(r.max_normal_force_n <= setup.controller.max_force);
    }
    // the truth of the served AFM: the particle at the target within the tolerance
    let i = local.particle.expect("a pushed particle");
    let p = session.afm().sample().particles[i].position;
    let drift = session.afm().drift();
    let true_error = (p[0] - drift[0] - 1.25e-6).hypot(p[1] - drift[1] - 2.12e-6);
    assert!(true_error < setup.controller.success_tolerance);
    assert!(dir.path().join("session.jsonl").exists() && dir.path().join("report.json").exists());
    eprintln!(
        "over TCP: {} trait calls, instrument time {:.1} s, wall {:.2} s ({:.0} µs per call)",
        wire.calls,
        b.instrument_time_s,
        wire.wall_s,
        wire.wall_s / wire.calls as f64 * 1e6
    );
}

#[test]
fn a_server_gone_mid_task_is_a_clear_connection_lost_with_the_session_kept() {
    let setup = setup();
    let dir = tempfile::tempdir().unwrap();
    let config = nanonis::driver_config(&setup, None).unwrap();
    let (_, result) = with_sim(&setup, 3, |url, stop| {
        std::thread::scope(|s| {
            let task = s.spawn(|| nanonis::run(&setup, &spec(), &url, config, dir.path(), false));
            // the task takes seconds of wall time; stop the server well inside it
            std::thread::sleep(std::time::Duration::from_millis(1500));
            stop.store(true, Ordering::Relaxed);
            task.join().unwrap()
        })
    });
    let err = match result {
        Ok(_) => panic!("the task finished although the server went away"),
        Err(e) => format!("{e:#}"),
    };
    assert!(err.contains("connection lost"), "{err}");
    assert!(err.contains("session up to there"), "{err}");
    let text = std::fs::read_to_string(dir.path().join("session.jsonl")).unwrap();
    let session = nanopush_instrument::Session::from_jsonl(&text).unwrap();
    assert!(session.steps.len() > 100, "{} steps", session.steps.len());
    let last = session.steps.last().unwrap();
    assert!(
        last.result.is_err(),
        "the last step is the failure: {last:?}"
    );
}

#[test]
fn the_vendors_python_client_reads_the_simulated_afm() {
    if !nanopush_testkit::python_modules(&["nanonis_spm", "numpy"]) {
        return;
    }
    let setup = setup();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/nanonis_client.py");
    // near the start (a quarter of the field), away from the particle
    let f = setup.sample.field_size;
    let (x, y) = (0.25 * f[0] + 0.2e-6, 0.25 * f[1] + 0.3e-6);
    let (session, out) = with_sim(&setup, 5, |url, _| {
        let addr = url.trim_start_matches("nanonis://");
        let (host, port) = addr.rsplit_once(':').unwrap();
        let out = std::process::Command::new("python3")
            .args([script, host, port, &x.to_string(), &y.to_string()])
            .output()
            .expect("python3 runs");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        // the vendor's client prints each error reply it gets; the JSON is the last line
        let stdout = String::from_utf8_lossy(&out.stdout);
        let last = stdout.lines().last().unwrap_or_default();
        serde_json::from_str::<serde_json::Value>(last).expect("JSON")
    });
    let afm = session.afm();
    let num = |v: &serde_json::Value| v.as_f64().unwrap();
    assert_eq!(out["names"][32], "Z (m)");
    // positions: the commanded x–y within the server's arrival tolerance of a waited move
    // (two sensor counts) and one count of quantisation; z as the start (z0 + 5 µm)
    let q = 3.0 * setup.stage.resolution.max(1e-9);
    let xy = &out["xy"];
    assert!(
        (num(&xy[0]) - x).abs() <= q && (num(&xy[1]) - y).abs() <= q,
        "{xy}"
    );
    let z_start = setup.sample.stage_height + 5e-6;
    let qz = setup.stage.z_resolution.max(1e-9);
    assert!(
        (num(&out["z"]) - z_start).abs() <= qz + z_start * 1e-7,
        "{}",
        out["z"]
    );
    // the signals agree with the dedicated reads and with the truth: the lever's force
    // (deflection × 100 nN/V) is the truth's noise-free force (noise 0 in the scenario)
    let vals = &out["vals"];
    assert!((num(&vals[3]) - num(&out["z"])).abs() < 1e-12);
    assert!((num(&vals[3]) - num(&out["val_z"])).abs() < 1e-12);
    let force = num(&vals[0]) * nanopush_nanonis::signals::DEFAULT_FORCE_N_PER_VOLT;
    let truth = afm.truth().last().unwrap();
    assert!(
        (force - truth.force).abs() <= 1e-12 + truth.force.abs() * 1e-6,
        "{force} vs {}",
        truth.force
    );
    // the Z controller: its set-point is the scenario's A_sp; another is refused with the
    // error footer; z set-points are refused while it is on
    let a_sp = nanonis::simulated_setpoint_m(&setup);
    assert!((num(&out["setpoint"]) - a_sp).abs() <= a_sp * 1e-6);
    assert!(
        out["setpoint_refusal"]
            .as_str()
            .unwrap()
            .contains("set-point")
    );
    assert_eq!(out["zpos_refusal_off"], "");
    assert_eq!(out["on"], 1);
    assert!(
        out["zpos_refusal_on"]
            .as_str()
            .unwrap()
            .contains("Z controller is on")
    );
    assert!(
        out["unknown"]
            .as_str()
            .unwrap()
            .contains("unknown command `Foo.Bar`")
    );
    // the frame: 8 lines of 32 pixels of the Z channel (a local scan of a few lines), pixel
    // for pixel the simulated image (the mean of its trace and retrace, as the instrument
    // delivers it) through f32, over the asked 1 µm × 0.25 µm
    assert_eq!(out["timed_out"], 0);
    let frame = &out["frame"];
    assert_eq!(frame["name"], "Z (m)");
    assert_eq!(
        (frame["rows"].as_i64(), frame["cols"].as_i64()),
        (Some(8), Some(32))
    );
    let scan = afm.scans().last().expect("a scan");
    assert_eq!((scan.trace.xres, scan.trace.yres), (32, 8));
    assert!((scan.trace.xreal - 1e-6).abs() < 1e-12 && (scan.trace.yreal - 0.25e-6).abs() < 1e-12);
    for i in 0..8 {
        for j in 0..32 {
            let want = 0.5 * (scan.trace.data[i * 32 + j] + scan.retrace.data[i * 32 + j]);
            let got = num(&frame["data"][i][j]);
            assert!(
                (got - want).abs() <= want.abs() * 1e-7,
                "pixel ({i}, {j}): {got} vs {want}"
            );
        }
    }
}

#[test]
fn the_documented_driver_configuration_reads() {
    let doc = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../docs/NANONIS.md"
    ))
    .unwrap();
    let block = doc
        .split("```toml\n")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .expect("a TOML block in docs/NANONIS.md");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("lab.toml");
    std::fs::write(&path, block).unwrap();
    let c = nanonis::driver_config(&setup(), Some(&path)).unwrap();
    assert_eq!(c.force_n_per_unit, 1e-7);
    assert_eq!(c.position_signals, [30, 31, 32]);
    assert_eq!(c.capabilities.lever_stiffness, 16.9);
    // an unknown key is refused by name
    std::fs::write(&path, format!("force_gain = 2\n{block}")).unwrap();
    let err = format!(
        "{:#}",
        nanonis::driver_config(&setup(), Some(&path)).unwrap_err()
    );
    assert!(err.contains("force_gain"), "{err}");
}

/// An assembly over TCP: the driver builds a two-target pattern on the served instrument's
/// own random layout, scores it on a final local scan of each target, and the served instrument's ground
/// truth (which the driver never sees) puts a particle on each target.
#[test]
fn an_assembly_over_tcp_fills_its_targets_on_the_served_instrument() {
    use nanopush_jobs::assemble;
    // frames of multiples of 16 pixels (the Nanonis scan module's rule)
    let setup = nanopush_scenario::ScenarioBuilder::new()
        .set("controller.image_pixels=48")
        .unwrap()
        .set("assembly.overview_pixels=176")
        .unwrap()
        .set("assembly.reference_scan_pixels=32")
        .unwrap()
        .build()
        .unwrap();
    let targets = assemble::targets(&setup, "grid:1x2").unwrap();
    let field = assemble::layout(&setup, &targets, 7).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let config = nanonis::driver_config(&field, None).unwrap();
    let opts = assemble::AssembleOptions {
        pattern: "grid:1x2".into(),
        compensate: true,
        order: assemble::Order::Optimal,
        seed: 7,
        resume: false,
        force: false,
    };
    let never = AtomicBool::new(false);
    let (session, done) = with_sim(&field, 7, |url, _| {
        let mut afm = nanonis::connect(&url, config).unwrap();
        assemble::run_on(&mut afm, &setup, &opts, dir.path(), &never, &mut |_| {}).unwrap()
    });
    let r = &done.report;
    eprintln!(
        "over TCP: {} of {} placed, RMS {:.1} nm on the final local scans",
        r.placed,
        r.requested,
        r.rms_error_m * 1e9
    );
    assert_eq!(r.scored_on, "final_local_scans");
    assert_eq!((r.placed, r.requested), (2, 2), "{r:?}");
    assert!(r.rms_error_m <= 20e-9, "{r:?}");
    assert_eq!((r.disturbed, r.drift_true_m_per_s), (None, None));
    // the truth: a target's substrate position is its plan-frame position plus the drift at
    // the plan's reference time t₀
    let progress: assemble::Progress =
        nanopush_io::read_json(dir.path().join("progress.json"), "progress").unwrap();
    let afm = session.afm();
    let v = afm
        .drift()
        .map(|d| d / nanopush_instrument::Instrument::now(afm));
    let t0 = progress.filter.t0_s;
    for t in &progress.targets_m {
        let want = [t[0] + v[0] * t0, t[1] + v[1] * t0];
        let miss = afm
            .sample()
            .particles
            .iter()
            .map(|p| (p.position[0] - want[0]).hypot(p.position[1] - want[1]))
            .fold(f64::INFINITY, f64::min);
        eprintln!(
            "target {t:?}: the nearest particle is {:.1} nm away (truth)",
            miss * 1e9
        );
        assert!(miss <= setup.controller.success_tolerance, "{miss:e} m");
    }
    assert!(dir.path().join("progress.png").exists());
}
