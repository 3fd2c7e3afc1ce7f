//! Scene description shared by the PNF and NF fields, generic over the
//! dimension `N` (2 = discs, 3 = spheres; any `N ≥ 1` works).
//!
//! A scene is the world ball of radius `ρ_0` centred at the origin, the
//! robot (radius `r_r`, isotropic position STD `σ_r`; its mean is the query
//! point `q`), obstacle beliefs (mean `q_i`, radius `r_i`, STD `σ_i`), the
//! target `q_d`, the [`Threshold`] and the PNF exponent `k`
//! (the notation of docs/math.md §1). [`Scene::validate`] rejects every bad number
//! with an error naming the field and the value, e.g.
//! `obstacles[2].std must be >= 0, got -1`.

use crate::threshold::Threshold;
use nalgebra::{SMatrix, SVector, SymmetricEigen};
use thiserror::Error;

/// Gaussian belief about an obstacle: a ball of `radius` whose centre is
/// distributed as `N(mean, std² I_N)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleBelief<const N: usize> {
    /// Mean position of the centre.
    pub mean: SVector<f64, N>,
    /// Radius, `> 0`.
    pub radius: f64,
    /// Isotropic position standard deviation, `>= 0`.
    pub std: f64,
}

/// The robot: a ball of `radius` whose centre belief has isotropic standard
/// deviation `std` around the query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Robot {
    /// Radius, `> 0`.
    pub radius: f64,
    /// Isotropic position standard deviation, `>= 0`.
    pub std: f64,
}

/// Full covariances of the beliefs' centres (docs/covariance.md, "Beliefs
/// with covariance"). An entry `None` is the isotropic `std² I` of the
/// body's [`Robot::std`] / [`ObstacleBelief::std`]; an entry `Some(Σ)`
/// replaces it (then `std` must be at least `√λ_max(Σ)`, the isotropic
/// envelope that the NF baseline inflates by and that isotropic-only
/// consumers would read — those refuse such scenes,
/// [`Scene::is_isotropic`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SceneCovariances<const N: usize> {
    /// `Σ_r`, the robot centre's covariance, or `None` (`σ_r² I`).
    pub robot: Option<SMatrix<f64, N, N>>,
    /// `Σ_i` per obstacle (scene order), `None` for `σ_i² I`.
    pub obstacles: Vec<Option<SMatrix<f64, N, N>>>,
}

/// `√λ_max(Σ)` of a symmetric matrix (0 for a negative λ_max).
pub fn envelope_std<const N: usize>(covariance: &SMatrix<f64, N, N>) -> f64 {
    largest_eigenvalue(covariance).max(0.0).sqrt()
}

fn eigenvalues<const N: usize>(covariance: &SMatrix<f64, N, N>) -> Vec<f64> {
    let dynamic = nalgebra::DMatrix::from_column_slice(N, N, covariance.as_slice());
    SymmetricEigen::new(dynamic)
        .eigenvalues
        .iter()
        .copied()
        .collect()
}

/// `Σ` with every eigenvalue below `floor` raised to it, or `None` when
/// none is below (the thin-belief barrier floor of an anisotropic term).
pub(crate) fn floor_eigenvalues<const N: usize>(
    covariance: &SMatrix<f64, N, N>,
    floor: f64,
) -> Option<SMatrix<f64, N, N>> {
    let dynamic = nalgebra::DMatrix::from_column_slice(N, N, covariance.as_slice());
    let eigen = SymmetricEigen::new(dynamic);
    if eigen.eigenvalues.iter().all(|&l| l >= floor) {
        return None;
    }
    let raised = eigen.eigenvalues.map(|l| l.max(floor));
    let v = &eigen.eigenvectors;
    let rebuilt = v * nalgebra::DMatrix::from_diagonal(&raised) * v.transpose();
    let symmetric = (&rebuilt + rebuilt.transpose()) * 0.5;
    Some(SMatrix::<f64, N, N>::from_column_slice(
        symmetric.as_slice(),
    ))
}

fn largest_eigenvalue<const N: usize>(covariance: &SMatrix<f64, N, N>) -> f64 {
    eigenvalues(covariance)
        .into_iter()
        .fold(f64::NEG_INFINITY, f64::max)
}

/// A complete planning scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene<const N: usize> {
    /// `ρ_0`: the world is the ball of this radius at the origin; must
    /// exceed the robot radius.
    pub world_radius: f64,
    /// The robot.
    pub robot: Robot,
    /// Obstacle beliefs (may be empty).
    pub obstacles: Vec<ObstacleBelief<N>>,
    /// `q_d`, the target.
    pub target: SVector<f64, N>,
    /// Where the free set ends: the world boundary's level, and every
    /// obstacle's unless `obstacle_thresholds` gives its own.
    pub threshold: Threshold,
    /// A risk allocation: one threshold per obstacle (scene order), each
    /// replacing `threshold` for that obstacle's term (the PNF's level
    /// `ℓ_i`, the NF's inflation `z_i`). `None`: every obstacle uses
    /// `threshold`.
    pub obstacle_thresholds: Option<Vec<Threshold>>,
    /// The PNF/NF exponent `k >= 1` (real; the paper uses integers).
    pub k: f64,
    /// Full covariances, or `None`: every belief isotropic (the paper's
    /// scenes; the field then never calls the covariance routines).
    pub covariances: Option<SceneCovariances<N>>,
}

/// Finite, symmetric within `1e-12·max|Σ_ij|`, eigenvalues `>= −1e-12·λ_max`.
fn check_covariance<const N: usize>(
    field: &str,
    matrix: &SMatrix<f64, N, N>,
) -> Result<(), SceneError> {
    let error = |message: String| SceneError::Covariance {
        field: field.to_string(),
        message,
    };
    let scale = matrix.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    for row in 0..N {
        for column in 0..N {
            let value = matrix[(row, column)];
            if !value.is_finite() {
                return Err(error(format!(
                    "entry [{row}][{column}] must be finite, got {value}"
                )));
            }
        }
    }
    for row in 0..N {
        for column in row + 1..N {
            let (upper, lower) = (matrix[(row, column)], matrix[(column, row)]);
            if (upper - lower).abs() > 1e-12 * scale {
                return Err(error(format!(
                    "must be symmetric: [{row}][{column}] = {upper} but [{column}][{row}] = {lower}"
                )));
            }
        }
    }
    let values = eigenvalues(matrix);
    let largest = values.iter().copied().fold(0.0_f64, f64::max);
    let smallest = values.iter().copied().fold(f64::INFINITY, f64::min);
    if smallest < -1e-12 * largest.max(f64::MIN_POSITIVE) {
        return Err(error(format!(
            "must be positive semi-definite: eigenvalue {smallest} (largest {largest})"
        )));
    }
    Ok(())
}

/// A scene value that is out of its domain.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SceneError {
    /// `field` must satisfy `requirement` but is `value`.
    #[error("{field} must be {requirement}, got {value}")]
    Invalid {
        /// Path of the field, e.g. `obstacles[2].std` or `target[1]`.
        field: String,
        /// What the value must satisfy, e.g. `>= 0`.
        requirement: String,
        /// The offending value.
        value: f64,
    },
    /// A covariance matrix that is not finite, symmetric and positive
    /// semi-definite, or given where the dimension has no full-covariance
    /// probability.
    #[error("{field}: {message}")]
    Covariance {
        /// Path of the matrix, e.g. `covariances.obstacles[1]`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The dimension `N` must be at least 1.
    #[error("the dimension must be at least 1, got {0}")]
    ZeroDimension(usize),
}

fn invalid(field: impl Into<String>, requirement: impl Into<String>, value: f64) -> SceneError {
    SceneError::Invalid {
        field: field.into(),
        requirement: requirement.into(),
        value,
    }
}

fn finite(field: &str, value: f64) -> Result<(), SceneError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(invalid(field, "finite", value))
    }
}

fn positive(field: &str, value: f64) -> Result<(), SceneError> {
    finite(field, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(invalid(field, "> 0", value))
    }
}

fn non_negative(field: &str, value: f64) -> Result<(), SceneError> {
    finite(field, value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(invalid(field, ">= 0", value))
    }
}

fn finite_vector<const N: usize>(field: &str, v: &SVector<f64, N>) -> Result<(), SceneError> {
    for (j, x) in v.iter().enumerate() {
        finite(&format!("{field}[{j}]"), *x)?;
    }
    Ok(())
}

impl<const N: usize> Scene<N> {
    /// Checks every number: finite; radii `> 0`; STDs `>= 0`; world radius
    /// larger than the robot radius; threshold values in `(0, 1)` (one per
    /// obstacle if `obstacle_thresholds` is given); `k >= 1`.
    /// The first violation is returned, naming its field and value.
    pub fn validate(&self) -> Result<(), SceneError> {
        if N == 0 {
            return Err(SceneError::ZeroDimension(N));
        }
        positive("world_radius", self.world_radius)?;
        positive("robot.radius", self.robot.radius)?;
        non_negative("robot.std", self.robot.std)?;
        if self.world_radius <= self.robot.radius {
            return Err(invalid(
                "world_radius",
                format!("> robot.radius ({})", self.robot.radius),
                self.world_radius,
            ));
        }
        for (i, obstacle) in self.obstacles.iter().enumerate() {
            finite_vector(&format!("obstacles[{i}].mean"), &obstacle.mean)?;
            positive(&format!("obstacles[{i}].radius"), obstacle.radius)?;
            non_negative(&format!("obstacles[{i}].std"), obstacle.std)?;
        }
        finite_vector("target", &self.target)?;
        let value = self.threshold.value();
        let name = self.threshold.field_name();
        finite(name, value)?;
        if !(value > 0.0 && value < 1.0) {
            return Err(invalid(name, "in (0, 1)", value));
        }
        if let Some(thresholds) = &self.obstacle_thresholds {
            if thresholds.len() != self.obstacles.len() {
                return Err(invalid(
                    "obstacle_thresholds.len()",
                    format!("the obstacle count ({})", self.obstacles.len()),
                    thresholds.len() as f64,
                ));
            }
            for (i, threshold) in thresholds.iter().enumerate() {
                let value = threshold.value();
                let key = threshold.field_name().trim_start_matches("threshold.");
                let name = format!("obstacle_thresholds[{i}].{key}");
                finite(&name, value)?;
                if !(value > 0.0 && value < 1.0) {
                    return Err(invalid(name, "in (0, 1)", value));
                }
            }
        }
        finite("k", self.k)?;
        if self.k < 1.0 {
            return Err(invalid("k", ">= 1", self.k));
        }
        if let Some(covariances) = &self.covariances {
            self.validate_covariances(covariances)?;
        }
        Ok(())
    }

    fn validate_covariances(&self, covariances: &SceneCovariances<N>) -> Result<(), SceneError> {
        if covariances.obstacles.len() != self.obstacles.len() {
            return Err(invalid(
                "covariances.obstacles.len()",
                format!("the obstacle count ({})", self.obstacles.len()),
                covariances.obstacles.len() as f64,
            ));
        }
        let bodies = std::iter::once((
            "covariances.robot".to_string(),
            "robot.std".to_string(),
            &covariances.robot,
            self.robot.std,
        ))
        .chain(
            covariances
                .obstacles
                .iter()
                .zip(&self.obstacles)
                .enumerate()
                .map(|(i, (c, o))| {
                    (
                        format!("covariances.obstacles[{i}]"),
                        format!("obstacles[{i}].std"),
                        c,
                        o.std,
                    )
                }),
        );
        for (field, std_field, matrix, std) in bodies {
            let Some(matrix) = matrix else { continue };
            if N != 2 && N != 3 {
                return Err(SceneError::Covariance {
                    field,
                    message: format!("full covariances exist in 2-D and 3-D only, not {N}-D"),
                });
            }
            check_covariance(&field, matrix)?;
            let envelope = envelope_std(matrix);
            if std < envelope * (1.0 - 1e-12) {
                return Err(invalid(
                    std_field,
                    format!(">= sqrt(largest eigenvalue of {field}) = {envelope}"),
                    std,
                ));
            }
        }
        Ok(())
    }

    /// Whether every belief is isotropic (no covariance given). Consumers
    /// that only know isotropic beliefs (the admissibility check and the
    /// paper bound, the path-risk tube) refuse scenes where this is false.
    pub fn is_isotropic(&self) -> bool {
        self.covariances
            .as_ref()
            .is_none_or(|c| c.robot.is_none() && c.obstacles.iter().all(Option::is_none))
    }

    /// `Σ_r`: the robot's covariance (`σ_r² I` without one).
    pub fn robot_covariance(&self) -> SMatrix<f64, N, N> {
        self.covariances
            .as_ref()
            .and_then(|c| c.robot)
            .unwrap_or_else(|| SMatrix::<f64, N, N>::identity() * (self.robot.std * self.robot.std))
    }

    /// `Σ_r + Σ_i`, the covariance of the robot–obstacle offset of
    /// obstacle `i`, when either body has a full covariance (`None` for
    /// two isotropic beliefs, or `i` out of range).
    pub fn offset_covariance(&self, i: usize) -> Option<SMatrix<f64, N, N>> {
        let covariances = self.covariances.as_ref()?;
        let obstacle = self.obstacles.get(i)?;
        let own = covariances.obstacles.get(i).copied().flatten();
        if covariances.robot.is_none() && own.is_none() {
            return None;
        }
        let own =
            own.unwrap_or_else(|| SMatrix::<f64, N, N>::identity() * (obstacle.std * obstacle.std));
        Some(self.robot_covariance() + own)
    }

    /// The robot's own full covariance, when it has one.
    pub fn robot_full_covariance(&self) -> Option<SMatrix<f64, N, N>> {
        self.covariances.as_ref().and_then(|c| c.robot)
    }

    /// The same scene with another exponent `k` (not validated here).
    pub fn with_k(&self, k: f64) -> Self {
        Scene { k, ..self.clone() }
    }

    /// The threshold of obstacle `i`'s term: its entry of
    /// `obstacle_thresholds`, else `threshold`.
    pub fn obstacle_threshold(&self, i: usize) -> Threshold {
        self.obstacle_thresholds
            .as_ref()
            .and_then(|t| t.get(i).copied())
            .unwrap_or(self.threshold)
    }

    /// `R_i = r_r + r_i`, the combined radius of obstacle `i` (`None` if
    /// `i` is out of range).
    pub fn combined_radius(&self, i: usize) -> Option<f64> {
        self.obstacles.get(i).map(|o| self.robot.radius + o.radius)
    }

    /// `s_i² = σ_r² + σ_i²`, the per-axis variance of the robot–obstacle
    /// offset (`None` if `i` is out of range).
    pub fn combined_variance(&self, i: usize) -> Option<f64> {
        self.obstacles
            .get(i)
            .map(|o| self.robot.std * self.robot.std + o.std * o.std)
    }
}
