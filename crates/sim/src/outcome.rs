//! What a run did: termination, true path, contacts, believed risk, and a
//! digest of the true trajectory; plus the comparison with a scenario's
//! `[expect]` table.

use serde::{Deserialize, Serialize, Serializer};

use crate::monitor::ContactStats;
use crate::scenario::{ControllerKind, Expectation};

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
    /// pinned against an obstacle).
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
/// a multiple of 1e-9 and hashed as a little-endian `i64`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TrajectoryDigest(u64);

impl TrajectoryDigest {
    const OFFSET_BASIS: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;

    /// The digest of the empty trajectory.
    pub fn new() -> Self {
        TrajectoryDigest(Self::OFFSET_BASIS)
    }

    /// Absorb one position.
    pub fn push(&mut self, position: &[f64]) {
        for &x in position {
            let rounded = (x * 1e9).round() as i64;
            for byte in rounded.to_le_bytes() {
                self.0 ^= u64::from(byte);
                self.0 = self.0.wrapping_mul(Self::PRIME);
            }
        }
    }

    /// The current value.
    pub fn value(&self) -> u64 {
        self.0
    }
}

impl Default for TrajectoryDigest {
    fn default() -> Self {
        Self::new()
    }
}

/// `0x` followed by 16 lower-case hex digits.
pub fn format_digest(digest: u64) -> String {
    format!("0x{digest:016x}")
}

fn serialize_digest<S: Serializer>(digest: &u64, serializer: S) -> Result<S::Ok, S::Error> {
    serializer.serialize_str(&format_digest(*digest))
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
    /// Trajectory digest ([`TrajectoryDigest`]), `"0x…"` in JSON.
    #[serde(serialize_with = "serialize_digest")]
    pub digest: u64,
}

/// One entry of `[expect]` that an outcome does not meet.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExpectationFailure {
    /// The `[expect]` key, e.g. `max_contacts`.
    pub key: &'static str,
    /// The expectation as written.
    pub expected: String,
    /// What the run produced.
    pub actual: String,
}

impl std::fmt::Display for ExpectationFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "expect.{}: expected {}, got {}",
            self.key, self.expected, self.actual
        )
    }
}

/// One checked expectation: what was expected, what was measured, and
/// whether it held (consumed by `pnf regress`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct CheckRow {
    /// The expectation, e.g. `expect.max_contacts` or
    /// `expect.trials.failure_rate_max[pnf]`.
    pub check: String,
    /// The expectation as written (`<= 0`, `in [42.5, 45.2]`, …).
    pub expected: String,
    /// What the run or study produced.
    pub measured: String,
    /// Whether the measurement meets the expectation.
    pub passed: bool,
}

impl Expectation {
    /// One row per single-run entry of `[expect]` (not `[expect.trials]`),
    /// passing or not, in the file's documented order.
    pub fn rows(&self, outcome: &Outcome) -> Vec<CheckRow> {
        self.entries(outcome)
            .into_iter()
            .map(|(key, expected, measured, passed)| CheckRow {
                check: format!("expect.{key}"),
                expected,
                measured,
                passed,
            })
            .collect()
    }

    /// Every entry that `outcome` fails (empty if all are met).
    pub fn check(&self, outcome: &Outcome) -> Vec<ExpectationFailure> {
        self.entries(outcome)
            .into_iter()
            .filter(|entry| !entry.3)
            .map(|(key, expected, actual, _)| ExpectationFailure {
                key,
                expected,
                actual,
            })
            .collect()
    }

    fn entries(&self, outcome: &Outcome) -> Vec<(&'static str, String, String, bool)> {
        let mut rows = Vec::new();
        if let Some(reached) = self.reached {
            rows.push((
                "reached",
                reached.to_string(),
                outcome.reached.to_string(),
                reached == outcome.reached,
            ));
        }
        if let Some(termination) = self.termination {
            rows.push((
                "termination",
                termination.to_string(),
                outcome.termination.to_string(),
                termination == outcome.termination,
            ));
        }
        if let Some(max) = self.max_contacts {
            rows.push((
                "max_contacts",
                format!("<= {max}"),
                outcome.contacts.to_string(),
                outcome.contacts <= max,
            ));
        }
        if let Some((low, high)) = self.path_length {
            rows.push((
                "path_length",
                format!("in [{low}, {high}]"),
                outcome.path_length.to_string(),
                (low..=high).contains(&outcome.path_length),
            ));
        }
        if let Some(min) = self.min_clearance {
            let actual = outcome.min_clearance.unwrap_or(f64::INFINITY);
            rows.push((
                "min_clearance",
                format!(">= {min}"),
                actual.to_string(),
                actual >= min,
            ));
        }
        if let Some(max) = self.max_collision_probability {
            rows.push((
                "max_collision_probability",
                format!("<= {max}"),
                outcome.max_collision_probability.to_string(),
                outcome.max_collision_probability <= max,
            ));
        }
        if let Some(digest) = self.digest {
            rows.push((
                "digest",
                format_digest(digest),
                format_digest(outcome.digest),
                digest == outcome.digest,
            ));
        }
        rows
    }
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
        // FNV-1a("a") = 0xaf63dc4c8601ec8c; feed the byte via a crafted i64.
        let mut reference = TrajectoryDigest::new();
        reference.0 ^= u64::from(b'a');
        reference.0 = reference.0.wrapping_mul(TrajectoryDigest::PRIME);
        assert_eq!(reference.value(), 0xaf63_dc4c_8601_ec8c);

        let mut a = TrajectoryDigest::new();
        a.push(&[1.0, 2.0]);
        let mut b = TrajectoryDigest::new();
        b.push(&[1.0 + 1e-12, 2.0 - 1e-12]);
        let mut c = TrajectoryDigest::new();
        c.push(&[1.0 + 2e-9, 2.0]);
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_eq!(format_digest(0xab), "0x00000000000000ab");
    }
}
