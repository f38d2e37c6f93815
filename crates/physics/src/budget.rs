//! The force budget of a set-up: every interaction at contact, the adhesion totals of
//! MODEL.md §2.4, contact radii and stiffnesses, cantilever constants and the seed's design
//! checks (8) and (9). This is what `nanopush forces` prints.

use crate::cantilever::Cantilever;
use crate::capillary;
use crate::checks;
use crate::contact::ContactPair;
use crate::electrostatic;
use crate::params::{CapillaryProfile, HamakerSource, Setup};
use crate::vdw;
use serde::Serialize;

/// One contact pair (particle–substrate or tip–particle) at contact. All values SI.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairBudget {
    /// Effective radius of the pair (R for sphere–plane, R* = rR/(r+R) for sphere–sphere), m.
    #[serde(rename = "effective_radius_m")]
    pub effective_radius: f64,
    /// Hamaker constant used for the pair, J.
    #[serde(rename = "hamaker_constant_j")]
    pub hamaker_constant: f64,
    /// Van der Waals attraction at the contact separation z₀ (model.vdw form), N.
    #[serde(rename = "vdw_n")]
    pub vdw: f64,
    /// Capillary contact value F_cap,0, seed (4), N (0 when model.capillary = off).
    #[serde(rename = "capillary_n")]
    pub capillary: f64,
    /// Electrostatic attraction at contact, seed (5), N.
    #[serde(rename = "electrostatic_n")]
    pub electrostatic: f64,
    /// Total adhesion F_ad = vdw + capillary + electrostatic (MODEL.md §2.4), N.
    #[serde(rename = "adhesion_total_n")]
    pub adhesion_total: f64,
    /// Name of the largest adhesion term: `vdw`, `capillary` or `electrostatic`.
    pub dominant: &'static str,
    /// JKR pull-off force magnitude under load control, (3/2)πWR, N.
    #[serde(rename = "jkr_pull_off_n")]
    pub jkr_pull_off: f64,
    /// DMT pull-off force magnitude, 2πWR, N.
    #[serde(rename = "dmt_pull_off_n")]
    pub dmt_pull_off: f64,
    /// JKR contact radius at zero external load a₀, m.
    #[serde(rename = "jkr_contact_radius_zero_load_m")]
    pub jkr_contact_radius_zero_load: f64,
    /// Contact radius at zero external load with the selected model.contact, m.
    #[serde(rename = "contact_radius_zero_load_m")]
    pub contact_radius_zero_load: f64,
    /// Indentation at zero external load with the selected model.contact, m.
    #[serde(rename = "indentation_zero_load_m")]
    pub indentation_zero_load: f64,
    /// Mindlin tangential contact stiffness 8G*a at zero load, N/m.
    #[serde(rename = "lateral_contact_stiffness_n_per_m")]
    pub lateral_contact_stiffness: f64,
    /// Normal contact stiffness dP/dδ at zero load, N/m.
    #[serde(rename = "normal_contact_stiffness_n_per_m")]
    pub normal_contact_stiffness: f64,
    /// Contact modulus E*, Pa.
    #[serde(rename = "contact_modulus_pa")]
    pub contact_modulus: f64,
    /// Tabor parameter μ_T = (R W²/(E*² z₀³))^(1/3), dimensionless.
    pub tabor_parameter: f64,
    /// Capillary meniscus break length d_b, m.
    #[serde(rename = "capillary_break_length_m")]
    pub capillary_break_length: f64,
}

/// Cantilever constants (MODEL.md §3). All values SI.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CantileverBudget {
    /// Normal bending stiffness k, N/m.
    #[serde(rename = "k_normal_n_per_m")]
    pub k_normal: f64,
    /// Lateral bending stiffness k_lat, N/m.
    #[serde(rename = "k_lateral_n_per_m")]
    pub k_lateral: f64,
    /// Torsional stiffness referred to the apex k_tor, N/m.
    #[serde(rename = "k_torsion_apex_n_per_m")]
    pub k_torsion_apex: f64,
    /// Lateral stiffness at the apex k_x (torsion and lateral bending in series), N/m.
    #[serde(rename = "k_lateral_apex_n_per_m")]
    pub k_lateral_apex: f64,
    /// Longitudinal stiffness at the apex with z free, k_long, N/m.
    #[serde(rename = "k_longitudinal_apex_n_per_m")]
    pub k_longitudinal_apex: f64,
    /// Lab-frame push-direction stiffness with z free, 1/C_yy, N/m.
    #[serde(rename = "k_push_free_z_n_per_m")]
    pub k_push_free_z: f64,
    /// Fundamental resonance frequency f₀, Hz.
    #[serde(rename = "resonance_frequency_hz")]
    pub resonance_frequency: f64,
    /// Effective point mass at the apex m_t, kg.
    #[serde(rename = "effective_mass_kg")]
    pub effective_mass: f64,
    /// Viscous damping coefficient c = m_t·ω₀/Q, N·s/m.
    #[serde(rename = "damping_n_s_per_m")]
    pub damping: f64,
}

/// Water film and meniscus (MODEL.md §2.2).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WaterBudget {
    /// Kelvin length λ_K = γV_m/(R_g T), m.
    #[serde(rename = "kelvin_length_m")]
    pub kelvin_length: f64,
    /// Kelvin radius r_K = λ_K/ln(1/H), m (null when H = 0).
    #[serde(rename = "kelvin_radius_m")]
    pub kelvin_radius: Option<f64>,
    /// Water film thickness e_f, m.
    #[serde(rename = "film_thickness_m")]
    pub film_thickness: f64,
}

/// The seed's design conditions with their margins.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChecksBudget {
    /// Seed (8): the tip does not pick the particle up, F_ad,t < F_ad,s.
    pub no_pick_up: bool,
    /// F_ad,t / F_ad,s, dimensionless; the condition holds below 1.
    pub no_pick_up_ratio: f64,
    /// Margin of seed (8), 1 − F_ad,t/F_ad,s, dimensionless (positive when it holds).
    pub no_pick_up_margin: f64,
    /// Seed (9): a frictionless tip at the contact angle θ₀ can shear the particle off.
    pub pushable: bool,
    /// Contact angle at first touch θ₀, degrees.
    pub contact_angle_deg: f64,
    /// Frictionless-tip limit atan(1/μ_s′), degrees.
    pub push_angle_limit_deg: f64,
    /// Margin of seed (9), limit − θ₀, degrees (positive when pushable).
    pub pushable_margin_deg: f64,
    /// Limit with the tip slipping down over the particle (s = −1), Λ(θ) = 0, degrees.
    pub push_angle_limit_tip_slip_down_deg: f64,
    /// Tip normal force at the shearing point for a frictionless tip, seed (16), N (null when not pushable).
    #[serde(rename = "shear_normal_force_n")]
    pub shear_normal_force: Option<f64>,
    /// Horizontal push force at the shearing point for a frictionless tip, N (null when not pushable).
    #[serde(rename = "shear_push_force_n")]
    pub shear_push_force: Option<f64>,
    /// Why a check fails, one sentence per failed check (empty when both hold), for people:
    /// forces in nN, angles in degrees.
    pub failure_reasons: Vec<String>,
}

/// The whole budget.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ForceBudget {
    /// Particle–substrate pair.
    pub particle_substrate: PairBudget,
    /// Tip–particle pair.
    pub tip_particle: PairBudget,
    /// Cantilever constants.
    pub cantilever: CantileverBudget,
    /// Water film.
    pub water: WaterBudget,
    /// Particle mass m_p, kg.
    #[serde(rename = "particle_mass_kg")]
    pub particle_mass: f64,
    /// Particle weight m_p·g, N (neglected in the model).
    #[serde(rename = "particle_weight_n")]
    pub particle_weight: f64,
    /// Design checks.
    pub checks: ChecksBudget,
}

/// The two contact pairs of a set-up with the selected contact model.
pub fn contact_pairs(setup: &Setup) -> (ContactPair, ContactPair) {
    let (p, s, t, e) = (
        &setup.particle,
        &setup.substrate,
        &setup.tip,
        &setup.environment,
    );
    let model = setup.model.contact;
    let ps = ContactPair::new(
        model,
        p.radius,
        p.youngs_modulus,
        p.poisson_ratio,
        s.youngs_modulus,
        s.poisson_ratio,
        e.work_of_adhesion,
    );
    let ps_tp = ContactPair::new(
        model,
        effective_radius(t.radius, p.radius),
        t.youngs_modulus,
        t.poisson_ratio,
        p.youngs_modulus,
        p.poisson_ratio,
        e.work_of_adhesion,
    );
    (ps, ps_tp)
}

/// Effective radius of two spheres R* = r·R/(r + R), m.
pub fn effective_radius(r1: f64, r2: f64) -> f64 {
    r1 * r2 / (r1 + r2)
}

/// Hamaker constants (particle–substrate, tip–particle), J, by `model.hamaker`.
pub fn hamaker_constants(setup: &Setup) -> (f64, f64) {
    let e = &setup.environment;
    match setup.model.hamaker {
        HamakerSource::Explicit => (e.hamaker_constant, e.hamaker_constant),
        HamakerSource::Combining => (
            vdw::combine_through_medium(e.hamaker_particle, e.hamaker_substrate, e.hamaker_medium),
            vdw::combine_through_medium(e.hamaker_tip, e.hamaker_particle, e.hamaker_medium),
        ),
    }
}

/// Water film of the set-up.
pub fn water(setup: &Setup) -> WaterBudget {
    let e = &setup.environment;
    let kelvin_length =
        capillary::kelvin_length(e.water_surface_tension, e.water_molar_volume, e.temperature);
    let kelvin_radius = capillary::kelvin_radius(kelvin_length, e.relative_humidity);
    let film_thickness =
        capillary::film_thickness(setup.model.film, kelvin_radius, e.film_thickness);
    WaterBudget {
        kelvin_length,
        kelvin_radius,
        film_thickness,
    }
}

struct PairInputs {
    pair: ContactPair,
    hamaker: f64,
    sphere_sphere: Option<(f64, f64)>,
}

fn pair_budget(setup: &Setup, inp: &PairInputs, film_thickness: f64) -> PairBudget {
    let e = &setup.environment;
    let m = &setup.model;
    let z0 = e.contact_separation;
    let radius = inp.pair.radius;
    let vdw_force = match inp.sphere_sphere {
        Some((r1, r2)) => vdw::sphere_sphere(m.vdw, inp.hamaker, r1, r2, z0, z0),
        None => vdw::sphere_plane(m.vdw, inp.hamaker, radius, z0, z0),
    };
    let capillary_force = match m.capillary {
        CapillaryProfile::Off => 0.0,
        _ => capillary::contact_force(
            radius,
            e.water_surface_tension,
            e.water_contact_angle().cos(),
            e.solid_liquid_tension,
        ),
    };
    let jkr = inp.pair.jkr();
    let a0_jkr = jkr.zero_load_radius();
    let electrostatic_force = electrostatic::force(
        m.electrostatic,
        e.relative_permittivity,
        a0_jkr,
        radius,
        e.contact_potential,
        e.electrostatic_gap,
    );
    let terms = [
        ("vdw", vdw_force),
        ("capillary", capillary_force),
        ("electrostatic", electrostatic_force),
    ];
    let dominant = terms
        .iter()
        .copied()
        .fold(("vdw", f64::NEG_INFINITY), |acc, t| {
            if t.1 > acc.1 { t } else { acc }
        })
        .0;
    let ell = capillary::jkr_length(e.work_of_adhesion, radius, jkr.k);
    let pull_off_dmt = crate::contact::Dmt {
        radius,
        k: jkr.k,
        work: jkr.work,
    }
    .pull_off()
    .load
    .abs();
    PairBudget {
        effective_radius: radius,
        hamaker_constant: inp.hamaker,
        vdw: vdw_force,
        capillary: capillary_force,
        electrostatic: electrostatic_force,
        adhesion_total: vdw_force + capillary_force + electrostatic_force,
        dominant,
        jkr_pull_off: jkr.pull_off_load_control().load.abs(),
        dmt_pull_off: pull_off_dmt,
        jkr_contact_radius_zero_load: a0_jkr,
        contact_radius_zero_load: inp.pair.contact_radius(0.0).unwrap_or(0.0),
        indentation_zero_load: inp.pair.indentation(0.0).unwrap_or(0.0),
        lateral_contact_stiffness: inp.pair.tangential_stiffness(0.0).unwrap_or(0.0),
        normal_contact_stiffness: inp.pair.normal_stiffness(0.0).unwrap_or(0.0),
        contact_modulus: inp.pair.e_star,
        tabor_parameter: crate::contact::tabor_parameter(
            radius,
            e.work_of_adhesion,
            inp.pair.e_star,
            z0,
        ),
        capillary_break_length: capillary::break_length(
            m.break_length,
            film_thickness,
            ell,
            e.break_length,
        ),
    }
}

impl ForceBudget {
    /// Computes the budget of a set-up.
    pub fn compute(setup: &Setup) -> ForceBudget {
        let (ps, tp) = contact_pairs(setup);
        let (a_ps, a_tp) = hamaker_constants(setup);
        let water = water(setup);
        let particle_substrate = pair_budget(
            setup,
            &PairInputs {
                pair: ps,
                hamaker: a_ps,
                sphere_sphere: None,
            },
            water.film_thickness,
        );
        let tip_particle = pair_budget(
            setup,
            &PairInputs {
                pair: tp,
                hamaker: a_tp,
                sphere_sphere: Some((setup.tip.radius, setup.particle.radius)),
            },
            water.film_thickness,
        );
        let lever = Cantilever::from_params(&setup.cantilever);
        let cantilever = CantileverBudget {
            k_normal: lever.normal_stiffness(),
            k_lateral: lever.lateral_stiffness(),
            k_torsion_apex: lever.torsion_stiffness_apex(),
            k_lateral_apex: lever.lateral_stiffness_apex(),
            k_longitudinal_apex: lever.longitudinal_stiffness_apex(),
            k_push_free_z: lever.free_z_lateral_stiffness(),
            resonance_frequency: lever.resonance_frequency(),
            effective_mass: lever.effective_mass(),
            damping: lever.damping(),
        };
        let r = setup.particle.radius;
        let particle_mass = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) * setup.particle.density;
        let f = &setup.friction;
        let theta0 = setup.push.contact_angle();
        let ratio = checks::no_pick_up(
            tip_particle.adhesion_total,
            particle_substrate.adhesion_total,
        );
        let push = checks::pushability(
            theta0,
            f.particle_substrate_static,
            particle_substrate.adhesion_total,
        );
        let shear_normal_force = push.normal_force_at_shear;
        let checks = ChecksBudget {
            no_pick_up: ratio.holds,
            no_pick_up_ratio: ratio.ratio,
            no_pick_up_margin: 1.0 - ratio.ratio,
            pushable: push.pushable,
            contact_angle_deg: setup.push.contact_angle_deg,
            push_angle_limit_deg: push.angle_limit.to_degrees(),
            pushable_margin_deg: push.margin.to_degrees(),
            push_angle_limit_tip_slip_down_deg: checks::push_angle_limit(
                -1.0,
                f.tip_particle,
                f.particle_substrate_static,
            )
            .to_degrees(),
            shear_normal_force,
            shear_push_force: shear_normal_force.map(|n| n * theta0.cos()),
            failure_reasons: Vec::new(),
        };
        let failure_reasons = failure_reasons(&checks, &particle_substrate, &tip_particle, setup);
        let checks = ChecksBudget {
            failure_reasons,
            ..checks
        };
        ForceBudget {
            particle_substrate,
            tip_particle,
            cantilever,
            water,
            particle_mass,
            particle_weight: particle_mass * crate::consts::STANDARD_GRAVITY,
            checks,
        }
    }
}

/// The reason of each failed design check: which inequality fails with which numbers and, where
/// the adhesion is the cause, which term made it so.
///
/// - Seed (8) needs F_ad,t < F_ad,s with F_ad,s > 0: a non-attractive substrate adhesion
///   F_ad,s ≤ 0 holds nothing; its capillary term F_cap,0 = 4πR(γcosθ_w + γ_SL) (seed 4) turns
///   negative for θ_w > 90° when γ_SL does not make up for it.
/// - Seed (9) needs θ₀ < atan(1/μ_s′) (frictionless tip) and F_ad,s > 0 for a finite shearing
///   force.
fn failure_reasons(
    c: &ChecksBudget,
    ps: &PairBudget,
    tp: &PairBudget,
    setup: &Setup,
) -> Vec<String> {
    let nn = |f: f64| format!("{:.4} nN", f * 1e9);
    let mut out = Vec::new();
    let adhesion = if ps.adhesion_total > 0.0 {
        None
    } else {
        let mut why = format!(
            "the particle–substrate adhesion F_ad,s = {} is not attractive (van der Waals {} + \
             capillary {} + electrostatic {})",
            nn(ps.adhesion_total),
            nn(ps.vdw),
            nn(ps.capillary),
            nn(ps.electrostatic)
        );
        if ps.capillary < 0.0 {
            why.push_str(&format!(
                "; the capillary term is negative because cos θ_w < 0 at \
                 environment.water_contact_angle_deg = {}° (seed 4: F_cap,0 = 4πR(γ·cosθ_w + γ_SL))",
                setup.environment.water_contact_angle_deg
            ));
        }
        Some(why)
    };
    if !c.no_pick_up {
        out.push(match &adhesion {
            Some(why) => format!(
                "no pick-up (seed 8) fails: {why}, so nothing holds the particle on the substrate"
            ),
            None => format!(
                "no pick-up (seed 8) fails: the tip–particle adhesion F_ad,t = {} is not below \
                 the particle–substrate adhesion F_ad,s = {}",
                nn(tp.adhesion_total),
                nn(ps.adhesion_total)
            ),
        });
    }
    if !c.pushable {
        out.push(if c.pushable_margin_deg <= 0.0 {
            format!(
                "pushable (seed 9) fails: the contact angle θ0 = {:.2}° is not below the \
                 frictionless-tip limit atan(1/μ_s′) = {:.2}° (push.contact_angle_deg, \
                 friction.particle_substrate_static)",
                c.contact_angle_deg, c.push_angle_limit_deg
            )
        } else {
            match &adhesion {
                Some(why) => format!("pushable (seed 9) fails: {why}"),
                None => "pushable (seed 9) fails: no finite normal force shears the particle off"
                    .to_string(),
            }
        });
    }
    out
}

/// One interaction against surface separation, for a force-budget figure.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceCurve {
    /// Legend name, e.g. `particle-substrate vdW (exact)`.
    pub name: String,
    /// `(D, F)` pairs: separation in m, attractive force magnitude in N.
    pub points: Vec<(f64, f64)>,
}

/// Each interaction of both pairs against separation D over `separations` (m).
///
/// - van der Waals: exact and Derjaguin forms, held at z₀ below z₀;
/// - capillary: the retraction branch (bridge formed), the selected profile against the
///   separation beyond contact D − z₀, up to d_b, so that it equals F_cap,0 at D = z₀;
/// - electrostatic: the selected form with the gap z_el + (D − z₀), so that it equals the
///   contact value at D = z₀.
///
/// Both shifts are display choices: the model holds the adhesion constant while in contact.
pub fn force_curves(setup: &Setup, separations: &[f64]) -> Vec<ForceCurve> {
    let budget = ForceBudget::compute(setup);
    let (a_ps, a_tp) = hamaker_constants(setup);
    let (ps, tp) = contact_pairs(setup);
    let e = &setup.environment;
    let z0 = e.contact_separation;
    let (r, big_r) = (setup.tip.radius, setup.particle.radius);
    let curve = |name: &str, f: &dyn Fn(f64) -> f64| ForceCurve {
        name: name.to_string(),
        points: separations.iter().map(|&d| (d, f(d))).collect(),
    };
    let el = |pair: &ContactPair, d: f64| {
        electrostatic::force(
            setup.model.electrostatic,
            e.relative_permittivity,
            pair.jkr().zero_load_radius(),
            pair.radius,
            e.contact_potential,
            e.electrostatic_gap + (d - z0).max(0.0),
        )
    };
    use crate::params::VdwModel::{Derjaguin, Exact};
    let ps_b = &budget.particle_substrate;
    let tp_b = &budget.tip_particle;
    let profile = setup.model.capillary;
    vec![
        curve("particle-substrate vdW, exact", &|d| {
            vdw::sphere_plane(Exact, a_ps, big_r, d, z0)
        }),
        curve("particle-substrate vdW, Derjaguin", &|d| {
            vdw::sphere_plane(Derjaguin, a_ps, big_r, d, z0)
        }),
        curve("particle-substrate capillary (retract)", &|d| {
            capillary::profile_force(
                profile,
                ps_b.capillary,
                (d - z0).max(0.0),
                ps_b.capillary_break_length,
            )
        }),
        curve("particle-substrate electrostatic", &|d| el(&ps, d)),
        curve("tip-particle vdW, exact", &|d| {
            vdw::sphere_sphere(Exact, a_tp, r, big_r, d, z0)
        }),
        curve("tip-particle vdW, Derjaguin", &|d| {
            vdw::sphere_sphere(Derjaguin, a_tp, r, big_r, d, z0)
        }),
        curve("tip-particle capillary (retract)", &|d| {
            capillary::profile_force(
                profile,
                tp_b.capillary,
                (d - z0).max(0.0),
                tp_b.capillary_break_length,
            )
        }),
        curve("tip-particle electrostatic", &|d| el(&tp, d)),
    ]
}
