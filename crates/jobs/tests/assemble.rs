//! `nanopush assemble` end to end on the simulated AFM (small patterns: a 16-particle pattern
//! takes ~10 s of CPU in release; its measurement is in BENCHMARKS.md).

use nanopush_jobs::assemble::{AssembleOptions, Order, run};
use std::sync::atomic::{AtomicBool, Ordering};

fn opts(pattern: &str, compensate: bool, seed: u64) -> AssembleOptions {
    AssembleOptions {
        pattern: pattern.into(),
        compensate,
        order: Order::Optimal,
        seed,
        resume: false,
        force: false,
    }
}

/// With the default drift (0.1 nm/s per axis) a compensated assembly places every target
/// within 20 nm (ground truth) without disturbing any other particle, and its drift estimate
/// is the simulator's to 5 %; the same run without compensation misses by at least half the
/// drift accumulated between the plan's reference time and the first placement.
#[test]
fn drift_compensation_places_the_pattern_and_its_absence_misses() {
    let setup = nanopush_scenario::defaults();
    let dir = tempfile::tempdir().unwrap();
    let never = AtomicBool::new(false);
    let on = run(
        &setup,
        &opts("grid:1x2", true, 7),
        &dir.path().join("on"),
        &never,
        &mut |_| {},
    )
    .unwrap()
    .report;
    assert_eq!(on.requested, 2);
    assert_eq!(on.placed, 2, "{on:?}");
    assert!(on.rms_error_m <= 20e-9, "{on:?}");
    assert_eq!(on.disturbed, Some(0), "a push swept over another particle");
    for k in 0..2 {
        let (e, t) = (
            on.drift_estimate_m_per_s[k],
            on.drift_true_m_per_s.unwrap()[k],
        );
        assert!((e - t).abs() <= 0.05 * t.abs(), "drift {e:e} vs {t:e}");
    }
    for f in [
        "before.png",
        "after.png",
        "report.json",
        "progress.json",
        "plan.json",
    ] {
        assert!(dir.path().join("on").join(f).exists(), "{f}");
    }
    assert!(dir.path().join("on/frames/step_001.png").exists());
    // the progress animation: one frame for the plan and one per step, and its last frame
    // shows both targets filled (green disks, drawn from the controller's own positions)
    let steps = nanopush_io::read_json::<nanopush_jobs::assemble::Progress>(
        dir.path().join("on/progress.json"),
        "progress",
    )
    .unwrap()
    .steps
    .len();
    let file = std::fs::File::open(dir.path().join("on/progress.png")).unwrap();
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap();
    let frames = reader.info().animation_control.expect("an APNG").num_frames;
    assert_eq!(frames as usize, steps + 1);
    let mut buf = vec![0; reader.output_buffer_size()];
    for _ in 0..frames {
        reader.next_frame(&mut buf).unwrap();
    }
    let green = nanopush_plot::MARK_COLOURS[0].1;
    let placed = buf.chunks(3).filter(|p| *p == green).count();
    assert!(placed > 20, "{placed} green pixels in the last frame");
    let off = run(
        &setup,
        &opts("grid:1x2", false, 7),
        &dir.path().join("off"),
        &never,
        &mut |_| {},
    )
    .unwrap()
    .report;
    let progress: nanopush_jobs::assemble::Progress =
        nanopush_io::read_json(dir.path().join("off/progress.json"), "progress").unwrap();
    let v = off.drift_true_m_per_s.unwrap();
    let v = v[0].hypot(v[1]);
    let elapsed = progress.steps[0].t_end_s - progress.filter.t0_s;
    assert!(
        off.rms_error_m >= 0.5 * v * elapsed && off.rms_error_m > 20e-9,
        "uncompensated RMS {:e} m vs drift {:e} m",
        off.rms_error_m,
        v * elapsed
    );
}

/// Interrupted after its first task, a run resumes from its folder: the finished step is
/// kept as it was (not redone) and the pattern is completed.
#[test]
fn an_interrupted_assembly_resumes_without_redoing_finished_steps() {
    let setup = nanopush_scenario::defaults();
    let dir = tempfile::tempdir().unwrap();
    let stop = AtomicBool::new(false);
    let first = run(
        &setup,
        &opts("grid:1x2", true, 11),
        dir.path(),
        &stop,
        // the first call is the plan, before any task
        &mut |p| {
            if !p.steps.is_empty() {
                stop.store(true, Ordering::SeqCst)
            }
        },
    )
    .unwrap()
    .report;
    assert!(first.interrupted);
    assert_eq!(first.tasks, 1);
    let kept: nanopush_jobs::assemble::Progress =
        nanopush_io::read_json(dir.path().join("progress.json"), "progress").unwrap();
    let never = AtomicBool::new(false);
    let mut o = opts("grid:1x2", true, 11);
    o.resume = true;
    let done = run(&setup, &o, dir.path(), &never, &mut |_| {})
        .unwrap()
        .report;
    assert!(!done.interrupted);
    let after: nanopush_jobs::assemble::Progress =
        nanopush_io::read_json(dir.path().join("progress.json"), "progress").unwrap();
    assert_eq!(
        after.steps[0], kept.steps[0],
        "the finished step was redone"
    );
    assert!(after.steps.len() > 1);
    assert!(
        after.steps[1].t_end_s > kept.steps[0].t_end_s,
        "the clock went back"
    );
    assert_eq!(done.placed, 2, "{done:?}");
    assert!(done.rms_error_m <= 20e-9, "{done:?}");
}

/// Every particle glued (static friction far beyond what the force limit can overcome): each
/// task ends stuck, the move is given up with that reason and its target is offered to the
/// nearest spare particles, `assembly.max_replacements` = 2 of them per target; then the run
/// ends (it does not loop), nothing is placed and nothing moved (ground truth).
#[test]
fn a_stuck_particle_is_replaced_by_spares_up_to_the_limit() {
    let mut setup = nanopush_scenario::defaults();
    setup.friction.particle_substrate_static = 50.0;
    setup.friction.particle_substrate_kinetic = 50.0;
    let dir = tempfile::tempdir().unwrap();
    let never = AtomicBool::new(false);
    let r = run(
        &setup,
        &opts("grid:1x2", true, 7),
        dir.path(),
        &never,
        &mut |_| {},
    )
    .unwrap()
    .report;
    assert_eq!(r.placed, 0, "{r:?}");
    assert_eq!(r.disturbed, Some(0));
    let progress: nanopush_jobs::assemble::Progress =
        nanopush_io::read_json(dir.path().join("progress.json"), "progress").unwrap();
    let moves = &progress.plan.moves;
    let per_target = |t: usize| moves.iter().filter(|m| m.target == t).count();
    let limit = setup.assembly.max_replacements as usize + 1;
    assert_eq!((per_target(0), per_target(1)), (limit, limit), "{moves:?}");
    assert_eq!(progress.abandoned.len(), moves.len());
    assert!(
        progress
            .abandoned
            .iter()
            .all(|(_, why)| why.starts_with("stuck")),
        "{:?}",
        progress.abandoned
    );
    // six different particles were tried, none twice, never the reference
    let mut tried: Vec<usize> = moves.iter().map(|m| m.particle).collect();
    tried.sort_unstable();
    tried.dedup();
    assert_eq!(tried.len(), moves.len());
    assert!(!tried.contains(&progress.reference));
}
