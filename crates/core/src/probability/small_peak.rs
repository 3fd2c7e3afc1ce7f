//! The Poisson-mixture series when its peak index `j₀` is small (at most
//! [`MAX_PEAK`]), summed as two plain sequential sweeps.
//!
//! Notation as in [`super::series`]: weights relative to the peak,
//! `p̃_j = p_j/p_{j₀}`, `t̃_m = t_m/t_{j₀}`. Below the peak there are only
//! `j₀` terms, so that sweep runs to index 0 without tests; above it the
//! sweep stops on the log-concave tail bound. With so short a downward sweep
//! there is nothing to gain from interleaving the sweeps (the general
//! routine's reason for its block structure), and each side needs fewer sums:
//!
//! * **F directly** (`y < μ + h`), downward sweep first:
//!   `F/(p_{j₀}t_{j₀}) = c₀ + Σ_{j<j₀} p̃_j P̂_j + Σ_{m>j₀} t̃_m (c₀ + S_m)`, with
//!   `c₀ = Σ_{j≤j₀} p̃_j`, `P̂_j = Σ_{j≤m<j₀} t̃_m`, `S_m = Σ_{j₀<j≤m} p̃_j`
//!   (the last sum is `Σ_m t_m C_m`, `C_m` the Poisson CDF: its anchor and
//!   paired parts of the general routine merged into one log-concave series);
//! * **1 − F directly** (otherwise), upward sweep first:
//!   `(1 − F)/(p_{j₀}t_{j₀}) = Σ_{j>j₀} p̃_j Q̂_j + Σ_{m<j₀} t̃_m T̃_m + Q̃(h, y) T̃_{−1}`,
//!   with `Q̂_j = Σ_{j₀≤m<j} t̃_m`, `T̃_m = Σ_{j>m} p̃_j` (the upper Poisson
//!   tail, `= W + 1 + Σ_{m<j<j₀} p̃_j` below the peak, `W = Σ_{j>j₀} p̃_j`) and
//!   `Q̃(h, y) = Q(h, y)/t_{j₀}`. It is `1 − F = Q(h,y) + Σ_m t_m T_m` split at
//!   the peak, every term positive.
//!
//! `G = Σ p_j t_j` is summed alongside. Every series here is log-concave in
//! its index, so past its largest term the rest is below `term·r/(1 − r)`,
//! `r` the last ratio; a sweep stops once that is below `TOLERANCE` of the
//! total for each sum it carries.

use super::MixtureSums;
use super::series::{UpwardFactors, log_poisson_pair, rescale, scaled_upper_gamma};

/// Relative size of the last term at which an upward sum stops (its rest is
/// then at most that term): 1e-16, a thousandth of the accuracy goal.
const TOLERANCE: f64 = 1e-16;
/// Largest peak index summed here (the general routine takes larger ones).
pub(super) const MAX_PEAK: usize = 40;
/// Dimensions for which `1/(j!·Γ(n/2 + j + 1))` is tabulated.
const TABULATED_DIMENSIONS: usize = 8;
/// Largest `μ + y` for which the peak weight is formed directly (below it
/// `e^{−(μ+y)}` and the powers are far from under- and overflow, and the
/// exponent's rounding, `(μ + y)·eps`, is within the input's own condition).
const DIRECT_PEAK_LIMIT: f64 = 300.0;

/// `1/(j!·Γ(n/2 + j + 1))` for `n = 1..=8` (row `n − 1`) and `j ≤ MAX_PEAK`.
static INVERSE_FACTORIALS: [[f64; MAX_PEAK + 1]; TABULATED_DIMENSIONS] = {
    const SQRT_PI: f64 = 1.772_453_850_905_516;
    let mut table = [[0.0; MAX_PEAK + 1]; TABULATED_DIMENSIONS];
    let mut row = 0;
    while row < TABULATED_DIMENSIONS {
        let h = (row + 1) as f64 / 2.0;
        // Γ(h + 1): h! for integer h, √π·Π_{i=0}^{h−½}(i + ½) otherwise.
        let mut gamma = if (row + 1) % 2 == 0 { 1.0 } else { SQRT_PI };
        let mut x = if (row + 1) % 2 == 0 { 1.0 } else { 0.5 };
        while x <= h {
            gamma *= x;
            x += 1.0;
        }
        let mut factorial = 1.0;
        let mut j = 0;
        while j <= MAX_PEAK {
            if j > 0 {
                factorial *= j as f64;
                gamma *= h + j as f64;
            }
            table[row][j] = 1.0 / (factorial * gamma);
            j += 1;
        }
        row += 1;
    }
    table
};

/// The tail test for a log-concave series: once the ratio of successive
/// terms is at most ½ the rest is at most the last term, so the series may
/// stop when that is below `TOLERANCE` of its total.
#[inline(always)]
fn tail_negligible(term: f64, previous: f64, total: f64) -> bool {
    term <= 0.5 * previous && term <= TOLERANCE * total
}

/// `p_{j₀} t_{j₀}` directly where that is safe, else `None`.
#[inline]
fn direct_peak_weight(dimension: u32, mu: f64, y: f64, j0: usize) -> Option<f64> {
    let inverse = INVERSE_FACTORIALS.get(dimension as usize - 1)?[j0];
    if mu + y > DIRECT_PEAK_LIMIT {
        return None;
    }
    // y^h: whole powers and one square root for odd n.
    let mut y_pow_h = if dimension % 2 == 1 { y.sqrt() } else { 1.0 };
    for _ in 0..dimension / 2 {
        y_pow_h *= y;
    }
    let product = mu * y;
    let mut power = 1.0;
    for _ in 0..j0 {
        power *= product;
    }
    Some((-(mu + y)).exp() * power * y_pow_h * inverse)
}

/// `weight · sum` for each sum, the weight `p_{j₀} t_{j₀}` formed directly
/// or, where that is not safe, from its logarithm in Loader's form.
#[inline]
fn scale_by_peak(dimension: u32, mu: f64, y: f64, j0: usize, sums: [f64; 2]) -> [f64; 2] {
    match direct_peak_weight(dimension, mu, y, j0) {
        Some(weight) => sums.map(|sum| weight * sum),
        None => {
            let h = 0.5 * dimension as f64;
            let peak = j0 as f64;
            rescale(log_poisson_pair(peak, mu, h + peak, y), sums)
        }
    }
}

/// Most terms an upward sweep takes before leaving the point to the general
/// routine (not reached for such peaks, whose terms fall at least
/// geometrically once `m > max(μ, y)`).
const MAX_UPWARD_TERMS: usize = 2000;

/// Sums the mixture for `n ≥ 1`, `μ ≥ 0`, `y > 0` with peak index
/// `j0 ≤ MAX_PEAK`. `None` if an upward sweep has not converged within
/// [`MAX_UPWARD_TERMS`]; the caller then uses the general routine.
pub(super) fn small_peak_mixture(
    dimension: u32,
    mu: f64,
    y: f64,
    j0: usize,
) -> Option<MixtureSums> {
    let h = 0.5 * dimension as f64;
    let peak = j0 as f64;
    let (inv_mu, inv_y) = (1.0 / mu, 1.0 / y);
    if y < mu + h {
        // ----- F directly. Downward: c0 = Σ_{j≤j0} p̃_j, Σ p̃_j P̂_j, Σ p̃_j t̃_j.
        let (mut p, mut t) = (1.0, 1.0);
        let (mut poisson, mut paired, mut bessel_down, mut partial_gamma) = (1.0, 0.0, 0.0, 0.0);
        let mut m = peak;
        for _ in 0..j0 {
            // from index m to m − 1
            p *= m * inv_mu;
            t *= (h + m) * inv_y;
            m -= 1.0;
            partial_gamma += t; // P̂_{m}
            poisson += p;
            paired += p * partial_gamma;
            bessel_down += p * t;
        }
        // Upward: Σ t̃_m (c0 + S_m) and Σ p̃_m t̃_m.
        let (mut p, mut t) = (1.0, 1.0);
        let (mut upper, mut bessel_up, mut partial_poisson) = (0.0, 0.0, 0.0);
        let (mut last_upper, mut last_bessel) = (poisson, 1.0);
        let mut converged = false;
        let mut factors = UpwardFactors::new(dimension, j0, mu, y);
        for _ in 0..MAX_UPWARD_TERMS {
            let (ratio_p, ratio_t) = factors.next();
            p *= ratio_p;
            t *= ratio_t;
            partial_poisson += p; // S_m
            let upper_term = t * (poisson + partial_poisson);
            let bessel_term = p * t;
            upper += upper_term;
            bessel_up += bessel_term;
            if tail_negligible(upper_term, last_upper, poisson + paired + upper)
                && tail_negligible(bessel_term, last_bessel, 1.0 + bessel_down + bessel_up)
            {
                converged = true;
                break;
            }
            (last_upper, last_bessel) = (upper_term, bessel_term);
        }
        if !converged {
            return None;
        }
        let sum_f = poisson + paired + upper;
        let sum_g = 1.0 + bessel_down + bessel_up;
        let [probability, bessel_sum] = scale_by_peak(dimension, mu, y, j0, [sum_f, sum_g]);
        Some(MixtureSums {
            probability,
            complement: 1.0 - probability,
            bessel_sum,
        })
    } else {
        // ----- 1 − F directly. Upward: W = Σ_{j>j0} p̃_j, Σ p̃_j Q̂_j, Σ p̃_j t̃_j.
        let (mut p, mut t) = (1.0, 1.0);
        let (mut upper_poisson, mut paired, mut bessel_up, mut partial_gamma) =
            (0.0, 0.0, 0.0, 0.0);
        let (mut last_p, mut last_paired, mut last_bessel) = (1.0, 0.0, 1.0);
        let mut converged = false;
        let mut factors = UpwardFactors::new(dimension, j0, mu, y);
        for _ in 0..MAX_UPWARD_TERMS {
            let (ratio_p, ratio_t) = factors.next();
            partial_gamma += t; // Q̂_{m+1} = Q̂_m + t̃_m
            p *= ratio_p;
            t *= ratio_t;
            upper_poisson += p;
            let paired_term = p * partial_gamma;
            let bessel_term = p * t;
            paired += paired_term;
            bessel_up += bessel_term;
            // Each tail against a part of its own total (a stricter test):
            // `paired` for the paired series, the Poisson mass for W (which
            // enters every T̃_m), the Bessel sum for G.
            if tail_negligible(paired_term, last_paired, paired)
                && tail_negligible(p, last_p, 1.0 + upper_poisson)
                && tail_negligible(bessel_term, last_bessel, 1.0 + bessel_up)
            {
                converged = true;
                break;
            }
            (last_p, last_paired, last_bessel) = (p, paired_term, bessel_term);
        }
        if !converged {
            return None;
        }
        // Downward: Σ_{m<j0} t̃_m T̃_m, T̃_m = 1 + W + Σ_{m<j<j0} p̃_j.
        let (mut p, mut t) = (1.0, 1.0);
        let mut tail_poisson = 1.0 + upper_poisson; // T̃_{m} for m = j0 − 1
        let (mut lower, mut bessel_down) = (0.0, 0.0);
        let mut m = peak;
        for _ in 0..j0 {
            p *= m * inv_mu;
            t *= (h + m) * inv_y;
            m -= 1.0;
            lower += t * tail_poisson; // t̃_m T̃_m
            bessel_down += p * t;
            tail_poisson += p; // T̃_{m−1} = T̃_m + p̃_m
        }
        // Q(h,y) times the whole Poisson mass T̃_{−1}; t̃_0 is the last `t`.
        let lump = scaled_upper_gamma(dimension, y, peak, t)? * tail_poisson;
        let sum_q = paired + lower + lump;
        let sum_g = 1.0 + bessel_down + bessel_up;
        let [complement, bessel_sum] = scale_by_peak(dimension, mu, y, j0, [sum_q, sum_g]);
        Some(MixtureSums {
            probability: 1.0 - complement,
            complement,
            bessel_sum,
        })
    }
}
