//! Expectations: what a scenario's `[expect]` table says a run (and a study)
//! must do, and the checks that compare outcomes with it.
//!
//! * [`RunExpectation`]: the single-run keys, checked on one run with the
//!   scenario's own seed and controller ([`run`]);
//! * [`TrialExpectation`]: `[expect.trials]`, checked on a Monte-Carlo study
//!   ([`trials`]);
//! * [`check_expectations`]: both, as [`CheckRow`]s (what `pnf regress`
//!   prints).
//!
//! The list of single-run keys is the type itself: [`RunExpectation`]'s
//! fields are destructured exhaustively wherever they are enumerated, so a
//! new key that is not checked does not compile.

pub mod run;
pub mod trials;

use serde::Serialize;

use crate::error::SimError;
use crate::outcome::{Termination, TrajectoryDigest};
use crate::scenario::{ControllerKind, Scenario};

/// `[expect]`: the single-run entries and the optional `[expect.trials]`.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Expectation {
    /// The entries checked on one run with the scenario's seed and
    /// controller.
    pub run: RunExpectation,
    /// `[expect.trials]`: bounds on a Monte-Carlo study of the scenario.
    pub trials: Option<TrialExpectation>,
}

/// The single-run entries of `[expect]`: the outcome a run with the
/// scenario's own seed and controller must have. Every entry is optional.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct RunExpectation {
    /// Whether the true robot reaches the target.
    pub reached: Option<bool>,
    /// Why the run stops.
    pub termination: Option<Termination>,
    /// Most contact episodes allowed (all obstacles together).
    pub max_contacts: Option<u64>,
    /// Inclusive range of the true path length.
    pub path_length: Option<LengthRange>,
    /// Lower bound on the smallest true clearance to any obstacle.
    pub min_clearance: Option<f64>,
    /// Upper bound on the largest believed per-instant collision probability.
    pub max_collision_probability: Option<f64>,
    /// The golden trajectory digest (`"0x…"` in the file).
    pub digest: Option<TrajectoryDigest>,
}

/// An inclusive range `[min, max]` of lengths, `0 <= min <= max`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LengthRange {
    /// Smallest admitted value.
    pub min: f64,
    /// Largest admitted value.
    pub max: f64,
}

impl LengthRange {
    /// Whether `value` lies in the range (NaN never does).
    pub fn contains(&self, value: f64) -> bool {
        (self.min..=self.max).contains(&value)
    }
}

impl std::fmt::Display for LengthRange {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "in [{}, {}]", self.min, self.max)
    }
}

/// Most trials an `[expect.trials]` table may ask for.
pub const MAX_EXPECTED_TRIALS: u64 = 100_000;

/// `[expect.trials]`: a study of `trials` trials (seed `seed`, each
/// controller) and bounds its summary must meet, per controller.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrialExpectation {
    /// Number of trials, `1..=MAX_EXPECTED_TRIALS`.
    pub trials: u64,
    /// Study seed (`None`: the scenario's `seed`).
    pub seed: Option<u64>,
    /// Controllers (`controller = "…"` or `controllers = […]`; empty: the
    /// scenario's controller).
    pub controllers: Vec<ControllerKind>,
    /// Largest admitted fraction of trials with a real contact.
    pub failure_rate_max: Option<f64>,
    /// Smallest admitted fraction of trials that reach the target.
    pub reached_rate_min: Option<f64>,
    /// Inclusive range of the mean true path length.
    pub path_length_mean: Option<LengthRange>,
}

/// One entry of `[expect]` that an outcome does not meet.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExpectationFailure {
    /// The `[expect]` key, e.g. `max_contacts`.
    pub key: &'static str,
    /// The expectation as written.
    pub expected: String,
    /// What the run produced.
    pub actual: String,
}

impl std::fmt::Display for ExpectationFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "expect.{}: expected {}, got {}",
            self.key, self.expected, self.actual
        )
    }
}

/// One checked expectation: what was expected, what was measured, and
/// whether it held (consumed by `pnf regress`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct CheckRow {
    /// The expectation, e.g. `expect.max_contacts` or
    /// `expect.trials.failure_rate_max[pnf]`.
    pub check: String,
    /// The expectation as written (`<= 0`, `in [42.5, 45.2]`, …).
    pub expected: String,
    /// What the run or study produced.
    pub measured: String,
    /// Whether the measurement meets the expectation.
    pub passed: bool,
}

/// Checks every expectation of `scenario`: the single-run entries of
/// `[expect]` on a run with the scenario's seed and controller, and, if
/// present, `[expect.trials]` on a study run here on all cores (per
/// controller: failure rate, reached rate, mean path length). Returns one
/// row per check, passing or not; fails only if a run cannot be done.
pub fn check_expectations(scenario: &Scenario) -> Result<Vec<CheckRow>, SimError> {
    let expect = scenario.expect();
    let mut rows = Vec::new();
    if !expect.run.is_empty() {
        let outcome = crate::simulation::run_scenario(scenario, scenario.seed(), None)?;
        rows.extend(expect.run.rows(&outcome));
    }
    if let Some(trials) = &expect.trials {
        rows.extend(trials::check_trial_expectation(scenario, trials)?);
    }
    Ok(rows)
}
