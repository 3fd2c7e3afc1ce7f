//! Deterministic random-number streams, one per purpose.
//!
//! Every consumer of randomness (sampling the truth, each sensor) gets its
//! own generator seeded from the run seed and a fixed stream number through
//! SplitMix64, so adding an obstacle or switching a sensor off never shifts
//! the numbers another consumer sees.
//!
//! **The generator is named, not "the standard one".** Each stream is a
//! [`ChaCha12Rng`] (the `chacha20` crate, ChaCha with 12 rounds) seeded by
//! `rand_core`'s `SeedableRng::seed_from_u64` (a PCG32 expansion of the
//! 64-bit seed into the 256-bit key, documented as value-stable by
//! `rand_core`). This is bit-for-bit what `rand` 0.10's `StdRng` is today,
//! so the golden digests did not move when it was made explicit; unlike
//! `StdRng` it cannot silently change with a `rand` release. Normal
//! deviates come from `rand_distr`'s ziggurat, pinned by `Cargo.lock`.

use chacha20::ChaCha12Rng;
use rand::SeedableRng;

/// The generator behind every random stream.
pub(crate) type StreamRng = ChaCha12Rng;

/// What a random stream is used for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Stream {
    /// Drawing the true poses from the beliefs.
    Truth,
    /// Noise of the robot's position sensor.
    RobotSensor,
    /// Noise of the position sensor of obstacle `i`.
    ObstacleSensor(usize),
}

impl Stream {
    fn id(self) -> u64 {
        match self {
            Stream::Truth => 1,
            Stream::RobotSensor => 2,
            Stream::ObstacleSensor(index) => 1_000 + index as u64,
        }
    }
}

pub(crate) use pnf_core::hashing::splitmix64;

/// The generator of `stream` for a run with `seed`.
pub(crate) fn stream(seed: u64, stream: Stream) -> StreamRng {
    StreamRng::seed_from_u64(splitmix64(seed ^ splitmix64(stream.id())))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    // Guards stream independence and reproducibility: same (seed, stream) →
    // same numbers; different streams or seeds → different numbers.
    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: u64 = stream(7, Stream::Truth).random();
        let b: u64 = stream(7, Stream::Truth).random();
        let c: u64 = stream(7, Stream::RobotSensor).random();
        let d: u64 = stream(8, Stream::Truth).random();
        let e: u64 = stream(7, Stream::ObstacleSensor(0)).random();
        let f: u64 = stream(7, Stream::ObstacleSensor(1)).random();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, d);
        assert_ne!(e, f);
    }
}
