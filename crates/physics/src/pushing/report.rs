//! Both closed forms of a constant-height push for one set-up (MODEL.md §6.3, §6.5), as one
//! plain value that serialises with the unit in every key (what `nanopush steady --json`
//! writes).

use super::{
    PushContext, ShearingPoint, SteadySliding, TipFriction, shearing_point_in, steady_sliding_in,
    tip_friction_ratio,
};
use crate::params::Setup;
use serde::{Serialize, Serializer};

/// The shearing point E and the steady sliding that continues from it, with the tip friction
/// and the heights they share. All values SI (angles in rad; serialised in degrees under
/// `_deg` keys).
///
/// Serialised keys: `tip_friction_ratio`, `tip_slip`, `pushing_height_m`,
/// `initial_contact_angle_deg`, `shearing` (`exists` and the keys of [`ShearingPoint`], every
/// value 0 when there is no shearing point) and `sliding` (the keys of [`SteadySliding`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SteadyReport {
    /// Tip friction ratio λ = f_t/N_t and slip direction used by both closed forms.
    #[serde(flatten)]
    pub tip: TipFriction,
    /// Pushing height z_b of the tip-sphere centre (§5.4), m.
    #[serde(rename = "pushing_height_m")]
    pub pushing_height: f64,
    /// Contact angle at first touch θ₀, rad.
    #[serde(rename = "initial_contact_angle_deg", serialize_with = "degrees")]
    pub initial_contact_angle: f64,
    /// The shearing point E (μ_s′, seed (16)–(17)); `None` when the tip rides over the
    /// particle before it shears.
    #[serde(serialize_with = "shearing_or_none")]
    pub shearing: Option<ShearingPoint>,
    /// Steady sliding (μ_s, seed (19)) continued from θ_E; [`SteadySliding::NONE`] without a
    /// shearing point.
    pub sliding: SteadySliding,
}

impl SteadyReport {
    /// The closed forms of `setup`: λ by `model.steady_tip` ([`tip_friction_ratio`]), the
    /// shearing point from the first-touch angle ([`shearing_point_in`]) and steady sliding
    /// continued from θ_E ([`steady_sliding_in`]). Without a shearing point the tip rides over
    /// the particle before it shears, so sliding does not exist either.
    pub fn new(setup: &Setup) -> Self {
        let ctx = PushContext::new(setup);
        let tip = tip_friction_ratio(setup);
        let shearing = shearing_point_in(&ctx, tip.lambda);
        let sliding = shearing.as_ref().map_or(SteadySliding::NONE, |e| {
            steady_sliding_in(&ctx, tip.lambda, e.contact_angle)
        });
        Self {
            tip,
            pushing_height: ctx.height,
            initial_contact_angle: ctx.initial_angle,
            shearing,
            sliding,
        }
    }
}

/// No shearing point: every value 0, as [`SteadySliding::NONE`] reports a missing steady state.
const NO_SHEARING: ShearingPoint = ShearingPoint {
    contact_angle: 0.0,
    normal_force: 0.0,
    tip_friction: 0.0,
    push_force: 0.0,
    push_force_z: 0.0,
    substrate_normal_force: 0.0,
    stage_travel: 0.0,
    stage_travel_linear: 0.0,
    deflection_y: 0.0,
    deflection_z: 0.0,
};

/// The shearing point with its `exists` flag in front of its keys.
#[derive(Serialize)]
struct Existing<'a> {
    exists: bool,
    #[serde(flatten)]
    point: &'a ShearingPoint,
}

fn shearing_or_none<S: Serializer>(e: &Option<ShearingPoint>, s: S) -> Result<S::Ok, S::Error> {
    Existing {
        exists: e.is_some(),
        point: e.as_ref().unwrap_or(&NO_SHEARING),
    }
    .serialize(s)
}

/// Serialises an angle given in rad as degrees.
pub(crate) fn degrees<S: Serializer>(rad: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f64(rad.to_degrees())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pushing::fixture::default_setup;

    /// The default push shears and then slides (MODEL.md §12.1: θ_E ≈ 35°); sliding needs
    /// less push than breaking loose (μ_s < μ_s′), and the shearing point is a state of the
    /// resting particle at its static limit F_p,y = μ_s′·N_s.
    #[test]
    fn default_push_shears_then_slides() {
        let s = default_setup();
        let r = SteadyReport::new(&s);
        let e = r.shearing.expect("the default push has a shearing point");
        assert!(r.sliding.exists);
        let theta = e.contact_angle.to_degrees();
        assert!((30.0..40.0).contains(&theta), "θ_E = {theta}°");
        let mu = s.friction.particle_substrate_static;
        assert!((e.push_force - mu * e.substrate_normal_force).abs() <= 1e-12 * e.push_force);
        assert!(r.sliding.push_force < e.push_force);
        assert!(r.initial_contact_angle > 0.0 && r.initial_contact_angle < e.contact_angle);
    }

    /// A soft lever with the tip slipping down (λ = −μ_t = −0.3) climbs over the particle: no
    /// shearing point and so no sliding.
    #[test]
    fn soft_lever_slipping_down_has_neither_state() {
        let mut s = default_setup();
        s.cantilever.thickness = 2e-6;
        s.model.steady_tip = crate::params::SteadyTip::Down;
        let r = SteadyReport::new(&s);
        assert_eq!(r.tip.lambda, -0.3);
        assert_eq!(r.tip.slip, Some(-1.0));
        assert!(r.shearing.is_none());
        assert_eq!(r.sliding, SteadySliding::NONE);
    }
}
