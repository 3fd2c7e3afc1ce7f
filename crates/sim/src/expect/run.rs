//! The single-run check: an [`Outcome`] against a [`RunExpectation`].
//!
//! Rule: every key that the file gives is one [`CheckRow`], in the order of
//! the struct's fields (the documented order of `scenarios/README.md`);
//! absent keys are not checked. `min_clearance` of a run without obstacles
//! is +∞.

use super::{CheckRow, ExpectationFailure, RunExpectation};
use crate::outcome::Outcome;

/// A checked single-run entry, keyed by its `[expect]` name.
struct Entry {
    key: &'static str,
    expected: String,
    measured: String,
    passed: bool,
}

impl RunExpectation {
    /// Whether the table has no single-run key at all (then no run is
    /// needed to check it).
    pub fn is_empty(&self) -> bool {
        // Exhaustive on purpose: a new key must be added here to compile.
        let RunExpectation {
            reached,
            termination,
            max_contacts,
            path_length,
            min_clearance,
            max_collision_probability,
            digest,
        } = self;
        reached.is_none()
            && termination.is_none()
            && max_contacts.is_none()
            && path_length.is_none()
            && min_clearance.is_none()
            && max_collision_probability.is_none()
            && digest.is_none()
    }

    /// One row per key given, passing or not, in field order.
    pub fn rows(&self, outcome: &Outcome) -> Vec<CheckRow> {
        self.entries(outcome)
            .into_iter()
            .map(|entry| CheckRow {
                check: format!("expect.{}", entry.key),
                expected: entry.expected,
                measured: entry.measured,
                passed: entry.passed,
            })
            .collect()
    }

    /// Every entry that `outcome` fails (empty if all are met).
    pub fn check(&self, outcome: &Outcome) -> Vec<ExpectationFailure> {
        self.entries(outcome)
            .into_iter()
            .filter(|entry| !entry.passed)
            .map(|entry| ExpectationFailure {
                key: entry.key,
                expected: entry.expected,
                actual: entry.measured,
            })
            .collect()
    }

    fn entries(&self, outcome: &Outcome) -> Vec<Entry> {
        // Exhaustive on purpose: a new key must be checked here to compile.
        let RunExpectation {
            reached,
            termination,
            max_contacts,
            path_length,
            min_clearance,
            max_collision_probability,
            digest,
        } = self;
        let mut rows = Vec::new();
        let mut push = |key, expected: String, measured: String, passed| {
            rows.push(Entry {
                key,
                expected,
                measured,
                passed,
            });
        };
        if let Some(reached) = *reached {
            push(
                "reached",
                reached.to_string(),
                outcome.reached.to_string(),
                reached == outcome.reached,
            );
        }
        if let Some(termination) = *termination {
            push(
                "termination",
                termination.to_string(),
                outcome.termination.to_string(),
                termination == outcome.termination,
            );
        }
        if let Some(max) = *max_contacts {
            push(
                "max_contacts",
                format!("<= {max}"),
                outcome.contacts.to_string(),
                outcome.contacts <= max,
            );
        }
        if let Some(range) = path_length {
            push(
                "path_length",
                range.to_string(),
                outcome.path_length.to_string(),
                range.contains(outcome.path_length),
            );
        }
        if let Some(min) = *min_clearance {
            let actual = outcome.min_clearance.unwrap_or(f64::INFINITY);
            push(
                "min_clearance",
                format!(">= {min}"),
                actual.to_string(),
                actual >= min,
            );
        }
        if let Some(max) = *max_collision_probability {
            push(
                "max_collision_probability",
                format!("<= {max}"),
                outcome.max_collision_probability.to_string(),
                outcome.max_collision_probability <= max,
            );
        }
        if let Some(digest) = *digest {
            push(
                "digest",
                digest.to_string(),
                outcome.digest.to_string(),
                digest == outcome.digest,
            );
        }
        rows
    }
}
