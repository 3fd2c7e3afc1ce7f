//! Scenario files: what a trial simulates and what it is expected to do.
//!
//! A scenario is a TOML file (format reference: `scenarios/README.md`).
//! Parsing has two stages: serde reads the text into raw structs that reject
//! unknown keys and wrong types, then a validation pass checks every value and
//! builds the typed [`Scenario`]. Every error is a [`ScenarioError`] naming the
//! file, the field path (`obstacles[2].std`) and the value; no input panics.
//!
//! **Parse, don't validate.** A [`Scenario`] can only be built by that
//! validation: its fields are private and read through accessors, and its
//! positions are stored as `SVector<f64, N>` of the scenario's own
//! dimension. Code that needs them gets a [`TypedScenario<N>`] from
//! [`Scenario::visit`], which matches the dimension once; nothing downstream
//! re-checks a vector length.
//!
//! ```
//! use pnf_sim::scenario::{Dimension, Scenario};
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
//! assert_eq!(scenario.dimension(), Dimension::Two);
//! assert!(scenario.obstacles().is_empty());
//! assert_eq!(scenario.target_components(), &[20.0, 0.0]);
//!
//! let error = Scenario::from_toml_str(&text.replace("std = 1.0", "std = -1.0"), "inline.toml")
//!     .unwrap_err();
//! assert_eq!(error.to_string(), "inline.toml: robot.std: must be >= 0, got -1");
//! ```

mod canonical;
mod error;
mod locate;
mod raw;
mod spec;
mod typed;
mod validate;

use std::path::Path;

pub use error::ScenarioError;
pub use spec::{
    AdmissibilityPolicy, ControllerKind, ControllerSpec, CovarianceModel, EstimatorKind, KChoice,
    ObstacleSpec, PhysicsKind, RiskAllocation, RobotSpec, SensorSpec, SensorsSpec, SimulationSpec,
    ThresholdSpec, TruthMode,
};
pub(crate) use typed::{AnyTyped, Placement, Positions};
pub use typed::{GivenTruth, ScenarioVisitor, TypedScenario};

use crate::expect::Expectation;

/// Largest scenario file `Scenario::from_file` reads (bytes); larger files
/// are refused before they are read.
pub const MAX_SCENARIO_BYTES: u64 = 16 * 1024 * 1024;

/// The dimension of a scene: discs in the plane or spheres in space.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Dimension {
    /// 2-D: discs (rapier2d / parry2d).
    #[serde(rename = "2")]
    Two,
    /// 3-D: spheres (rapier3d / parry3d).
    #[serde(rename = "3")]
    Three,
}

impl Dimension {
    /// 2 or 3.
    pub fn get(self) -> usize {
        match self {
            Dimension::Two => 2,
            Dimension::Three => 3,
        }
    }
}

impl std::fmt::Display for Dimension {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.get())
    }
}

/// A validated scenario. Built only by [`Scenario::from_toml_str`] /
/// [`Scenario::from_file`] (and the checked `with_*` edits), so every value
/// is in range and every position has the scenario's dimension.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    file: String,
    description: Option<String>,
    world_radius: f64,
    target_tolerance: f64,
    seed: u64,
    robot: RobotSpec,
    obstacles: Vec<ObstacleSpec>,
    controller: ControllerSpec,
    sensors: SensorsSpec,
    simulation: SimulationSpec,
    truth: TruthMode,
    reject_start_overlap: bool,
    expect: Expectation,
    placement: Placement,
}

impl Scenario {
    /// Read and validate a scenario file (at most [`MAX_SCENARIO_BYTES`]).
    pub fn from_file(path: impl AsRef<Path>) -> Result<Scenario, ScenarioError> {
        let path = path.as_ref();
        let text = read_scenario_text(path)?;
        Scenario::from_toml_str(&text, &path.display().to_string())
    }

    /// Parse and validate scenario text; `file` labels error messages.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Scenario, ScenarioError> {
        let raw = validate::parse_raw(text, file)?;
        validate::validate(raw, file)
    }

    /// The file name it was read from (or the label given to
    /// [`Scenario::from_toml_str`]); used in messages.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// Free text from the `description` key.
    pub fn description(&self) -> Option<&str> {
        self.description.as_deref()
    }

    /// 2 (discs) or 3 (spheres).
    pub fn dimension(&self) -> Dimension {
        match self.placement {
            Placement::Planar(_) => Dimension::Two,
            Placement::Spatial(_) => Dimension::Three,
        }
    }

    /// Radius of the world ball, centred at the origin.
    pub fn world_radius(&self) -> f64 {
        self.world_radius
    }

    /// The run has reached the target when the true robot centre is within
    /// this distance of it (default 0.5).
    pub fn target_tolerance(&self) -> f64 {
        self.target_tolerance
    }

    /// Default seed for runs and for the `[expect]` table (default 0).
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The robot ball, its start-belief deviation and speed limit.
    pub fn robot(&self) -> &RobotSpec {
        &self.robot
    }

    /// The obstacles' radii and belief deviations (may be empty).
    pub fn obstacles(&self) -> &[ObstacleSpec] {
        &self.obstacles
    }

    /// Which field steers the robot and how.
    pub fn controller(&self) -> &ControllerSpec {
        &self.controller
    }

    /// Sensor noise and rates.
    pub fn sensors(&self) -> &SensorsSpec {
        &self.sensors
    }

    /// Estimator, physics and timing.
    pub fn simulation(&self) -> &SimulationSpec {
        &self.simulation
    }

    /// How the hidden true positions are chosen.
    pub fn truth(&self) -> TruthMode {
        self.truth
    }

    /// `[truth] reject_start_overlap`: sampled truths whose robot ball
    /// overlaps an obstacle ball at the start are drawn again (from the
    /// same random stream), so that the study measures the controller,
    /// not the ≈ F_n(d; R, σ_r² + σ_i²) chance of starting in collision.
    pub fn reject_start_overlap(&self) -> bool {
        self.reject_start_overlap
    }

    /// The expected outcome for [`Scenario::seed`] (every entry optional).
    pub fn expect(&self) -> &Expectation {
        &self.expect
    }

    /// Number of simulation steps until the time limit.
    pub fn max_steps(&self) -> u64 {
        (self.simulation.time_limit / self.simulation.time_step).ceil() as u64
    }

    /// The target's components (for messages and logs; typed code uses
    /// [`TypedScenario::target`]).
    pub fn target_components(&self) -> &[f64] {
        match &self.placement {
            Placement::Planar(p) => p.target.as_slice(),
            Placement::Spatial(p) => p.target.as_slice(),
        }
    }

    /// The robot's start-belief mean, as components.
    pub fn robot_mean_components(&self) -> &[f64] {
        match &self.placement {
            Placement::Planar(p) => p.robot_mean.as_slice(),
            Placement::Spatial(p) => p.robot_mean.as_slice(),
        }
    }

    /// Obstacle `index`'s belief mean, as components (`None` past the end).
    pub fn obstacle_mean_components(&self, index: usize) -> Option<&[f64]> {
        match &self.placement {
            Placement::Planar(p) => p.obstacle_means.get(index).map(|m| m.as_slice()),
            Placement::Spatial(p) => p.obstacle_means.get(index).map(|m| m.as_slice()),
        }
    }

    /// Calls `visitor` with this scenario typed at its own dimension: the
    /// one place where generic code is instantiated for 2-D or 3-D.
    pub fn visit<V: ScenarioVisitor>(&self, visitor: V) -> V::Output {
        match self.typed() {
            AnyTyped::Two(typed) => visitor.visit(typed),
            AnyTyped::Three(typed) => visitor.visit(typed),
        }
    }

    /// This scenario typed at its dimension, as an enum (for code inside
    /// the crate that returns dimension-specific values).
    pub(crate) fn typed(&self) -> AnyTyped<'_> {
        match &self.placement {
            Placement::Planar(positions) => AnyTyped::Two(TypedScenario::new(
                self,
                positions,
                crate::physics::planar::build,
            )),
            Placement::Spatial(positions) => AnyTyped::Three(TypedScenario::new(
                self,
                positions,
                crate::physics::spatial::build,
            )),
        }
    }

    /// The same scenario with another default seed.
    pub fn with_seed(mut self, seed: u64) -> Scenario {
        self.seed = seed;
        self
    }

    /// The same scenario with another `k` (a value must be finite and >= 1).
    pub fn with_k(mut self, k: KChoice) -> Result<Scenario, ScenarioError> {
        if let KChoice::Value(value) = k {
            validate::check_k(&self.file, value)?;
        }
        self.controller.k = k;
        Ok(self)
    }

    /// The same scenario with another threshold (its value must lie in
    /// (0, 1)).
    pub fn with_threshold(mut self, threshold: ThresholdSpec) -> Result<Scenario, ScenarioError> {
        validate::check_threshold(&self.file, threshold)?;
        if self.is_anisotropic() {
            validate::check_anisotropic_threshold(&self.file, threshold)?;
        }
        self.controller.threshold = threshold;
        Ok(self)
    }

    /// The same scenario with another NF inflation rule.
    pub fn with_nf_inflation(mut self, inflation: pnf_core::field::NfInflation) -> Scenario {
        self.controller.nf_inflation = inflation;
        self
    }

    /// The same scenario under another file label (messages only).
    pub fn with_file_label(mut self, file: impl Into<String>) -> Scenario {
        self.file = file.into();
        self
    }

    /// Whether any belief is anisotropic or can become so: a body with a
    /// full covariance (`cov`, or `std` per axis), or a per-axis sensor
    /// fused by the Kalman estimator. Consumers that only know isotropic
    /// beliefs (path risk, the convergence check, plots) refuse such
    /// scenarios.
    pub fn is_anisotropic(&self) -> bool {
        fn any<const N: usize>(p: &Positions<N>) -> bool {
            p.robot_covariance.is_some() || p.obstacle_covariances.iter().any(Option::is_some)
        }
        let bodies = match &self.placement {
            Placement::Planar(p) => any(p),
            Placement::Spatial(p) => any(p),
        };
        bodies
            || (self.simulation.estimator == EstimatorKind::Kalman
                && (self.sensors.robot_axes.is_some()
                    || self.sensors.obstacle_axes.is_some()
                    || self.sensors.obstacle_range_bearing.is_some()))
    }

    /// A canonical, version-stable text of the scenario's content (its
    /// file label excluded): every value in a fixed key order, numbers as
    /// exact IEEE-754 bit patterns. Shard fingerprints hash this text.
    pub fn canonical_text(&self) -> String {
        canonical::text(self)
    }
}

/// Reads a scenario file, refusing anything larger than
/// [`MAX_SCENARIO_BYTES`] (or not a regular file) before reading it.
pub fn read_scenario_text(path: &Path) -> Result<String, ScenarioError> {
    use std::io::Read as _;
    let file = path.display().to_string();
    let io = |error: std::io::Error| ScenarioError::Io {
        file: file.clone(),
        message: error.to_string(),
    };
    let handle = std::fs::File::open(path).map_err(io)?;
    let metadata = handle.metadata().map_err(io)?;
    if metadata.is_dir() {
        return Err(ScenarioError::Io {
            file,
            message: "is a directory, not a scenario file".to_string(),
        });
    }
    let mut text = String::new();
    let read = handle
        .take(MAX_SCENARIO_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(io)?;
    if read as u64 > MAX_SCENARIO_BYTES {
        return Err(ScenarioError::Io {
            file,
            message: format!(
                "larger than the {} MiB a scenario file may have",
                MAX_SCENARIO_BYTES / (1024 * 1024)
            ),
        });
    }
    Ok(text)
}
