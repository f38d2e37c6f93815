//! The tip apex on the bare substrate (MODEL.md §5.4, §9.2): the constants of the
//! tip–substrate pair derived once from a [`Setup`], and the force laws of the apex on the
//! flat, shared by the tapping-mode lever (the amplitude–distance curve) and the quasi-static
//! lever of the simulated AFM's parking.
//!
//! The apex is a sphere of radius r (`tip.radius`) over a flat substrate at surface separation
//! D. It is attracted by the sphere–plane van der Waals force F_sp(D; r) (held at its contact
//! value below the cut-off z₀, MODEL.md §2.1) and, while a water bridge exists, by the capillary
//! force F_cap(D) (MODEL.md §2.2); in contact it is an elastic JKR/DMT/Hertz pair
//! ([`ContactPair`], MODEL.md §2.5–2.7) with E* of tip and substrate.
//!
//! Pure: plain numbers in, numbers out, SI throughout.

use crate::budget;
use crate::capillary::{self, Bridge};
use crate::contact::ContactPair;
use crate::params::{CapillaryProfile, HamakerSource, Setup, VdwModel};
use crate::vdw;

/// The tip–substrate pair of a set-up: geometry, materials and water, derived once. All
/// fields SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TipSurface {
    /// Tip apex radius r, m.
    pub radius: f64,
    /// Tip–medium–substrate Hamaker constant A_H, J.
    pub hamaker: f64,
    /// van der Waals form (exact or Derjaguin), `model.vdw`.
    pub vdw: VdwModel,
    /// Contact cut-off z₀, m (`environment.contact_separation`).
    pub cutoff: f64,
    /// The apex on the flat as an elastic contact: radius r, E*_ts and G*_ts of tip and
    /// substrate, W = `environment.work_of_adhesion`, law `model.contact`.
    pub pair: ContactPair,
    /// Capillary force at contact F_cap,0 = 4πr(γcosθ + γ_SL), N (0 with `model.capillary = off`).
    pub capillary_contact: f64,
    /// Capillary profile while the bridge exists, `model.capillary`.
    pub profile: CapillaryProfile,
    /// Water-film thickness e_f, m.
    pub film_thickness: f64,
    /// Meniscus break length d_b, m.
    pub break_length: f64,
}

/// The tip–substrate Hamaker constant A_ts, J, by the rule `source`: the explicit
/// `environment.hamaker_constant`, or the combining rule through the medium
/// A_ts = combine(A_tip, A_substrate; A_medium) ([`vdw::combine_through_medium`], MODEL.md §2.1).
pub fn hamaker_constant(setup: &Setup, source: HamakerSource) -> f64 {
    let e = &setup.environment;
    match source {
        HamakerSource::Explicit => e.hamaker_constant,
        HamakerSource::Combining => {
            vdw::combine_through_medium(e.hamaker_tip, e.hamaker_substrate, e.hamaker_medium)
        }
    }
}

impl TipSurface {
    /// The tip–substrate pair of a set-up, with A_H by the scenario's `model.hamaker` rule.
    ///
    /// - E*_ts of tip and substrate ([`crate::contact::effective_modulus`], in [`ContactPair`]);
    /// - A_H: [`hamaker_constant`] with `model.hamaker`;
    /// - F_cap,0 = 4πr(γ·cosθ_w + γ_SL) ([`capillary::contact_force`]), 0 with `capillary = off`;
    /// - e_f from [`budget::water`], d_b from [`capillary::break_length`] with the JKR length
    ///   of the tip–substrate pair (radius r, K = (4/3)E*_ts), as `budget.rs` does per pair.
    pub fn from_setup(setup: &Setup) -> Self {
        Self::with_hamaker_source(setup, setup.model.hamaker)
    }

    /// [`TipSurface::from_setup`] with A_H by the rule `source` instead of `model.hamaker`.
    pub fn with_hamaker_source(setup: &Setup, source: HamakerSource) -> Self {
        let (t, s, e, m) = (
            &setup.tip,
            &setup.substrate,
            &setup.environment,
            &setup.model,
        );
        let pair = ContactPair::new(
            m.contact,
            t.radius,
            t.youngs_modulus,
            t.poisson_ratio,
            s.youngs_modulus,
            s.poisson_ratio,
            e.work_of_adhesion,
        );
        let capillary_contact = match m.capillary {
            CapillaryProfile::Off => 0.0,
            _ => capillary::contact_force(
                t.radius,
                e.water_surface_tension,
                e.water_contact_angle().cos(),
                e.solid_liquid_tension,
            ),
        };
        let film_thickness = budget::water(setup).film_thickness;
        let ell = capillary::jkr_length(e.work_of_adhesion, t.radius, 4.0 / 3.0 * pair.e_star);
        let break_length =
            capillary::break_length(m.break_length, film_thickness, ell, e.break_length);
        Self {
            radius: t.radius,
            hamaker: hamaker_constant(setup, source),
            vdw: m.vdw,
            cutoff: e.contact_separation,
            pair,
            capillary_contact,
            profile: m.capillary,
            film_thickness,
            break_length,
        }
    }

    /// Tip–substrate contact modulus E*_ts, Pa.
    pub fn e_star(&self) -> f64 {
        self.pair.e_star
    }

    /// van der Waals attraction of the apex F_sp(D; r), N (positive magnitude), held at its
    /// value at z₀ for D < z₀ ([`vdw::sphere_plane()`]).
    ///
    /// Symbols: D surface separation `gap`, m; r apex radius, m; A_H Hamaker constant, J.
    /// Derjaguin form F = A_H·r/(6D²); exact form of Hamaker's sphere–plane integral.
    /// Regime: continuum, non-retarded vdW, D > 0. Source: Israelachvili 3rd ed. §13.3;
    /// MODEL.md §2.1.
    pub fn vdw_attraction(&self, gap: f64) -> f64 {
        vdw::sphere_plane(self.vdw, self.hamaker, self.radius, gap, self.cutoff)
    }

    /// The gap below which a lever of vertical stiffness `stiffness` k (N/m) cannot hold the
    /// apex against the vdW attraction, m: g* = (A_H·r/(3k))^(1/3), where the Derjaguin
    /// gradient dF/dD = A_H·r/(3D³) equals k (snap-in, the jump to contact). Regime: the
    /// Derjaguin sphere–plane law, D ≪ r. Source: MODEL.md §5.4; Israelachvili 3rd ed. §13.3
    /// (the force); Butt, Cappella & Kappl, Surf. Sci. Rep. 59 (2005) 1 (the jump to contact).
    pub fn snap_in_gap(&self, stiffness: f64) -> f64 {
        (self.hamaker * self.radius / (3.0 * stiffness)).cbrt()
    }

    /// Capillary attraction F_cap(D), N (positive magnitude): with the bridge formed, the
    /// `model.capillary` profile of the gap beyond contact (D − z₀)⁺, so it equals F_cap,0 in
    /// contact (the convention of `budget::force_curves`); 0 without a bridge.
    ///
    /// Symbols: D surface separation `gap`, m; d_b break length, m; F_cap,0 = 4πr(γcosθ + γ_SL),
    /// N. Source: seed (4); MODEL.md §2.2.
    pub fn capillary(&self, gap: f64, bridge: Bridge) -> f64 {
        bridge.force(
            self.profile,
            self.capillary_contact,
            (gap - self.cutoff).max(0.0),
            self.break_length,
        )
    }

    /// Tip–sample force F_ts(D), N, positive when repulsive (MODEL.md §9.2):
    ///
    /// - D ≥ z₀: F_ts = −F_sp(D; r) − F_cap(D);
    /// - D < z₀: F_ts = (4/3)·E*_ts·√r·(z₀ − D)^(3/2) − F_sp(z₀; r) − F_cap(D) (DMT: Hertz
    ///   repulsion of the indentation z₀ − D, adhesion held at its contact value).
    ///
    /// Symbols: D surface separation of the apex, m; r tip radius, m; E*_ts contact modulus,
    /// Pa; F_sp the sphere–plane van der Waals attraction ([`Self::vdw_attraction`], held at
    /// z₀). Regime: continuum, non-retarded vdW; Hertzian indentation small compared with r.
    /// Source: MODEL.md §9.2; Derjaguin, Muller & Toporov (1975); Maugis (2000) §5;
    /// Israelachvili 3rd ed. §13.3 (F_sp), seed (4) (F_cap,0).
    pub fn force(&self, gap: f64, bridge: Bridge) -> f64 {
        let attraction = self.vdw_attraction(gap) + self.capillary(gap, bridge);
        let indentation = self.cutoff - gap;
        let repulsion = if indentation > 0.0 {
            4.0 / 3.0 * self.pair.e_star * self.radius.sqrt() * indentation.powf(1.5)
        } else {
            0.0
        };
        repulsion - attraction
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::VdwModel;

    fn setup() -> Setup {
        match toml::from_str(include_str!("../../../scenarios/default.toml")) {
            Ok(s) => s,
            Err(e) => panic!("scenarios/default.toml does not parse: {e}"),
        }
    }

    /// Far from the surface without a bridge, F_ts is the Derjaguin attraction −A_H·r/(6D²).
    #[test]
    fn far_force_is_the_derjaguin_attraction() {
        let mut s = setup();
        s.model.vdw = VdwModel::Derjaguin;
        let ts = TipSurface::from_setup(&s);
        let d = 5e-9;
        let expected = -s.environment.hamaker_constant * s.tip.radius / (6.0 * d * d);
        let f = ts.force(d, Bridge { formed: false });
        assert!((f / expected - 1.0).abs() < 1e-12, "{f} vs {expected}");
    }

    /// Below z₀ the repulsion is Hertz's (4/3)E*√r·δ^(3/2) on top of the held attraction, with
    /// E* = [(1 − ν_t²)/E_t + (1 − ν_s²)/E_s]⁻¹ from the materials, and the bridge adds F_cap,0
    /// = 4πr(γcosθ + γ_SL).
    #[test]
    fn contact_force_is_hertz_minus_the_held_adhesion() {
        let s = setup();
        let ts = TipSurface::from_setup(&s);
        let (t, sub, e) = (&s.tip, &s.substrate, &s.environment);
        let e_star = 1.0
            / ((1.0 - t.poisson_ratio.powi(2)) / t.youngs_modulus
                + (1.0 - sub.poisson_ratio.powi(2)) / sub.youngs_modulus);
        assert!((ts.e_star() / e_star - 1.0).abs() < 1e-12);
        let delta = 0.2e-9;
        let gap = ts.cutoff - delta;
        let held = ts.vdw_attraction(ts.cutoff);
        let hertz = 4.0 / 3.0 * e_star * t.radius.sqrt() * delta.powf(1.5);
        let dry = ts.force(gap, Bridge { formed: false });
        assert!((dry - (hertz - held)).abs() < 1e-9 * hertz, "{dry}");
        let f_cap0 = 4.0
            * std::f64::consts::PI
            * t.radius
            * (e.water_surface_tension * e.water_contact_angle().cos() + e.solid_liquid_tension);
        let wet = ts.force(gap, Bridge { formed: true });
        assert!(((dry - wet) / f_cap0 - 1.0).abs() < 1e-12, "{}", dry - wet);
        // the attraction is continuous at z₀ and held below it
        assert_eq!(ts.vdw_attraction(0.5 * ts.cutoff), held);
    }

    /// `model.hamaker = combining` takes A_ts from the tip, substrate and medium constants;
    /// `explicit` the environment's constant; [`TipSurface::with_hamaker_source`] overrides.
    #[test]
    fn hamaker_follows_the_rule() {
        let mut s = setup();
        s.model.hamaker = HamakerSource::Combining;
        let e = &s.environment;
        let combined = (e.hamaker_tip.sqrt() - e.hamaker_medium.sqrt())
            * (e.hamaker_substrate.sqrt() - e.hamaker_medium.sqrt());
        let ts = TipSurface::from_setup(&s);
        assert!(
            (ts.hamaker / combined - 1.0).abs() < 1e-12,
            "{}",
            ts.hamaker
        );
        let explicit = TipSurface::with_hamaker_source(&s, HamakerSource::Explicit);
        assert_eq!(explicit.hamaker, s.environment.hamaker_constant);
    }

    /// At the snap-in gap the Derjaguin gradient A_H·r/(3D³) equals the lever stiffness.
    #[test]
    fn snap_in_gap_balances_the_gradient() {
        let ts = TipSurface::from_setup(&setup());
        let k = 2.0;
        let g = ts.snap_in_gap(k);
        let gradient = ts.hamaker * ts.radius / (3.0 * g.powi(3));
        assert!((gradient / k - 1.0).abs() < 1e-12);
    }

    /// With `model.capillary = off` the bridge adds nothing.
    #[test]
    fn no_capillary_when_off() {
        let mut s = setup();
        s.model.capillary = CapillaryProfile::Off;
        let ts = TipSurface::from_setup(&s);
        assert_eq!(ts.capillary(0.0, Bridge { formed: true }), 0.0);
    }
}
