//! Exact zero-order-hold discretisation of one stage axis (MODEL.md §4.1, seed (12)).

use nalgebra::{Matrix2, Matrix3, Vector2};

/// The plant ẍ + 2ζω·ẋ + ω²·x = ω²·u sampled with a zero-order hold on u over one period T:
/// s_{k+1} = Φ·s_k + Γ·u_k with s = (x, ẋ), Φ = e^{A·T}, Γ = ∫₀ᵀ e^{A·τ} dτ · B.
///
/// Φ and Γ come from one matrix exponential of the augmented 3×3 system
/// [[A, B], [0, 0]]·T, so under-, critically and over-damped plants are all exact to rounding.
/// Sources: C. F. Van Loan, IEEE Trans. Autom. Control 23 (1978) 395; Franklin, Powell &
/// Workman, "Digital Control of Dynamic Systems" 3rd ed. (ZOH equivalent of a state model).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct ZohPlant {
    phi: Matrix2<f64>,
    gamma: Vector2<f64>,
}

impl ZohPlant {
    /// Discretises the plant of natural angular frequency ω (rad/s) and damping ratio ζ over T (s).
    pub(super) fn new(omega: f64, zeta: f64, period: f64) -> Self {
        let w2 = omega * omega;
        let augmented = Matrix3::new(
            0.0,
            1.0,
            0.0, //
            -w2,
            -2.0 * zeta * omega,
            w2, //
            0.0,
            0.0,
            0.0,
        ) * period;
        let e = augmented.exp();
        Self {
            phi: e.fixed_view::<2, 2>(0, 0).into_owned(),
            gamma: e.fixed_view::<2, 1>(0, 2).into_owned(),
        }
    }

    /// The ZOH matrices (Φ, Γ) of s_{k+1} = Φ·s_k + Γ·u_k, s = (x in m, ẋ in m/s).
    pub(super) fn matrices(&self) -> (Matrix2<f64>, Vector2<f64>) {
        (self.phi, self.gamma)
    }

    /// Advances (x, ẋ) by one period with the command u held, returning the new (x, ẋ).
    pub(super) fn advance(&self, x: f64, v: f64, u: f64) -> (f64, f64) {
        let s = self.phi * Vector2::new(x, v) + self.gamma * u;
        (s.x, s.y)
    }
}
