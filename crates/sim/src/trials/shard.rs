//! Shards: part `i` of `count` runs the trial indices `≡ i (mod count)`.

use serde::{Deserialize, Serialize};

use super::TrialsError;

/// Part `index` of `count`: the trial indices `≡ index (mod count)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This part, `0 <= index < count`.
    pub index: u64,
    /// Number of parts, `>= 1`.
    pub count: u64,
}

impl Shard {
    /// Parses `I/COUNT`.
    pub fn parse(text: &str) -> Result<Shard, TrialsError> {
        let invalid = || TrialsError::InvalidShard(text.to_string());
        let (index, count) = text.split_once('/').ok_or_else(invalid)?;
        let index: u64 = index.trim().parse().map_err(|_| invalid())?;
        let count: u64 = count.trim().parse().map_err(|_| invalid())?;
        if count == 0 || index >= count {
            return Err(invalid());
        }
        Ok(Shard { index, count })
    }

    /// How many of the trial indices `0..trials` belong to this part.
    pub fn trials_in(&self, trials: u64) -> u64 {
        if self.index >= trials {
            0
        } else {
            (trials - self.index - 1) / self.count + 1
        }
    }

    /// The trial index of this part's `ordinal`-th trial (0-based).
    pub fn trial(&self, ordinal: u64) -> u64 {
        self.index + ordinal * self.count
    }

    /// Whether trial `trial` belongs to this part.
    pub fn contains(&self, trial: u64) -> bool {
        trial % self.count == self.index
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}
