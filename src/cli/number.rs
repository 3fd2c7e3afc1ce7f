//! Numbers in messages and tables: Rust's shortest round-trip text, in
//! exponent form outside `[1e-5, 1e16)` (an input of `1e300` is shown as
//! `1e300`, not 301 digits).

/// `x` readably; see the module documentation.
pub fn readable(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-5..1e16).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

#[cfg(test)]
mod tests {
    use super::readable;

    // Guards the switch to exponent form: huge and tiny values stay short,
    // everyday ones print as before.
    #[test]
    fn huge_and_tiny_values_are_short() {
        assert_eq!(readable(1e300), "1e300");
        assert_eq!(readable(-2.5e-300), "-2.5e-300");
        assert_eq!(readable(1e16), "1e16");
        assert_eq!(readable(0.01), "0.01");
        assert_eq!(readable(10.0), "10");
        assert_eq!(readable(0.0), "0");
        assert_eq!(readable(f64::NAN), "NaN");
    }
}
