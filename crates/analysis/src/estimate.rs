//! Friction and adhesion estimates from the shearing and sliding forces (MODEL.md §6.3, §6.5).
//!
//! The measured force at E and the mean force of the sliding segment are mapped to the force
//! state (F_p,y, F_p,z) by the inverted closure of [`crate::predict`]. The substrate limit at E
//! is F_p,y,E = μ_s′·N_s,E and in sliding F_p,y = μ_s·N_s, with N_s = F_ad,s − F_p,z (seed (16),
//! (19)). Two equations, three unknowns (μ_s′, μ_s, F_ad,s): each estimate takes the model's
//! value of one unknown:
//! - μ_s′ = F_p,y,E/(F_ad,s − F_p,z,E) and μ_s = F_p,y,sl/(F_ad,s − F_p,z,sl) with the model's
//!   adhesion F_ad,s (MODEL.md §2.4);
//! - F_ad,s = F_p,y,E/μ_s′ + F_p,z,E with the model's μ_s′.
//!
//! Model-free: the ratio F_meas,sl/F_meas,E, which is μ_s/μ_s′ when N_s is the same at E and in
//! sliding.

use crate::predict::Predictor;
use serde::Serialize;

/// The estimates. Forces in N, coefficients dimensionless.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FrictionEstimate {
    /// Static particle–substrate coefficient μ_s′ given the model's adhesion.
    pub static_coefficient: f64,
    /// Kinetic coefficient μ_s given the model's adhesion (`None` without a sliding force).
    pub kinetic_coefficient: Option<f64>,
    /// Particle–substrate adhesion F_ad,s given the model's μ_s′, N.
    pub adhesion_n: f64,
    /// Sliding over shearing measured force F_sl/F_E (model-free).
    pub force_ratio: Option<f64>,
}

/// One line: μ_s′ (and μ_s) with the model's adhesion, F_ad,s in nN with the model's μ_s′, and
/// the model-free force ratio.
impl std::fmt::Display for FrictionEstimate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "friction (model adhesion): mu_s' = {:.3}",
            self.static_coefficient
        )?;
        if let Some(m) = self.kinetic_coefficient {
            write!(f, ", mu_s = {m:.3}")?;
        }
        write!(
            f,
            "; adhesion (model mu_s'): F_ad,s = {:.1} nN",
            self.adhesion_n * 1e9
        )?;
        if let Some(r) = self.force_ratio {
            write!(f, "; F_slide/F_E = {r:.3}")?;
        }
        Ok(())
    }
}

/// Estimates from the measured force at E (N) and the mean sliding force (N), baseline removed.
/// `adhesion_model` is F_ad,s (N) and `static_model` μ_s′ of the set-up the predictor was built
/// from. `None` when the forces map to no state with N_s > 0.
pub fn estimate_friction(
    predictor: &Predictor,
    shear_force_n: f64,
    sliding_force_n: Option<f64>,
    adhesion_model: f64,
    static_model: f64,
) -> Option<FrictionEstimate> {
    let e = predictor.state(shear_force_n)?;
    let normal_e = adhesion_model - e.push_force_z_n;
    if normal_e <= 0.0 || static_model <= 0.0 {
        return None;
    }
    let kinetic = sliding_force_n.and_then(|f| {
        let s = predictor.state(f)?;
        let normal = adhesion_model - s.push_force_z_n;
        (normal > 0.0).then_some(s.push_force_y_n / normal)
    });
    Some(FrictionEstimate {
        static_coefficient: e.push_force_y_n / normal_e,
        kinetic_coefficient: kinetic,
        adhesion_n: e.push_force_y_n / static_model + e.push_force_z_n,
        force_ratio: sliding_force_n
            .filter(|_| shear_force_n != 0.0)
            .map(|f| f / shear_force_n),
    })
}
