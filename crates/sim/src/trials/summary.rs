//! Per-controller summaries of a study (the paper's Table 1 columns).

use std::collections::BTreeMap;

use pnf_core::stats::{Summary, clopper_pearson};
use serde::{Deserialize, Serialize};

use super::{Study, TrialRow, TrialsError};
use crate::scenario::ControllerKind;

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
        Summary::of(values).map(|s| Stats {
            count: s.count,
            mean: s.mean,
            std: s.std,
            min: s.min,
            max: s.max,
        })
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
        let trials = rows.len() as u64;
        let reached = rows.iter().filter(|r| r.reached).count() as u64;
        let failures = rows.iter().filter(|r| r.failed()).count() as u64;
        let ci = clopper_pearson(failures, trials, 0.95)
            .map_err(|e| TrialsError::Summary(format!("{}: {e}", controller.as_str())))?;
        let collect = |f: &dyn Fn(&TrialRow) -> Option<f64>| -> Vec<f64> {
            rows.iter().filter_map(|r| f(r)).collect()
        };
        let mut terminations = BTreeMap::new();
        for row in rows {
            *terminations
                .entry(row.termination.as_str().to_string())
                .or_insert(0) += 1;
        }
        let n = trials as f64;
        let start_overlaps = rows.iter().filter(|r| r.start_overlap).count() as u64;
        let left_world = rows
            .iter()
            .filter(|r| r.termination == crate::outcome::Termination::LeftWorld)
            .count() as u64;
        Ok(ControllerSummary {
            controller,
            trials,
            reached,
            reached_rate: reached as f64 / n,
            failures,
            failure_rate: failures as f64 / n,
            failure_ci_lower: ci.lower,
            failure_ci_upper: ci.upper,
            start_overlaps,
            left_world,
            predicted_path_risk: None,
            contacts_per_trial: rows.iter().map(|r| r.contacts as f64).sum::<f64>() / n,
            path_length: Stats::of(&collect(&|r| Some(r.path_length))),
            time_to_goal: Stats::of(&collect(&|r| r.reached.then_some(r.time))),
            min_clearance: Stats::of(&collect(&|r| r.min_clearance)),
            max_collision_probability: Stats::of(&collect(&|r| Some(r.max_collision_probability))),
            terminations,
        })
    }
}

impl Study {
    /// One summary per controller with at least one row, in controller order.
    pub fn summaries(&self) -> Result<Vec<ControllerSummary>, TrialsError> {
        self.controllers
            .iter()
            .filter_map(|c| {
                let rows: Vec<&TrialRow> =
                    self.rows.iter().filter(|r| r.controller == *c).collect();
                (!rows.is_empty()).then(|| {
                    ControllerSummary::of(*c, &rows).map(|mut summary| {
                        summary.predicted_path_risk = self
                            .levels
                            .iter()
                            .find(|level| level.controller == *c)
                            .and_then(|level| level.predicted_path_risk);
                        summary
                    })
                })
            })
            .collect()
    }
}
