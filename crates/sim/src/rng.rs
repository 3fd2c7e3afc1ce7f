//! Deterministic random-number streams, one per purpose.
//!
//! Every consumer of randomness (sampling the truth, each sensor) gets its
//! own [`StdRng`] seeded from the run seed and a fixed stream number through
//! SplitMix64, so adding an obstacle or switching a sensor off never shifts
//! the numbers another consumer sees.

use rand::SeedableRng;
use rand::rngs::StdRng;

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

/// SplitMix64 finaliser: a bijective 64-bit mix.
pub(crate) fn splitmix64(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

/// The generator of `stream` for a run with `seed`.
pub(crate) fn stream(seed: u64, stream: Stream) -> StdRng {
    StdRng::seed_from_u64(splitmix64(seed ^ splitmix64(stream.id())))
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
