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

mod error;
mod merge;
mod shard;
mod study;
mod summary;

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::controller::FieldCache;
use crate::rng::splitmix64;
use crate::scenario::{ControllerKind, Scenario, ScenarioVisitor, TypedScenario};
use crate::simulation::{Prepared, Simulation, resolve_k};

pub use error::TrialsError;
pub use shard::Shard;
pub use study::{ControllerLevel, Study, TrialRow, scenario_fingerprint, threshold_label};
pub use summary::{ControllerSummary, Stats};

/// The 64-bit golden-ratio increment used to spread trial indices.
pub const GOLDEN: u64 = pnf_core::hashing::SPLITMIX64_GAMMA;

/// The seed of trial `index` of a study with seed `study_seed`:
/// `SplitMix64(study_seed ⊕ index·GOLDEN)` (wrapping multiplication).
pub fn trial_seed(study_seed: u64, index: u64) -> u64 {
    splitmix64(study_seed ^ index.wrapping_mul(GOLDEN))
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
    let (results, levels) = pool.install(|| {
        scenario.visit(RunItems {
            options,
            k,
            items: &items,
            hooks,
        })
    })?;
    let complete = results.iter().all(Option::is_some);
    Ok(Study {
        scenario: scenario.file().to_string(),
        fingerprint: scenario_fingerprint(scenario),
        seed: options.seed,
        trials: options.trials,
        controllers: options.controllers.clone(),
        shard: options.shard,
        k,
        threshold: threshold_label(scenario),
        levels,
        complete,
        rows: results.into_iter().flatten().collect(),
    })
}

/// Runs `items` (trial index, controller) of one study at the scenario's
/// dimension.
struct RunItems<'a> {
    options: &'a StudyOptions,
    k: f64,
    items: &'a [(u64, ControllerKind)],
    hooks: &'a StudyHooks<'a>,
}

impl ScenarioVisitor for RunItems<'_> {
    type Output = Result<(Vec<Option<TrialRow>>, Vec<ControllerLevel>), TrialsError>;

    fn visit<const N: usize>(self, scenario: TypedScenario<'_, N>) -> Self::Output {
        let RunItems {
            options,
            k,
            items,
            hooks,
        } = self;
        // Each controller's per-instant level (a path-risk budget is searched
        // here, once), the predicted path risk at that level, and what its
        // runs share: configuration, admissibility verdict and field cache
        // (none of them depends on the seed).
        let mut levels = Vec::with_capacity(options.controllers.len());
        let mut prepared = Vec::with_capacity(options.controllers.len());
        for &controller in &options.controllers {
            let (resolved, prediction) =
                crate::risk::levels_and_prediction(&scenario, controller, k).map_err(|source| {
                    TrialsError::Trial {
                        index: 0,
                        seed: options.seed,
                        controller: controller.as_str().to_string(),
                        source: Box::new(source),
                    }
                })?;
            levels.push(ControllerLevel::new(
                controller,
                &resolved,
                prediction.as_ref(),
            ));
            let mut shared = Prepared::new(&scenario, controller, k, &resolved);
            if options.field_cache {
                shared = shared.with_field_cache(FieldCache::new());
            }
            prepared.push((controller, shared));
        }
        let rows = items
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
                let shared = prepared
                    .iter()
                    .find(|(c, _)| *c == controller)
                    .map(|(_, shared)| shared)
                    .ok_or_else(|| TrialsError::InvalidOption {
                        name: "controllers",
                        message: format!("`{}` was not prepared", controller.as_str()),
                    })?;
                let mut simulation = Simulation::prepared(&scenario, seed, shared).map_err(wrap)?;
                let outcome = simulation.run(&mut crate::NoObserver).map_err(wrap)?;
                let row = TrialRow::from_outcome(index, &outcome);
                if let Some(progress) = hooks.progress {
                    progress(&row);
                }
                Ok(Some(row))
            })
            .collect::<Result<Vec<_>, TrialsError>>()?;
        Ok((rows, levels))
    }
}
