//! Scenario files: what a trial simulates and what it is expected to do.
//!
//! A scenario is a TOML file (format reference: `scenarios/README.md`).
//! Parsing has two stages: serde reads the text into raw structs that reject
//! unknown keys and wrong types, then a validation pass checks every value and
//! builds the typed [`Scenario`]. Every error is a [`ScenarioError`] naming the
//! file, the field path (`obstacles[2].std`) and the value; no input panics.
//!
//! ```
//! use pnf_sim::scenario::Scenario;
//! let text = r#"
//! dimension = 2
//! world_radius = 45.0
//! target = [20.0, 0.0]
//! [robot]
//! radius = 3.0
//! mean = [-20.0, 0.0]
//! std = 1.0
//! speed_limit = 5.0
//! [controller]
//! k = 4
//! max_collision_probability = 0.1
//! "#;
//! let scenario = Scenario::from_toml_str(text, "inline.toml").unwrap();
//! assert_eq!(scenario.dimension, 2);
//! assert!(scenario.obstacles.is_empty());
//!
//! let error = Scenario::from_toml_str(&text.replace("std = 1.0", "std = -1.0"), "inline.toml")
//!     .unwrap_err();
//! assert_eq!(error.to_string(), "inline.toml: robot.std: must be >= 0, got -1");
//! ```

mod error;
mod locate;
mod raw;
mod validate;

use std::path::Path;

pub use error::ScenarioError;
use serde::Serialize;

use crate::outcome::Termination;

/// A validated scenario. All positions have exactly `dimension` components.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scenario {
    /// The file name it was read from (or the label given to
    /// [`Scenario::from_toml_str`]); used in messages.
    pub file: String,
    /// Free text from the `description` key.
    pub description: Option<String>,
    /// 2 (discs) or 3 (spheres).
    pub dimension: usize,
    /// Radius of the world ball, centred at the origin.
    pub world_radius: f64,
    /// The target position.
    pub target: Vec<f64>,
    /// The run has reached the target when the true robot centre is within
    /// this distance of it (default 0.5).
    pub target_tolerance: f64,
    /// Default seed for runs and for the `[expect]` table (default 0).
    pub seed: u64,
    /// The robot and its start belief.
    pub robot: RobotSpec,
    /// The obstacles and their beliefs (may be empty).
    pub obstacles: Vec<ObstacleSpec>,
    /// Which field steers the robot and how.
    pub controller: ControllerSpec,
    /// Sensor noise and rates.
    pub sensors: SensorsSpec,
    /// Estimator, physics and timing.
    pub simulation: SimulationSpec,
    /// How the hidden true positions are chosen.
    pub truth: TruthSpec,
    /// The expected outcome for [`Scenario::seed`] (every entry optional).
    pub expect: Expectation,
}

/// `[robot]`: the robot ball and its start belief.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobotSpec {
    /// Radius, > 0.
    pub radius: f64,
    /// Mean of the start belief.
    pub mean: Vec<f64>,
    /// Per-axis standard deviation of the start belief, >= 0.
    pub std: f64,
    /// Largest commanded speed, > 0.
    pub speed_limit: f64,
}

/// One `[[obstacles]]` entry: a fixed ball and the belief about its centre.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObstacleSpec {
    /// Radius, > 0.
    pub radius: f64,
    /// Mean of the belief about the centre.
    pub mean: Vec<f64>,
    /// Per-axis standard deviation of that belief, >= 0.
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
}

/// `[controller]`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ControllerSpec {
    /// `kind`: `pnf` (default) or `nf`.
    pub kind: ControllerKind,
    /// `k`: a number >= 1 or `"auto"`.
    pub k: KChoice,
    /// Exactly one of `max_collision_probability` and `confidence`.
    pub threshold: ThresholdSpec,
    /// Within this distance of the target the commanded speed falls
    /// linearly to zero (default 5 × `target_tolerance`).
    pub slow_radius: f64,
    /// `admissibility`: whether a scene that violates the paper's
    /// admissibility conditions (Δ-regions disjoint from each other and from
    /// the workspace boundary; start and target in the free set) is an
    /// input error (`"require"`, the default) or runs anyway (`"ignore"`).
    pub admissibility: AdmissibilityPolicy,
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
    /// Per-axis noise standard deviation, >= 0.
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
}

/// How beliefs evolve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EstimatorKind {
    /// The paper's fixed beliefs: covariances never change, the robot mean
    /// follows the commanded motion, observations are ignored.
    Static,
    /// An isotropic Kalman filter per body that fuses the observations.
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

/// `[truth]`: where the bodies really are.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TruthSpec {
    /// Drawn from the beliefs with the run's seed (default).
    Sampled,
    /// Given per body.
    Given {
        /// The robot's true start.
        robot: Vec<f64>,
        /// Each obstacle's true centre, in the order of `obstacles`.
        obstacles: Vec<Vec<f64>>,
    },
}

/// `[expect]`: the outcome a run with the scenario's seed must have. Every
/// entry is optional; [`Expectation::check`] compares an outcome with it.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Expectation {
    /// Whether the true robot reaches the target.
    pub reached: Option<bool>,
    /// Why the run stops.
    pub termination: Option<Termination>,
    /// Most contact episodes allowed (all obstacles together).
    pub max_contacts: Option<u64>,
    /// Inclusive range of the true path length.
    pub path_length: Option<(f64, f64)>,
    /// Lower bound on the smallest true clearance to any obstacle.
    pub min_clearance: Option<f64>,
    /// Upper bound on the largest believed per-instant collision probability.
    pub max_collision_probability: Option<f64>,
    /// The trajectory digest (`"0x…"` in the file).
    pub digest: Option<u64>,
    /// `[expect.trials]`: bounds on a Monte-Carlo study of the scenario.
    pub trials: Option<TrialExpectation>,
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
    pub path_length_mean: Option<(f64, f64)>,
}

impl Scenario {
    /// Read and validate a scenario file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Scenario, ScenarioError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|error| ScenarioError::Io {
            file: file.clone(),
            message: error.to_string(),
        })?;
        Scenario::from_toml_str(&text, &file)
    }

    /// Parse and validate scenario text; `file` labels error messages.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Scenario, ScenarioError> {
        let raw = validate::parse_raw(text, file)?;
        validate::validate(raw, file)
    }

    /// Number of simulation steps until the time limit.
    pub fn max_steps(&self) -> u64 {
        (self.simulation.time_limit / self.simulation.time_step).ceil() as u64
    }
}
