//! Predictive display: where the particle is during a constant-height push, from the stage
//! position and the measured force, through the model (the seed's proposal; MODEL.md §11.2).
//!
//! At constant height the vertical geometry ties the contact angle θ to the tip normal force
//! F_n whatever the substrate does (stick, slide, re-stick): the tip-sphere centre hangs δ_z
//! above the pushing height z_b, the particle centre sits at R − δ_s, and the centres are
//! R + r − δ_t apart along the line at θ (MODEL.md §6.5):
//!
//! ```text
//! G(θ, F_n) = (R − δ_s(L_s)) + (R + r − δ_t(F_n))·sinθ − z_b − δ_z = 0
//! f_t = λ·(F_n + F_ad,t),  F_tip = −(F_n·n̂ + f_t·τ̂),  δ = C_lab·F_tip,  L_s = −F_p,z
//! F_meas = k·δ_m(F_tip)                       (the sensor model, MODEL.md §3.4)
//! y_p = y_b + δ_y + (R + r − δ_t)·cosθ
//! ```
//!
//! For each θ on a grid G = 0 is solved for F_n (Brent, `nanopush_physics::roots`), which gives
//! F_meas(θ) and the offset y_p − y_b; the branch on which F_meas rises with θ is kept as a
//! table, and an estimate interpolates the offset at the measured force. λ is the tip
//! friction ratio of the closed forms (`model.steady_tip`, MODEL.md §6.5).
//!
//! Uncertainty (1σ), m: √((∂y_p/∂F·σ_F)² + (Δ_λ/2)²), with Δ_λ the change of the offset when
//! the tip friction is switched off (λ → 0): the model's own doubt about the tip friction.
//! Not modelled: the tangential compliance of the two contacts (a few nm in the stick phase,
//! MODEL.md §6.2) and stage position noise.
//!
//! Validity: constant-height pushing in the planar model while the tip touches the particle
//! (from B to D), sliding or sticking, not rolling (Ω = 0).

use nalgebra::Vector2;
use nanopush_physics::params::Setup;
use nanopush_physics::pushing::{PushContext, tip_friction_ratio};
use nanopush_physics::roots::brent;
use serde::Serialize;

/// Grid step of the contact angle, rad (0.05°).
const ANGLE_STEP: f64 = 0.05 * std::f64::consts::PI / 180.0;
/// The grid starts this far below θ₀ and ends at 85°, rad.
const BELOW: f64 = 20.0 * std::f64::consts::PI / 180.0;
const TOP: f64 = 85.0 * std::f64::consts::PI / 180.0;

/// One grid point of the inverted closure.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ForceState {
    /// Measured force F_meas, N.
    pub measured_force_n: f64,
    /// Particle centre ahead of the base y_p − y_b, m.
    pub offset_m: f64,
    /// Contact angle θ, rad.
    pub contact_angle_rad: f64,
    /// Tip normal force F_n, N.
    pub normal_force_n: f64,
    /// Horizontal push force F_p,y, N.
    pub push_force_y_n: f64,
    /// Vertical push force F_p,z, N.
    pub push_force_z_n: f64,
}

/// The particle position estimate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ParticleEstimate {
    /// Particle centre along the push, m (stage coordinates).
    pub position_m: f64,
    /// 1σ uncertainty, m.
    pub sigma_m: f64,
    /// The force state the measured force maps to.
    pub state: ForceState,
}

/// The inverted closure of one set-up.
#[derive(Debug, Clone, PartialEq)]
pub struct Predictor {
    table: Vec<ForceState>,
    frictionless: Vec<ForceState>,
}

fn state_at(ctx: &PushContext, lambda: f64, theta: f64) -> Option<ForceState> {
    let (s, c) = theta.sin_cos();
    let n = Vector2::new(c, -s);
    let t = Vector2::new(s, c);
    let forces = |fn_: f64| {
        let f_t = lambda * (fn_ + ctx.adhesion_tip);
        let f_p = n * fn_ + t * f_t;
        let delta = ctx.compliance * (-f_p);
        (f_p, delta)
    };
    let residual = |fn_: f64| {
        let (f_p, delta) = forces(fn_);
        let ds = ctx.substrate.indentation(-f_p.y)?;
        let dt = ctx.tip.indentation(fn_)?;
        Some(ctx.particle_radius - ds + (ctx.contact_distance() - dt) * s - ctx.height - delta.y)
    };
    // bracket F_n over compressive loads, 0 to 10 µN
    let low = 0.0;
    let high = 1e-5;
    let (g_low, g_high) = (residual(low)?, residual(high)?);
    if g_low * g_high > 0.0 {
        return None;
    }
    let fn_ = brent(residual, low, high, g_low, g_high, 1e-15)?;
    let (f_p, delta) = forces(fn_);
    let dt = ctx.tip.indentation(fn_)?;
    Some(ForceState {
        measured_force_n: ctx.lever.measured_force(ctx.sensor, -f_p.x, -f_p.y),
        offset_m: delta.x + (ctx.contact_distance() - dt) * c,
        contact_angle_rad: theta,
        normal_force_n: fn_,
        push_force_y_n: f_p.x,
        push_force_z_n: f_p.y,
    })
}

/// The branch of states on which F_meas rises with θ, from the lowest grid angle with a root.
fn table(ctx: &PushContext, lambda: f64) -> Vec<ForceState> {
    let low = ctx.initial_angle - BELOW;
    let steps = ((TOP - low) / ANGLE_STEP).ceil() as usize;
    let mut out: Vec<ForceState> = Vec::new();
    for i in 0..=steps {
        let theta = low + (TOP - low) * i as f64 / steps as f64;
        match state_at(ctx, lambda, theta) {
            Some(st)
                if out
                    .last()
                    .is_none_or(|l| st.measured_force_n > l.measured_force_n) =>
            {
                out.push(st)
            }
            Some(_) => break,
            None if out.is_empty() => {}
            None => break,
        }
    }
    out
}

fn interpolate(table: &[ForceState], force: f64) -> Option<(ForceState, f64)> {
    let first = table.first()?;
    let last = table.last()?;
    if table.len() < 2 {
        return Some((*first, 0.0));
    }
    let f = force.clamp(first.measured_force_n, last.measured_force_n);
    let j = table
        .partition_point(|s| s.measured_force_n <= f)
        .clamp(1, table.len() - 1);
    let (a, b) = (table[j - 1], table[j]);
    let w = (f - a.measured_force_n) / (b.measured_force_n - a.measured_force_n);
    let lerp = |x: f64, y: f64| x + w * (y - x);
    let slope = (b.offset_m - a.offset_m) / (b.measured_force_n - a.measured_force_n);
    Some((
        ForceState {
            measured_force_n: force,
            offset_m: lerp(a.offset_m, b.offset_m),
            contact_angle_rad: lerp(a.contact_angle_rad, b.contact_angle_rad),
            normal_force_n: lerp(a.normal_force_n, b.normal_force_n),
            push_force_y_n: lerp(a.push_force_y_n, b.push_force_y_n),
            push_force_z_n: lerp(a.push_force_z_n, b.push_force_z_n),
        },
        slope,
    ))
}

impl Predictor {
    /// Builds the tables for a set-up (about 2000 closure solves; do it once per push).
    /// `None` when the closure has no root at any angle (no contact at the pushing height).
    pub fn new(setup: &Setup) -> Option<Self> {
        let ctx = PushContext::new(setup);
        let lambda = tip_friction_ratio(setup).lambda;
        let table = table(&ctx, lambda);
        let frictionless = table_or(&ctx, &table);
        (table.len() >= 2).then_some(Self {
            table,
            frictionless,
        })
    }

    /// The force states of the table, in rising F_meas.
    pub fn states(&self) -> &[ForceState] {
        &self.table
    }

    /// The force state at a measured force F_meas (N, baseline removed), clamped to the table.
    pub fn state(&self, force_n: f64) -> Option<ForceState> {
        interpolate(&self.table, force_n).map(|(s, _)| s)
    }

    /// The particle position estimate from the stage position y_b (m) and the measured force
    /// F_meas (N, baseline removed), with its 1σ uncertainty for the force noise σ_F (N).
    /// O(log n), no allocation.
    pub fn estimate(&self, stage_m: f64, force_n: f64, sigma_f: f64) -> Option<ParticleEstimate> {
        let (state, slope) = interpolate(&self.table, force_n)?;
        let model = interpolate(&self.frictionless, force_n)
            .map_or(0.0, |(s, _)| 0.5 * (s.offset_m - state.offset_m));
        Some(ParticleEstimate {
            position_m: stage_m + state.offset_m,
            sigma_m: (slope * sigma_f).hypot(model),
            state,
        })
    }
}

impl Predictor {
    /// The predicted particle centre along a trace while the tip touches the particle: from B
    /// to D (to the end without D), one `(stage position, particle centre)` pair (m, m) per
    /// sample the table covers, with the force measured against the baseline of `events`.
    /// Empty without B.
    pub fn track(
        &self,
        positions_m: &[f64],
        forces_n: &[f64],
        events: &crate::Events,
    ) -> Vec<(f64, f64)> {
        let Some(b) = events.contact else {
            return Vec::new();
        };
        let end = events
            .contact_loss
            .map_or(positions_m.len(), |d| d.index)
            .min(positions_m.len())
            .min(forces_n.len());
        (b.index..end)
            .filter_map(|k| {
                self.estimate(
                    positions_m[k],
                    forces_n[k] - events.baseline_n,
                    events.noise_sigma_n,
                )
                .map(|s| (positions_m[k], s.position_m))
            })
            .collect()
    }
}

fn table_or(ctx: &PushContext, fallback: &[ForceState]) -> Vec<ForceState> {
    let t = table(ctx, 0.0);
    if t.len() >= 2 { t } else { fallback.to_vec() }
}
