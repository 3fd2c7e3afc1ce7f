//! What the controller knows besides the belief: [`ControllerConfig`]
//! (geometry, target, threshold, exponent, speed limits; no truth) and the
//! Δ-regions that its threshold puts around each obstacle.

use nalgebra::SVector;
use pnf_core::field::{ObstacleBelief, Robot, Scene, SceneCovariances};
use pnf_core::threshold::{Threshold, level_radius};

use crate::belief::Belief;
use crate::scenario::{ControllerKind, CovarianceModel, ThresholdSpec, TypedScenario};
use pnf_core::probability::collision_probability;

/// Everything the controller needs besides the belief: geometry, target,
/// threshold, exponent and speed limits. Contains no truth.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerConfig<const N: usize> {
    /// PNF or NF.
    pub kind: ControllerKind,
    /// The resolved exponent `k >= 1`.
    pub k: f64,
    /// The free-space threshold (of the world boundary, and of every
    /// obstacle unless `obstacle_thresholds` gives its own).
    pub threshold: Threshold,
    /// A risk allocation's per-obstacle thresholds (scenario order), or
    /// `None`.
    pub obstacle_thresholds: Option<Vec<Threshold>>,
    /// World radius.
    pub world_radius: f64,
    /// Robot radius.
    pub robot_radius: f64,
    /// Obstacle radii, scenario order.
    pub obstacle_radii: Vec<f64>,
    /// The target.
    pub target: SVector<f64, N>,
    /// Largest speed.
    pub speed_limit: f64,
    /// Distance to the target below which the speed falls linearly.
    pub slow_radius: f64,
    /// The control period (the simulation's time step): the commanded
    /// step `v dt` is what the line search checks.
    pub time_step: f64,
    /// Which STD the NF's inflation is measured in.
    pub nf_inflation: pnf_core::field::NfInflation,
    /// The exact covariance of anisotropic beliefs, or the paper's
    /// `λ_max I` substitute.
    pub covariance_model: CovarianceModel,
}

impl<const N: usize> ControllerConfig<N> {
    /// The belief-side settings of `scenario` with exponent `k` and field
    /// `kind`.
    pub fn from_scenario(scenario: &TypedScenario<'_, N>, kind: ControllerKind, k: f64) -> Self {
        ControllerConfig {
            kind,
            k,
            threshold: threshold_of(scenario.controller().threshold),
            obstacle_thresholds: None,
            world_radius: scenario.world_radius(),
            robot_radius: scenario.robot().radius,
            obstacle_radii: scenario.obstacles().iter().map(|o| o.radius).collect(),
            target: scenario.target(),
            speed_limit: scenario.robot().speed_limit,
            slow_radius: scenario.controller().slow_radius,
            time_step: scenario.simulation().time_step,
            nf_inflation: scenario.controller().nf_inflation,
            covariance_model: scenario.controller().covariance_model,
        }
    }

    /// The `pnf-core` scene for `belief` (obstacle radii from the config).
    pub fn scene(&self, belief: &Belief<N>) -> Scene<N> {
        Scene {
            world_radius: self.world_radius,
            robot: Robot {
                radius: self.robot_radius,
                std: belief.robot.std(),
            },
            obstacles: belief
                .obstacles
                .iter()
                .zip(&self.obstacle_radii)
                .map(|(b, &radius)| ObstacleBelief {
                    mean: b.mean,
                    radius,
                    std: b.std(),
                })
                .collect(),
            target: self.target,
            threshold: self.threshold,
            obstacle_thresholds: self.obstacle_thresholds.clone(),
            k: self.k,
            // Only anisotropic beliefs carry covariances into the scene, so
            // isotropic runs build exactly the scenes they always did. With
            // the `λ_max I` substitute they carry none either: every `std`
            // above is already `√λ_max` (`BodyBelief::with_covariance`).
            covariances: (belief.is_anisotropic()
                && self.covariance_model == CovarianceModel::Exact)
                .then(|| SceneCovariances {
                    robot: belief.robot.covariance,
                    obstacles: belief.obstacles.iter().map(|o| o.covariance).collect(),
                }),
        }
    }
}

impl<const N: usize> ControllerConfig<N> {
    /// The same configuration steering by `levels`.
    pub fn with_levels(mut self, levels: &ControllerLevels) -> Self {
        self.threshold = levels.threshold;
        self.obstacle_thresholds = levels.obstacle_thresholds.clone();
        self
    }

    /// The levels this configuration steers by.
    pub fn levels(&self) -> ControllerLevels {
        ControllerLevels {
            threshold: self.threshold,
            obstacle_thresholds: self.obstacle_thresholds.clone(),
        }
    }

    /// The threshold of obstacle `index`'s term.
    pub fn obstacle_threshold(&self, index: usize) -> Threshold {
        self.obstacle_thresholds
            .as_ref()
            .and_then(|t| t.get(index).copied())
            .unwrap_or(self.threshold)
    }

    /// The radius of obstacle `index`'s Δ-region for the combined offset
    /// variance `variance` (robot + obstacle): the distance from the
    /// obstacle's mean at which its collision probability reaches the
    /// obstacle's own level. `None` if the obstacle never binds (or the
    /// index or variance is invalid).
    pub fn delta_region_radius(&self, index: usize, variance: f64) -> Option<f64> {
        let radius = self.robot_radius + self.obstacle_radii.get(index)?;
        let level = self
            .obstacle_threshold(index)
            .obstacle_level(N as u32, radius, variance)
            .ok()?;
        level_radius(N as u32, radius, variance, level)
            .ok()
            .flatten()
    }
}

/// The per-instant levels a controller steers by: one threshold for the
/// world and every obstacle, or (an optimized risk allocation,
/// [`crate::risk::allocation`]) one per obstacle beside the world's.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerLevels {
    /// The world boundary's threshold, and every obstacle's without its
    /// own.
    pub threshold: Threshold,
    /// One threshold per obstacle (scenario order), or `None`.
    pub obstacle_thresholds: Option<Vec<Threshold>>,
}

impl ControllerLevels {
    /// One threshold for everything.
    pub fn uniform(threshold: Threshold) -> Self {
        ControllerLevels {
            threshold,
            obstacle_thresholds: None,
        }
    }
}

/// The free-set boundaries of a changing belief, per obstacle: the radius
/// around the believed mean where the controller's free set ends and the
/// per-instant collision probability there (the obstacle's own level).
/// For the PNF that is the Δ-region (`p_i = ℓ_i`: Δ, or the p-level of a
/// confidence c), recomputed only for obstacles whose combined variance
/// changed (a root solve each); for the NF it is the inflated disc
/// `R_i + z_i s_i` (rebuilt when any variance changes: the uniform margin
/// depends on all of them) and the probability at its edge. A PNF
/// obstacle whose offset has a full covariance has no radius (its
/// Δ-region is not a ball; the log draws its covariance ellipse instead).
#[derive(Debug, Clone, Default)]
pub struct DeltaRegions {
    radii: Vec<Option<f64>>,
    levels: Vec<Option<f64>>,
    variances: Vec<f64>,
}

impl DeltaRegions {
    /// No radii yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// The boundary radii for `belief` under `config` (scenario order).
    pub fn update<const N: usize>(
        &mut self,
        config: &ControllerConfig<N>,
        belief: &Belief<N>,
    ) -> &[Option<f64>] {
        let count = belief.obstacles.len();
        if self.radii.len() != count {
            self.radii = vec![None; count];
            self.levels = vec![None; count];
            self.variances = vec![f64::NAN; count];
        }
        let changed: Vec<bool> = belief
            .obstacles
            .iter()
            .zip(&self.variances)
            .map(|(o, v)| (belief.robot.variance + o.variance).to_bits() != v.to_bits())
            .collect();
        if !changed.iter().any(|&c| c) {
            return &self.radii;
        }
        let nf = match config.kind {
            ControllerKind::Nf => {
                pnf_core::field::NfField::with_inflation(&config.scene(belief), config.nf_inflation)
                    .ok()
                    .map(|field| field.inflated_radii())
            }
            ControllerKind::Pnf => None,
        };
        for (index, obstacle) in belief.obstacles.iter().enumerate() {
            let variance = belief.robot.variance + obstacle.variance;
            let combined =
                config.robot_radius + config.obstacle_radii.get(index).copied().unwrap_or(0.0);
            match &nf {
                Some(radii) => {
                    let radius = radii.get(index).copied();
                    self.radii[index] = radius;
                    self.levels[index] = radius.and_then(|r| {
                        collision_probability(N as u32, r, combined, variance)
                            .ok()
                            .map(|p| p.probability)
                    });
                }
                None if changed[index] => {
                    // A full covariance's Δ-region is no ball: no radius.
                    let anisotropic =
                        belief.robot.covariance.is_some() || obstacle.covariance.is_some();
                    self.radii[index] = if anisotropic {
                        None
                    } else {
                        config.delta_region_radius(index, variance)
                    };
                    self.levels[index] = config
                        .obstacle_threshold(index)
                        .obstacle_level(N as u32, combined, variance)
                        .ok();
                }
                None => {}
            }
            self.variances[index] = variance;
        }
        &self.radii
    }

    /// The radii last computed.
    pub fn radii(&self) -> &[Option<f64>] {
        &self.radii
    }

    /// Each obstacle's own level last computed: the per-instant collision
    /// probability on its boundary (`None` where there is none).
    pub fn levels(&self) -> &[Option<f64>] {
        &self.levels
    }
}

/// The scenario's threshold as a `pnf-core` [`Threshold`].
///
/// A path-risk budget ε has no per-instant level of its own until
/// [`crate::risk::budget`] finds one; here it stands for
/// `MaxCollisionProbability(ε)`, the label the search starts from. Runs
/// and predictions replace it with the level found
/// ([`crate::scenario::TypedScenario::resolve_levels`]).
pub fn threshold_of(spec: ThresholdSpec) -> Threshold {
    match spec {
        ThresholdSpec::MaxCollisionProbability(delta)
        | ThresholdSpec::PathRisk { budget: delta, .. } => {
            Threshold::MaxCollisionProbability(delta)
        }
        ThresholdSpec::Confidence(c) => Threshold::Confidence(c),
    }
}
