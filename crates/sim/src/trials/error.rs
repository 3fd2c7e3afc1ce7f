//! Errors of studies and merges.

use thiserror::Error;

use crate::error::SimError;

/// Why a study could not be set up or merged.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrialsError {
    /// A `--shard` argument is not `I/COUNT` with `0 <= I < COUNT`.
    #[error("shard: expected I/COUNT with 0 <= I < COUNT, got `{0}`")]
    InvalidShard(String),
    /// An option is out of range.
    #[error("{name}: {message}")]
    InvalidOption {
        /// The option.
        name: &'static str,
        /// What is wrong.
        message: String,
    },
    /// Two parts of a merge disagree on a study parameter.
    #[error("merge: {field} differs: `{first}` in the first part, `{other}` in part {part}")]
    Mismatch {
        /// The parameter (`scenario`, `seed`, `trials`, `controllers`, …).
        field: &'static str,
        /// Its value in the first part.
        first: String,
        /// Its value in the disagreeing part.
        other: String,
        /// The position of the disagreeing part (0-based).
        part: usize,
    },
    /// The same trial appears in two parts.
    #[error("merge: trial {index} ({controller}) appears in more than one part")]
    Duplicate {
        /// Trial index.
        index: u64,
        /// Controller.
        controller: String,
    },
    /// A part's rows are not in study order (trial index, then controller).
    #[error(
        "merge: part {part}: trial {index} ({controller}) is out of order (rows must be by trial index, then controller)"
    )]
    Unordered {
        /// The position of the part (0-based).
        part: usize,
        /// Trial index of the row out of order.
        index: u64,
        /// Its controller.
        controller: String,
    },
    /// Nothing to merge.
    #[error("merge: no parts given")]
    Empty,
    /// The trial worker pool could not be created.
    #[error("thread pool: {0}")]
    ThreadPool(String),
    /// A trial failed to run.
    #[error("trial {index} (seed {seed}, {controller}): {source}")]
    Trial {
        /// Trial index.
        index: u64,
        /// Its seed.
        seed: u64,
        /// Controller.
        controller: String,
        /// The simulation error.
        source: Box<SimError>,
    },
    /// A summary statistic could not be computed.
    #[error("summary: {0}")]
    Summary(String),
}
