//! A scenario typed at its own dimension.
//!
//! Rule: positions are stored once, as `SVector<f64, N>` of the scenario's
//! dimension, inside [`Placement`]; [`super::Scenario::visit`] is the one
//! `match` on the dimension and hands a [`TypedScenario<N>`] to a
//! [`ScenarioVisitor`]. A `TypedScenario<N>` cannot be made by anything
//! else, so its positions always have `N` components and its physics
//! builder is the adapter for `N`.

use nalgebra::{SMatrix, SVector};
use pnf_core::field::Scene;

use super::{ControllerKind, Scenario};
use crate::belief::{Belief, BodyBelief};
use crate::controller::ControllerConfig;
use crate::physics::{BoxedPhysics, PhysicsSetup};

/// The positions of a scenario of dimension `N`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Positions<const N: usize> {
    pub(crate) target: SVector<f64, N>,
    pub(crate) robot_mean: SVector<f64, N>,
    pub(crate) obstacle_means: Vec<SVector<f64, N>>,
    pub(crate) given_truth: Option<GivenTruth<N>>,
    /// The robot's full start covariance (`cov`, or `std` per axis).
    pub(crate) robot_covariance: Option<SMatrix<f64, N, N>>,
    /// Each obstacle's full covariance, `None` where isotropic.
    pub(crate) obstacle_covariances: Vec<Option<SMatrix<f64, N, N>>>,
}

/// The positions of either dimension (private to the crate).
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Placement {
    Planar(Positions<2>),
    Spatial(Positions<3>),
}

/// A typed scenario of either dimension (crate-internal dispatch).
pub(crate) enum AnyTyped<'a> {
    Two(TypedScenario<'a, 2>),
    Three(TypedScenario<'a, 3>),
}

/// `[truth] mode = "given"`: the true start and obstacle centres.
#[derive(Debug, Clone, PartialEq)]
pub struct GivenTruth<const N: usize> {
    /// The robot's true start.
    pub robot: SVector<f64, N>,
    /// Each obstacle's true centre, in the order of `obstacles`.
    pub obstacles: Vec<SVector<f64, N>>,
}

/// Code that works at any dimension, called with the scenario typed at its
/// own (see [`Scenario::visit`]).
pub trait ScenarioVisitor {
    /// What the visit returns.
    type Output;
    /// Called once, with `N` the scenario's dimension.
    fn visit<const N: usize>(self, scenario: TypedScenario<'_, N>) -> Self::Output;
}

/// A [`Scenario`] seen at its dimension `N` (only [`Scenario::visit`] makes
/// one). Dereferences to the [`Scenario`] for everything that is not a
/// position.
#[derive(Clone, Copy)]
pub struct TypedScenario<'a, const N: usize> {
    scenario: &'a Scenario,
    positions: &'a Positions<N>,
    physics: fn(&PhysicsSetup<N>) -> BoxedPhysics<N>,
}

impl<const N: usize> std::fmt::Debug for TypedScenario<'_, N> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TypedScenario")
            .field("file", &self.scenario.file())
            .field("dimension", &N)
            .finish_non_exhaustive()
    }
}

impl<const N: usize> std::ops::Deref for TypedScenario<'_, N> {
    type Target = Scenario;
    fn deref(&self) -> &Scenario {
        self.scenario
    }
}

impl<'a, const N: usize> TypedScenario<'a, N> {
    pub(crate) fn new(
        scenario: &'a Scenario,
        positions: &'a Positions<N>,
        physics: fn(&PhysicsSetup<N>) -> BoxedPhysics<N>,
    ) -> Self {
        TypedScenario {
            scenario,
            positions,
            physics,
        }
    }

    /// The untyped scenario.
    pub fn scenario(&self) -> &'a Scenario {
        self.scenario
    }

    /// The target position.
    pub fn target(&self) -> SVector<f64, N> {
        self.positions.target
    }

    /// The mean of the robot's start belief.
    pub fn robot_mean(&self) -> SVector<f64, N> {
        self.positions.robot_mean
    }

    /// The obstacles' belief means, scenario order.
    pub fn obstacle_means(&self) -> &'a [SVector<f64, N>] {
        &self.positions.obstacle_means
    }

    /// The true positions when `[truth] mode = "given"`.
    pub fn given_truth(&self) -> Option<&'a GivenTruth<N>> {
        self.positions.given_truth.as_ref()
    }

    /// The robot's full start covariance, when the file gives one (`cov`,
    /// or `std` per axis with unequal entries).
    pub fn robot_covariance(&self) -> Option<SMatrix<f64, N, N>> {
        self.positions.robot_covariance
    }

    /// Each obstacle's full covariance (`None` where isotropic).
    pub fn obstacle_covariances(&self) -> &'a [Option<SMatrix<f64, N, N>>] {
        &self.positions.obstacle_covariances
    }

    /// The prior belief: start means and deviations (or covariances) of
    /// the file.
    pub fn prior_belief(&self) -> Belief<N> {
        let body = |mean: SVector<f64, N>, std: f64, covariance: Option<SMatrix<f64, N, N>>| {
            match covariance {
                None => BodyBelief::new(mean, std),
                Some(covariance) => BodyBelief::with_covariance(mean, covariance),
            }
        };
        Belief {
            robot: body(
                self.robot_mean(),
                self.scenario.robot().std,
                self.robot_covariance(),
            ),
            obstacles: self
                .obstacle_means()
                .iter()
                .zip(self.scenario.obstacles())
                .zip(self.obstacle_covariances())
                .map(|((mean, spec), covariance)| body(*mean, spec.std, *covariance))
                .collect(),
        }
    }

    /// The controller's configuration for field `kind` with exponent `k`.
    pub fn controller_config(&self, kind: ControllerKind, k: f64) -> ControllerConfig<N> {
        ControllerConfig::from_scenario(self, kind, k)
    }

    /// The `pnf-core` scene a run's controller starts from: the prior
    /// belief, the scenario's threshold, exponent `k` (for `kind` the same
    /// scene; the NF reads the deviations as inflations).
    pub fn prior_scene(&self, kind: ControllerKind, k: f64) -> Scene<N> {
        self.controller_config(kind, k).scene(&self.prior_belief())
    }

    /// The per-instant levels a run of `kind` with exponent `k` uses: the
    /// file's Δ or c, or for `path_risk = ε` the level found by
    /// [`crate::risk::budget::level_for_budget`] (uniform) or the levels of
    /// [`crate::risk::allocation::allocate`] (optimized) — a search of
    /// plans and tube measures; do it once per study, not per trial.
    pub fn resolve_levels(
        &self,
        kind: ControllerKind,
        k: f64,
    ) -> Result<crate::controller::ControllerLevels, crate::error::SimError> {
        match self.scenario.controller().threshold {
            super::ThresholdSpec::PathRisk { budget, allocation } => Ok(
                crate::risk::budget::levels_for_budget(self, kind, k, budget, allocation)?.levels,
            ),
            other => Ok(crate::controller::ControllerLevels::uniform(
                crate::controller::threshold_of(other),
            )),
        }
    }

    /// Builds the physics world for `setup` (rapier2d for N = 2, rapier3d
    /// for N = 3).
    pub(crate) fn build_physics(&self, setup: &PhysicsSetup<N>) -> BoxedPhysics<N> {
        (self.physics)(setup)
    }
}
