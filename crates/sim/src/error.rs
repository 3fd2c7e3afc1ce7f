//! Errors of a simulation run.

use pnf_core::convergence::{Admissibility, CheckError};
use pnf_core::field::FieldError;
use thiserror::Error;

use crate::scenario::ScenarioError;
use crate::trials::TrialsError;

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
    /// `k = "auto"` found no certified `k`.
    #[error("{file}: controller.k = \"auto\": {reason}")]
    NoCertifiedK {
        /// The scenario file.
        file: String,
        /// Why.
        reason: NoCertifiedK,
    },
    /// The scene violates the paper's admissibility conditions and the
    /// scenario does not say `controller.admissibility = "ignore"`.
    #[error(
        "{file}: the scene is not admissible on the belief the controller acts on: {admissibility} (the convergence guarantee needs disjoint Δ-regions and a start and target in the free set; set controller.admissibility = \"ignore\" to run anyway)"
    )]
    Inadmissible {
        /// The scenario file.
        file: String,
        /// The admissibility report: every violated condition and the
        /// Δ-region radii involved.
        admissibility: Box<Admissibility>,
    },
    /// [`crate::Simulation::from_scenario`] was asked for a dimension the
    /// scenario does not have.
    #[error(
        "{file}: dimension: the scenario is {scenario}-D, a {requested}-D simulation was requested"
    )]
    DimensionMismatch {
        /// The scenario file.
        file: String,
        /// The scenario's dimension.
        scenario: usize,
        /// The requested `N`.
        requested: usize,
    },
    /// A computation that only knows isotropic beliefs was asked about a
    /// scenario with anisotropic ones (it refuses rather than use
    /// isotropic numbers).
    #[error(
        "{file}: {what} assumes isotropic beliefs, but the scenario has anisotropic ones (cov, or std per axis); not supported yet"
    )]
    Anisotropic {
        /// The scenario file.
        file: String,
        /// What refused, e.g. `the path-risk prediction`.
        what: &'static str,
    },
    /// The plan behind a risk prediction could not be made.
    #[error("planning for the risk prediction: {0}")]
    Plan(#[from] pnf_core::planner::PlanError),
    /// The path-risk quadrature failed.
    #[error("path risk: {0}")]
    Risk(#[from] pnf_core::risk::RiskError),
    /// `controller.path_risk = ε`: no per-instant level meets the budget.
    #[error(
        "{file}: controller.path_risk = {budget}: no level Δ in [1e-6, 0.5] gives the {} a plan that reaches the target within the budget (smallest predicted risk of a reaching plan: {})",
        controller.as_str(),
        smallest_risk.map_or("none reached".to_string(), |r| format!("{r:.4}"))
    )]
    NoLevelMeetsBudget {
        /// The scenario file.
        file: String,
        /// The field.
        controller: crate::scenario::ControllerKind,
        /// The budget ε.
        budget: f64,
        /// The smallest predicted risk of a plan that reached the target.
        smallest_risk: Option<f64>,
    },
    /// A Monte-Carlo study could not be set up.
    #[error("study: {0}")]
    Study(Box<TrialsError>),
    /// The physics engine produced a non-finite robot state.
    #[error("physics: the robot state became non-finite at step {step}")]
    NonFiniteState {
        /// The step at which it happened.
        step: u64,
    },
}

/// Why `k = "auto"` certified no `k`.
#[derive(Debug, Clone, PartialEq)]
pub enum NoCertifiedK {
    /// The search reached its limit with spurious minima left.
    NoneUpTo {
        /// The largest `k` tried.
        max_k: f64,
    },
    /// The prior scene is not admissible, so no `k` can be certified.
    Inadmissible(Box<Admissibility>),
}

impl std::fmt::Display for NoCertifiedK {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NoCertifiedK::NoneUpTo { max_k } => {
                write!(f, "no k up to {max_k} removes the spurious minima")
            }
            NoCertifiedK::Inadmissible(admissibility) => {
                write!(f, "the prior scene is not admissible: {admissibility}")
            }
        }
    }
}
