//! The static-to-kinetic transition: linear slip weakening or a step, the stability criterion
//! of a spring-driven contact and the spring-block stick–slip estimates (MODEL.md §2.8, §6.4).

use crate::params::{FrictionHealing, FrictionTransition};

/// Friction coefficient after the slip u accumulated since the last stick.
///
/// Equations:
/// - `slip_weakening`: μ(u) = μ + (μ′ − μ)·max(0, 1 − u/D_c);
/// - `step`: μ(0) = μ′ and μ(u) = μ for any u > 0.
///
/// Symbols: μ kinetic and μ′ static coefficients, dimensionless; u slip, m (a path length,
/// so u ≤ 0 is treated as no slip); D_c slip-weakening length, m (D_c ≤ 0 gives the step).
///
/// Validity: with `friction.healing = instant` re-sticking restores μ′ (the caller resets
/// u); with `aging` the caller carries the [`equivalent_slip`] of the [`healed`] state. A
/// linear weakening law is the simplest rate-independent friction with a finite weakening
/// distance.
///
/// Source: Ida, J. Geophys. Res. 77, 3796 (1972); Palmer & Rice, Proc. R. Soc. A 332 (1973);
/// MODEL.md §2.8 (D_c = 5 nm default, a nanopush choice).
pub fn coefficient(
    transition: FrictionTransition,
    mu_kinetic: f64,
    mu_static: f64,
    slip: f64,
    weakening_length: f64,
) -> f64 {
    let remaining = 1.0 - weakened_fraction(transition, slip, weakening_length);
    mu_kinetic + (mu_static - mu_kinetic) * remaining
}

/// The weakened fraction w ∈ [0, 1] of the static excess μ′ − μ after the slip u since the
/// last stick, so that μ(u) = μ + (μ′ − μ)·(1 − w).
///
/// Equations: `slip_weakening`: w = clamp(u/D_c, 0, 1); `step`: w = 1 for u > 0, else 0.
/// Symbols: u slip, m; D_c slip-weakening length, m (D_c ≤ 0 gives the step).
/// Validity and source: those of [`coefficient`] (MODEL.md §2.8).
pub fn weakened_fraction(transition: FrictionTransition, slip: f64, weakening_length: f64) -> f64 {
    match transition {
        FrictionTransition::SlipWeakening if weakening_length > 0.0 => {
            (slip / weakening_length).clamp(0.0, 1.0)
        }
        _ => {
            if slip > 0.0 {
                1.0
            } else {
                0.0
            }
        }
    }
}

/// The slip that has weakened the contact by the fraction `weakened` (w, dimensionless):
/// u = w·D_c with slip weakening, m. With the step transition (or D_c ≤ 0) any slip weakens
/// fully, so the equivalent slip is 0 (the next slip starts from the threshold found by
/// [`static_coefficient`]).
///
/// Source: the inverse of [`weakened_fraction`] (MODEL.md §2.8).
pub fn equivalent_slip(
    transition: FrictionTransition,
    weakened: f64,
    weakening_length: f64,
) -> f64 {
    match transition {
        FrictionTransition::SlipWeakening if weakening_length > 0.0 => {
            weakened.clamp(0.0, 1.0) * weakening_length
        }
        _ => 0.0,
    }
}

/// The weakened fraction of a contact that re-stuck with the fraction `weakened` (w₀,
/// dimensionless) after the stick time `stuck_for` (t, s).
///
/// Equations:
/// - `instant`: w(t) = 0 — re-sticking restores μ′ at once (MODEL.md §2.8 as written);
/// - `aging`: w(t) = w₀·exp(−t/τ_h), τ_h = `healing_time` (s; τ_h ≤ 0 heals at once).
///
/// The static threshold of the stuck contact is then [`static_coefficient`]
/// μ + (μ′ − μ)·(1 − w(t)), and a new slip starts from the [`equivalent_slip`] of w(t).
///
/// Validity: a single-time-constant stand-in for the logarithmic ageing of static friction
/// (μ′ grows as ln t over 0.1–100 s of hold time at silica nano-contacts); it matters when a
/// sliding contact stops for much less than τ_h — e.g. the millisecond velocity reversals
/// of a closed-loop stage's position jitter, after which `instant` healing would demand the
/// full static force again and make the particle stick–slip, which the seed did not see.
///
/// Source: Dieterich, J. Geophys. Res. 77, 3690 (1972) (time-dependent static friction);
/// Li, Tian, Carpick & Szlufarska, Nature 480, 233 (2011) (nanoscale frictional ageing);
/// the exponential form and τ_h = 1 s default are nanopush choices (`friction.healing`).
pub fn healed(healing: FrictionHealing, weakened: f64, stuck_for: f64, healing_time: f64) -> f64 {
    match healing {
        FrictionHealing::Aging if healing_time > 0.0 => {
            weakened.clamp(0.0, 1.0) * (-stuck_for.max(0.0) / healing_time).exp()
        }
        _ => 0.0,
    }
}

/// Static coefficient of a contact whose static excess is weakened by the fraction
/// `weakened` (w, dimensionless): μ + (μ′ − μ)·(1 − w); μ′ at w = 0.
///
/// Symbols: μ kinetic and μ′ static coefficients, dimensionless. Source: MODEL.md §2.8 with
/// [`healed`].
pub fn static_coefficient(mu_kinetic: f64, mu_static: f64, weakened: f64) -> f64 {
    mu_kinetic + (mu_static - mu_kinetic) * (1.0 - weakened.clamp(0.0, 1.0))
}

/// Whether a contact driven through a spring slides stably under slip weakening.
///
/// Equation: stable ⇔ k_eq·D_c > (μ′ − μ)·N (the spring unloads faster than the friction
/// weakens, so no dynamic instability).
///
/// Symbols: k_eq equivalent driving stiffness, N/m; D_c weakening length, m; μ, μ′ kinetic
/// and static coefficients; N friction normal force (load + adhesion), N.
///
/// Validity: quasi-static drive, linear slip weakening. Otherwise stick–slip can follow.
///
/// Source: Dieterich (1979) / Ruina (1983) spring-slider stability, in the slip-weakening
/// form of e.g. Scholz, *The Mechanics of Earthquakes and Faulting* (2002) §2.3; MODEL.md §2.8.
pub fn sliding_is_stable(
    k_eq: f64,
    weakening_length: f64,
    mu_kinetic: f64,
    mu_static: f64,
    normal_force: f64,
) -> bool {
    k_eq * weakening_length > (mu_static - mu_kinetic) * normal_force
}

/// Spring-block stick–slip estimates (undamped drop from μ′ to μ).
///
/// Fields: the force falls from μ′N to (2μ − μ′)N (drop 2(μ′ − μ)N, N); the block slips
/// 2(μ′ − μ)N/k, m; one cycle takes ≈ 2(μ′ − μ)N/(k·V), s (the stick time, with the slip
/// itself taking ≈ π/ω ≪ it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StickSlip {
    /// Peak-to-trough force drop 2(μ′ − μ)·N, N.
    pub force_drop: f64,
    /// Slip per event 2(μ′ − μ)·N/k_eq, m.
    pub slip: f64,
    /// Period ≈ 2(μ′ − μ)·N/(k_eq·V), s (infinite for V = 0).
    pub period: f64,
}

/// Stick–slip of a block on a spring of stiffness k_eq pulled at speed V, `transition = step`.
///
/// Equations: see [`StickSlip`].
///
/// Symbols: k_eq, N/m; μ, μ′ kinetic and static coefficients; N normal force, N; V push
/// speed, m/s.
///
/// Validity: underdamped chain, step transition, μ′ > μ (else no stick–slip: all zero),
/// inertia of the block negligible against the stick time.
///
/// Source: Bowden & Tabor (1950) ch. 5; Persson, *Sliding Friction* (2000) §11; MODEL.md §6.4.
pub fn spring_block_stick_slip(
    k_eq: f64,
    mu_kinetic: f64,
    mu_static: f64,
    normal_force: f64,
    speed: f64,
) -> StickSlip {
    let force_drop = 2.0 * (mu_static - mu_kinetic).max(0.0) * normal_force;
    let slip = force_drop / k_eq;
    StickSlip {
        force_drop,
        slip,
        period: if slip == 0.0 { 0.0 } else { slip / speed },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const DC: f64 = 5e-9;

    #[test]
    fn slip_weakening_is_linear_then_flat() {
        let mu = |u| coefficient(FrictionTransition::SlipWeakening, 0.3, 0.4, u, DC);
        assert_relative_eq!(mu(0.0), 0.4, max_relative = 1e-15);
        assert_relative_eq!(mu(2.5e-9), 0.35, max_relative = 1e-14);
        assert_relative_eq!(mu(5e-9), 0.3, max_relative = 1e-15);
        assert_relative_eq!(mu(50e-9), 0.3, max_relative = 1e-15);
        assert_relative_eq!(mu(-1e-9), 0.4, max_relative = 1e-15);
    }

    #[test]
    fn step_drops_at_once() {
        let mu = |u| coefficient(FrictionTransition::Step, 0.3, 0.4, u, DC);
        assert_eq!(mu(0.0), 0.4);
        assert_relative_eq!(mu(1e-15), 0.3, max_relative = 1e-15);
        // A zero weakening length degenerates to the step.
        assert_relative_eq!(
            coefficient(FrictionTransition::SlipWeakening, 0.3, 0.4, 1e-15, 0.0),
            0.3,
            max_relative = 1e-15
        );
    }

    /// Ageing: after one healing time the weakened fraction is 1/e of its value at the stop,
    /// so the static threshold is μ + (μ′ − μ)(1 − w₀/e); instant healing gives μ′ at once;
    /// the equivalent slip inverts the weakening law, so a slip restarts where it stopped.
    #[test]
    fn ageing_recovers_the_static_excess_exponentially() {
        use FrictionHealing::{Aging, Instant};
        let w0 = weakened_fraction(FrictionTransition::SlipWeakening, 20e-9, DC);
        assert_eq!(w0, 1.0);
        assert_eq!(healed(Instant, w0, 1e-6, 1.0), 0.0);
        assert_eq!(healed(Aging, w0, 0.0, 1.0), 1.0);
        let w = healed(Aging, w0, 2.0, 2.0);
        assert_relative_eq!(w, (-1.0f64).exp(), max_relative = 1e-15);
        assert_relative_eq!(
            static_coefficient(0.3, 0.4, w),
            0.3 + 0.1 * (1.0 - (-1.0f64).exp()),
            max_relative = 1e-15
        );
        // τ_h ≤ 0 heals at once; a negative stick time is no stick time
        assert_eq!(healed(Aging, 0.7, 1e-3, 0.0), 0.0);
        assert_eq!(healed(Aging, 0.7, -1.0, 1.0), 0.7);
        // the slip that restarts from w continues the weakening law continuously
        for w in [0.0, 0.25, 0.6, 1.0] {
            let u = equivalent_slip(FrictionTransition::SlipWeakening, w, DC);
            assert_relative_eq!(
                coefficient(FrictionTransition::SlipWeakening, 0.3, 0.4, u, DC),
                static_coefficient(0.3, 0.4, w),
                max_relative = 1e-15
            );
        }
        assert_eq!(equivalent_slip(FrictionTransition::Step, 0.6, DC), 0.0);
        assert_eq!(weakened_fraction(FrictionTransition::Step, 1e-15, DC), 1.0);
    }

    #[test]
    fn stability_threshold() {
        // (μ′ − μ)·N = 0.1·217.6 nN = 21.76 nN; D_c = 5 nm: critical k = 4.352 N/m.
        assert!(sliding_is_stable(4.36, DC, 0.3, 0.4, 217.6e-9));
        assert!(!sliding_is_stable(4.34, DC, 0.3, 0.4, 217.6e-9));
    }

    #[test]
    fn spring_block_estimates() {
        // N = 200 nN, k = 10 N/m, V = 1 µm/s: drop 40 nN, slip 4 nm, period 4 ms.
        let s = spring_block_stick_slip(10.0, 0.3, 0.4, 200e-9, 1e-6);
        assert_relative_eq!(s.force_drop, 40e-9, max_relative = 1e-12);
        assert_relative_eq!(s.slip, 4e-9, max_relative = 1e-12);
        assert_relative_eq!(s.period, 4e-3, max_relative = 1e-12);
        // The force falls from μ′N = 80 nN to (2μ − μ′)N = 40 nN.
        assert_relative_eq!(
            0.4 * 200e-9 - s.force_drop,
            (2.0 * 0.3 - 0.4) * 200e-9,
            max_relative = 1e-12
        );
        assert_eq!(
            spring_block_stick_slip(10.0, 0.3, 0.3, 200e-9, 0.0).period,
            0.0
        );
    }
}
