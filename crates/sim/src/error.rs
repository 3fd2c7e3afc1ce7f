//! Errors of a simulation run.

use pnf_core::convergence::CheckError;
use pnf_core::field::FieldError;
use thiserror::Error;

use crate::scenario::ScenarioError;

/// Why a run could not be set up or continued.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    /// The scenario file is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The navigation field could not be built or evaluated on the belief.
    #[error("navigation field: {0}")]
    Field(#[from] FieldError),
    /// The convergence check behind `k = "auto"` failed to run.
    #[error("k = \"auto\": convergence check failed: {0}")]
    Convergence(#[from] CheckError),
    /// `k = "auto"` found no certified `k` (the message says why).
    #[error("k = \"auto\": {0}")]
    NoCertifiedK(String),
    /// A [`crate::Simulation`] of dimension `simulation` was given a
    /// scenario of dimension `scenario`.
    #[error("the scenario has dimension {scenario} but the simulation has dimension {simulation}")]
    DimensionMismatch {
        /// The scenario's dimension.
        scenario: usize,
        /// The simulation's `N`.
        simulation: usize,
    },
    /// The scene violates the paper's admissibility conditions and the
    /// scenario does not say `controller.admissibility = "ignore"`.
    #[error(
        "{file}: {issues} (the convergence guarantee needs disjoint Δ-regions and a start and target in the free set; set controller.admissibility = \"ignore\" to run anyway)"
    )]
    Inadmissible {
        /// The scenario file.
        file: String,
        /// Every violated condition, naming the fields and values.
        issues: String,
    },
    /// A Monte-Carlo study could not be set up (the message says why).
    #[error("study: {0}")]
    Study(String),
    /// The physics engine produced a non-finite robot state.
    #[error("physics: the robot state became non-finite at step {step}")]
    NonFiniteState {
        /// The step at which it happened.
        step: u64,
    },
}
