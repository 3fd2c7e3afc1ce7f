//! `n = 2` below the large-ab expansion's range: the Neumann series of the
//! Marcum Q function, with the Bessel functions from Miller's backward
//! recurrence.
//!
//! With `a = d/s`, `b = R/s`, `ξ = ab`, `z = (b − a)²/2` and
//! `Ĩ_k = e^{−ξ} I_k(ξ)`, since `e^{−(a²+b²)/2} = e^{−z} e^{−ξ}`:
//!
//! * for `b > a`: `1 − F = Q₁(a, b) = e^{−z} Σ_{k≥0} (a/b)^k Ĩ_k`;
//! * for `b < a`: `F = 1 − Q₁(a, b) = e^{−z} Σ_{k≥1} (b/a)^k Ĩ_k`;
//! * `G = Σ_j p_j t_j = e^{−z} (b/a) Ĩ₁`, so `∂F/∂d = −(d/s²) G`.
//!
//! Every term is positive, so each side is computed directly. The `Ĩ_k`
//! come from `I_{k−1} = I_{k+1} + (2k/ξ) I_k` run downwards from
//! `r_{N+1} = 0, r_N = 1` (stable in that direction; the start's error decays
//! like `(I_N/I_k)²`), normalised by `e^{ξ} = I₀ + 2 Σ_{k≥1} I_k`, all positive
//! again. `N` comes from [`START_INDEX`], calibrated against mpmath. Two steps are taken per pass (the second
//! from the pass's inputs), so the dependency chains advance two indices per
//! multiply-add.
//!
//! Used for `ξ ∈ [`[`MIN_XI`]`, `[`BULK_MAX_XI`]`)`, and on to [`MAX_XI`] in
//! the tails (`σ = (b − a)²/(2ab) > 2`, where the large-ab expansion would
//! need a slow downward recurrence), when `b < a` or `b² ≥ a² + 2`: for `a < b <
//! √(a² + 2)` the direct side is `F` (it can be tiny when `a` and `b` are),
//! which this series cannot give without cancellation; the caller then sums
//! the Poisson mixture.

use super::MixtureSums;
use super::special::TailExponent;

/// Smallest `ξ = ab` handled (below it the Poisson series needs only a few
/// terms, and `2k/ξ` grows large).
pub const MIN_XI: f64 = 1e-3;
/// Largest `ξ` handled (exclusive): the end of [`START_INDEX`].
pub const MAX_XI: f64 = 64.0;
/// Below this `ξ` (the large-ab expansion's threshold) the Neumann series
/// is used everywhere; above it, up to [`MAX_XI`], only in the tails
/// (`σ > 2`). Measured: in the bulk at `ξ ∈ [18, 40]` the expansion is ~1.5×
/// faster (this recurrence is latency-bound, 20–25 dependent passes).
pub const BULK_MAX_XI: f64 = super::asymptotic::MIN_XI;

/// Miller start index `N` for `ξ ∈ (c − 1, c]`, entry `c − 1`, `c = 1..=64`:
/// the smallest `N` giving `Ĩ₀`, `Ĩ₁` and `Σ Ĩ_k` to 1e-15 at
/// `ξ = c − 1, c − ¾, …, c` (mpmath, 30 digits), plus 3.
const START_INDEX: [usize; 64] = [
    16, 19, 22, 24, 26, 27, 28, 30, 31, 32, 34, 35, 36, 37, 38, 39, 40, 40, 41, 42, 43, 44, 45, 45,
    46, 47, 48, 48, 49, 50, 50, 51, 52, 53, 53, 54, 54, 55, 56, 56, 57, 58, 58, 59, 59, 60, 60, 61,
    62, 62, 63, 63, 64, 64, 65, 65, 66, 66, 67, 67, 68, 68, 69, 69,
];

/// `F`, `1 − F` and `G` for `n = 2` (`∂F/∂d = −(d/s²) G`), or `None` outside
/// the domain in the module doc. `a = d/s`, `b = R/s` from the caller.
#[inline]
pub(super) fn neumann_series(
    distance: f64,
    radius: f64,
    variance: f64,
    a: f64,
    b: f64,
) -> Option<MixtureSums> {
    let xi = a * b;
    let outside = b > a && b * b < a * a + 2.0;
    let bulk_or_tail = xi < BULK_MAX_XI || (b - a) * (b - a) > 4.0 * xi; // σ > 2
    if !(MIN_XI..MAX_XI).contains(&xi) || !bulk_or_tail || outside {
        return None;
    }
    let exp_neg_z = TailExponent::new(radius, distance, variance)?.exp_neg();
    let ratio = if b > a { a / b } else { b / a }; // ζ < 1
    // An even start index, so that the passes end exactly at (r₁, r₀).
    let start = (START_INDEX[(xi.ceil() as usize).clamp(1, START_INDEX.len()) - 1] + 1) & !1;
    let two_over_xi = 2.0 / xi;
    let ratio_sq = ratio * ratio;
    let (mut r_above, mut r) = (0.0, 1.0); // (r_{k+1}, r_k)
    let mut horner = 0.0; // Σ_{i>k} ζ^{i−k−1} r_i, then Σ_{i≥1} ζ^{i−1} r_i
    let mut norm_tail = 0.0; // Σ_{i≥k+1} r_i
    let mut k = start;
    while k >= 2 {
        let c_k = k as f64 * two_over_xi;
        let c_below = (k - 1) as f64 * two_over_xi;
        // r_{k−1} = r_{k+1} + c_k r_k; r_{k−2} = (1 + c_{k−1} c_k) r_k + c_{k−1} r_{k+1}.
        let r_1 = r_above + c_k * r;
        let r_2 = (1.0 + c_below * c_k) * r + c_below * r_above;
        // Horner two indices at a time: H_{k−1} = r_{k−1} + ζ r_k + ζ² H_{k+1}.
        horner = (r_1 + ratio * r) + ratio_sq * horner;
        norm_tail += r + r_1;
        (r_above, r) = (r_1, r_2);
        k -= 2;
    }
    // Now r = r₀, r_above = r₁, horner = Σ_{i≥1} ζ^{i−1} r_i.
    let inv_norm = 1.0 / (r + 2.0 * norm_tail);
    let bessel_sum = exp_neg_z * (b / a) * r_above * inv_norm;
    if b > a {
        let complement = exp_neg_z * (r + ratio * horner) * inv_norm;
        Some(MixtureSums {
            probability: 1.0 - complement,
            complement,
            bessel_sum,
        })
    } else {
        let probability = exp_neg_z * ratio * horner * inv_norm;
        Some(MixtureSums {
            probability,
            complement: 1.0 - probability,
            bessel_sum,
        })
    }
}
