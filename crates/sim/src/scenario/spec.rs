//! The validated sections of a scenario: plain values whose ranges stage two
//! ([`super::validate`]) has checked. Positions are not here: they live,
//! typed by dimension, in [`super::TypedScenario`].

use serde::Serialize;

/// `[robot]`: the robot ball and its start belief.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobotSpec {
    /// Radius, > 0.
    pub radius: f64,
    /// Per-axis standard deviation of the start belief, >= 0; for a belief
    /// with a full covariance (`cov`, or `std` per axis) its envelope
    /// `√λ_max(Σ)` (the covariance itself is in the typed scenario,
    /// [`super::TypedScenario::robot_covariance`]).
    pub std: f64,
    /// Largest commanded speed, > 0.
    pub speed_limit: f64,
}

/// One `[[obstacles]]` entry: a fixed ball and the belief about its centre.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObstacleSpec {
    /// Radius, > 0.
    pub radius: f64,
    /// Per-axis standard deviation of that belief, >= 0; with a full
    /// covariance its envelope `√λ_max(Σ)`
    /// ([`super::TypedScenario::obstacle_covariances`]).
    pub std: f64,
}

/// Which navigation field the controller follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// The Probability Navigation Function on the belief.
    Pnf,
    /// The deterministic Koditschek–Rimon navigation function with obstacles
    /// inflated by `z` standard deviations (the paper's baseline).
    Nf,
}

impl ControllerKind {
    /// The word used in scenario files (`pnf`, `nf`).
    pub fn as_str(self) -> &'static str {
        match self {
            ControllerKind::Pnf => "pnf",
            ControllerKind::Nf => "nf",
        }
    }
}

/// The field's exponent `k`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum KChoice {
    /// A fixed value, >= 1.
    Value(f64),
    /// The smallest `k` for which the convergence check finds no spurious
    /// minimum.
    Auto,
}

/// The threshold that defines the free space of the field.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ThresholdSpec {
    /// `max_collision_probability = Δ`: the free-space boundary is `p_i = Δ`.
    MaxCollisionProbability(f64),
    /// `confidence = c`: the paper's construction (`R_Δ` is the `c`-quantile).
    Confidence(f64),
    /// `path_risk = ε`: a budget on the predicted *path-level* collision
    /// probability; the per-instant level Δ is chosen before the run so
    /// that the plan's predicted risk is at most ε
    /// ([`crate::risk::budget`]); with `risk_allocation = "optimized"` each
    /// obstacle gets its own level ([`crate::risk::allocation`]).
    PathRisk {
        /// ε, in (0, 1).
        budget: f64,
        /// How the budget is spread over the obstacles.
        allocation: RiskAllocation,
    },
}

/// `controller.risk_allocation`: how a path-risk budget sets the levels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RiskAllocation {
    /// One level for every obstacle, the largest whose plan's joint path
    /// risk `1 − Π(1 − P_i)` is at most ε (the default).
    Uniform,
    /// One level per obstacle, chosen so that the joint path risk stays
    /// `≤ ε` while the plan gets as short as the search can make it
    /// (iterative risk allocation, [`crate::risk::allocation`]).
    Optimized,
}

impl RiskAllocation {
    /// The word used in scenario files.
    pub fn as_str(self) -> &'static str {
        match self {
            RiskAllocation::Uniform => "uniform",
            RiskAllocation::Optimized => "optimized",
        }
    }
}

impl ThresholdSpec {
    /// The number the file gives (Δ, c or ε).
    pub fn value(self) -> f64 {
        match self {
            ThresholdSpec::MaxCollisionProbability(v)
            | ThresholdSpec::Confidence(v)
            | ThresholdSpec::PathRisk { budget: v, .. } => v,
        }
    }

    /// The key the file uses.
    pub fn key(self) -> &'static str {
        match self {
            ThresholdSpec::MaxCollisionProbability(_) => "max_collision_probability",
            ThresholdSpec::Confidence(_) => "confidence",
            ThresholdSpec::PathRisk { .. } => "path_risk",
        }
    }
}

/// `[controller]`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ControllerSpec {
    /// `kind`: `pnf` (default) or `nf`.
    pub kind: ControllerKind,
    /// `k`: a number >= 1 or `"auto"`.
    pub k: KChoice,
    /// Exactly one of `max_collision_probability`, `confidence` and
    /// `path_risk` (with its `risk_allocation`).
    pub threshold: ThresholdSpec,
    /// Within this distance of the target the commanded speed falls
    /// linearly to zero (default 5 × `target_tolerance`).
    pub slow_radius: f64,
    /// `admissibility`: whether a scene that violates the paper's
    /// admissibility conditions (Δ-regions disjoint from each other and from
    /// the workspace boundary; start and target in the free set) is an
    /// input error (`"require"`, the default) or runs anyway (`"ignore"`).
    pub admissibility: AdmissibilityPolicy,
    /// `nf_inflation`: which STD the NF baseline's inflation `z·s` is
    /// measured in (`"combined"`, the default; `"obstacle"`; `"uniform"`).
    #[serde(serialize_with = "serialize_inflation")]
    pub nf_inflation: pnf_core::field::NfInflation,
    /// `covariance_model`: what the controller makes of an anisotropic
    /// belief — its exact covariance (`"exact"`, the default) or the
    /// paper's substitute `λ_max I` (`"largest_eigenvalue"`). Isotropic
    /// beliefs are the same under both.
    pub covariance_model: CovarianceModel,
}

/// How the controller treats a belief with a full covariance `Σ`
/// (`[controller] covariance_model`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CovarianceModel {
    /// The exact anisotropic collision probability of `N(·, Σ)`.
    #[default]
    Exact,
    /// The paper's substitute: `Σ` replaced by `λ_max(Σ) I`.
    LargestEigenvalue,
}

impl CovarianceModel {
    /// The scenario-file word.
    pub fn as_str(self) -> &'static str {
        match self {
            CovarianceModel::Exact => "exact",
            CovarianceModel::LargestEigenvalue => "largest_eigenvalue",
        }
    }
}

fn serialize_inflation<S: serde::Serializer>(
    inflation: &pnf_core::field::NfInflation,
    serializer: S,
) -> Result<S::Ok, S::Error> {
    serializer.serialize_str(inflation.as_str())
}

/// `controller.admissibility`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AdmissibilityPolicy {
    /// Inadmissible scenes are rejected before the run (default).
    Require,
    /// They run; the convergence guarantee does not hold for them.
    Ignore,
}

/// One sensor: Gaussian noise on the true position at a fixed rate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SensorSpec {
    /// Per-axis noise standard deviation, >= 0 (for a per-axis sensor,
    /// [`SensorsSpec::robot_axes`], the largest).
    pub std: f64,
    /// Observations per second; 0 switches the sensor off.
    pub rate: f64,
}

impl SensorSpec {
    /// A sensor that never observes.
    pub const OFF: SensorSpec = SensorSpec {
        std: 0.0,
        rate: 0.0,
    };
}

/// `[sensors]`: one sensor for the robot, one model for every obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SensorsSpec {
    /// Observes the robot's true position (default off).
    pub robot: SensorSpec,
    /// Observes each obstacle's true position (default off).
    pub obstacles: SensorSpec,
    /// `sensors.robot.std = [σx, σy(, σz)]` with unequal entries: the
    /// robot sensor's noise STD per axis (trailing entries 0 in 2-D);
    /// `None`: isotropic `std`.
    pub robot_axes: Option<[f64; 3]>,
    /// The same for the obstacle sensors.
    pub obstacle_axes: Option<[f64; 3]>,
    /// `sensors.obstacles = { range_std, bearing_std, rate }` (2-D): a
    /// range–bearing sensor on the robot observing each obstacle's centre
    /// (`[σ_range, σ_bearing]`, metres and radians), fused by an EKF;
    /// `obstacles.std` is then `σ_range`.
    pub obstacle_range_bearing: Option<[f64; 2]>,
}

/// How beliefs evolve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EstimatorKind {
    /// The paper's fixed beliefs: covariances never change, the robot mean
    /// follows the commanded motion, observations are ignored.
    Static,
    /// A Kalman filter per body that fuses the observations: isotropic
    /// (scalar variance) while the belief and the sensor are, full
    /// covariance otherwise.
    Kalman,
}

impl EstimatorKind {
    /// The word used in scenario files.
    pub fn as_str(self) -> &'static str {
        match self {
            EstimatorKind::Static => "static",
            EstimatorKind::Kalman => "kalman",
        }
    }
}

/// How the robot body moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PhysicsKind {
    /// A kinematic velocity-based body that moves exactly as commanded
    /// (it passes through obstacles; contacts are still counted).
    Kinematic,
    /// A dynamic body of unit mass pushed by a force that tracks the command
    /// (obstacles push back).
    Dynamic,
}

impl PhysicsKind {
    /// The word used in scenario files.
    pub fn as_str(self) -> &'static str {
        match self {
            PhysicsKind::Kinematic => "kinematic",
            PhysicsKind::Dynamic => "dynamic",
        }
    }
}

/// `[simulation]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SimulationSpec {
    /// `estimator` (default `static`).
    pub estimator: EstimatorKind,
    /// Kalman process noise on the robot, standard deviation per √s (default 0).
    pub process_noise: f64,
    /// `physics` (default `kinematic`).
    pub physics: PhysicsKind,
    /// Physics and control step in seconds (default 0.01).
    pub time_step: f64,
    /// The run stops with `timeout` after this many seconds (default 60).
    pub time_limit: f64,
}

/// `[truth] mode`: where the bodies really are. The given positions
/// themselves live in the scenario's typed positions
/// ([`super::TypedScenario::given_truth`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TruthMode {
    /// Drawn from the beliefs with the run's seed (default).
    Sampled,
    /// Given per body in the file.
    Given,
}
