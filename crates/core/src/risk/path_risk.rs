//! Risk of a whole path against several obstacles.
//!
//! Obstacle `i` contributes `P_i = P(c_i − e ∈ T_i)` with variance
//! `s_i² = σ_i² + σ_e²` ([`super`] docs). Treating the obstacles as
//! independent (their centres are; the common robot offset `e` couples
//! them, so this is the usual approximation) the joint risk is
//! `1 − Π(1 − P_i)`, computed as `−expm1(Σ ln(1 − P_i))` with each
//! `ln(1 − P_i)` taken from the directly computed complement, and the
//! union bound `min(1, Σ P_i)` holds without any independence.

use super::{
    RiskError, TubeOptions, TubeProbability, check_non_negative, check_path, check_vector, invalid,
    tube_probability_with,
};
use crate::probability::{CollisionProbability, collision_probability};
use nalgebra::{SMatrix, SVector};

/// One obstacle as the risk sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RiskObstacle<const N: usize> {
    /// Mean centre `μ_i`.
    pub mean: SVector<f64, N>,
    /// Per-axis variance of the centre, `σ_i² ≥ 0`.
    pub variance: f64,
    /// Combined radius `R_i = r_r + r_i ≥ 0`.
    pub radius: f64,
}

/// The risk of a path.
#[derive(Debug, Clone, PartialEq)]
pub struct PathRisk {
    /// `P_i` (with complement and error estimate) per obstacle, in order.
    pub obstacles: Vec<TubeProbability>,
    /// `1 − Π(1 − P_i)`: some collision, obstacles independent.
    pub joint: f64,
    /// `Π(1 − P_i)`: no collision, computed directly.
    pub joint_complement: f64,
    /// `min(1, Σ P_i)`, an upper bound on the collision probability.
    pub union_bound: f64,
    /// `Σ` of the per-obstacle error estimates (bounds the error of
    /// `joint`, `joint_complement` and `union_bound` to first order).
    pub error_estimate: f64,
}

fn check_obstacles<const N: usize>(
    obstacles: &[RiskObstacle<N>],
    offset_variance: f64,
) -> Result<(), RiskError> {
    check_non_negative("offset_variance", offset_variance)?;
    for (i, o) in obstacles.iter().enumerate() {
        check_vector(&format!("obstacles[{i}].mean"), &o.mean)?;
        check_non_negative(&format!("obstacles[{i}].variance"), o.variance)?;
        check_non_negative(&format!("obstacles[{i}].radius"), o.radius)?;
        let total = o.variance + offset_variance;
        if !total.is_finite() {
            return Err(invalid(
                format!("obstacles[{i}].variance + offset_variance"),
                "finite",
                total,
            ));
        }
    }
    Ok(())
}

/// The path risk with the default [`TubeOptions`]: for each obstacle the
/// tube probability with radius `R_i` and variance `σ_i² + offset_variance`
/// (`σ_e²`), then the joint risk and the union bound.
///
/// Fails on an empty or non-finite path, an invalid obstacle (the error
/// names it, e.g. `obstacles[2].variance`) or `N ∉ {2, 3}`. No obstacles:
/// joint risk 0.
///
/// ```
/// use nalgebra::Vector2;
/// use pnf_core::risk::{RiskObstacle, path_risk};
/// let path = [Vector2::new(0.0, 0.0), Vector2::new(10.0, 0.0)];
/// let obstacles = [
///     RiskObstacle { mean: Vector2::new(3.0, 2.0), variance: 0.5, radius: 1.0 },
///     RiskObstacle { mean: Vector2::new(7.0, -2.5), variance: 0.5, radius: 1.0 },
/// ];
/// let risk = path_risk(&path, &obstacles, 0.1).unwrap();
/// let sum: f64 = risk.obstacles.iter().map(|p| p.probability).sum();
/// assert!(risk.joint <= risk.union_bound && (risk.union_bound - sum).abs() < 1e-15);
/// ```
pub fn path_risk<const N: usize>(
    path: &[SVector<f64, N>],
    obstacles: &[RiskObstacle<N>],
    offset_variance: f64,
) -> Result<PathRisk, RiskError> {
    path_risk_with(path, obstacles, offset_variance, &TubeOptions::default())
}

/// [`path_risk`] with explicit [`TubeOptions`].
pub fn path_risk_with<const N: usize>(
    path: &[SVector<f64, N>],
    obstacles: &[RiskObstacle<N>],
    offset_variance: f64,
    options: &TubeOptions,
) -> Result<PathRisk, RiskError> {
    check_path(path)?;
    check_obstacles(obstacles, offset_variance)?;
    let mut per_obstacle = Vec::with_capacity(obstacles.len());
    for o in obstacles {
        per_obstacle.push(tube_probability_with(
            path,
            o.radius,
            &o.mean,
            o.variance + offset_variance,
            options,
        )?);
    }
    Ok(combine(per_obstacle))
}

/// One obstacle with a full covariance of its centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RiskObstacleCov<const N: usize> {
    /// Mean centre `μ_i`.
    pub mean: SVector<f64, N>,
    /// Covariance of the centre `Σ_i` (symmetric positive semi-definite).
    pub covariance: SMatrix<f64, N, N>,
    /// Combined radius `R_i = r_r + r_i ≥ 0`.
    pub radius: f64,
}

/// [`path_risk_with`] for beliefs with full covariances: obstacle `i`'s
/// centre `N(μ_i, Σ_i)`, the robot's common offset `N(0, Σ_e)`; each tube
/// measure is of `N(μ_i, Σ_i + Σ_e)`
/// ([`tube_probability_cov`](super::tube_probability_cov)), combined as in
/// [`path_risk_with`]. Fails like both (the error names the obstacle's
/// covariance entry).
pub fn path_risk_cov<const N: usize>(
    path: &[SVector<f64, N>],
    obstacles: &[RiskObstacleCov<N>],
    offset_covariance: &SMatrix<f64, N, N>,
    options: &TubeOptions,
) -> Result<PathRisk, RiskError> {
    check_path(path)?;
    super::covariance::check_covariance("offset_covariance", offset_covariance)?;
    let mut per_obstacle = Vec::with_capacity(obstacles.len());
    for (i, o) in obstacles.iter().enumerate() {
        check_vector(&format!("obstacles[{i}].mean"), &o.mean)?;
        check_non_negative(&format!("obstacles[{i}].radius"), o.radius)?;
        super::covariance::check_covariance(&format!("obstacles[{i}].covariance"), &o.covariance)?;
        let total = o.covariance + offset_covariance;
        per_obstacle.push(super::tube_probability_cov(
            path, o.radius, &o.mean, &total, options,
        )?);
    }
    Ok(combine(per_obstacle))
}

/// The joint risk, its complement and the union bound of per-obstacle
/// tube probabilities (module docs).
fn combine(per_obstacle: Vec<TubeProbability>) -> PathRisk {
    let mut log_none = 0.0;
    let mut sum = 0.0;
    let mut error_estimate = 0.0;
    for p in &per_obstacle {
        log_none += if p.probability < 0.5 {
            (-p.probability).ln_1p()
        } else {
            p.complement.ln()
        };
        sum += p.probability;
        error_estimate += p.error_estimate;
    }
    PathRisk {
        obstacles: per_obstacle,
        // `0.0 −` (not unary minus): no obstacle gives +0, not −0.
        joint: 0.0 - log_none.exp_m1(),
        joint_complement: log_none.exp(),
        union_bound: sum.min(1.0),
        error_estimate,
    }
}

/// The probability that the robot at `start` already overlaps `obstacle`:
/// `F_N(|start − μ_i|; R_i, σ_i² + offset_variance)`
/// ([`collision_probability`]), with its complement and derivative.
///
/// Fails on non-finite input or a negative radius or variance.
pub fn start_overlap_probability<const N: usize>(
    start: &SVector<f64, N>,
    obstacle: &RiskObstacle<N>,
    offset_variance: f64,
) -> Result<CollisionProbability, RiskError> {
    check_vector("start", start)?;
    check_obstacles(std::slice::from_ref(obstacle), offset_variance)?;
    Ok(collision_probability(
        N as u32,
        (start - obstacle.mean).norm(),
        obstacle.radius,
        obstacle.variance + offset_variance,
    )?)
}
