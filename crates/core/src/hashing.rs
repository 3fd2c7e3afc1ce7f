//! The two integer hashes the workspace uses, each implemented once:
//! SplitMix64 (seed mixing: trial seeds, random-stream seeds, certificate
//! jitter) and 64-bit FNV-1a (trajectory digests, scenario fingerprints).
//! Both are fixed, published algorithms, so their outputs never change
//! with a crate version.

/// The SplitMix64 finaliser (Steele, Lea & Flood 2014): a bijective mix of
/// `x + 0x9E3779B97F4A7C15`.
pub fn splitmix64(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

/// 64-bit FNV-1a (Fowler–Noll–Vo): offset basis `0xcbf29ce484222325`,
/// prime `0x100000001b3`, one byte at a time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Fnv1a(u64);

impl Fnv1a {
    /// The offset basis: the hash of no bytes.
    pub const OFFSET_BASIS: u64 = 0xcbf2_9ce4_8422_2325;
    /// The FNV prime.
    pub const PRIME: u64 = 0x0000_0100_0000_01b3;

    /// The hash of no bytes.
    pub fn new() -> Self {
        Fnv1a(Self::OFFSET_BASIS)
    }

    /// A hasher continuing from `state` (e.g. a stored digest).
    pub fn from_state(state: u64) -> Self {
        Fnv1a(state)
    }

    /// Absorbs `bytes` in order.
    pub fn write(&mut self, bytes: &[u8]) {
        for &byte in bytes {
            self.0 ^= u64::from(byte);
            self.0 = self.0.wrapping_mul(Self::PRIME);
        }
    }

    /// The hash so far.
    pub fn finish(&self) -> u64 {
        self.0
    }
}

impl Default for Fnv1a {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Guards the published reference values: FNV-1a("") is the offset basis,
    // FNV-1a("a") = 0xaf63dc4c8601ec8c, FNV-1a("foobar") = 0x85944171f73967e8
    // (the FNV authors' test vectors); SplitMix64 from state 0 gives
    // 0xe220a8397b1dcdaf, the first output of the reference generator.
    #[test]
    fn reference_values() {
        assert_eq!(Fnv1a::new().finish(), 0xcbf2_9ce4_8422_2325);
        let mut a = Fnv1a::new();
        a.write(b"a");
        assert_eq!(a.finish(), 0xaf63_dc4c_8601_ec8c);
        let mut foobar = Fnv1a::new();
        foobar.write(b"foobar");
        assert_eq!(foobar.finish(), 0x8594_4171_f739_67e8);
        assert_eq!(splitmix64(0), 0xe220_a839_7b1d_cdaf);
    }
}
