//! Numbers as a person reads them in messages and tables.

/// `value` in Rust's shortest round-trip text, in exponent form outside
/// `[1e-5, 1e16)` where plain digits would be long (`1e300`, `2.5e-9`),
/// plainly otherwise (`0.1`, `42`, `123456`); `NaN`, `inf` and `-inf` as
/// such.
pub fn readable(value: f64) -> String {
    let magnitude = value.abs();
    if value.is_finite() && value != 0.0 && !(1e-5..1e16).contains(&magnitude) {
        format!("{value:e}")
    } else {
        format!("{value}")
    }
}

/// A byte count with a binary-prefixed unit (`512 B`, `1.5 KiB`, `4.0 GiB`).
pub fn bytes(count: u64) -> String {
    const UNITS: [&str; 5] = ["B", "KiB", "MiB", "GiB", "TiB"];
    let mut value = count as f64;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{count} B")
    } else {
        format!("{value:.1} {}", UNITS[unit])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Guards the example: 1e300 is printed as `1e300`, not as 301
    /// digits; ordinary values keep their plain form; the cut-offs are
    /// where plain digits get longer than about sixteen characters.
    #[test]
    fn readable_uses_exponents_only_for_long_numbers() {
        assert_eq!(readable(1e300), "1e300");
        assert_eq!(readable(-2.5e-9), "-2.5e-9");
        assert_eq!(readable(0.1), "0.1");
        assert_eq!(readable(123456.0), "123456");
        assert_eq!(readable(1e16), "1e16");
        assert_eq!(readable(1e15), "1000000000000000");
        assert_eq!(readable(0.0), "0");
        assert_eq!(readable(f64::NAN), "NaN");
        assert_eq!(readable(f64::INFINITY), "inf");
        assert_eq!(readable(1e-5), "0.00001");
        assert_eq!(readable(-2.5e-300), "-2.5e-300");
    }

    /// Guards the units of byte counts in progress lines and the log-size
    /// refusal.
    #[test]
    fn bytes_use_binary_prefixes() {
        assert_eq!(bytes(512), "512 B");
        assert_eq!(bytes(1536), "1.5 KiB");
        assert_eq!(bytes(4 << 30), "4.0 GiB");
    }
}
