//! The spatial contact model (`simulation.model = spatial`, MODEL.md §6.4 "Spin about the
//! vertical axis", §6.6 guards 1 and 8): the quasi-static equilibrium of the massless particle
//! with the tip and the particle free to move sideways, and the particle free to spin about the
//! vertical axis.
//!
//! Push frame (l, s, z): s along the push direction û, l along x̂ = û × ẑ (to the right of the
//! push seen from above), z up. Unknowns, scaled to nm: x = [c_t (l, s, z), c_p (l, s), a_t,
//! a_s]. Residuals (nm for lengths, nN for forces):
//! 1. lever, 3 rows: c_t − b − C·F_tip = 0, F_tip = −F_p, with C the 3×3 tilted lab compliance
//!    (MODEL.md §3.3, C_xx included) turned into the push frame;
//! 2. tip geometry: δ_t(a_t) − (R + r − |c_t − c_p|) = 0 (3-D distance);
//! 3. substrate load: P_s(a_s) − L_s = 0, L_s = −F_p,z, z_p = R − δ_s(a_s);
//! 4. particle in-plane balance, 2 rows: STICK F_p,h − k_s·(c_p,h − anchor) = 0 (isotropic
//!    Mindlin spring); SLIDE vector Coulomb, |F_p,h| − μ(u)·N_s = 0 and the slip increment
//!    along the force, (c_p,h − c_p,h,prev) × F̂_p,h = 0 (the massless particle slides along
//!    the horizontal push force; implicit Euler on the base path).
//!
//! Contact frame: n̂ = (c_p − c_t)/|c_p − c_t| (tip to particle), θ with sinθ = −n̂_z and
//! cosθ = |n̂_h|, the horizontal tangent ĥ = (n̂ × ẑ)/cosθ and the tangent up and over the
//! particle τ̂ = ĥ × n̂ (for a centred push n̂, τ̂ are the planar ones and ĥ = x̂). The tip's
//! force on the particle is F_p = F_n·n̂ + f_τ·τ̂ + f_h·ĥ, and the azimuth of the tip around
//! the particle is α = atan2(l_t − l_p, s_p − s_t) (0 for a centred push, > 0 with the tip on
//! the +x̂ side); |e_off| = |l_t − l_p| = (R + r − δ_t)·cosθ·|sin α|.
//!
//! Friction \[choice\]:
//! - f_τ as in the planar model: STICK k_tt·(R + r)·(θ − θ_a); SLIP s·√((μ_t·N_t)² − f_h²)
//!   (vector Coulomb: the sideways part takes its share of the cone).
//! - f_h: while the particle does not spin (LOCKED), the tip sticks sideways to the particle
//!   surface: f_h = k_tt·(R + r)·cosθ·(α − α_a). The torque about the vertical axis through the
//!   particle centre is T_z = R·cosθ·f_h (the normal force passes through the centre, the
//!   substrate friction acts at the lowest point). When |T_z| exceeds the static pivot torque
//!   χ·μ_s′·N_s·a_s (guard 8) the particle SPINs: with I_p → 0 the torque balance holds the tip
//!   friction at the kinetic pivot limit, f_h = σ·χ·μ_s·N_s·a_s/(R·cosθ) (σ = sgn Ω_v, capped
//!   at μ_t·N_t), and since the tip does not slip sideways the particle turns with the contact
//!   point: ψ = ψ_a + (α − α_a). The spin stops when α reverses (Ω_v crosses 0).
//! - A frictionless tip (μ_t′ = 0) has f_τ = f_h = 0: no torque, no spin.

use crate::equilibrium::{Newton, SolveStats, TipMode, clamped_radii, newton_solve};
use crate::plant::Plant;
use nalgebra::{Matrix3, SMatrix, SVector, Vector2, Vector3};
use nanopush_physics::contact::mindlin_tangential_stiffness;

const NM: f64 = 1e-9;
const NN: f64 = 1e-9;

/// Particle mode at the substrate (in-plane).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SubstrateMode {
    /// Held by static friction; the isotropic tangential spring is anchored at `anchor`
    /// (particle centre l, s, m).
    /// The static threshold heals as in the planar model (`ParticleMode::Stick`).
    Stick {
        /// Particle centre (l, s) at which the stick began, m.
        anchor: Vector2<f64>,
        /// Weakened fraction w₀ of the static excess when the stick began (0: fresh), –.
        weakened: f64,
        /// Time at which the stick began, s.
        since: f64,
    },
    /// Sliding with vector Coulomb friction.
    Slide {
        /// Particle centre (l, s) at the last accepted state, m (start of the slip increment).
        prev: Vector2<f64>,
        /// Slip path length since the stick ended, up to `prev`, m (slip weakening).
        slid: f64,
    },
}

/// Spin of the particle about the vertical axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpinMode {
    /// Not spinning: the pivot friction holds the particle; the tip sticks sideways to its
    /// surface, anchored at the azimuth `anchor` (rad). `yaw` is the particle's yaw ψ (rad).
    Locked {
        /// Tip azimuth α at which the sideways stick began, rad.
        anchor: f64,
        /// Particle yaw ψ, rad.
        yaw: f64,
    },
    /// Spinning with sign `sigma` (+1 counter-clockwise seen from above); the yaw follows the
    /// contact azimuth, ψ = `yaw` + (α − `anchor`).
    Spin {
        /// Spin direction sgn Ω_v.
        sigma: f64,
        /// Tip azimuth α at the start of the spin, rad.
        anchor: f64,
        /// Particle yaw ψ at the start of the spin, rad.
        yaw: f64,
    },
}

/// The discrete state of a spatial contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialDiscrete {
    /// Substrate contact.
    pub particle: SubstrateMode,
    /// Tip contact along τ̂ (the planar slip logic).
    pub tip: TipMode,
    /// Spin about the vertical axis.
    pub spin: SpinMode,
}

/// One solved spatial contact state, push frame (l, s, z). SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialState {
    /// Tip-sphere centre, m.
    pub tip: Vector3<f64>,
    /// Particle centre, m.
    pub particle: Vector3<f64>,
    /// Tip contact radius a_t, m.
    pub tip_radius: f64,
    /// Substrate contact radius a_s, m.
    pub substrate_radius: f64,
    /// Contact angle θ (elevation of the tip centre seen from the particle centre), rad.
    pub theta: f64,
    /// Tip azimuth α around the particle, rad.
    pub azimuth: f64,
    /// Particle yaw ψ, rad.
    pub yaw: f64,
    /// Normal force of the tip on the particle F_n, N.
    pub normal_force: f64,
    /// Tip friction on the particle along τ̂, f_τ, N.
    pub tip_friction: f64,
    /// Tip friction on the particle along the horizontal tangent ĥ, f_h, N.
    pub side_friction: f64,
    /// Force of the tip on the particle F_p (l, s, z), N.
    pub push: Vector3<f64>,
    /// Tip friction normal force N_t = F_n + F_ad,t, N.
    pub tip_normal: f64,
    /// Substrate friction normal force N_s = L_s + F_ad,s, N.
    pub substrate_normal: f64,
    /// Torque of the tip friction about the vertical axis through the particle centre
    /// T_z = R·cosθ·f_h, N·m.
    pub spin_torque: f64,
}

impl SpatialState {
    /// Force on the tip F_tip = −F_p, push frame, N.
    pub fn tip_force(&self) -> Vector3<f64> {
        -self.push
    }

    /// Lateral offset of the tip centre from the particle centre e_off = l_t − l_p, m.
    pub fn offset(&self) -> f64 {
        self.tip.x - self.particle.x
    }

    /// Horizontal push force on the particle F_p,h (l, s), N.
    pub fn push_h(&self) -> Vector2<f64> {
        Vector2::new(self.push.x, self.push.y)
    }
}

/// Initial guess [c_t (l, s, z), c_p (l, s), a_t, a_s] (SI) from a previous state.
pub fn guess_from(s: &SpatialState) -> [f64; 7] {
    [
        s.tip.x,
        s.tip.y,
        s.tip.z,
        s.particle.x,
        s.particle.y,
        s.tip_radius,
        s.substrate_radius,
    ]
}

/// Contact forces for the unknowns (SI); `None` when non-physical. Returns the state and the
/// geometry (m) and substrate-load (N) residuals.
fn forces(
    plant: &Plant,
    disc: &SpatialDiscrete,
    tip: Vector3<f64>,
    p_h: Vector2<f64>,
    a_t: f64,
    a_s: f64,
) -> Option<(SpatialState, f64, f64)> {
    if !(a_t > 0.0 && a_s > 0.0 && tip.iter().chain(p_h.iter()).all(|v| v.is_finite())) {
        return None;
    }
    let z_p = plant.particle_radius - plant.substrate_pair.indentation_from_radius(a_s);
    let c_p = Vector3::new(p_h.x, p_h.y, z_p);
    let d = c_p - tip;
    let dist = d.norm();
    if dist <= 0.0 {
        return None;
    }
    let n = d / dist;
    let cos_t = (n.x * n.x + n.y * n.y).sqrt();
    if cos_t <= 0.0 {
        return None;
    }
    let sin_t = -n.z;
    let theta = sin_t.atan2(cos_t);
    let h = Vector3::new(n.y / cos_t, -n.x / cos_t, 0.0);
    let tau = h.cross(&n);
    let azimuth = (tip.x - p_h.x).atan2(p_h.y - tip.y);
    let f_n = plant.tip_pair.load_from_radius(a_t);
    let n_t = f_n + plant.adhesion_tip;
    let k_tt = mindlin_tangential_stiffness(plant.tip_pair.g_star, a_t);
    let rr = plant.contact_distance();
    // N_s from the substrate contact law (equal to L_s + F_ad,s at the solution)
    let n_s_law = plant.substrate_pair.load_from_radius(a_s) + plant.adhesion_substrate;
    let frictionless = plant.mu_tip.1 <= 0.0;
    let (f_h, yaw) = match disc.spin {
        _ if frictionless => (0.0, spin_yaw(&disc.spin, azimuth)),
        SpinMode::Locked { anchor, yaw } => (k_tt * rr * cos_t * (azimuth - anchor), yaw),
        SpinMode::Spin { sigma, .. } => {
            let pivot = plant.pivot_factor * plant.mu_substrate.0 * n_s_law.max(0.0) * a_s;
            let limit = (pivot / (plant.particle_radius * cos_t)).min(plant.mu_tip.0 * n_t.abs());
            (sigma * limit, spin_yaw(&disc.spin, azimuth))
        }
    };
    let f_tau = match disc.tip {
        _ if frictionless => 0.0,
        TipMode::Slip { s } => {
            let cone = plant.mu_tip.0 * n_t;
            s * (cone * cone - f_h * f_h).max(0.0).sqrt()
        }
        TipMode::Stick { anchor } => k_tt * rr * (theta - anchor),
    };
    let push = n * f_n + tau * f_tau + h * f_h;
    let load_s = -push.z;
    let n_s = load_s + plant.adhesion_substrate;
    let state = SpatialState {
        tip,
        particle: c_p,
        tip_radius: a_t,
        substrate_radius: a_s,
        theta,
        azimuth,
        yaw,
        normal_force: f_n,
        tip_friction: f_tau,
        side_friction: f_h,
        push,
        tip_normal: n_t,
        substrate_normal: n_s,
        spin_torque: plant.particle_radius * cos_t * f_h,
    };
    let delta_t = plant.tip_pair.indentation_from_radius(a_t);
    let r_geom = delta_t - (rr - dist);
    let r_load = plant.substrate_pair.load_from_radius(a_s) - load_s;
    Some((state, r_geom, r_load))
}

/// Particle yaw ψ for the tip azimuth α, rad.
fn spin_yaw(spin: &SpinMode, azimuth: f64) -> f64 {
    match *spin {
        SpinMode::Locked { yaw, .. } => yaw,
        SpinMode::Spin { anchor, yaw, .. } => yaw + (azimuth - anchor),
    }
}

/// The in-plane balance residuals, scaled (nN, nm).
fn balance(plant: &Plant, disc: &SpatialDiscrete, s: &SpatialState) -> Vector2<f64> {
    let f = s.push_h();
    let p = Vector2::new(s.particle.x, s.particle.y);
    match disc.particle {
        SubstrateMode::Stick { anchor, .. } => {
            let k_s = mindlin_tangential_stiffness(plant.substrate_pair.g_star, s.substrate_radius);
            (f - (p - anchor) * k_s) / NN
        }
        SubstrateMode::Slide { prev, slid } => {
            let dp = p - prev;
            let mu = plant.substrate_coefficient(slid + dp.norm());
            let mag = f.norm();
            let dir = if mag > 0.0 { f / mag } else { Vector2::zeros() };
            Vector2::new(
                (mag - mu * s.substrate_normal) / NN,
                (dp.x * dir.y - dp.y * dir.x) / NM,
            )
        }
    }
}

type V7 = SVector<f64, 7>;
type M7 = SMatrix<f64, 7, 7>;

fn residual7(
    plant: &Plant,
    disc: &SpatialDiscrete,
    base: Vector3<f64>,
    compliance: &Matrix3<f64>,
    x: &V7,
) -> Option<(V7, SpatialState)> {
    let tip = Vector3::new(x[0], x[1], x[2]) * NM;
    let p_h = Vector2::new(x[3], x[4]) * NM;
    let (state, r_geom, r_load) = forces(plant, disc, tip, p_h, x[5] * NM, x[6] * NM)?;
    let lever = (tip - base - compliance * state.tip_force()) / NM;
    let bal = balance(plant, disc, &state);
    let r = V7::from_column_slice(&[
        lever.x,
        lever.y,
        lever.z,
        bal.x,
        bal.y,
        r_geom / NM,
        r_load / NN,
    ]);
    r.iter().all(|v| v.is_finite()).then_some((r, state))
}

/// Solves the quasi-static spatial equilibrium at the base position `base` (push frame, m)
/// with the lever compliance `compliance` (push frame, m/N) from the guess `x0` (SI, see
/// [`guess_from`]). `None` when Newton does not converge (no equilibrium near the guess).
pub fn solve(
    plant: &Plant,
    disc: &SpatialDiscrete,
    base: Vector3<f64>,
    compliance: &Matrix3<f64>,
    x0: [f64; 7],
    cfg: &Newton,
    stats: &mut SolveStats,
) -> Option<SpatialState> {
    stats.solves += 1;
    let x = clamped_radii(plant, &V7::from_iterator(x0.iter().map(|v| v / NM)), 5);
    let res = |x: &V7| residual7(plant, disc, base, compliance, &clamped_radii(plant, x, 5));
    let result: Option<(V7, SpatialState)> =
        newton_solve!(7, V7, M7, res, x, [5usize, 6], cfg, stats);
    let (x, state) = result?;
    (x[5] > plant.tip_radius_min / NM).then_some(state)
}

/// Guard values of a spatial contact (MODEL.md §6.6): positive means the guard fired.
#[derive(Debug, Clone, Copy)]
pub struct SpatialGuards {
    /// Guard 3: tip STICK and |f| > μ_t′·N_t, N.
    pub tip_cone: f64,
    /// Guard 5: particle STICK and |F_p,h| > μ_s′·N_s, N.
    pub shear: f64,
    /// Guard 8: LOCKED and |T_z| > χ·μ_s′·N_s·a_s, N·m.
    pub spin: f64,
    /// Guard 1: N_t ≤ 0 or |e_off| ≥ (R + r)·cosθ (the larger, N or m: only the sign counts).
    pub lost: f64,
    /// Guard 2: N_s ≤ 0, N.
    pub lifted: f64,
}

impl SpatialGuards {
    /// Evaluates the guards of `s` in the discrete state `disc` at time `t` (s).
    pub fn of(plant: &Plant, disc: &SpatialDiscrete, s: &SpatialState, t: f64) -> SpatialGuards {
        let frictionless = plant.mu_tip.1 <= 0.0;
        SpatialGuards {
            tip_cone: match disc.tip {
                TipMode::Stick { .. } if !frictionless => {
                    s.tip_friction.hypot(s.side_friction) - plant.mu_tip.1 * s.tip_normal
                }
                _ => f64::NEG_INFINITY,
            },
            shear: match disc.particle {
                SubstrateMode::Stick {
                    weakened, since, ..
                } => {
                    s.push_h().norm()
                        - plant.substrate_static(weakened, since, t) * s.substrate_normal
                }
                SubstrateMode::Slide { .. } => f64::NEG_INFINITY,
            },
            spin: match disc.spin {
                SpinMode::Locked { .. } if !frictionless => {
                    s.spin_torque.abs()
                        - plant.pivot_factor
                            * plant.mu_substrate.1
                            * s.substrate_normal
                            * s.substrate_radius
                }
                _ => f64::NEG_INFINITY,
            },
            lost: (-s.tip_normal).max(s.offset().abs() - plant.contact_distance() * s.theta.cos()),
            lifted: -s.substrate_normal,
        }
    }

    /// Whether any guard fired.
    pub fn any(&self) -> bool {
        self.tip_cone > 0.0
            || self.shear > 0.0
            || self.spin > 0.0
            || self.lost > 0.0
            || self.lifted > 0.0
    }
}

/// Derivative guards between two consecutive states `a` → `b` (MODEL.md §6.6 rows 4, 6, 8):
/// (particle re-stick: the slide reverses against the force; tip re-stick: θ reverses against
/// the slip; spin stop: α reverses against the spin).
pub fn derivative_guards(
    plant: &Plant,
    disc: &SpatialDiscrete,
    a: &SpatialState,
    b: &SpatialState,
) -> (bool, bool, bool) {
    let restick = match disc.particle {
        SubstrateMode::Slide { .. } => {
            let f = b.push_h();
            let dp = Vector2::new(b.particle.x - a.particle.x, b.particle.y - a.particle.y);
            f.norm() > 0.0 && dp.dot(&f) / f.norm() < -1e-15
        }
        SubstrateMode::Stick { .. } => false,
    };
    let tip_stick = match disc.tip {
        TipMode::Slip { s } => plant.mu_tip.1 > 0.0 && s * (b.theta - a.theta) < -1e-13,
        TipMode::Stick { .. } => false,
    };
    let spin_stop = match disc.spin {
        SpinMode::Spin { sigma, .. } => sigma * (b.azimuth - a.azimuth) < -1e-13,
        SpinMode::Locked { .. } => false,
    };
    (restick, tip_stick, spin_stop)
}

/// The discrete state after accepting `s` in `disc`: a sliding particle's slip increment
/// starts again from `s`.
pub fn accept(disc: SpatialDiscrete, s: &SpatialState) -> SpatialDiscrete {
    let mut d = disc;
    if let SubstrateMode::Slide { prev, slid } = disc.particle {
        let p = Vector2::new(s.particle.x, s.particle.y);
        d.particle = SubstrateMode::Slide {
            prev: p,
            slid: slid + (p - prev).norm(),
        };
    }
    d
}
