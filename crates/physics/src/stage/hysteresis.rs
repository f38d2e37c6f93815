//! Rate-independent hysteresis of the stage's position sensor as a Prandtl–Ishlinskii operator
//! (`stage.hysteresis_model = prandtl_ishlinskii`, MODEL.md §4.3).
//!
//! The sensor error is a weighted sum of play operators of half-widths r_j:
//!
//! ```text
//! p_j ← min(x + r_j, max(x − r_j, p_j)),     e_h = Σ_j w_j·(p_j − x)
//! ```
//!
//! - x: plant (actuator) position, m; p_j: output of play j, m; e_h: sensor error, m;
//! - r_j: play half-widths, log-spaced over [r_min, R] with R = X_span/2 and r_min = 0.1 nm;
//! - w_j = η_h·ln(R/r_min)/(N·ln 2): the discretised density w(r) dr = (η_h/ln 2)·dr/r,
//!   dimensionless.
//!
//! Traced back and forth over a stroke s, a play of half-width r separates its rising and
//! falling branches at the centre of the stroke by 2r (r < s/4) or s − 2r (s/4 < r < s/2), and
//! not at all for r > s/2. With the density above the separations sum to
//! W(s) = (η_h/ln 2)·(s/2 + s·ln 2 − s/2) = η_h·s (for 2·r_min ≪ s ≤ X_span): the hysteresis
//! is the same fraction η_h of every stroke, the form in which stage hysteresis is specified
//! ("0.1 %") and measured on piezo stages (minor loops scale with the stroke; Brokate &
//! Sprekels, *Hysteresis and Phase Transitions*, 1996, ch. 2; Kuhnen & Janocha, "Inverse
//! feedforward controller for complex hysteretic nonlinearities in smart-material systems",
//! Control and Intelligent Systems 29(3), 2001). At the full span X_span it equals the single
//! play of half-width b_h = η_h·X_span/2 (`play`), so both are calibrated alike; they differ
//! at small strokes: a single play is mechanical backlash, a dead zone of 2·b_h (10 nm by
//! default) that the servo must cross after every reversal, whatever its size, while here a
//! 1 nm correction reverses with a 0.001 nm loop. Regime: rate-independent, no creep, strokes
//! up to X_span (wider strokes keep the width η_h·X_span).

/// Number of plays N (the loop-width staircase has steps of a factor (R/r_min)^(1/N) ≈ 1.4).
pub(super) const PLAYS: usize = 32;

/// Smallest play half-width r_min, m.
const R_MIN: f64 = 1e-10;

/// The operator's fixed radii and weights.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct PrandtlIshlinskii {
    radii: [f64; PLAYS],
    weight: f64,
}

impl PrandtlIshlinskii {
    /// For hysteresis ratio η_h (dimensionless) over the span X_span (m).
    pub(super) fn new(ratio: f64, span: f64) -> Self {
        let r_max = (0.5 * span).max(R_MIN);
        let decades = (r_max / R_MIN).ln();
        let radii =
            std::array::from_fn(|j| R_MIN * ((j as f64 + 0.5) / PLAYS as f64 * decades).exp());
        Self {
            radii,
            weight: ratio * decades / (PLAYS as f64 * std::f64::consts::LN_2),
        }
    }

    /// Updates the plays for the plant position `x` (m) and returns the sensor error e_h, m.
    pub(super) fn update(&self, plays: &mut [f64; PLAYS], x: f64) -> f64 {
        let mut e = 0.0;
        for (p, r) in plays.iter_mut().zip(&self.radii) {
            *p = (x + r).min((x - r).max(*p));
            e += *p - x;
        }
        self.weight * e
    }
}
