//! The constants of one push, derived once from a validated [`Setup`]: geometry, contact
//! pairs, adhesion totals, friction, cantilever compliance and mass (MODEL.md §2, §3, §6).

use nalgebra::{Matrix2, Matrix3, Vector2};
use nanopush_physics::budget::{ForceBudget, contact_pairs};
use nanopush_physics::cantilever::Cantilever;
use nanopush_physics::contact::ContactPair;
use nanopush_physics::params::{
    FrictionHealing, FrictionTransition, PivotPressure, SensorModel, Setup,
};

/// Everything the push dynamics needs that does not change during a run. SI units.
#[derive(Debug, Clone)]
pub struct Plant {
    /// Particle radius R, m.
    pub particle_radius: f64,
    /// Tip radius r, m.
    pub tip_radius: f64,
    /// Tip–particle contact pair (R*, E*_tp, W).
    pub tip_pair: ContactPair,
    /// Particle–substrate contact pair (R, E*_ps, W).
    pub substrate_pair: ContactPair,
    /// Total tip–particle adhesion F_ad,t, N (MODEL.md §2.4).
    pub adhesion_tip: f64,
    /// Total particle–substrate adhesion F_ad,s, N.
    pub adhesion_substrate: f64,
    /// Kinetic / static particle–substrate friction μ_s, μ_s′.
    pub mu_substrate: (f64, f64),
    /// Kinetic / static tip–particle friction μ_t, μ_t′.
    pub mu_tip: (f64, f64),
    /// Static-to-kinetic transition.
    pub transition: FrictionTransition,
    /// Slip-weakening length D_c, m.
    pub weakening_length: f64,
    /// Static-friction recovery after a slip (`friction.healing`).
    pub healing: FrictionHealing,
    /// Healing time τ_h, s (`friction.healing_time`).
    pub healing_time: f64,
    /// The cantilever.
    pub lever: Cantilever,
    /// Planar (y, z) lab compliance C_lab, m/N.
    pub compliance: Matrix2<f64>,
    /// Planar lab stiffness K_lab = C_lab⁻¹, N/m.
    pub stiffness: Matrix2<f64>,
    /// Effective tip mass m_t, kg.
    pub tip_mass: f64,
    /// Cantilever damping c, N·s/m.
    pub damping: f64,
    /// Sensor model of the measured force.
    pub sensor: SensorModel,
    /// Whether the particle may roll (`push.rolling = on`).
    pub rolling: bool,
    /// Rolling-resistance arm ξ, m.
    pub rolling_arm: f64,
    /// Smallest stable tip contact radius (displacement-control pull-off), m.
    pub tip_radius_min: f64,
    /// Zero-load substrate indentation δ_s0, m.
    pub substrate_indentation0: f64,
    /// Tilted lab compliance C_lab (x, y, z; lever along y), m/N (MODEL.md §3.3).
    pub lab_compliance: Matrix3<f64>,
    /// Pivot-torque factor χ of M_piv = χ·μ·N_s·a_s: 2/3 (uniform pressure) or 3π/16
    /// (Hertzian), dimensionless (MODEL.md §6.4).
    pub pivot_factor: f64,
}

impl Plant {
    /// Derives the plant of a set-up. `None` when the cantilever compliance is singular
    /// (zero tip height at zero tilt), which validation already excludes.
    pub fn new(setup: &Setup) -> Option<Plant> {
        let (substrate_pair, tip_pair) = contact_pairs(setup);
        let budget = ForceBudget::compute(setup);
        let lever = Cantilever::from_params(&setup.cantilever);
        let compliance = lever.planar_compliance();
        let stiffness = lever.planar_stiffness()?;
        let f = &setup.friction;
        Some(Plant {
            particle_radius: setup.particle.radius,
            tip_radius: setup.tip.radius,
            tip_radius_min: tip_pair.min_stable_radius(),
            substrate_indentation0: substrate_pair.indentation(0.0).unwrap_or(0.0),
            tip_pair,
            substrate_pair,
            adhesion_tip: budget.tip_particle.adhesion_total,
            adhesion_substrate: budget.particle_substrate.adhesion_total,
            mu_substrate: (f.particle_substrate_kinetic, f.particle_substrate_static),
            mu_tip: (f.tip_particle, f.tip_particle_static),
            transition: f.transition,
            rolling: setup.push.rolling == nanopush_physics::params::Switch::On,
            rolling_arm: f.rolling_arm,
            weakening_length: f.slip_weakening_length,
            healing: f.healing,
            healing_time: f.healing_time,
            tip_mass: lever.effective_mass(),
            damping: lever.damping(),
            lab_compliance: lever.lab_compliance(),
            pivot_factor: match setup.model.pivot_pressure {
                PivotPressure::Uniform => 2.0 / 3.0,
                PivotPressure::Hertzian => 3.0 * std::f64::consts::PI / 16.0,
            },
            lever,
            compliance,
            stiffness,
            sensor: setup.model.sensor,
        })
    }

    /// Sum of the radii R + r, m.
    pub fn contact_distance(&self) -> f64 {
        self.particle_radius + self.tip_radius
    }

    /// Measured force F_meas = k·δ_m for the tip force `f_tip` (lab y, z), N (MODEL.md §3.4),
    /// before offset, noise and drift.
    pub fn measured_force(&self, f_tip: Vector2<f64>) -> f64 {
        self.lever.measured_force(self.sensor, f_tip.x, f_tip.y)
    }

    /// The tip's torque about the substrate contact point with the tip slipping down,
    /// T_roll = R·[F_n·cosθ + f_t·(1 + sinθ)], f_t = −μ_t·N_t (MODEL.md §6.6), N·m.
    pub fn rolling_torque(&self, normal_force: f64, theta: f64) -> f64 {
        let f_t = -self.mu_tip.0 * (normal_force + self.adhesion_tip);
        self.particle_radius * (normal_force * theta.cos() + f_t * (1.0 + theta.sin()))
    }

    /// Substrate friction coefficient after the slip `u` since the last stick (MODEL.md §2.8).
    pub fn substrate_coefficient(&self, slip: f64) -> f64 {
        nanopush_physics::friction::coefficient(
            self.transition,
            self.mu_substrate.0,
            self.mu_substrate.1,
            slip,
            self.weakening_length,
        )
    }

    /// Weakened fraction w of the substrate contact after the slip `slip` (m) since the last
    /// stick (`nanopush_physics::friction::weakened_fraction`).
    pub fn substrate_weakening(&self, slip: f64) -> f64 {
        nanopush_physics::friction::weakened_fraction(self.transition, slip, self.weakening_length)
    }

    /// The weakened fraction of a substrate contact that stuck with `weakened` (w₀) at time
    /// `since` (s), at time `t` (s) (`nanopush_physics::friction::healed`).
    pub fn substrate_healed(&self, weakened: f64, since: f64, t: f64) -> f64 {
        nanopush_physics::friction::healed(self.healing, weakened, t - since, self.healing_time)
    }

    /// Static substrate coefficient at time `t` (s) of a contact that stuck with the
    /// weakening `weakened` (w₀) at `since` (s): μ_s + (μ_s′ − μ_s)·(1 − w(t)), w(t) its
    /// [`Self::substrate_healed`] weakening (`nanopush_physics::friction::static_coefficient`).
    pub fn substrate_static(&self, weakened: f64, since: f64, t: f64) -> f64 {
        nanopush_physics::friction::static_coefficient(
            self.mu_substrate.0,
            self.mu_substrate.1,
            self.substrate_healed(weakened, since, t),
        )
    }

    /// The slip (m) a slide starting at time `t` (s) starts from, for a contact that stuck
    /// with the weakening `weakened` (w₀) at `since` (s): the equivalent slip of its healed
    /// weakening, so that μ is continuous (`nanopush_physics::friction::equivalent_slip`).
    pub fn substrate_restart_slip(&self, weakened: f64, since: f64, t: f64) -> f64 {
        nanopush_physics::friction::equivalent_slip(
            self.transition,
            self.substrate_healed(weakened, since, t),
            self.weakening_length,
        )
    }
}
