//! Steady sliding at constant height (MODEL.md §6.5, seed (19)).

use super::PushContext;
use super::closure::solve_closure;
use crate::params::Setup;
use serde::Serialize;

/// Steady sliding of the particle pushed at constant height. All values SI.
///
/// When `exists` is false (no admissible closure root: the tip climbs over the particle) every
/// other field is 0, so the struct stays NaN-free for reports. Serialises with the unit in
/// each key (`normal_force_n`, `tip_lag_y_m`, the angle in degrees as `contact_angle_deg`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SteadySliding {
    /// Whether an admissible steady state exists.
    pub exists: bool,
    /// Contact angle θ_ss, rad.
    #[serde(
        rename = "contact_angle_deg",
        serialize_with = "super::report::degrees"
    )]
    pub contact_angle: f64,
    /// Tip normal force F_n, N.
    #[serde(rename = "normal_force_n")]
    pub normal_force: f64,
    /// Tip friction on the particle f_t = λ·(F_n + F_ad,t), N.
    #[serde(rename = "tip_friction_n")]
    pub tip_friction: f64,
    /// Substrate friction normal force N_s, N.
    #[serde(rename = "substrate_normal_force_n")]
    pub substrate_normal_force: f64,
    /// Horizontal push F_p,y = μ_s·N_s, N.
    #[serde(rename = "push_force_n")]
    pub push_force: f64,
    /// Vertical push F_p,z, N.
    #[serde(rename = "push_force_z_n")]
    pub push_force_z: f64,
    /// Tip lag −δ_y, m (positive when the tip trails the base).
    #[serde(rename = "tip_lag_y_m")]
    pub tip_lag_y: f64,
    /// Apex deflection δ_y, m.
    #[serde(rename = "deflection_y_m")]
    pub deflection_y: f64,
    /// Apex deflection δ_z, m.
    #[serde(rename = "deflection_z_m")]
    pub deflection_z: f64,
    /// Measured force F_meas = k·δ_m with `model.sensor` (no offset, noise or drift), N.
    #[serde(rename = "measured_force_n")]
    pub measured_force: f64,
    /// Particle centre ahead of the base, y_p − y_b = δ_y + (R + r − δ_t)·cosθ_ss, m.
    #[serde(rename = "particle_offset_m")]
    pub particle_offset: f64,
    /// Particle deficit against a rigid follower, Δ_p = (R + r)·cosθ₀ − (y_p − y_b), m.
    #[serde(rename = "particle_deficit_m")]
    pub particle_deficit: f64,
}

impl SteadySliding {
    /// No steady state: `exists` false, every value 0.
    pub const NONE: SteadySliding = SteadySliding {
        exists: false,
        contact_angle: 0.0,
        normal_force: 0.0,
        tip_friction: 0.0,
        substrate_normal_force: 0.0,
        push_force: 0.0,
        push_force_z: 0.0,
        deflection_y: 0.0,
        deflection_z: 0.0,
        tip_lag_y: 0.0,
        measured_force: 0.0,
        particle_offset: 0.0,
        particle_deficit: 0.0,
    };
}

/// Steady sliding at constant height for the tip friction ratio λ.
///
/// Equations (seed (19) in the λ form): the closure of [`solve_closure`] with μ = μ_s (kinetic)
/// and Ω = 0, the admissible root nearest `continuation`; then
/// F_tip = (−F_p,y, −F_p,z), δ = C_lab·F_tip, y_t = y_b + δ_y,
/// y_p = y_t + (R + r − δ_t)·cosθ_ss, F_meas from the sensor model (MODEL.md §3.4) and
/// Δ_p = (R + r)·cosθ₀ − (y_p − y_b), which for rigid contacts is
/// −δ_y − (R + r)·(cosθ_ss − cosθ₀).
///
/// Symbols: λ = f_t/N_t (λ = s·μ_t for the seed's slipping tip), dimensionless; continuation
/// angle, rad (the angle at E, MODEL.md §6.5 step 4); θ₀ initial contact angle, rad.
///
/// Validity: quasi-static sliding with a kinetic substrate coefficient, no rolling. Once the tip
/// sticks every |λ| ≤ μ_t is an equilibrium, so θ_ss depends on the history (seed Fig. 17).
///
/// Source: seed (19); MODEL.md §6.5.
pub fn steady_sliding(setup: &Setup, lambda: f64, continuation_angle: f64) -> SteadySliding {
    steady_sliding_in(&PushContext::new(setup), lambda, continuation_angle)
}

/// [`steady_sliding`] on a prepared context.
pub fn steady_sliding_in(ctx: &PushContext, lambda: f64, continuation_angle: f64) -> SteadySliding {
    let Some(state) = solve_closure(ctx, ctx.mu_substrate_kinetic, lambda, continuation_angle)
    else {
        return SteadySliding::NONE;
    };
    let f = &state.forces;
    let theta = state.contact_angle;
    let r = ctx.contact_distance();
    let (delta_y, delta_z) = (state.deflection[0], state.deflection[1]);
    let particle_offset = delta_y + (r - state.tip_indentation) * theta.cos();
    SteadySliding {
        exists: true,
        contact_angle: theta,
        normal_force: f.normal_force,
        tip_friction: f.tip_friction,
        substrate_normal_force: f.substrate_normal_force,
        push_force: f.push_force_y,
        push_force_z: f.push_force_z,
        deflection_y: delta_y,
        deflection_z: delta_z,
        tip_lag_y: -delta_y,
        measured_force: ctx
            .lever
            .measured_force(ctx.sensor, -f.push_force_y, -f.push_force_z),
        particle_offset,
        particle_deficit: r * ctx.initial_angle.cos() - particle_offset,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pushing::fixture::{default_setup, rigid_setup};
    use crate::pushing::shearing::shearing_point;
    use crate::pushing::tip::tip_friction_ratio;
    use approx::assert_relative_eq;

    const DEG: f64 = std::f64::consts::PI / 180.0;

    /// λ = 0, rigid closure, rigid lever: θ_ss = θ₀ and F_n = μ_s·F_ad,s/(cosθ − μ_s·sinθ).
    #[test]
    fn frictionless_rigid_steady_state_is_seed_16_form() {
        let s = rigid_setup();
        let ctx = PushContext::new(&s);
        let t = 30.0 * DEG;
        let ss = steady_sliding(&s, 0.0, t);
        assert!(ss.exists);
        assert!((ss.contact_angle - t).abs() < 1e-10);
        let by_hand = 0.3 * ctx.adhesion_substrate / (t.cos() - 0.3 * t.sin());
        assert_relative_eq!(ss.normal_force, by_hand, max_relative = 1e-9);
        assert_relative_eq!(
            ss.push_force,
            0.3 * ss.substrate_normal_force,
            max_relative = 1e-12
        );
        assert!(ss.particle_deficit.abs() < 1e-15 && ss.tip_lag_y.abs() < 1e-15);
    }

    /// Rigid contacts: Δ_p = −δ_y − (R + r)(cosθ_ss − cosθ₀) (MODEL.md §6.5).
    #[test]
    fn rigid_deficit_formula() {
        let mut s = rigid_setup();
        s.cantilever.normal_stiffness = None;
        let ss = steady_sliding(&s, -0.3, 30.0 * DEG);
        assert!(ss.exists);
        let r = 262e-9;
        let expected = -ss.deflection_y - r * (ss.contact_angle.cos() - (30.0 * DEG).cos());
        assert_relative_eq!(ss.particle_deficit, expected, max_relative = 1e-12);
    }

    fn default_chain(s: &Setup) -> SteadySliding {
        let tip = tip_friction_ratio(s);
        let start = shearing_point(s, tip.lambda).map_or(30.0 * DEG, |e| e.contact_angle);
        steady_sliding(s, tip.lambda, start)
    }

    /// MODEL.md §12.1: "with t = 2 µm (k = 2.1 N/m) the tip rides over a 242 nm particle before
    /// it shears", while t = 4 µm slides. The closed forms agree for a frictionless tip and for
    /// a tip slipping down, but not for the default history rule: the stick phase makes the tip
    /// slip up (λ = +μ_t), which lowers F_n enough to shear at θ_E ≈ 36.8° and slide at
    /// θ_ss ≈ 34.1°.
    #[test]
    fn soft_lever_climbs_over() {
        let mut soft = default_setup();
        soft.cantilever.thickness = 2e-6;
        for lambda in [0.0, -0.3] {
            assert_eq!(shearing_point(&soft, lambda), None, "λ = {lambda}");
            assert!(
                shearing_point(&default_setup(), lambda).is_some(),
                "λ = {lambda}"
            );
        }
        assert_eq!(steady_sliding(&soft, -0.3, 30.0 * DEG), SteadySliding::NONE);
        assert!(steady_sliding(&default_setup(), -0.3, 30.0 * DEG).exists);
        // The default rule: the tip slips up, and the soft lever shears and slides.
        assert_eq!(tip_friction_ratio(&soft).lambda, 0.3);
        let Some(e) = shearing_point(&soft, 0.3) else {
            panic!("shears with the tip slipping up")
        };
        assert!((e.contact_angle / DEG - 36.75).abs() < 0.1);
        let ss = default_chain(&soft);
        assert!(ss.exists && (ss.contact_angle / DEG - 34.13).abs() < 0.1);
        assert!(default_chain(&default_setup()).exists);
    }

    /// Seed Fig. 16 (o = −1): tip lag and contact angle grow with the tilt φ.
    #[test]
    fn lag_and_angle_grow_with_tilt() {
        let mut previous: Option<SteadySliding> = None;
        for tilt in [0.0, 5.0, 10.0, 15.0, 20.0] {
            let mut s = default_setup();
            s.cantilever.tilt_deg = tilt;
            let ss = default_chain(&s);
            assert!(ss.exists, "slides at φ = {tilt}°");
            if let Some(p) = previous {
                assert!(ss.tip_lag_y > p.tip_lag_y, "lag grows at φ = {tilt}°");
                assert!(ss.contact_angle > p.contact_angle, "θ grows at φ = {tilt}°");
            }
            previous = Some(ss);
        }
    }
}
