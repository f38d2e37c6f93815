//! One tip–particle–substrate interaction, stepped along a given base (stage) path: the
//! contact mechanics of MODEL.md §6 without the stage, its noise or drift (those stay with the
//! caller: [`crate::simulate`] now, a simulated instrument later).
//!
//! The caller gives the true base position b(t) (the undeflected tip-sphere centre, lab frame,
//! m) at increasing times; [`ContactSession::advance`] moves along the straight path from the
//! last base position to the new one, locating every switch (touch, tip slip, shearing,
//! stick–slip, contact loss, lift-off) by bisection on the path (MODEL.md §6.6, §7.2).
//!
//! Push frame (`simulation.model = planar`): the tip touches the particle when the two spheres
//! meet (lab-frame distance R + r). The contact is then solved in the vertical plane through
//! the particle centre along the horizontal base motion direction û at touch (fixed while in
//! contact), with coordinates s = b·û (along the push) and z. The lever compliance used is the
//! y–z block of the tilted lab compliance (MODEL.md §3.3), i.e. the seed's push along the lever
//! axis, whatever û is. The planar model drops the lateral offset of the base from the
//! particle centre (the push is treated as centred; the particle does not move sideways).

use crate::SimError;
use crate::dynamic::{self, BasePath, DynamicEnd};
use crate::equilibrium::{
    ContactState, Discrete, KeptJacobian, Newton, ParticleMode, SolveStats, TipMode, guess_from,
    solve_static_kept,
};
use crate::plant::Plant;
use crate::spatial::{self, SpatialDiscrete, SpatialGuards, SpatialState, SpinMode, SubstrateMode};
use crate::trace::{Event, EventKind, Mode, Stats};
use nalgebra::{Matrix3, Vector2, Vector3};
use nanopush_physics::params::{FrictionTransition, PushModel, Setup};

#[derive(Debug, Clone, Copy)]
enum Phase {
    /// No contact; `after_loss` once a contact has been lost (the tip may touch again).
    Free {
        after_loss: bool,
    },
    Contact {
        disc: Discrete,
        state: ContactState,
    },
    /// Spatial-model contact (push frame l, s, z).
    Spatial {
        disc: SpatialDiscrete,
        state: SpatialState,
    },
    /// The particle was lifted off the substrate: the run stops.
    Lifted,
    /// The push used up its work budget ([`MAX_EVENTS`], [`MAX_SOLVES`]): the session stops
    /// instead of looping on.
    Exhausted,
}

/// Most located events one session may record before it stops ([`ContactSession::exhausted`]).
/// The default 1 µm push records ~200; a push long enough to need more than this is not a
/// single push.
pub const MAX_EVENTS: usize = 100_000;

/// Most equilibrium solves one session may do before it stops ([`ContactSession::exhausted`]).
/// The default push does ~5 000; validation bounds the travel per `simulation.max_step` to
/// 10⁷ steps, so only a solver caught in a loop reaches this.
pub const MAX_SOLVES: u64 = 200_000_000;

/// Floor of the event location tolerance in units of the base position's rounding: the
/// bisection stops at 64·ε·|b| m (ε the f64 machine epsilon), a few ulps of the position, where
/// a smaller bracket would only resolve rounding of the guards.
const EVENT_ULPS: f64 = 64.0;

/// One tip–particle–substrate interaction driven along a base path (see the module docs).
/// Lab frame (x, y, z), SI units; z = 0 is the substrate surface.
#[derive(Debug, Clone)]
pub struct ContactSession {
    plant: Plant,
    newton: Newton,
    stats: SolveStats,
    events: Vec<Event>,
    phase: Phase,
    /// Last base position at which the phase state was solved, push plane (s, z), m.
    solved_base: Vector2<f64>,
    /// Time of `solved_base`, s.
    t_last: f64,
    /// Last base position, lab frame, m.
    base: [f64; 3],
    /// Horizontal push direction û (unit, lab x–y).
    dir: Vector2<f64>,
    /// Base lateral coordinate b·x̂ (x̂ = û × ẑ), m.
    base_lateral: f64,
    /// Particle lateral coordinate c_p·x̂, m.
    particle_lateral: f64,
    /// Where the particle rests while the tip is free (moves after each contact), push plane
    /// (s, z), m.
    particle: Vector2<f64>,
    /// Horizontal lab position of the base at the start (event travel is measured from it
    /// along û), m.
    start: Vector2<f64>,
    /// Contact forces at the last contact loss.
    last_contact: Option<ContactForces>,
    dynamic_phases: u64,
    dynamic_steps: u64,
    /// Time of the first touch, s.
    contact_time: Option<f64>,
    /// Time of the last located switch, s.
    switch_time: f64,
    /// Event location tolerance in base travel, m: 10⁻⁴·`simulation.tolerance`, floored at
    /// [`EVENT_ULPS`] ulps of the base position (see [`ContactSession::event_tolerance_at`]).
    event_tolerance: f64,
    /// `simulation.tolerance` (relative), for the dynamic phase.
    tolerance: f64,
    /// `simulation.model`.
    model: PushModel,
    /// The 3×3 lever compliance in the push frame (l, s, z), m/N (spatial model).
    frame_compliance: Matrix3<f64>,
    /// Particle yaw ψ while the tip is free, rad.
    yaw: f64,
    /// The inverse Jacobian kept between the planar quasi-static solves.
    kept: Option<KeptJacobian>,
    /// Events already handed out by [`ContactSession::take_events`].
    events_taken: usize,
}

/// The contact forces of the current state, for traces. SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactForces {
    /// Contact angle θ, rad.
    pub theta: f64,
    /// Tip–particle normal force F_n, N.
    pub normal_force: f64,
    /// Tip friction on the particle along τ̂, f_t, N.
    pub tip_friction: f64,
    /// Tip friction normal force N_t, N.
    pub tip_normal: f64,
    /// Substrate friction normal force N_s, N.
    pub substrate_normal: f64,
    /// Push force of the tip on the particle along the push direction F_p,s, N.
    pub push_force: f64,
    /// Substrate friction on the particle along the push direction F_fs = −F_p,s, N.
    pub substrate_friction: f64,
    /// Lateral offset of the tip centre from the particle centre e_off = (c_t − c_p)·x̂, m
    /// (0 in the planar model).
    pub lateral_offset: f64,
    /// Horizontal distance of the undeformed contact (R + r)·cosθ, m: the spatial contact is
    /// lost when |e_off| reaches it (MODEL.md §6.6 guard 1).
    pub loss_offset: f64,
    /// Tip contact radius a_t, m (the contact snaps off at the smallest stable radius,
    /// [`Plant::tip_radius_min`], MODEL.md §6.6 guard 1 δ_t < δ_c).
    pub tip_radius: f64,
}

/// A horizontal unit vector along `v`, exact for axis-aligned `v`; `None` for `v = 0`.
fn unit(v: Vector2<f64>) -> Option<Vector2<f64>> {
    if v.x == 0.0 && v.y == 0.0 {
        None
    } else if v.x == 0.0 {
        Some(Vector2::new(0.0, v.y.signum()))
    } else if v.y == 0.0 {
        Some(Vector2::new(v.x.signum(), 0.0))
    } else {
        Some(v / v.norm())
    }
}

impl ContactSession {
    /// Starts a session with the particle resting on the substrate with its centre over the
    /// lab point `particle_xy` (m; its height R − δ_s0 follows from the contact law) and the
    /// tip free, the base at `base` (lab [x, y, z], m) at time `t` (s). The push direction
    /// starts along the horizontal line from the base to the particle (+y if the base is over
    /// the particle centre). Errors: a singular lever compliance; the spatial model with
    /// `friction.transition = step` or `push.rolling = on` (not implemented there).
    pub fn new(
        setup: &Setup,
        particle_xy: [f64; 2],
        base: [f64; 3],
        t: f64,
    ) -> Result<Self, SimError> {
        let plant = Plant::new(setup).ok_or(SimError::SingularCompliance)?;
        let sim = &setup.simulation;
        if sim.model == PushModel::Spatial {
            if plant.transition == FrictionTransition::Step {
                return Err(SimError::SpatialUnsupported {
                    key: "friction.transition",
                    value: "step",
                    allowed: "\"slip_weakening\" (the spatial model has no dynamic phase), or simulation.model = \"planar\"",
                });
            }
            if plant.rolling {
                return Err(SimError::SpatialUnsupported {
                    key: "push.rolling",
                    value: "on",
                    allowed: "\"off\" (the spatial model has no rolling), or simulation.model = \"planar\"",
                });
            }
        }
        let p = Vector2::new(particle_xy[0], particle_xy[1]);
        let dir = unit(p - Vector2::new(base[0], base[1])).unwrap_or(Vector2::new(0.0, 1.0));
        let z_p = plant.particle_radius - plant.substrate_indentation0;
        let mut session = ContactSession {
            plant,
            newton: Newton {
                tolerance_nm: sim.tolerance.max(1e-12),
                max_iterations: 60,
            },
            stats: SolveStats::default(),
            events: Vec::new(),
            phase: Phase::Free { after_loss: false },
            solved_base: Vector2::zeros(),
            t_last: t,
            base,
            dir,
            base_lateral: 0.0,
            particle_lateral: 0.0,
            particle: Vector2::new(0.0, z_p),
            start: Vector2::new(base[0], base[1]),
            last_contact: None,
            dynamic_phases: 0,
            dynamic_steps: 0,
            contact_time: None,
            switch_time: t,
            event_tolerance: sim.tolerance * 1e-4,
            tolerance: sim.tolerance,
            model: sim.model,
            frame_compliance: Matrix3::zeros(),
            yaw: 0.0,
            kept: None,
            events_taken: 0,
        };
        session.set_frame(dir, p);
        Ok(session)
    }

    /// Push coordinate s of the start base in the current frame, m.
    fn start_s(&self) -> f64 {
        self.start.dot(&self.dir)
    }

    /// The contact forces at the last contact loss (the last valid state before the tip left
    /// the particle), `None` before any loss.
    pub fn last_contact(&self) -> Option<ContactForces> {
        self.last_contact
    }

    /// Lateral unit vector x̂ = û × ẑ of the push frame.
    fn lateral_axis(&self) -> Vector2<f64> {
        Vector2::new(self.dir.y, -self.dir.x)
    }

    /// Push-plane coordinates (s, z) and lateral coordinate of a lab point, m.
    fn to_plane(&self, p: [f64; 3]) -> (Vector2<f64>, f64) {
        let h = Vector2::new(p[0], p[1]);
        (
            Vector2::new(h.dot(&self.dir), p[2]),
            h.dot(&self.lateral_axis()),
        )
    }

    /// Lab point of push-plane coordinates (s, z) and a lateral coordinate, m.
    fn to_lab(&self, sz: Vector2<f64>, lateral: f64) -> [f64; 3] {
        let h = self.lateral_axis() * lateral + self.dir * sz.x;
        [h.x, h.y, sz.y]
    }

    /// Lab vector of a push-plane vector (s, z).
    fn vector_to_lab(&self, v: Vector2<f64>) -> [f64; 3] {
        [self.dir.x * v.x, self.dir.y * v.x, v.y]
    }

    /// Sets the push direction (free phase only), keeping the particle at the lab point
    /// `particle_xy`.
    fn set_frame(&mut self, dir: Vector2<f64>, particle_xy: Vector2<f64>) {
        self.dir = dir;
        let x = self.lateral_axis();
        let r = Matrix3::new(x.x, dir.x, 0.0, x.y, dir.y, 0.0, 0.0, 0.0, 1.0);
        self.frame_compliance = r.transpose() * self.plant.lab_compliance * r;
        let (p, lat) = self.to_plane([particle_xy.x, particle_xy.y, self.particle.y]);
        self.particle = p;
        self.particle_lateral = lat;
        let (b, lat) = self.to_plane(self.base);
        self.solved_base = b;
        self.base_lateral = lat;
    }

    /// Advances along the straight base path from the last base position to `base` (lab
    /// [x, y, z], m) at time `t` (s, not before the last call), locating and applying every
    /// switch on the way (MODEL.md §6.6). A touch sets the push direction to the horizontal
    /// base motion of that call; it stays fixed while the tip is in contact.
    pub fn advance(&mut self, base: [f64; 3], t: f64) {
        self.advance_path(Vector3::from(base), t);
        self.base = base;
        self.base_lateral = self.to_plane(base).1;
    }

    /// The last base position given to [`ContactSession::advance`] (or [`ContactSession::new`]),
    /// lab frame, m.
    pub fn base(&self) -> [f64; 3] {
        self.base
    }

    /// Lab-frame tip-sphere (apex) centre, m: the base while the tip is free.
    pub fn tip(&self) -> [f64; 3] {
        match self.phase {
            Phase::Contact { state, .. } => self.to_lab(state.tip, self.base_lateral),
            Phase::Spatial { state, .. } => self.frame_to_lab(state.tip),
            _ => self.base,
        }
    }

    /// Lab-frame particle centre, m.
    pub fn particle(&self) -> [f64; 3] {
        match self.phase {
            Phase::Contact { state, .. } => self.to_lab(state.particle, self.particle_lateral),
            Phase::Spatial { state, .. } => self.frame_to_lab(state.particle),
            _ => self.to_lab(self.particle, self.particle_lateral),
        }
    }

    /// Particle rotation about the vertical axis ψ (counter-clockwise seen from above), rad;
    /// always 0 in the planar model.
    pub fn particle_yaw(&self) -> f64 {
        match self.phase {
            Phase::Spatial { state, .. } => state.yaw,
            _ => self.yaw,
        }
    }

    /// The contact forces, `None` while the tip is free.
    pub fn contact(&self) -> Option<ContactForces> {
        match self.phase {
            Phase::Contact { state, .. } => Some(self.planar_forces(&state)),
            Phase::Spatial { state, .. } => Some(self.spatial_forces(&state)),
            _ => None,
        }
    }

    fn planar_forces(&self, s: &ContactState) -> ContactForces {
        ContactForces {
            theta: s.theta,
            normal_force: s.normal_force,
            tip_friction: s.tip_friction,
            tip_normal: s.tip_normal,
            substrate_normal: s.substrate_normal,
            push_force: s.push.x,
            substrate_friction: s.substrate_friction,
            lateral_offset: 0.0,
            loss_offset: self.plant.contact_distance() * s.theta.cos(),
            tip_radius: s.tip_radius,
        }
    }

    fn spatial_forces(&self, s: &SpatialState) -> ContactForces {
        ContactForces {
            theta: s.theta,
            normal_force: s.normal_force,
            tip_friction: s.tip_friction,
            tip_normal: s.tip_normal,
            substrate_normal: s.substrate_normal,
            push_force: s.push.y,
            substrate_friction: -s.push.y,
            lateral_offset: s.offset(),
            loss_offset: self.plant.contact_distance() * s.theta.cos(),
            tip_radius: s.tip_radius,
        }
    }

    /// Push-frame (l, s, z) coordinates of a lab point, m.
    fn lab_to_frame(&self, p: [f64; 3]) -> Vector3<f64> {
        let (sz, l) = self.to_plane(p);
        Vector3::new(l, sz.x, sz.y)
    }

    /// Lab point of push-frame coordinates (l, s, z), m.
    fn frame_to_lab(&self, p: Vector3<f64>) -> [f64; 3] {
        self.to_lab(Vector2::new(p.y, p.z), p.x)
    }

    /// Lab vector of a push-frame vector (l, s, z).
    fn frame_vector_to_lab(&self, v: Vector3<f64>) -> Vector3<f64> {
        let h = self.lateral_axis() * v.x + self.dir * v.y;
        Vector3::new(h.x, h.y, v.z)
    }

    /// Sensor force of a spatial state: the lab tip force, lever along lab y (MODEL.md §3.4), N.
    fn spatial_measured(&self, s: &SpatialState) -> f64 {
        let f = self.frame_vector_to_lab(s.tip_force());
        self.plant.measured_force(Vector2::new(f.y, f.z))
    }

    /// Current motion label.
    pub fn mode(&self) -> Mode {
        match self.phase {
            Phase::Free { after_loss: false } => Mode::Free,
            Phase::Free { after_loss: true } | Phase::Lifted | Phase::Exhausted => Mode::Lost,
            Phase::Contact { disc, .. } => match disc.particle {
                ParticleMode::Stick { .. } => Mode::Stick,
                ParticleMode::Slide { .. } => Mode::Sliding,
                ParticleMode::Roll { .. } => Mode::Rolling,
            },
            Phase::Spatial { disc, .. } => match (disc.spin, disc.particle) {
                (SpinMode::Spin { .. }, _) => Mode::Spinning,
                (_, SubstrateMode::Stick { .. }) => Mode::Stick,
                (_, SubstrateMode::Slide { .. }) => Mode::Sliding,
            },
        }
    }

    /// Noise-free sensor force F_meas = k·δ_m of the current tip force (MODEL.md §3.4, before
    /// offset, noise and drift), N; 0 while the tip is free.
    pub fn measured_force(&self) -> f64 {
        match self.phase {
            Phase::Contact { state, .. } => self.plant.measured_force(state.tip_force()),
            Phase::Spatial { state, .. } => self.spatial_measured(&state),
            _ => 0.0,
        }
    }

    /// Force on the tip from the particle F_tip = −F_p, lab frame, N; 0 while free.
    pub fn tip_force(&self) -> [f64; 3] {
        match self.phase {
            Phase::Contact { state, .. } => self.vector_to_lab(state.tip_force()),
            Phase::Spatial { state, .. } => self.frame_vector_to_lab(state.tip_force()).into(),
            _ => [0.0; 3],
        }
    }

    /// Whether the particle has been lifted off the substrate (N_s ≤ 0): the session then
    /// ignores further base motion.
    pub fn lifted(&self) -> bool {
        matches!(self.phase, Phase::Lifted)
    }

    /// Whether the session used up its work budget (more than [`MAX_EVENTS`] events or
    /// [`MAX_SOLVES`] equilibrium solves): it then ignores further base motion, and
    /// [`crate::simulate`] reports [`crate::SimError::WorkLimit`].
    pub fn exhausted(&self) -> bool {
        matches!(self.phase, Phase::Exhausted)
    }

    /// The event location tolerance at the base `b` (push plane, m): 10⁻⁴·`simulation.tolerance`
    /// m, but not below [`EVENT_ULPS`] ulps of |b| (a bracket below the rounding of the base
    /// position cannot be split).
    fn event_tolerance_at(&self, b: f64) -> f64 {
        self.event_tolerance
            .max(EVENT_ULPS * f64::EPSILON * b.abs())
    }

    /// Whether the tip has touched the particle at least once, and when (s).
    pub fn first_contact_time(&self) -> Option<f64> {
        self.contact_time
    }

    /// Whether the tip is free after having lost the particle.
    pub fn lost(&self) -> bool {
        matches!(self.phase, Phase::Free { after_loss: true })
    }

    /// The events located since the last call, in time order.
    pub fn take_events(&mut self) -> Vec<Event> {
        self.events_taken += self.events.len();
        std::mem::take(&mut self.events)
    }

    /// An event of `kind` at time `t` (s) with the base at `base` (lab, m) and the last solved
    /// contact state (for events the caller defines, such as the end of the commanded travel).
    pub fn event_at(&self, kind: EventKind, t: f64, base: [f64; 3]) -> Event {
        let c = self.contact();
        Event {
            kind,
            t,
            travel: self.to_plane(base).0.x - self.start_s(),
            force_measured: self.measured_force(),
            push_force: c.map_or(0.0, |c| c.push_force),
            substrate_normal: c.map_or(0.0, |c| c.substrate_normal),
        }
    }

    /// Solver work so far (`servo_steps` is the caller's and stays 0 here).
    pub fn stats(&self) -> Stats {
        Stats {
            servo_steps: 0,
            equilibrium_solves: self.stats.solves,
            newton_iterations: self.stats.iterations,
            residual_evaluations: self.stats.residual_evaluations,
            events: 0,
            dynamic_phases: self.dynamic_phases,
            dynamic_steps: self.dynamic_steps,
        }
    }

    /// The plant constants of the session.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }
}

/// Guard values: positive means the guard fired.
#[derive(Debug, Clone, Copy)]
struct Guards {
    tip_cone: f64,
    shear: f64,
    roll: f64,
    lost: f64,
    lifted: f64,
}

impl Guards {
    fn any(&self) -> bool {
        self.tip_cone > 0.0
            || self.shear > 0.0
            || self.roll > 0.0
            || self.lost > 0.0
            || self.lifted > 0.0
    }
}

impl ContactSession {
    /// The guards of `s` in `disc` at time `t` (s; the age of a stuck contact heals its
    /// static threshold, `friction.healing`).
    fn guards(&self, disc: &Discrete, s: &ContactState, t: f64) -> Guards {
        let p = &self.plant;
        Guards {
            tip_cone: match disc.tip {
                TipMode::Stick { .. } => s.tip_friction.abs() - p.mu_tip.1 * s.tip_normal,
                TipMode::Slip { .. } => f64::NEG_INFINITY,
            },
            // substrate static limit: shearing from stick, or the rolling particle slipping
            shear: match disc.particle {
                ParticleMode::Stick {
                    weakened, since, ..
                } => s.push.x.abs() - p.substrate_static(weakened, since, t) * s.substrate_normal,
                ParticleMode::Roll { .. } => s.push.x.abs() - p.mu_substrate.1 * s.substrate_normal,
                ParticleMode::Slide { .. } => f64::NEG_INFINITY,
            },
            roll: match disc.particle {
                ParticleMode::Stick { .. } if p.rolling => {
                    p.rolling_torque(s.normal_force, s.theta) - p.rolling_arm * s.substrate_normal
                }
                _ => f64::NEG_INFINITY,
            },
            lost: -s.tip_normal,
            lifted: -s.substrate_normal,
        }
    }

    fn make_event(
        &self,
        kind: EventKind,
        t: f64,
        base: Vector2<f64>,
        state: Option<&ContactState>,
    ) -> Event {
        let force = state.map_or(0.0, |s| self.plant.measured_force(s.tip_force()));
        Event {
            kind,
            t,
            travel: base.x - self.start_s(),
            force_measured: force,
            push_force: state.map_or(0.0, |s| s.push.x),
            substrate_normal: state.map_or(0.0, |s| s.substrate_normal),
        }
    }

    fn event(&mut self, kind: EventKind, t: f64, base: Vector2<f64>, state: Option<&ContactState>) {
        let e = self.make_event(kind, t, base, state);
        self.events.push(e);
    }

    /// Advances the phase along the straight lab base path from `self.base` (time
    /// `self.t_last`) to `lab1` (time `t1`), locating and applying every mode switch on the
    /// way. The free phase works in the lab frame (touch when the spheres meet); a touch fixes
    /// the push frame along the horizontal base motion and the contact is solved in its plane.
    fn advance_path(&mut self, lab1: Vector3<f64>, t1: f64) {
        let mut lab0 = Vector3::from(self.base);
        let mut b0 = self.solved_base;
        let mut b1 = self.to_plane(lab1.into()).0;
        let mut t0 = self.t_last;
        for _ in 0..64 {
            if self.events.len() + self.events_taken > MAX_EVENTS || self.stats.solves > MAX_SOLVES
            {
                self.phase = Phase::Exhausted;
            }
            match self.phase {
                Phase::Lifted | Phase::Exhausted => break,
                Phase::Free { .. } => {
                    let p = Vector3::from(self.particle());
                    let gap = |b: Vector3<f64>| (b - p).norm() - self.plant.contact_distance();
                    if gap(lab1) > 0.0 {
                        break;
                    }
                    // locate the touch on the path: gap is monotone along an approach
                    let tol =
                        self.event_tolerance_at(lab1.norm()) / (lab1 - lab0).norm().max(1e-30);
                    let sigma = bisect(|s| gap(lab0 + (lab1 - lab0) * s) <= 0.0, tol.max(1e-15));
                    let bt_lab = lab0 + (lab1 - lab0) * sigma;
                    let tt = t0 + (t1 - t0) * sigma;
                    let motion = Vector2::new(lab1.x - lab0.x, lab1.y - lab0.y);
                    if let Some(d) = unit(motion)
                        && (d - self.dir).norm() > 1e-12
                    {
                        self.set_frame(d, Vector2::new(p.x, p.y));
                        b1 = self.to_plane(lab1.into()).0;
                    }
                    if self.model == PushModel::Spatial {
                        self.contact_time.get_or_insert(tt);
                        if !self.touch_spatial(bt_lab.into(), tt) {
                            break;
                        }
                        lab0 = bt_lab;
                        t0 = tt;
                        continue;
                    }
                    let bt = self.to_plane(bt_lab.into()).0;
                    let n = (self.particle - bt).normalize();
                    let theta = (-n.y).atan2(n.x);
                    // a tip with no static friction cannot stick: it slips frictionlessly
                    let tip = if self.plant.mu_tip.1 > 0.0 {
                        TipMode::Stick { anchor: theta }
                    } else {
                        TipMode::Slip { s: 1.0 }
                    };
                    let disc = Discrete {
                        particle: ParticleMode::Stick {
                            anchor: self.particle.x,
                            weakened: 0.0,
                            since: tt,
                        },
                        tip,
                    };
                    let a_t = self
                        .plant
                        .tip_pair
                        .radius_from_indentation(0.0)
                        .unwrap_or(self.plant.tip_radius_min * 2.0);
                    let a_s = self.plant.substrate_pair.zero_load_radius().max(1e-9);
                    let guess = [bt.x, bt.y, self.particle.x, a_t, a_s];
                    self.contact_time.get_or_insert(tt);
                    match self.solve_planar(&disc, bt, guess) {
                        Some(state) => {
                            self.event(EventKind::Contact, tt, bt, Some(&state));
                            self.phase = Phase::Contact { disc, state };
                        }
                        None => {
                            // no contact equilibrium at the touch point: the tip passes
                            self.event(EventKind::Contact, tt, bt, None);
                            self.event(EventKind::ContactLoss, tt, bt, None);
                            self.phase = Phase::Free { after_loss: true };
                            break;
                        }
                    }
                    b0 = bt;
                    t0 = tt;
                    lab0 = bt_lab;
                    self.solved_base = bt;
                }
                Phase::Spatial { disc, state } => {
                    let (f0, f1) = (
                        self.lab_to_frame(lab0.into()),
                        self.lab_to_frame(lab1.into()),
                    );
                    match self.spatial_step(disc, state, (f0, t0), (f1, t1)) {
                        None => break,
                        Some(sigma) => {
                            lab0 += (lab1 - lab0) * sigma;
                            t0 += (t1 - t0) * sigma;
                        }
                    }
                }
                Phase::Contact { disc, state } => {
                    if self.contact_step(disc, state, b0, t0, b1, t1) {
                        break;
                    }
                    // a switch happened: continue from where it was located
                    let db = (b1 - b0).norm();
                    let sigma = if db > 0.0 {
                        (self.solved_base - b0).norm() / db
                    } else {
                        0.0
                    };
                    lab0 += (lab1 - lab0) * sigma;
                    b0 = self.solved_base;
                    t0 = self.switch_time;
                }
            }
        }
        self.solved_base = b1;
        self.t_last = t1;
    }
}

impl ContactSession {
    /// One contact step from (b0, state) to b1. Returns true when b1 was reached without a
    /// switch; otherwise applies the first switch, sets `solved_base`/`switch_time` to it and
    /// returns false.
    fn contact_step(
        &mut self,
        disc: Discrete,
        s0: ContactState,
        b0: Vector2<f64>,
        t0: f64,
        b1: Vector2<f64>,
        t1: f64,
    ) -> bool {
        let solve = |run: &mut Self, d: &Discrete, b: Vector2<f64>, from: &ContactState| {
            run.solve_planar(d, b, guess_from(from))
        };
        let jump = |a: &ContactState, b: &ContactState, db: f64| {
            (b.particle.x - a.particle.x).abs() > 20.0 * db + 2e-9
        };
        let db = (b1 - b0).norm();
        let candidate = solve(self, &disc, b1, &s0).filter(|s1| !jump(&s0, s1, db));
        // Fired guards and derivative guards.
        let fired = candidate.map(|s1| {
            let g1 = self.guards(&disc, &s1, t1);
            let restick = matches!(
                disc.particle,
                ParticleMode::Slide { .. } | ParticleMode::Roll { .. }
            ) && s1.particle.x < s0.particle.x - 1e-15;
            let tip_stick = match disc.tip {
                // a rolling particle keeps the tip slipping (its surface rises under the tip)
                TipMode::Slip { s } => {
                    self.plant.mu_tip.1 > 0.0
                        && !matches!(disc.particle, ParticleMode::Roll { .. })
                        && s * (s1.theta - s0.theta) < -1e-13
                }
                TipMode::Stick { .. } => false,
            };
            (s1, g1, restick, tip_stick)
        });
        let path = |s: f64| b0 + (b1 - b0) * s;
        match fired {
            Some((s1, g1, restick, tip_stick)) if !g1.any() && !restick && !tip_stick => {
                self.phase = Phase::Contact { disc, state: s1 };
                true
            }
            fired => {
                // Locate the earliest switch on the path by bisection on σ ∈ [0, 1].
                let mut warm = s0;
                let test = |run: &mut Self, sigma: f64| -> (bool, Option<ContactState>) {
                    let b = path(sigma);
                    match solve(run, &disc, b, &warm)
                        .filter(|s| !jump(&warm, s, db * sigma + 1e-12))
                    {
                        None => (true, None),
                        Some(s) => {
                            let g = run.guards(&disc, &s, t0 + (t1 - t0) * sigma);
                            let deriv = match (disc.particle, disc.tip, fired) {
                                (
                                    ParticleMode::Slide { .. } | ParticleMode::Roll { .. },
                                    _,
                                    Some((_, _, true, _)),
                                ) => s.particle.x < s0.particle.x - 1e-15,
                                (_, TipMode::Slip { s: dir }, Some((_, _, _, true))) => {
                                    dir * (s.theta - s0.theta) < -1e-13
                                }
                                _ => false,
                            };
                            let hit = g.any() || deriv;
                            if !hit {
                                warm = s;
                            }
                            (hit, Some(s))
                        }
                    }
                };
                let (sigma, last_ok, probe) =
                    locate(self, s0, (db, b0.norm().max(b1.norm())), test);
                let b_sw = path(sigma);
                let t_sw = t0 + (t1 - t0) * sigma;
                self.apply_switch(
                    disc,
                    last_ok,
                    probe,
                    b_sw,
                    t_sw,
                    (b1 - b0) / (t1 - t0).max(1e-30),
                    t1,
                );
                false
            }
        }
    }

    /// The planar quasi-static equilibrium at the base `b` (push plane, m) from the guess (SI),
    /// with the session's kept Jacobian (`equilibrium::solve_static_kept`).
    fn solve_planar(
        &mut self,
        disc: &Discrete,
        b: Vector2<f64>,
        guess: [f64; 5],
    ) -> Option<ContactState> {
        solve_static_kept(
            &self.plant,
            disc,
            b,
            guess,
            &self.newton,
            &mut self.kept,
            &mut self.stats,
        )
    }

    /// Applies the switch found between `state` (last valid, at `b`) and `probe` (just past).
    #[allow(clippy::too_many_arguments)]
    fn apply_switch(
        &mut self,
        disc: Discrete,
        state: ContactState,
        probe: Option<ContactState>,
        b: Vector2<f64>,
        t: f64,
        base_velocity: Vector2<f64>,
        t_segment_end: f64,
    ) {
        self.solved_base = b;
        self.switch_time = t;
        let transition = self.plant.transition;
        let Some(next) = probe else {
            // The equilibrium branch ends: a fold.
            if matches!(disc.particle, ParticleMode::Slide { .. }) && state.tip_normal > 0.0 {
                self.dynamic(disc, state, b, t, base_velocity, t_segment_end);
            } else {
                self.lose_contact(t, b, &state);
            }
            return;
        };
        let g = self.guards(&disc, &next, t);
        if g.lifted > 0.0 {
            self.event(EventKind::Lifted, t, b, Some(&state));
            self.phase = Phase::Lifted;
            return;
        }
        if g.lost > 0.0 {
            self.lose_contact(t, b, &state);
            return;
        }
        let mut disc = disc;
        if g.tip_cone > 0.0 {
            let s = next.tip_friction.signum();
            disc.tip = TipMode::Slip { s };
            let kind = if s > 0.0 {
                EventKind::TipSlipUp
            } else {
                EventKind::TipSlipDown
            };
            self.event(kind, t, b, Some(&state));
        } else if g.roll > 0.0
            && g.roll / self.plant.rolling_arm.max(1e-30)
                >= g.shear / self.plant.mu_substrate.1.max(1e-30)
        {
            // rolling wins: the tip must slip down over the rising particle surface
            disc.particle = ParticleMode::Roll {
                origin: state.particle.x,
            };
            disc.tip = TipMode::Slip { s: -1.0 };
            self.event(EventKind::RollStart, t, b, Some(&state));
        } else if g.shear > 0.0 {
            let kind = if matches!(disc.particle, ParticleMode::Roll { .. }) {
                EventKind::SlipStart
            } else {
                EventKind::Shearing
            };
            // a healed contact slides on from the slip equivalent to its remaining weakening
            let slip = match disc.particle {
                ParticleMode::Stick {
                    weakened, since, ..
                } => self.plant.substrate_restart_slip(weakened, since, t),
                _ => 0.0,
            };
            disc.particle = ParticleMode::Slide {
                origin: state.particle.x - slip,
            };
            self.event(kind, t, b, Some(&state));
            if transition == FrictionTransition::Step {
                self.dynamic(disc, state, b, t, base_velocity, t_segment_end);
                return;
            }
        } else if let (ParticleMode::Slide { .. } | ParticleMode::Roll { .. }, true) =
            (disc.particle, next.particle.x < state.particle.x)
        {
            disc.particle = ParticleMode::Stick {
                anchor: state.particle.x,
                weakened: self.weakening_at_stop(disc.particle, state.particle.x),
                since: t,
            };
            self.event(EventKind::Restick, t, b, Some(&state));
        } else if let (TipMode::Slip { .. }, true) = (disc.tip, self.plant.mu_tip.1 > 0.0) {
            disc.tip = TipMode::Stick {
                anchor: state.theta,
            };
            self.event(EventKind::TipStick, t, b, Some(&state));
        }
        // re-solve at the switch point in the new mode
        match self.solve_planar(&disc, b, guess_from(&state)) {
            Some(s) => self.phase = Phase::Contact { disc, state: s },
            None => {
                if matches!(disc.particle, ParticleMode::Slide { .. }) {
                    self.dynamic(disc, state, b, t, base_velocity, t_segment_end);
                } else {
                    self.lose_contact(t, b, &state);
                }
            }
        }
    }

    /// The weakened fraction of the substrate contact of a particle in `mode` that stops at
    /// `x` (particle y, m): from the slip since its slide began; 0 (fresh) after a roll.
    fn weakening_at_stop(&self, mode: ParticleMode, x: f64) -> f64 {
        match mode {
            ParticleMode::Slide { origin } => self.plant.substrate_weakening(x - origin),
            _ => 0.0,
        }
    }

    /// The tip lost the particle: record D, leave the particle where it is, free the tip.
    fn lose_contact(&mut self, t: f64, b: Vector2<f64>, state: &ContactState) {
        self.event(EventKind::ContactLoss, t, b, Some(state));
        self.last_contact = Some(self.planar_forces(state));
        self.particle = state.particle;
        self.phase = Phase::Free { after_loss: true };
    }

    fn dynamic(
        &mut self,
        disc: Discrete,
        state: ContactState,
        b: Vector2<f64>,
        t: f64,
        base_velocity: Vector2<f64>,
        t_segment_end: f64,
    ) {
        self.event(EventKind::SlipStart, t, b, Some(&state));
        self.dynamic_phases += 1;
        let cap = (t_segment_end - t).max(2e-3);
        let out = dynamic::integrate(
            &self.plant,
            disc,
            &state,
            base_velocity,
            BasePath {
                t0: t,
                b0: b,
                velocity: base_velocity,
            },
            cap,
            self.tolerance.max(1e-12),
            &mut self.stats,
        );
        self.dynamic_steps += out.steps;
        let b_end = b + base_velocity * (out.t - t);
        self.solved_base = b_end;
        self.switch_time = out.t;
        match out.end {
            DynamicEnd::Lost => {
                self.lose_contact(out.t, b_end, &out.state);
            }
            DynamicEnd::Restick | DynamicEnd::Capped => {
                let mut disc = disc;
                if out.end == DynamicEnd::Restick {
                    disc.particle = ParticleMode::Stick {
                        anchor: out.state.particle.x,
                        weakened: self.weakening_at_stop(disc.particle, out.state.particle.x),
                        since: out.t,
                    };
                }
                match self.solve_planar(&disc, b_end, guess_from(&out.state)) {
                    Some(s) => {
                        // the stuck particle now carries the lever force: record it
                        if out.end == DynamicEnd::Restick {
                            self.event(EventKind::Restick, out.t, b_end, Some(&s));
                        }
                        self.phase = Phase::Contact { disc, state: s }
                    }
                    None => {
                        self.lose_contact(out.t, b_end, &out.state);
                    }
                }
            }
        }
    }
}

impl ContactSession {
    fn spatial_event(&mut self, kind: EventKind, t: f64, b: Vector3<f64>, s: &SpatialState) {
        let force = self.spatial_measured(s);
        self.events.push(Event {
            kind,
            t,
            travel: b.y - self.start_s(),
            force_measured: force,
            push_force: s.push.y,
            substrate_normal: s.substrate_normal,
        });
    }

    /// First touch in the spatial model at the lab base `b_lab` (time `t`); false when no
    /// contact equilibrium exists there (the tip passes).
    fn touch_spatial(&mut self, b_lab: [f64; 3], t: f64) -> bool {
        let b = self.lab_to_frame(b_lab);
        let p = Vector3::new(self.particle_lateral, self.particle.x, self.particle.y);
        let d = p - b;
        let theta = (-d.z).atan2((d.x * d.x + d.y * d.y).sqrt());
        let azimuth = (b.x - p.x).atan2(p.y - b.y);
        let disc = SpatialDiscrete {
            particle: SubstrateMode::Stick {
                anchor: Vector2::new(p.x, p.y),
                weakened: 0.0,
                since: t,
            },
            tip: if self.plant.mu_tip.1 > 0.0 {
                TipMode::Stick { anchor: theta }
            } else {
                TipMode::Slip { s: 1.0 }
            },
            spin: SpinMode::Locked {
                anchor: azimuth,
                yaw: self.yaw,
            },
        };
        let a_t = self
            .plant
            .tip_pair
            .radius_from_indentation(0.0)
            .unwrap_or(self.plant.tip_radius_min * 2.0);
        let a_s = self.plant.substrate_pair.zero_load_radius().max(1e-9);
        let guess = [b.x, b.y, b.z, p.x, p.y, a_t, a_s];
        let solved = spatial::solve(
            &self.plant,
            &disc,
            b,
            &self.frame_compliance,
            guess,
            &self.newton,
            &mut self.stats,
        );
        match solved {
            Some(state) => {
                self.spatial_event(EventKind::Contact, t, b, &state);
                self.phase = Phase::Spatial { disc, state };
                true
            }
            None => {
                let e = self.make_event(EventKind::Contact, t, Vector2::new(b.y, b.z), None);
                self.events.push(e);
                let e = self.make_event(EventKind::ContactLoss, t, Vector2::new(b.y, b.z), None);
                self.events.push(e);
                self.phase = Phase::Free { after_loss: true };
                false
            }
        }
    }

    /// One spatial contact step from (`b0`, `s0`) at `t0` to `b1` at `t1` (push frame, m; s).
    /// `None` when `b1` was reached without a switch; otherwise the switch is applied and its
    /// path fraction σ ∈ [0, 1] returned.
    fn spatial_step(
        &mut self,
        disc: SpatialDiscrete,
        s0: SpatialState,
        (b0, t0): (Vector3<f64>, f64),
        (b1, t1): (Vector3<f64>, f64),
    ) -> Option<f64> {
        let db = (b1 - b0).norm();
        let solve = |run: &mut Self, b: Vector3<f64>, from: &SpatialState, db: f64| {
            spatial::solve(
                &run.plant,
                &disc,
                b,
                &run.frame_compliance,
                spatial::guess_from(from),
                &run.newton,
                &mut run.stats,
            )
            .filter(|s| (s.particle - from.particle).norm() <= 20.0 * db + 2e-9)
        };
        let check = |run: &Self, s: &SpatialState, t: f64| {
            let g = SpatialGuards::of(&run.plant, &disc, s, t);
            let (restick, tip_stick, spin_stop) =
                spatial::derivative_guards(&run.plant, &disc, &s0, s);
            (g, restick || tip_stick || spin_stop)
        };
        if let Some(s1) = solve(self, b1, &s0, db) {
            let (g, deriv) = check(self, &s1, t1);
            if !g.any() && !deriv {
                self.phase = Phase::Spatial {
                    disc: spatial::accept(disc, &s1),
                    state: s1,
                };
                return None;
            }
        }
        // Locate the earliest switch on the path by bisection on σ.
        let path = |sigma: f64| b0 + (b1 - b0) * sigma;
        let mut warm = s0;
        let test = |run: &mut Self, sigma: f64| -> (bool, Option<SpatialState>) {
            match solve(run, path(sigma), &warm, db * sigma + 1e-12) {
                None => (true, None),
                Some(s) => {
                    let (g, deriv) = check(run, &s, t0 + (t1 - t0) * sigma);
                    let hit = g.any() || deriv;
                    if !hit {
                        warm = s;
                    }
                    (hit, Some(s))
                }
            }
        };
        let (lo, last_ok, probe) = locate(self, s0, (db, b0.norm().max(b1.norm())), test);
        let b = path(lo);
        let t = t0 + (t1 - t0) * lo;
        self.apply_spatial_switch(disc, &s0, last_ok, probe, b, t);
        Some(lo)
    }

    /// Applies the spatial switch found between `state` (last valid, at `b`) and `probe`.
    fn apply_spatial_switch(
        &mut self,
        disc: SpatialDiscrete,
        s0: &SpatialState,
        state: SpatialState,
        probe: Option<SpatialState>,
        b: Vector3<f64>,
        t: f64,
    ) {
        let Some(next) = probe else {
            // no equilibrium beyond: the tip slips off the particle (a fold)
            self.lose_spatial(t, b, &state);
            return;
        };
        let g = SpatialGuards::of(&self.plant, &disc, &next, t);
        if g.lifted > 0.0 {
            self.spatial_event(EventKind::Lifted, t, b, &state);
            self.phase = Phase::Lifted;
            return;
        }
        if g.lost > 0.0 {
            self.lose_spatial(t, b, &state);
            return;
        }
        let (restick, tip_stick, spin_stop) =
            spatial::derivative_guards(&self.plant, &disc, s0, &next);
        let mut disc = spatial::accept(disc, &state);
        let p = Vector2::new(state.particle.x, state.particle.y);
        if g.tip_cone > 0.0 {
            let s = next.tip_friction.signum();
            disc.tip = TipMode::Slip { s };
            let kind = if s > 0.0 {
                EventKind::TipSlipUp
            } else {
                EventKind::TipSlipDown
            };
            self.spatial_event(kind, t, b, &state);
        } else if g.shear > 0.0 {
            let slid = match disc.particle {
                SubstrateMode::Stick {
                    weakened, since, ..
                } => self.plant.substrate_restart_slip(weakened, since, t),
                SubstrateMode::Slide { .. } => 0.0,
            };
            disc.particle = SubstrateMode::Slide { prev: p, slid };
            self.spatial_event(EventKind::Shearing, t, b, &state);
        } else if g.spin > 0.0 {
            disc.spin = SpinMode::Spin {
                sigma: next.spin_torque.signum(),
                anchor: state.azimuth,
                yaw: state.yaw,
            };
            self.spatial_event(EventKind::SpinStart, t, b, &state);
        } else if restick {
            let weakened = match disc.particle {
                SubstrateMode::Slide { slid, .. } => self.plant.substrate_weakening(slid),
                SubstrateMode::Stick { .. } => 0.0,
            };
            disc.particle = SubstrateMode::Stick {
                anchor: p,
                weakened,
                since: t,
            };
            self.spatial_event(EventKind::Restick, t, b, &state);
        } else if tip_stick {
            disc.tip = TipMode::Stick {
                anchor: state.theta,
            };
            self.spatial_event(EventKind::TipStick, t, b, &state);
        } else if spin_stop {
            disc.spin = SpinMode::Locked {
                anchor: state.azimuth,
                yaw: state.yaw,
            };
            self.spatial_event(EventKind::SpinStop, t, b, &state);
        }
        match spatial::solve(
            &self.plant,
            &disc,
            b,
            &self.frame_compliance,
            spatial::guess_from(&state),
            &self.newton,
            &mut self.stats,
        ) {
            Some(s) => self.phase = Phase::Spatial { disc, state: s },
            None => self.lose_spatial(t, b, &state),
        }
    }

    /// The tip lost the particle (spatial): record D, leave the particle where it is (with its
    /// yaw), free the tip.
    fn lose_spatial(&mut self, t: f64, b: Vector3<f64>, state: &SpatialState) {
        self.spatial_event(EventKind::ContactLoss, t, b, state);
        self.last_contact = Some(self.spatial_forces(state));
        self.particle = Vector2::new(state.particle.y, state.particle.z);
        self.particle_lateral = state.particle.x;
        self.yaw = state.yaw;
        self.phase = Phase::Free { after_loss: true };
    }
}

/// Locates the earliest switch on a base path σ ∈ [0, 1] of length `db` (m) with positions
/// of magnitude up to `scale` (m) by bisection to the session's event tolerance there: `test(run, σ)` solves at σ and returns whether a guard fired
/// there (or no equilibrium exists) and the solved state. Returns σ_lo (the last point without
/// a switch), the state there (`s0` if none was found beyond σ = 0) and the probe state at
/// σ_hi, just past the switch.
fn locate<S: Copy>(
    run: &mut ContactSession,
    s0: S,
    (db, scale): (f64, f64),
    mut test: impl FnMut(&mut ContactSession, f64) -> (bool, Option<S>),
) -> (f64, S, Option<S>) {
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    let mut last_ok = s0;
    let tol = (run.event_tolerance_at(scale) / db.max(1e-30)).max(1e-15);
    while hi - lo > tol {
        let mid = 0.5 * (lo + hi);
        match test(run, mid) {
            (false, Some(s)) => {
                lo = mid;
                last_ok = s;
            }
            _ => hi = mid,
        }
    }
    let probe = test(run, hi).1;
    (lo, last_ok, probe)
}

/// Smallest σ in [0, 1] with `pred(σ)` true, for a predicate false at 0 and true at 1.
fn bisect(pred: impl Fn(f64) -> bool, tol: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 1.0);
    if pred(0.0) {
        return 0.0;
    }
    while hi - lo > tol {
        let mid = 0.5 * (lo + hi);
        if pred(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}
