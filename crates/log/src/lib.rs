//! # pnf-log: MCAP recordings of PNF runs, for Foxglove and any MCAP reader
//!
//! A [`Recorder`] writes one run as it happens: a `foxglove.SceneUpdate`
//! scene (world boundary, true and believed obstacles with their Δ-boundary
//! rings or shells, true and believed robot, target, path), robot frame
//! transforms, a plot-friendly JSON metrics channel (φ, |∇φ|, each
//! obstacle's believed collision probability, the threshold, speed,
//! distance to target, true clearance), contact events as `foxglove.Log`
//! lines and as a structured channel, and the noisy observations as
//! `foxglove.PosesInFrame`. The run's metadata (scenario, seed, controller,
//! version) is a metadata record, the scenario file an attachment and the
//! outcome a final metadata record. Log time is simulation time. Topic and
//! schema names are in [`topics`].
//!
//! Message types and schemas come from the `foxglove` crate; bytes go
//! through `mcap::Writer`. [`inspect()`] reads a file back (also a truncated
//! one). [`live`] serves the same messages over the Foxglove WebSocket
//! protocol while a run plays. The simulator's types never appear here: callers fill the plain
//! structures of [`frame`].
//!
//! ```
//! use pnf_log::{Recorder, RecorderOptions, frame::*};
//! let dir = std::env::temp_dir().join(format!("pnf-log-doc-{}", std::process::id()));
//! let path = dir.join("doc.mcap");
//! let run = RunInfo {
//!     scenario: "doc".into(), scenario_text: "dimension = 2".into(), seed: 1,
//!     controller: "pnf".into(), dimension: 2, version: "0.1.0".into(),
//!     world_radius: 10.0, robot_radius: 1.0, target: [5.0, 0.0, 0.0],
//!     obstacles: vec![], threshold: "max_collision_probability = 0.1".into(),
//! };
//! let mut recorder = Recorder::create(&path, run, RecorderOptions::default()).unwrap();
//! let frame = StepFrame {
//!     time: 0.1, robot_true: [0.0; 3], robot_belief: [0.1, 0.0, 0.0], robot_std: 0.5,
//!     robot_covariance: None,
//!     velocity: [1.0, 0.0, 0.0], descent: [1.0, 0.0, 0.0], touching: vec![],
//!     obstacles: vec![], threshold: 0.1, phi: 0.2, gradient_norm: 0.01, speed: 1.0,
//!     distance_to_target: 5.0, clearance: 9.0, observations: vec![], plan: None,
//! };
//! recorder.record_step(&frame).unwrap();
//! recorder.finish(Some(&frame), &serde_json::json!({"reached": false})).unwrap();
//! let inspection = pnf_log::inspect(&path).unwrap();
//! assert!(!inspection.truncated && inspection.has_outcome());
//! # std::fs::remove_dir_all(&dir).unwrap();
//! ```

pub mod frame;
mod inspect;
pub mod layout;
pub mod live;
mod record_file;
mod recorder;
pub mod scene;
pub mod topics;
pub mod viewer;

pub use inspect::{ChannelSummary, Inspection, inspect, inspect_bytes, inspect_reader};
pub use live::{LiveOptions, LiveServer};
pub use recorder::{Recorder, RecorderOptions};

/// The bounds the recorder keeps on the scene topics.
pub mod recorder_limits {
    pub use crate::recorder::{PATH_INTERVAL, PATH_MAX_POINTS};
}

use std::path::PathBuf;
use thiserror::Error;

/// Why recording or reading failed. Every variant names the file.
#[derive(Debug, Error)]
pub enum LogError {
    /// The log file exists and [`RecorderOptions::overwrite`] is off.
    #[error("{}: log file already exists and overwriting was not requested", path.display())]
    Exists {
        /// The file.
        path: PathBuf,
    },
    /// An I/O error.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The MCAP layer failed.
    #[error("{}: MCAP error: {source}", path.display())]
    Mcap {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: mcap::McapError,
    },
    /// The file does not start with the MCAP magic.
    #[error("{}: not an MCAP file", path.display())]
    NotMcap {
        /// The file.
        path: PathBuf,
    },
    /// A message could not be encoded.
    #[error("encoding a log message failed: {message}")]
    Encode {
        /// The cause.
        message: String,
    },
    /// A log does not carry a readable scenario file.
    #[error("{}: no scenario in the log: {reason}", path.display())]
    NoScenario {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// The live view's server could not start or make a channel.
    #[error("live view on {address}: {message}")]
    Live {
        /// The address asked for (`host:port`).
        address: String,
        /// The cause.
        message: String,
    },
    /// The recorder was used after `finish`.
    #[error("{}: recording already finished", path.display())]
    Finished {
        /// The file.
        path: PathBuf,
    },
}
