//! A study's results: one row per run, the study's parameters, and the
//! scenario fingerprint that shards of one study share.

use serde::{Deserialize, Serialize};

use super::Shard;
use crate::controller::ControllerLevels;
use crate::outcome::{Outcome, Termination, TrajectoryDigest};
use crate::scenario::{ControllerKind, RiskAllocation, Scenario, ThresholdSpec};
use pnf_core::hashing::Fnv1a;
use pnf_core::threshold::Threshold;

/// One run of one trial: the outcome's scalar facts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialRow {
    /// Trial index in `0..N`.
    pub index: u64,
    /// The run seed, [`trial_seed`](super::trial_seed)`(S, index)`.
    pub seed: u64,
    /// The controller.
    pub controller: ControllerKind,
    /// Whether the true robot reached the target.
    pub reached: bool,
    /// Why the run ended.
    pub termination: Termination,
    /// Simulated seconds.
    pub time: f64,
    /// Physics steps.
    pub steps: u64,
    /// True path length.
    pub path_length: f64,
    /// Smallest true clearance to any obstacle (`None` without obstacles).
    pub min_clearance: Option<f64>,
    /// Whether the true start already overlapped an obstacle.
    #[serde(default)]
    pub start_overlap: bool,
    /// Real contact episodes (all obstacles).
    pub contacts: u64,
    /// Seconds in contact.
    pub contact_time: f64,
    /// Largest penetration depth.
    pub max_penetration: f64,
    /// Largest believed per-instant collision probability.
    pub max_collision_probability: f64,
    /// Trajectory digest, `0x…`.
    pub digest: TrajectoryDigest,
}

impl TrialRow {
    /// The row of trial `index` with outcome `outcome`.
    pub fn from_outcome(index: u64, outcome: &Outcome) -> Self {
        TrialRow {
            index,
            seed: outcome.seed,
            controller: outcome.controller,
            reached: outcome.reached,
            termination: outcome.termination,
            time: outcome.time,
            steps: outcome.steps,
            path_length: outcome.path_length,
            min_clearance: outcome.min_clearance,
            start_overlap: outcome.start_overlap,
            contacts: outcome.contacts,
            contact_time: outcome.contact_time,
            max_penetration: outcome.max_penetration,
            max_collision_probability: outcome.max_collision_probability,
            digest: outcome.digest,
        }
    }

    /// A failure: at least one real contact.
    pub fn failed(&self) -> bool {
        self.contacts > 0
    }
}

/// A finished (or interrupted, or sharded) study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Study {
    /// The scenario label (file name).
    pub scenario: String,
    /// FNV-1a fingerprint of the scenario's content (file label excluded),
    /// `0x…`; shards of one study agree on it.
    pub fingerprint: String,
    /// The study seed `S`.
    pub seed: u64,
    /// Trials `N` of the whole study.
    pub trials: u64,
    /// Controllers, in output order.
    pub controllers: Vec<ControllerKind>,
    /// The part run (`None` for a whole study or a complete merge).
    pub shard: Option<Shard>,
    /// The resolved exponent `k`.
    pub k: f64,
    /// The free-space threshold, `c = 0.9` (confidence) or `Δ = 0.1`
    /// (max collision probability): the first column of Table 1.
    #[serde(default)]
    pub threshold: String,
    /// Per controller: the per-instant level it ran with and the predicted
    /// path risk of its plan ([`crate::risk`]).
    #[serde(default)]
    pub levels: Vec<ControllerLevel>,
    /// Whether every run of the shard (or study) finished.
    pub complete: bool,
    /// One row per run, by trial index then controller order.
    pub rows: Vec<TrialRow>,
}

/// What a study is, known before its first run: every field of a
/// [`Study`] but `complete` and `rows`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyInfo {
    /// The scenario label (file name).
    pub scenario: String,
    /// The scenario's content fingerprint, `0x…`.
    pub fingerprint: String,
    /// The study seed `S`.
    pub seed: u64,
    /// Trials `N` of the whole study.
    pub trials: u64,
    /// Controllers, in output order.
    pub controllers: Vec<ControllerKind>,
    /// The part run (`None` for a whole study or a merge).
    pub shard: Option<Shard>,
    /// The resolved exponent `k`.
    pub k: f64,
    /// The free-space threshold label.
    #[serde(default)]
    pub threshold: String,
    /// Per controller: its per-instant level and predicted path risk.
    #[serde(default)]
    pub levels: Vec<ControllerLevel>,
}

impl StudyInfo {
    /// The study of these parameters with `rows`.
    pub fn into_study(self, complete: bool, rows: Vec<TrialRow>) -> Study {
        Study {
            scenario: self.scenario,
            fingerprint: self.fingerprint,
            seed: self.seed,
            trials: self.trials,
            controllers: self.controllers,
            shard: self.shard,
            k: self.k,
            threshold: self.threshold,
            levels: self.levels,
            complete,
            rows,
        }
    }

    /// Runs of this study (or shard): trials in it × controllers.
    pub fn runs(&self) -> u64 {
        let trials = self.shard.map_or(self.trials, |s| s.trials_in(self.trials));
        trials.saturating_mul(self.controllers.len() as u64)
    }
}

impl Study {
    /// The study's parameters without its rows.
    pub fn info(&self) -> StudyInfo {
        StudyInfo {
            scenario: self.scenario.clone(),
            fingerprint: self.fingerprint.clone(),
            seed: self.seed,
            trials: self.trials,
            controllers: self.controllers.clone(),
            shard: self.shard,
            k: self.k,
            threshold: self.threshold.clone(),
            levels: self.levels.clone(),
        }
    }
}

/// One controller's per-instant level in a study and the prediction made
/// at it before the trials ran.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerLevel {
    /// The controller.
    pub controller: ControllerKind,
    /// `max_collision_probability` or `confidence`.
    pub threshold_mode: String,
    /// Δ or c (under an optimized risk allocation: the world boundary's).
    pub threshold_value: f64,
    /// Under an optimized risk allocation, each obstacle's own Δ_i.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub obstacle_levels: Option<Vec<f64>>,
    /// Predicted path risk `1 − Π(1 − P_i)` (`None` if the plan could not
    /// be made).
    pub predicted_path_risk: Option<f64>,
    /// Predicted probability that the true start already overlaps an
    /// obstacle.
    pub predicted_start_overlap: Option<f64>,
}

impl ControllerLevel {
    /// The level of `controller` at `levels`, with `prediction`.
    pub fn new(
        controller: ControllerKind,
        levels: &ControllerLevels,
        prediction: Option<&crate::risk::RiskPrediction>,
    ) -> Self {
        let threshold = levels.threshold;
        ControllerLevel {
            controller,
            threshold_mode: crate::risk::threshold_key(threshold).to_string(),
            threshold_value: threshold.value(),
            obstacle_levels: levels
                .obstacle_thresholds
                .as_ref()
                .map(|t| t.iter().map(Threshold::value).collect()),
            predicted_path_risk: prediction.map(|p| p.path_risk),
            predicted_start_overlap: prediction.map(|p| p.start_overlap),
        }
    }

    /// The levels as the controller takes them.
    pub fn levels(&self) -> ControllerLevels {
        let threshold = if self.threshold_mode == "confidence" {
            Threshold::Confidence(self.threshold_value)
        } else {
            Threshold::MaxCollisionProbability(self.threshold_value)
        };
        ControllerLevels {
            threshold,
            obstacle_thresholds: self.obstacle_levels.as_ref().map(|levels| {
                levels
                    .iter()
                    .map(|&delta| Threshold::MaxCollisionProbability(delta))
                    .collect()
            }),
        }
    }
}

/// The content fingerprint of a scenario: FNV-1a of its
/// [`Scenario::canonical_text`] (the file label excluded), `0x…`. Shards of
/// one study agree on it; it does not depend on `Debug` formatting.
pub fn scenario_fingerprint(scenario: &Scenario) -> String {
    let mut hash = Fnv1a::new();
    hash.write_str(&scenario.canonical_text());
    format!("0x{:016x}", hash.finish())
}

/// `c = …` or `Δ = …` for the scenario's threshold.
pub fn threshold_label(scenario: &Scenario) -> String {
    match scenario.controller().threshold {
        ThresholdSpec::Confidence(c) => format!("c = {}", super::readable(c)),
        ThresholdSpec::MaxCollisionProbability(delta) => format!("Δ = {}", super::readable(delta)),
        ThresholdSpec::PathRisk {
            budget,
            allocation: RiskAllocation::Uniform,
        } => format!("path risk ε = {}", super::readable(budget)),
        ThresholdSpec::PathRisk {
            budget,
            allocation: RiskAllocation::Optimized,
        } => format!(
            "path risk ε = {}, optimized allocation",
            super::readable(budget)
        ),
    }
}
