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
use nalgebra::SVector;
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
        Ok(())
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
