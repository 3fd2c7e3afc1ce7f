//! The Poisson-mixture series for `F_n(d; R, s²)` and its complement, summed
//! from its peak outwards with every term positive.
//!
//! With `h = n/2`, `μ = d²/(2s²)`, `y = R²/(2s²)`, Poisson weights
//! `p_j = e^{-μ} μ^j / j!` and `t_j = e^{-y} y^{h+j} / Γ(h+j+1)`:
//!
//! * `F = Σ_j p_j P(h+j, y)` (the paper's Eq. P_total2),
//! * `1 − F = Σ_j p_j Q(h+j, y)`,
//! * `G = Σ_j p_j t_j = (F_n − F_{n+2})/2·…`, so that `∂F/∂d = −(d/s²) G`
//!   (from the exact identity `∂F/∂λ = (F_{n+2} − F_n)/2`, `λ = d²/s²`).
//!
//! The regularised gamma functions obey `P(h+j, y) = P(h+j+1, y) + t_j` and
//! `Q(h+j+1, y) = Q(h+j, y) + t_j`. Run in the wrong direction either
//! recurrence subtracts and loses everything in the tails, so each side of
//! the peak `j₀` is rearranged into sums of positive terms only:
//!
//! * F directly (used when `y < μ + h`, where `F ≲ ½`):
//!   `F = Σ_{j≤j₀} p_j P_j + Σ_{m>j₀} t_m S_m`, `S_m = Σ_{j₀<j≤m} p_j`,
//!   with `P_j = P_{j+1} + t_j` accumulated downwards;
//! * 1 − F directly (otherwise): `1 − F = Σ_{j≥j₀} p_j Q_j + Σ_{m≤j₀−2} t_m U_m
//!   + Q(h, y) U_{−1}`, `U_m = Σ_{m<j<j₀} p_j`, with `Q_{j+1} = Q_j + t_j`
//!   accumulated upwards.
//!
//! `j₀` is the peak of `p_j t_j` (the Bessel-series peak), near which every
//! series here peaks too; all terms are kept relative to the term at `j₀`,
//! whose logarithm is formed in Loader's saddle-point form, so nothing under-
//! or overflows while the result is representable. Every series is
//! log-concave in its index, so once a term is smaller than its predecessor
//! the rest is bounded by a geometric tail `term · r/(1 − r)`; summation
//! stops when that bound is below `TOLERANCE` of the sum.

use super::special::{log_poisson_like, lower_gamma_series, upper_gamma_fraction};

/// Relative size of the neglected tail at which a series stops.
const TOLERANCE: f64 = 2e-17;
/// Largest number of terms on either side of the peak before giving up.
const MAX_TERMS: usize = 2_000_000;

/// The three sums for one evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct MixtureSums {
    /// `F = P(|X| ≤ R)`.
    pub probability: f64,
    /// `1 − F`, computed directly when it is the smaller side.
    pub complement: f64,
    /// `G = Σ p_j t_j`, with `∂F/∂d = −(d/s²) G`.
    pub bessel_sum: f64,
}

/// Geometric-tail test for a log-concave series past its peak.
#[inline(always)]
fn tail_is_negligible(term: f64, previous: f64, sum: f64) -> bool {
    term == 0.0 || (term < previous && term * term <= TOLERANCE * sum * (previous - term))
}

/// Regularised `Q(a, y)` (absolute), for the lump term of the complement.
fn upper_regularized_gamma(a: f64, y: f64) -> Option<f64> {
    let weight = log_poisson_like(a, y).exp();
    if y > a + 1.0 {
        Some(weight * upper_gamma_fraction(a, y)?)
    } else {
        Some(1.0 - weight * lower_gamma_series(a, y)?)
    }
}

/// `scale · sum` where `scale = exp(log_scale) · factor`, without the
/// intermediate `exp` underflowing while the product is still representable.
#[inline]
fn rescale(log_scale: f64, factor: f64, sum: f64) -> f64 {
    if log_scale > -700.0 {
        log_scale.exp() * factor * sum
    } else {
        (log_scale + (factor * sum).ln()).exp()
    }
}

/// Sums the mixture for `h = n/2 > 0`, `μ ≥ 0`, `y > 0`.
///
/// Returns `None` only if a series fails to converge within `MAX_TERMS`
/// terms, which does not happen for `μ, y ≤ 5·10⁷` (the range the caller
/// sends here).
pub(super) fn poisson_mixture(h: f64, mu: f64, y: f64) -> Option<MixtureSums> {
    let j0 = if mu == 0.0 {
        0.0
    } else {
        (0.5 * ((h * h + 4.0 * mu * y).sqrt() - h)).round().max(0.0)
    };
    let a0 = h + j0;
    let log_peak = log_poisson_like(j0, mu) + log_poisson_like(a0, y); // ln(p_{j0} t_{j0})
    let inv_mu = 1.0 / mu;
    let inv_y = 1.0 / y;
    let top = j0 as usize;

    if y < mu + h {
        // --- F directly. Here a0 ≥ y − ½, so the lower series converges fast.
        let rho = lower_gamma_series(a0, y)?; // P_{j0} / t_{j0}
        let t_start = 1.0 / rho; // t_{j0} / P_{j0}
        let mut sum_f = 1.0;
        let mut sum_g = t_start;

        // Downward: j = j0-1 … 0, terms p_j P_j and p_j t_j.
        let (mut p, mut t, mut big_p) = (1.0, t_start, 1.0);
        let (mut prev_f, mut prev_g) = (1.0, t_start);
        let (mut done_f, mut done_g) = (false, false);
        let mut j = top;
        while j > 0 && !(done_f && done_g) {
            let jf = j as f64; // this step goes from index j to j-1
            p *= jf * inv_mu;
            t *= (h + jf) * inv_y;
            big_p += t;
            let term_f = p * big_p;
            let term_g = p * t;
            sum_f += term_f;
            sum_g += term_g;
            done_f = tail_is_negligible(term_f, prev_f, sum_f);
            done_g = tail_is_negligible(term_g, prev_g, sum_g);
            prev_f = term_f;
            prev_g = term_g;
            j -= 1;
        }

        // Upward: m = j0+1 …, terms t_m S_m and p_m t_m.
        let (mut p, mut t, mut partial) = (1.0, t_start, 0.0);
        let (mut prev_f, mut prev_g) = (0.0, t_start);
        let mut m = top;
        let mut steps = 0usize;
        loop {
            m += 1;
            let mf = m as f64;
            p *= mu / mf;
            t *= y / (h + mf);
            partial += p;
            let term_f = t * partial;
            let term_g = p * t;
            sum_f += term_f;
            sum_g += term_g;
            if tail_is_negligible(term_f, prev_f, sum_f) && tail_is_negligible(term_g, prev_g, sum_g)
            {
                break;
            }
            prev_f = term_f;
            prev_g = term_g;
            steps += 1;
            if steps > MAX_TERMS {
                return None;
            }
        }
        let probability = rescale(log_peak, rho, sum_f);
        let bessel_sum = rescale(log_peak, rho, sum_g);
        Some(MixtureSums { probability, complement: 1.0 - probability, bessel_sum })
    } else {
        // --- 1 − F directly. Here a0 ≤ y + ½.
        let sigma = if y > a0 + 1.0 {
            upper_gamma_fraction(a0, y)?
        } else {
            let t0 = log_poisson_like(a0, y).exp();
            (1.0 - t0 * lower_gamma_series(a0, y)?) / t0
        }; // Q_{j0} / t_{j0}
        let t_start = 1.0 / sigma;
        let mut sum_q = 1.0;
        let mut sum_g = t_start;

        // Upward: j = j0+1 …, terms p_j Q_j and p_j t_j.
        let (mut p, mut t, mut big_q) = (1.0, t_start, 1.0);
        let (mut prev_q, mut prev_g) = (1.0, t_start);
        let mut j = top;
        let mut steps = 0usize;
        loop {
            j += 1;
            let jf = j as f64;
            big_q += t; // Q_j = Q_{j-1} + t_{j-1}
            t *= y / (h + jf);
            p *= mu / jf;
            let term_q = p * big_q;
            let term_g = p * t;
            sum_q += term_q;
            sum_g += term_g;
            if tail_is_negligible(term_q, prev_q, sum_q) && tail_is_negligible(term_g, prev_g, sum_g)
            {
                break;
            }
            prev_q = term_q;
            prev_g = term_g;
            steps += 1;
            if steps > MAX_TERMS {
                return None;
            }
        }

        // Downward: m = j0-1 … 0, terms t_m U_m and p_m t_m, then the lump.
        let (mut p, mut t, mut partial) = (1.0, t_start, 0.0);
        let (mut prev_q, mut prev_g) = (0.0, t_start);
        let (mut done_q, mut done_g) = (false, false);
        let mut m = top;
        let mut lump_needed = top > 0;
        while m > 0 && !(done_q && done_g) {
            if m < top {
                partial += p; // U_{m-1} = U_m + p_m
            }
            let mf = m as f64;
            p *= mf * inv_mu; // p_{m-1}
            t *= (h + mf) * inv_y; // t_{m-1}
            let term_q = t * partial;
            let term_g = p * t;
            sum_q += term_q;
            sum_g += term_g;
            m -= 1;
            if !done_q && tail_is_negligible(term_q, prev_q, sum_q) {
                // The lump Q(h,y)·U_{-1} is bounded by t_m r/(1−r) (U_m + C_m)
                // with r = (h+m)/y and C_m ≤ p_m/(1 − m/μ), when both ratios < 1.
                let mf = m as f64;
                let r = (h + mf) * inv_y;
                if r < 1.0 && mf < mu {
                    let poisson_below = p / (1.0 - mf * inv_mu);
                    let lump_bound = t * r / (1.0 - r) * (partial + poisson_below);
                    if lump_bound <= TOLERANCE * sum_q {
                        done_q = true;
                        lump_needed = false;
                    }
                }
            }
            if !done_g {
                done_g = tail_is_negligible(term_g, prev_g, sum_g);
            }
            prev_q = term_q;
            prev_g = term_g;
        }
        let mut complement = rescale(log_peak, sigma, sum_q);
        if lump_needed && m == 0 && !done_q {
            // U_{-1} = U_0 + p_0, scaled by p_{j0}.
            let u_minus_one = (partial + p) * log_poisson_like(j0, mu).exp();
            complement += upper_regularized_gamma(h, y)? * u_minus_one;
        }
        let bessel_sum = rescale(log_peak, sigma, sum_g);
        Some(MixtureSums { probability: 1.0 - complement, complement, bessel_sum })
    }
}
