//! Per-controller summaries of a study (the paper's Table 1 columns),
//! accumulated in O(1) memory as rows arrive ([`SummaryBuilder`]).
//!
//! **Rule.** Rows are fed in study order (trial index, then controller
//! order) — a streamed study, a collected [`Study`] and a merge of shards
//! all feed the same sequence, so their summaries are bit-identical
//! whatever the thread count or shard split. Per statistic: the mean is
//! Neumaier's compensated sum over the values in that order divided by the
//! count (bit-identical to [`pnf_core::stats::Summary`]); the sample
//! standard deviation is Welford's running `M2` (it may differ from the
//! two-pass value in the last bits); min and max propagate NaN.

use std::collections::BTreeMap;

use pnf_core::stats::clopper_pearson;
use serde::{Deserialize, Serialize};

use super::{ControllerLevel, Study, TrialRow, TrialsError};
use crate::scenario::ControllerKind;

/// Streaming moments of one statistic: count, compensated sum, Welford's
/// mean and `M2`, extremes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Moments {
    count: usize,
    sum: f64,
    compensation: f64,
    welford_mean: f64,
    m2: f64,
    min: f64,
    max: f64,
}

impl Moments {
    /// Adds one value.
    pub fn add(&mut self, x: f64) {
        self.count += 1;
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.compensation += (self.sum - t) + x;
        } else {
            self.compensation += (x - t) + self.sum;
        }
        self.sum = t;
        let delta = x - self.welford_mean;
        self.welford_mean += delta / self.count as f64;
        self.m2 += delta * (x - self.welford_mean);
        if self.count == 1 {
            self.min = x;
            self.max = x;
        } else {
            if x.is_nan() || (!self.min.is_nan() && x < self.min) {
                self.min = x;
            }
            if x.is_nan() || (!self.max.is_nan() && x > self.max) {
                self.max = x;
            }
        }
    }

    /// The statistics so far (`None` before the first value).
    pub fn stats(&self) -> Option<Stats> {
        (self.count > 0).then(|| Stats {
            count: self.count,
            mean: (self.sum + self.compensation) / self.count as f64,
            std: (self.count >= 2).then(|| {
                let variance = self.m2 / (self.count - 1) as f64;
                // Clamp rounding below zero; NaN stays NaN.
                if variance < 0.0 { 0.0 } else { variance }.sqrt()
            }),
            min: self.min,
            max: self.max,
        })
    }
}

/// Mean, standard deviation and extremes of a statistic, JSON-friendly.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// Values summarised.
    pub count: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (`None` for one value).
    pub std: Option<f64>,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

impl Stats {
    /// The statistics of `values` (`None` if empty).
    pub fn of(values: &[f64]) -> Option<Stats> {
        let mut moments = Moments::default();
        for &x in values {
            moments.add(x);
        }
        moments.stats()
    }
}

/// One controller's results over a study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerSummary {
    /// The controller.
    pub controller: ControllerKind,
    /// Runs summarised.
    pub trials: u64,
    /// Runs that reached the target.
    pub reached: u64,
    /// `reached / trials`.
    pub reached_rate: f64,
    /// Runs with at least one real contact (failures).
    pub failures: u64,
    /// `failures / trials`.
    pub failure_rate: f64,
    /// 95 % Clopper–Pearson interval of the failure rate, lower end.
    pub failure_ci_lower: f64,
    /// 95 % Clopper–Pearson interval of the failure rate, upper end.
    pub failure_ci_upper: f64,
    /// Runs whose true start already overlapped an obstacle (counted in
    /// `failures` too: a floor under every controller's failure rate).
    #[serde(default)]
    pub start_overlaps: u64,
    /// Runs that left the world.
    #[serde(default)]
    pub left_world: u64,
    /// The predicted path risk of the controller's plan, made before the
    /// trials ([`crate::risk`]; `None` if it could not be made).
    #[serde(default)]
    pub predicted_path_risk: Option<f64>,
    /// Contact episodes per run.
    pub contacts_per_trial: f64,
    /// True path length over all runs.
    pub path_length: Option<Stats>,
    /// Time to goal over the runs that reached it.
    pub time_to_goal: Option<Stats>,
    /// Smallest true clearance per run (runs with obstacles).
    pub min_clearance: Option<Stats>,
    /// Largest believed per-instant collision probability per run.
    pub max_collision_probability: Option<Stats>,
    /// How the runs ended (`reached`, `timeout`, …) with counts.
    pub terminations: BTreeMap<String, u64>,
}

impl ControllerSummary {
    /// The summary of `rows` (all of one controller; at least one).
    pub fn of(controller: ControllerKind, rows: &[&TrialRow]) -> Result<Self, TrialsError> {
        let mut accumulator = ControllerAccumulator::default();
        for row in rows {
            accumulator.add(row);
        }
        accumulator.finish(controller)
    }
}

/// One controller's running counts and moments.
#[derive(Debug, Clone, Default, PartialEq)]
struct ControllerAccumulator {
    trials: u64,
    reached: u64,
    failures: u64,
    start_overlaps: u64,
    left_world: u64,
    /// Σ contacts as `f64`, summed in order (as the two-pass summary did).
    contacts: f64,
    path_length: Moments,
    time_to_goal: Moments,
    min_clearance: Moments,
    max_collision_probability: Moments,
    terminations: BTreeMap<String, u64>,
}

impl ControllerAccumulator {
    fn add(&mut self, row: &TrialRow) {
        self.trials += 1;
        self.reached += u64::from(row.reached);
        self.failures += u64::from(row.failed());
        self.start_overlaps += u64::from(row.start_overlap);
        self.left_world += u64::from(row.termination == crate::outcome::Termination::LeftWorld);
        self.contacts += row.contacts as f64;
        self.path_length.add(row.path_length);
        if row.reached {
            self.time_to_goal.add(row.time);
        }
        if let Some(c) = row.min_clearance {
            self.min_clearance.add(c);
        }
        self.max_collision_probability
            .add(row.max_collision_probability);
        match self.terminations.get_mut(row.termination.as_str()) {
            Some(count) => *count += 1,
            None => {
                self.terminations
                    .insert(row.termination.as_str().to_string(), 1);
            }
        }
    }

    fn finish(&self, controller: ControllerKind) -> Result<ControllerSummary, TrialsError> {
        let trials = self.trials;
        let ci = clopper_pearson(self.failures, trials, 0.95)
            .map_err(|e| TrialsError::Summary(format!("{}: {e}", controller.as_str())))?;
        let n = trials as f64;
        Ok(ControllerSummary {
            controller,
            trials,
            reached: self.reached,
            reached_rate: self.reached as f64 / n,
            failures: self.failures,
            failure_rate: self.failures as f64 / n,
            failure_ci_lower: ci.lower,
            failure_ci_upper: ci.upper,
            start_overlaps: self.start_overlaps,
            left_world: self.left_world,
            predicted_path_risk: None,
            contacts_per_trial: self.contacts / n,
            path_length: self.path_length.stats(),
            time_to_goal: self.time_to_goal.stats(),
            min_clearance: self.min_clearance.stats(),
            max_collision_probability: self.max_collision_probability.stats(),
            terminations: self.terminations.clone(),
        })
    }
}

/// The per-controller summaries of a study, accumulated row by row in
/// O(1) memory (a few counters and moments per controller; see the module
/// rule for the order rows must come in).
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryBuilder {
    controllers: Vec<ControllerKind>,
    accumulators: Vec<ControllerAccumulator>,
}

impl SummaryBuilder {
    /// An empty summary of `controllers` (in output order).
    pub fn new(controllers: &[ControllerKind]) -> Self {
        SummaryBuilder {
            controllers: controllers.to_vec(),
            accumulators: vec![ControllerAccumulator::default(); controllers.len()],
        }
    }

    /// Adds one row (rows of controllers not listed are ignored).
    pub fn add(&mut self, row: &TrialRow) {
        if let Some(i) = self.controllers.iter().position(|c| *c == row.controller) {
            self.accumulators[i].add(row);
        }
    }

    /// One summary per controller with at least one row, in controller
    /// order, with each controller's predicted path risk from `levels`.
    pub fn finish(
        &self,
        levels: &[ControllerLevel],
    ) -> Result<Vec<ControllerSummary>, TrialsError> {
        self.controllers
            .iter()
            .zip(&self.accumulators)
            .filter(|(_, a)| a.trials > 0)
            .map(|(c, a)| {
                a.finish(*c).map(|mut summary| {
                    summary.predicted_path_risk = levels
                        .iter()
                        .find(|level| level.controller == *c)
                        .and_then(|level| level.predicted_path_risk);
                    summary
                })
            })
            .collect()
    }
}

impl Study {
    /// One summary per controller with at least one row, in controller order.
    pub fn summaries(&self) -> Result<Vec<ControllerSummary>, TrialsError> {
        let mut builder = SummaryBuilder::new(&self.controllers);
        for row in &self.rows {
            builder.add(row);
        }
        builder.finish(&self.levels)
    }
}
