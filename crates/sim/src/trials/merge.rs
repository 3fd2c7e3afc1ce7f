//! Joining the shards of one study into the study an unsharded run
//! produces.

use super::{Study, TrialsError};
use crate::scenario::ControllerKind;

impl Study {
    /// Joins shard outputs of one study. The parts must agree on the
    /// scenario fingerprint, seed, trial count, controllers and `k`, and no
    /// run may appear twice. The result has `shard = None`; it is
    /// `complete` when every run of the study is present and finished.
    pub fn merge(parts: Vec<Study>) -> Result<Study, TrialsError> {
        let mut parts = parts.into_iter();
        let mut merged = parts.next().ok_or(TrialsError::Empty)?;
        let mut all_complete = merged.complete;
        for (position, part) in parts.enumerate() {
            let part_no = position + 1;
            let mismatch = |field, first: String, other: String| TrialsError::Mismatch {
                field,
                first,
                other,
                part: part_no,
            };
            if part.fingerprint != merged.fingerprint {
                return Err(mismatch(
                    "scenario",
                    format!("{} ({})", merged.scenario, merged.fingerprint),
                    format!("{} ({})", part.scenario, part.fingerprint),
                ));
            }
            if part.seed != merged.seed {
                return Err(mismatch(
                    "seed",
                    merged.seed.to_string(),
                    part.seed.to_string(),
                ));
            }
            if part.trials != merged.trials {
                return Err(mismatch(
                    "trials",
                    merged.trials.to_string(),
                    part.trials.to_string(),
                ));
            }
            if part.controllers != merged.controllers {
                let names = |c: &[ControllerKind]| {
                    c.iter().map(|c| c.as_str()).collect::<Vec<_>>().join(",")
                };
                return Err(mismatch(
                    "controllers",
                    names(&merged.controllers),
                    names(&part.controllers),
                ));
            }
            if part.threshold != merged.threshold {
                return Err(mismatch(
                    "threshold",
                    merged.threshold.clone(),
                    part.threshold.clone(),
                ));
            }
            if part.k.to_bits() != merged.k.to_bits() {
                return Err(mismatch("k", merged.k.to_string(), part.k.to_string()));
            }
            all_complete &= part.complete;
            merged.rows.extend(part.rows);
        }
        let order = |c: ControllerKind| merged.controllers.iter().position(|x| *x == c);
        let mut rows = std::mem::take(&mut merged.rows);
        rows.sort_by_key(|r| (r.index, order(r.controller)));
        for pair in rows.windows(2) {
            if pair[0].index == pair[1].index && pair[0].controller == pair[1].controller {
                return Err(TrialsError::Duplicate {
                    index: pair[0].index,
                    controller: pair[0].controller.as_str().to_string(),
                });
            }
        }
        let expected = merged.trials as usize * merged.controllers.len();
        merged.complete = all_complete && rows.len() == expected;
        merged.rows = rows;
        merged.shard = None;
        Ok(merged)
    }
}
