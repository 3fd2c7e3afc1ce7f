//! Issue 13 item 5, properties over the whole accepted domain: for random
//! valid inputs — dimensions up to 10⁸, distances and radii from 1e-300 to
//! beyond [`LARGE_ARGUMENT`] standard deviations, variances from 1e-300 to
//! 1e300 — `collision_probability` returns either
//! `ProbabilityError::OutOfDomain` (only for `n ≥ 4` with `d/s` or `R/s`
//! above `LARGE_ARGUMENT`) or values that are never NaN, with
//! `0 ≤ F ≤ 1`, `0 ≤ 1 − F ≤ 1`, `F + (1 − F) = 1` within 1e-15 and
//! `∂F/∂d ≤ 0` finite. And `F` is non-decreasing in `R` at the finest
//! scale on sequences in the regimes where it used to wobble.

use pnf_core::probability::{LARGE_ARGUMENT, ProbabilityError, collision_probability};
use proptest::prelude::*;

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: 1024,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// Dimensions: small ones often, then log-uniform up to 10⁸.
fn dimension() -> impl Strategy<Value = u32> {
    prop_oneof![1u32..=8, (0.9f64..8.0).prop_map(|e| 10f64.powf(e) as u32),]
}

/// A scaled length (in standard deviations) near the chi bulk of `n`, tiny,
/// or huge.
fn scaled(n: u32, kind: u8, x: f64) -> f64 {
    let bulk = (n as f64).sqrt();
    match kind {
        0 => 10f64.powf(-300.0 + 300.0 * x),       // 1e-300 … 1
        1 => (bulk + 80.0 * (x - 0.5)).max(1e-3),  // around the bulk
        2 => 10f64.powf(6.0 * x),                  // 1 … 1e6
        _ => LARGE_ARGUMENT * (0.999 + 0.002 * x), // at the threshold
    }
}

fn check(n: u32, d: f64, r: f64, s2: f64) -> Result<(), TestCaseError> {
    let s = s2.sqrt();
    match collision_probability(n, d, r, s2) {
        Err(ProbabilityError::OutOfDomain { .. }) => {
            prop_assert!(
                n > 3 && (d / s > LARGE_ARGUMENT || r / s > LARGE_ARGUMENT),
                "refused inside the domain: n={n} d={d:e} R={r:e} s2={s2:e}"
            );
        }
        Err(e) => prop_assert!(false, "n={n} d={d:e} R={r:e} s2={s2:e}: {e}"),
        Ok(v) => {
            let at = format!("n={n} d={d:e} R={r:e} s2={s2:e}: {v:?}");
            prop_assert!((0.0..=1.0).contains(&v.probability), "{at}");
            prop_assert!((0.0..=1.0).contains(&v.complement), "{at}");
            prop_assert!((v.probability + v.complement - 1.0).abs() <= 1e-15, "{at}");
            prop_assert!(v.derivative.is_finite() && v.derivative <= 0.0, "{at}");
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn no_nan_and_complement_sums_to_one_across_the_domain(
        n in dimension(),
        kind_d in 0u8..4,
        kind_r in 0u8..4,
        x in 0.0f64..1.0,
        y in 0.0f64..1.0,
        zero_d in 0u8..8,
        log_s2 in -300.0f64..300.0,
    ) {
        let a = if zero_d == 0 { 0.0 } else { scaled(n, kind_d, x) };
        let b = scaled(n, kind_r, y);
        let s = 10f64.powf(0.5 * log_s2);
        let (d, r) = (a * s, b * s);
        prop_assume!(d.is_finite() && r.is_finite() && r > 0.0);
        check(n, d, r, s * s)?;
    }
}

/// `F(R)` along `R = R₀ + k·step` never decreases (each `F` within a few
/// ulps of its predecessor may tie).
fn assert_non_decreasing_in_radius(n: u32, d: f64, r0: f64, step: f64, count: usize) {
    let mut previous = collision_probability(n, d, r0, 1.0).expect("valid input");
    for k in 1..count {
        let r = r0 + k as f64 * step;
        let value = collision_probability(n, d, r, 1.0).expect("valid input");
        assert!(
            value.probability >= previous.probability * (1.0 - 4.0 * f64::EPSILON),
            "n={n} d={d} R={r}: F = {:e} after {:e}",
            value.probability,
            previous.probability
        );
        assert!(
            value.complement <= previous.complement * (1.0 + 4.0 * f64::EPSILON),
            "n={n} d={d} R={r}: 1 - F = {:e} after {:e}",
            value.complement,
            previous.complement
        );
        previous = value;
    }
}

#[test]
fn probability_is_monotone_in_radius_at_fine_scale() {
    // Lower tails of larger n (the large-ab expansion used to wobble here).
    assert_non_decreasing_in_radius(100, 84.0, 50.0, 1e-6, 200);
    assert_non_decreasing_in_radius(20, 22.34984075257723, 7.0676, 1e-7, 200);
    assert_non_decreasing_in_radius(500, 150.0, 100.0, 1e-5, 200);
    // Large odd and even n through the bulk and into the upper tail.
    assert_non_decreasing_in_radius(1373, 0.0, 37.9, 1e-3, 300);
    assert_non_decreasing_in_radius(1375, 0.0, 42.0, 1e-3, 300);
    assert_non_decreasing_in_radius(700, 100.0, 163.4, 1e-4, 200);
    // Across LARGE_ARGUMENT for n = 2 and 3.
    assert_non_decreasing_in_radius(2, 10001.0, 9999.99, 1e-3, 40);
    assert_non_decreasing_in_radius(3, 10001.0, 9999.99, 1e-3, 40);
}

#[test]
fn no_jump_at_the_large_argument_threshold() {
    // d/s just below and just above LARGE_ARGUMENT: F changes by about
    // |∂F/∂d|·Δd, not by the large-argument form's error.
    for n in [1u32, 2, 3] {
        for offset in [-30.0, -3.0, 0.0, 2.0] {
            let below = LARGE_ARGUMENT * (1.0 - 1e-12);
            let above = LARGE_ARGUMENT * (1.0 + 1e-12);
            let lo = collision_probability(n, below, below + offset, 1.0).expect("valid input");
            let hi = collision_probability(n, above, above + offset, 1.0).expect("valid input");
            let scale = lo.probability.min(lo.complement);
            let relative = (hi.probability.min(hi.complement) - scale).abs() / scale;
            assert!(
                relative < 1e-9,
                "n={n} offset={offset}: {lo:?} vs {hi:?} ({relative:e})"
            );
        }
    }
}
