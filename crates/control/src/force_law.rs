//! The incremental integral z law of constant-force pushing (MODEL.md §8.2, controller II).

/// Incremental integral law on the pushing height:
///
/// ```text
/// Δz_b = −g_z·(F_meas − F_ref)/S,   clamped to ±Δz_max,   once per control interval
/// ```
///
/// - `reference` F_ref, N; `gain` g_z, dimensionless, in (0, 1]; `max_step` Δz_max, m;
/// - `sensitivity` S = ∂F_meas/∂z_b, N/m, the plant gain at the operating point, *signed*.
///
/// With the exact S the force error shrinks by the factor (1 − g_z) per interval.
///
/// Why the sensitivity is signed: MODEL.md §8.2 writes the law as z_b ← z_b + g_z·(F_meas −
/// F_ref)/k ("raise the tip when the force is too high"), i.e. S = −k. That holds while the
/// particle sticks (lowering the tip indents the contact). In steady sliding the force is set by
/// friction and the contact angle: F_n = μ·F_ad,s/(cosθ − μ·sinθ) grows with θ, and θ grows
/// with the tip height, so S > 0 (≈ +0.35 N/m for the default set-up, from seed (19)) and the
/// MODEL.md sign would run away. The caller passes S for the regime it controls in:
/// `nanopush simulate` takes it from the steady-sliding closed form; the pushing task on the
/// simulated AFM (crates/simafm) passes −k, because within one control interval the tip sticks
/// on the particle and the force answers a z step at about −k (≈ −12 N/m measured), while the
/// positive steady slope is reached only after hundreds of nm of sliding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceLaw {
    /// Force reference F_ref, N.
    pub reference: f64,
    /// Gain g_z, dimensionless.
    pub gain: f64,
    /// Plant gain S = ∂F_meas/∂z_b, N/m (signed, nonzero).
    pub sensitivity: f64,
    /// Largest height change per interval, m.
    pub max_step: f64,
}

impl ForceLaw {
    /// The height increment Δz_b for the measured force `measured` (N), m.
    pub fn step(&self, measured: f64) -> f64 {
        if !(self.sensitivity.is_finite() && self.sensitivity != 0.0 && measured.is_finite()) {
            return 0.0;
        }
        (-self.gain * (measured - self.reference) / self.sensitivity)
            .clamp(-self.max_step, self.max_step)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On a linear plant F = F0 + S·z the error contracts by (1 − g) per step.
    #[test]
    fn error_contracts_geometrically_on_a_linear_plant() {
        for s in [0.35, -16.9] {
            let law = ForceLaw {
                reference: 80e-9,
                gain: 0.3,
                sensitivity: s,
                max_step: 1.0,
            };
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
            reference: 80e-9,
            gain: 0.3,
            sensitivity: 0.35,
            max_step: 10e-9,
        };
        assert_eq!(law.step(0.0), 10e-9);
        assert_eq!(law.step(1.0), -10e-9);
        let zero = ForceLaw {
            sensitivity: 0.0,
            ..law
        };
        assert_eq!(zero.step(0.0), 0.0);
        assert_eq!(law.step(f64::NAN), 0.0);
    }
}
