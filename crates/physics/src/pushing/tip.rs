//! The tip friction ratio λ = f_t/N_t of the closed forms (`model.steady_tip`, MODEL.md §6.5)
//! and the linear stick phase it is taken from (MODEL.md §6.2, seed (15)).

use super::{PushContext, frame};
use crate::params::{Setup, SteadyTip};
use nalgebra::{Matrix2, Vector2};
use serde::Serialize;

/// The tip friction used by the closed forms. Serialises as `tip_friction_ratio` (λ) and
/// `tip_slip` (s, or null).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TipFriction {
    /// λ = f_t/N_t, dimensionless, |λ| ≤ μ_t.
    #[serde(rename = "tip_friction_ratio")]
    pub lambda: f64,
    /// The slip direction s (+1 up, −1 down) when the tip slips at its kinetic limit
    /// (λ = s·μ_t); `None` when λ is a sticking ratio (or given by `steady_tip = ratio`).
    #[serde(rename = "tip_slip")]
    pub slip: Option<f64>,
}

/// The force state of the linear stick phase at the shearing point (or its direction).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StickPhase {
    /// Contact angle of the stick phase (θ₀, held fixed), rad.
    pub contact_angle: f64,
    /// Tip normal force F_n at E, N (per metre of base travel when `shears` is false).
    pub normal_force: f64,
    /// Tip friction f_t at E, N (per metre of base travel when `shears` is false).
    pub tip_friction: f64,
    /// Push force F_p = (F_p,y, F_p,z) at E, N (per metre when `shears` is false).
    pub push_force: Vector2<f64>,
    /// `true` when the substrate reaches F_p,y = μ_s′·N_s along the stick path.
    pub shears: bool,
}

/// Compliance 1/k of an element, m/N; an element without a positive finite stiffness (Hertz at
/// zero load, a load below pull-off) is taken as rigid.
fn compliance(k: Option<f64>) -> f64 {
    k.filter(|k| k.is_finite() && *k > 0.0)
        .map_or(0.0, |k| 1.0 / k)
}

/// The linear series model of the stick phase at θ₀, taken to the shearing point E.
///
/// Equations: Δb = (C_lab + C_tp + C_ps)·F_p for a base advance Δb = (Δ, 0) at constant height,
/// C_tp = n̂n̂ᵀ/k_tn + τ̂τ̂ᵀ/k_tt, C_ps = diag(1/k_s, 1/k_sn); E is reached when
/// F_p,y = μ_s′·(F_ad,s − F_p,z). The stiffnesses are those at the loads at E
/// (L_s = −F_p,z, L_t = F_n), iterated to a fixed point (10⁻⁹ relative, at most 100 passes).
///
/// Symbols: C_lab planar lever compliance, m/N; k_tn, k_tt tip normal and Mindlin stiffnesses
/// (R*, selected contact model), N/m; k_s, k_sn substrate Mindlin and normal stiffnesses, N/m;
/// θ₀ initial contact angle, rad.
///
/// Validity: sticking tip and substrate, θ fixed at θ₀ (the `series_linear` stick model; the
/// geometry change before E is ignored). When u_y + μ_s′·u_z ≤ 0 for the force per unit advance
/// u, the substrate never shears on this path: `shears` is false and the forces are per metre.
///
/// Source: seed (15); MODEL.md §6.2.
pub fn stick_phase(ctx: &PushContext) -> StickPhase {
    let theta = ctx.initial_angle;
    let (n, t) = frame(theta);
    let mu = ctx.mu_substrate_static;
    let (mut load_s, mut load_t) = (0.0, 0.0);
    let mut state = StickPhase {
        contact_angle: theta,
        normal_force: 0.0,
        tip_friction: 0.0,
        push_force: Vector2::zeros(),
        shears: false,
    };
    for _ in 0..100 {
        let c_tp = n * n.transpose() * compliance(ctx.tip.normal_stiffness(load_t))
            + t * t.transpose() * compliance(ctx.tip.tangential_stiffness(load_t));
        let c_ps = Matrix2::from_diagonal(&Vector2::new(
            compliance(ctx.substrate.tangential_stiffness(load_s)),
            compliance(ctx.substrate.normal_stiffness(load_s)),
        ));
        let Some(stiffness) = (ctx.compliance + c_tp + c_ps).try_inverse() else {
            return state;
        };
        let per_metre = stiffness * Vector2::new(1.0, 0.0);
        let reach = per_metre[0] + mu * per_metre[1];
        let (push_force, shears) = if reach > 0.0 {
            (per_metre * (mu * ctx.adhesion_substrate / reach), true)
        } else {
            (per_metre, false)
        };
        let previous = state.normal_force;
        state = StickPhase {
            contact_angle: theta,
            normal_force: push_force.dot(&n),
            tip_friction: push_force.dot(&t),
            push_force,
            shears,
        };
        if !shears || (state.normal_force - previous).abs() <= 1e-9 * state.normal_force.abs() {
            break;
        }
        (load_s, load_t) = (-push_force[1], state.normal_force);
    }
    state
}

/// The tip friction ratio of the closed forms, `model.steady_tip`.
///
/// Rules:
/// - `up`: λ = +μ_t (s = +1); `down`: λ = −μ_t (s = −1);
/// - `ratio`: λ = `model.steady_tip_ratio` (slip `None`);
/// - `from_history` (no run available): the stick phase of [`stick_phase`]. If the tip cone
///   |f_t| ≤ μ_t′·N_t (N_t = F_n + F_ad,t) fails before E, the tip slips with s = sgn(f_t) and
///   λ = s·μ_t; otherwise λ is the sticking ratio f_t/N_t at E, clamped to |λ| ≤ μ_t.
///   Along the linear path f_t/F_n is constant and N_t grows with F_n, so the cone fails before
///   E exactly when it fails at E. Without a shear on the path the asymptotic ratio f_t/F_n is
///   used instead.
///
/// Symbols: μ_t, μ_t′ kinetic and static tip coefficients; f_t, N_t, N.
///
/// Source: MODEL.md §6.2, §6.5 (option `steady.tip`), §6.6 rule 3.
pub fn tip_friction_ratio(setup: &Setup) -> TipFriction {
    let ctx = PushContext::new(setup);
    let mu_t = ctx.mu_tip;
    match setup.model.steady_tip {
        SteadyTip::Up => TipFriction {
            lambda: mu_t,
            slip: Some(1.0),
        },
        SteadyTip::Down => TipFriction {
            lambda: -mu_t,
            slip: Some(-1.0),
        },
        SteadyTip::Ratio => TipFriction {
            lambda: setup.model.steady_tip_ratio,
            slip: None,
        },
        SteadyTip::FromHistory => from_stick_phase(&ctx, &stick_phase(&ctx)),
    }
}

fn from_stick_phase(ctx: &PushContext, stick: &StickPhase) -> TipFriction {
    let (f_n, f_t) = (stick.normal_force, stick.tip_friction);
    let (normal, ratio) = if stick.shears {
        let n_t = f_n + ctx.adhesion_tip;
        (n_t, f_t / n_t)
    } else {
        (f_n, f_t / f_n)
    };
    if normal <= 0.0 || !ratio.is_finite() || ratio.abs() > ctx.mu_tip_static {
        let s = if f_t < 0.0 { -1.0 } else { 1.0 };
        TipFriction {
            lambda: s * ctx.mu_tip,
            slip: Some(s),
        }
    } else {
        TipFriction {
            lambda: ratio.clamp(-ctx.mu_tip, ctx.mu_tip),
            slip: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pushing::fixture::default_setup;
    use approx::assert_relative_eq;

    /// Near-rigid contacts (moduli 10¹⁸ Pa) on C0 at φ = 10°, o = +1: the force per unit advance
    /// is ∝ (k·C_zz, −k·C_yz) = (0.957077, −0.205928) (check 23), so at θ₀ = 30°
    /// F_n ∝ 0.957077·cos30° + 0.205928·sin30° = 0.931818 and
    /// f_t ∝ 0.957077·sin30° − 0.205928·cos30° = 0.300199, scaled to reach
    /// F_p,y = 0.4·N_s: α·(0.957077 − 0.4·0.205928) = 0.4·F_ad,s.
    #[test]
    fn stick_phase_with_rigid_contacts_follows_check_23() {
        let mut s = default_setup();
        s.cantilever.thickness = 2e-6;
        s.cantilever.orient = 1;
        s.particle.youngs_modulus = 1e18;
        s.substrate.youngs_modulus = 1e18;
        s.tip.youngs_modulus = 1e18;
        let ctx = PushContext::new(&s);
        let stick = stick_phase(&ctx);
        assert!(stick.shears);
        let alpha = 0.4 * ctx.adhesion_substrate / (0.957077 - 0.4 * 0.205928);
        assert_relative_eq!(stick.normal_force, alpha * 0.931818, max_relative = 1e-4);
        assert_relative_eq!(stick.tip_friction, alpha * 0.300199, max_relative = 1e-4);
        // f_t/F_n = 0.322 > μ_t′ = 0.3, but with N_t = F_n + F_ad,t the tip still sticks.
        let tip = from_stick_phase(&ctx, &stick);
        assert_eq!(tip.slip, None);
        let n_t = alpha * 0.931818 + ctx.adhesion_tip;
        assert_relative_eq!(tip.lambda, alpha * 0.300199 / n_t, max_relative = 1e-4);
    }

    #[test]
    fn explicit_rules() {
        let mut s = default_setup();
        s.model.steady_tip = SteadyTip::Up;
        assert_eq!(
            tip_friction_ratio(&s),
            TipFriction {
                lambda: 0.3,
                slip: Some(1.0)
            }
        );
        s.model.steady_tip = SteadyTip::Down;
        assert_eq!(tip_friction_ratio(&s).lambda, -0.3);
        s.model.steady_tip = SteadyTip::Ratio;
        s.model.steady_tip_ratio = -0.1;
        assert_eq!(
            tip_friction_ratio(&s),
            TipFriction {
                lambda: -0.1,
                slip: None
            }
        );
    }

    /// The default lever (o = −1) drags the sticking tip up the particle (f_t/F_n ≈ 0.8 with the
    /// tip contact compliance dominating), so the tip slips up: λ = +μ_t.
    #[test]
    fn default_tip_slips_up() {
        let tip = tip_friction_ratio(&default_setup());
        assert_eq!(tip.slip, Some(1.0));
        assert_eq!(tip.lambda, 0.3);
    }
}
