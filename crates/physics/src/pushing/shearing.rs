//! The shearing point E, where the resting particle reaches its static friction limit
//! (MODEL.md §6.3, seed (16)–(17)), and the base travel from first touch B to E.

use super::closure::solve_closure;
use super::{PushContext, frame};
use crate::params::{Closure, Setup};
use nalgebra::{Matrix2, Vector2};
use serde::Serialize;

/// The state at the shearing point E. All values SI; serialises with the unit in each key
/// (`normal_force_n`, `stage_travel_m`, the angle in degrees as `contact_angle_deg`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ShearingPoint {
    /// Contact angle θ_E, rad.
    #[serde(
        rename = "contact_angle_deg",
        serialize_with = "super::report::degrees"
    )]
    pub contact_angle: f64,
    /// Tip normal force F_n,E, N.
    #[serde(rename = "normal_force_n")]
    pub normal_force: f64,
    /// Tip friction on the particle f_t = λ·(F_n + F_ad,t), N.
    #[serde(rename = "tip_friction_n")]
    pub tip_friction: f64,
    /// Horizontal push F_p,y = μ_s′·N_s, N.
    #[serde(rename = "push_force_n")]
    pub push_force: f64,
    /// Vertical push F_p,z, N (substrate load L_s = −F_p,z).
    #[serde(rename = "push_force_z_n")]
    pub push_force_z: f64,
    /// Substrate friction normal force N_s = F_ad,s − F_p,z, N.
    #[serde(rename = "substrate_normal_force_n")]
    pub substrate_normal_force: f64,
    /// Base travel from the geometric first touch B to E, from the geometry, m.
    #[serde(rename = "stage_travel_m")]
    pub stage_travel: f64,
    /// The seed's linear sticking offset Δ_st = F_n,E/(k_N·cosθ_E), m.
    #[serde(rename = "stage_travel_linear_m")]
    pub stage_travel_linear: f64,
    /// Apex deflection δ_y, m.
    #[serde(rename = "deflection_y_m")]
    pub deflection_y: f64,
    /// Apex deflection δ_z, m.
    #[serde(rename = "deflection_z_m")]
    pub deflection_z: f64,
}

/// The shearing point E at constant height for the tip friction ratio λ.
///
/// Equations: the closure of [`solve_closure`] with μ = μ_s′, continued from the first-touch
/// angle θ_B (θ₀, or the fixed-height angle). The particle is still at its initial position up
/// to the elastic substrate shift u_s = F_p,y/k_s (compliant closure only). The base travel
/// follows from y_p − y_t = (R + r − δ_t)·cosθ and y_t = y_b + δ_y:
///
/// ```text
/// stage_travel = (R + r)·cosθ_B − (R + r − δ_t)·cosθ_E − δ_y + F_p,y/k_s
/// stage_travel_linear = F_n,E/(k_N·cosθ_E),  1/k_N = n̂ᵀ(C_lab + C_ps)n̂ + 1/k_tn
/// ```
///
/// with C_ps = diag(1/k_s, 1/k_sn) and the stiffnesses at the loads at E (the rigid closure
/// takes the contacts as rigid: C_ps = 0, 1/k_tn = 0, u_s = 0).
///
/// Symbols: λ = f_t/N_t (see [`super::tip_friction_ratio`]); R, r radii, m; δ_t tip indentation,
/// m; δ = C_lab·F_tip apex deflection, m; k_s, k_sn substrate Mindlin and normal stiffnesses,
/// k_tn tip normal stiffness, N/m.
///
/// Validity: quasi-static constant-height push from rest. The linear Δ_st is the seed's
/// frictionless-tip form: it ignores the angle change, the tip friction and the zero-load
/// offsets of the JKR indentations, so it differs from `stage_travel` by those.
/// `None` when the closure has no admissible root: the tip rides over the particle before the
/// substrate shears (seed (17): Λ(θ_E) > 0 is part of admissibility, since F_n < 0 beyond).
///
/// Source: seed (15)–(17); MODEL.md §6.2–6.3.
pub fn shearing_point(setup: &Setup, lambda: f64) -> Option<ShearingPoint> {
    shearing_point_in(&PushContext::new(setup), lambda)
}

/// [`shearing_point`] on a prepared context.
pub fn shearing_point_in(ctx: &PushContext, lambda: f64) -> Option<ShearingPoint> {
    let state = solve_closure(ctx, ctx.mu_substrate_static, lambda, ctx.initial_angle)?;
    let f = &state.forces;
    let theta = state.contact_angle;
    let load_s = state.substrate_load();
    let stiffness = |k: Option<f64>| k.filter(|k| k.is_finite() && *k > 0.0);
    let (c_ps, tip_compliance, substrate_shift) = match ctx.closure {
        Closure::Rigid => (Matrix2::zeros(), 0.0, 0.0),
        Closure::Compliant => {
            let k_s = stiffness(ctx.substrate.tangential_stiffness(load_s))?;
            let k_sn = stiffness(ctx.substrate.normal_stiffness(load_s))?;
            let k_tn = stiffness(ctx.tip.normal_stiffness(f.normal_force))?;
            (
                Matrix2::from_diagonal(&Vector2::new(1.0 / k_s, 1.0 / k_sn)),
                1.0 / k_tn,
                f.push_force_y / k_s,
            )
        }
    };
    let (n, _) = frame(theta);
    let normal_compliance = n.dot(&((ctx.compliance + c_ps) * n)) + tip_compliance;
    let r = ctx.contact_distance();
    Some(ShearingPoint {
        contact_angle: theta,
        normal_force: f.normal_force,
        tip_friction: f.tip_friction,
        push_force: f.push_force_y,
        push_force_z: f.push_force_z,
        substrate_normal_force: f.substrate_normal_force,
        stage_travel: r * ctx.initial_angle.cos()
            - (r - state.tip_indentation) * theta.cos()
            - state.deflection[0]
            + substrate_shift,
        stage_travel_linear: f.normal_force * normal_compliance / theta.cos(),
        deflection_y: state.deflection[0],
        deflection_z: state.deflection[1],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pushing::fixture::{default_setup, rigid_setup};
    use approx::assert_relative_eq;

    const DEG: f64 = std::f64::consts::PI / 180.0;

    /// Rigid closure, frictionless tip, rigid lever: θ_E = θ₀, F_n,E = μ′F_ad,s/(cosθ − μ′sinθ)
    /// (seed (16) by hand) and no base travel.
    #[test]
    fn rigid_frictionless_shear_is_seed_16() {
        let s = rigid_setup();
        let ctx = PushContext::new(&s);
        let Some(e) = shearing_point(&s, 0.0) else {
            panic!("pushable at 30°")
        };
        let t = 30.0 * DEG;
        assert!((e.contact_angle - t).abs() < 1e-10);
        let by_hand = 0.4 * ctx.adhesion_substrate / (t.cos() - 0.4 * t.sin());
        assert_relative_eq!(e.normal_force, by_hand, max_relative = 1e-9);
        assert_relative_eq!(e.push_force, by_hand * t.cos(), max_relative = 1e-9);
        assert!(e.stage_travel.abs() < 1e-15);
    }

    /// With rigid contacts and a stiff lever (k = 1000 N/m) the geometric travel
    /// −δ_y + (R + r)(cosθ₀ − cosθ_E) equals, to first order in the deflection, the seed's
    /// Δ_st = F_n·n̂ᵀC_lab·n̂/cosθ = −δ_y + tanθ·δ_z.
    #[test]
    fn geometric_travel_matches_the_linear_offset_for_small_deflection() {
        let mut s = rigid_setup();
        s.cantilever.normal_stiffness = Some(1e3);
        let Some(e) = shearing_point(&s, 0.0) else {
            panic!("pushable")
        };
        assert!(e.stage_travel > 0.0);
        assert_relative_eq!(e.stage_travel, e.stage_travel_linear, max_relative = 1e-2);
        assert_relative_eq!(
            e.stage_travel_linear,
            -e.deflection_y + e.contact_angle.tan() * e.deflection_z,
            max_relative = 1e-12
        );
    }

    /// Default set-up (k = 16.9 N/m, tip slipping up, λ = +0.3): E exists above θ₀ with
    /// F_p,y = μ_s′·N_s.
    #[test]
    fn default_shearing_point() {
        let s = default_setup();
        let Some(e) = shearing_point(&s, 0.3) else {
            panic!("the default set-up shears")
        };
        assert!(e.contact_angle > 30.0 * DEG && e.contact_angle < 40.0 * DEG);
        assert_relative_eq!(
            e.push_force,
            0.4 * e.substrate_normal_force,
            max_relative = 1e-12
        );
        assert!(e.stage_travel > 0.0 && e.stage_travel_linear > 0.0);
    }
}
