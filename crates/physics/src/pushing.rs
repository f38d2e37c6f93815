//! Closed forms of pushing (MODEL.md §5.4, §6.2–6.3, §6.5): the pushing height, the tip
//! friction of the stick phase, the shearing point E (seed (15)–(17)) and steady sliding
//! (seed (19)).
//!
//! Frame (MODEL.md §1.3): local push axes (y along the push, z up), θ the elevation of the
//! tip-sphere centre seen from the particle centre, n̂ = (cosθ, −sinθ) from tip to particle,
//! τ̂ = (sinθ, cosθ) up and over the particle. The tip's force on the particle is
//! F_p = F_n·n̂ + f_t·τ̂; the force on the tip is F_tip = −F_p and the apex deflects by
//! δ = C_lab·F_tip (y–z block of the lab compliance).
//!
//! Both closed forms share one geometry closure ([`closure`]): the substrate is at its friction
//! limit (μ_s′ at shear, μ_s in sliding), the tip friction is a fixed fraction λ = f_t/N_t of
//! its normal force, and the contact angle θ follows from holding the base at the pushing
//! height z_b.
//!
//! - [`height`]: pushing height z_b and initial contact angle θ₀ (§5.4);
//! - [`closure`]: forces at the substrate limit and the constant-height closure G(θ) = 0;
//! - [`tip`]: the tip friction rule `model.steady_tip` and the stick phase of §6.2;
//! - [`shearing`]: the shearing point E and the base travel from first touch B (§6.3);
//! - [`steady`]: steady sliding (§6.5);
//! - [`report`]: both closed forms of a set-up in one serialisable [`SteadyReport`].

pub mod closure;
pub mod height;
pub mod report;
pub mod shearing;
pub mod steady;
pub mod tip;

pub use closure::{ClosureState, LimitForces, limit_forces, solve_closure};
pub use height::{initial_contact_angle, pushing_height};
pub use report::SteadyReport;
pub use shearing::{ShearingPoint, shearing_point, shearing_point_in};
pub use steady::{SteadySliding, steady_sliding, steady_sliding_in};
pub use tip::{StickPhase, TipFriction, stick_phase, tip_friction_ratio};

use crate::budget::{ForceBudget, contact_pairs};
use crate::cantilever::Cantilever;
use crate::contact::ContactPair;
use crate::params::{Closure, SensorModel, Setup};
use nalgebra::Matrix2;

/// Everything the closed forms need from a [`Setup`], computed once.
///
/// All fields SI. Build it with [`PushContext::new`]; the fields are public so that sweeps and
/// tests can modify a copy.
#[derive(Debug, Clone, PartialEq)]
pub struct PushContext {
    /// Particle radius R, m.
    pub particle_radius: f64,
    /// Tip apex radius r, m.
    pub tip_radius: f64,
    /// Total particle–substrate adhesion F_ad,s (MODEL.md §2.4), N.
    pub adhesion_substrate: f64,
    /// Total tip–particle adhesion F_ad,t, N.
    pub adhesion_tip: f64,
    /// Particle–substrate contact pair (R, selected contact model).
    pub substrate: ContactPair,
    /// Tip–particle contact pair (R*, selected contact model).
    pub tip: ContactPair,
    /// The cantilever.
    pub lever: Cantilever,
    /// Planar (y, z) apex compliance C_lab, m/N.
    pub compliance: Matrix2<f64>,
    /// Geometry closure, `model.closure`.
    pub closure: Closure,
    /// Deflection sensor, `model.sensor`.
    pub sensor: SensorModel,
    /// Pushing height z_b of the tip-sphere centre (§5.4), m.
    pub height: f64,
    /// Contact angle at the geometric first touch θ₀ (or from the fixed height), rad.
    pub initial_angle: f64,
    /// Zero-load substrate indentation δ_s0 of the selected contact model, m.
    pub substrate_indentation_zero_load: f64,
    /// Static particle–substrate coefficient μ_s′.
    pub mu_substrate_static: f64,
    /// Kinetic particle–substrate coefficient μ_s.
    pub mu_substrate_kinetic: f64,
    /// Kinetic tip–particle coefficient μ_t.
    pub mu_tip: f64,
    /// Static tip–particle coefficient μ_t′.
    pub mu_tip_static: f64,
}

impl PushContext {
    /// Collects the radii, adhesion totals, contact pairs, compliance and heights of a set-up.
    pub fn new(setup: &Setup) -> Self {
        let budget = ForceBudget::compute(setup);
        let (substrate, tip) = contact_pairs(setup);
        let lever = Cantilever::from_params(&setup.cantilever);
        let f = &setup.friction;
        Self {
            particle_radius: setup.particle.radius,
            tip_radius: setup.tip.radius,
            adhesion_substrate: budget.particle_substrate.adhesion_total,
            adhesion_tip: budget.tip_particle.adhesion_total,
            substrate,
            tip,
            lever,
            compliance: lever.planar_compliance(),
            closure: setup.model.closure,
            sensor: setup.model.sensor,
            height: pushing_height(setup),
            initial_angle: initial_contact_angle(setup),
            substrate_indentation_zero_load: height::zero_load_indentation(&substrate),
            mu_substrate_static: f.particle_substrate_static,
            mu_substrate_kinetic: f.particle_substrate_kinetic,
            mu_tip: f.tip_particle,
            mu_tip_static: f.tip_particle_static,
        }
    }

    /// Contact distance R + r, m.
    pub fn contact_distance(&self) -> f64 {
        self.particle_radius + self.tip_radius
    }
}

/// The unit normal n̂ = (cosθ, −sinθ) and tangent τ̂ = (sinθ, cosθ) in (y, z), MODEL.md §1.3.
pub(crate) fn frame(theta: f64) -> (nalgebra::Vector2<f64>, nalgebra::Vector2<f64>) {
    let (s, c) = theta.sin_cos();
    (nalgebra::Vector2::new(c, -s), nalgebra::Vector2::new(s, c))
}

#[cfg(test)]
pub(crate) mod fixture {
    //! The default scenario (`scenarios/default.toml`, MODEL.md §12.1), read by the TOML parser
    //! so the defaults live in one file.
    use crate::params::Setup;

    pub(crate) fn default_setup() -> Setup {
        match toml::from_str(include_str!("../../../scenarios/default.toml")) {
            Ok(setup) => setup,
            Err(e) => panic!("scenarios/default.toml does not parse: {e}"),
        }
    }

    /// Rigid closure and an (effectively) rigid lever, for analytic checks.
    pub(crate) fn rigid_setup() -> Setup {
        let mut s = default_setup();
        s.model.closure = crate::params::Closure::Rigid;
        s.cantilever.normal_stiffness = Some(1e12);
        s
    }
}
