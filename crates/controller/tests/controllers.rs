//! The controllers against the physical test double of `double/mod.rs`: closed-form park
//! height, contact point and sticking offset; whole tasks with both strategies; and the
//! adversarial cases, each ending in a clear outcome.

mod double;

use double::Double;
use nanopush_controller::{
    ContactOutcome, ControllerParams, Outcome, ParkSettings, ParticleSelector, Phase, Probe,
    PushEnd, PushHeight, PushSettings, PushSpec, Strategy, TaskError, TaskRequest, ZControl,
    auto_park, find_contact, push, run_task, safety_limits,
};
use nanopush_instrument::{Instrument, Range, Recorder, Replay, SafetyLimits, Session};

/// The default controller settings, with the retry loop stopping inside the seed's 30 nm
/// (`aim_tolerance = success_tolerance`): these tests count the retries of the seed's scheme
/// (contact losses, short pushes); the refinement retries down to the 10 nm aim are measured
/// by the simafm Monte Carlo.
fn params() -> ControllerParams {
    let mut p = nanopush_scenario::defaults().controller;
    p.aim_tolerance = p.success_tolerance;
    p
}

const STEP: f64 = 10e-9;
const TC: f64 = 10e-3;
const THETA0: f64 = 0.5235987755982988; // 30°

fn spec(strategy: Strategy) -> PushSpec {
    PushSpec {
        strategy,
        step: STEP,
        interval: TC,
        height: PushHeight::FixedAngle {
            contact_angle: THETA0,
            indentation: 0.0,
        },
        clearance: 100e-9,
        force_reference: 80e-9,
        force_gain: 0.3,
        force_sensitivity: sliding_sensitivity(&Double::reference(), 80e-9),
        force_forgetting: None,
    }
}

/// The double's steady sliding force at the line-of-centres angle θ:
/// F_v = μ_k·L₀·tanθ/(1 − μ_k·tanθ) (from F_v = F_h·tanθ and F_h = μ_k·(L₀ + F_v)).
fn sliding_force(d: &Double, theta: f64) -> f64 {
    let t = theta.tan();
    d.mu_k * d.load * t / (1.0 - d.mu_k * t)
}

/// θ* where the sliding force equals F_ref: tanθ* = F_ref/(μ_k·(L₀ + F_ref)).
fn reference_angle(d: &Double, f_ref: f64) -> f64 {
    (f_ref / (d.mu_k * (d.load + f_ref))).atan()
}

/// S = dF_v/dz_b ≈ (dF_v/dθ)/((R + r)·cosθ) at θ*.
fn sliding_sensitivity(d: &Double, f_ref: f64) -> f64 {
    let th = reference_angle(d, f_ref);
    let p = d.particle().unwrap();
    let h = 1e-6;
    let df = (sliding_force(d, th + h) - sliding_force(d, th - h)) / (2.0 * h);
    df / ((p[2] + d.r) * th.cos())
}

fn park_settings(p: &ControllerParams, d: &Double) -> ParkSettings {
    ParkSettings {
        threshold: p.contact_threshold,
        step: p.park_step,
        search: p.park_search,
        offset: p.park_offset,
        tare_samples: p.tare_samples as usize,
        lever_stiffness: d.k,
        tip_radius: d.r,
        retract_speed: p.travel_speed,
        tolerance: p.settle_tolerance,
    }
}

fn guarded(d: Double, p: &ControllerParams) -> SafetyLimits<Double> {
    let lim = safety_limits(
        &d.capabilities(),
        p,
        TC,
        Range {
            min: 0.0,
            max: 100e-6,
        },
    );
    SafetyLimits::new(d, lim)
}

fn request(d: &Double, strategy: Strategy, target: [f64; 2]) -> TaskRequest {
    let pt = d.particle().unwrap();
    TaskRequest {
        particle: ParticleSelector::Position([pt[0] + 20e-9, pt[1] - 15e-9]),
        target,
        push: spec(strategy),
        keep_clear: Vec::new(),
    }
}

const TARGET: [f64; 2] = [21.0e-6, 20.5e-6];

/// Auto-parking finds the substrate: the deflection-corrected contact height z + F/k puts the
/// tip centre at r above the substrate, short only by the contact's compression
/// (F + F_ad)/k_c; the park height is that plus the 1 µm offset, and the retraction pulled
/// the tip off against the adhesion (a pull-off force ≈ −F_ad was seen).
#[test]
fn auto_park_finds_the_substrate_at_the_closed_form_height() {
    let p = params();
    let mut d = Double::reference();
    let (k, kc, fad, r, zs) = (d.k, d.k_c, d.adhesion, d.r, d.substrate_z);
    let mut probe = Probe::start(&mut d, TC).unwrap();
    let park = auto_park(&mut probe, &park_settings(&p, &Double::reference())).unwrap();
    let f = park.contact_force_n;
    // the force of the detecting sample: above F_th by at most one park step's rise
    let k_eff = k * kc / (k + kc);
    assert!(f > p.contact_threshold && f <= p.contact_threshold + k_eff * p.park_step + 1e-15);
    let compression = (f + fad) / kc;
    assert!(
        (park.substrate_z_m - (zs - compression)).abs() < 1e-13,
        "{:e} vs {:e}",
        park.substrate_z_m,
        zs - compression
    );
    assert!((park.park_z_m - (zs - compression + r + 1e-6)).abs() < 1e-13);
    // snap-in (attractive readings) was seen, never beyond the pull-off force −F_ad
    let min_force = probe.trace.iter().map(|s| s.force_n).fold(0.0, f64::min);
    assert!(
        min_force < 0.0 && min_force >= -fad - 1e-12,
        "{min_force:e}"
    );
    assert!(probe.last.force_n.abs() < 1e-15, "pulled off");
    assert!((probe.last.stage_m[2] - park.park_z_m).abs() <= p.settle_tolerance);
    assert_eq!(park.force_noise_n, 0.0);
}

/// Helper: park, travel to A at the pushing height of the fixed-angle rule.
fn at_start<'a>(
    probe: &mut Probe<'a, Double>,
    d: &Double,
    p: &ControllerParams,
) -> (nanopush_controller::Park, nanopush_controller::Plan, f64) {
    let park = auto_park(probe, &park_settings(p, d)).unwrap();
    let pt = d.particle().unwrap();
    let pl = nanopush_controller::plan([pt[0], pt[1]], TARGET, pt[2], d.r, 100e-9, THETA0).unwrap();
    let z_b = pt[2] + (pt[2] + d.r) * THETA0.sin();
    let z = park.substrate_z_m + z_b;
    for to in [
        [pl.start_m[0], pl.start_m[1], park.park_z_m],
        [pl.start_m[0], pl.start_m[1], z],
    ] {
        let (_, ok) = probe
            .move_to(to, p.travel_speed, 1e-12, 1.0, Phase::Travel)
            .unwrap();
        assert!(ok);
    }
    (park, pl, z)
}

/// First sample with F_v > F_th when stepping toward the centre, and the horizontal distance
/// ρ_s at which F_h = μ_s·(L₀ + F_v) (shearing), from the double's contact law.
fn closed_form_contact_and_shear(d: &Double, dz: f64, rho_a: f64, threshold: f64) -> (usize, f64) {
    let p = d.particle().unwrap();
    let forces = |rho: f64| {
        let dd = (rho * rho + dz * dz).sqrt();
        let fn_ = d.k_tp * (p[2] + d.r - dd).max(0.0);
        (fn_ * rho / dd, fn_ * dz / dd)
    };
    let k_b = (1..)
        .find(|&k| forces(rho_a - k as f64 * STEP).1 > threshold)
        .unwrap();
    let (mut lo, mut hi) = (0.0, p[2] + d.r);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        let (fh, fv) = forces(mid);
        if fh > d.mu_s * (d.load + fv) {
            lo = mid
        } else {
            hi = mid
        }
    }
    (k_b, lo)
}

/// Contact B is the first Δs step at which the closed-form vertical force passes F_th, and
/// the sticking offset Δ_st from B to the peak E is the travel to the shearing distance ρ_s
/// within one step (the particle slips during the step after the peak sample).
#[test]
fn contact_point_and_sticking_offset_match_the_closed_forms() {
    let p = params();
    let reference = Double::reference();
    let mut d = Double::reference();
    let mut probe = Probe::start(&mut d, TC).unwrap();
    let (park, pl, z) = at_start(&mut probe, &reference, &p);
    let pt = reference.particle().unwrap();
    let dz = z - park.substrate_z_m - pt[2] - (park.substrate_z_m - reference.substrate_z);
    // the tip height above the true substrate is z − substrate_z
    let dz_true = z - reference.substrate_z - pt[2];
    assert!((dz - dz_true).abs() < 1e-9);
    let start = [pl.start_m[0], pl.start_m[1], z];
    let c = find_contact(
        &mut probe,
        start,
        pl.direction,
        STEP,
        1e-6,
        p.contact_threshold,
    )
    .unwrap();
    let ContactOutcome::Contact { b_m, travel_m, .. } = c else {
        panic!("no contact: {c:?}")
    };
    let (k_b, rho_s) = closed_form_contact_and_shear(
        &reference,
        dz_true,
        pl.start_distance_m,
        p.contact_threshold,
    );
    assert!(
        (travel_m - k_b as f64 * STEP).abs() < 1e-12,
        "{travel_m:e} vs {k_b}"
    );
    let settings = PushSettings {
        b: b_m,
        u: pl.direction,
        distance: pl.distance_m,
        z,
        z_floor: park.substrate_z_m + reference.r,
        slip_depth: pt[2],
        max_sticking: pt[2],
        particle_radius: pt[2],
        z_control: ZControl::Height,
        step: STEP,
        threshold: p.contact_threshold,
        force_noise: 0.0,
        loss_samples: 5,
        xy_gains: [0.5, 5.0, 0.0, 50e-9],
        tolerance: 1e-12,
        travel_margin: 2e-6,
        deadline: 1e9,
    };
    let r = push(&mut probe, &settings).unwrap();
    assert_eq!(r.end, PushEnd::Completed);
    let st = r.sticking_offset_m.expect("a shearing peak");
    let rho_b = pl.start_distance_m - travel_m;
    let expected = rho_b - rho_s;
    assert!(
        st <= expected + 1e-12 && st > expected - STEP,
        "Δ_st = {st:e}, closed form {expected:e}"
    );
    // the push ran to C = B + (d + Δ_st)·û
    assert!((r.travel_m - (pl.distance_m + st)).abs() < 1e-12);
    // the particle travelled with the tip after E: the stage distance from E is d
    assert!((r.travel_after_shear_m - pl.distance_m).abs() < 1e-12);
}

fn task(d: Double, strategy: Strategy) -> (nanopush_controller::TaskReport, Double) {
    let p = params();
    let req = request(&d, strategy, TARGET);
    let mut inst = guarded(d, &p);
    let report = run_task(&mut inst, &req, &p).unwrap();
    (report, inst.into_inner())
}

/// Controller I end to end: success within the tolerance against the double's true final
/// position, no retries, the image-measured distance equal to the true displacement.
#[test]
fn constant_height_task_succeeds() {
    let d = Double::reference();
    let start = d.particle().unwrap();
    let (r, d) = task(d, Strategy::Height);
    let truth = d.particle().unwrap();
    let true_error = (truth[0] - TARGET[0]).hypot(truth[1] - TARGET[1]);
    assert_eq!(r.outcome, Outcome::Success, "{:?}", r.attempts);
    assert!(r.success && r.final_error_m <= params().success_tolerance);
    assert!(true_error <= params().success_tolerance, "{true_error:e}");
    assert!(
        (r.final_error_m - true_error).abs() < 5e-9,
        "image vs truth"
    );
    let moved = (truth[0] - start[0]).hypot(truth[1] - start[1]);
    assert!((r.push_distance_m - moved).abs() < 5e-9);
    assert_eq!(r.retries, 0);
    assert!(r.force_tracking_pp_n.is_none());
    assert!(r.max_normal_force_n < params().max_force);
    // instrument time: from before the first tick to the end of the final image, which
    // was the last thing the task did; it includes both images
    let t0 = r.trace[0].t_s - TC;
    assert!((r.instrument_time_s - (r.final_scan.t_end - t0)).abs() < 1e-9);
    assert!(r.instrument_time_s > 2.0 * r.initial_scan.request.duration());
}

/// Controller II end to end: success, and in steady sliding the force tracks F_ref with the
/// z of the closed form: tanθ* = F_ref/(μ_k·(L₀ + F_ref)), overlap F_ref/(k_tp·sinθ*),
/// z* = z_s + R + (R + r − overlap)·sinθ*.
#[test]
fn constant_force_task_tracks_the_reference_at_the_closed_form_height() {
    let d = Double::reference();
    let (r, d) = task(d.clone(), Strategy::Force);
    assert_eq!(r.outcome, Outcome::Success, "{:?}", r.attempts);
    let pp = r.force_tracking_pp_n.expect("tracking error");
    let push0 = r.attempts[0].push.unwrap();
    if std::env::var("DUMP").is_ok() {
        for s in &r.trace[push0.samples.0..push0.samples.1] {
            eprintln!(
                "{:.4} {:.3} {:.4}",
                s.t_s,
                s.force_n * 1e9,
                (s.stage_m[2] - 10e-6) * 1e9
            );
        }
    }
    eprintln!(
        "tracking pp {pp:e} N, max force {:e} N, time {} s",
        r.max_normal_force_n, r.instrument_time_s
    );
    // the window opens within max(3σ_F, 1 nN) = 1 nN of F_ref and the law then converges
    // monotonically (g_z·S_true/S < 1), so the peak-to-peak error is below 1 nN
    assert!(pp > 0.0 && pp <= 1e-9, "tracking pp {pp:e}");
    let push = r.attempts[0].push.unwrap();
    let samples = &r.trace[push.samples.0..push.samples.1];
    let tail = &samples[samples.len() - 20..];
    let mean = tail.iter().map(|s| s.force_n).sum::<f64>() / 20.0;
    assert!((mean - 80e-9).abs() < 0.5e-9, "{mean:e}");
    let th = reference_angle(&d, 80e-9);
    let pt = d.particle().unwrap();
    let ov = 80e-9 / (d.k_tp * th.sin());
    let z_star = d.substrate_z + pt[2] + (pt[2] + d.r - ov) * th.sin();
    let z_end = tail.last().unwrap().stage_m[2];
    assert!((z_end - z_star).abs() < 1e-9, "{z_end:e} vs {z_star:e}");
}

/// The x–y PID removes the stage's load-dependent lag: with a lateral stage compliance c_s
/// the open-loop push ends short by c_s·F_h (F_h = μ_k·(L₀ + F_v) while sliding); with the PID
/// the measured position reaches C.
#[test]
fn xy_pid_removes_the_stage_lag_under_load() {
    let p = params();
    let mut shortfalls = Vec::new();
    for gains in [[0.0, 0.0, 0.0, 0.0], [0.5, 5.0, 0.0, 50e-9]] {
        let mut reference = Double::reference();
        reference.stage_compliance = 0.05; // m/N: ≈ 5 nm at 100 nN
        let mut d = reference.clone();
        let mut probe = Probe::start(&mut d, TC).unwrap();
        let (park, pl, z) = at_start(&mut probe, &reference, &p);
        let start = [pl.start_m[0], pl.start_m[1], z];
        let ContactOutcome::Contact { b_m, .. } = find_contact(
            &mut probe,
            start,
            pl.direction,
            STEP,
            1e-6,
            p.contact_threshold,
        )
        .unwrap() else {
            panic!("no contact")
        };
        let settings = PushSettings {
            b: b_m,
            u: pl.direction,
            distance: pl.distance_m,
            z,
            z_floor: park.substrate_z_m + reference.r,
            slip_depth: 242e-9,
            max_sticking: 242e-9,
            particle_radius: 242e-9,
            z_control: ZControl::Height,
            step: STEP,
            threshold: p.contact_threshold,
            force_noise: 0.0,
            loss_samples: 5,
            xy_gains: gains,
            tolerance: 1e-11,
            travel_margin: 2e-6,
            deadline: 1e9,
        };
        let r = push(&mut probe, &settings).unwrap();
        let end_s = pl.distance_m + r.sticking_offset_m.unwrap();
        shortfalls.push(end_s - r.travel_m);
        if gains[0] == 0.0 {
            // the lag of the last sample equals c_s·F_h along û
            let last = probe.last;
            let fv = last.force_n;
            let fh = reference.mu_k * (reference.load + fv);
            assert!(
                ((end_s - r.travel_m) - 0.05 * fh).abs() < 0.2e-9,
                "{:e}",
                end_s - r.travel_m
            );
        }
    }
    assert!(shortfalls[0] > 4e-9, "{shortfalls:?}");
    assert!(shortfalls[1].abs() <= 1e-11, "{shortfalls:?}");
}

/// A glued particle: the force rises until the safety limit retracts the tip; the particle
/// has not moved, so the task reports `Stuck`; the force never passed F_max by more than one
/// step's rise (k_tp·Δs).
#[test]
fn glued_particle_is_reported_stuck_without_exceeding_the_force_limit() {
    let mut d = Double::reference();
    d.mu_s = f64::INFINITY;
    let start = d.particle().unwrap();
    let (r, d) = task(d, Strategy::Height);
    assert_eq!(r.outcome, Outcome::Stuck);
    assert!(!r.success);
    assert_eq!(d.particle().unwrap(), start);
    let PushEnd::ForceLimit { value_n, limit_n } = r.attempts[0].push.unwrap().end else {
        panic!("expected the force limit: {:?}", r.attempts[0].push);
    };
    let limit = params().max_force;
    assert_eq!(limit_n, limit);
    // one tick's rise of F_v ≤ F_n is at most k_tp·Δs (the Δs step arrives within one piece)
    let one_sample = d.k_tp * STEP;
    assert!(
        value_n > limit && value_n <= limit + one_sample,
        "{value_n:e}"
    );
    assert!(
        r.max_normal_force_n <= limit,
        "recorded samples stay below the limit"
    );
    assert!(r.push_distance_m < 5e-9);
}

/// The particle is 600 nm beside where the image shows it: the contact search along the push
/// line finds nothing, and the task says so.
#[test]
fn particle_not_where_the_image_says_gives_no_contact() {
    let mut d = Double::reference();
    d.image_offset = [0.0, 600e-9];
    let imaged = d.particle().unwrap();
    let p = params();
    let req = TaskRequest {
        particle: ParticleSelector::Position([imaged[0], imaged[1] + 600e-9]),
        target: [imaged[0] + 0.8e-6, imaged[1] + 600e-9],
        push: spec(Strategy::Height),
        keep_clear: Vec::new(),
    };
    let mut inst = guarded(d, &p);
    let r = run_task(&mut inst, &req, &p).unwrap();
    assert_eq!(r.outcome, Outcome::NoContact);
    assert!(matches!(
        r.attempts[0].contact,
        ContactOutcome::NoContact { .. }
    ));
    assert_eq!(inst.inner().particle().unwrap(), imaged);
}

/// A disc the caller keeps clear lies across the push path (the particle would sweep it) or
/// under the tip's approach: the task ends `Blocked` before any push, and the particle has not
/// moved; a disc beside both paths changes nothing.
#[test]
fn a_push_that_would_sweep_a_kept_clear_disc_is_not_made() {
    use nanopush_controller::task::KeepClear;
    let p = params();
    // (case, disc centre along û from P in units of |PT| and in m, aside in m, radius in m)
    for (name, along_frac, along_m, aside_m, radius_m, blocked) in [
        // halfway along P → T, 400 nm aside: 400 nm < R + 250 nm = 492 nm
        ("on the particle's path", 0.5, 0.0, 400e-9, 250e-9, true),
        // 420 nm behind P, 58 nm from A = P − (R + r + ε)·û = P − 362 nm·û: clear of the
        // particle (420 nm > R + 100 nm) but not of the tip (58 nm < r + 100 nm)
        ("under the tip's approach", 0.0, -420e-9, 0.0, 100e-9, true),
        // 800 nm aside of the path
        ("beside both", 0.5, 0.0, 800e-9, 250e-9, false),
    ] {
        let d = Double::reference();
        let pt = d.particle().unwrap();
        let mut req = request(&d, Strategy::Height, TARGET);
        let (dx, dy) = (TARGET[0] - pt[0], TARGET[1] - pt[1]);
        let l = dx.hypot(dy);
        let (u, n) = ([dx / l, dy / l], [-dy / l, dx / l]);
        let along = along_frac * l + along_m;
        req.keep_clear = vec![KeepClear {
            centre_m: [
                pt[0] + along * u[0] + aside_m * n[0],
                pt[1] + along * u[1] + aside_m * n[1],
            ],
            radius_m,
        }];
        let mut inst = guarded(d, &p);
        let r = run_task(&mut inst, &req, &p).unwrap();
        if blocked {
            assert_eq!(r.outcome, Outcome::Blocked, "{name}");
            assert!(r.attempts.is_empty(), "{name}");
            assert_eq!(inst.inner().particle().unwrap(), pt, "{name}");
        } else {
            assert_eq!(r.outcome, Outcome::Success, "{name}: {:?}", r.attempts);
        }
    }
}

/// A target outside the 0–100 µm stage range is refused before any command reaches the
/// instrument.
#[test]
fn target_outside_the_stage_range_is_refused_before_moving() {
    let p = params();
    let d = Double::reference();
    let req = request(&d, Strategy::Height, [120e-6, 20e-6]);
    let mut inst = guarded(d, &p);
    let e = run_task(&mut inst, &req, &p).unwrap_err();
    assert!(
        matches!(e, TaskError::TargetOutOfRange { axis: 'x', value, max, .. } if value == 120e-6 && max == 100e-6),
        "{e}"
    );
    assert!(e.to_string().contains("nothing was moved"));
    assert_eq!(inst.inner().advances, 0);
}

/// Isolated zero samples (as rolling produces; here 4 in a row, N_loss = 5) during the push
/// are ignored: no contact loss, no retry. A run of N_loss zeros is a contact loss: the task
/// re-images, re-locates and pushes the rest (one retry) and still succeeds.
#[test]
fn isolated_zero_samples_are_ignored_and_a_real_loss_is_retried() {
    // find when the push runs in a clean task
    let (clean, _) = task(Double::reference(), Strategy::Height);
    let push = clean.attempts[0].push.unwrap();
    // the double counts advances; the safety wrapper cuts each 10 ms tick into 10 pieces
    let pieces = 10;
    let mid = (push.samples.0 + push.samples.1) / 2;
    let sample_to_advance = |i: usize| {
        // every tick of the trace after the first is `pieces` advances
        i * pieces
    };
    let mut isolated = Double::reference();
    for k in 0..4 {
        isolated.dropouts.push(sample_to_advance(mid + k));
    }
    for k in 0..3 {
        isolated.dropouts.push(sample_to_advance(mid + 10 + 2 * k));
    }
    let (r, _) = task(isolated, Strategy::Height);
    assert_eq!(r.outcome, Outcome::Success, "{:?}", r.attempts);
    assert_eq!(r.retries, 0);
    let zeros = r
        .trace
        .iter()
        .filter(|s| s.phase == Phase::Push && s.force_n == 0.0)
        .count();
    assert_eq!(zeros, 7, "the drop-outs reached the controller");

    let mut lost = Double::reference();
    for k in 0..6 {
        lost.dropouts.push(sample_to_advance(mid + k));
    }
    let (r, _) = task(lost, Strategy::Height);
    assert!(matches!(
        r.attempts[0].push.unwrap().end,
        PushEnd::ContactLost { .. }
    ));
    assert_eq!(r.retries, 1);
    assert_eq!(r.outcome, Outcome::Success, "{:?}", r.attempts);
}

/// A whole task recorded through the safety wrapper, written as JSON lines, read back and
/// replayed gives the identical report; the replay has no steps left.
#[test]
fn a_recorded_task_replays_to_the_same_report() {
    let p = params();
    let d = Double::reference();
    let req = request(&d, Strategy::Force, TARGET);
    let mut rec = Recorder::new(guarded(d, &p));
    let live = run_task(&mut rec, &req, &p).unwrap();
    let (_, session) = rec.into_parts();
    let back = Session::from_jsonl(&session.to_jsonl()).unwrap();
    let mut replay = Replay::new(back);
    let again = run_task(&mut replay, &req, &p).unwrap();
    assert_eq!(again, live);
    assert_eq!(replay.remaining(), 0);
}

/// With the realistic force noise of MODEL.md §12.2 (σ_F = 0.3 nN per sample) both strategies
/// still succeed over 10 seeded runs, and controller II tracks within the 5 nN
/// peak-to-peak (the seed reports 10 nN).
#[test]
fn both_strategies_succeed_with_realistic_force_noise() {
    for seed in 0..10 {
        for strategy in [Strategy::Height, Strategy::Force] {
            let d = Double::reference().with_noise(0.3e-9, seed);
            let (r, d) = task(d, strategy);
            let truth = d.particle().unwrap();
            let true_error = (truth[0] - TARGET[0]).hypot(truth[1] - TARGET[1]);
            assert_eq!(
                r.outcome,
                Outcome::Success,
                "seed {seed} {strategy:?}: {:?}",
                r.attempts
            );
            assert!(true_error <= params().success_tolerance, "{true_error:e}");
            assert!((r.parks[0].force_noise_n - 0.3e-9).abs() < 0.15e-9);
            if strategy == Strategy::Force {
                let pp = r.force_tracking_pp_n.unwrap();
                assert!(pp <= 5e-9, "seed {seed}: pp {pp:e}");
            }
        }
    }
}

/// Controller II with the plant gain of the wrong sign (the sign of MODEL.md §8.2's literal
/// law, right only while the particle sticks; here with the sliding magnitude): in sliding the
/// z law runs away downward and the tip slips off below the particle. The push is flagged as a
/// slip-off contact loss (z more than R below the pushing height); the retry loop re-images,
/// re-locates and pushes the rest in shorter pushes, and the task still ends at the target
/// without ever reaching the force limit.
#[test]
fn tip_slipping_off_is_flagged_and_the_retry_loop_recovers() {
    // MODEL.md §8.2's step limit ±Δs, so the wrong-signed law runs away within one push
    let mut p = params();
    p.force_step_limit = STEP;
    let d = Double::reference();
    let mut req = request(&d, Strategy::Force, TARGET);
    req.push.force_sensitivity = -req.push.force_sensitivity;
    let mut inst = guarded(d, &p);
    let r = run_task(&mut inst, &req, &p).unwrap();
    let first = r.attempts[0].push.unwrap().end;
    assert!(
        matches!(
            first,
            PushEnd::ContactLost {
                slipped_off: true,
                ..
            }
        ),
        "{first:?}"
    );
    assert!(r.retries >= 1);
    assert_eq!(r.outcome, Outcome::Success, "{:?}", r.attempts);
    let truth = inst.inner().particle().unwrap();
    assert!((truth[0] - TARGET[0]).hypot(truth[1] - TARGET[1]) <= p.success_tolerance);
    assert!(r.max_normal_force_n < p.max_force);
    assert_eq!(inst.violations(), 0);
}
