//! The tip apex on the bare substrate: what the lever feels while parking, and when a tip slips
//! off a particle onto the substrate (MODEL.md §5.4, §8.2).
//!
//! A quasi-static, one-degree-of-freedom model in the lab z direction. The lever is a spring of
//! vertical stiffness k_z = 1/C_zz (the zz entry of the tilted lab compliance, MODEL.md §3.3)
//! whose undeflected apex gap is g_b = z_b − h − r (base height z_b, local substrate height h,
//! apex radius r; all m).
//!
//! The laws of the apex on the flat (the vdW attraction, the snap-in gap, the contact pair) are
//! those of `nanopush_physics::tip_surface::TipSurface`; this module adds the lever and the
//! contact hysteresis on top of them.
//!
//! - **Free** (not touching): the apex is pulled down by the sphere–plane van der Waals attraction
//!   F_vdW(g) (MODEL.md §2.1), so g solves g = g_b − F_vdW(g)/k_z. The branch is stable while
//!   1 − F′_vdW(g)/k_z > 0; it ends (snap-in) when no root exists above
//!   g* = max(z₀, (A_H·r/(3k_z))^(1/3)), the vdW gradient instability of a Derjaguin sphere on
//!   a plane, or when the gap reaches the contact cut-off z₀.
//! - **Contact**: the apex is a JKR/DMT/Hertz contact (the scenario's `model.contact`) of radius r
//!   on the flat, with E* from tip and substrate and W = `environment.work_of_adhesion`. The lever
//!   presses with P = k_z·(−δ − g_b); parametrised by the contact radius a, the residual
//!   k_z·(−δ(a) − g_b) − P(a) decreases in a on the stable branch, so Brent's method finds a.
//!   The contact breaks (pull-off, seed §IV's "snap-in and pull-off are expected") when no root
//!   exists above the displacement-control limit a_c of the contact law.
//!
//! The Hamaker constant is the explicit `environment.hamaker_constant` whatever `model.hamaker`
//! says, unlike the tapping model, which follows the `model.hamaker` rule; the two agree with
//! the default `model.hamaker = explicit`.
//!
//! Not modelled (documented limits): the capillary bridge at the tip apex, lateral tip–substrate
//! friction (the lateral force does not enter the measured signal here) and the tip's inertia
//! (the lever resonance is ~10⁵ rad/s, far above the stage servo rate at which this is solved).

use nanopush_physics::cantilever::Cantilever;
use nanopush_physics::contact::ContactPair;
use nanopush_physics::params::{HamakerSource, Setup};
use nanopush_physics::roots::brent;
use nanopush_physics::tip_surface::TipSurface;

/// The state of the apex over the substrate, with its contact hysteresis.
#[derive(Debug, Clone)]
pub struct TipSubstrate {
    /// The tip–substrate pair and its laws (A_H explicit, see the module documentation).
    laws: TipSurface,
    /// Lever vertical stiffness k_z = 1/C_zz, N/m.
    k_z: f64,
    in_contact: bool,
    /// Last contact radius (warm start), m.
    radius_a: f64,
    /// Smallest contact radius of the stable branch under this lever (the fold), m.
    fold_radius: f64,
}

/// The apex state at one base height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApexState {
    /// Vertical force on the tip from the substrate, N (+ up: repulsive contact load).
    pub force_z: f64,
    /// Apex gap g (free) or −δ (in contact: minus the indentation), m.
    pub gap: f64,
    /// Whether the apex touches the substrate.
    pub in_contact: bool,
}

impl TipSubstrate {
    /// The apex of the scenario's tip over its substrate, not touching.
    pub fn new(setup: &Setup) -> Self {
        let lever = Cantilever::from_params(&setup.cantilever);
        let c = lever.lab_compliance();
        let laws = TipSurface::with_hamaker_source(setup, HamakerSource::Explicit);
        let k_z = 1.0 / c[(2, 2)];
        Self {
            fold_radius: fold_radius(&laws.pair, k_z),
            laws,
            k_z,
            in_contact: false,
            radius_a: 0.0,
        }
    }

    /// Vertical lever stiffness k_z = 1/C_zz, N/m.
    pub fn vertical_stiffness(&self) -> f64 {
        self.k_z
    }

    /// Whether the apex currently touches the substrate.
    pub fn in_contact(&self) -> bool {
        self.in_contact
    }

    /// Forgets the contact (the tip was lifted away by another process, e.g. a scan).
    pub fn release(&mut self) {
        self.in_contact = false;
    }

    /// Attraction F_vdW(g), N (positive magnitude), held at the cut-off below z₀.
    fn attraction(&self, gap: f64) -> f64 {
        self.laws.vdw_attraction(gap)
    }

    /// Updates the apex for the undeflected apex gap `base_gap` g_b = z_b − h − r (m) and
    /// returns its state. Quasi-static with hysteresis: snap-in on approach, pull-off on retract.
    pub fn update(&mut self, base_gap: f64) -> ApexState {
        if !self.in_contact {
            if let Some(gap) = self.free_gap(base_gap) {
                return ApexState {
                    force_z: -self.attraction(gap),
                    gap,
                    in_contact: false,
                };
            }
            self.in_contact = true;
            self.radius_a = self.laws.pair.zero_load_radius();
        }
        match self.contact_radius(base_gap) {
            Some(a) => {
                self.radius_a = a;
                ApexState {
                    force_z: self.laws.pair.load_from_radius(a),
                    gap: -self.laws.pair.indentation_from_radius(a),
                    in_contact: true,
                }
            }
            None => {
                // pull-off: back on the free branch (which exists above the snap-in gap)
                self.in_contact = false;
                let gap = self.free_gap(base_gap).unwrap_or(base_gap);
                ApexState {
                    force_z: -self.attraction(gap),
                    gap,
                    in_contact: false,
                }
            }
        }
    }

    /// The stable free gap for base gap g_b, m, or `None` past snap-in.
    fn free_gap(&self, base_gap: f64) -> Option<f64> {
        let g_low = self.laws.snap_in_gap(self.k_z).max(self.laws.cutoff);
        let f = |g: f64| Some(g - base_gap + self.attraction(g) / self.k_z);
        let f_low = f(g_low)?;
        if base_gap <= g_low || f_low > 0.0 {
            return None;
        }
        let f_high = f(base_gap)?;
        brent(f, g_low, base_gap, f_low, f_high, 1e-20)
    }

    /// The contact radius on the stable branch for base gap g_b, m, or `None` past pull-off.
    fn contact_radius(&self, base_gap: f64) -> Option<f64> {
        let k = self.k_z;
        let residual = |a: f64| {
            Some(
                k * (-self.laws.pair.indentation_from_radius(a) - base_gap)
                    - self.laws.pair.load_from_radius(a),
            )
        };
        let a_lo = self.fold_radius;
        let r_lo = residual(a_lo)?;
        if r_lo < 0.0 {
            return None;
        }
        // expand an upper bracket from the warm start
        let mut a_hi = (self.radius_a.max(a_lo) * 2.0).max(1e-10);
        let mut r_hi = residual(a_hi)?;
        for _ in 0..60 {
            if r_hi <= 0.0 {
                break;
            }
            a_hi *= 2.0;
            r_hi = residual(a_hi)?;
        }
        if r_hi > 0.0 {
            return None;
        }
        brent(residual, a_lo, a_hi, r_lo, r_hi, 1e-20)
    }
}

/// The fold of a contact under a lever of stiffness k (N/m): the smallest contact radius a_f
/// (m) of the stable branch, where d/da[k·δ(a) + P(a)] = 0, i.e. dP/dδ = −k.
///
/// Between the displacement-control limit a_c (dδ/da = 0: the fold for k → ∞) and the
/// load-control limit a_P (dP/da = 0: the fold for k → 0), found by bisection on the sign of
/// the derivative. DMT and Hertz have no fold above a = 0 (both δ and P increase with a).
/// Source: JKR (1971); Maugis, *Contact, Adhesion and Rupture of Elastic Solids* (2000), §5.
fn fold_radius(pair: &ContactPair, k: f64) -> f64 {
    let a_c = pair.min_stable_radius();
    if a_c <= 0.0 {
        return 0.0;
    }
    let a_p = pair.pull_off().radius.max(a_c);
    let slope = |a: f64| {
        let h = 1e-6 * a;
        let g = |x: f64| k * pair.indentation_from_radius(x) + pair.load_from_radius(x);
        (g(a + h) - g(a - h)) / (2.0 * h)
    };
    let (mut lo, mut hi) = (a_c, a_p);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if slope(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup() -> Setup {
        let text = include_str!("../../../scenarios/default.toml");
        toml::from_str(text).expect("default scenario parses")
    }

    /// Deep in contact the load balances the lever, P = k_z·(−g_b − δ), and the indentation is
    /// the contact law's δ(P) (JKR closed form through a(P), an independent path).
    #[test]
    fn contact_load_balances_the_lever() {
        let s = setup();
        let mut apex = TipSubstrate::new(&s);
        let k = apex.vertical_stiffness();
        let mut state = apex.update(10e-9);
        assert!(!state.in_contact);
        for i in 0..=150 {
            state = apex.update(10e-9 - i as f64 * 0.1e-9);
        }
        assert!(state.in_contact);
        let delta = -state.gap;
        let lever = k * (5e-9 - delta);
        assert!(
            (state.force_z / lever - 1.0).abs() < 1e-9,
            "{} vs {lever}",
            state.force_z
        );
        let law = apex
            .laws
            .pair
            .indentation(state.force_z)
            .expect("on the JKR branch");
        assert!((delta / law - 1.0).abs() < 1e-6, "{delta} vs {law}");
    }

    /// The parking model takes the explicit `environment.hamaker_constant` also under
    /// `model.hamaker = combining`, where the tapping model's pair takes the combined
    /// A_ts = (√A_tip − √A_medium)(√A_substrate − √A_medium).
    #[test]
    fn parking_takes_the_explicit_hamaker_constant() {
        let mut s = setup();
        s.model.hamaker = HamakerSource::Combining;
        let apex = TipSubstrate::new(&s);
        assert_eq!(apex.laws.hamaker, s.environment.hamaker_constant);
        let e = &s.environment;
        let m = e.hamaker_medium.sqrt();
        let combined = (e.hamaker_tip.sqrt() - m) * (e.hamaker_substrate.sqrt() - m);
        let tapping = TipSurface::from_setup(&s).hamaker;
        assert!(
            (tapping / combined - 1.0).abs() < 1e-12,
            "{tapping} vs {combined}"
        );
        assert!((tapping / apex.laws.hamaker - 1.0).abs() > 0.1);
    }

    /// The pull-off load has the two JKR limits: a soft lever (load control) lets go at
    /// −(3/2)πWr, a rigid one (displacement control) at −(5/6)πWr (Johnson, Kendall & Roberts
    /// 1971; Maugis 2000); and a retraction lets go exactly at the fold's base gap
    /// g_f = −δ(a_f) − P(a_f)/k_z, with hysteresis against the approach.
    #[test]
    fn pull_off_has_the_jkr_limits() {
        let base = setup();
        let w = base.environment.work_of_adhesion;
        let r = base.tip.radius;
        let p_load = -1.5 * std::f64::consts::PI * w * r;
        let p_disp = -5.0 / 6.0 * std::f64::consts::PI * w * r;
        let fold_load = |s: &Setup| {
            let apex = TipSubstrate::new(s);
            apex.laws.pair.load_from_radius(apex.fold_radius)
        };
        let mut soft = base.clone();
        soft.cantilever.thickness = 0.4e-6; // k = 0.017 N/m
        let mut stiff = base.clone();
        stiff.cantilever.thickness = 400e-6; // k = 1.7e7 N/m
        assert!((fold_load(&soft) / p_load - 1.0).abs() < 1e-3);
        assert!((fold_load(&stiff) / p_disp - 1.0).abs() < 1e-2);
        let f_base = fold_load(&base);
        assert!(f_base > p_load && f_base < p_disp, "{f_base}");

        let mut apex = TipSubstrate::new(&base);
        let a_f = apex.fold_radius;
        let g_f = -apex.laws.pair.indentation_from_radius(a_f) - f_base / apex.vertical_stiffness();
        let mut g = 5e-9;
        while !apex.update(g).in_contact {
            g -= 0.01e-9;
        }
        assert!(g < g_f, "snap-in gap {g} below the pull-off gap {g_f}");
        let eps = 1e-13;
        let mut gg = g;
        while gg < g_f - eps {
            gg = (gg + 0.01e-9).min(g_f - eps);
            assert!(apex.update(gg).in_contact, "still in contact at {gg}");
        }
        let after = apex.update(g_f + eps);
        assert!(!after.in_contact && after.force_z < 0.0);
    }
}
