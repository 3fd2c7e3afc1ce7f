//! What a recorder is given: plain data, independent of the simulator's own
//! types (the command-line tool converts at one place). Positions are
//! `[x, y, z]`; 2-D runs pass `z = 0`.

use serde::Serialize;

/// A point or vector in the log's frame (`world`), metres.
pub type Point = [f64; 3];

/// A full 3 × 3 covariance, row-major (2-D runs pass zeros in the `z` row
/// and column).
pub type Covariance = [[f64; 3]; 3];

/// Facts about a run, fixed before its first step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunInfo {
    /// Scenario name (file stem).
    pub scenario: String,
    /// The scenario file's text, stored as an attachment.
    pub scenario_text: String,
    /// Trial seed.
    pub seed: u64,
    /// `pnf` or `nf`.
    pub controller: String,
    /// 2 or 3.
    pub dimension: u32,
    /// The recording crate's version (also the tool's).
    pub version: String,
    /// World (workspace) radius.
    pub world_radius: f64,
    /// Robot radius.
    pub robot_radius: f64,
    /// Target position.
    pub target: Point,
    /// Obstacles: radius and true position (truth is static).
    pub obstacles: Vec<ObstacleInfo>,
    /// Human-readable threshold, e.g. `max_collision_probability = 0.1`.
    pub threshold: String,
}

/// A static obstacle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObstacleInfo {
    /// Obstacle radius.
    pub radius: f64,
    /// True centre (hidden from the controller, shown in the log).
    pub true_position: Point,
}

/// One simulation step as seen by the recorder.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepFrame {
    /// Simulation time, seconds (the log time of every message of this step).
    pub time: f64,
    /// True robot position.
    pub robot_true: Point,
    /// Believed robot position (belief mean).
    pub robot_belief: Point,
    /// Robot belief standard deviation (per axis; with a full covariance
    /// its envelope `√λ_max`).
    pub robot_std: f64,
    /// The robot belief's full covariance when it is anisotropic (`None`:
    /// isotropic `robot_std² I`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robot_covariance: Option<Covariance>,
    /// Commanded velocity.
    pub velocity: Point,
    /// Unit direction of `−∇φ` at the believed position (zero where there
    /// is none).
    pub descent: Point,
    /// Per obstacle: whether the true robot touches the true obstacle now.
    pub touching: Vec<bool>,
    /// Per obstacle, in scenario order.
    pub obstacles: Vec<ObstacleFrame>,
    /// The collision-probability threshold the obstacle terms are bounded by.
    pub threshold: f64,
    /// Navigation-function value at the believed position.
    pub phi: f64,
    /// `|∇φ|` at the believed position.
    pub gradient_norm: f64,
    /// Commanded speed.
    pub speed: f64,
    /// True distance from robot to target.
    pub distance_to_target: f64,
    /// True clearance: smallest surface distance to an obstacle or the
    /// world boundary (negative while penetrating).
    pub clearance: f64,
    /// Observations made during this step (may be empty).
    pub observations: Vec<Observation>,
    /// A plan recomputed at this step (the planner on the current belief,
    /// from the believed robot position); `None` when the last plan still
    /// stands.
    pub plan: Option<Vec<Point>>,
}

/// One obstacle's belief at a step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObstacleFrame {
    /// Belief mean.
    pub belief_mean: Point,
    /// Belief standard deviation (per axis; with a full covariance its
    /// envelope `√λ_max`).
    pub belief_std: f64,
    /// The belief's full covariance when it is anisotropic (`None`:
    /// isotropic `belief_std² I`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub belief_covariance: Option<Covariance>,
    /// Radius of the controller's free-set boundary around the believed
    /// centre (the PNF's Δ-region, where the believed collision probability
    /// exceeds the obstacle's level; the NF's inflated disc); `None` if
    /// empty.
    pub delta_region_radius: Option<f64>,
    /// Believed per-instant collision probability at the robot's belief.
    pub collision_probability: f64,
    /// The obstacle's own level: the per-instant probability on the
    /// controller's free-set boundary around it (Δ or the p-level of a
    /// confidence for the PNF; the probability at the inflated disc's edge
    /// for the NF); `None` if there is no boundary.
    pub level: Option<f64>,
}

/// Which body an observation is of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Observed {
    /// The robot.
    Robot,
    /// Obstacle with this index.
    Obstacle(usize),
}

/// A noisy position measurement.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Observation {
    /// What was observed.
    pub body: Observed,
    /// The measured position.
    pub position: Point,
}

/// What a contact event reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactPhase {
    /// A contact episode began (the true shapes started touching).
    Began,
    /// It ended.
    Ended,
}

/// A contact episode boundary between the true robot and a true obstacle
/// (or the world boundary).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContactEvent {
    /// Simulation time, seconds.
    pub time: f64,
    /// Obstacle index, `-1` for the world boundary (JSON-schema parsers of
    /// the viewers reject a nullable type).
    pub obstacle: i64,
    /// Began or ended.
    pub phase: ContactPhase,
    /// Penetration depth (largest over the episode, for `Ended`).
    pub depth: f64,
    /// Episode number for this obstacle, from 1.
    pub episode: usize,
    /// When this episode began.
    pub start_time: f64,
    /// An `Ended` record written because the run finished while the
    /// episode was open.
    pub at_finish: bool,
}
