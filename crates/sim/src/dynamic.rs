//! The dynamic phase: when the quasi-static equilibrium branch ends (an unstable friction drop,
//! MODEL.md §6.4 stick–slip), the cantilever point mass is integrated in time while the
//! massless particle and the contacts stay algebraic, until the particle sticks again.
//!
//! Equation of motion (MODEL.md §6.4), lab (y, z):
//!
//! ```text
//! m_t·c̈_t = −K_lab·(c_t − b) − c·(ċ_t − ḃ) + F_tip(c_t)
//! ```
//!
//! With the particle massless the contact stiffnesses (~10⁹ rad/s against the particle mass)
//! never enter the time integration. What remains is stiff all the same: in contact the lever's
//! stiff y-mode (K_yy ≈ 3.4×10⁴ N/m on m_t, period ~0.16 µs) and the tip on its contact
//! (periods ~0.1–0.2 µs) against the slip itself, half a free lever period (~3.7 µs by
//! default). An explicit method must follow the stiff modes (Dormand–Prince needed ~430 steps
//! of ~8.6 ns per slip). The phase is therefore integrated with the L-stable Radau IIA method of
//! order 5 (`radau.rs`), which damps the stiff modes (their amplitude is ~1 pm, their
//! damping time ~0.2 ms: irrelevant to the slip) and follows the slip with ~40 steps. The
//! particle unknowns are solved at every stage by chord iterations with a kept linearisation
//! and a first-order prediction. The state is scaled to nm, nm/µs and µs so the tolerances
//! mean something.

use crate::equilibrium::{
    ContactState, Discrete, Frozen, Newton, SolveStats, clamped_radii, quasi_newton, residual3,
    solve_particle, with_angle,
};
use crate::plant::Plant;
use crate::radau::{self, M4, V4};
use nalgebra::{SMatrix, SVector, Vector2};
use ode_solvers::{Dopri5, System, Vector4};
use std::cell::RefCell;
use std::rc::Rc;

const NM: f64 = 1e-9;
const US: f64 = 1e-6;

type V3 = SVector<f64, 3>;
type M3 = SMatrix<f64, 3, 3>;

use crate::equilibrium::CHORD_CONTRACTION;

/// The linearisation kept between chord solves: the inverse Jacobian J_x⁻¹ of the particle
/// residual in its unknowns, the sensitivity S = −J_x⁻¹·J_c of the unknowns to the tip
/// position (nm per nm), which predicts the next solution from the last one and gives the
/// particle velocity ẏ_p = S₀·ċ_t, and the total derivative G = ∂F_p/∂c_t + ∂F_p/∂x·S of the
/// tip's force on the particle along the equilibrium (N per nm), which gives the lever
/// Jacobian. `tip` is where it was taken (m): `inverse` is improved by the quasi-Newton
/// updates of later solves, S and G stay those of `tip`.
#[derive(Debug, Clone, Copy)]
struct Chord {
    inverse: M3,
    sensitivity: SMatrix<f64, 3, 2>,
    force_gradient: SMatrix<f64, 2, 2>,
    tip: Vector2<f64>,
}

/// Finite-difference linearisation of the particle residual `res(tip, x)` at (`tip` m, `x`
/// scaled), with the differences of `equilibrium`'s Newton; `None` where it is singular or a
/// neighbouring point is non-physical.
fn linearise<F>(res: &F, tip: Vector2<f64>, x: &V3, stats: &mut SolveStats) -> Option<Chord>
where
    F: Fn(Vector2<f64>, &V3) -> Option<(V3, ContactState)>,
{
    stats.residual_evaluations += 1;
    let (r, state) = res(tip, x)?;
    let mut jac = M3::zeros();
    let mut push_x = SMatrix::<f64, 2, 3>::zeros();
    for j in 0..3 {
        let h = 1e-6 * (1.0 + x[j].abs() * 1e-3);
        let mut xp = *x;
        xp[j] += h;
        stats.residual_evaluations += 1;
        let (rp, sp) = res(tip, &xp)?;
        jac.set_column(j, &((rp - r) / h));
        push_x.set_column(j, &((sp.push - state.push) / h));
    }
    let mut jac_tip = SMatrix::<f64, 3, 2>::zeros();
    let mut push_tip = SMatrix::<f64, 2, 2>::zeros();
    for j in 0..2 {
        let h = 1e-6;
        let mut tp = tip;
        tp[j] += h * NM;
        stats.residual_evaluations += 1;
        let (rp, sp) = res(tp, x)?;
        jac_tip.set_column(j, &((rp - r) / h));
        push_tip.set_column(j, &((sp.push - state.push) / h));
    }
    let inverse = jac.try_inverse()?;
    let sensitivity = -(inverse * jac_tip);
    Some(Chord {
        inverse,
        sensitivity,
        force_gradient: push_tip + push_x * sensitivity,
        tip,
    })
}

/// The particle residual at (tip m, x scaled) with the radii clamped to their bounds.
fn particle_residual<'a>(
    plant: &'a Plant,
    disc: &Discrete,
) -> impl Fn(Vector2<f64>, &V3) -> Option<(V3, ContactState)> + 'a {
    let frozen = Frozen::new(disc);
    move |tip: Vector2<f64>, x: &V3| residual3(plant, &frozen, tip, &clamped_radii(plant, x, 1))
}

/// The scaled particle unknowns [y_p, a_t, a_s] (nm) of a contact state.
fn unknowns(s: &ContactState) -> V3 {
    V3::new(s.particle.x, s.tip_radius, s.substrate_radius) / NM
}

/// Solves the particle unknowns at a tip position (m) like
/// [`solve_particle`](crate::equilibrium::solve_particle), to the same tolerance, but by chord
/// iterations with a linearisation kept in `kept` between calls, starting from the first-order
/// prediction x(`from`) + S·(tip − tip(`from`)). Along a trajectory the Jacobian changes
/// little from one stage to the next, so a solve costs about one residual per iteration
/// instead of four. A stale linearisation (slow contraction) is refreshed once at the
/// prediction; if that also fails, the full Newton solve from `from` decides.
fn solve_particle_chord(
    plant: &Plant,
    disc: &Discrete,
    tip: Vector2<f64>,
    from: &ContactState,
    cfg: &Newton,
    kept: &mut Option<Chord>,
    stats: &mut SolveStats,
) -> Option<ContactState> {
    let res = particle_residual(plant, disc);
    let at_tip = |x: &V3| res(tip, x);
    let last = unknowns(from);
    let shift = (tip - from.tip) / NM;
    for fresh in [false, true] {
        let predicted = |k: &Option<Chord>| k.map_or(last, |k| last + k.sensitivity * shift);
        if fresh || kept.is_none() {
            *kept = linearise(&res, tip, &predicted(kept), stats);
        }
        let Some(mut chord) = *kept else { break };
        let contraction = if fresh { 1.0 } else { CHORD_CONTRACTION };
        let x0 = predicted(kept);
        if let Some((x, state)) = quasi_newton(
            &at_tip,
            x0,
            &mut chord.inverse,
            &[1, 2],
            cfg,
            contraction,
            stats,
        ) {
            *kept = Some(chord);
            stats.solves += 1;
            return (x[1] > plant.tip_radius_min / NM).then(|| with_angle(state));
        }
        if fresh {
            break;
        }
    }
    *kept = None;
    let guess = [from.particle.x, from.tip_radius, from.substrate_radius];
    solve_particle(plant, disc, tip, guess, cfg, stats)
}

/// Most accepted steps between fresh particle linearisations in a dynamic phase.
const REFRESH_EVERY: u32 = 4;

/// Why a dynamic phase ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DynamicEnd {
    /// The particle velocity returned to zero: it sticks again.
    Restick,
    /// No contact equilibrium: the tip lost the particle.
    Lost,
    /// The time cap was reached with the particle still sliding.
    Capped,
}

/// The state at the end of a dynamic phase. SI units.
#[derive(Debug, Clone, Copy)]
pub struct DynamicOutcome {
    /// Why it ended.
    pub end: DynamicEnd,
    /// End time, s.
    pub t: f64,
    /// Tip-sphere centre, m.
    pub tip: Vector2<f64>,
    /// Tip velocity, m/s.
    pub velocity: Vector2<f64>,
    /// Contact state at the end (the last valid one when the contact was lost).
    pub state: ContactState,
    /// Accepted integrator steps.
    pub steps: u64,
}

/// The base motion during a phase: b(t) = b₀ + ḃ·(t − t₀).
#[derive(Debug, Clone, Copy)]
pub struct BasePath {
    /// Start time t₀, s.
    pub t0: f64,
    /// Base at t₀, m.
    pub b0: Vector2<f64>,
    /// Base velocity ḃ, m/s.
    pub velocity: Vector2<f64>,
}

impl BasePath {
    fn at(&self, t: f64) -> Vector2<f64> {
        self.b0 + self.velocity * (t - self.t0)
    }
}

/// How many solved contacts are kept as starting points of the next prediction.
const RECENT: usize = 4;

struct Shared {
    guess: [f64; 3],
    stats: SolveStats,
    /// The linearisation kept for the chord solves.
    chord: Option<Chord>,
    /// The last solved contacts (a ring, `next` the slot to overwrite): a cache for a
    /// repeated tip position, and the starting points of the next prediction. Each solve
    /// starts from the one whose tip is nearest, so the three Radau stages, revisited at every
    /// Newton iteration, each start from their own last solution instead of another stage's.
    recent: [ContactState; RECENT],
    next: usize,
}

impl Shared {
    /// The kept contact nearest to `tip`, and whether it is exactly there.
    fn nearest(&self, tip: Vector2<f64>) -> (ContactState, bool) {
        let best = self
            .recent
            .iter()
            .min_by(|a, b| {
                (a.tip - tip)
                    .norm_squared()
                    .total_cmp(&(b.tip - tip).norm_squared())
            })
            .copied()
            .unwrap_or(self.recent[0]);
        (best, best.tip == tip)
    }

    fn keep(&mut self, state: ContactState) {
        self.recent[self.next] = state;
        self.next = (self.next + 1) % RECENT;
        self.guess = [state.particle.x, state.tip_radius, state.substrate_radius];
    }
}

struct Lever<'a> {
    plant: &'a Plant,
    disc: Discrete,
    base: BasePath,
    newton: Newton,
    shared: Rc<RefCell<Shared>>,
}

impl Lever<'_> {
    /// Whether the quasi-static sliding equilibrium at the current base lies within 50 pm of
    /// the tip.
    fn near_quasi_static(&self, t: f64, tip: Vector2<f64>) -> bool {
        let guess = {
            let sh = self.shared.borrow();
            let g = sh.guess;
            [tip.x, tip.y, g[0], g[1], g[2]]
        };
        let mut stats = SolveStats::default();
        let qs = crate::equilibrium::solve_static(
            self.plant,
            &self.disc,
            self.base.at(t),
            guess,
            &self.newton,
            &mut stats,
        );
        let mut sh = self.shared.borrow_mut();
        sh.stats.solves += stats.solves;
        sh.stats.iterations += stats.iterations;
        sh.stats.residual_evaluations += stats.residual_evaluations;
        qs.is_some_and(|s| (s.tip - tip).norm() < 50e-12)
    }

    /// Contact state for a tip position (SI), warm-started.
    fn contact(&self, tip: Vector2<f64>) -> Option<ContactState> {
        let mut sh = self.shared.borrow_mut();
        let (from, exact) = sh.nearest(tip);
        if exact {
            return Some(from);
        }
        let Shared { chord, stats, .. } = &mut *sh;
        let state = solve_particle_chord(
            self.plant,
            &self.disc,
            tip,
            &from,
            &self.newton,
            chord,
            stats,
        )?;
        sh.keep(state);
        Some(state)
    }

    /// Acceleration (SI) of the tip at time t (s), position and velocity (SI); `None` when no
    /// contact equilibrium exists at that tip position.
    fn acceleration(&self, t: f64, tip: Vector2<f64>, vel: Vector2<f64>) -> Option<Vector2<f64>> {
        let p = self.plant;
        let f_tip = self.contact(tip)?.tip_force();
        let spring = -p.stiffness * (tip - self.base.at(t));
        let damping = -(vel - self.base.velocity) * p.damping;
        Some((spring + damping + f_tip) / p.tip_mass)
    }

    /// The scaled right-hand side (nm, nm/µs, µs) of the lever state.
    fn rhs(&self, t_us: f64, y: &V4) -> Option<V4> {
        let (tip, vel) = unscale(y);
        let acc = self.acceleration(t_us * US, tip, vel)? * (US * US / NM);
        Some(V4::new(y[2], y[3], acc.x, acc.y))
    }

    /// The contact at `tip` (m) and the linearisation there, taken fresh unless the kept one
    /// is from that tip (it then also becomes the kept one for the next chord solves).
    fn linearised(&self, tip: Vector2<f64>) -> Option<(ContactState, Chord)> {
        let now = self.contact(tip)?;
        let mut sh = self.shared.borrow_mut();
        if let Some(k) = sh.chord.filter(|k| k.tip == tip) {
            return Some((now, k));
        }
        let res = particle_residual(self.plant, &self.disc);
        let chord = linearise(&res, tip, &unknowns(&now), &mut sh.stats);
        sh.chord = chord;
        Some((now, chord?))
    }

    /// Particle velocity S₀·ċ_t (m/s) and the contact at a scaled lever state, with the
    /// kept linearisation (taken at an earlier tip position); `None` without contact or
    /// without a kept linearisation.
    fn particle_velocity_kept(&self, y: &V4) -> Option<(f64, ContactState)> {
        let (tip, vel) = unscale(y);
        let now = self.contact(tip)?;
        let chord = self.shared.borrow().chord?;
        Some((chord.sensitivity.row(0).dot(&vel.transpose()), now))
    }

    /// Particle velocity ẏ_p = S₀·ċ_t (m/s; S₀ the particle row of the sensitivity at the
    /// tip, implicit-function theorem on the particle residual) and the contact at a scaled
    /// lever state; `None` without contact.
    fn particle_velocity(&self, y: &V4) -> Option<(f64, ContactState)> {
        let (tip, vel) = unscale(y);
        let (now, chord) = self.linearised(tip)?;
        Some((chord.sensitivity.row(0).dot(&vel.transpose()), now))
    }

    /// The Jacobian ∂f/∂y of the scaled right-hand side at the lever state `y`, from the
    /// linearisation of the particle solve there (no finite differences of the right-hand
    /// side, so no particle solves): with F_tip = −F_p and G = dF_p/dc_t along the
    /// equilibrium, ∂c̈_t/∂c_t = −(K_lab + G)/m_t and ∂c̈_t/∂ċ_t = −c/m_t, in nm, nm/µs, µs.
    fn jacobian(&self, y: &V4) -> Option<M4> {
        let (tip, _) = unscale(y);
        let kept = self.shared.borrow().chord;
        let chord = match kept {
            Some(k) => k,
            None => self.linearised(tip)?.1,
        };
        let p = self.plant;
        let stiffness = (p.stiffness + chord.force_gradient / NM) * (-US * US / p.tip_mass);
        let damping = -p.damping / p.tip_mass * US;
        let mut jac = M4::zeros();
        jac[(0, 2)] = 1.0;
        jac[(1, 3)] = 1.0;
        jac.fixed_view_mut::<2, 2>(2, 0).copy_from(&stiffness);
        jac[(2, 2)] = damping;
        jac[(3, 3)] = damping;
        Some(jac)
    }
}

fn unscale(y: &V4) -> (Vector2<f64>, Vector2<f64>) {
    (
        Vector2::new(y[0], y[1]) * NM,
        Vector2::new(y[2], y[3]) * (NM / US),
    )
}

/// Locates the re-stick inside the accepted step from (t, y) of size h (µs) with stage
/// increments `z`: the zero of the particle velocity on the continuous output, by the
/// Illinois variant of regula falsi to 10⁻⁶ of the step. `v0` > 0 is the velocity at the step
/// start, `v1` ≤ 0 at its end. Returns the time (µs), state and contact there.
#[allow(clippy::too_many_arguments)]
fn locate_restick(
    lever: &Lever<'_>,
    t: f64,
    y: &V4,
    h: f64,
    z: &[V4; 3],
    v0: f64,
    end: (f64, ContactState),
) -> (f64, V4, ContactState) {
    let (mut a, mut fa) = (0.0, v0);
    let (mut b, mut fb) = (1.0, end.0);
    let mut best = (1.0, y + z[2], end.1);
    let mut side = 0;
    for _ in 0..60 {
        if b - a < 1e-6 {
            break;
        }
        let s = (a * fb - b * fa) / (fb - fa);
        let s = if s.is_finite() && s > a && s < b {
            s
        } else {
            0.5 * (a + b)
        };
        let ys = y + radau::dense(z, s);
        let Some((v, state)) = lever.particle_velocity(&ys) else {
            b = s;
            continue;
        };
        if v > 0.0 {
            (a, fa) = (s, v);
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        } else {
            (b, fb) = (s, v);
            best = (s, ys, state);
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        }
    }
    (t + best.0 * h, best.1, best.2)
}

/// Integrates a dynamic phase from `t0` with the tip at `tip0` moving at `vel0`, the
/// particle sliding (`disc.particle` must be `Slide`), the base on `base`, until the particle
/// sticks again, the contact is lost, the lever is back near the quasi-static sliding state, or
/// `t_cap` (a duration, s) has passed.
///
/// Integrator: Radau IIA of order 5 (`radau`), L-stable, with its embedded error estimate at
/// the relative tolerance 10³·`tolerance` (clamped to [1e-10, 1e-5]) on the scaled state (nm,
/// nm/µs), steps up to 0.5 µs. The stiff lever modes in contact (periods ~0.1–0.2 µs,
/// excited by the friction drop and far too weakly damped to matter for the slip) are
/// damped by the method instead of being resolved; the slip itself (half a free lever period,
/// ~3.7 µs by default) is followed to the tolerance. The re-stick (particle velocity back to
/// zero) is located on the continuous output.
#[allow(clippy::too_many_arguments)]
pub fn integrate(
    plant: &Plant,
    disc: Discrete,
    start: &ContactState,
    vel0: Vector2<f64>,
    base: BasePath,
    t_cap: f64,
    tolerance: f64,
    stats: &mut SolveStats,
) -> DynamicOutcome {
    let shared = Rc::new(RefCell::new(Shared {
        guess: [start.particle.x, start.tip_radius, start.substrate_radius],
        stats: SolveStats::default(),
        chord: None,
        recent: [*start; RECENT],
        next: 0,
    }));
    let lever = Lever {
        plant,
        disc,
        base,
        // the residual must be far below the integrator's tolerance (~1e-3 nm on positions),
        // or its noise drives the step-size control and the sign of the particle velocity (a
        // 1 pm difference): 0.1 fm
        newton: Newton {
            tolerance_nm: 1e-10,
            max_iterations: 60,
        },
        shared: Rc::clone(&shared),
    };
    // the trajectory needs 1e-6 relative (forces to 0.1 ppm of the drop); the solver's
    // `simulation.tolerance` (1e-9 by default) is for the algebraic solves and event location
    let rtol = (tolerance * 1e3).clamp(1e-10, 1e-5);
    // positions to rtol (plus 1e-3·rtol nm), velocities as the position error they make over
    // 1/ω₀ (ω₀ the free lever angular frequency, µs⁻¹)
    let tol = radau::Tolerance {
        rtol,
        atol: rtol * 1e-3,
        rate: std::f64::consts::TAU * plant.lever.resonance_frequency() * US,
    };
    let settle_after = 2.0 / plant.lever.resonance_frequency() / US;
    let (t_start, t_end) = (base.t0 / US, (base.t0 + t_cap) / US);
    let rhs = |t: f64, y: &V4| lever.rhs(t, y);
    let mut y = V4::new(
        start.tip.x / NM,
        start.tip.y / NM,
        vel0.x / (NM / US),
        vel0.y / (NM / US),
    );
    let mut t = t_start;
    // the first step spans a tenth of a free lever period: far longer than the stiff modes, so
    // the L-stable method damps them from the start instead of resolving them
    let mut h: f64 = 0.1 / plant.lever.resonance_frequency() / US;
    let mut steps = 0u64;
    let mut moving = false;
    let mut last = *start;
    let mut v_last = 0.0;
    let mut v_peak: f64 = 0.0;
    let mut since_fresh = 0;
    let end = loop {
        let Some(f0) = rhs(t, &y) else {
            break DynamicEnd::Lost;
        };
        // a fresh Jacobian every step: keeping it across steps (RADAU5's strategy) was tried
        // and lets the slip of the spring-block check end early
        let Some(jac) = lever.jacobian(&y) else {
            break DynamicEnd::Lost;
        };
        // a step, shrunk until Newton converges and the error is within the tolerance
        let accepted = loop {
            h = h.min(0.5).min(t_end - t).max(1e-9);
            match radau::step(&rhs, t, &y, h, &f0, &jac, &tol) {
                Some(s) if s.err <= 1.0 => break Some(s),
                Some(s) => h *= radau::step_factor(s.err).min(0.5),
                None => h *= 0.25,
            }
            if h <= 1e-9 {
                break None;
            }
        };
        let Some(s) = accepted else {
            break DynamicEnd::Lost;
        };
        let y1 = y + s.z[2];
        // The particle velocity from the kept linearisation, while it is well away from zero
        // (above a quarter of its peak in this phase) and the linearisation is at most
        // `REFRESH_EVERY` steps old; otherwise (near the re-stick) from a fresh one, which
        // also refreshes the lever Jacobian of the next step.
        let kept = (since_fresh < REFRESH_EVERY)
            .then(|| lever.particle_velocity_kept(&y1))
            .flatten()
            .filter(|(v, _)| *v > 0.25 * v_peak);
        let Some((v, now)) = kept.or_else(|| {
            since_fresh = 0;
            lever.particle_velocity(&y1)
        }) else {
            break DynamicEnd::Lost;
        };
        since_fresh += 1;
        v_peak = v_peak.max(v);
        steps += 1;
        if v <= 0.0 && moving {
            let (t_r, y_r, state) = locate_restick(&lever, t, &y, h, &s.z, v_last, (v, now));
            t = t_r;
            y = y_r;
            last = state;
            break DynamicEnd::Restick;
        }
        moving |= v > 0.0;
        t += h;
        y = y1;
        last = now;
        v_last = v;
        h *= radau::step_factor(s.err);
        // Still sliding two lever periods after the slip began: the particle did not stick
        // again in the overshoot, so the run continues as quasi-static sliding once the tip is
        // within 50 pm of that equilibrium (the remaining ring-down is left out).
        let (tip, _) = unscale(&y);
        if t >= t_end || (t - t_start > settle_after && lever.near_quasi_static(t * US, tip)) {
            break DynamicEnd::Capped;
        }
    };
    let sh = shared.borrow();
    stats.solves += sh.stats.solves;
    stats.iterations += sh.stats.iterations;
    stats.residual_evaluations += sh.stats.residual_evaluations;
    let (tip, velocity) = unscale(&y);
    DynamicOutcome {
        end,
        t: t * US,
        tip,
        velocity,
        state: last,
        steps,
    }
}

/// Free oscillation of the cantilever point mass with no contact (for energy tests and the
/// ring-down after contact loss): returns (t, tip, velocity) at the accepted steps.
pub fn free_oscillation(
    plant: &Plant,
    base: Vector2<f64>,
    tip0: Vector2<f64>,
    vel0: Vector2<f64>,
    duration: f64,
    tolerance: f64,
) -> Vec<(f64, Vector2<f64>, Vector2<f64>)> {
    struct Free<'a> {
        plant: &'a Plant,
        base: Vector2<f64>,
    }
    impl System<f64, Vector4<f64>> for Free<'_> {
        fn system(&self, _t: f64, y: &Vector4<f64>, dy: &mut Vector4<f64>) {
            let (tip, vel) = unscale(y);
            let p = self.plant;
            let acc = (-p.stiffness * (tip - self.base) - vel * p.damping) / p.tip_mass;
            let acc = acc * (US * US / NM);
            dy[0] = y[2];
            dy[1] = y[3];
            dy[2] = acc.x;
            dy[3] = acc.y;
        }
    }
    let y0 = Vector4::new(
        tip0.x / NM,
        tip0.y / NM,
        vel0.x / (NM / US),
        vel0.y / (NM / US),
    );
    let mut stepper = Dopri5::new(
        Free { plant, base },
        0.0,
        duration / US,
        0.0,
        y0,
        tolerance,
        tolerance * 1e-3,
    );
    stepper.set_output(ode_solvers::OutputType::Sparse);
    let _ = stepper.integrate();
    stepper
        .x_out()
        .iter()
        .zip(stepper.y_out())
        .map(|(t, y)| {
            let (tip, vel) = unscale(y);
            (t * US, tip, vel)
        })
        .collect()
}
