//! Cross-checks between the methods of this module where their domains
//! overlap: each fast method against the general peak-started series
//! (`series::peak_mixture`, a different algorithm: both sweeps interleaved,
//! Loader's saddle-point prefactor), at seeded random points. The accuracy
//! itself is pinned by the reference tables (`tests/reference_table.rs`);
//! these tests guard the seams, where a method must agree with its
//! neighbour to near rounding.
//!
//! Tolerance: both sides are accurate to a few `eps·cond` (cond the
//! reference table's condition number (`tests/data/README.md`), at most about `(a + b)·|a − b| + 1`
//! for these points), so they must agree to
//! `2e-14·(1 + (a + b)·|a − b|)` relative — a hundredth of the tests'
//! accuracy tolerance `8·eps·cond`, and well above rounding.

use super::{MixtureSums, asymptotic, neumann, series, small_peak, sphere};
use rand::{RngExt, SeedableRng, rngs::StdRng};

/// Relative difference, zero when both are zero.
fn relative_difference(x: f64, y: f64) -> f64 {
    if x == y { 0.0 } else { ((x - y) / y).abs() }
}

/// Agreement tolerance for scaled distance `a` and radius `b` (module doc).
fn tolerance(a: f64, b: f64) -> f64 {
    2e-14 * (1.0 + (a + b) * (a - b).abs())
}

/// The general series' `F`, `1 − F` and `G` at `a = d/s`, `b = R/s` (s = 1).
fn general(dimension: u32, a: f64, b: f64) -> MixtureSums {
    let (mu, y) = (0.5 * a * a, 0.5 * b * b);
    let j0 = series::peak_index(dimension, mu, y) as f64;
    series::peak_mixture(dimension, mu, y, j0).expect("converges")
}

/// Asserts the smaller of F, 1 − F (the side computed directly) and G agree.
fn assert_agrees(label: &str, dimension: u32, a: f64, b: f64, got: MixtureSums) {
    let want = general(dimension, a, b);
    let tol = tolerance(a, b);
    let (got_small, want_small) = if want.probability <= want.complement {
        (got.probability, want.probability)
    } else {
        (got.complement, want.complement)
    };
    let errors = [
        relative_difference(got_small, want_small),
        relative_difference(got.bessel_sum, want.bessel_sum),
    ];
    assert!(
        errors[0] <= tol && errors[1] <= tol,
        "{label}: n={dimension} a={a} b={b}: got {got:?}, general series {want:?}, \
         relative differences {errors:?} > {tol:e}"
    );
}

/// The large-ab expansion (forward and, for odd n, downward recurrence)
/// agrees with the general series wherever it accepts a point: 4000 points
/// with ab log-uniform in [12, 600] (so across its threshold ab = 18) and
/// b/a log-uniform in [0.05, 20] (across σ = 2), n = 1…12 (n > 8 takes the
/// untabulated Hankel ratios). At least half of the points must be
/// accepted, so the test cannot pass vacuously.
#[test]
fn large_ab_expansion_agrees_with_the_general_series() {
    let mut rng = StdRng::seed_from_u64(2026);
    let mut accepted = 0;
    let total = 4000;
    for _ in 0..total {
        let dimension = rng.random_range(1..=12u32);
        let xi = 10f64.powf(rng.random_range(12f64.log10()..600f64.log10()));
        let rho = 10f64.powf(rng.random_range(-1.3..1.3));
        let (a, b) = ((xi / rho).sqrt(), (xi * rho).sqrt());
        if (a - b).abs() > 37.0 {
            continue;
        }
        if let Some(got) = asymptotic::large_xi_expansion(dimension, a, b, 1.0, a, b) {
            accepted += 1;
            assert_agrees("expansion", dimension, a, b, got);
        }
    }
    assert!(accepted * 2 >= total, "only {accepted} of {total} accepted");
}

/// The small-peak series agrees with the general series for every peak
/// index it takes (0…16): 3000 points with ab log-uniform in [1e-3, 34] and
/// b/a log-uniform in [1e-2, 1e2], n = 1…12 (n > 8 forms the peak weight
/// from its logarithm).
#[test]
fn small_peak_series_agrees_with_the_general_series() {
    let mut rng = StdRng::seed_from_u64(7);
    let mut checked = 0;
    for _ in 0..3000 {
        let dimension = rng.random_range(1..=12u32);
        let xi = 10f64.powf(rng.random_range(-3.0..34f64.log10()));
        let rho = 10f64.powf(rng.random_range(-2.0..2.0));
        let (a, b) = ((xi / rho).sqrt(), (xi * rho).sqrt());
        if (a - b).abs() > 37.0 {
            continue;
        }
        let (mu, y) = (0.5 * a * a, 0.5 * b * b);
        let j0 = series::peak_index(dimension, mu, y);
        if j0 > small_peak::MAX_PEAK {
            continue;
        }
        let sums = small_peak::small_peak_mixture(dimension, mu, y, j0).expect("converges");
        checked += 1;
        assert_agrees("small peak", dimension, a, b, sums);
    }
    assert!(checked >= 2000, "only {checked} points checked");
}

/// The n = 3 closed form agrees with the general series wherever it accepts
/// a point (its derivative ∂F/∂a equals −a·G): 3000 points with a uniform in
/// [1e-3, 40] and b uniform in [1e-3, 40]; at least a third accepted.
#[test]
fn sphere_closed_form_agrees_with_the_general_series() {
    let mut rng = StdRng::seed_from_u64(3);
    let mut accepted = 0;
    let total = 3000;
    for _ in 0..total {
        let a: f64 = rng.random_range(1e-3..40.0);
        let b: f64 = rng.random_range(1e-3..40.0);
        if (a - b).abs() > 37.0 {
            continue;
        }
        if let Some(unit) = sphere::sphere_closed_form(a, b) {
            accepted += 1;
            let sums = MixtureSums {
                probability: unit.probability,
                complement: unit.complement,
                bessel_sum: -unit.derivative / a,
            };
            assert_agrees("sphere", 3, a, b, sums);
        }
    }
    assert!(accepted * 3 >= total, "only {accepted} of {total} accepted");
}

/// The n = 2 Neumann series agrees with the general series wherever it
/// accepts a point: 3000 points with ab log-uniform in [1e-3, 64] (its bulk
/// below 18, its tails above) and b/a log-uniform in [1e-2, 1e2]; at least
/// half accepted.
#[test]
fn neumann_series_agrees_with_the_general_series() {
    let mut rng = StdRng::seed_from_u64(11);
    let mut accepted = 0;
    let total = 3000;
    for _ in 0..total {
        let xi = 10f64.powf(rng.random_range(-3.0..64f64.log10()));
        let rho = 10f64.powf(rng.random_range(-2.0..2.0));
        let (a, b) = ((xi / rho).sqrt(), (xi * rho).sqrt());
        if (a - b).abs() > 37.0 {
            continue;
        }
        if let Some(got) = neumann::neumann_series(a, b, 1.0, a, b) {
            accepted += 1;
            assert_agrees("neumann", 2, a, b, got);
        }
    }
    assert!(accepted * 2 >= total, "only {accepted} of {total} accepted");
}
