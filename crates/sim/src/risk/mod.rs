//! Path-level risk: what a trial's failure rate measures, predicted before
//! the run (docs/risk.md, docs/math.md §8).
//!
//! A trial fails when the true robot ball ever overlaps a true obstacle
//! ball. For a static obstacle whose true centre `c_i ~ N(μ_i, σ_i² I)` is
//! drawn once, the per-instant events along one path are perfectly
//! correlated: the path's risk from obstacle `i` is the Gaussian measure of
//! the swept tube `T_i = path ⊕ ball(R_i)`, `R_i = r_r + r_i`, under
//! `N(μ_i, (σ_i² + σ_e²) I)` with `σ_e` the robot's common offset from its
//! believed path ([`pnf_core::risk`]). [`predict`]:
//!
//! 1. plans with the core planner on the belief the controller will act on
//!    ([`planning`]: prior obstacles, the robot's mid-run estimator
//!    variance), at the run's own threshold, `k` and field kind;
//! 2. measures each obstacle's tube with `σ_e² =` that robot variance;
//! 3. reports the joint risk `1 − Π(1 − P_i)` (obstacles independent), the
//!    union bound, the probability that the true start already overlaps an
//!    obstacle (prior robot and obstacle variances), and the largest
//!    per-instant believed probability along the plan beside the nominal
//!    threshold.
//!
//! [`budget`] inverts it: the per-instant level whose plan meets a
//! path-risk budget ε (`[controller] path_risk = ε`).

pub mod allocation;
pub mod budget;
pub mod planning;

use nalgebra::SVector;
use pnf_core::field::{NfField, PnfField, Scene};
use pnf_core::planner::{Path, PlannerOptions, StopReason, plan};
use pnf_core::risk::{
    RiskObstacle, RiskObstacleCov, TubeMethod, TubeOptions, path_risk_cov, path_risk_with,
    start_overlap_probability,
};
use pnf_core::threshold::Threshold;
use serde::Serialize;

use crate::controller::{ControllerLevels, threshold_of};
use crate::error::SimError;
use crate::scenario::{ControllerKind, ThresholdSpec, TypedScenario};

/// A path-risk prediction for one controller.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RiskPrediction {
    /// The field that steers.
    pub controller: ControllerKind,
    /// The exponent.
    pub k: f64,
    /// The per-instant levels the controller uses (for a path-risk
    /// budget: the levels found).
    #[serde(skip)]
    pub levels: ControllerLevels,
    /// Their mode, `max_collision_probability` or `confidence`.
    pub threshold_mode: &'static str,
    /// The world boundary's value (Δ or c), and every obstacle's unless
    /// `obstacle_levels` is given; for the NF, `Δ` sets the inflation
    /// `z = Φ⁻¹(1 − Δ/2)` and `c` sets `z = Φ⁻¹((1 + c)/2)`.
    pub threshold_value: f64,
    /// Under an optimized risk allocation, each obstacle's own Δ_i.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub obstacle_levels: Option<Vec<f64>>,
    /// The robot STD the plan was made with (its mid-run estimator STD).
    pub planning_robot_std: f64,
    /// How the plan ended.
    pub plan_stop: String,
    /// The plan's length.
    pub plan_length: f64,
    /// Points of the plan.
    pub plan_points: usize,
    /// `1 − Π(1 − P_i)`: the predicted probability that the run collides.
    pub path_risk: f64,
    /// `min(1, Σ P_i)`.
    pub union_bound: f64,
    /// `P_i` per obstacle.
    pub per_obstacle: Vec<f64>,
    /// Bound on the quadrature error of `path_risk`.
    pub quadrature_error: f64,
    /// Probability that the true start already overlaps some obstacle.
    pub start_overlap: f64,
    /// Largest believed per-instant collision probability along the plan.
    pub max_instant_probability: f64,
}

/// The tube quadrature's settings for predictions: a relative tolerance of
/// 1e-3 of `min(P, 1 − P)` (the prediction is compared with failure rates
/// known to ±0.5 points at best, so 1e-3·P is ample), which keeps the ray
/// fallback of curved 3-D paths to well under a second.
pub const PREDICTION_TOLERANCE: TubeOptions = TubeOptions {
    relative_tolerance: 1e-3,
    max_panels: 20_000,
    max_rays: 2_000_000,
    method: TubeMethod::Auto,
};

/// The plan a prediction is made on.
pub(crate) fn planning_path<const N: usize>(
    scene: &Scene<N>,
    start: &SVector<f64, N>,
    kind: ControllerKind,
    inflation: pnf_core::field::NfInflation,
    tolerance: f64,
) -> Result<Path<N>, SimError> {
    let step = (scene.world_radius / 500.0).min(0.1 * scene.robot.radius.max(1e-3));
    let options = PlannerOptions {
        step,
        goal_tolerance: step.min(tolerance),
        max_steps: 200_000,
        ..PlannerOptions::default()
    };
    let planned = match kind {
        ControllerKind::Pnf => plan(&PnfField::new(scene)?, start, &options),
        ControllerKind::Nf => plan(&NfField::with_inflation(scene, inflation)?, start, &options),
    };
    Ok(planned?)
}

/// The controller's plan on `belief`: the gradient flow of its own field
/// (PNF, or the NF with its inflation) from the believed robot position to
/// the target, at most `max_steps` steps of `world_radius / 500` (capped at
/// a tenth of the robot radius). This is the "planned path" a viewer draws;
/// it ends early at a critical point or the step limit.
///
/// Fails when the field cannot be built on `belief` (e.g. an invalid scene).
pub fn plan_on_belief<const N: usize>(
    config: &crate::controller::ControllerConfig<N>,
    belief: &crate::belief::Belief<N>,
    max_steps: usize,
) -> Result<Path<N>, SimError> {
    let scene = config.scene(belief);
    let step = (scene.world_radius / 500.0).min(0.1 * scene.robot.radius.max(1e-3));
    let options = PlannerOptions {
        step,
        goal_tolerance: step,
        max_steps,
        ..PlannerOptions::default()
    };
    let start = belief.robot.mean;
    let planned = match config.kind {
        ControllerKind::Pnf => plan(&PnfField::new(&scene)?, &start, &options),
        ControllerKind::Nf => plan(
            &NfField::with_inflation(&scene, config.nf_inflation)?,
            &start,
            &options,
        ),
    };
    Ok(planned?)
}

/// The levels a study of `kind` with exponent `k` runs with, and the
/// prediction at them: for a path-risk budget the search's own (an error
/// if no level meets the budget), otherwise a prediction at the file's
/// threshold (`None` if no plan can be made there).
pub fn levels_and_prediction<const N: usize>(
    scenario: &TypedScenario<'_, N>,
    kind: ControllerKind,
    k: f64,
) -> Result<(ControllerLevels, Option<RiskPrediction>), SimError> {
    match scenario.controller().threshold {
        ThresholdSpec::PathRisk { budget, allocation } => {
            let prediction = budget::levels_for_budget(scenario, kind, k, budget, allocation)?;
            Ok((prediction.levels.clone(), Some(prediction)))
        }
        other => {
            let levels = ControllerLevels::uniform(threshold_of(other));
            let prediction = predict(scenario, kind, k, &levels).ok();
            Ok((levels, prediction))
        }
    }
}

/// Predicts the path risk of `scenario` run by `kind` with exponent `k`
/// and per-instant `levels` (see the module documentation).
pub fn predict<const N: usize>(
    scenario: &TypedScenario<'_, N>,
    kind: ControllerKind,
    k: f64,
    levels: &ControllerLevels,
) -> Result<RiskPrediction, SimError> {
    predict_on(
        scenario,
        kind,
        k,
        levels,
        &planning::planning_belief(scenario),
    )
}

/// [`predict`] on a given planning `belief`.
pub(crate) fn predict_on<const N: usize>(
    scenario: &TypedScenario<'_, N>,
    kind: ControllerKind,
    k: f64,
    levels: &ControllerLevels,
    belief: &crate::belief::Belief<N>,
) -> Result<RiskPrediction, SimError> {
    let anisotropic = scenario.is_anisotropic() || belief.is_anisotropic();
    let config = scenario.controller_config(kind, k).with_levels(levels);
    let threshold = levels.threshold;
    let scene = config.scene(belief);
    let start = scenario.robot_mean();
    let path = planning_path(
        &scene,
        &start,
        kind,
        config.nf_inflation,
        scenario.target_tolerance(),
    )?;
    let obstacles = risk_obstacles(scenario);
    let offset_variance = belief.robot.variance;
    // The planner's small steps are far denser than the tube needs: keep
    // the points that a chord tolerance of 1e-3·R_min would lose (the
    // tube of the simplified path is within that distance of the exact
    // one; its measure moves by far less than the quadrature tolerance
    // of the risk issue, 0.5 points).
    let smallest = obstacles
        .iter()
        .map(|o| o.radius)
        .fold(f64::INFINITY, f64::min);
    let simplified = simplify(&path.points, 1e-3 * smallest.min(scene.world_radius));
    let prior_robot = scenario.prior_belief().robot;
    let (risk, start_overlap) = if anisotropic {
        // Full covariances: the tube measure of N(μ_i, Σ_i + Σ_e), the
        // start overlap as the one-point tube (the ball) of the prior.
        let with_covariance: Vec<RiskObstacleCov<N>> = obstacles
            .iter()
            .zip(&belief.obstacles)
            .map(|(o, b)| RiskObstacleCov {
                mean: o.mean,
                covariance: b.covariance_matrix(),
                radius: o.radius,
            })
            .collect();
        let risk = path_risk_cov(
            &simplified,
            &with_covariance,
            &belief.robot.covariance_matrix(),
            &PREDICTION_TOLERANCE,
        )?;
        let at_start = path_risk_cov(
            &[start],
            &with_covariance,
            &prior_robot.covariance_matrix(),
            &PREDICTION_TOLERANCE,
        )?;
        (risk, at_start.joint)
    } else {
        let risk = path_risk_with(
            &simplified,
            &obstacles,
            offset_variance,
            &PREDICTION_TOLERANCE,
        )?;
        let mut none = 1.0;
        for obstacle in &obstacles {
            let p = start_overlap_probability(&start, obstacle, prior_robot.variance)?;
            none *= p.complement;
        }
        (risk, 1.0 - none)
    };
    Ok(RiskPrediction {
        controller: kind,
        k,
        levels: levels.clone(),
        threshold_mode: threshold_key(threshold),
        threshold_value: threshold.value(),
        obstacle_levels: levels
            .obstacle_thresholds
            .as_ref()
            .map(|t| t.iter().map(Threshold::value).collect()),
        planning_robot_std: offset_variance.sqrt(),
        plan_stop: stop_word(path.stop).to_string(),
        plan_length: path.length,
        plan_points: path.points.len(),
        path_risk: risk.joint,
        union_bound: risk.union_bound,
        per_obstacle: risk.obstacles.iter().map(|o| o.probability).collect(),
        quadrature_error: risk.error_estimate,
        start_overlap,
        max_instant_probability: path.max_collision_probability,
    })
}

/// The scenario-file key of a per-instant threshold
/// (`max_collision_probability` or `confidence`).
pub fn threshold_key(threshold: Threshold) -> &'static str {
    match threshold {
        Threshold::MaxCollisionProbability(_) => "max_collision_probability",
        Threshold::Confidence(_) => "confidence",
    }
}

/// The obstacles as the risk sees them: prior means and variances, radii
/// combined with the robot's.
pub(crate) fn risk_obstacles<const N: usize>(
    scenario: &TypedScenario<'_, N>,
) -> Vec<RiskObstacle<N>> {
    scenario
        .obstacle_means()
        .iter()
        .zip(scenario.obstacles())
        .map(|(mean, spec)| RiskObstacle {
            mean: *mean,
            variance: spec.std * spec.std,
            radius: scenario.robot().radius + spec.radius,
        })
        .collect()
}

/// Ramer–Douglas–Peucker: the sub-polyline whose every dropped point lies
/// within `tolerance` of the kept chord (iterative, end points kept).
pub fn simplify<const N: usize>(
    points: &[SVector<f64, N>],
    tolerance: f64,
) -> Vec<SVector<f64, N>> {
    if points.len() < 3 || tolerance.is_nan() || tolerance <= 0.0 {
        return points.to_vec();
    }
    let mut keep = vec![false; points.len()];
    keep[0] = true;
    keep[points.len() - 1] = true;
    let mut stack = vec![(0usize, points.len() - 1)];
    while let Some((first, last)) = stack.pop() {
        let (a, b) = (points[first], points[last]);
        let ab = b - a;
        let length2 = ab.norm_squared();
        let mut farthest = (0.0, first);
        for (offset, p) in points[first + 1..last].iter().enumerate() {
            let t = if length2 > 0.0 {
                ((p - a).dot(&ab) / length2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let distance = (p - (a + ab * t)).norm();
            if distance > farthest.0 {
                farthest = (distance, first + 1 + offset);
            }
        }
        if farthest.0 > tolerance {
            keep[farthest.1] = true;
            stack.push((first, farthest.1));
            stack.push((farthest.1, last));
        }
    }
    points
        .iter()
        .zip(keep)
        .filter_map(|(p, k)| k.then_some(*p))
        .collect()
}

fn stop_word(stop: StopReason) -> &'static str {
    match stop {
        StopReason::Reached => "reached",
        StopReason::CriticalPoint => "critical_point",
        StopReason::LeftFreeSet => "left_free_set",
        StopReason::StepLimit => "step_limit",
    }
}
