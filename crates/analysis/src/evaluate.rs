//! Scoring an analysis against ground truth: a confusion matrix of behaviours and the index
//! errors of the landmarks (MODEL.md §11.2 "Tests").

use crate::behaviour::Behaviour;
use crate::events::Events;
use serde::Serialize;
use std::fmt;

/// Ground-truth landmark indices of one trace (0-based samples; `None` when absent).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
pub struct TruthEvents {
    /// Contact B.
    pub contact: Option<usize>,
    /// Shearing E (the particle starts to move: shear or roll start).
    pub shearing: Option<usize>,
    /// Contact loss D.
    pub contact_loss: Option<usize>,
}

/// Counts of (truth, predicted) behaviour pairs; rows and columns in [`Behaviour::ALL`] order.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct Confusion {
    /// `counts[truth][predicted]`.
    pub counts: [[u32; 6]; 6],
    /// `uncertain[truth]`: traces reported as uncertain (counted as wrong).
    pub uncertain: [u32; 6],
}

impl Confusion {
    /// Adds one trace.
    pub fn add(&mut self, truth: Behaviour, predicted: Behaviour) {
        self.counts[truth.index()][predicted.index()] += 1;
    }

    /// Adds one analysed trace: its behaviour, or the uncertain column.
    pub fn add_analysis(&mut self, truth: Behaviour, analysis: &crate::Analysis) {
        if analysis.uncertain.is_some() {
            self.uncertain[truth.index()] += 1;
        } else {
            self.add(truth, analysis.behaviour);
        }
    }

    /// Traces of a true class (uncertain ones included).
    pub fn total(&self, truth: Behaviour) -> u32 {
        self.counts[truth.index()].iter().sum::<u32>() + self.uncertain[truth.index()]
    }

    /// Fraction of the traces of a true class labelled correctly (`None` without traces).
    pub fn accuracy(&self, truth: Behaviour) -> Option<f64> {
        let n = self.total(truth);
        (n > 0).then(|| f64::from(self.counts[truth.index()][truth.index()]) / f64::from(n))
    }
}

/// The matrix as text: one row per true class, one column per predicted class, then the
/// class accuracy in percent (`-` without traces).
impl fmt::Display for Confusion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:>14}", "")?;
        for b in Behaviour::ALL {
            write!(f, "{:>13}", b.as_str())?;
        }
        writeln!(f, "{:>13}{:>10}", "uncertain", "accuracy")?;
        for (b, row) in Behaviour::ALL.iter().zip(self.counts) {
            write!(f, "{:>14}", b.as_str())?;
            for c in row {
                write!(f, "{c:>13}")?;
            }
            write!(f, "{:>13}", self.uncertain[b.index()])?;
            match self.accuracy(*b) {
                Some(a) => writeln!(f, "{:>9.1}%", 100.0 * a)?,
                None => writeln!(f, "{:>10}", "-")?,
            }
        }
        Ok(())
    }
}

/// One landmark's scoring over a set of traces.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct LandmarkErrors {
    /// Traces where truth and detection agree to within the tolerance (both absent counts).
    pub within: u32,
    /// Traces scored.
    pub total: u32,
    /// Traces with the landmark in truth but not detected.
    pub missed: u32,
    /// Traces with a detection but no landmark in truth.
    pub spurious: u32,
    /// Traces whose detection lies more than the tolerance before the true landmark (for B:
    /// a false early contact).
    pub early: u32,
    /// Largest |detected − true| index where both exist, samples.
    pub max_error: usize,
    /// Mean |detected − true| index where both exist, samples.
    pub mean_error: f64,
    both: u32,
}

impl LandmarkErrors {
    fn add(&mut self, truth: Option<usize>, found: Option<usize>, tolerance: usize) {
        self.total += 1;
        match (truth, found) {
            (None, None) => self.within += 1,
            (Some(_), None) => self.missed += 1,
            (None, Some(_)) => self.spurious += 1,
            (Some(t), Some(f)) => {
                let e = t.abs_diff(f);
                self.both += 1;
                self.max_error = self.max_error.max(e);
                self.mean_error += (e as f64 - self.mean_error) / f64::from(self.both);
                if e <= tolerance {
                    self.within += 1;
                } else if f < t {
                    self.early += 1;
                }
            }
        }
    }

    /// Fraction of traces within the tolerance.
    pub fn fraction_within(&self) -> f64 {
        if self.total == 0 {
            return 0.0;
        }
        f64::from(self.within) / f64::from(self.total)
    }
}

/// One line per landmark: the fraction within the tolerance, misses, spurious detections and
/// the index errors.
impl fmt::Display for EventErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (name, l) in [
            ("contact B", &self.contact),
            ("shearing E", &self.shearing),
            ("contact loss D", &self.contact_loss),
        ] {
            writeln!(
                f,
                "{name:<15} within {} samples: {:.1}% ({} of {}); missed {}, spurious {}, early {}, max error {}, mean error {:.2} samples",
                self.tolerance,
                100.0 * l.fraction_within(),
                l.within,
                l.total,
                l.missed,
                l.spurious,
                l.early,
                l.max_error,
                l.mean_error
            )?;
        }
        Ok(())
    }
}

/// Landmark errors of B, E and D.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct EventErrors {
    /// Tolerance, samples.
    #[serde(rename = "tolerance_samples")]
    pub tolerance: usize,
    /// Contact B.
    pub contact: LandmarkErrors,
    /// Shearing E.
    pub shearing: LandmarkErrors,
    /// Contact loss D.
    pub contact_loss: LandmarkErrors,
}

impl EventErrors {
    /// Scoring with a tolerance in samples.
    pub fn new(tolerance: usize) -> Self {
        Self {
            tolerance,
            ..Self::default()
        }
    }

    /// Adds one trace.
    pub fn add(&mut self, truth: &TruthEvents, found: &Events) {
        let t = self.tolerance;
        self.contact
            .add(truth.contact, found.contact.map(|l| l.index), t);
        self.shearing
            .add(truth.shearing, found.shearing.map(|l| l.index), t);
        self.contact_loss
            .add(truth.contact_loss, found.contact_loss.map(|l| l.index), t);
    }
}
