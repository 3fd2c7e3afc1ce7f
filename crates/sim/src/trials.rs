//! Monte-Carlo studies: many trials of one scenario, in parallel, with
//! per-controller summaries (the paper's Table 1).
//!
//! **Seeds.** Trial `i` of a study with seed `S` runs with
//! [`trial_seed`]`(S, i) = SplitMix64(S ⊕ i·0x9E3779B97F4A7C15)`, which
//! depends on `(S, i)` alone. Every controller of a trial uses that same
//! seed, so the controllers meet the same hidden truth and the same sensor
//! noise draws (a paired comparison). `pnf run SCENARIO --seed <seed>
//! --controller <c>` reproduces any trial exactly.
//!
//! **Determinism.** The rows of a [`Study`] are ordered by trial index and
//! then by the order of the controllers, whatever the number of threads;
//! a run depends only on its scenario, seed and controller, so results are
//! identical for any `jobs`. Runs of one controller share a
//! [`FieldCache`], which returns fields identical to fresh builds.
//!
//! **Shards.** [`Shard`] `i/k` runs the trial indices `≡ i (mod k)`;
//! [`Study::merge`] joins the shards of one study (same scenario, seed,
//! trial count and controllers) into the study an unsharded run produces.
//!
//! ```
//! use pnf_sim::trials::{StudyOptions, run_study, trial_seed};
//! use pnf_sim::{ControllerKind, Scenario};
//!
//! let scenario = Scenario::from_toml_str(
//!     r#"
//!     dimension = 2
//!     world_radius = 45.0
//!     target = [20.0, 0.0]
//!     [robot]
//!     radius = 3.0
//!     mean = [-20.0, 0.0]
//!     std = 1.0
//!     speed_limit = 8.0
//!     [[obstacles]]
//!     radius = 4.0
//!     mean = [0.0, 3.0]
//!     std = 1.0
//!     [controller]
//!     k = 4
//!     max_collision_probability = 0.1
//!     "#,
//!     "doc.toml",
//! )
//! .unwrap();
//! let options = StudyOptions::new(4, 7, vec![ControllerKind::Pnf, ControllerKind::Nf]);
//! let study = run_study(&scenario, &options, &Default::default()).unwrap();
//! assert_eq!(study.rows.len(), 8);
//! assert_eq!(study.rows[2].seed, trial_seed(7, 1));
//! let summary = study.summaries().unwrap();
//! assert_eq!(summary[0].trials, 4);
//! ```

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};

use pnf_core::stats::{Summary, clopper_pearson};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::controller::FieldCache;
use crate::error::SimError;
use crate::outcome::{CheckRow, Outcome, Termination, format_digest};
use crate::physics::PhysicsAdapter;
use crate::physics::planar::Planar;
use crate::physics::spatial::Spatial;
use crate::rng::splitmix64;
use crate::scenario::{ControllerKind, Scenario, ThresholdSpec, TrialExpectation};
use crate::simulation::{Simulation, resolve_k};

/// The 64-bit golden-ratio increment used to spread trial indices.
pub const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// The seed of trial `index` of a study with seed `study_seed`:
/// `SplitMix64(study_seed ⊕ index·GOLDEN)` (wrapping multiplication).
pub fn trial_seed(study_seed: u64, index: u64) -> u64 {
    splitmix64(study_seed ^ index.wrapping_mul(GOLDEN))
}

/// Why a study could not be set up or merged.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrialsError {
    /// A `--shard` argument is not `I/COUNT` with `0 <= I < COUNT`.
    #[error("shard: expected I/COUNT with 0 <= I < COUNT, got `{0}`")]
    InvalidShard(String),
    /// An option is out of range.
    #[error("{name}: {message}")]
    InvalidOption {
        /// The option.
        name: &'static str,
        /// What is wrong.
        message: String,
    },
    /// Two parts of a merge disagree on a study parameter.
    #[error("merge: {field} differs: `{first}` in the first part, `{other}` in part {part}")]
    Mismatch {
        /// The parameter (`scenario`, `seed`, `trials`, `controllers`, …).
        field: &'static str,
        /// Its value in the first part.
        first: String,
        /// Its value in the disagreeing part.
        other: String,
        /// The position of the disagreeing part (0-based).
        part: usize,
    },
    /// The same trial appears in two parts.
    #[error("merge: trial {index} ({controller}) appears in more than one part")]
    Duplicate {
        /// Trial index.
        index: u64,
        /// Controller.
        controller: String,
    },
    /// Nothing to merge.
    #[error("merge: no parts given")]
    Empty,
    /// The trial worker pool could not be created.
    #[error("thread pool: {0}")]
    ThreadPool(String),
    /// A trial failed to run.
    #[error("trial {index} (seed {seed}, {controller}): {source}")]
    Trial {
        /// Trial index.
        index: u64,
        /// Its seed.
        seed: u64,
        /// Controller.
        controller: String,
        /// The simulation error.
        source: Box<SimError>,
    },
    /// A summary statistic could not be computed.
    #[error("summary: {0}")]
    Summary(String),
}

/// Part `index` of `count`: the trial indices `≡ index (mod count)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This part, `0 <= index < count`.
    pub index: u64,
    /// Number of parts, `>= 1`.
    pub count: u64,
}

impl Shard {
    /// Parses `I/COUNT`.
    pub fn parse(text: &str) -> Result<Shard, TrialsError> {
        let invalid = || TrialsError::InvalidShard(text.to_string());
        let (index, count) = text.split_once('/').ok_or_else(invalid)?;
        let index: u64 = index.trim().parse().map_err(|_| invalid())?;
        let count: u64 = count.trim().parse().map_err(|_| invalid())?;
        if count == 0 || index >= count {
            return Err(invalid());
        }
        Ok(Shard { index, count })
    }

    /// Whether trial `trial` belongs to this part.
    pub fn contains(&self, trial: u64) -> bool {
        trial % self.count == self.index
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyOptions {
    /// Number of trials `N` of the whole study (>= 1).
    pub trials: u64,
    /// The study seed `S`.
    pub seed: u64,
    /// Controllers compared on every trial, in output order (no repeats).
    pub controllers: Vec<ControllerKind>,
    /// Worker threads; 0 = the available cores.
    pub jobs: usize,
    /// Run only this part of the trial indices.
    pub shard: Option<Shard>,
    /// Share built fields between the runs of a controller (default true;
    /// false only to measure what the [`FieldCache`] saves — results are
    /// identical either way).
    pub field_cache: bool,
}

impl StudyOptions {
    /// `trials` trials with seed `seed` for `controllers`, all cores, no shard.
    pub fn new(trials: u64, seed: u64, controllers: Vec<ControllerKind>) -> Self {
        StudyOptions {
            trials,
            seed,
            controllers,
            jobs: 0,
            shard: None,
            field_cache: true,
        }
    }

    fn validate(&self) -> Result<(), TrialsError> {
        if self.trials == 0 {
            return Err(TrialsError::InvalidOption {
                name: "trials",
                message: "must be at least 1".to_string(),
            });
        }
        if self.controllers.is_empty() {
            return Err(TrialsError::InvalidOption {
                name: "controllers",
                message: "at least one controller is needed".to_string(),
            });
        }
        for (i, c) in self.controllers.iter().enumerate() {
            if self.controllers[..i].contains(c) {
                return Err(TrialsError::InvalidOption {
                    name: "controllers",
                    message: format!("`{}` is listed twice", c.as_str()),
                });
            }
        }
        Ok(())
    }
}

/// Callbacks of a running study.
#[derive(Default)]
pub struct StudyHooks<'a> {
    /// Called (from worker threads) after every finished run.
    pub progress: Option<&'a (dyn Fn(&TrialRow) + Sync)>,
    /// When set, runs not yet started are skipped and the study is
    /// returned with `complete = false`.
    pub interrupted: Option<&'a AtomicBool>,
}

impl std::fmt::Debug for StudyHooks<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StudyHooks")
            .field("progress", &self.progress.is_some())
            .field("interrupted", &self.interrupted)
            .finish()
    }
}

/// One run of one trial: the outcome's scalar facts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialRow {
    /// Trial index in `0..N`.
    pub index: u64,
    /// The run seed, [`trial_seed`]`(S, index)`.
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
    /// Real contact episodes (all obstacles).
    pub contacts: u64,
    /// Seconds in contact.
    pub contact_time: f64,
    /// Largest penetration depth.
    pub max_penetration: f64,
    /// Largest believed per-instant collision probability.
    pub max_collision_probability: f64,
    /// Trajectory digest, `0x…`.
    pub digest: String,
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
            contacts: outcome.contacts,
            contact_time: outcome.contact_time,
            max_penetration: outcome.max_penetration,
            max_collision_probability: outcome.max_collision_probability,
            digest: format_digest(outcome.digest),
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
    /// Whether every run of the shard (or study) finished.
    pub complete: bool,
    /// One row per run, by trial index then controller order.
    pub rows: Vec<TrialRow>,
}

/// The content fingerprint of a scenario (its file label excluded).
pub fn scenario_fingerprint(scenario: &Scenario) -> String {
    let mut copy = scenario.clone();
    copy.file.clear();
    let text = format!("{copy:?}");
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for byte in text.bytes() {
        hash ^= u64::from(byte);
        hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format_digest(hash)
}

/// `c = …` or `Δ = …` for the scenario's threshold.
pub fn threshold_label(scenario: &Scenario) -> String {
    match scenario.controller.threshold {
        ThresholdSpec::Confidence(c) => format!("c = {c}"),
        ThresholdSpec::MaxCollisionProbability(delta) => format!("Δ = {delta}"),
    }
}

/// Runs the study `options` of `scenario` on a local thread pool.
pub fn run_study(
    scenario: &Scenario,
    options: &StudyOptions,
    hooks: &StudyHooks<'_>,
) -> Result<Study, TrialsError> {
    options.validate()?;
    let k = resolve_k(scenario).map_err(|source| TrialsError::Trial {
        index: 0,
        seed: options.seed,
        controller: "k = auto".to_string(),
        source: Box::new(source),
    })?;
    let jobs = if options.jobs == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        options.jobs
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| TrialsError::ThreadPool(e.to_string()))?;
    let items: Vec<(u64, ControllerKind)> = (0..options.trials)
        .filter(|i| options.shard.is_none_or(|s| s.contains(*i)))
        .flat_map(|i| options.controllers.iter().map(move |c| (i, *c)))
        .collect();
    let results = pool.install(|| match scenario.dimension {
        2 => run_items::<2, Planar>(scenario, options, k, &items, hooks),
        _ => run_items::<3, Spatial>(scenario, options, k, &items, hooks),
    })?;
    let complete = results.iter().all(Option::is_some);
    Ok(Study {
        scenario: scenario.file.clone(),
        fingerprint: scenario_fingerprint(scenario),
        seed: options.seed,
        trials: options.trials,
        controllers: options.controllers.clone(),
        shard: options.shard,
        k,
        threshold: threshold_label(scenario),
        complete,
        rows: results.into_iter().flatten().collect(),
    })
}

fn run_items<const N: usize, P: PhysicsAdapter<N>>(
    scenario: &Scenario,
    options: &StudyOptions,
    k: f64,
    items: &[(u64, ControllerKind)],
    hooks: &StudyHooks<'_>,
) -> Result<Vec<Option<TrialRow>>, TrialsError> {
    let caches: Vec<(ControllerKind, FieldCache<N>)> = options
        .controllers
        .iter()
        .map(|c| (*c, FieldCache::new()))
        .collect();
    items
        .par_iter()
        .map(|&(index, controller)| {
            if hooks
                .interrupted
                .is_some_and(|flag| flag.load(Ordering::SeqCst))
            {
                return Ok(None);
            }
            let seed = trial_seed(options.seed, index);
            let wrap = |source| TrialsError::Trial {
                index,
                seed,
                controller: controller.as_str().to_string(),
                source: Box::new(source),
            };
            let mut simulation =
                Simulation::<N, P>::with_k(scenario, seed, Some(controller), k).map_err(wrap)?;
            if let Some((_, cache)) = caches
                .iter()
                .find(|(c, _)| *c == controller)
                .filter(|_| options.field_cache)
            {
                simulation = simulation.with_field_cache(cache.clone());
            }
            let outcome = simulation.run(&mut crate::NoObserver).map_err(wrap)?;
            let row = TrialRow::from_outcome(index, &outcome);
            if let Some(progress) = hooks.progress {
                progress(&row);
            }
            Ok(Some(row))
        })
        .collect()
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
        Ok(ControllerSummary {
            controller,
            trials,
            reached,
            reached_rate: reached as f64 / n,
            failures,
            failure_rate: failures as f64 / n,
            failure_ci_lower: ci.lower,
            failure_ci_upper: ci.upper,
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
                (!rows.is_empty()).then(|| ControllerSummary::of(*c, &rows))
            })
            .collect()
    }

    /// Joins shard outputs of one study. The parts must agree on the
    /// scenario fingerprint, seed, trial count, controllers and `k`, and no
    /// run may appear twice. The result has `shard = None`; it is
    /// `complete` when every run of the study is present and finished.
    pub fn merge(parts: Vec<Study>) -> Result<Study, TrialsError> {
        let mut parts = parts.into_iter();
        let mut merged = parts.next().ok_or(TrialsError::Empty)?;
        let mut all_complete = merged.complete;
        for (position, part) in parts.enumerate() {
            let part_no = position + 1;
            let mismatch = |field, first: String, other: String| TrialsError::Mismatch {
                field,
                first,
                other,
                part: part_no,
            };
            if part.fingerprint != merged.fingerprint {
                return Err(mismatch(
                    "scenario",
                    format!("{} ({})", merged.scenario, merged.fingerprint),
                    format!("{} ({})", part.scenario, part.fingerprint),
                ));
            }
            if part.seed != merged.seed {
                return Err(mismatch(
                    "seed",
                    merged.seed.to_string(),
                    part.seed.to_string(),
                ));
            }
            if part.trials != merged.trials {
                return Err(mismatch(
                    "trials",
                    merged.trials.to_string(),
                    part.trials.to_string(),
                ));
            }
            if part.controllers != merged.controllers {
                let names = |c: &[ControllerKind]| {
                    c.iter().map(|c| c.as_str()).collect::<Vec<_>>().join(",")
                };
                return Err(mismatch(
                    "controllers",
                    names(&merged.controllers),
                    names(&part.controllers),
                ));
            }
            if part.threshold != merged.threshold {
                return Err(mismatch(
                    "threshold",
                    merged.threshold.clone(),
                    part.threshold.clone(),
                ));
            }
            if part.k.to_bits() != merged.k.to_bits() {
                return Err(mismatch("k", merged.k.to_string(), part.k.to_string()));
            }
            all_complete &= part.complete;
            merged.rows.extend(part.rows);
        }
        let order = |c: ControllerKind| merged.controllers.iter().position(|x| *x == c);
        let mut rows = std::mem::take(&mut merged.rows);
        rows.sort_by_key(|r| (r.index, order(r.controller)));
        for pair in rows.windows(2) {
            if pair[0].index == pair[1].index && pair[0].controller == pair[1].controller {
                return Err(TrialsError::Duplicate {
                    index: pair[0].index,
                    controller: pair[0].controller.as_str().to_string(),
                });
            }
        }
        let expected = merged.trials as usize * merged.controllers.len();
        merged.complete = all_complete && rows.len() == expected;
        merged.rows = rows;
        merged.shard = None;
        Ok(merged)
    }
}

/// Checks every expectation of `scenario`: the single-run entries of
/// `[expect]` on a run with the scenario's seed and controller, and, if
/// present, `[expect.trials]` on a study run here on all cores (per
/// controller: failure rate, reached rate, mean path length). Returns one
/// row per check, passing or not; fails only if a run cannot be done.
pub fn check_expectations(scenario: &Scenario) -> Result<Vec<CheckRow>, SimError> {
    let expect = &scenario.expect;
    let mut rows = Vec::new();
    let single = expect.reached.is_some()
        || expect.termination.is_some()
        || expect.max_contacts.is_some()
        || expect.path_length.is_some()
        || expect.min_clearance.is_some()
        || expect.max_collision_probability.is_some()
        || expect.digest.is_some();
    if single {
        let outcome = crate::simulation::run_scenario(scenario, scenario.seed, None)?;
        rows.extend(expect.rows(&outcome));
    }
    if let Some(trials) = &expect.trials {
        rows.extend(check_trial_expectation(scenario, trials)?);
    }
    Ok(rows)
}

/// Runs the study of `expectation` and compares its summary, per
/// controller, with the bounds.
pub fn check_trial_expectation(
    scenario: &Scenario,
    expectation: &TrialExpectation,
) -> Result<Vec<CheckRow>, SimError> {
    let controllers = if expectation.controllers.is_empty() {
        vec![scenario.controller.kind]
    } else {
        expectation.controllers.clone()
    };
    let options = StudyOptions::new(
        expectation.trials,
        expectation.seed.unwrap_or(scenario.seed),
        controllers,
    );
    let study = run_study(scenario, &options, &StudyHooks::default()).map_err(into_sim_error)?;
    let summaries = study.summaries().map_err(into_sim_error)?;
    let mut rows = Vec::new();
    for s in &summaries {
        let name = s.controller.as_str();
        if let Some(max) = expectation.failure_rate_max {
            rows.push(CheckRow {
                check: format!("expect.trials.failure_rate_max[{name}]"),
                expected: format!("<= {max}"),
                measured: format!("{} ({}/{})", s.failure_rate, s.failures, s.trials),
                passed: s.failure_rate <= max,
            });
        }
        if let Some(min) = expectation.reached_rate_min {
            rows.push(CheckRow {
                check: format!("expect.trials.reached_rate_min[{name}]"),
                expected: format!(">= {min}"),
                measured: format!("{} ({}/{})", s.reached_rate, s.reached, s.trials),
                passed: s.reached_rate >= min,
            });
        }
        if let Some((low, high)) = expectation.path_length_mean {
            let mean = s.path_length.map_or(f64::NAN, |p| p.mean);
            rows.push(CheckRow {
                check: format!("expect.trials.path_length_mean[{name}]"),
                expected: format!("in [{low}, {high}]"),
                measured: mean.to_string(),
                passed: (low..=high).contains(&mean),
            });
        }
    }
    Ok(rows)
}

/// A study error as a [`SimError`] (the run's own error where there is one).
fn into_sim_error(error: TrialsError) -> SimError {
    match error {
        TrialsError::Trial { source, .. } => *source,
        other => SimError::Study(other.to_string()),
    }
}
