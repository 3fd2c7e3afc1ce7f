//! # pnf-sim: physics in the loop for the Probability Navigation Function
//!
//! Closed-loop trials in which the true poses of a disc (2-D) or sphere
//! (3-D) robot and its obstacles are hidden in a rapier world, the robot
//! steers on a PNF or NF field (from `pnf-core`) built on noisy beliefs, and
//! parry counts the real contacts. Data flows one way:
//!
//! ```text
//! scenario → world (truth) → sensors → estimator (belief) → controller → physics → contact monitor → outcome
//!                                                                                     ↘ observer (read-only)
//! ```
//!
//! * [`scenario`]: TOML scenario files, parsed in two stages with errors that
//!   name the file, the field path and the value;
//! * [`physics`]: the only rapier/parry code, one adapter per dimension;
//! * [`sensor`], [`estimator`] (static or Kalman), [`belief`]: what the robot
//!   knows;
//! * [`controller`]: the field on the belief → velocity command;
//! * [`monitor`]: contact episodes, time in contact, penetration depth;
//! * [`outcome`]: termination, path length, clearance, believed risk,
//!   trajectory digest; comparison with the scenario's `[expect]`;
//! * [`simulation`]: the stepping API with an [`Observer`] hook and
//!   [`run_scenario`];
//! * [`trials`]: parallel Monte-Carlo studies, shards and summaries.
//!
//! ```
//! use pnf_sim::{Scenario, Termination, run_scenario};
//!
//! let scenario = Scenario::from_toml_str(
//!     r#"
//!     dimension = 2
//!     world_radius = 45.0
//!     target = [20.0, 0.0]
//!     [robot]
//!     radius = 3.0
//!     mean = [-20.0, 0.0]
//!     std = 1.0
//!     speed_limit = 8.0
//!     [[obstacles]]
//!     radius = 4.0
//!     mean = [0.0, 3.0]
//!     std = 1.0
//!     [controller]
//!     k = 4
//!     max_collision_probability = 0.1
//!     [truth]
//!     mode = "given"
//!     robot = [-20.0, 0.0]
//!     obstacles = [[0.0, 3.0]]
//!     "#,
//!     "doc.toml",
//! )
//! .unwrap();
//! let outcome = run_scenario(&scenario, 1, None).unwrap();
//! assert_eq!(outcome.termination, Termination::Reached);
//! assert_eq!(outcome.contacts, 0);
//! assert!(outcome.path_length > 40.0);
//! // Same scenario and seed: the same outcome, digest included.
//! assert_eq!(run_scenario(&scenario, 1, None).unwrap(), outcome);
//! ```

pub mod belief;
pub mod controller;
pub mod error;
pub mod estimator;
pub mod monitor;
pub mod outcome;
pub mod physics;
mod rng;
pub mod scenario;
pub mod sensor;
pub mod simulation;
pub mod trials;

pub use belief::{Belief, BodyBelief};
pub use controller::{Command, CommandMode, Controller, ControllerConfig, FieldCache};
pub use error::SimError;
pub use monitor::{ContactMonitor, ContactStats};
pub use outcome::{CheckRow, ExpectationFailure, Outcome, Termination, TrajectoryDigest};
pub use physics::{PhysicsAdapter, planar::Planar, spatial::Spatial};
pub use scenario::{ControllerKind, Scenario, ScenarioError, TrialExpectation};
pub use simulation::{
    NoObserver, Observer, PlanarSimulation, Simulation, Snapshot, SpatialSimulation, TruthView,
    resolve_k, run_scenario,
};
pub use trials::check_expectations;
