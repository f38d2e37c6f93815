//! Tapping-mode amplitude–distance curve (MODEL.md §9.2) against its limits and the seed's
//! Fig. 2 shape.
//!
//! Reduced runs keep the debug test time low: the curves use 1 nm grid steps, 50 settling and
//! 10 lock-in cycles (instead of 0.5 nm, 5·Q = 500 and 20); the tolerance check settles 300
//! cycles from the free state at each separation.

use nanopush_imaging::tapping::{
    ApproachCurve, Branch, LeverState, Oscillator, Settling, TappingParams, approach_curve,
    approach_curve_with_progress, landmarks, run_point,
};
use nanopush_physics::tip_surface::TipSurface;
use nanopush_scenario::ScenarioBuilder;
use std::sync::OnceLock;

fn setup(sets: &[&str]) -> nanopush_scenario::Scenario {
    let mut b = ScenarioBuilder::new();
    for s in sets {
        b = b.set(s).unwrap();
    }
    b.build().unwrap()
}

fn reduced() -> TappingParams {
    TappingParams {
        grid_step: 1e-9,
        settle_cycles: Some(50),
        lockin_cycles: 10,
        ..TappingParams::model_defaults()
    }
}

/// The default scenario's curve (A₀ = 100 nm), computed once.
fn default_curve() -> &'static ApproachCurve {
    static CURVE: OnceLock<ApproachCurve> = OnceLock::new();
    CURVE.get_or_init(|| approach_curve(&setup(&[]), &reduced()).unwrap())
}

#[test]
fn far_from_the_surface_the_amplitude_is_the_free_amplitude() {
    let c = default_curve();
    let far = c.branch(Branch::Approach).next().unwrap();
    assert!((far.separation - 150e-9).abs() < 1e-15);
    // the drive k·A₀/Q at ω₀ gives exactly A₀ for the free linear lever
    assert!(
        (far.amplitude / 100e-9 - 1.0).abs() < 5e-3,
        "A = {}",
        far.amplitude
    );
    // free at resonance the response lags the drive by π/2
    assert!((far.phase - std::f64::consts::FRAC_PI_2).abs() < 1e-2);
}

#[test]
fn mid_range_slope_is_near_one() {
    let lm = landmarks(default_curve(), 0.9);
    let slope = lm.slope.unwrap();
    assert!((slope - 1.0).abs() < 0.1, "dA/dd = {slope}");
    // the landmarks are ordered along the approach: onset, setpoint, sticking
    let (da, dsp, db) = (
        lm.onset_separation.unwrap(),
        lm.setpoint_separation.unwrap(),
        lm.sticking_separation.unwrap(),
    );
    assert!(da > dsp && dsp > db, "{da} {dsp} {db}");
    // tapping starts once the rest separation is about the free amplitude
    assert!((da - 100e-9).abs() < 5e-9, "d_A = {da}");
}

#[test]
fn amplitude_collapses_before_the_rest_separation_reaches_zero() {
    let lm = landmarks(default_curve(), 0.9);
    let db = lm.sticking_separation.unwrap();
    assert!(db > 0.0, "d_B = {db}");
    let c = default_curve();
    let at = c
        .branch(Branch::Approach)
        .find(|p| (p.separation - db).abs() < 1e-15)
        .unwrap();
    assert!(at.amplitude < 0.05 * 100e-9);
}

/// The seed's Fig. 2 hysteresis: on a soft lever (C0 thickness, k = 2.1 N/m) with A₀ = 10 nm,
/// adhesion and the capillary bridge hold the tip on retraction where it was still tapping on
/// approach.
#[test]
fn retract_branch_differs_from_approach() {
    let params = TappingParams {
        free_amplitude: 10e-9,
        range_factor: 2.0,
        settle_cycles: Some(100),
        ..reduced()
    };
    let c = approach_curve(&setup(&["cantilever.thickness=2e-6"]), &params).unwrap();
    let app: Vec<_> = c.branch(Branch::Approach).collect();
    let max_diff = c
        .branch(Branch::Retract)
        .map(|r| {
            let a = app
                .iter()
                .find(|a| (a.separation - r.separation).abs() < 1e-15)
                .unwrap();
            (a.amplitude - r.amplitude).abs()
        })
        .fold(0.0, f64::max);
    assert!(max_diff > 0.1 * 10e-9, "max |ΔA| = {max_diff}");
}

#[test]
fn tenfold_tolerance_tightening_changes_amplitude_by_less_than_0_1_percent() {
    let s = setup(&[]);
    let a0 = 100e-9;
    let osc = Oscillator::from_setup(&s, a0, None);
    let ts = TipSurface::from_setup(&s);
    for d in [80e-9, 50e-9, 20e-9] {
        let amp = |tol: f64| {
            let mut state = LeverState::free(a0, osc.drive_angular_frequency);
            run_point(&osc, &ts, d, Branch::Approach, &mut state, 300, 20, tol, a0)
                .unwrap()
                .0
                .amplitude
        };
        let (coarse, fine) = (amp(1e-8), amp(1e-9));
        assert!(
            (fine / coarse - 1.0).abs() < 1e-3,
            "d = {d}: {coarse} vs {fine}"
        );
        // and the point is tapping, not free: A follows d
        assert!((coarse - d).abs() < 0.05 * a0, "d = {d}: A = {coarse}");
    }
}

#[test]
fn force_law_limits() {
    let ts = TipSurface::from_setup(&setup(&[]));
    let no = nanopush_physics::capillary::Bridge { formed: false };
    let yes = nanopush_physics::capillary::Bridge { formed: true };
    // out of contact: vdW only; the exact sphere–plane force is (2r/(D+2r))² = 0.907 of the
    // Derjaguin A·r/(6D²) at D = 0.1 r
    let d = 2e-9;
    let derjaguin = 1e-19 * 20e-9 / (6.0 * d * d);
    assert!((-ts.force(d, no) / derjaguin - 1.0).abs() < 0.1);
    // in contact with a bridge: F_cap,0 = 4πrγcos30° = 15.845 nN joins the held vdW
    let at_z0 = ts.force(0.4e-9, yes) - ts.force(0.4e-9, no);
    assert!(
        (-at_z0 / (4.0 * std::f64::consts::PI * 20e-9 * 0.0728 * 30f64.to_radians().cos()) - 1.0)
            .abs()
            < 1e-9
    );
    // 1 nm indentation: Hertz (4/3)E*√r·δ^1.5 with E* = 169 GPa/(2(1−0.27²))
    let e_star = 169e9 / (2.0 * (1.0 - 0.27 * 0.27));
    let hertz = 4.0 / 3.0 * e_star * (20e-9f64).sqrt() * (1e-9f64).powf(1.5);
    let rep = ts.force(0.4e-9 - 1e-9, no) - ts.force(0.4e-9, no);
    assert!((rep / hertz - 1.0).abs() < 1e-12);
}

/// The periodic orbit by shooting (the default) against MODEL.md §9.2 as written: 5·Q = 500
/// settling cycles from the previous point, then 20 lock-in cycles (on a 5 nm grid to keep
/// the reference affordable). Stated tolerance: |ΔA| ≤ 10⁻⁴·A₀, phase within 10⁻³ rad and
/// the peak force within 0.3 % (one lock-in period samples the peak at fewer phases than 20)
/// wherever A ≥ 0.1·A₀. Below that, at the sticking transition, the lever has coexisting
/// stable oscillations and the two continuations may settle on different ones.
#[test]
fn shooting_reproduces_the_settled_curve() {
    let s = setup(&[]);
    let a0 = 100e-9;
    let coarse = TappingParams {
        grid_step: 5e-9,
        ..TappingParams::model_defaults()
    };
    assert_eq!(coarse.settling, Settling::Shooting);
    let mut calls = Vec::new();
    let shot =
        approach_curve_with_progress(&s, &coarse, &mut |done, total| calls.push((done, total)))
            .unwrap();
    // progress: once per point, in order, ending at the total
    let total = shot.points.len();
    assert_eq!(calls, (1..=total).map(|k| (k, total)).collect::<Vec<_>>());
    let settled = approach_curve(
        &s,
        &TappingParams {
            settling: Settling::Cycles,
            ..coarse
        },
    )
    .unwrap();
    assert_eq!(settled.stats.shooting_points, 0);
    let mut compared = 0;
    for (a, b) in shot.points.iter().zip(&settled.points) {
        assert_eq!((a.separation, a.branch), (b.separation, b.branch));
        if a.amplitude.min(b.amplitude) < 0.1 * a0 {
            continue;
        }
        compared += 1;
        let at = format!("d = {:e} m {:?}", a.separation, a.branch);
        assert!(
            (a.amplitude - b.amplitude).abs() <= 1e-4 * a0,
            "{at}: A {:e} vs {:e}",
            a.amplitude,
            b.amplitude
        );
        assert!((a.phase - b.phase).abs() <= 1e-3, "{at}: phase");
        assert!(
            (a.peak_force - b.peak_force).abs() <= 3e-3 * b.peak_force + 1e-12,
            "{at}: F_peak {:e} vs {:e}",
            a.peak_force,
            b.peak_force
        );
    }
    assert!(compared > 50, "{compared} points compared");
    let (ls, lc) = (landmarks(&shot, 0.9), landmarks(&settled, 0.9));
    assert_eq!(ls.onset_separation, lc.onset_separation);
    assert_eq!(ls.sticking_separation, lc.sticking_separation);
    assert!((ls.setpoint_separation.unwrap() - lc.setpoint_separation.unwrap()).abs() < 1e-12);
    assert!((ls.slope.unwrap() - lc.slope.unwrap()).abs() < 1e-5);
    // the work: tens of periods per point on this coarse grid (a few on the default 0.5 nm
    // one, where the previous orbit is closer) instead of 520
    assert!(
        10 * shot.stats.cycles < settled.stats.cycles,
        "{:?} vs {:?}",
        shot.stats,
        settled.stats
    );
}
