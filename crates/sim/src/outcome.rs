//! What a run did: termination, true path, contacts, believed risk, and a
//! digest of the true trajectory (the comparison with a scenario's
//! `[expect]` table is in [`crate::expect`]).

use pnf_core::hashing::Fnv1a;
use serde::{Deserialize, Serialize};

use crate::monitor::ContactStats;
use crate::scenario::ControllerKind;

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Termination {
    /// The true robot centre came within the target tolerance.
    Reached,
    /// The time limit passed.
    Timeout,
    /// The true robot stopped making progress: it moved less than
    /// `min(0.02 · speed_limit · window, 0.25 · target_tolerance)` over the
    /// last [`STALL_WINDOW`] seconds (a critical point of the field, a
    /// static belief that has arrived while the truth has not, or a robot
    /// pinned against an obstacle), or over the last four windows every
    /// position lay within a quarter of the path travelled in them of the
    /// current one (an oscillation of any period up to two windows;
    /// [`crate::simulation::stall`]).
    Stalled,
    /// The true robot ball left the world ball (`|x| + r_r > ρ_0`).
    LeftWorld,
}

impl Termination {
    /// The word used in scenario files and JSON (`left_world`, …).
    pub fn as_str(self) -> &'static str {
        match self {
            Termination::Reached => "reached",
            Termination::Timeout => "timeout",
            Termination::Stalled => "stalled",
            Termination::LeftWorld => "left_world",
        }
    }
}

impl std::fmt::Display for Termination {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Seconds of no progress after which a run counts as [`Termination::Stalled`].
pub const STALL_WINDOW: f64 = 2.0;

/// 64-bit FNV-1a over the true robot positions, each component rounded to
/// a multiple of 1e-9 and hashed as a little-endian `i64`. Written (and
/// serialised) as `0x` followed by 16 lower-case hex digits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TrajectoryDigest(u64);

impl TrajectoryDigest {
    /// The digest of the empty trajectory.
    pub fn new() -> Self {
        TrajectoryDigest(Fnv1a::new().finish())
    }

    /// Absorb one position.
    pub fn push(&mut self, position: &[f64]) {
        let mut hash = Fnv1a::from_state(self.0);
        for &x in position {
            let rounded = (x * 1e9).round() as i64;
            hash.write_i64(rounded);
        }
        self.0 = hash.finish();
    }

    /// The current value.
    pub fn value(&self) -> u64 {
        self.0
    }

    /// A digest with the given value (e.g. parsed from a file).
    pub fn from_value(value: u64) -> Self {
        TrajectoryDigest(value)
    }

    /// Parses `0x` followed by 1 to 16 hex digits.
    pub fn parse(text: &str) -> Option<Self> {
        let hex = text.strip_prefix("0x")?;
        if hex.is_empty() || hex.len() > 16 || !hex.bytes().all(|b| b.is_ascii_hexdigit()) {
            return None;
        }
        u64::from_str_radix(hex, 16).ok().map(TrajectoryDigest)
    }
}

impl std::fmt::Display for TrajectoryDigest {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "0x{:016x}", self.0)
    }
}

impl Serialize for TrajectoryDigest {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for TrajectoryDigest {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let text = String::deserialize(deserializer)?;
        TrajectoryDigest::parse(&text)
            .ok_or_else(|| serde::de::Error::custom(format!("not a digest: `{text}`")))
    }
}

impl Default for TrajectoryDigest {
    fn default() -> Self {
        Self::new()
    }
}

/// The result of one run. Same scenario, seed and controller ⇒ equal
/// outcomes, digest included.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome {
    /// The scenario file.
    pub scenario: String,
    /// The run's seed.
    pub seed: u64,
    /// Dimension (2 or 3).
    pub dimension: usize,
    /// The field that steered.
    pub controller: ControllerKind,
    /// The exponent used (resolved if the scenario said `auto`).
    pub k: f64,
    /// Whether the true robot reached the target.
    pub reached: bool,
    /// Why the run ended.
    pub termination: Termination,
    /// Simulated seconds.
    pub time: f64,
    /// Physics steps taken.
    pub steps: u64,
    /// Length of the true path.
    pub path_length: f64,
    /// Smallest true surface distance to any obstacle (negative =
    /// penetration; `None` without obstacles).
    pub min_clearance: Option<f64>,
    /// Smallest true clearance to the world boundary.
    pub min_boundary_clearance: f64,
    /// Whether the true robot ball already overlapped a true obstacle ball
    /// at the start (before any step): a failure no controller can avoid.
    pub start_overlap: bool,
    /// Contact episodes, all obstacles together.
    pub contacts: u64,
    /// Seconds in contact, all obstacles together.
    pub contact_time: f64,
    /// Largest penetration depth over all obstacles.
    pub max_penetration: f64,
    /// Per-obstacle contact records.
    pub obstacle_contacts: Vec<ContactStats>,
    /// Largest believed per-instant collision probability `max_i p_i` at the
    /// belief mean over the run.
    pub max_collision_probability: f64,
    /// Final true robot position.
    pub final_position: Vec<f64>,
    /// Final true distance to the target.
    pub final_distance: f64,
    /// Trajectory digest, `"0x…"` in JSON.
    pub digest: TrajectoryDigest,
}

#[cfg(test)]
mod tests {
    use super::*;

    // Guards the FNV-1a constants and the 1e-9 rounding: the empty digest is
    // the offset basis, the reference vector "a" hashes to FNV-1a's
    // published value, and positions equal after rounding hash equal.
    #[test]
    fn digest_is_fnv1a_of_rounded_positions() {
        assert_eq!(TrajectoryDigest::new().value(), 0xcbf2_9ce4_8422_2325);
        // One component 1e-9 rounds to the i64 1: the digest is FNV-1a of
        // its 8 little-endian bytes.
        let mut one = TrajectoryDigest::new();
        one.push(&[1e-9]);
        let mut reference = Fnv1a::new();
        reference.write_i64(1);
        assert_eq!(one.value(), reference.finish());

        let mut a = TrajectoryDigest::new();
        a.push(&[1.0, 2.0]);
        let mut b = TrajectoryDigest::new();
        b.push(&[1.0 + 1e-12, 2.0 - 1e-12]);
        let mut c = TrajectoryDigest::new();
        c.push(&[1.0 + 2e-9, 2.0]);
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_eq!(
            TrajectoryDigest::from_value(0xab).to_string(),
            "0x00000000000000ab"
        );
        assert_eq!(
            TrajectoryDigest::parse("0xab"),
            Some(TrajectoryDigest::from_value(0xab))
        );
        assert_eq!(TrajectoryDigest::parse("ab"), None);
    }
}
