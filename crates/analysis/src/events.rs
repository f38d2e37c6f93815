//! The landmarks of a constant-height force trace (MODEL.md §8.1, §11.1): contact point B,
//! shearing point E and contact-loss point D, detected sample by sample.
//!
//! Input: one sample per control interval, the measured force F_meas (N, positive when the tip
//! is pushed away from the substrate) and the stage position along the push (m). Samples are
//! taken at a uniform rate at constant push speed, so force increments per sample are slopes
//! against stage travel.
//!
//! Rules (every threshold is a significance test against the force noise σ_F of the free
//! part of the trace, MODEL.md §11.3):
//! - **Baseline and noise.** Mean F₀ of the samples before B (Welford) and σ_F from their first
//!   differences (robust to drift: 1.4826·median|ΔF|/√2 over the first [`WARMUP`] differences,
//!   then √(mean ΔF²/2) over the differences within 5·√2·σ_F), each sample joining one sample
//!   late so that the sample just before B (a snap-in) stays out.
//! - **B, contact** [seed definition, MODEL.md §11.1, made a significance test]: no test during
//!   the first [`WARMUP`] samples; then the first sample k with
//!   F_k − F₀ > max(F_th, 5·σ_F·(1 + 10/ν)·√(1 + 1/n)) ([`OnlineDetector::contact_threshold`]),
//!   back-dated to the onset of the rise: the latest onset j whose ramp
//!   F − F₀ = a·(i − j + 1) fits the last 13 samples (after the last one below F₀ − 3σ_F)
//!   within 4σ_F² of the best residual sum of squares. A snap-in (the tip rests on the
//!   particle in tension before the rise) is the contact only when significant: the run of
//!   consecutive samples below F₀ − σ_F that ends one or two samples before the onset is the
//!   contact when its mean lies below F₀ − 4.5·σ_F/√n (n its length; a one-sided shift test),
//!   and B is its first sample. A tensile excursion alone is no contact. Latency: k − B
//!   samples (≤ 13).
//! - **E, shearing**: the end of the stick rise. A candidate k ≥ B with F_k − F₀ > F_th is E when
//!   it was reached at the stick slope and the next increment falls well below it (k = B too,
//!   when the force jumped to B in one sample):
//!   F_k − F_{k−1} ≥ ½·s and F_{k+1} − F_k < ¼·s, with s = (F_k − F_B)/(k − B) the mean rise
//!   per sample since B, and the rise over the last min(11, k − B) samples still at ≥ ½·s. In sliding and stick–slip this is the seed's "first peak after B"; in
//!   rolling it is the knee where the rise meets the rolling plateau; a tip that climbs over the
//!   particle without shearing it bends the rise over gradually (the slope falls by far less
//!   than ¼·s per sample), so no E is reported. A candidate is confirmed only when the force
//!   stays below F_k + max(5σ_F, s) for the next W = 12 samples: a stage that
//!   advances in steps (the seed's 10 nm resolution at 1 nm per sample) pauses the stick rise
//!   between steps, and the rise then resumes above the candidate. The stage must also have
//!   advanced by at least half its mean pace since the first sample over those W samples (a
//!   force that flattens because the stage stopped at the end of its travel is not a shear).
//!   If a sample inside the window, before any drop below F_k − max(5σ_F, s), exceeds F_k by
//!   more than 3σ_F, the highest one is E (the tip may slip a little before the substrate
//!   shears). Latency: ≤ W samples after E's
//!   candidate. [choice: replaces the
//!   3-sample moving-average peak test of §8.1, which misses the plateau knee of rolling]
//! - **D, contact loss** [MODEL.md §8.1]: the first sample after E (after B when there is no E)
//!   from which |F − F₀| ≤ F_zero holds for N_loss samples in a row,
//!   F_zero = max(F_th/2, 3σ_F). Isolated zero samples (rolling) are ignored. Latency:
//!   N_loss − 1 samples.

use serde::Serialize;
use std::fmt;

/// Samples at the start that are always baseline (no contact test before the noise is known).
pub const WARMUP: usize = 8;
/// Contact: the force must stand this many σ_F above the baseline (one-sided; a false alarm
/// probability of 3·10⁻⁷ per sample of white Gaussian noise).
const CONTACT_SIGMAS: f64 = 5.0;
/// Contact onset: of the ramp onsets whose residual sum of squares lies within this many σ_F²
/// of the best fit, the latest is B.
const ONSET_SSE_SIGMAS: f64 = 4.0;
/// Noise estimate: a first difference larger than this many of its σ (√2·σ_F) is an outlier
/// and is left out.
const OUTLIER_SIGMAS: f64 = 5.0;
/// Snap-in test: a run before B whose mean lies this many standard errors below the baseline.
const SNAP_SIGMAS: f64 = 4.5;
/// Samples looked back for the snap-in run (the largest latency of B).
pub const HISTORY: usize = 13;
/// E: the increment into the candidate is at least this fraction of the mean stick slope.
const RISE_IN: f64 = 0.5;
/// E: the increment out of the candidate is below this fraction of the mean stick slope.
const RISE_OUT: f64 = 0.25;
/// E: samples a candidate must hold before it is confirmed.
pub const CONFIRM_SAMPLES: usize = 12;
/// E: the force may not rise above the candidate by more than this many σ_F ...
const CONFIRM_SIGMAS: f64 = 5.0;
/// ... or this many mean stick slopes s (one sample of a resumed rise).
const CONFIRM_SLOPES: f64 = 1.0;
/// E: a higher force inside the confirmation window by more than this many σ_F is the peak.
const PEAK_SIGMAS: f64 = 3.0;
/// D: F_zero is at least this many σ_F.
const ZERO_SIGMAS: f64 = 3.0;

/// Parameters of the landmark detector.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DetectorParams {
    /// Contact threshold F_th above the baseline, N (MODEL.md §12.1: 3 nN).
    pub contact_threshold: f64,
    /// Samples in a row near zero force that make a contact loss, N_loss (MODEL.md §12.1: 5).
    pub loss_samples: u32,
}

/// A detector parameter outside its allowed range.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamError {
    /// Parameter name.
    pub name: &'static str,
    /// The value given.
    pub value: f64,
    /// What is allowed.
    pub allowed: &'static str,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "analysis parameter `{}` = {:e}: out of range; allowed: {}",
            self.name, self.value, self.allowed
        )
    }
}

impl std::error::Error for ParamError {}

impl DetectorParams {
    /// Checked parameters: F_th finite and > 0 (N), N_loss in 1..=1000.
    pub fn new(contact_threshold: f64, loss_samples: u32) -> Result<Self, ParamError> {
        if !(contact_threshold.is_finite() && contact_threshold > 0.0) {
            return Err(ParamError {
                name: "contact_threshold",
                value: contact_threshold,
                allowed: "a finite force > 0 N",
            });
        }
        if !(1..=1000).contains(&loss_samples) {
            return Err(ParamError {
                name: "loss_samples",
                value: f64::from(loss_samples),
                allowed: "an integer in 1..=1000",
            });
        }
        Ok(Self {
            contact_threshold,
            loss_samples,
        })
    }

    /// The zero-force band F_zero = max(F_th/2, 3σ_F), N.
    pub fn zero_band(&self, sigma: f64) -> f64 {
        (0.5 * self.contact_threshold).max(ZERO_SIGMAS * sigma)
    }
}

/// Which landmark.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// Contact point B.
    Contact,
    /// Shearing point E.
    Shearing,
    /// Contact-loss point D.
    ContactLoss,
}

/// A landmark as found online.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Detection {
    /// Which landmark.
    pub kind: EventKind,
    /// 0-based index of the landmark sample.
    pub index: usize,
    /// Stage position at the landmark, m.
    pub position_m: f64,
    /// Measured force at the landmark, N.
    pub force_n: f64,
    /// Samples between the landmark and the sample whose arrival revealed it.
    pub latency_samples: usize,
}

/// A landmark of a whole trace.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Landmark {
    /// 0-based sample index.
    pub index: usize,
    /// Stage position, m.
    pub position_m: f64,
    /// Measured force, N.
    pub force_n: f64,
}

impl From<Detection> for Landmark {
    fn from(d: Detection) -> Self {
        Self {
            index: d.index,
            position_m: d.position_m,
            force_n: d.force_n,
        }
    }
}

/// The landmarks of a whole trace and the baseline they were measured against.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Events {
    /// Contact point B.
    pub contact: Option<Landmark>,
    /// Shearing point E.
    pub shearing: Option<Landmark>,
    /// Contact-loss point D.
    pub contact_loss: Option<Landmark>,
    /// Baseline force F₀ before contact, N.
    pub baseline_n: f64,
    /// Force noise σ_F of the baseline, N.
    pub noise_sigma_n: f64,
}

/// Where the detector is in the push.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Before B.
    Free,
    /// After B, before E.
    Stick,
    /// After E.
    Moving,
    /// After D.
    Lost,
}

/// One sample kept for the look-back of the rules.
#[derive(Debug, Clone, Copy, Default)]
struct Past {
    position: f64,
    force: f64,
}

/// Sample-by-sample landmark detector: fixed size, no allocation, O(1) per sample.
///
/// `push` returns a [`Detection`] when a sample reveals a landmark (B with latency ≤ 13, E
/// with latency [`CONFIRM_SAMPLES`], D with latency N_loss − 1 samples); at most one per
/// sample.
#[derive(Debug, Clone)]
pub struct OnlineDetector {
    params: DetectorParams,
    next_index: usize,
    phase: Phase,
    // baseline (Welford)
    base_n: u64,
    base_mean: f64,
    // noise: first differences of the free samples (the first WARMUP kept for a median start)
    diff_n: u64,
    diff_sq: f64,
    warm: [f64; WARMUP],
    warm_done: bool,
    // the last two samples (k−1, k−2 relative to the one being pushed)
    prev: Past,
    prev2: Past,
    contact: Option<Detection>,
    shearing: Option<Detection>,
    loss: Option<Detection>,
    zero_run: usize,
    zero_start: Option<(usize, Past)>,
    candidate: Option<Detection>,
    first_position: f64,
    pending_base: Option<f64>,
    best: Option<Detection>,
    searching: bool,
    history: [Past; HISTORY],
}

impl OnlineDetector {
    /// A detector at the start of a trace.
    pub fn new(params: DetectorParams) -> Self {
        Self {
            params,
            next_index: 0,
            phase: Phase::Free,
            base_n: 0,
            base_mean: 0.0,
            diff_n: 0,
            diff_sq: 0.0,
            warm: [0.0; WARMUP],
            warm_done: false,
            prev: Past::default(),
            prev2: Past::default(),
            contact: None,
            shearing: None,
            loss: None,
            zero_run: 0,
            zero_start: None,
            candidate: None,
            first_position: 0.0,
            pending_base: None,
            best: None,
            searching: false,
            history: [Past::default(); HISTORY],
        }
    }

    /// The parameters.
    pub fn params(&self) -> &DetectorParams {
        &self.params
    }

    /// Baseline force F₀, N.
    pub fn baseline(&self) -> f64 {
        self.base_mean
    }

    /// Baseline noise σ_F, N, from the first differences of the free samples (robust: so a
    /// drifting or tilted baseline does not inflate it): during the first [`WARMUP`]
    /// differences 1.4826·median|ΔF|/√2, then √(mean ΔF²/2) over the differences within
    /// 5·√2·σ_F of zero. 0 before the first difference.
    pub fn noise_sigma(&self) -> f64 {
        let n = self.diff_n as usize;
        if n == 0 {
            0.0
        } else if !self.warm_done {
            let mut d = [0.0; WARMUP];
            d[..n].copy_from_slice(&self.warm[..n]);
            let d = &mut d[..n];
            d.sort_by(f64::total_cmp);
            let median = if n % 2 == 1 {
                d[n / 2]
            } else {
                0.5 * (d[n / 2 - 1] + d[n / 2])
            };
            1.4826 * median / std::f64::consts::SQRT_2
        } else {
            (self.diff_sq / (2.0 * n as f64)).sqrt()
        }
    }

    /// The contact threshold: max(F_th, 5·σ_F·(1 + 10/ν)·√(1 + 1/n)), N, with n the baseline
    /// samples (the baseline's own uncertainty widens it) and ν the noise estimate's
    /// differences: (1 + 10/ν) follows the tail of Student's t at this false-alarm level
    /// (×2.25 at ν = 8, ×1.33 at 30, ×1.1 at 100), for a σ_F estimated from few samples.
    pub fn contact_threshold(&self) -> f64 {
        let n = self.base_n.max(1) as f64;
        let nu = self.diff_n.max(1) as f64;
        self.params
            .contact_threshold
            .max(CONTACT_SIGMAS * self.noise_sigma() * (1.0 + 10.0 / nu) * (1.0 + 1.0 / n).sqrt())
    }

    fn add_difference(&mut self, d: f64) {
        let n = self.diff_n as usize;
        if !self.warm_done && n < WARMUP {
            self.warm[n] = d.abs();
            self.diff_n += 1;
            return;
        }
        let sigma = self.noise_sigma();
        let limit = OUTLIER_SIGMAS * std::f64::consts::SQRT_2 * sigma;
        if !self.warm_done {
            // the warm-up differences join the mean square once the median has screened them
            self.warm_done = true;
            let kept = self.warm.iter().filter(|v| **v <= limit);
            self.diff_sq = kept.clone().map(|v| v * v).sum();
            self.diff_n = kept.count() as u64;
        }
        if sigma == 0.0 || d.abs() <= limit {
            self.diff_sq += d * d;
            self.diff_n += 1;
        }
    }

    /// Where the push is.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Samples pushed so far.
    pub fn samples(&self) -> usize {
        self.next_index
    }

    /// Contact point B, once found.
    pub fn contact(&self) -> Option<Detection> {
        self.contact
    }

    /// Shearing point E, once found.
    pub fn shearing(&self) -> Option<Detection> {
        self.shearing
    }

    /// Contact-loss point D, once found.
    pub fn contact_loss(&self) -> Option<Detection> {
        self.loss
    }

    /// Mean stick slope from B to E, N per sample (`None` before E).
    pub fn stick_slope(&self) -> Option<f64> {
        let (b, e) = (self.contact?, self.shearing?);
        Some((e.force_n - b.force_n) / (e.index - b.index).max(1) as f64)
    }

    /// Feeds one sample: the stage position along the push, m, and the measured force, N.
    pub fn push(&mut self, position_m: f64, force_n: f64) -> Option<Detection> {
        let k = self.next_index;
        self.next_index += 1;
        let now = Past {
            position: position_m,
            force: force_n,
        };
        if k == 0 {
            self.first_position = position_m;
        }
        if self.phase != Phase::Free {
            self.history[k % HISTORY] = now;
        }
        let found = match self.phase {
            Phase::Free => self.free(k, now),
            Phase::Stick => self.stick(k, now).or_else(|| {
                let d = self.loss_test(k, now);
                if d.is_some() {
                    self.candidate = None;
                }
                d
            }),
            Phase::Moving => self.loss_test(k, now),
            Phase::Lost => None,
        };
        self.prev2 = self.prev;
        self.prev = now;
        found
    }

    fn free(&mut self, k: usize, now: Past) -> Option<Detection> {
        let ready = k >= WARMUP;
        if ready && now.force - self.base_mean > self.contact_threshold() {
            let onset = self.ramp_onset(k, now);
            let (index, at) = self.snap_in_start(onset.0, k).unwrap_or(onset);
            let d = Detection {
                kind: EventKind::Contact,
                index,
                position_m: at.position,
                force_n: at.force,
                latency_samples: k - index,
            };
            self.contact = Some(d);
            self.phase = Phase::Stick;
            return Some(d);
        }
        self.history[k % HISTORY] = now;
        // a sample joins the baseline and the noise estimate one sample late, so a snap-in
        // just before B stays out
        if let Some(f) = self.pending_base.replace(now.force) {
            if self.base_n > 0 {
                self.add_difference(f - self.prev2.force);
            }
            self.base_n += 1;
            let delta = f - self.base_mean;
            self.base_mean += delta / self.base_n as f64;
        }
        None
    }

    /// The start of the rise that crossed the contact threshold at sample k: the onset j of the
    /// ramp F − F₀ = a·(i − j + 1) (zero before j) that fits the last [`HISTORY`] samples best
    /// in least squares; of the onsets whose residual sum of squares lies within 4·σ_F² of the
    /// best, the latest (an onset the noise cannot place is not moved earlier).
    fn ramp_onset(&self, k: usize, now: Past) -> (usize, Past) {
        let first = k
            .saturating_sub(HISTORY - 1)
            .max(k.saturating_sub(self.base_n as usize));
        let d = |i: usize| {
            let f = if i == k {
                now.force
            } else {
                self.history[i % HISTORY].force
            };
            f - self.base_mean
        };
        // the ramp starts after the last clearly tensile sample (a snap-in dip is not fitted
        // as part of the rise; the snap-in test looks at it)
        let sigma = self.noise_sigma();
        let first = (first..k)
            .rev()
            .find(|&i| d(i) < -3.0 * sigma.max(1e-3 * self.params.contact_threshold))
            .map_or(first, |i| i + 1);
        let sse = |j: usize| {
            let (mut num, mut den, mut before) = (0.0, 0.0, 0.0);
            for i in first..=k {
                if i < j {
                    before += d(i) * d(i);
                } else {
                    let x = (i + 1 - j) as f64;
                    num += d(i) * x;
                    den += x * x;
                }
            }
            let a = num / den;
            let after: f64 = (j..=k)
                .map(|i| {
                    let r = d(i) - a * (i + 1 - j) as f64;
                    r * r
                })
                .sum();
            before + after
        };
        let fits: [f64; HISTORY] = std::array::from_fn(|m| {
            let j = first + m;
            if j <= k { sse(j) } else { f64::INFINITY }
        });
        let best = fits.iter().copied().fold(f64::INFINITY, f64::min);
        let j = (first..=k)
            .rev()
            .find(|&j| fits[j - first] <= best + ONSET_SSE_SIGMAS * sigma * sigma)
            .unwrap_or(k);
        let at = if j == k {
            now
        } else {
            self.history[j % HISTORY]
        };
        (j, at)
    }

    /// The earliest j in the last [`HISTORY`] samples before `onset` (the ring holds the samples
    /// before k) from which the mean force sits below the baseline by more than
    /// 3.5·σ_F/√(onset − j), starting with a sample below F₀ − σ_F: an adhesive contact that
    /// rests in tension before the rise (a stage that pauses between steps). `None` without
    /// such a run.
    fn snap_in_start(&self, onset: usize, k: usize) -> Option<(usize, Past)> {
        let sigma = self.noise_sigma().max(1e-3 * self.params.contact_threshold);
        let earliest = k
            .saturating_sub(HISTORY)
            .max(k.saturating_sub(self.base_n as usize + 1));
        let tensile = |j: usize| self.history[j % HISTORY].force - self.base_mean < -sigma;
        // the run may end one sample before onset − 1 (the sample where the stage starts to
        // press)
        let end = (earliest..onset).rev().take(2).find(|&j| tensile(j))?;
        let mut start = end;
        while start > earliest && tensile(start - 1) {
            start -= 1;
        }
        let len = (end + 1 - start) as f64;
        let mean = (start..=end)
            .map(|j| self.history[j % HISTORY].force - self.base_mean)
            .sum::<f64>()
            / len;
        (mean < -SNAP_SIGMAS * sigma / len.sqrt()).then(|| (start, self.history[start % HISTORY]))
    }

    /// E test: confirms or discards a pending candidate, else tests the previous sample k − 1
    /// as a candidate now that sample k is known.
    fn stick(&mut self, k: usize, now: Past) -> Option<Detection> {
        let b = self.contact?;
        if let Some(c) = self.candidate {
            let slope = (c.force_n - b.force_n) / (c.index - b.index) as f64;
            let margin = (CONFIRM_SIGMAS * self.noise_sigma()).max(CONFIRM_SLOPES * slope);
            if now.force > c.force_n + margin {
                self.candidate = None;
            } else if k - c.index >= CONFIRM_SAMPLES {
                let c = self
                    .best
                    .filter(|p| p.force_n > c.force_n + PEAK_SIGMAS * self.noise_sigma())
                    .unwrap_or(c);
                // the stage must have kept advancing (at least half its mean pace since B)
                let pace = (c.position_m - self.first_position) / c.index.max(1) as f64;
                let advance = now.position - c.position_m;
                if advance < 0.5 * pace * (k - c.index) as f64 {
                    self.candidate = None;
                    return None;
                }
                let d = Detection {
                    latency_samples: k - c.index,
                    ..c
                };
                self.candidate = None;
                self.shearing = Some(d);
                self.phase = Phase::Moving;
                self.zero_run = 0;
                self.zero_start = None;
                return Some(d);
            } else {
                // the peak search ends at the first drop by the margin (a slip)
                if now.force < c.force_n - margin {
                    self.searching = false;
                }
                if self.searching && self.best.is_none_or(|p| now.force > p.force_n) {
                    self.best = Some(Detection {
                        index: k,
                        position_m: now.position,
                        force_n: now.force,
                        ..c
                    });
                }
                return None;
            }
        }
        let candidate = k.checked_sub(1)?;
        if candidate < b.index || candidate < 1 {
            return None;
        }
        let (c, before) = (self.prev, self.prev2);
        if c.force - self.base_mean <= self.params.contact_threshold {
            return None;
        }
        // B itself is a candidate when the force jumped there in one sample (a particle that
        // starts rolling at first touch)
        let slope = if candidate == b.index {
            c.force - before.force
        } else {
            (c.force - b.force_n) / (candidate - b.index) as f64
        };
        if slope.is_nan() || slope <= 0.0 {
            return None;
        }
        let rise_in = c.force - before.force;
        let rise_out = now.force - c.force;
        // the rise must still run at half the mean stick slope over the last W samples
        let back = (candidate - b.index).min(HISTORY - 2);
        let local = if back == 0 {
            slope
        } else {
            (c.force - self.history[(candidate - back) % HISTORY].force) / back as f64
        };
        if rise_in >= RISE_IN * slope && rise_out < RISE_OUT * slope && local >= RISE_IN * slope {
            self.best = None;
            self.searching = true;
            self.candidate = Some(Detection {
                kind: EventKind::Shearing,
                index: candidate,
                position_m: c.position,
                force_n: c.force,
                latency_samples: 1,
            });
        }
        None
    }

    fn loss_test(&mut self, k: usize, now: Past) -> Option<Detection> {
        let band = self.params.zero_band(self.noise_sigma());
        if (now.force - self.base_mean).abs() > band {
            self.zero_run = 0;
            self.zero_start = None;
            return None;
        }
        if self.zero_run == 0 {
            self.zero_start = Some((k, now));
        }
        self.zero_run += 1;
        if self.zero_run < self.params.loss_samples as usize {
            return None;
        }
        let (index, at) = self.zero_start?;
        let d = Detection {
            kind: EventKind::ContactLoss,
            index,
            position_m: at.position,
            force_n: at.force,
            latency_samples: k - index,
        };
        self.loss = Some(d);
        self.phase = Phase::Lost;
        Some(d)
    }

    /// The landmarks found so far, as for a whole trace.
    pub fn events(&self) -> Events {
        Events {
            contact: self.contact.map(Landmark::from),
            shearing: self.shearing.map(Landmark::from),
            contact_loss: self.loss.map(Landmark::from),
            baseline_n: self.base_mean,
            noise_sigma_n: self.noise_sigma(),
        }
    }
}

/// Offline detection over a whole trace: the online detector run over every sample, so both
/// give the same landmarks. `positions_m` and `forces_n` are paired sample by sample (the
/// shorter length is used).
pub fn detect_events(positions_m: &[f64], forces_n: &[f64], params: DetectorParams) -> Events {
    let mut detector = OnlineDetector::new(params);
    for (&y, &f) in positions_m.iter().zip(forces_n) {
        detector.push(y, f);
    }
    detector.events()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> DetectorParams {
        DetectorParams::new(3e-9, 5).unwrap()
    }

    /// A piecewise-linear spring-block trace: flat zero, a stick rise of 8 nN per sample from
    /// index 20, shear at 40 nN, a flat sliding plateau at 38 nN, loss to zero at index 60.
    fn spring_block() -> (Vec<f64>, Vec<f64>) {
        let y: Vec<f64> = (0..80).map(|i| i as f64 * 1e-9).collect();
        let f: Vec<f64> = (0..80)
            .map(|i| match i {
                0..20 => 0.0,
                20..25 => 8e-9 * (i - 20 + 1) as f64,
                25..60 => 38e-9,
                _ => 0.0,
            })
            .collect();
        (y, f)
    }

    /// The landmarks of a noise-free spring block sit exactly where the trace was built: B at
    /// the first sample above F_th (index 20 carries 8 nN), E at the top of the rise (index 24,
    /// 40 nN), D at the first zero sample (index 60).
    #[test]
    fn spring_block_landmarks_are_exact() {
        let (y, f) = spring_block();
        let e = detect_events(&y, &f, params());
        assert_eq!(e.contact.unwrap().index, 20);
        assert_eq!(e.shearing.unwrap().index, 24);
        assert_eq!(e.contact_loss.unwrap().index, 60);
        assert!((e.contact_loss.unwrap().position_m - 60e-9).abs() < 1e-18);
    }

    /// The latencies are 0 (B), W = 12 (E) and N_loss − 1 (D) samples.
    #[test]
    fn online_latencies_are_bounded() {
        let (y, f) = spring_block();
        let mut det = OnlineDetector::new(params());
        let found: Vec<(usize, Detection)> = y
            .iter()
            .zip(&f)
            .enumerate()
            .filter_map(|(k, (&y, &f))| det.push(y, f).map(|d| (k, d)))
            .collect();
        assert_eq!(found.len(), 3);
        assert_eq!((found[0].0, found[0].1.latency_samples), (20, 0));
        assert_eq!((found[1].0, found[1].1.latency_samples), (36, 12));
        assert_eq!((found[2].0, found[2].1.latency_samples), (64, 4));
    }

    /// An adhesive snap-in sample below the baseline just before the rise is the contact.
    #[test]
    fn snap_in_sample_is_the_contact() {
        let (y, mut f) = spring_block();
        f[19] = -2e-9;
        let e = detect_events(&y, &f, params());
        assert_eq!(e.contact.unwrap().index, 19);
    }

    /// Four isolated zero samples in the plateau are not a loss (N_loss = 5); five are.
    #[test]
    fn isolated_zeros_are_ignored() {
        let (y, mut f) = spring_block();
        for v in &mut f[30..34] {
            *v = 0.0;
        }
        assert_eq!(
            detect_events(&y, &f, params()).contact_loss.unwrap().index,
            60
        );
        f[34] = 0.0;
        assert_eq!(
            detect_events(&y, &f, params()).contact_loss.unwrap().index,
            30
        );
    }

    /// A rise that bends over gradually (a tip climbing over a particle that never shears:
    /// F = A·sin(πu), increments falling by ~1 % of the rise per sample) has no shearing point,
    /// and the return to zero is the loss.
    #[test]
    fn gradual_hump_has_no_shearing_point() {
        let n = 300;
        let y: Vec<f64> = (0..n).map(|i| i as f64 * 1e-9).collect();
        let f: Vec<f64> = (0..n)
            .map(|i| {
                if (10..210).contains(&i) {
                    let u = (i - 9) as f64 / 200.0;
                    400e-9 * (std::f64::consts::PI * u).sin()
                } else {
                    0.0
                }
            })
            .collect();
        let e = detect_events(&y, &f, params());
        assert_eq!(e.contact.unwrap().index, 10);
        assert!(e.shearing.is_none(), "{:?}", e.shearing);
        let d = e.contact_loss.unwrap().index;
        assert!((208..=210).contains(&d), "{d}");
    }

    /// White Gaussian noise from a fixed Pcg64 stream.
    fn noise(seed: u64, n: usize, sigma: f64) -> Vec<f64> {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        let normal = Normal::new(0.0, sigma).unwrap();
        (0..n).map(|_| normal.sample(&mut rng)).collect()
    }

    /// σ_F from the first differences is robust: a baseline that drifts by 20 nN over the
    /// free part and carries two 30 nN spikes still gives σ_F within 10 % of the true 1 nN
    /// (a plain standard deviation of the values would be ~6 nN).
    #[test]
    fn noise_estimate_ignores_drift_and_spikes() {
        let n = 400;
        let mut f = noise(3, n, 1e-9);
        for (k, v) in f.iter_mut().enumerate() {
            *v += 20e-9 * k as f64 / n as f64;
        }
        f[100] += 30e-9;
        f[250] -= 30e-9;
        let mut det = OnlineDetector::new(DetectorParams::new(1e6, 5).unwrap());
        for (k, &v) in f.iter().enumerate() {
            det.push(k as f64 * 1e-9, v);
        }
        let sigma = det.noise_sigma();
        assert!((sigma - 1e-9).abs() < 0.1e-9, "{sigma:e}");
    }

    /// With 1.5 nN of white noise (F_th = 3 nN is only 2σ_F) no free sample of 200 traces of
    /// 300 samples makes a contact, and a −3 nN excursion is no snap-in; a ramp of 1 nN per
    /// sample from index 300 is found never more than 2 samples early, and within 2 samples in
    /// ≥ 75 % of the traces.
    #[test]
    fn noise_excursions_are_not_contacts() {
        let sigma = 1.5e-9;
        let (mut late, mut spurious) = (0, 0);
        for seed in 0..200 {
            let mut f = noise(seed, 400, sigma);
            f[150] -= 3e-9;
            for (k, v) in f.iter_mut().enumerate().skip(300) {
                *v += 1e-9 * (k - 299) as f64;
            }
            let y: Vec<f64> = (0..400).map(|k| k as f64 * 1e-9).collect();
            let e = detect_events(&y, &f, params());
            let b = e.contact.expect("the ramp is a contact").index;
            assert!(
                b >= 298,
                "seed {seed}: contact at {b}, the ramp starts at 300"
            );
            if b < 300 {
                spurious += 1;
            }
            if b > 302 {
                late += 1;
            }
        }
        // (the onset of a 1 nN-per-sample ramp in 1.5 nN of noise is uncertain by about a
        // sample; measured: 3 of 200 one or two samples early)
        assert!(spurious <= 6, "{spurious} of 200 one or two samples early");
        // (the onset fit prefers the later of equally good onsets; measured: 32 of 200)
        assert!(late <= 50, "{late} of 200 more than 2 samples late");
    }

    /// A snap-in is the contact only when it is significant: three samples 10 nN below the
    /// baseline before the rise are (σ_F = 1 nN), one sample 2 nN below is not.
    #[test]
    fn only_a_significant_snap_in_is_the_contact() {
        let y: Vec<f64> = (0..200).map(|k| k as f64 * 1e-9).collect();
        let base = noise(11, 200, 1e-9);
        let rise = |f: &mut Vec<f64>| {
            for (k, v) in f.iter_mut().enumerate().skip(100) {
                *v += 5e-9 * (k - 99) as f64;
            }
        };
        let mut f = base.clone();
        for v in &mut f[97..100] {
            *v -= 10e-9;
        }
        rise(&mut f);
        assert_eq!(detect_events(&y, &f, params()).contact.unwrap().index, 97);
        let mut f = base;
        f[99] -= 2e-9;
        rise(&mut f);
        let b = detect_events(&y, &f, params()).contact.unwrap().index;
        assert!((99..=101).contains(&b), "{b}");
    }

    #[test]
    fn bad_parameters_are_named() {
        let e = DetectorParams::new(-1.0, 5).unwrap_err();
        assert!(e.to_string().contains("contact_threshold"));
        let e = DetectorParams::new(3e-9, 0).unwrap_err();
        assert!(e.to_string().contains("loss_samples"));
    }
}
