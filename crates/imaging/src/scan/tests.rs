//! The parallel raster against the serial one, on a synthetic amplitude–distance curve
//! (closed-form A(d), so the test needs no lever integration).

use super::*;
use crate::sample::SampleParticle;
use crate::tapping::{CurvePoint, TappingStats};
use nanopush_scenario::ScenarioBuilder;

const NM: f64 = 1e-9;

/// A(d) = clamp(d − offset, 0, A₀) on a 1 nm grid to 150 nm, A₀ = 100 nm, approach offset
/// 8.5 nm, retract offset 20 nm; F_peak = 5 nN·(1 − A/A₀).
fn synthetic_lookup() -> AmplitudeLookup {
    let a0 = 100.0 * NM;
    let point = |i: u32, branch: Branch, offset: f64| {
        let d = f64::from(i) * NM;
        let amplitude = (d - offset).clamp(0.0, a0);
        CurvePoint {
            separation: d,
            branch,
            amplitude,
            phase: 0.0,
            peak_force: 5e-9 * (1.0 - amplitude / a0),
            mean_force: 0.0,
        }
    };
    let points = (0..=150)
        .rev()
        .map(|i| point(i, Branch::Approach, 8.5 * NM))
        .chain((1..=150).map(|i| point(i, Branch::Retract, 20.0 * NM)))
        .collect();
    let curve = ApproachCurve {
        free_amplitude: a0,
        settle_cycles: 1,
        lockin_cycles: 1,
        points,
        stats: TappingStats::default(),
    };
    AmplitudeLookup::from_curve(&curve, 0.9).expect("setpoint on the curve")
}

fn particle(x: f64, y: f64, radius: f64) -> SampleParticle {
    SampleParticle {
        position: [x, y],
        radius,
        fixed: true,
    }
}

#[test]
fn the_synthetic_setpoint_is_where_the_closed_form_puts_it() {
    // A(d_sp) = 0.9·A₀ → d_sp = 90 nm + 8.5 nm; sticking at A < 0.05·A₀ → the first grid
    // point below 13.5 nm
    let lk = synthetic_lookup();
    assert!((lk.setpoint_separation - 98.5 * NM).abs() < 1e-15);
    assert!((lk.sticking_separation - 13.0 * NM).abs() < 1e-15);
}

#[test]
fn parallel_lockstep_lines_equal_the_serial_raster() {
    // particles on the left border: many retraces end on a particle or in its parachuting
    // tail, so the next line must start from the carried state (rescanned), not settled.
    // The reference scans one line, one dwell and one tick at a time with the stage model's
    // own plant step; the parallel scan steps four lines in lockstep with the plant matrix.
    let setup = ScenarioBuilder::new()
        .set("stage.drift_velocity=0.3e-9")
        .and_then(|b| b.set("imaging.line_noise=0.2e-9"))
        .and_then(|b| b.build())
        .expect("valid scenario");
    let lookup = synthetic_lookup();
    let mut sample = Sample::from_setup(&setup).expect("sample");
    sample.particles = vec![
        particle(10.0 * NM, 150.0 * NM, 60.0 * NM),
        particle(320.0 * NM, 330.0 * NM, 80.0 * NM),
        particle(30.0 * NM, 480.0 * NM, 40.0 * NM),
    ];
    let request = ScanRequest {
        origin: [0.0, 0.0],
        size: [600.0 * NM; 2],
        pixels: [30, 30],
        dwell: 2e-3,
    };
    let counted = std::sync::atomic::AtomicUsize::new(0);
    let count = |n: usize| {
        counted.fetch_add(n, std::sync::atomic::Ordering::Relaxed);
    };
    let par = scan_lines_with(&setup, &sample, &request, &lookup, 3, false, &count).expect("scan");
    // every line is reported once
    assert_eq!(counted.into_inner(), request.pixels[1]);
    let ser = scan_lines_with(&setup, &sample, &request, &lookup, 3, true, &|_| {}).expect("scan");
    assert!(par.stats.rescanned_lines > 0, "{:?}", par.stats);
    assert!(
        par.stats.rescanned_dwells < par.stats.rescanned_lines * 2 * 30,
        "rescans stop where the states agree: {:?}",
        par.stats
    );
    let worst = par
        .trace
        .data
        .iter()
        .chain(&par.retrace.data)
        .zip(ser.trace.data.iter().chain(&ser.retrace.data))
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst <= 1e-12, "parallel vs serial: {worst:e} m");
    assert_eq!(par.stats.sticks, ser.stats.sticks);
    let f = |r: &ScanResult| (r.forces.max_peak_force, r.forces.max_push_ratio);
    let (fp, rp) = f(&par);
    let (fs, rs) = f(&ser);
    assert!((fp - fs).abs() <= 1e-9 * fs && (rp - rs).abs() <= 1e-9 * rs);
}
