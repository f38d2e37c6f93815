use super::*;
use crate::harness::run_simulated_task;
use nanopush_controller::task::ParticleSelector;

fn truth(t: f64, particle: Option<usize>, xy: [f64; 2], mode: Mode) -> TruthSample {
    TruthSample {
        t,
        base: [0.0; 3],
        tip: [0.0; 3],
        particle,
        particle_position: [xy[0], xy[1], 50e-9],
        mode,
        force: 0.0,
    }
}

#[test]
fn phase_codes_are_the_label_indices() {
    for (i, (phase, _)) in PHASES.iter().enumerate() {
        assert_eq!(usize::from(phase_code(*phase)), i);
    }
    let labels: Vec<&str> = PHASES.iter().map(|(_, l)| *l).collect();
    assert_eq!(
        labels,
        ["tare", "approach", "travel", "contact_search", "push"]
    );
}

/// Hand-made truth records against ticks 10 ms apart: the centre is carried between the
/// records of the pushed particle (index 2), the mode is the tick's last record's (Free for
/// another particle or no record), and a record 1 ns after a tick waits for the next one.
#[test]
fn truth_is_carried_between_records_of_the_pushed_particle() {
    let start = [1e-6, 2e-6];
    let ticks = [0.0, 0.01, 0.02, 0.03, 0.04];
    let records = [
        truth(0.005, None, [f64::NAN; 2], Mode::Free),
        truth(0.01 + 5e-13, Some(2), [1.1e-6, 2.1e-6], Mode::Sliding),
        truth(0.025, Some(2), [1.3e-6, 2.4e-6], Mode::Rolling),
        truth(0.03, Some(5), [9e-6, 9e-6], Mode::Stick),
        truth(0.04 + 1e-9, Some(2), [7e-6, 7e-6], Mode::Stick),
    ];
    let a = align_truth(&ticks, &records, Some(2), start);
    assert_eq!(a.particle_x_m, [1e-6, 1.1e-6, 1.1e-6, 1.3e-6, 1.3e-6]);
    assert_eq!(a.particle_y_m, [2e-6, 2.1e-6, 2.1e-6, 2.4e-6, 2.4e-6]);
    assert_eq!(
        a.mode,
        [
            Mode::Free,
            Mode::Sliding,
            Mode::Free,
            Mode::Free,
            Mode::Free
        ]
    );
    // the last record belongs to the tick after the tolerance
    let b = align_truth(&[0.04, 0.05], &records[4..], Some(2), start);
    assert_eq!(b.particle_x_m, [1e-6, 7e-6]);
    assert_eq!(b.mode, [Mode::Free, Mode::Stick]);
    // without a pushed particle the centre stays where it started
    let c = align_truth(&ticks, &records, None, [f64::NAN; 2]);
    assert!(c.particle_x_m.iter().all(|v| v.is_nan()));
}

#[test]
fn texts_for_people() {
    assert_eq!(nm_or_lost(12.34e-9), "12.3 nm");
    assert_eq!(nm_or_lost(f64::NAN), "not found");
    assert_eq!(nm_or_lost(f64::INFINITY), "not found");
    assert_eq!(retries_text(0), "0 retries");
    assert_eq!(retries_text(1), "1 retry");
    assert_eq!(retries_text(3), "3 retries");
    assert_eq!(push_end_text(&PushEnd::Completed), "completed");
    assert_eq!(
        push_end_text(&PushEnd::ContactLost {
            d_m: [1.5e-6, 2.25e-6],
            slipped_off: true
        }),
        "contact lost at D (1.5000, 2.2500) µm, tip slipped off"
    );
    assert_eq!(
        push_end_text(&PushEnd::ForceLimit {
            value_n: 120e-9,
            limit_n: 100e-9
        }),
        "force limit: 120.0 nN > 100.0 nN"
    );
    assert_eq!(
        push_end_text(&PushEnd::TravelLimit {
            travel_m: 1.2e-6,
            limit_m: 1e-6
        }),
        "travel limit: 1200 nm > 1000 nm"
    );
    assert_eq!(
        push_end_text(&PushEnd::TimeLimit { t_s: 600.04 }),
        "time limit at 600.0 s"
    );
}

/// One task on the default scenario: the files' contents against the task they describe.
#[test]
fn task_files_describe_the_task() {
    let setup = nanopush_scenario::defaults();
    let p = &setup.sample.particles[0];
    let spec = TaskSpec {
        particle: ParticleSelector::Position([p.x, p.y]),
        target: [p.x, p.y + 0.5e-6],
        strategy: Strategy::Height,
    };
    let task = run_simulated_task(&setup, &spec, 11).expect("task runs");
    let r = &task.report;
    let files = task_files(&spec, &task);

    let names: Vec<&str> = files.trace.iter().map(|c| c.name).collect();
    assert_eq!(
        names,
        [
            "t_s",
            "stage_x_m",
            "stage_y_m",
            "stage_z_m",
            "setpoint_x_m",
            "setpoint_y_m",
            "setpoint_z_m",
            "force_n",
            "phase",
            "true_particle_x_m",
            "true_particle_y_m",
            "true_mode"
        ]
    );
    let col = |name: &str| files.trace.iter().find(|c| c.name == name).unwrap();
    for c in &files.trace {
        let rows = c
            .as_f64()
            .map_or_else(|| c.label_texts().unwrap().len(), <[f64]>::len);
        assert_eq!(rows, r.trace.len(), "column {}", c.name);
    }
    let t: Vec<f64> = r.trace.iter().map(|s| s.t_s).collect();
    assert_eq!(col("t_s").as_f64().unwrap(), t);
    let z: Vec<f64> = r.trace.iter().map(|s| s.stage_m[2]).collect();
    assert_eq!(col("stage_z_m").as_f64().unwrap(), z);
    let phases = col("phase").label_texts().unwrap();
    for (s, label) in r.trace.iter().zip(&phases) {
        let want = PHASES.iter().find(|(p, _)| *p == s.phase).unwrap().1;
        assert_eq!(*label, want);
    }
    // the truth shows the push: some tick in contact, and the particle, pushed 0.5 µm toward
    // +y, moved more than 0.2 µm
    let modes = col("true_mode").label_texts().unwrap();
    assert!(
        modes.iter().any(|m| *m != "free"),
        "no contact in the truth"
    );
    let ys = col("true_particle_y_m").as_f64().unwrap();
    assert!(
        ys.last().unwrap() - ys[0] > 0.2e-6,
        "moved {:e} m",
        ys.last().unwrap() - ys[0]
    );

    let json = serde_json::to_value(&files.json).unwrap();
    assert_eq!(json["success"], r.success);
    assert_eq!(json["retries"], r.retries);
    assert_eq!(json["strategy"], "height");
    assert_eq!(json["max_normal_force_n"], r.max_normal_force_n);
    assert_eq!(json["true_final_error_m"], task.true_error_m);
    assert_eq!(json["target_m"][1], spec.target[1]);
    assert_eq!(json["force_tracking_pp_n"], serde_json::Value::Null);
    assert_eq!(json["attempts"].as_array().unwrap().len(), r.attempts.len());

    let md = &files.markdown;
    assert!(md.starts_with("# nanopush pushing task\n"));
    assert!(md.contains(&format!("- outcome: **{}**", outcome_name(r.outcome))));
    assert!(md.contains("force tracking (peak-to-peak): n/a (constant height)"));
    assert!(md.contains(&format!(
        "true final error (simulator): {}",
        nm_or_lost(task.true_error_m)
    )));
    let rows = md
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| #"))
        .count();
    assert_eq!(rows, r.attempts.len());
}
