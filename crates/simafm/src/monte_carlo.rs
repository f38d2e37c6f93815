//! The Monte Carlo of the whole task (pure: rows and statistics, no files): one
//! [`TrialRow`] per seeded trial ([`MonteCarlo::trial_row`], the trials of
//! [`trial`]) and their [`McSummary`].
//!
//! **Honest statistics.** A trial whose particle is lost (no true final position: picked up,
//! or a fault before the task could run) or that the final image could not locate has a
//! missing (non-finite) error. It counts as a failure everywhere: it is not a success in the
//! success rate, and the error statistics take its error as +∞, so a single lost trial makes
//! the maximum infinite (written as `null` in JSON) and enough of them the 95th percentile
//! and the median. [`McSummary::lost_trials`] and [`McSummary::unlocated_trials`] count them.

use crate::harness::{HarnessError, SimTask, TaskSpec, run_simulated_task_with, trial};
use nanopush_controller::task::Outcome;
use nanopush_imaging::scan::AmplitudeLookup;
use nanopush_physics::params::{Setup, Strategy};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The `outcome` text of a trial that ended in a fault (an instrument or task error).
pub const FAULT: &str = "fault";

/// The columns of `trials.csv`, in [`TrialRow`] field order.
pub const TRIAL_COLUMNS: [&str; 11] = [
    "index",
    "seed",
    "success",
    "outcome",
    "final_error_m",
    "true_final_error_m",
    "retries",
    "push_distance_m",
    "max_normal_force_n",
    "force_tracking_pp_n",
    "instrument_time_s",
];

/// One Monte Carlo trial (a row of `trials.csv`). Missing values (`None`; an empty cell in
/// CSV, `null` in JSON) are those the trial did not produce: a lost particle's errors, a fault's
/// everything, controller I's force tracking.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialRow {
    /// Trial index (0-based).
    pub index: u64,
    /// The task's seed (the third value of [`trial`]).
    pub seed: u64,
    /// The task reported success.
    pub success: bool,
    /// The task's outcome (`report.json` name, e.g. `lost_particle`) or [`FAULT`].
    pub outcome: String,
    /// Particle to target in the final image, m.
    pub final_error_m: Option<f64>,
    /// Particle to target in the simulator's truth (drift removed), m.
    pub true_final_error_m: Option<f64>,
    /// Re-pushes after the first.
    pub retries: u32,
    /// Particle displacement between the first and the final image, m.
    pub push_distance_m: Option<f64>,
    /// Largest normal force, N.
    pub max_normal_force_n: Option<f64>,
    /// Controller II's peak-to-peak force tracking error, N.
    pub force_tracking_pp_n: Option<f64>,
    /// Instrument time of the task, s.
    pub instrument_time_s: Option<f64>,
}

/// `Some(v)` for a finite `v`, `None` for NaN or ±∞.
fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// The `report.json` name of an outcome (snake case, e.g. `lost_particle`).
pub fn outcome_name(o: Outcome) -> String {
    serde_json::to_value(o)
        .ok()
        .and_then(|v| v.as_str().map(str::to_owned))
        .unwrap_or_else(|| format!("{o:?}"))
}

/// The row of trial `index` (task seed `seed`) that ran to its end.
pub fn row_of(index: u64, seed: u64, task: &SimTask) -> TrialRow {
    let r = &task.report;
    TrialRow {
        index,
        seed,
        success: r.success,
        outcome: outcome_name(r.outcome),
        final_error_m: finite(r.final_error_m),
        true_final_error_m: finite(task.true_error_m),
        retries: r.retries,
        push_distance_m: finite(r.push_distance_m),
        max_normal_force_n: finite(r.max_normal_force_n),
        force_tracking_pp_n: r.force_tracking_pp_n.and_then(finite),
        instrument_time_s: finite(r.instrument_time_s),
    }
}

/// The row of trial `index` (task seed `seed`) that ended in a fault (a [`HarnessError`], or a
/// panic of the simulation): outcome [`FAULT`], not a success, every value missing.
pub fn fault_row(index: u64, seed: u64) -> TrialRow {
    TrialRow {
        index,
        seed,
        success: false,
        outcome: FAULT.into(),
        final_error_m: None,
        true_final_error_m: None,
        retries: 0,
        push_distance_m: None,
        max_normal_force_n: None,
        force_tracking_pp_n: None,
        instrument_time_s: None,
    }
}

/// A Monte Carlo of the task `spec` on `setup`: trial `i` is [`trial`]`(setup, spec, seed, i,
/// jitter_m)`; every trial shares one amplitude–distance lookup of the scenario.
pub struct MonteCarlo<'a> {
    setup: &'a Setup,
    spec: TaskSpec,
    seed: u64,
    jitter_m: f64,
    lookup: AmplitudeLookup,
}

impl<'a> MonteCarlo<'a> {
    /// The Monte Carlo seeded with `seed`, layouts translated by at most `jitter_m` m per axis.
    /// Builds the scenario's amplitude–distance lookup (most of a task's cost, done once).
    pub fn new(
        setup: &'a Setup,
        spec: TaskSpec,
        seed: u64,
        jitter_m: f64,
    ) -> Result<MonteCarlo<'a>, HarnessError> {
        let lookup = AmplitudeLookup::from_setup(setup)?;
        Ok(MonteCarlo {
            setup,
            spec,
            seed,
            jitter_m,
            lookup,
        })
    }

    /// The task seed of trial `index`.
    pub fn seed_of(&self, index: u64) -> u64 {
        trial(self.setup, &self.spec, self.seed, index, self.jitter_m).2
    }

    /// Runs trial `index`: its row, and the fault that ended it early, if any (the row is then
    /// [`fault_row`]).
    pub fn trial_row(&self, index: u64) -> (TrialRow, Option<HarnessError>) {
        let (s, t, seed) = trial(self.setup, &self.spec, self.seed, index, self.jitter_m);
        match run_simulated_task_with(&s, &t, seed, Some(&self.lookup)) {
            Ok(task) => (row_of(index, seed, &task), None),
            Err(e) => (fault_row(index, seed), Some(e)),
        }
    }
}

/// The sample quantile of type 7 (Hyndman & Fan 1996; NumPy's and R's default) of ascending
/// `sorted` values: `h = q·(n − 1)`, `Q = x_⌊h⌋ + (h − ⌊h⌋)·(x_⌈h⌉ − x_⌊h⌋)`, for
/// `0 ≤ q ≤ 1`. Values may be +∞ (sorted last): a quantile that reaches them is +∞. NaN for
/// an empty slice.
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    let frac = h - lo as f64;
    if hi == lo || frac == 0.0 {
        sorted[lo]
    } else if sorted[hi] == f64::INFINITY {
        f64::INFINITY
    } else {
        sorted[lo] + (sorted[hi] - sorted[lo]) * frac
    }
}

/// The Monte Carlo summary (`summary.json`). Units in the key names (SI). An error statistic
/// is `None` (`null`) when it is infinite, i.e. reaches a lost or unlocated trial (see the
/// module docs), or when there are no trials.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct McSummary {
    /// Number of trials.
    pub trials: usize,
    /// `height` (controller I) or `force` (controller II).
    pub strategy: String,
    /// Fraction of trials that reported success and whose particle the simulator still has
    /// (a lost or faulted trial is a failure), 0–1.
    pub success_rate: f64,
    /// Trials without a true final error (particle lost, or a fault).
    pub lost_trials: usize,
    /// Trials without a final image error (the final image did not find the particle, or a
    /// fault).
    pub unlocated_trials: usize,
    /// Trials that ended in a fault (outcome [`FAULT`]).
    pub fault_trials: usize,
    /// Median of the final image error, m.
    pub final_error_median_m: Option<f64>,
    /// 95th percentile of the final image error, m.
    pub final_error_p95_m: Option<f64>,
    /// Largest final image error, m.
    pub final_error_max_m: Option<f64>,
    /// Median of the true final error, m.
    pub true_error_median_m: Option<f64>,
    /// 95th percentile of the true final error, m.
    pub true_error_p95_m: Option<f64>,
    /// Largest true final error, m.
    pub true_error_max_m: Option<f64>,
    /// Mean number of re-pushes.
    pub retries_mean: f64,
    /// Most re-pushes of one trial.
    pub retries_max: u32,
    /// Trials with a force tracking value (controller II pushes that reached F_ref).
    pub force_tracking_trials: usize,
    /// Median of controller II's peak-to-peak tracking error over those trials, N.
    pub force_tracking_pp_median_n: Option<f64>,
    /// Its 95th percentile, N.
    pub force_tracking_pp_p95_n: Option<f64>,
    /// Its largest value, N.
    pub force_tracking_pp_max_n: Option<f64>,
    /// Largest normal force over the trials that report one, N.
    pub max_normal_force_n: f64,
    /// Trials per outcome.
    pub outcomes: BTreeMap<String, usize>,
}

/// `strategy`'s name in files: `height` or `force`.
pub fn strategy_name(s: Strategy) -> &'static str {
    match s {
        Strategy::Height => "height",
        Strategy::Force => "force",
    }
}

/// The summary of `rows` (any order). Errors: a missing value is +∞ (module docs); force
/// tracking: over the trials that have it (controller I has none, which is not a failure).
pub fn summarise(rows: &[TrialRow], strategy: Strategy) -> McSummary {
    let errors = |f: &dyn Fn(&TrialRow) -> Option<f64>| {
        let mut v: Vec<f64> = rows.iter().map(|r| f(r).unwrap_or(f64::INFINITY)).collect();
        v.sort_by(f64::total_cmp);
        v
    };
    let err = errors(&|r| r.final_error_m);
    let truth = errors(&|r| r.true_final_error_m);
    let mut pp: Vec<f64> = rows.iter().filter_map(|r| r.force_tracking_pp_n).collect();
    pp.sort_by(f64::total_cmp);
    let mut outcomes = BTreeMap::new();
    for r in rows {
        *outcomes.entry(r.outcome.clone()).or_insert(0) += 1;
    }
    let n = rows.len().max(1) as f64;
    let stat = |sorted: &[f64], q: f64| finite(quantile(sorted, q));
    let count = |f: &dyn Fn(&TrialRow) -> bool| rows.iter().filter(|r| f(r)).count();
    McSummary {
        trials: rows.len(),
        strategy: strategy_name(strategy).to_string(),
        success_rate: count(&|r| r.success && r.true_final_error_m.is_some()) as f64 / n,
        lost_trials: count(&|r| r.true_final_error_m.is_none()),
        unlocated_trials: count(&|r| r.final_error_m.is_none()),
        fault_trials: count(&|r| r.outcome == FAULT),
        final_error_median_m: stat(&err, 0.5),
        final_error_p95_m: stat(&err, 0.95),
        final_error_max_m: stat(&err, 1.0),
        true_error_median_m: stat(&truth, 0.5),
        true_error_p95_m: stat(&truth, 0.95),
        true_error_max_m: stat(&truth, 1.0),
        retries_mean: rows.iter().map(|r| f64::from(r.retries)).sum::<f64>() / n,
        retries_max: rows.iter().map(|r| r.retries).max().unwrap_or(0),
        force_tracking_trials: pp.len(),
        force_tracking_pp_median_n: stat(&pp, 0.5),
        force_tracking_pp_p95_n: stat(&pp, 0.95),
        force_tracking_pp_max_n: stat(&pp, 1.0),
        max_normal_force_n: rows
            .iter()
            .filter_map(|r| r.max_normal_force_n)
            .fold(0.0, f64::max),
        outcomes,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(index: u64, success: bool, error: Option<f64>, truth: Option<f64>) -> TrialRow {
        TrialRow {
            index,
            seed: index,
            success,
            outcome: if success { "success" } else { "lost_particle" }.into(),
            final_error_m: error,
            true_final_error_m: truth,
            retries: index as u32,
            push_distance_m: Some(8e-7),
            max_normal_force_n: Some(4e-8 + index as f64 * 1e-9),
            force_tracking_pp_n: None,
            instrument_time_s: Some(200.0),
        }
    }

    #[test]
    fn quantiles_by_hand() {
        let x = [1.0, 2.0, 4.0, 8.0];
        // h = q·3: q = 0.5 → h = 1.5 → 2 + 0.5·(4 − 2) = 3
        assert_eq!(quantile(&x, 0.5), 3.0);
        // q = 0.95 → h = 2.85 → 4 + 0.85·(8 − 4) = 7.4
        assert!((quantile(&x, 0.95) - 7.4).abs() < 1e-12);
        assert_eq!(quantile(&x, 0.0), 1.0);
        assert_eq!(quantile(&x, 1.0), 8.0);
        // h = 1 exactly: the value itself, also next to +∞
        assert_eq!(quantile(&[1.0, 5.0, f64::INFINITY], 0.5), 5.0);
        assert_eq!(quantile(&[1.0, 5.0, f64::INFINITY], 0.75), f64::INFINITY);
        assert_eq!(quantile(&[3.0], 0.95), 3.0);
        assert!(quantile(&[], 0.5).is_nan());
    }

    #[test]
    fn a_lost_trial_counts_as_a_failure_and_an_infinite_error() {
        let rows = vec![
            row(0, true, Some(4e-9), Some(5e-9)),
            row(1, true, Some(6e-9), Some(7e-9)),
            // lost from the final image and from the substrate
            row(2, false, None, None),
            row(3, true, Some(2e-9), Some(1e-9)),
        ];
        let s = summarise(&rows, Strategy::Height);
        assert_eq!(s.trials, 4);
        assert_eq!(s.success_rate, 0.75);
        assert_eq!(
            (s.lost_trials, s.unlocated_trials, s.fault_trials),
            (1, 1, 0)
        );
        // true errors sorted: 1, 5, 7, ∞ (nm); median h = 1.5 → 6 nm
        assert!((s.true_error_median_m.unwrap() - 6e-9).abs() < 1e-24);
        assert_eq!(s.true_error_p95_m, None, "h = 2.85 reaches the lost trial");
        assert_eq!(s.true_error_max_m, None);
        assert!((s.final_error_median_m.unwrap() - 5e-9).abs() < 1e-24);
        assert_eq!(s.final_error_max_m, None);
        assert_eq!(s.outcomes["lost_particle"], 1);
        assert_eq!(s.retries_max, 3);
        assert_eq!(s.retries_mean, 1.5);
        assert_eq!(s.max_normal_force_n, 4.3e-8);
        assert_eq!(
            (s.force_tracking_trials, s.force_tracking_pp_max_n),
            (0, None)
        );
        let json = serde_json::to_value(&s).unwrap();
        assert!(json["true_error_max_m"].is_null());
        assert_eq!(json["lost_trials"], 1);
    }

    #[test]
    fn a_success_without_a_true_position_is_not_a_success_and_faults_are_counted() {
        let rows = vec![
            row(0, true, Some(4e-9), None),
            fault_row(1, 99),
            row(2, true, Some(6e-9), Some(7e-9)),
        ];
        let s = summarise(&rows, Strategy::Force);
        assert!((s.success_rate - 1.0 / 3.0).abs() < 1e-15);
        assert_eq!(
            (s.lost_trials, s.unlocated_trials, s.fault_trials),
            (2, 1, 1)
        );
        assert_eq!(s.outcomes[FAULT], 1);
        // the fault's unknown force does not hide the others'
        assert_eq!(s.max_normal_force_n, 4.2e-8);
        assert_eq!(s.true_error_median_m, None, "two of three are lost");
    }

    #[test]
    fn without_lost_trials_the_statistics_are_the_finite_quantiles() {
        let rows: Vec<TrialRow> = (0..5)
            .map(|i| row(i, true, Some(i as f64 * 1e-9), Some((10 - i) as f64 * 1e-9)))
            .collect();
        let s = summarise(&rows, Strategy::Height);
        assert_eq!(s.success_rate, 1.0);
        assert_eq!(s.lost_trials, 0);
        // true errors 6..10 nm: median 8, p95 h = 3.8 → 9.8, max 10
        assert!((s.true_error_median_m.unwrap() - 8e-9).abs() < 1e-24);
        assert!((s.true_error_p95_m.unwrap() - 9.8e-9).abs() < 1e-23);
        assert_eq!(s.true_error_max_m, Some(10e-9));
    }
}
