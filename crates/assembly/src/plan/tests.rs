use super::*;

const R: f64 = 242e-9;

fn settings() -> PlanSettings {
    PlanSettings {
        tip_radius: 20e-9,
        clearance: 100e-9,
        margin: 50e-9,
        field: [[0.0, 0.0], [20e-6, 20e-6]],
        tolerance: 10e-9,
    }
}

fn body(x: f64, y: f64) -> Body {
    Body {
        position: [x * 1e-6, y * 1e-6],
        radius: R,
    }
}

/// A small deterministic generator (xorshift), so the cases do not depend on the planner's
/// own arithmetic.
struct Xs(u64);
impl Xs {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn permutations(n: usize, k: usize) -> Vec<Vec<usize>> {
    // all injective maps of k targets into n particles
    if k == 0 {
        return vec![vec![]];
    }
    let mut out = Vec::new();
    for p in permutations(n, k - 1) {
        for j in 0..n {
            if !p.contains(&j) {
                let mut q = p.clone();
                q.push(j);
                out.push(q);
            }
        }
    }
    out
}

/// Replays the plan on the bodies and checks each leg by sampling it densely (not with the
/// planner's segment distance): the swept particle keeps R_i + R_j + g − 1 nm from every other
/// particle, and so does the incoming tip (r + R_j + g − 1 nm) from A to P.
fn assert_sweep_free(bodies: &[Body], plan: &Plan, s: &PlanSettings) {
    let mut state = bodies.to_vec();
    for m in &plan.moves {
        let i = m.particle;
        let mut at = state[i].position;
        for w in &m.waypoints_m {
            let l = dist(at, *w);
            let u = [(w[0] - at[0]) / l, (w[1] - at[1]) / l];
            let back = R + s.tip_radius + s.clearance;
            for k in 0..=2000 {
                let f = k as f64 / 2000.0;
                let c = [at[0] + f * (w[0] - at[0]), at[1] + f * (w[1] - at[1])];
                let tip = [at[0] - u[0] * back * f, at[1] - u[1] * back * f];
                for (j, b) in state.iter().enumerate() {
                    if j == i {
                        continue;
                    }
                    assert!(
                        dist(c, b.position) >= R + b.radius + s.margin - 1e-9,
                        "move of particle {i} sweeps over particle {j}"
                    );
                    assert!(
                        dist(tip, b.position) >= s.tip_radius + b.radius + s.margin - 1e-9,
                        "the tip approaching particle {i} sweeps over particle {j}"
                    );
                }
            }
            at = *w;
            state[i].position = *w;
        }
    }
}

#[test]
fn kuhn_munkres_matches_brute_force_on_small_cases() {
    let mut rng = Xs(0x5eed);
    for case in 0..40 {
        let n = 2 + case % 5; // particles 2..6
        let k = 1 + case % n; // targets 1..n
        let bodies: Vec<Body> = (0..n)
            .map(|_| body(1.0 + 18.0 * rng.next(), 1.0 + 18.0 * rng.next()))
            .collect();
        // targets on a coarse lattice so that they never overlap
        let targets: Vec<[f64; 2]> = (0..k)
            .map(|t| {
                [
                    (2.0 + 3.0 * t as f64) * 1e-6,
                    (2.0 + 15.0 * rng.next()) * 1e-6,
                ]
            })
            .collect();
        let best = permutations(n, k)
            .iter()
            .map(|p| {
                p.iter()
                    .zip(&targets)
                    .map(|(&j, t)| dist(bodies[j].position, *t))
                    .sum::<f64>()
            })
            .fold(f64::INFINITY, f64::min);
        let assignment = assign(
            &bodies,
            &(0..n).collect::<Vec<_>>(),
            &targets,
            Order::Optimal,
        );
        let got: f64 = assignment
            .iter()
            .zip(&targets)
            .map(|(&j, t)| dist(bodies[j].position, *t))
            .sum();
        // integer picometre costs: at most 0.5 pm of rounding per target
        assert!(
            (got - best).abs() <= k as f64 * 0.5e-12 + 1e-18,
            "case {case}: {got:e} vs brute force {best:e}"
        );
        let greedy = assign(
            &bodies,
            &(0..n).collect::<Vec<_>>(),
            &targets,
            Order::Nearest,
        );
        let g: f64 = greedy
            .iter()
            .zip(&targets)
            .map(|(&j, t)| dist(bodies[j].position, *t))
            .sum();
        assert!(g >= best - k as f64 * 1e-12, "greedy beats the optimum?");
    }
}

#[test]
fn more_targets_than_particles_is_refused() {
    let bodies = [body(1.0, 1.0), body(3.0, 1.0)];
    let targets = [[5e-6, 5e-6], [7e-6, 5e-6], [9e-6, 5e-6]];
    let e = plan(&bodies, &[], &targets, Order::Optimal, &settings()).unwrap_err();
    assert_eq!(
        e,
        PlanError::TooFewParticles {
            targets: 3,
            particles: 2
        }
    );
    // a reference does not count
    let bodies = [body(1.0, 1.0), body(3.0, 1.0), body(5.0, 1.0)];
    let e = plan(&bodies, &[2], &targets, Order::Optimal, &settings()).unwrap_err();
    assert!(matches!(e, PlanError::TooFewParticles { particles: 2, .. }));
}

#[test]
fn a_target_on_a_particle_is_filled_by_it_or_refused_if_it_stays() {
    // the particle on the target is usable: it is assigned and does not move
    let bodies = [body(5.0, 5.0), body(1.0, 1.0), body(9.0, 9.0)];
    let targets = [[5e-6, 5e-6], [7e-6, 5e-6]];
    let p = plan(&bodies, &[], &targets, Order::Optimal, &settings()).unwrap();
    assert_eq!(p.assignment[0], 0);
    assert!(p.moves.iter().all(|m| m.particle != 0));
    assert_eq!(p.moves.len(), 1);
    // the same particle as a reference: the target is refused, naming both
    let e = plan(&bodies, &[0], &targets, Order::Optimal, &settings()).unwrap_err();
    assert!(
        matches!(
            e,
            PlanError::TargetOnFixedParticle {
                target: 0,
                particle: 0,
                ..
            }
        ),
        "{e}"
    );
    // a target partly inside an unused particle's footprint (300 nm off its centre)
    let bodies = [body(1.0, 1.0), body(2.0, 1.0), body(5.3, 5.0)];
    let targets = [[5e-6, 5e-6]];
    let e = plan(&bodies, &[2], &targets, Order::Optimal, &settings()).unwrap_err();
    assert!(matches!(
        e,
        PlanError::TargetOnFixedParticle { particle: 2, .. }
    ));
}

#[test]
fn overlapping_targets_and_targets_outside_the_field_are_refused() {
    let bodies = [body(1.0, 1.0), body(3.0, 1.0)];
    let e = plan(
        &bodies,
        &[],
        &[[5e-6, 5e-6], [5.4e-6, 5e-6]],
        Order::Optimal,
        &settings(),
    )
    .unwrap_err();
    assert!(matches!(e, PlanError::TargetsOverlap { a: 0, b: 1, .. }));
    let e = plan(&bodies, &[], &[[25e-6, 5e-6]], Order::Optimal, &settings()).unwrap_err();
    assert!(matches!(e, PlanError::TargetOutsideField { target: 0, .. }));
}

#[test]
fn a_target_behind_a_particle_is_reached_around_it() {
    // particle 0 must go to (9, 5) µm; reference 1 sits on the straight path at (6, 5)
    let bodies = [body(3.0, 5.0), body(6.0, 5.0), body(15.0, 15.0)];
    let targets = [[9e-6, 5e-6]];
    let s = settings();
    let p = plan(&bodies, &[1], &targets, Order::Optimal, &s).unwrap();
    assert_eq!(p.moves.len(), 1);
    assert_eq!(p.moves[0].waypoints_m.len(), 2, "one waypoint expected");
    assert!(p.push_length_m > 6e-6);
    assert_sweep_free(&bodies, &p, &s);
}

#[test]
fn pushes_are_ordered_so_that_no_path_crosses_a_placed_particle() {
    // three particles in a row to the left of a row of three targets: filling the nearest
    // target first would block the way to the others; the order must fill the far ones first
    let bodies = [body(1.0, 5.0), body(2.0, 5.0), body(3.0, 5.0)];
    let targets = [[6e-6, 5e-6], [7e-6, 5e-6], [8e-6, 5e-6]];
    let s = settings();
    for order in [Order::Optimal, Order::Nearest] {
        let p = plan(&bodies, &[], &targets, order, &s).unwrap();
        assert_eq!(p.moves.len(), 3);
        assert_sweep_free(&bodies, &p, &s);
    }
}

#[test]
fn crowded_fields_give_sweep_free_plans_or_a_clear_refusal() {
    let s = settings();
    let mut rng = Xs(42);
    let mut planned = 0;
    for _ in 0..30 {
        // 40 particles at random (at least 2R + g apart) around a 4×4 grid of targets
        let targets: Vec<[f64; 2]> = (0..16)
            .map(|k| {
                [
                    (7.0 + 0.8 * (k % 4) as f64) * 1e-6,
                    (7.0 + 0.8 * (k / 4) as f64) * 1e-6,
                ]
            })
            .collect();
        let mut bodies: Vec<Body> = Vec::new();
        while bodies.len() < 40 {
            let b = body(0.5 + 19.0 * rng.next(), 0.5 + 19.0 * rng.next());
            let free = bodies
                .iter()
                .all(|o| dist(o.position, b.position) >= 2.0 * R + s.margin)
                && targets
                    .iter()
                    .all(|t| dist(*t, b.position) >= 2.0 * R + s.margin);
            if free {
                bodies.push(b);
            }
        }
        match plan(&bodies, &[0], &targets, Order::Optimal, &s) {
            Ok(p) => {
                planned += 1;
                assert_eq!(p.moves.len(), 16);
                assert_sweep_free(&bodies, &p, &s);
            }
            Err(PlanError::Blocked { targets, .. }) => assert!(!targets.is_empty()),
            Err(e) => panic!("unexpected refusal {e}"),
        }
    }
    assert!(planned >= 20, "only {planned}/30 crowded layouts planned");
}

#[test]
fn an_enclosed_particle_is_reported_blocked() {
    // particle 0 inside a ring of eight references, its target outside
    let mut bodies = vec![body(5.0, 5.0)];
    for k in 0..8 {
        let a = k as f64 * std::f64::consts::FRAC_PI_4;
        bodies.push(body(5.0 + 0.7 * a.cos(), 5.0 + 0.7 * a.sin()));
    }
    let fixed: Vec<usize> = (1..9).collect();
    let e = plan(
        &bodies,
        &fixed,
        &[[12e-6, 5e-6]],
        Order::Optimal,
        &settings(),
    )
    .unwrap_err();
    assert_eq!(
        e,
        PlanError::Blocked {
            targets: vec![0],
            particles: vec![0],
            placed: 0
        }
    );
}

/// A target whose particle was given up is filled from the nearest spare that can reach it:
/// never a taken particle (the plan's, the reference, the one given up), a spare walled in
/// is passed over, and without a reachable spare there is no move.
#[test]
fn a_given_up_target_is_filled_from_the_nearest_spare_that_can_reach_it() {
    let s = settings();
    let t = [10e-6, 10e-6];
    // 0: given up; 1: the reference, nearest; 2: nearest spare but walled in by 3–6; 7: free
    let mut bodies = vec![
        body(4.0, 10.0),
        body(10.0, 11.0),
        body(10.0, 7.5),
        body(10.0, 6.9),
        body(9.4, 7.5),
        body(10.6, 7.5),
        body(10.0, 8.1),
        body(13.5, 10.0),
    ];
    let taken = [0, 1, 3, 4, 5, 6];
    let m = spare_move(&bodies, &taken, 4, t, &s).expect("a spare reaches it");
    assert_eq!((m.particle, m.target), (7, 4));
    assert_eq!(*m.waypoints_m.last().unwrap(), t);
    assert_sweep_free(
        &bodies,
        &Plan {
            assignment: vec![7],
            moves: vec![m],
            assignment_length_m: 0.0,
            push_length_m: 0.0,
        },
        &s,
    );
    // the free spare gone: only the walled-in one is left
    bodies.truncate(7);
    assert_eq!(spare_move(&bodies, &taken, 4, t, &s), None);
    // the target itself covered by the given-up particle: nothing can fill it
    bodies.push(body(13.5, 10.0));
    bodies[0].position = t;
    assert_eq!(spare_move(&bodies, &taken, 4, t, &s), None);
}
