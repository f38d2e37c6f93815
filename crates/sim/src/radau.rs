//! One step of the 3-stage Radau IIA collocation method (order 5, L-stable, stiffly
//! accurate) for the four lever states of the dynamic phase, with the embedded error
//! estimate and the continuous (collocation) output of Hairer & Wanner, *Solving Ordinary
//! Differential Equations II*, 2nd ed., Springer 1996, §IV.5 and §IV.8 (code RADAU5).
//!
//! Stages Yᵢ = y₀ + zᵢ at tᵢ = t₀ + cᵢ·h solve z = h·(A⊗I)·F(y₀ + z) by simplified Newton with
//! the iteration matrix I − h·(A⊗J) (J the Jacobian ∂f/∂y at y₀), reduced exactly to a 6×6
//! system in the velocity increments for the lever's second-order form (see [`step`]);
//! y₁ = y₀ + z₃. The
//! error estimate is err = (γ₀/h·I − J)⁻¹·(f(y₀) + (e₁z₁ + e₂z₂ + e₃z₃)/h), γ₀ = 1/u₁ the real
//! eigenvalue of A, which filters the stiff components so that the step follows the slow
//! dynamics only. Units are the caller's (here nm, nm/µs and µs).

use nalgebra::{SMatrix, SVector};

/// A state of the lever (scaled units of the caller).
pub(crate) type V4 = SVector<f64, 4>;
/// A 4×4 matrix (the Jacobian ∂f/∂y).
pub(crate) type M4 = SMatrix<f64, 4, 4>;
type V2 = SVector<f64, 2>;
type M2 = SMatrix<f64, 2, 2>;
type V6 = SVector<f64, 6>;
type M6 = SMatrix<f64, 6, 6>;

const SQ6: f64 = 2.449_489_742_783_178;

/// Nodes cᵢ.
const C: [f64; 3] = [(4.0 - SQ6) / 10.0, (4.0 + SQ6) / 10.0, 1.0];

/// Butcher matrix A of Radau IIA, order 5.
const A: [[f64; 3]; 3] = [
    [
        (88.0 - 7.0 * SQ6) / 360.0,
        (296.0 - 169.0 * SQ6) / 1800.0,
        (-2.0 + 3.0 * SQ6) / 225.0,
    ],
    [
        (296.0 + 169.0 * SQ6) / 1800.0,
        (88.0 + 7.0 * SQ6) / 360.0,
        (-2.0 - 3.0 * SQ6) / 225.0,
    ],
    [(16.0 - SQ6) / 36.0, (16.0 + SQ6) / 36.0, 1.0 / 9.0],
];

/// A², for the reduced Newton system of a second-order problem.
fn a_squared() -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| A[i][k] * A[k][j]).sum()))
}

/// Error-estimate weights eᵢ (RADAU5's DD1..DD3).
const E: [f64; 3] = [
    -(13.0 + 7.0 * SQ6) / 3.0,
    (-13.0 + 7.0 * SQ6) / 3.0,
    -1.0 / 3.0,
];

/// 1/γ₀ with γ₀ the real eigenvalue of A (RADAU5's U1).
fn u1() -> f64 {
    30.0 / (6.0 + 81f64.cbrt() - 9f64.cbrt())
}

/// The result of an attempted step.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Step {
    /// Stage increments zᵢ = Yᵢ − y₀; the new state is y₀ + z₃.
    pub z: [V4; 3],
    /// Scaled error norm (≤ 1: accept).
    pub err: f64,
}

/// Error weights of a state y = (x₁, x₂, v₁, v₂): a position xᵢ to atol + rtol·|xᵢ|, its
/// velocity vᵢ to that times `rate` (the slow angular frequency, in the caller's inverse time
/// unit): a velocity error counts as the position error it makes over 1/`rate`. Weighting the
/// velocities by their own size instead would ask the stiff modes' small velocities to be
/// followed to rtol, i.e. resolved, which is what the L-stable method is here to avoid.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Tolerance {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute position tolerance (caller's length unit).
    pub atol: f64,
    /// Slow angular frequency (caller's inverse time unit).
    pub rate: f64,
}

/// Weighted RMS norm of `v` with the weights of `tol` at the state `y`.
fn norm(v: &V4, y: &V4, tol: &Tolerance) -> f64 {
    let s: f64 = (0..4)
        .map(|i| {
            let w = tol.atol + tol.rtol * y[i % 2].abs();
            let w = if i < 2 { w } else { w * tol.rate };
            (v[i] / w).powi(2)
        })
        .sum();
    (s / 4.0).sqrt()
}

/// Jacobian ∂f/∂y at (t, y) by forward differences (`f0` = f(t, y)), with the increment
/// 1e-7·max(|yⱼ|, 1) of each component (the tests' problems; the dynamic phase builds its
/// Jacobian from the particle linearisation).
#[cfg(test)]
pub(crate) fn jacobian<F>(rhs: &F, t: f64, y: &V4, f0: &V4) -> Option<M4>
where
    F: Fn(f64, &V4) -> Option<V4>,
{
    let mut jac = M4::zeros();
    // velocities first: the right-hand side is linear in them and keeps the position
    for j in [2, 3, 0, 1] {
        let h = 1e-7 * y[j].abs().max(1.0);
        let mut yp = *y;
        yp[j] += h;
        jac.set_column(j, &((rhs(t, &yp)? - f0) / h));
    }
    Some(jac)
}

/// Attempts one Radau IIA step of size `h` from (t, y) with f0 = f(t, y) and the Jacobian
/// `jac`, Newton starting from z = 0. `None` when the Newton
/// iteration diverges or the right-hand side is undefined at a stage (the caller refreshes
/// the Jacobian or shrinks the step).
///
/// The system must be of second order, y = (x, v) with x′ = v (the first two components of f
/// are the last two of y), so the Jacobian is [[0, I], [J_x, J_v]]. The Newton system
/// (I − h·A⊗J)·Δz = g then reduces exactly to one for the velocity increments,
/// [I − h·A⊗J_v − h²·A²⊗J_x]·Δv = g_v + h·(A⊗J_x)·g_x, with Δx = g_x + h·(A⊗I)·Δv: a 6×6
/// factorisation per step instead of 12×12.
pub(crate) fn step<F>(
    rhs: &F,
    t: f64,
    y: &V4,
    h: f64,
    f0: &V4,
    jac: &M4,
    tol: &Tolerance,
) -> Option<Step>
where
    F: Fn(f64, &V4) -> Option<V4>,
{
    let jx: M2 = jac.fixed_view::<2, 2>(2, 0).into();
    let jv: M2 = jac.fixed_view::<2, 2>(2, 2).into();
    let a2 = a_squared();
    let mut m = M6::identity();
    for i in 0..3 {
        for j in 0..3 {
            let mut view = m.fixed_view_mut::<2, 2>(2 * i, 2 * j);
            view -= jv * (h * A[i][j]) + jx * (h * h * a2[i][j]);
        }
    }
    let lu = m.lu();
    let mut z = [V4::zeros(); 3];
    let mut previous = f64::INFINITY;
    let mut converged = false;
    for _ in 0..10 {
        let mut f = [V4::zeros(); 3];
        for (i, fi) in f.iter_mut().enumerate() {
            *fi = rhs(t + C[i] * h, &(y + z[i]))?;
        }
        // residual g = h·(A⊗I)·F − z, split into positions and velocities
        let g: [V4; 3] =
            std::array::from_fn(|i| (f[0] * A[i][0] + f[1] * A[i][1] + f[2] * A[i][2]) * h - z[i]);
        let mut b = V6::zeros();
        for i in 0..3 {
            let mut bi = V2::new(g[i][2], g[i][3]);
            for (j, gj) in g.iter().enumerate() {
                bi += jx * V2::new(gj[0], gj[1]) * (h * A[i][j]);
            }
            b.fixed_rows_mut::<2>(2 * i).copy_from(&bi);
        }
        let dv = lu.solve(&b)?;
        let mut size: f64 = 0.0;
        for (i, row) in A.iter().enumerate() {
            let mut dx = V2::new(g[i][0], g[i][1]);
            for (j, a) in row.iter().enumerate() {
                dx += dv.fixed_rows::<2>(2 * j) * (h * a);
            }
            let dvi = dv.fixed_rows::<2>(2 * i);
            let dzi = V4::new(dx[0], dx[1], dvi[0], dvi[1]);
            z[i] += dzi;
            size = size.max(norm(&dzi, y, tol));
        }
        if size > 2.0 * previous && previous.is_finite() {
            return None;
        }
        previous = size;
        if size < 1e-3 {
            converged = true;
            break;
        }
    }
    if !converged {
        return None;
    }
    let zs = z;
    let filter = (M4::identity() * (u1() / h) - jac).lu();
    let source = f0 + (zs[0] * E[0] + zs[1] * E[1] + zs[2] * E[2]) / h;
    let estimate = filter.solve(&source)?;
    let err = norm(&estimate, &(y + zs[2]), tol).max(norm(&estimate, y, tol));
    Some(Step { z: zs, err })
}

/// Continuous output: the collocation polynomial u(s) with u(0) = 0, u(cᵢ) = zᵢ, at the
/// fraction s ∈ [0, 1] of the step; the state is y₀ + u(s) (order 3).
pub(crate) fn dense(z: &[V4; 3], s: f64) -> V4 {
    let nodes = [0.0, C[0], C[1], C[2]];
    let mut out = V4::zeros();
    for (k, zk) in z.iter().enumerate() {
        let xk = nodes[k + 1];
        let weight: f64 = nodes
            .iter()
            .filter(|&&xj| xj != xk)
            .map(|&xj| (s - xj) / (xk - xj))
            .product();
        out += zk * weight;
    }
    out
}

/// The step-size factor from an error norm: 0.9·err^(−1/4), within [0.2, 4].
pub(crate) fn step_factor(err: f64) -> f64 {
    (0.9 * err.max(1e-10).powf(-0.25)).clamp(0.2, 4.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Order-5 accuracy on the harmonic oscillator x'' = −x over one period, and L-stable
    /// damping of stiff components: the critically damped x'' = −2·10⁶·x' − 10¹²·(x − cos t)
    /// (a double eigenvalue −10⁶) follows its slow solution with a step 10⁴ times the stiff
    /// time scale.
    #[test]
    fn oscillator_accuracy_and_stiff_damping() {
        let rhs = |_t: f64, y: &V4| Some(V4::new(y[2], y[3], -y[0], 0.0));
        let tight = Tolerance {
            rtol: 1e-12,
            atol: 1e-12,
            rate: 1.0,
        };
        let loose = Tolerance {
            rtol: 1e-6,
            atol: 1e-9,
            rate: 1.0,
        };
        let mut y = V4::new(1.0, 0.0, 0.0, 0.0);
        let n = 40;
        let h = std::f64::consts::TAU / n as f64;
        let mut t = 0.0;
        for _ in 0..n {
            let f0 = rhs(t, &y).unwrap();
            let jac = jacobian(&rhs, t, &y, &f0).unwrap();
            let s = step(&rhs, t, &y, h, &f0, &jac, &tight).unwrap();
            y += s.z[2];
            t += h;
        }
        // global error of an order-5 method: ~ (h)^5 · T
        assert!((y[0] - 1.0).abs() < 1e-5 && y[2].abs() < 1e-5, "{y:?}");

        let stiff = |t: f64, y: &V4| {
            Some(V4::new(
                y[2],
                y[3],
                -2e6 * y[2] - 1e12 * (y[0] - t.cos()),
                0.0,
            ))
        };
        let mut y = V4::new(5.0, 0.0, 0.0, 0.0);
        let (mut t, h) = (0.0, 0.01);
        for _ in 0..100 {
            let f0 = stiff(t, &y).unwrap();
            let jac = jacobian(&stiff, t, &y, &f0).unwrap();
            let s = step(&stiff, t, &y, h, &f0, &jac, &loose).unwrap();
            y += s.z[2];
            t += h;
        }
        // slow manifold x = Re(k·e^{it}/(k − 1 + i·c)) = cos t + (c/k)·sin t + O(10⁻¹¹)
        assert!((y[0] - (t.cos() + t.sin() * 2e-6)).abs() < 1e-9, "{}", y[0]);
    }

    /// The collocation polynomial interpolates the stages exactly.
    #[test]
    fn dense_output_hits_the_nodes() {
        let z = [V4::repeat(1.0), V4::repeat(2.0), V4::repeat(3.0)];
        assert!(dense(&z, 0.0).amax() < 1e-15);
        for (i, zi) in z.iter().enumerate() {
            assert!((dense(&z, C[i]) - zi).amax() < 1e-12);
        }
    }
}
