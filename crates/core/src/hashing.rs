//! Deterministic mixing and hashing shared by the workspace: the SplitMix64
//! finaliser (seed derivation, jitter streams) and the 64-bit FNV-1a
//! streaming hasher (trajectory digests, content fingerprints).
//!
//! Both are fixed, documented functions rather than `std::hash` hashers:
//! their outputs are written into scenario files and logs, so they must
//! never change between Rust versions or platforms. Multi-byte values are
//! always fed to FNV-1a in **little-endian** byte order.
//!
//! * [`splitmix64`]`(x)`: `z = x + γ` (wrapping, `γ =`
//!   [`SPLITMIX64_GAMMA`]` = 0x9E3779B97F4A7C15`), then
//!   `z = (z ⊕ z≫30)·0xBF58476D1CE4E5B9`, `z = (z ⊕ z≫27)·0x94D049BB133111EB`,
//!   `z ⊕ z≫31` (Steele, Lea and Flood 2014). It is a bijection of `u64`.
//! * [`SplitMix64`]: the generator whose `i`-th output (from 0) is
//!   `splitmix64(seed + i·γ)`; [`SplitMix64::next_unit`] maps an output to
//!   `[0, 1)` by its top 53 bits.
//! * [`Fnv1a`]: `h₀ = 0xcbf29ce484222325`; per byte `b`,
//!   `h ← (h ⊕ b)·0x100000001b3` (wrapping).
//!
//! ```
//! use pnf_core::hashing::{Fnv1a, splitmix64};
//! // Published reference values.
//! assert_eq!(splitmix64(0), 0xe220_a839_7b1d_cdaf);
//! let mut hasher = Fnv1a::new();
//! hasher.write_bytes(b"a");
//! assert_eq!(hasher.finish(), 0xaf63_dc4c_8601_ec8c);
//! ```

/// The SplitMix64 increment `γ = 0x9E3779B97F4A7C15` (the odd integer
/// nearest `2⁶⁴/φ`, φ the golden ratio).
pub const SPLITMIX64_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// The SplitMix64 output function applied to `x + γ` (module docs): a
/// bijective 64-bit mix. `splitmix64(0) = 0xe220a8397b1dcdaf`, the first
/// output of the SplitMix64 generator seeded with 0.
#[inline]
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(SPLITMIX64_GAMMA);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The SplitMix64 generator: output `i` (from 0) is
/// `splitmix64(seed + i·γ)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// The generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        SplitMix64 { state: seed }
    }

    /// The next 64-bit output.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        let out = splitmix64(self.state);
        self.state = self.state.wrapping_add(SPLITMIX64_GAMMA);
        out
    }

    /// The next output as a float in `[0, 1)`: its top 53 bits times `2⁻⁵³`.
    #[inline]
    pub fn next_unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The 64-bit FNV-1a hash, fed incrementally (module docs). Multi-byte
/// values are hashed as their little-endian bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Fnv1a {
    state: u64,
}

impl Default for Fnv1a {
    /// The hash of no bytes (the offset basis).
    fn default() -> Self {
        Fnv1a::new()
    }
}

impl Fnv1a {
    /// The FNV-1a 64-bit offset basis, the hash of the empty input.
    pub const OFFSET_BASIS: u64 = 0xcbf2_9ce4_8422_2325;
    /// The FNV 64-bit prime.
    pub const PRIME: u64 = 0x0000_0100_0000_01b3;

    /// A hasher that has absorbed nothing.
    pub const fn new() -> Self {
        Fnv1a {
            state: Self::OFFSET_BASIS,
        }
    }

    /// A hasher continuing from a previous [`Fnv1a::finish`] value (e.g. a
    /// stored trajectory digest).
    pub const fn from_state(state: u64) -> Self {
        Fnv1a { state }
    }

    /// Absorbs one byte.
    #[inline]
    pub fn write_u8(&mut self, byte: u8) {
        self.state ^= u64::from(byte);
        self.state = self.state.wrapping_mul(Self::PRIME);
    }

    /// Absorbs `bytes` in order.
    #[inline]
    pub fn write_bytes(&mut self, bytes: &[u8]) {
        for &byte in bytes {
            self.write_u8(byte);
        }
    }

    /// Absorbs the UTF-8 bytes of `text` (no length prefix or terminator).
    pub fn write_str(&mut self, text: &str) {
        self.write_bytes(text.as_bytes());
    }

    /// Absorbs the 8 little-endian bytes of `value`.
    #[inline]
    pub fn write_u64(&mut self, value: u64) {
        self.write_bytes(&value.to_le_bytes());
    }

    /// Absorbs the 8 little-endian bytes of `value` (two's complement).
    #[inline]
    pub fn write_i64(&mut self, value: i64) {
        self.write_bytes(&value.to_le_bytes());
    }

    /// Absorbs the IEEE-754 bit pattern of `value` ([`f64::to_bits`]) as 8
    /// little-endian bytes; `0.0` and `−0.0` (and different NaNs) differ.
    #[inline]
    pub fn write_f64_bits(&mut self, value: f64) {
        self.write_u64(value.to_bits());
    }

    /// The hash of everything absorbed so far (the hasher can continue).
    pub fn finish(&self) -> u64 {
        self.state
    }

    /// The hash of `bytes` in one call.
    pub fn hash_bytes(bytes: &[u8]) -> u64 {
        let mut hasher = Fnv1a::new();
        hasher.write_bytes(bytes);
        hasher.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The jitter stream that `convergence` used before this module (state
    /// advanced first, then mixed), kept verbatim to prove the shared
    /// generator reproduces it bit for bit.
    struct OldConvergenceStream(u64);

    impl OldConvergenceStream {
        fn next_unit(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// `pnf-sim`'s `rng::splitmix64` as it stood, verbatim.
    fn old_sim_splitmix64(mut x: u64) -> u64 {
        x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
        x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        x ^ (x >> 31)
    }

    /// Published SplitMix64 outputs for seed 0 (e.g. the reference C code
    /// of Vigna's `splitmix64.c`), and agreement with both former copies on
    /// 10 000 inputs spread over the whole `u64` range.
    #[test]
    fn splitmix64_matches_the_reference_and_the_former_copies() {
        let mut generator = SplitMix64::new(0);
        assert_eq!(generator.next_u64(), 0xe220_a839_7b1d_cdaf);
        assert_eq!(generator.next_u64(), 0x6e78_9e6a_a1b9_65f4);
        assert_eq!(generator.next_u64(), 0x06c4_5d18_8009_454f);
        let mut x = 0x0123_4567_89ab_cdefu64;
        for seed in [0u64, 1, 99, u64::MAX] {
            let mut new = SplitMix64::new(seed);
            let mut old = OldConvergenceStream(seed);
            for _ in 0..2_500 {
                assert_eq!(new.next_unit().to_bits(), old.next_unit().to_bits());
                x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
                assert_eq!(splitmix64(x), old_sim_splitmix64(x));
            }
        }
    }

    /// `pnf-sim`'s trajectory digest (positions rounded to 1e-9, each an
    /// `i64` in little-endian bytes) and scenario fingerprint (the bytes of
    /// a text), re-implemented exactly as they stood.
    fn old_trajectory_digest(positions: &[&[f64]]) -> u64 {
        let mut state: u64 = 0xcbf2_9ce4_8422_2325;
        for position in positions {
            for &x in *position {
                let rounded = (x * 1e9).round() as i64;
                for byte in rounded.to_le_bytes() {
                    state ^= u64::from(byte);
                    state = state.wrapping_mul(0x0000_0100_0000_01b3);
                }
            }
        }
        state
    }

    fn old_fingerprint(text: &str) -> u64 {
        let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
        for byte in text.bytes() {
            hash ^= u64::from(byte);
            hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
        }
        hash
    }

    /// Published FNV-1a 64 values (the IETF draft's test vectors) and
    /// agreement with the two former `pnf-sim` loops.
    #[test]
    fn fnv1a_matches_the_reference_and_the_former_copies() {
        assert_eq!(Fnv1a::new().finish(), 0xcbf2_9ce4_8422_2325);
        assert_eq!(Fnv1a::hash_bytes(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(Fnv1a::hash_bytes(b"foobar"), 0x8594_4171_f739_67e8);

        let path: [&[f64]; 3] = [&[1.0, -2.5], &[1.000_000_000_4, 3.25], &[-1e3, 7.125e-3]];
        let mut digest = Fnv1a::new();
        for position in path {
            for &x in position {
                digest.write_i64((x * 1e9).round() as i64);
            }
        }
        assert_eq!(digest.finish(), old_trajectory_digest(&path));

        let text = "Scenario { dimension: 2, world_radius: 45.0, label: \"Δ\" }";
        let mut fingerprint = Fnv1a::default();
        fingerprint.write_str(text);
        assert_eq!(fingerprint.finish(), old_fingerprint(text));
    }

    /// The fixed-width writers are their little-endian bytes.
    #[test]
    fn fnv1a_writers_use_little_endian_bytes() {
        let value = 0x0102_0304_0506_0708u64;
        let mut a = Fnv1a::new();
        a.write_u64(value);
        assert_eq!(a.finish(), Fnv1a::hash_bytes(&value.to_le_bytes()));
        let mut b = Fnv1a::new();
        b.write_i64(-3);
        assert_eq!(b.finish(), Fnv1a::hash_bytes(&(-3i64).to_le_bytes()));
        let mut c = Fnv1a::new();
        c.write_f64_bits(-0.0);
        assert_eq!(c.finish(), Fnv1a::hash_bytes(&(1u64 << 63).to_le_bytes()));
        let mut d = Fnv1a::new();
        d.write_f64_bits(0.0);
        assert_ne!(c, d);
    }
}
