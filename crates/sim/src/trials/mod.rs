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
//! [`FieldCache`](crate::FieldCache), which returns fields identical to fresh builds.
//!
//! **Memory.** [`stream_study`] hands rows to a [`StudySink`] in study
//! order as runs finish (a reorder window of `window` runs, workers never
//! further ahead) and accumulates the summaries in O(1) memory
//! ([`SummaryBuilder`]); [`run_study`] collects the rows of a streamed
//! study into a [`Study`]. [`merge_streams`] merges shards the same way.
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
mod stream;
mod study;
mod summary;

use std::sync::atomic::AtomicBool;

use crate::rng::splitmix64;
use crate::scenario::{ControllerKind, Scenario};

pub use error::TrialsError;
pub use merge::{MergeSource, merge_streams};
pub use shard::Shard;
pub use stream::{StudyEnd, StudySink, SummariesOnly, stream_study};
pub use study::{
    ControllerLevel, Study, StudyInfo, TrialRow, scenario_fingerprint, threshold_label,
};
pub use summary::{ControllerSummary, Moments, Stats, SummaryBuilder};

/// The 64-bit golden-ratio increment used to spread trial indices.
pub const GOLDEN: u64 = pnf_core::hashing::SPLITMIX64_GAMMA;

/// The seed of trial `index` of a study with seed `study_seed`:
/// `SplitMix64(study_seed ⊕ index·GOLDEN)` (wrapping multiplication).
pub fn trial_seed(study_seed: u64, index: u64) -> u64 {
    splitmix64(study_seed ^ index.wrapping_mul(GOLDEN))
}

/// A number for messages and labels: shortest round-trip text, in
/// exponent form outside `[1e-5, 1e16)` (`1e300`, not 301 digits).
pub(crate) fn readable(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-5..1e16).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        x.to_string()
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
    /// false only to measure what the [`FieldCache`](crate::FieldCache) saves — results are
    /// identical either way).
    pub field_cache: bool,
    /// Most runs claimed but not yet handed on in order (the reorder
    /// window); 0 = [`DEFAULT_WINDOW_PER_JOB`] × jobs. Workers wait
    /// rather than run further ahead of the oldest unfinished run.
    pub window: usize,
}

/// The default reorder window per worker thread.
pub const DEFAULT_WINDOW_PER_JOB: usize = 32;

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
            window: 0,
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
        if self
            .trials
            .checked_mul(self.controllers.len() as u64)
            .is_none()
        {
            return Err(TrialsError::InvalidOption {
                name: "trials",
                message: format!(
                    "{} trials × {} controllers exceed 2^64 runs",
                    self.trials,
                    self.controllers.len()
                ),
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

/// Runs the study `options` of `scenario` on local worker threads and
/// returns it with every row in memory ([`stream_study`] hands rows on
/// instead, in bounded memory).
pub fn run_study(
    scenario: &Scenario,
    options: &StudyOptions,
    hooks: &StudyHooks<'_>,
) -> Result<Study, TrialsError> {
    struct Collect(Vec<TrialRow>);
    impl StudySink for Collect {
        type Error = TrialsError;
        fn begin(&mut self, _: &StudyInfo) -> Result<(), TrialsError> {
            Ok(())
        }
        fn row(&mut self, row: &TrialRow) -> Result<(), TrialsError> {
            self.0.push(row.clone());
            Ok(())
        }
    }
    let mut rows = Collect(Vec::new());
    let end = stream_study(scenario, options, hooks, &mut rows)?;
    Ok(end.info.into_study(end.complete, rows.0))
}
