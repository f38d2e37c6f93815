//! The incremental integral z law of constant-force pushing (MODEL.md §8.2, controller II),
//! with a fixed or an online-estimated plant gain.

/// Incremental integral law on the pushing height:
///
/// ```text
/// Δz_b = −g_z·(F_meas − F_ref)/S,   clamped to ±Δz_max,   once per control interval
/// ```
///
/// - `reference` F_ref, N; `gain` g_z, dimensionless, in (0, 1]; `max_step` Δz_max, m;
/// - `sensitivity` S = ∂F_meas/∂z_b, N/m, the plant gain at the operating point, *signed*:
///   the fixed gain of [`Adaptation::Fixed`], the prior of [`Adaptation::Rls`].
///
/// With the exact S the force error shrinks by the factor (1 − g_z) per interval.
///
/// Why the sensitivity is signed: MODEL.md §8.2 writes the law as z_b ← z_b + g_z·(F_meas −
/// F_ref)/k ("raise the tip when the force is too high"), i.e. S = −k. That holds while the
/// tip sticks on the particle (lowering the tip indents the contact). Once the tip slips over
/// the particle the force is set by friction and the contact angle: F_n = μ·F_ad,s/(cosθ −
/// μ·sinθ) grows with θ, and θ grows with the tip height, so S > 0 (≈ +0.35 N/m for the
/// default set-up, from seed (19)) and a law on −k would run away. [`Adaptation::Rls`]
/// follows the sign and size of S online ([`ForceController`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceLaw {
    /// Force reference F_ref, N.
    pub reference: f64,
    /// Gain g_z, dimensionless.
    pub gain: f64,
    /// Plant gain S = ∂F_meas/∂z_b, N/m (signed, nonzero): fixed, or the estimator's prior.
    pub sensitivity: f64,
    /// Largest height change per interval, m.
    pub max_step: f64,
    /// Fixed or estimated plant gain.
    pub adaptation: Adaptation,
}

/// How [`ForceLaw`] knows the plant gain S (`simulation.force_law`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Adaptation {
    /// S = `ForceLaw::sensitivity` throughout (`fixed`).
    Fixed,
    /// S estimated online by recursive least squares with forgetting from the law's own z
    /// steps (`adaptive`), started at `ForceLaw::sensitivity` (see [`ForceController`]).
    Rls {
        /// Forgetting factor λ per control interval, dimensionless, in (0, 1]
        /// (`simulation.force_forgetting`); the memory is ≈ 1/(1 − λ) intervals.
        forgetting: f64,
        /// Lever normal stiffness k, N/m: the estimate's magnitude is kept within
        /// [k/20, 2k] (a z step cannot change the lever force by more than the lever's own
        /// deflection; the floor, above the steady-sliding slope ≈ k/50, only slows the loop
        /// there (any overestimate is stable) and keeps an estimate crossing zero from
        /// turning the law into full ±Δz_max steps).
        stiffness: f64,
    },
}

impl ForceLaw {
    /// The height increment Δz_b for the measured force `measured` (N) with the fixed
    /// sensitivity, m.
    pub fn step(&self, measured: f64) -> f64 {
        increment(self, self.sensitivity, measured)
    }

    /// A controller for one push: the law with its estimator state (if any) at the prior.
    pub fn start(&self) -> ForceController {
        ForceController {
            law: *self,
            theta: [0.0, 0.0],
            p: [[0.0; 2]; 2],
            z: 0.0,
            started: false,
        }
    }
}

/// Δz = −g·(F − F_ref)/S clamped to ±Δz_max; 0 for a degenerate S or a non-finite force.
fn increment(law: &ForceLaw, s: f64, measured: f64) -> f64 {
    if !(s.is_finite() && s != 0.0 && measured.is_finite()) {
        return 0.0;
    }
    (-law.gain * (measured - law.reference) / s).clamp(-law.max_step, law.max_step)
}

/// Prior information of the estimator, in the scaled regressor (z/Δz_max): the force level
/// is unknown (variance 10³ in units of the measurement noise), the slope as sure as one
/// sample taken one full step away.
const P0: [f64; 2] = [1e3, 1.0];

/// [`ForceLaw`] with its online estimate of S = ∂F_meas/∂z_b for one push (MODEL.md §8.2).
///
/// With [`Adaptation::Rls`], each call first updates the estimate, then steps:
///
/// ```text
/// F_k = a + S·z_k + w_k          z_k: the sum of the law's own steps so far, m
/// θ = [a, S·Δz_max],  φ_k = [1, z_k/Δz_max]
/// K = P·φ/(λ + φᵀP·φ),   θ ← θ + K·(F_k − φᵀθ),   P ← (P − K·φᵀP)/λ,   P ≤ P0
/// Ŝ = clamp_|·|(θ₂/Δz_max, k/20, 2k),   Δz_k = −g·(F_k − F_ref)/Ŝ, clamped to ±Δz_max
/// ```
///
/// The regression is on the force *level* against the commanded height with a slowly
/// varying intercept a (the sliding force drifts as the particle moves): z_k is fixed before
/// F_k is measured, so a white disturbance w_k does not bias Ŝ (a regression of force
/// *differences* on height steps would, because each step answers the previous force error).
/// P is kept at or below its prior P0 (scaled down as a whole when forgetting would inflate
/// it): without excitation the estimate stays where it was instead of winding up. With
/// [`Adaptation::Fixed`] it is [`ForceLaw::step`].
///
/// Stability: on a plant F = a + S·z the error contracts by (1 − g·S/Ŝ) per interval, so the
/// loop converges whenever Ŝ has the sign of S and |Ŝ| > g·|S|/2 (with g = 0.3: any
/// overestimate, or an underestimate down to 15 % of |S|); the clamp bounds every step to
/// Δz_max, so even a wrong-signed estimate moves z at most Δz_max per interval until the
/// regression sees the force go the wrong way, and the safety limits (MODEL.md §8.3) hold as
/// for the fixed law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceController {
    law: ForceLaw,
    /// Estimate [a (N), S·Δz_max (N)].
    theta: [f64; 2],
    /// Covariance of θ in units of the measurement noise variance.
    p: [[f64; 2]; 2],
    /// Sum of the steps so far over Δz_max, dimensionless.
    z: f64,
    started: bool,
}

impl ForceController {
    /// The current plant-gain estimate Ŝ (the fixed S without adaptation), N/m.
    pub fn sensitivity(&self) -> f64 {
        match self.law.adaptation {
            Adaptation::Fixed => self.law.sensitivity,
            Adaptation::Rls { stiffness, .. } => {
                let raw = if self.started {
                    self.theta[1] / self.law.max_step
                } else {
                    self.law.sensitivity
                };
                bounded(raw, self.law.sensitivity, stiffness)
            }
        }
    }

    /// The height increment Δz_b for the measured force `measured` (N), m; updates the
    /// estimate first (the force answers the height the previous steps set).
    pub fn step(&mut self, measured: f64) -> f64 {
        if let Adaptation::Rls { forgetting, .. } = self.law.adaptation
            && measured.is_finite()
            && self.law.max_step > 0.0
        {
            if self.started {
                self.update(measured, forgetting);
            } else {
                self.theta = [measured, self.law.sensitivity * self.law.max_step];
                self.p = [[P0[0], 0.0], [0.0, P0[1]]];
                self.started = true;
            }
        }
        let dz = increment(&self.law, self.sensitivity(), measured);
        if self.law.max_step > 0.0 {
            self.z += dz / self.law.max_step;
        }
        dz
    }

    fn update(&mut self, y: f64, lambda: f64) {
        let phi = [1.0, self.z];
        let p = self.p;
        let pphi = [
            p[0][0] * phi[0] + p[0][1] * phi[1],
            p[1][0] * phi[0] + p[1][1] * phi[1],
        ];
        let denom = lambda + phi[0] * pphi[0] + phi[1] * pphi[1];
        if !(denom.is_finite() && denom > 0.0) {
            return;
        }
        let k = [pphi[0] / denom, pphi[1] / denom];
        let err = y - (phi[0] * self.theta[0] + phi[1] * self.theta[1]);
        let theta = [self.theta[0] + k[0] * err, self.theta[1] + k[1] * err];
        // P ← (P − K·(Pφ)ᵀ)/λ, symmetric
        let mut np = [[0.0; 2]; 2];
        for (i, row) in np.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = (p[i][j] - k[i] * pphi[j]) / lambda;
            }
        }
        let scale = (P0[0] / np[0][0]).min(P0[1] / np[1][1]).min(1.0);
        if !(theta.iter().all(|v| v.is_finite()) && scale.is_finite() && scale > 0.0) {
            return;
        }
        for row in np.iter_mut() {
            for v in row.iter_mut() {
                *v *= scale;
            }
        }
        self.theta = theta;
        self.p = np;
    }
}

/// `raw` with its magnitude kept within [k/20, 2k]; the prior's sign when `raw` is 0 or not
/// finite.
fn bounded(raw: f64, prior: f64, k: f64) -> f64 {
    let k = k.abs();
    if !(k.is_finite() && k > 0.0) {
        return raw;
    }
    let sign = if raw.is_finite() && raw != 0.0 {
        raw.signum()
    } else {
        prior.signum()
    };
    let mag = if raw.is_finite() { raw.abs() } else { 0.0 };
    sign * mag.clamp(0.05 * k, 2.0 * k)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law(s: f64, adaptation: Adaptation) -> ForceLaw {
        ForceLaw {
            reference: 80e-9,
            gain: 0.3,
            sensitivity: s,
            max_step: 1.0,
            adaptation,
        }
    }

    /// On a linear plant F = F0 + S·z the error contracts by (1 − g) per step.
    #[test]
    fn error_contracts_geometrically_on_a_linear_plant() {
        for s in [0.35, -16.9] {
            let law = law(s, Adaptation::Fixed);
            let (f0, mut z) = (40e-9, 0.0);
            let mut err = f0 - law.reference;
            for _ in 0..20 {
                z += law.step(f0 + s * z);
                let e = f0 + s * z - law.reference;
                assert!((e / err - 0.7).abs() < 1e-9, "{}", e / err);
                err = e;
            }
        }
    }

    #[test]
    fn steps_are_clamped_and_degenerate_gains_do_nothing() {
        let law = ForceLaw {
            max_step: 10e-9,
            ..law(0.35, Adaptation::Fixed)
        };
        assert_eq!(law.step(0.0), 10e-9);
        assert_eq!(law.step(1.0), -10e-9);
        let zero = ForceLaw {
            sensitivity: 0.0,
            ..law
        };
        assert_eq!(zero.step(0.0), 0.0);
        assert_eq!(law.step(f64::NAN), 0.0);
        let mut c = law.start();
        assert_eq!(c.step(0.0), 10e-9);
    }

    /// The estimator recovers the plant's slope, of either sign, from a wrong-signed prior:
    /// on F = a + S·z (the regime the tip slides in, S = +0.35 N/m, with the stuck-tip prior
    /// −16.9 N/m, and the reverse) the estimate ends within 5 % of S, or of its floor k/20 with its sign (the excitation stops once the force is at F_ref;
    /// the loop needs only the sign and |Ŝ| > g·|S|/2) and the force at F_ref
    /// to 10⁻³ of the initial error, with every step within ±Δz_max.
    #[test]
    fn estimate_finds_the_slope_from_a_wrong_signed_prior() {
        let k = 16.9;
        for (s, prior) in [(0.35, -k), (-0.7 * k, 0.35)] {
            let law = ForceLaw {
                max_step: 0.5e-9,
                ..law(
                    prior,
                    Adaptation::Rls {
                        forgetting: 0.95,
                        stiffness: k,
                    },
                )
            };
            let f0 = 70e-9;
            let plant = |z: f64| f0 + s * z;
            let mut c = law.start();
            let mut z = 0.0;
            for _ in 0..400 {
                let dz = c.step(plant(z));
                assert!(dz.abs() <= law.max_step, "{dz:e}");
                z += dz;
            }
            let e = (plant(z) - law.reference) / (f0 - law.reference);
            assert!(e.abs() < 1e-3, "S {s}: relative error {e:e}");
            // a slope below the floor k/20 is estimated at the floor, with its sign
            let expect = s.signum() * s.abs().max(0.05 * k);
            assert!(
                (c.sensitivity() - expect).abs() < 0.05 * expect.abs(),
                "S {s}: estimate {}",
                c.sensitivity()
            );
        }
    }

    /// A white disturbance on the force does not bias the level regression (closed-loop
    /// identification): with σ = 1 nN on F = a + S·z, S = −0.7·16.9 N/m, and a reference
    /// step every 50 intervals to excite it, the estimate ends within 10 % of S.
    #[test]
    fn white_force_noise_does_not_bias_the_estimate() {
        let k = 16.9;
        let s = -0.7 * k;
        let mut l = ForceLaw {
            max_step: 0.5e-9,
            ..law(
                -k,
                Adaptation::Rls {
                    forgetting: 0.99,
                    stiffness: k,
                },
            )
        };
        // unit-variance noise: the Irwin–Hall sum of 12 uniforms of a xorshift64 stream
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut gauss = move || {
            (0..12)
                .map(|_| {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    (state >> 11) as f64 / (1u64 << 53) as f64
                })
                .sum::<f64>()
                - 6.0
        };
        let mut c = l.start();
        let mut z = 0.0;
        for i in 0..2000 {
            if i % 50 == 0 {
                l.reference = if (i / 50) % 2 == 0 { 75e-9 } else { 85e-9 };
                let est = c;
                c = ForceController { law: l, ..est };
            }
            z += c.step(80e-9 + s * z + 1e-9 * gauss());
        }
        let rel = (c.sensitivity() - s) / s;
        assert!(rel.abs() < 0.1, "estimate {} for S {s}", c.sensitivity());
    }

    #[test]
    fn estimate_magnitude_is_bounded_by_the_lever() {
        assert_eq!(bounded(1e3, -1.0, 10.0), 20.0);
        assert_eq!(bounded(-1e-6, 1.0, 10.0), -0.5);
        assert_eq!(bounded(f64::NAN, -1.0, 10.0), -0.5);
        assert_eq!(bounded(0.0, 2.0, 10.0), 0.5);
    }
}
