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
//!   trajectory digest;
//! * [`expect`]: the scenario's `[expect]` table and its checks;
//! * [`simulation`]: the stepping API with an [`Observer`] hook,
//!   [`run_scenario`] and the prior scene ([`prior_scene`]);
//! * [`trials`]: parallel Monte-Carlo studies, shards and summaries.
//!
//! **Dimensions.** Scenario files are 2-D or 3-D; the choice is made once,
//! in [`Scenario::visit`], which calls a [`ScenarioVisitor`] with the
//! scenario typed at its dimension ([`TypedScenario<N>`]). Everything
//! downstream ([`Simulation<N>`], observers, fields) is generic over `N`
//! only; the rapier/parry adapter for `N` travels with the typed scenario,
//! so callers never name a physics type.
//!
//! **Reproducibility.** Same scenario, seed and controller ⇒ the same
//! outcome and trajectory digest, with any number of threads. Random
//! streams are ChaCha12 seeded through SplitMix64 (`rng.rs`); see the
//! README's "Reproducibility" section for what the golden digests promise.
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
pub mod expect;
pub mod monitor;
pub mod outcome;
pub mod physics;
pub mod risk;
mod rng;
pub mod scenario;
pub mod sensor;
pub mod simulation;
pub mod trials;

pub use belief::{Belief, BodyBelief};
pub use controller::{Command, CommandMode, Controller, ControllerConfig, FieldCache};
pub use error::{NoCertifiedK, SimError};
pub use expect::{CheckRow, Expectation, ExpectationFailure, RunExpectation, check_expectations};
pub use monitor::{ContactMonitor, ContactPhase, ContactStats, ContactTransition};
pub use outcome::{Outcome, Termination, TrajectoryDigest};
pub use physics::PhysicsAdapter;
pub use scenario::{
    ControllerKind, Dimension, Scenario, ScenarioError, ScenarioVisitor, TypedScenario,
};
pub use simulation::{
    NoObserver, Observer, PriorScene, Simulation, Snapshot, TruthView, prior_scene, resolve_k,
    run_scenario,
};
