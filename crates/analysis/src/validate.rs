//! What the offline analysis accepts as a force trace, checked before any detector runs, so a
//! trace it cannot interpret is refused with a reason instead of classified.
//!
//! The detectors read the force against the stage position along the push, one sample per
//! control interval (MODEL.md §8.1, §11.1). A trace is accepted when:
//! - positions and forces have the same length, of at least [`min_samples`] samples: a
//!   baseline as long as the look-back of B's snap-in test ([`HISTORY`] = 13 samples) and one
//!   confirmation window of E ([`CONFIRM_SAMPLES`] = 12) or of D (N_loss), whichever is longer;
//! - every value is finite;
//! - the position advances along the push: last > first (a constant axis carries no push,
//!   a decreasing one is the wrong direction or column), and no sample falls behind the
//!   largest position before it by more than [`MAX_BACKTRACK`] of the net travel (the servo
//!   jitter of a stepping stage, ≲ 1 nm over hundreds of nm, passes; shuffled rows, a
//!   back-and-forth scan or a force column given as position do not).

use crate::events::{CONFIRM_SAMPLES, DetectorParams, HISTORY};
use std::fmt;

/// The largest step back of the position below its running maximum, as a fraction of the net
/// travel (last − first), that is still stage jitter.
pub const MAX_BACKTRACK: f64 = 0.1;

/// The fewest samples the detectors can interpret with `params`:
/// [`HISTORY`] + max([`CONFIRM_SAMPLES`], N_loss) (25 with the default N_loss = 5).
pub fn min_samples(params: &DetectorParams) -> usize {
    HISTORY + CONFIRM_SAMPLES.max(params.loss_samples as usize)
}

/// The samples of the push when the trace also holds a retrace (the stage coming back, as an
/// instrument's trace-and-retrace export has it): the samples up to the largest position when
/// after it the position only comes back (each sample within [`MAX_BACKTRACK`] of the travel
/// above the lowest before it) and ends more than that below the maximum; else all samples.
/// A trace whose position never advances, or that goes back and forth, is left whole for
/// [`check_trace`] to refuse.
pub fn push_segment(positions_m: &[f64]) -> usize {
    let n = positions_m.len();
    let Some((top, &max)) = positions_m
        .iter()
        .enumerate()
        .filter(|(_, y)| y.is_finite())
        .max_by(|a, b| a.1.total_cmp(b.1))
    else {
        return n;
    };
    let travel = max - positions_m[0];
    let jitter = MAX_BACKTRACK * travel;
    let rest = &positions_m[top + 1..];
    if travel.is_nan() || travel <= 0.0 || rest.is_empty() || max - rest[rest.len() - 1] <= jitter {
        return n;
    }
    let mut low = max;
    for &y in rest {
        if y.is_nan() || y > low + jitter {
            return n;
        }
        low = low.min(y);
    }
    top + 1
}

/// Why a trace cannot be analysed. Sample indices are 0-based.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum TraceError {
    /// Positions and forces of different lengths.
    Lengths {
        /// Number of positions.
        positions: usize,
        /// Number of forces.
        forces: usize,
    },
    /// Fewer samples than the detectors need.
    TooShort {
        /// Samples given.
        samples: usize,
        /// The minimum ([`min_samples`]).
        minimum: usize,
    },
    /// A NaN or infinite value.
    NonFinite {
        /// `"position"` or `"force"`.
        quantity: &'static str,
        /// The sample.
        index: usize,
        /// The value.
        value: f64,
    },
    /// Every position is the same.
    ConstantPosition {
        /// The position, m.
        position_m: f64,
    },
    /// The last position is below the first.
    Decreasing {
        /// First position, m.
        first_m: f64,
        /// Last position, m.
        last_m: f64,
    },
    /// A position too far behind the largest one before it.
    GoesBack {
        /// The sample.
        index: usize,
        /// Its position, m.
        position_m: f64,
        /// The largest position before it, m.
        max_m: f64,
        /// Net travel last − first, m.
        travel_m: f64,
    },
}

impl TraceError {
    /// The sample the error is about, when it is about one.
    pub fn sample(&self) -> Option<usize> {
        match self {
            TraceError::NonFinite { index, .. } | TraceError::GoesBack { index, .. } => {
                Some(*index)
            }
            _ => None,
        }
    }
}

impl fmt::Display for TraceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TraceError::Lengths { positions, forces } => write!(
                f,
                "{positions} positions but {forces} forces: a trace needs one of each per sample"
            ),
            TraceError::TooShort { samples, minimum } => write!(
                f,
                "{samples} samples: too few to analyse; the detectors need at least {minimum} \
                 (a baseline of {HISTORY} samples and a confirmation window of {})",
                minimum - HISTORY
            ),
            TraceError::NonFinite {
                quantity,
                index,
                value,
            } => write!(
                f,
                "sample {index}: {quantity} {value} is not finite; allowed: finite numbers"
            ),
            TraceError::ConstantPosition { position_m } => write!(
                f,
                "the position is constant ({position_m:e} m in every sample): no push to \
                 analyse; the position axis must advance along the push"
            ),
            TraceError::Decreasing { first_m, last_m } => write!(
                f,
                "the position decreases from {first_m:e} m to {last_m:e} m: the position axis \
                 must increase along the push (is it the right column, with the push's sign?)"
            ),
            TraceError::GoesBack {
                index,
                position_m,
                max_m,
                travel_m,
            } => write!(
                f,
                "sample {index}: the position {position_m:e} m is {:e} m behind the largest \
                 before it ({max_m:e} m), more than {:.0} % of the travel {travel_m:e} m: the \
                 position axis is not monotonic (rows out of order, or not a position column)",
                max_m - position_m,
                100.0 * MAX_BACKTRACK
            ),
        }
    }
}

impl std::error::Error for TraceError {}

/// Checks that `positions_m` (m) and `forces_n` (N) form a trace the detectors can interpret
/// with `params` (the rules of this module); the error names the first problem found.
pub fn check_trace(
    positions_m: &[f64],
    forces_n: &[f64],
    params: &DetectorParams,
) -> Result<(), TraceError> {
    if positions_m.len() != forces_n.len() {
        return Err(TraceError::Lengths {
            positions: positions_m.len(),
            forces: forces_n.len(),
        });
    }
    let minimum = min_samples(params);
    if positions_m.len() < minimum {
        return Err(TraceError::TooShort {
            samples: positions_m.len(),
            minimum,
        });
    }
    for (quantity, values) in [("position", positions_m), ("force", forces_n)] {
        if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(TraceError::NonFinite {
                quantity,
                index,
                value,
            });
        }
    }
    let (first, last) = (positions_m[0], positions_m[positions_m.len() - 1]);
    if positions_m.iter().all(|&y| y == first) {
        return Err(TraceError::ConstantPosition { position_m: first });
    }
    if last <= first {
        return Err(TraceError::Decreasing {
            first_m: first,
            last_m: last,
        });
    }
    let travel = last - first;
    let mut max = first;
    for (index, &y) in positions_m.iter().enumerate() {
        if max - y > MAX_BACKTRACK * travel {
            return Err(TraceError::GoesBack {
                index,
                position_m: y,
                max_m: max,
                travel_m: travel,
            });
        }
        max = max.max(y);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A trace then its retrace keeps the trace (to the turning point); rows out of order, a
    /// falling axis or a trace that only pauses stay whole.
    #[test]
    fn the_retrace_is_left_out() {
        let up: Vec<f64> = (0..100).map(|i| f64::from(i) * 1e-9).collect();
        let mut both = up.clone();
        both.extend((0..99).rev().map(|i| f64::from(i) * 1e-9));
        assert_eq!(push_segment(&both), 100);
        assert_eq!(push_segment(&up), 100);
        let mut shuffled = up.clone();
        shuffled[60] = 10e-9;
        assert_eq!(push_segment(&shuffled), 100);
        let down: Vec<f64> = up.iter().map(|y| -y).collect();
        assert_eq!(push_segment(&down), 100);
        let mut back_and_forth = both.clone();
        back_and_forth.extend(up.iter().map(|y| y * 0.5));
        assert_eq!(push_segment(&back_and_forth), back_and_forth.len());
    }

    fn params() -> DetectorParams {
        DetectorParams::new(3e-9, 5).unwrap()
    }

    fn ramp(n: usize) -> Vec<f64> {
        (0..n).map(|i| i as f64 * 1e-9).collect()
    }

    #[test]
    fn minimum_is_history_plus_the_longer_window() {
        assert_eq!(min_samples(&params()), 13 + 12);
        assert_eq!(
            min_samples(&DetectorParams::new(3e-9, 40).unwrap()),
            13 + 40
        );
        let y = ramp(25);
        check_trace(&y, &[0.0; 25], &params()).unwrap();
        let e = check_trace(&y[..24], &[0.0; 24], &params()).unwrap_err();
        assert_eq!(
            e,
            TraceError::TooShort {
                samples: 24,
                minimum: 25
            }
        );
        assert!(e.to_string().contains("at least 25"), "{e}");
        assert!(matches!(
            check_trace(&y, &[0.0; 24], &params()),
            Err(TraceError::Lengths {
                positions: 25,
                forces: 24
            })
        ));
    }

    #[test]
    fn non_finite_values_are_named() {
        let y = ramp(30);
        let mut f = vec![0.0; 30];
        f[7] = f64::NAN;
        let e = check_trace(&y, &f, &params()).unwrap_err();
        assert_eq!(e.sample(), Some(7));
        assert!(e.to_string().starts_with("sample 7: force NaN"), "{e}");
        let mut y2 = y.clone();
        y2[3] = f64::INFINITY;
        let e = check_trace(&y2, &[0.0; 30], &params()).unwrap_err();
        assert!(e.to_string().starts_with("sample 3: position inf"), "{e}");
    }

    #[test]
    fn position_axis_must_advance() {
        let f = [0.0; 30];
        let e = check_trace(&[2e-6; 30], &f, &params()).unwrap_err();
        assert_eq!(e, TraceError::ConstantPosition { position_m: 2e-6 });
        let mut down = ramp(30);
        down.reverse();
        assert!(matches!(
            check_trace(&down, &f, &params()),
            Err(TraceError::Decreasing { .. })
        ));
        // 1 nm of jitter over 29 nm of travel passes (3.4 % < 10 %) ...
        let mut y = ramp(30);
        y[10] = y[9] - 1e-9;
        check_trace(&y, &f, &params()).unwrap();
        // ... 3 nm (10.3 %) does not: sample 10 is 3 nm behind the maximum 9 nm
        y[10] = y[9] - 3e-9;
        let top = y[9];
        let e = check_trace(&y, &f, &params()).unwrap_err();
        assert_eq!(e.sample(), Some(10));
        match e {
            TraceError::GoesBack {
                max_m, travel_m, ..
            } => {
                assert_eq!(max_m, top);
                assert!((travel_m - 29e-9).abs() < 1e-21);
            }
            other => panic!("{other}"),
        }
    }
}
