//! Planning an assembly: which particle goes to which target, in which order, along which
//! straight legs — decided and checked before anything moves.
//!
//! 1. **Assignment.** [`Order::Optimal`]: the assignment of minimum total push length
//!    Σ|P_i − T_σ(i)| (Kuhn–Munkres, `pathfinding::kuhn_munkres::kuhn_munkres_min` on integer
//!    picometre costs). [`Order::Nearest`]: each target in pattern order takes the nearest
//!    particle still free (greedy, the baseline).
//! 2. **Ordering and routes.** The pushes are simulated in the plan: a leg moves particle i
//!    (radius R_i) straight from P to Q with the tip approaching from A = P − û·(R_i + r + ε_a).
//!    A leg is *clear* when every other particle j (at its current planned position, radius
//!    R_j) keeps a gap of at least the margin g from the swept particle
//!    (dist(c_j, [P, Q]) ≥ R_i + R_j + g) and from the tip on its way in
//!    (dist(c_j, [A, P]) ≥ r + R_j + g). At each step the clear move whose start is nearest
//!    the previous move's end is taken; when no direct move is clear, a route through one
//!    waypoint W (both legs clear, W free) is searched around the straight path, the
//!    shortest first.
//! 3. **Refusals** before touching anything: fewer usable particles than targets, two
//!    targets closer than two radii plus the margin, a target on a particle that stays (a
//!    reference), a target outside the field, and targets that no order or waypoint reaches
//!    (blocked).

use serde::{Deserialize, Serialize};

pub use nanopush_controller::plan::segment_distance;

/// A particle as the plan sees it (stage coordinates of the plan frame, m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Body {
    /// Centre (x, y), m.
    pub position: [f64; 2],
    /// Radius R, m.
    pub radius: f64,
}

/// How particles are matched to targets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Order {
    /// Minimum total push length (Kuhn–Munkres).
    #[default]
    Optimal,
    /// Each target in pattern order takes the nearest free particle.
    Nearest,
}

/// Geometry of the plan.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlanSettings {
    /// Tip apex radius r, m.
    pub tip_radius: f64,
    /// Clearance ε_a between tip and particle at the approach point A, m.
    pub clearance: f64,
    /// Gap g kept between a swept particle (or the tip) and every other particle, m.
    pub margin: f64,
    /// The field the targets and waypoints must lie in: [x_min, y_min], [x_max, y_max], m.
    pub field: [[f64; 2]; 2],
    /// A target counts as filled by a particle whose centre is within this distance, m.
    pub tolerance: f64,
}

/// One particle's route: straight legs through `waypoints` to its target.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Move {
    /// Index of the particle (in the plan's input).
    pub particle: usize,
    /// Index of the target.
    pub target: usize,
    /// Where the particle starts, m.
    pub from_m: [f64; 2],
    /// The ends of the legs in order, the last one the target, m.
    pub waypoints_m: Vec<[f64; 2]>,
}

impl Move {
    /// Total push length of the route, m.
    pub fn length_m(&self) -> f64 {
        let mut at = self.from_m;
        let mut l = 0.0;
        for w in &self.waypoints_m {
            l += dist(at, *w);
            at = *w;
        }
        l
    }
}

/// A checked plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// The particle of each target (index into the particles).
    pub assignment: Vec<usize>,
    /// The moves in execution order (targets already filled have none).
    pub moves: Vec<Move>,
    /// Σ of the straight distances |P − T| of the assignment, m (what the assignment minimises).
    pub assignment_length_m: f64,
    /// Σ of the route lengths, m.
    pub push_length_m: f64,
}

/// Why a pattern cannot be built (nothing was moved).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// Fewer usable particles than targets.
    #[error(
        "{targets} targets but only {particles} usable particles (references excluded): add particles or use a smaller pattern"
    )]
    TooFewParticles {
        /// Targets.
        targets: usize,
        /// Usable particles.
        particles: usize,
    },
    /// Two targets closer than two particle radii plus the margin.
    #[error(
        "targets {a} and {b} are {distance_m:.3e} m apart; particles need {needed_m:.3e} m: increase the pitch"
    )]
    TargetsOverlap {
        /// Target index.
        a: usize,
        /// Target index.
        b: usize,
        /// Their distance, m.
        distance_m: f64,
        /// Two radii plus the margin, m.
        needed_m: f64,
    },
    /// A target inside the footprint of a particle that is not in the plan.
    #[error(
        "target {target} at ({x:.3e}, {y:.3e}) m lies within {distance_m:.3e} m of particle {particle}, which the plan does not move (a reference or an unused particle)"
    )]
    TargetOnFixedParticle {
        /// Target index.
        target: usize,
        /// Particle index.
        particle: usize,
        /// Target x, m.
        x: f64,
        /// Target y, m.
        y: f64,
        /// Centre distance, m.
        distance_m: f64,
    },
    /// A target outside the field.
    #[error("target {target} at ({x:.3e}, {y:.3e}) m is outside the field")]
    TargetOutsideField {
        /// Target index.
        target: usize,
        /// m.
        x: f64,
        /// m.
        y: f64,
    },
    /// No order or single waypoint gives these moves a clear path.
    #[error(
        "targets {targets:?} cannot be reached without pushing through another particle (their particles {particles:?}); {placed} of the moves were ordered"
    )]
    Blocked {
        /// Target indices left.
        targets: Vec<usize>,
        /// Their particles.
        particles: Vec<usize>,
        /// Moves that could be ordered.
        placed: usize,
    },
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// The approach point A of a push of a particle of radius `radius` from `p` toward `q`, m.
pub fn approach_point(p: [f64; 2], q: [f64; 2], radius: f64, s: &PlanSettings) -> [f64; 2] {
    let l = dist(p, q).max(1e-30);
    let u = [(q[0] - p[0]) / l, (q[1] - p[1]) / l];
    let back = radius + s.tip_radius + s.clearance;
    [p[0] - u[0] * back, p[1] - u[1] * back]
}

/// True when pushing particle `i` of `bodies` straight from its position to `q` keeps the
/// margin from every other particle (the swept particle and the incoming tip; module doc) and
/// the approach point A lies in the field.
pub fn leg_is_clear(bodies: &[Body], i: usize, q: [f64; 2], s: &PlanSettings) -> bool {
    let p = bodies[i].position;
    let r_i = bodies[i].radius;
    let a = approach_point(p, q, r_i, s);
    if !in_field(a, s) {
        return false;
    }
    bodies.iter().enumerate().all(|(j, b)| {
        j == i
            || (segment_distance(b.position, p, q) >= r_i + b.radius + s.margin
                && segment_distance(b.position, a, p) >= s.tip_radius + b.radius + s.margin)
    })
}

fn in_field(p: [f64; 2], s: &PlanSettings) -> bool {
    (0..2).all(|k| p[k] >= s.field[0][k] && p[k] <= s.field[1][k])
}

/// The assignment (target → particle) of `order` over the `usable` particles.
fn assign(bodies: &[Body], usable: &[usize], targets: &[[f64; 2]], order: Order) -> Vec<usize> {
    match order {
        Order::Optimal => {
            let rows: Vec<Vec<i64>> = targets
                .iter()
                .map(|t| {
                    usable
                        .iter()
                        .map(|&j| (dist(bodies[j].position, *t) * 1e12).round() as i64)
                        .collect()
                })
                .collect();
            let m = pathfinding::matrix::Matrix::from_rows(rows).expect("rectangular");
            let (_, cols) = pathfinding::kuhn_munkres::kuhn_munkres_min(&m);
            cols.into_iter().map(|c| usable[c]).collect()
        }
        Order::Nearest => {
            let mut free: Vec<usize> = usable.to_vec();
            targets
                .iter()
                .map(|t| {
                    let (k, _) = free
                        .iter()
                        .enumerate()
                        .min_by(|a, b| {
                            dist(bodies[*a.1].position, *t)
                                .total_cmp(&dist(bodies[*b.1].position, *t))
                        })
                        .expect("enough particles checked");
                    free.swap_remove(k)
                })
                .collect()
        }
    }
}

/// Plans the assembly of `targets` (m) from `bodies`; the particles listed in `fixed`
/// (references) are never assigned and never pushed. See the module documentation.
pub fn plan(
    bodies: &[Body],
    fixed: &[usize],
    targets: &[[f64; 2]],
    order: Order,
    s: &PlanSettings,
) -> Result<Plan, PlanError> {
    let usable: Vec<usize> = (0..bodies.len()).filter(|i| !fixed.contains(i)).collect();
    if usable.len() < targets.len() {
        return Err(PlanError::TooFewParticles {
            targets: targets.len(),
            particles: usable.len(),
        });
    }
    let r_max = usable.iter().map(|&i| bodies[i].radius).fold(0.0, f64::max);
    for (a, ta) in targets.iter().enumerate() {
        if !in_field(*ta, s) {
            return Err(PlanError::TargetOutsideField {
                target: a,
                x: ta[0],
                y: ta[1],
            });
        }
        for (b, tb) in targets.iter().enumerate().skip(a + 1) {
            let d = dist(*ta, *tb);
            if d < 2.0 * r_max + s.margin {
                return Err(PlanError::TargetsOverlap {
                    a,
                    b,
                    distance_m: d,
                    needed_m: 2.0 * r_max + s.margin,
                });
            }
        }
    }
    let assignment = assign(bodies, &usable, targets, order);
    // a particle the plan leaves where it is must not sit on a target
    for (j, b) in bodies.iter().enumerate() {
        if assignment.contains(&j) {
            continue;
        }
        for (t, tp) in targets.iter().enumerate() {
            let d = dist(b.position, *tp);
            if d < b.radius + r_max + s.margin {
                return Err(PlanError::TargetOnFixedParticle {
                    target: t,
                    particle: j,
                    x: tp[0],
                    y: tp[1],
                    distance_m: d,
                });
            }
        }
    }
    let assignment_length_m = assignment
        .iter()
        .zip(targets)
        .map(|(&j, t)| dist(bodies[j].position, *t))
        .sum();
    let mut state: Vec<Body> = bodies.to_vec();
    let mut pending: Vec<usize> = (0..targets.len())
        .filter(|&t| dist(bodies[assignment[t]].position, targets[t]) > s.tolerance)
        .collect();
    let mut moves = Vec::new();
    let mut last = bodies
        .get(assignment.first().copied().unwrap_or(0))
        .map_or([0.0; 2], |b| b.position);
    while !pending.is_empty() {
        // every pending move with its route now (straight if clear, else one waypoint)
        let routes: Vec<Option<Vec<[f64; 2]>>> = pending
            .iter()
            .map(|&t| route_around(&state, assignment[t], targets[t], s))
            .collect();
        // one step of look-ahead: prefer the move after which the fewest other pending moves
        // lose every route (filling an outer target first can wall in an inner one), then
        // straight moves, then the start nearest the previous move's end
        let stranded = |k: usize, route: &[[f64; 2]]| -> usize {
            let mut after = state.clone();
            after[assignment[pending[k]]].position = *route.last().expect("route");
            pending
                .iter()
                .enumerate()
                .filter(|(k2, t2)| {
                    *k2 != k && route_around(&after, assignment[**t2], targets[**t2], s).is_none()
                })
                .count()
        };
        let chosen = routes
            .iter()
            .enumerate()
            .filter_map(|(k, r)| r.as_ref().map(|r| (k, r.clone())))
            .map(|(k, r)| {
                let key = (
                    stranded(k, &r),
                    r.len(),
                    dist(state[assignment[pending[k]]].position, last),
                );
                (key, k, r)
            })
            .min_by(|a, b| {
                (a.0.0, a.0.1)
                    .cmp(&(b.0.0, b.0.1))
                    .then(a.0.2.total_cmp(&b.0.2))
            })
            .map(|(_, k, r)| (k, r));
        let Some((k, waypoints)) = chosen else {
            return Err(PlanError::Blocked {
                particles: pending.iter().map(|&t| assignment[t]).collect(),
                targets: pending,
                placed: moves.len(),
            });
        };
        let t = pending.remove(k);
        let i = assignment[t];
        let m = Move {
            particle: i,
            target: t,
            from_m: state[i].position,
            waypoints_m: waypoints,
        };
        state[i].position = targets[t];
        last = targets[t];
        moves.push(m);
    }
    let push_length_m = moves.iter().map(Move::length_m).sum();
    Ok(Plan {
        assignment,
        moves,
        assignment_length_m,
        push_length_m,
    })
}

/// The legs that take particle `i` of `bodies` to `target` now: straight when that is clear,
/// else the shortest clear route through one waypoint; None when neither exists.
pub fn route_around(
    bodies: &[Body],
    i: usize,
    target: [f64; 2],
    s: &PlanSettings,
) -> Option<Vec<[f64; 2]>> {
    if leg_is_clear(bodies, i, target, s) {
        Some(vec![target])
    } else {
        route_via_waypoint(bodies, i, target, s)
    }
}

/// The move that fills target `target` (index, position in m) from a spare particle after its
/// own was given up: of the bodies not in `taken` (the particles of the plan, the references,
/// those given up), nearest to the target first, the first with a clear route
/// ([`route_around`]); `None` when no spare can reach it.
pub fn spare_move(
    bodies: &[Body],
    taken: &[usize],
    target: usize,
    at: [f64; 2],
    s: &PlanSettings,
) -> Option<Move> {
    let mut spares: Vec<usize> = (0..bodies.len()).filter(|j| !taken.contains(j)).collect();
    spares.sort_by(|&a, &b| dist(bodies[a].position, at).total_cmp(&dist(bodies[b].position, at)));
    spares.into_iter().find_map(|j| {
        route_around(bodies, j, at, s).map(|waypoints_m| Move {
            particle: j,
            target,
            from_m: bodies[j].position,
            waypoints_m,
        })
    })
}

/// The shortest two-leg route P → W → T with both legs clear and W free, W searched on
/// offsets of 1–6 particle diameters to either side of the straight path at its quarter,
/// half and three-quarter points and beyond its ends.
fn route_via_waypoint(
    state: &[Body],
    i: usize,
    target: [f64; 2],
    s: &PlanSettings,
) -> Option<Vec<[f64; 2]>> {
    let p = state[i].position;
    let l = dist(p, target).max(1e-30);
    let u = [(target[0] - p[0]) / l, (target[1] - p[1]) / l];
    let n = [-u[1], u[0]];
    let step = 2.0 * state[i].radius + s.margin;
    let mut best: Option<(f64, [f64; 2])> = None;
    for f in [-0.5, -0.25, 0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5] {
        for k in 1..=6 {
            for side in [-1.0, 1.0] {
                let off = side * k as f64 * step;
                let w = [
                    p[0] + f * l * u[0] + off * n[0],
                    p[1] + f * l * u[1] + off * n[1],
                ];
                if !in_field(w, s) {
                    continue;
                }
                let len = dist(p, w) + dist(w, target);
                if best.is_some_and(|(b, _)| b <= len) {
                    continue;
                }
                if !leg_is_clear(state, i, w, s) {
                    continue;
                }
                let mut moved = state.to_vec();
                moved[i].position = w;
                if leg_is_clear(&moved, i, target, s) {
                    best = Some((len, w));
                }
            }
        }
    }
    best.map(|(_, w)| vec![w, target])
}

#[cfg(test)]
mod tests;
