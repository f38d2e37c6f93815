//! Beam stiffnesses and point-mass dynamics of the apex (MODEL.md §3.1) \[std\].
//!
//! Euler–Bernoulli cantilever of rectangular section with a rigid tip of height h, loaded at the
//! apex; axial compliance is neglected. Every apex stiffness is k divided by a dimensionless
//! geometric ratio, so a directly given k (the override) rescales them all consistently.
//! Sources: Butt, Cappella & Kappl, Surf. Sci. Rep. 59 (2005) 1; Sader, Rev. Sci. Instrum.
//! 70 (1999) 3967 for the rectangular-beam constants.

use super::Cantilever;
use std::f64::consts::PI;

/// First-mode eigenvalue constant of a clamped–free beam: f₀ = 0.1615·(t/L²)·√(E/ρ),
/// i.e. (1.8751²/2π)/√12.
const RESONANCE_COEFFICIENT: f64 = 0.1615;

impl Cantilever {
    /// Normal (bending) stiffness at the free end, k = E_c·w·t³/(4L³), N/m, unless overridden.
    ///
    /// Symbols: E_c Young's modulus (Pa); w width, t thickness, L length (m).
    /// Valid for a slender beam (L ≫ w ≫ t) with the force at the free end, small deflection.
    /// Source: Butt, Cappella & Kappl (2005); MODEL.md §3.1.
    pub fn normal_stiffness(&self) -> f64 {
        self.k_override.unwrap_or_else(|| {
            self.youngs_modulus * self.width * self.thickness.powi(3) / (4.0 * self.length.powi(3))
        })
    }

    /// Shear modulus G_c = E_c/(2(1 + ν_c)), Pa (isotropic material).
    pub fn shear_modulus(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// k/k_tor = (3/2)(1 + ν_c)(h/L)²: torsion of the beam referred to the apex, relative to k.
    pub(super) fn torsion_ratio(&self) -> f64 {
        1.5 * (1.0 + self.poisson_ratio) * self.tip_ratio().powi(2)
    }

    /// k/k_lat = (t/w)²: in-plane (sideways) bending relative to normal bending.
    pub(super) fn lateral_ratio(&self) -> f64 {
        self.aspect_ratio().powi(2)
    }

    /// Lateral (in-plane) bending stiffness at the free end, k_lat = E_c·t·w³/(4L³) = k·(w/t)²,
    /// N/m.
    ///
    /// Valid for w ≪ L (sideways Euler–Bernoulli bending). With a k override it scales with k.
    /// Source: Butt, Cappella & Kappl (2005); MODEL.md §3.1.
    pub fn lateral_stiffness(&self) -> f64 {
        self.normal_stiffness() / self.lateral_ratio()
    }

    /// Torsional stiffness referred to the apex, k_tor = G_c·w·t³/(3·L·h²)
    /// = k/((3/2)(1 + ν_c)(h/L)²), N/m: a sideways force at depth h twists the beam.
    ///
    /// Symbols: G_c shear modulus (Pa); h tip height (m). Valid for w ≫ t (thin-plate torsion
    /// constant w·t³/3). Infinite for h = 0. Source: Butt, Cappella & Kappl (2005);
    /// MODEL.md §3.1.
    pub fn torsion_stiffness_apex(&self) -> f64 {
        self.normal_stiffness() / self.torsion_ratio()
    }

    /// Lateral (x) stiffness at the apex, torsion and lateral bending in series,
    /// 1/k_x = 1/k_tor + 1/k_lat, i.e. k_x = k/c_xx, N/m.
    ///
    /// Source: MODEL.md §3.1–3.2.
    pub fn lateral_stiffness_apex(&self) -> f64 {
        self.normal_stiffness() / self.body_terms().c_xx
    }

    /// Longitudinal (y′) stiffness at the apex with z′ free, k_long = k·L²/(3h²) = k/a_y, N/m:
    /// a force along the beam at depth h bends it through the end moment h·F.
    ///
    /// Valid for h ≪ L, axial beam compliance neglected. Infinite for h = 0.
    /// Source: MODEL.md §3.1; Butt, Cappella & Kappl (2005).
    pub fn longitudinal_stiffness_apex(&self) -> f64 {
        self.normal_stiffness() / self.body_terms().a_y
    }

    /// Fundamental flexural resonance f₀ = 0.1615·(t/L²)·√(E_c/ρ_c), Hz, unless overridden.
    ///
    /// Symbols: ρ_c density (kg/m³). Valid in vacuum or air for a uniform beam; the tip mass is
    /// neglected. Source: Sader (1999); MODEL.md §3.1.
    pub fn resonance_frequency(&self) -> f64 {
        self.f0_override.unwrap_or_else(|| {
            RESONANCE_COEFFICIENT * self.thickness / self.length.powi(2)
                * (self.youngs_modulus / self.density).sqrt()
        })
    }

    /// Angular resonance frequency ω₀ = 2π·f₀, rad/s.
    pub fn angular_resonance(&self) -> f64 {
        2.0 * PI * self.resonance_frequency()
    }

    /// Effective point mass at the apex, m_t = k/ω₀² (≈ 0.2427·ρ_c·L·w·t), kg.
    ///
    /// The seed reduces the lever to this point mass with stiffness k (seed §IV); valid for
    /// motion well below the second mode. Source: MODEL.md §3.1.
    pub fn effective_mass(&self) -> f64 {
        let w0 = self.angular_resonance();
        self.normal_stiffness() / (w0 * w0)
    }

    /// Viscous damping of the point-mass model, c = m_t·ω₀/Q, N·s/m.
    ///
    /// Symbols: Q quality factor of the fundamental mode. Source: MODEL.md §3.1.
    pub fn damping(&self) -> f64 {
        self.effective_mass() * self.angular_resonance() / self.quality_factor
    }
}
