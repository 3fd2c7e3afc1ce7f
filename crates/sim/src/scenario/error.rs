//! Everything that can be wrong with a scenario file.

use thiserror::Error;

/// A scenario file that cannot be used. Every variant names the file, the
/// field path (`obstacles[2].std`, empty for the document itself) and the
/// offending value, so the message alone tells the user what to fix.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{file}: cannot read the scenario file: {message}")]
    Io {
        /// The file name as given.
        file: String,
        /// The operating system's reason.
        message: String,
    },
    /// The text is not valid TOML.
    #[error("{file}:{line}:{column}: TOML syntax error: {message}, in line `{text}`")]
    Syntax {
        /// The file name as given.
        file: String,
        /// 1-based line of the error.
        line: usize,
        /// 1-based column of the error.
        column: usize,
        /// The TOML parser's description.
        message: String,
        /// The offending line as written (trimmed).
        text: String,
    },
    /// A key that the scenario format does not have.
    #[error("{file}:{line}:{column}: {path}: unknown key `{key}` (allowed here: {allowed})")]
    UnknownKey {
        /// The file name as given.
        file: String,
        /// 1-based line of the key.
        line: usize,
        /// 1-based column of the key.
        column: usize,
        /// Path of the unknown key, e.g. `robot.colour`.
        path: String,
        /// The unknown key itself.
        key: String,
        /// The keys allowed in that table.
        allowed: String,
    },
    /// A required key is absent.
    #[error("{file}: {path}: missing required key")]
    MissingKey {
        /// The file name as given.
        file: String,
        /// Path of the missing key, e.g. `obstacles[1].std`.
        path: String,
    },
    /// A value of the wrong TOML type (a string where a number belongs, …).
    #[error("{file}:{line}:{column}: {path}: wrong type, value `{value}`: {message}")]
    WrongType {
        /// The file name as given.
        file: String,
        /// 1-based line of the value.
        line: usize,
        /// 1-based column of the value.
        column: usize,
        /// Path of the value.
        path: String,
        /// The value as written in the file.
        value: String,
        /// What serde expected, e.g. `invalid type: string "x", expected f64`.
        message: String,
    },
    /// `inf` or `nan` where a finite number is required.
    #[error("{file}: {path}: must be a finite number, got {value}")]
    NonFinite {
        /// The file name as given.
        file: String,
        /// Path of the value.
        path: String,
        /// The value.
        value: f64,
    },
    /// A radius, speed, time or tolerance that is zero or negative.
    #[error("{file}: {path}: must be > 0, got {value}")]
    NotPositive {
        /// The file name as given.
        file: String,
        /// Path of the value.
        path: String,
        /// The value.
        value: f64,
    },
    /// A standard deviation, rate or noise level below zero.
    #[error("{file}: {path}: must be >= 0, got {value}")]
    Negative {
        /// The file name as given.
        file: String,
        /// Path of the value.
        path: String,
        /// The value.
        value: f64,
    },
    /// A probability or confidence outside the open interval (0, 1).
    #[error("{file}: {path}: must lie strictly between 0 and 1, got {value}")]
    OutsideUnitInterval {
        /// The file name as given.
        file: String,
        /// Path of the value.
        path: String,
        /// The value.
        value: f64,
    },
    /// `dimension` other than 2 or 3.
    #[error("{file}: {path}: must be 2 or 3, got {value}")]
    InvalidDimension {
        /// The file name as given.
        file: String,
        /// Always `dimension`.
        path: String,
        /// The value.
        value: i64,
    },
    /// A position whose number of components is not the dimension.
    #[error("{file}: {path}: expected {expected} components (the dimension), got {found}: {value}")]
    VectorLength {
        /// The file name as given.
        file: String,
        /// Path of the vector.
        path: String,
        /// The scenario's dimension.
        expected: usize,
        /// Components given.
        found: usize,
        /// The vector as written, e.g. `[1, 2, 3]`.
        value: String,
    },
    /// A start or target position whose ball is not inside the world ball.
    #[error(
        "{file}: {path}: {value} is outside the world: a ball of radius {radius} needs |position| + {radius} < {world_radius}, here |position| = {distance}"
    )]
    OutsideWorld {
        /// The file name as given.
        file: String,
        /// Path of the position.
        path: String,
        /// The position, e.g. `[50, 0]`.
        value: String,
        /// Radius of the ball placed there (the robot's).
        radius: f64,
        /// The world radius.
        world_radius: f64,
        /// Distance of the position from the origin.
        distance: f64,
    },
    /// The target lies inside an obstacle grown by the robot radius.
    #[error(
        "{file}: {path}: {value} is inside obstacles[{index}] (centre {centre}, robot + obstacle radius {radius}, distance {distance})"
    )]
    TargetInsideObstacle {
        /// The file name as given.
        file: String,
        /// Always `target`.
        path: String,
        /// The target, e.g. `[0, 0]`.
        value: String,
        /// Index of the obstacle.
        index: usize,
        /// The obstacle's belief mean.
        centre: String,
        /// Robot radius plus obstacle radius.
        radius: f64,
        /// Distance from the target to the obstacle's mean.
        distance: f64,
    },
    /// A string that is not one of the allowed words (`kind = "pid"`).
    #[error("{file}: {path}: unknown value \"{value}\", expected one of {expected}")]
    InvalidChoice {
        /// The file name as given.
        file: String,
        /// Path of the value.
        path: String,
        /// The value.
        value: String,
        /// The allowed words.
        expected: String,
    },
    /// A value that is well-typed and finite but otherwise unusable (see the
    /// message: `k` below 1, both thresholds given, a reversed range, …).
    #[error("{file}: {path}: {message}, got {value}")]
    Invalid {
        /// The file name as given.
        file: String,
        /// Path of the value.
        path: String,
        /// The value as written.
        value: String,
        /// What is required.
        message: String,
    },
}
