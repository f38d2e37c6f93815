//! The fast states solved algebraically: the contact equilibrium of the massless particle, the
//! two compliant contacts and (quasi-statically) the cantilever, for a given base position and
//! discrete mode (MODEL.md §6.2, §6.4, §7.2 `hybrid_quasistatic`).
//!
//! Unknowns, in scaled units (nm): x = [y_t, z_t, y_p, a_t, a_s] — tip-sphere centre, particle
//! centre y, tip and substrate contact radii. Parametrising the contacts by their radii makes
//! every contact law explicit (P(a), δ(a)), so a residual needs no inner root finding.
//!
//! Residuals (nm for lengths, nN for forces):
//! 1. cantilever, 2 rows: c_t − b − C_lab·F_tip = 0 with F_tip = −F_p (quasi-static lever;
//!    the dynamic phase replaces these rows by the equation of motion);
//! 2. particle horizontal balance: STICK F_p,y − k_s·(y_p − y_anchor) = 0,
//!    SLIDE F_p,y − μ(u)·N_s = 0;
//! 3. tip geometry: δ_t(a_t) − (R + r − |c_t − c_p|) = 0;
//! 4. substrate load: P_s(a_s) − L_s = 0, L_s = −F_p,z, with z_p = R − δ_s(a_s).
//!
//! Forces: F_n = P_t(a_t); N_t = F_n + F_ad,t; tip friction f_t = s·μ_t·N_t (slip) or
//! k_tt·(R + r)·(θ − θ_a) (stick, k_tt = 8G*·a_t); F_p = F_n·n̂ + f_t·τ̂; N_s = L_s + F_ad,s.

use crate::plant::Plant;
use nalgebra::{SMatrix, SVector, Vector2};
use nanopush_physics::contact::mindlin_tangential_stiffness;
use nanopush_physics::params::FrictionTransition;

const NM: f64 = 1e-9;
const NN: f64 = 1e-9;

/// Particle mode at the substrate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParticleMode {
    /// Held by static friction; the tangential spring is anchored at `anchor` (particle y, m).
    /// The static threshold is μ_s + (μ_s′ − μ_s)·(1 − w(t)), with w the weakened fraction
    /// `weakened` at the stick time `since`, healed by `friction.healing` (`Plant::substrate_healed`).
    Stick {
        /// Particle centre y at which the stick began, m.
        anchor: f64,
        /// Weakened fraction w₀ of the static excess when the stick began (0: fresh), –.
        weakened: f64,
        /// Time at which the stick began, s.
        since: f64,
    },
    /// Sliding forward with kinetic friction; `origin` is where the slip began (m), for slip
    /// weakening.
    Slide {
        /// Particle centre y at the start of the slip, m.
        origin: f64,
    },
    /// Rolling forward without slip at the substrate, against the rolling resistance
    /// M_r = ξ·N_s (MODEL.md §6.4, `push.rolling = on`); the spin is Ω = ẏ_p/R.
    Roll {
        /// Particle centre y at the start of the roll, m.
        origin: f64,
    },
}

/// Tip mode at the particle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TipMode {
    /// Tip stuck to the particle surface at the contact angle `anchor` (rad).
    Stick {
        /// Contact angle at which the stick began, rad.
        anchor: f64,
    },
    /// Tip slipping over the particle: `s = +1` up, `−1` down.
    Slip {
        /// Slip direction.
        s: f64,
    },
}

/// The discrete state of a contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Discrete {
    /// Substrate contact.
    pub particle: ParticleMode,
    /// Tip contact.
    pub tip: TipMode,
}

/// One solved contact state. SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactState {
    /// Tip-sphere centre (y, z), m.
    pub tip: Vector2<f64>,
    /// Particle centre (y, z), m.
    pub particle: Vector2<f64>,
    /// Tip contact radius a_t, m.
    pub tip_radius: f64,
    /// Substrate contact radius a_s, m.
    pub substrate_radius: f64,
    /// Contact angle θ, rad.
    pub theta: f64,
    /// Normal force of the tip on the particle F_n (JKR load, compressive positive), N.
    pub normal_force: f64,
    /// Tip friction on the particle along τ̂, f_t, N.
    pub tip_friction: f64,
    /// Force of the tip on the particle F_p (y, z), N.
    pub push: Vector2<f64>,
    /// Substrate friction normal force N_s = L_s + F_ad,s, N.
    pub substrate_normal: f64,
    /// Tip friction normal force N_t = F_n + F_ad,t, N.
    pub tip_normal: f64,
    /// Friction of the substrate on the particle F_fs (y), N.
    pub substrate_friction: f64,
}

impl ContactState {
    /// Force on the tip F_tip = −F_p, N.
    pub fn tip_force(&self) -> Vector2<f64> {
        -self.push
    }
}

type V5 = SVector<f64, 5>;
type M5 = SMatrix<f64, 5, 5>;
type V3 = SVector<f64, 3>;
type M3 = SMatrix<f64, 3, 3>;

/// Evaluates the contact forces for the unknowns (SI); `None` when a radius is non-physical.
fn forces(
    plant: &Plant,
    frozen: &Frozen,
    tip: Vector2<f64>,
    y_p: f64,
    a_t: f64,
    a_s: f64,
) -> Option<(ContactState, f64, f64)> {
    if !(a_t > 0.0 && a_s > 0.0 && tip.iter().all(|v| v.is_finite()) && y_p.is_finite()) {
        return None;
    }
    let z_p = plant.particle_radius - plant.substrate_pair.indentation_from_radius(a_s);
    let d = Vector2::new(y_p - tip.x, z_p - tip.y);
    let dist = d.norm();
    if dist <= 0.0 {
        return None;
    }
    let (cos_t, sin_t) = (d.x / dist, -d.y / dist);
    let disc = &frozen.disc;
    // a slipping tip's residuals do not need θ: it is set once the solve has converged
    // ([`with_angle`]), which saves an `atan2` per residual
    let theta = match disc.tip {
        TipMode::Stick { anchor } => anchor + angle_from(frozen.anchor, cos_t, sin_t),
        TipMode::Slip { .. } => f64::NAN,
    };
    let normal = Vector2::new(cos_t, -sin_t);
    let tangent = Vector2::new(sin_t, cos_t);
    let delta_t = plant.tip_pair.indentation_from_radius(a_t);
    let f_n = plant.tip_pair.load_from_radius(a_t);
    let n_t = f_n + plant.adhesion_tip;
    let f_t = match disc.tip {
        TipMode::Slip { s } => s * plant.mu_tip.0 * n_t,
        TipMode::Stick { anchor } => {
            mindlin_tangential_stiffness(plant.tip_pair.g_star, a_t)
                * plant.contact_distance()
                * (theta - anchor)
        }
    };
    let push = normal * f_n + tangent * f_t;
    let load_s = -push.y;
    let n_s = load_s + plant.adhesion_substrate;
    let state = ContactState {
        tip,
        particle: Vector2::new(y_p, z_p),
        tip_radius: a_t,
        substrate_radius: a_s,
        theta,
        normal_force: f_n,
        tip_friction: f_t,
        push,
        substrate_normal: n_s,
        tip_normal: n_t,
        substrate_friction: -push.x,
    };
    // geometry and substrate-load residuals (SI)
    let r_geom = delta_t - (plant.contact_distance() - dist);
    let r_load = plant.substrate_pair.load_from_radius(a_s) - load_s;
    Some((state, r_geom, r_load))
}

/// A discrete state with what its residuals need precomputed: (sin θ_a, cos θ_a) of a
/// sticking tip's anchor (0 and 1 otherwise), so a residual needs no trigonometry.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Frozen {
    /// The discrete state.
    pub disc: Discrete,
    anchor: (f64, f64),
}

impl Frozen {
    /// Precomputes the residual constants of `disc`.
    pub(crate) fn new(disc: &Discrete) -> Frozen {
        let anchor = match disc.tip {
            TipMode::Stick { anchor } => anchor.sin_cos(),
            TipMode::Slip { .. } => (0.0, 1.0),
        };
        Frozen {
            disc: *disc,
            anchor,
        }
    }
}

/// The angle θ − θ_a (rad) of the unit vector (cos θ, sin θ) from the reference angle θ_a:
/// atan(u) of u = tan(θ − θ_a) = (sinθ·cosθ_a − cosθ·sinθ_a)/(cosθ·cosθ_a + sinθ·sinθ_a). Near
/// the reference (|u| ≤ 0.05, about 2.9°: a sticking tip stays much closer to its anchor) by
/// the odd series u − u³/3 + … + u⁹/9, whose first omitted term u¹¹/11 is below 5e-16; farther
/// out by `atan2`. The series saves the `atan2` of every residual evaluation of a sticking tip.
fn angle_from((sin_r, cos_r): (f64, f64), cos_t: f64, sin_t: f64) -> f64 {
    let y = sin_t * cos_r - cos_t * sin_r;
    let x = cos_t * cos_r + sin_t * sin_r;
    if x > 0.0 && y.abs() <= 0.05 * x {
        let u = y / x;
        let u2 = u * u;
        u * (1.0 + u2 * (-1.0 / 3.0 + u2 * (0.2 + u2 * (-1.0 / 7.0 + u2 / 9.0))))
    } else {
        y.atan2(x)
    }
}

/// The state with its contact angle θ = atan2(−(z_p − z_t), y_p − y_t) set, if the residual
/// evaluation left it out (a slipping tip).
pub(crate) fn with_angle(mut s: ContactState) -> ContactState {
    if s.theta.is_nan() {
        let d = s.particle - s.tip;
        s.theta = (-d.y).atan2(d.x);
    }
    s
}

/// The particle horizontal-balance residual, N.
fn balance(plant: &Plant, disc: &Discrete, s: &ContactState) -> f64 {
    match disc.particle {
        ParticleMode::Stick { anchor, .. } => {
            let k_s = mindlin_tangential_stiffness(plant.substrate_pair.g_star, s.substrate_radius);
            s.push.x - k_s * (s.particle.x - anchor)
        }
        ParticleMode::Slide { origin } => {
            let mu = match plant.transition {
                FrictionTransition::Step => plant.mu_substrate.0,
                FrictionTransition::SlipWeakening => {
                    plant.substrate_coefficient((s.particle.x - origin).max(0.0))
                }
            };
            s.push.x - mu * s.substrate_normal
        }
        // massless sphere: torque about its centre R·f_t − R·F_fs − ξ·N_s = 0 with the
        // horizontal balance F_fs = −F_p,y
        ParticleMode::Roll { .. } => {
            s.push.x + s.tip_friction
                - plant.rolling_arm * s.substrate_normal / plant.particle_radius
        }
    }
}

/// Solver settings and counters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Newton {
    /// Convergence tolerance on the scaled step, nm.
    pub tolerance_nm: f64,
    /// Iteration limit.
    pub max_iterations: usize,
}

impl Default for Newton {
    fn default() -> Self {
        Newton {
            tolerance_nm: 1e-9,
            max_iterations: 60,
        }
    }
}

/// Work counters of the algebraic solves.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct SolveStats {
    /// Equilibrium solves.
    pub solves: u64,
    /// Newton iterations over all solves.
    pub iterations: u64,
    /// Residual evaluations (including finite-difference Jacobians).
    pub residual_evaluations: u64,
}

/// Initial guess of the unknowns from a previous state.
pub fn guess_from(state: &ContactState) -> [f64; 5] {
    [
        state.tip.x,
        state.tip.y,
        state.particle.x,
        state.tip_radius,
        state.substrate_radius,
    ]
}

fn residual5(
    plant: &Plant,
    frozen: &Frozen,
    base: Vector2<f64>,
    x: &V5,
) -> Option<(V5, ContactState)> {
    let disc = &frozen.disc;
    let tip = Vector2::new(x[0], x[1]) * NM;
    let (state, r_geom, r_load) = forces(plant, frozen, tip, x[2] * NM, x[3] * NM, x[4] * NM)?;
    let lever = tip - base - plant.compliance * state.tip_force();
    let r = V5::new(
        lever.x / NM,
        lever.y / NM,
        balance(plant, disc, &state) / NN,
        r_geom / NM,
        r_load / NN,
    );
    r.iter().all(|v| v.is_finite()).then_some((r, state))
}

/// Residuals of the three particle unknowns [y_p, a_t, a_s] (nm) at a given tip position (m),
/// scaled as in the module doc (nN, nm); `None` when a radius is non-physical.
pub(crate) fn residual3(
    plant: &Plant,
    frozen: &Frozen,
    tip: Vector2<f64>,
    x: &V3,
) -> Option<(V3, ContactState)> {
    let disc = &frozen.disc;
    let (state, r_geom, r_load) = forces(plant, frozen, tip, x[0] * NM, x[1] * NM, x[2] * NM)?;
    let r = V3::new(balance(plant, disc, &state) / NN, r_geom / NM, r_load / NN);
    r.iter().all(|v| v.is_finite()).then_some((r, state))
}

/// The scaled unknowns `x` with the two contact radii at `first`, `first + 1` (a_t, a_s)
/// raised to their lower bounds ([`clamp_radii`]).
pub(crate) fn clamped_radii<const N: usize>(
    plant: &Plant,
    x: &SVector<f64, N>,
    first: usize,
) -> SVector<f64, N> {
    let mut x = *x;
    let (mut a_t, mut a_s) = (x[first], x[first + 1]);
    clamp_radii(plant, &mut a_t, &mut a_s);
    x[first] = a_t;
    x[first + 1] = a_s;
    x
}

/// Lower bounds of the scaled unknowns (radii must stay on the stable branch / positive).
fn clamp_radii(plant: &Plant, a_t: &mut f64, a_s: &mut f64) {
    let a_t_min = (plant.tip_radius_min / NM) * (1.0 + 1e-9) + 1e-12;
    if *a_t < a_t_min {
        *a_t = a_t_min;
    }
    if *a_s < 1e-6 {
        *a_s = 1e-6;
    }
}

/// Forward-difference Jacobian of `res` at `x` (with r = res(x)), increments
/// 1e-6·(1 + 10⁻³·|xⱼ|) of the scaled unknowns; `None` where a neighbouring point is
/// non-physical.
pub(crate) fn fd_jacobian<const N: usize, S, F>(
    res: &F,
    x: &SVector<f64, N>,
    r: &SVector<f64, N>,
    stats: &mut SolveStats,
) -> Option<SMatrix<f64, N, N>>
where
    F: Fn(&SVector<f64, N>) -> Option<(SVector<f64, N>, S)>,
{
    let mut jac = SMatrix::<f64, N, N>::zeros();
    for j in 0..N {
        let h = 1e-6 * (1.0 + x[j].abs() * 1e-3);
        let mut xp = *x;
        xp[j] += h;
        stats.residual_evaluations += 1;
        let (rp, _) = res(&xp)?;
        jac.set_column(j, &((rp - r) / h));
    }
    Some(jac)
}

/// Largest ratio of successive quasi-Newton steps before a kept Jacobian counts as stale.
pub(crate) const CHORD_CONTRACTION: f64 = 0.3;

/// Quasi-Newton iterations x ← x − H·r(x) from `x0`, starting from a kept inverse Jacobian H
/// that each step improves by Broyden's ("good") rank-one update of the inverse,
/// H ← H + (s − H·y)·sᵀH/(sᵀH·y) with s the step and y the change of the residual (Dennis &
/// Schnabel, *Numerical Methods for Unconstrained Optimization*, §8.1), with the step
/// limits and result of `equilibrium`'s Newton; converged when every component of the
/// correction is below `cfg.tolerance_nm` (scaled units) or the rounding of that unknown, and the
/// residual below 1e-6. `None` when a step contracts by less than `contraction` (the kept
/// Jacobian is too stale) or the iteration fails.
///
/// `radii` lists the unknowns that are contact radii (steps limited to half their value;
/// other unknowns to 5 nm). The update matters: the particle residual is ill-conditioned (a sliding particle's
/// balance row hardly depends on its position, 0.09 nN/nm against ~40 nN/nm in the contact
/// rows), so a kept inverse from a nearby tip position contracts by only ~1/6 per step
/// without it; the updated inverse also serves the next solves.
pub(crate) fn quasi_newton<const N: usize, S, F>(
    res: &F,
    x0: SVector<f64, N>,
    inverse: &mut SMatrix<f64, N, N>,
    radii: &[usize],
    cfg: &Newton,
    contraction: f64,
    stats: &mut SolveStats,
) -> Option<(SVector<f64, N>, S)>
where
    F: Fn(&SVector<f64, N>) -> Option<(SVector<f64, N>, S)>,
{
    let mut x = x0;
    let mut previous = f64::INFINITY;
    let mut last: Option<(SVector<f64, N>, SVector<f64, N>)> = None;
    let tolerance = cfg.tolerance_nm;
    for _ in 0..cfg.max_iterations {
        stats.residual_evaluations += 1;
        let (r, state) = res(&x)?;
        if let Some((s, r_prev)) = last {
            let y = r - r_prev;
            let hy = *inverse * y;
            let denom = s.dot(&hy);
            if denom.abs() > 1e-12 * s.norm() * hy.norm() {
                let update = (s - hy) * (inverse.transpose() * s).transpose() / denom;
                *inverse += update;
            }
        }
        stats.iterations += 1;
        let step = -(*inverse * r);
        // limit the step: 5 nm on positions, half the radius on the radii
        let mut scale: f64 = 1.0;
        for j in 0..N {
            let limit = if radii.contains(&j) {
                0.5 * x[j].abs().max(1e-3)
            } else {
                5.0
            };
            if step[j].abs() * scale > limit {
                scale = limit / step[j].abs();
            }
        }
        let norm = step.amax() * scale;
        // converged: the correction from x is below the tolerance (or at the rounding of x),
        // so x and its state are the solution to it (no residual evaluation after the last
        // step)
        let settled =
            (0..N).all(|j| step[j].abs() <= tolerance.max(4.0 * f64::EPSILON * x[j].abs()));
        if settled && scale == 1.0 {
            return (r.amax() < 1e-6).then_some((x, state));
        }
        if norm > contraction * previous {
            return None;
        }
        x += step * scale;
        last = Some((step * scale, r));
        previous = norm;
    }
    None
}

macro_rules! newton_solve {
    ($n:expr, $vec:ty, $mat:ty, $res:expr, $x0:expr, $radii:expr, $cfg:expr, $stats:expr) => {{
        let mut x: $vec = $x0;
        let mut out = None;
        for _ in 0..$cfg.max_iterations {
            $stats.iterations += 1;
            $stats.residual_evaluations += 1;
            let Some((r, _)) = $res(&x) else { break };
            let Some(jac): Option<$mat> = $crate::equilibrium::fd_jacobian(&$res, &x, &r, $stats)
            else {
                break;
            };
            let Some(step) = jac.lu().solve(&(-r)) else {
                break;
            };
            // limit the step: 5 nm on positions, half the radius on radii
            let mut scale: f64 = 1.0;
            for j in 0..$n {
                let limit = if $radii.contains(&j) {
                    0.5 * x[j].abs().max(1e-3)
                } else {
                    5.0
                };
                if step[j].abs() * scale > limit {
                    scale = limit / step[j].abs();
                }
            }
            let step = step * scale;
            // converged: every correction is below the tolerance or at the rounding of its
            // unknown (a few ulps: positions of ~10⁴ nm have ulps of ~10⁻¹² nm, so a tighter
            // tolerance alone could never be met)
            let settled = (0..$n).all(|j| {
                step[j].abs() < $cfg.tolerance_nm
                    || step[j].abs() <= 4.0 * f64::EPSILON * x[j].abs()
            });
            x += step;
            if settled && scale == 1.0 {
                $stats.residual_evaluations += 1;
                out = $res(&x).and_then(|(r, s)| (r.amax() < 1e-6).then_some((x, s)));
                break;
            }
        }
        out
    }};
}

pub(crate) use newton_solve;

/// Solves the quasi-static contact equilibrium at base position `base` (m) from the guess
/// `x0` (SI, see [`guess_from`]). `None` when Newton does not converge: no equilibrium near
/// the guess (a fold: the tip snaps off or the particle jumps).
pub fn solve_static(
    plant: &Plant,
    disc: &Discrete,
    base: Vector2<f64>,
    x0: [f64; 5],
    cfg: &Newton,
    stats: &mut SolveStats,
) -> Option<ContactState> {
    solve_static_with(plant, disc, base, x0, cfg, None, stats)
}

/// An inverse Jacobian of the quasi-static residual (scaled, see the module doc) kept between
/// the solves along a base path, with the discrete modes it was taken in.
#[derive(Debug, Clone, Copy)]
pub(crate) struct KeptJacobian {
    modes: (
        std::mem::Discriminant<ParticleMode>,
        std::mem::Discriminant<TipMode>,
    ),
    inverse: M5,
}

fn modes_of(
    disc: &Discrete,
) -> (
    std::mem::Discriminant<ParticleMode>,
    std::mem::Discriminant<TipMode>,
) {
    (
        std::mem::discriminant(&disc.particle),
        std::mem::discriminant(&disc.tip),
    )
}

/// [`solve_static`] with an inverse Jacobian kept in `kept` between calls: when one from the
/// same modes is kept, Broyden quasi-Newton iterations from it ([`quasi_newton`]) solve from
/// the guess with about one residual per iteration instead of six; when it is stale (slow
/// contraction) or missing, Newton decides as in [`solve_static`] and the Jacobian at its
/// solution is kept. Along a base path the equilibrium moves little from one solve to the
/// next, so most solves take two or three residuals. `None` when Newton finds no equilibrium
/// from the guess (a fold).
pub(crate) fn solve_static_kept(
    plant: &Plant,
    disc: &Discrete,
    base: Vector2<f64>,
    x0: [f64; 5],
    cfg: &Newton,
    kept: &mut Option<KeptJacobian>,
    stats: &mut SolveStats,
) -> Option<ContactState> {
    // A slipping tip keeps Newton: its re-stick guard (θ reversing by 1e-13 rad) sits at the
    // rounding of the contact angle, where near the seed's μ ≈ 0.6 singularity (θ steady to
    // 1e-14 rad per step) only Newton's quadratically converged solution decides it as
    // before (with the quasi-Newton one the Fig. 19 point μ = 0.6 re-stuck its tip).
    match disc.tip {
        TipMode::Stick { .. } => solve_static_with(plant, disc, base, x0, cfg, Some(kept), stats),
        TipMode::Slip { .. } => solve_static_with(plant, disc, base, x0, cfg, None, stats),
    }
}

fn solve_static_with(
    plant: &Plant,
    disc: &Discrete,
    base: Vector2<f64>,
    x0: [f64; 5],
    cfg: &Newton,
    kept: Option<&mut Option<KeptJacobian>>,
    stats: &mut SolveStats,
) -> Option<ContactState> {
    stats.solves += 1;
    let x = clamped_radii(plant, &V5::from_iterator(x0.iter().map(|v| v / NM)), 3);
    let frozen = Frozen::new(disc);
    let res = |x: &V5| residual5(plant, &frozen, base, &clamped_radii(plant, x, 3));
    let modes = modes_of(disc);
    let mut kept = kept;
    if let Some(slot) = kept.as_deref_mut()
        && let Some(k) = slot.filter(|k| k.modes == modes)
    {
        let mut inverse = k.inverse;
        // 10³ below Newton's step tolerance: Newton's last step leaves an error far below its
        // size, a superlinear iteration one comparable to it, and the derivative guards
        // (θ reversing by 1e-13 rad, the particle by 1e-15 m) need the solution to rounding
        if let Some((x, state)) = quasi_newton(
            &res,
            x,
            &mut inverse,
            &[3, 4],
            &Newton {
                tolerance_nm: cfg.tolerance_nm * 1e-3,
                ..*cfg
            },
            CHORD_CONTRACTION,
            stats,
        ) {
            *slot = Some(KeptJacobian { modes, inverse });
            return (x[3] > plant.tip_radius_min / NM).then(|| with_angle(state));
        }
    }
    let result: Option<(V5, ContactState)> =
        newton_solve!(5, V5, M5, res, x, [3usize, 4], cfg, stats);
    let (x, state) = result?;
    if let Some(slot) = kept {
        stats.residual_evaluations += 1;
        *slot = res(&x)
            .and_then(|(r, _)| fd_jacobian(&res, &x, &r, stats))
            .and_then(|j| j.try_inverse())
            .map(|inverse| KeptJacobian { modes, inverse });
    }
    (x[3] > plant.tip_radius_min / NM).then(|| with_angle(state))
}

/// Solves the particle and contact unknowns for a given tip position (m), for the dynamic
/// phase. `guess` is [y_p, a_t, a_s] in m.
pub fn solve_particle(
    plant: &Plant,
    disc: &Discrete,
    tip: Vector2<f64>,
    guess: [f64; 3],
    cfg: &Newton,
    stats: &mut SolveStats,
) -> Option<ContactState> {
    stats.solves += 1;
    let x0 = V3::from_iterator(guess.iter().map(|v| v / NM));
    let frozen = Frozen::new(disc);
    let res = |x: &V3| residual3(plant, &frozen, tip, &clamped_radii(plant, x, 1));
    let result: Option<(V3, ContactState)> =
        newton_solve!(3, V3, M3, res, x0, [1usize, 2], cfg, stats);
    let (x, state) = result?;
    (x[1] > plant.tip_radius_min / NM).then(|| with_angle(state))
}
