//! The large-`ab` expansion of `F_n` (Gil, Segura and Temme 2014, §4.1, the
//! generalised Marcum Q-function for large `ξ`), used in the bulk of the
//! everyday range where the Poisson-mixture series would need `≈ 9√(ab)`
//! terms and this needs a dozen or fewer.
//!
//! With `a = d/s`, `b = R/s`, `h = n/2`, `ξ = ab`, `ρ = b/a`,
//! `z = (b − a)²/2` and `σ = z/ξ`, Hankel's expansion of the Bessel function in
//! the radial density, integrated term by term, gives
//!
//! * for `b ≥ a`: `1 − F = Ψ₀ + Σ_{k≥1} Ψ_k`;
//! * for `b < a`: `F = Ψ₀ − Σ_{k≥1} Ψ_k`;
//!
//! with `Ψ₀ = ½ ρ^{h−½} erfc(|b − a|/√2)` and
//! `Ψ_k = ρ^h/√(8π) · (α_k − β_k/ρ) · Φ_k`, where `α_k = (−1)^k a_k(h−1)`,
//! `β_k = (−1)^k a_k(h)` are the signed Hankel coefficients
//! (`a_k(ν) = a_{k−1}(ν)·(4ν² − (2k−1)²)/(8k)`, `a₀ = 1`) and
//! `Φ_k = σ^{k−½} Γ(½ − k, z)` obey
//! `Φ_k = (e^{−z} ξ^{½−k} − σ Φ_{k−1})/(k − ½)`, `σΦ₀ = √(πσ) erfc(√z)`.
//! The derivative needs `G = Σ_j p_j t_j = e^{−z} ρ^h e^{−ξ} I_h(ξ)`, and
//! `e^{−ξ} I_h(ξ) = (2πξ)^{−½} Σ_k β_k ξ^{−k}` by the same coefficients.
//!
//! Both series are asymptotic: their terms first shrink like `k/(2ξ)` per
//! step and then grow (for odd `n` they end: `a_k(ν) = 0` for `k > |ν| − ½`
//! when `ν` is a half-integer). For `ξ ≥` [`MIN_XI`] the smallest Hankel
//! term is below `4·10⁻¹⁷` (n ≤ 6 at ξ = 18; `5·10⁻¹⁹` at ξ = 20), so the sum
//! is stopped at [`TOLERANCE`] before the terms turn; the
//! neglected exponentially small parts (`e^{−2ξ}` relative, the reflection
//! term of `I_h`) are below it too. The reference tables confirm `≤ 0.1` of
//! the accuracy tolerance on every row in this domain.
//!
//! The `φ̂_k` (below) come from their recurrence upwards for `σ ≤`
//! [`MAX_SIGMA`], where that loses at most a factor `(σ/2)^k` on terms that
//! are already `ξ^{−k}` smaller, and downwards from a Laplace estimate for
//! `σ > MAX_SIGMA` (the tails, `ρ < 0.17` or `ρ > 5.8`), where upwards would
//! cancel; see `backward_sum`.
//!
//! When it is *not* used (the caller falls back to the series):
//! * `ξ <` [`MIN_XI`] (the expansion cannot reach full precision);
//! * `σ > MAX_SIGMA` for even `n`: there the expansion needs 15–30 terms and
//!   the downward recurrence would have to start far above them (its error
//!   is damped only by `k/z` per step), which costs more than the series; for
//!   odd `n` the expansion ends after `(n + 1)/2` terms and this is cheap;
//! * `z >` [`MAX_Z`] (the exponential nears the subnormal range);
//! * for `b < a`, if `Σ_{k≥1}|Ψ_k|` exceeds [`MAX_CANCELLATION`]`·F` (the
//!   subtraction would cost digits);
//! * if the terms stop shrinking before reaching [`TOLERANCE`].
//!
//! Precision of the tail factors: `z` is formed in double-double from `d`,
//! `R` and `s²` (exact difference, exact square), so that `e^{−z}` and
//! `erfc(√z)` carry only their own rounding even when `z` is in the hundreds
//! (a plain `z` would err by `z·eps` in the exponent).

use super::MixtureSums;
use super::special::{TailExponent, erfcx};

/// Smallest `ξ = ab` for which the expansion is used.
pub const MIN_XI: f64 = 18.0;
/// Largest `σ = (b − a)²/(2ab)` for which the expansion is used.
pub const MAX_SIGMA: f64 = 2.0;
/// Largest `z = (b − a)²/2` handled (`e^{−z}` stays normal).
const MAX_Z: f64 = 690.0;
/// Largest `Σ_{k≥1}|Ψ_k| / F` accepted when `F` is formed as a difference.
const MAX_CANCELLATION: f64 = 1.0;
/// Relative size of the last term at which a series stops.
const TOLERANCE: f64 = 1e-15;
/// Absolute size of the last Hankel term `B_k` at which the sum stops (the
/// Hankel sum is within a factor 2 of 1 wherever the expansion is used).
const HANKEL_TOLERANCE: f64 = 0.5 * TOLERANCE;
/// Smallest `z/K` for which the downward recurrence is used (it damps its
/// start's error by at least this factor per level near `K`).
const MIN_DAMPING_RATIO: f64 = 10.0;
/// Most levels above the last term that the downward recurrence for `φ̂_k`
/// may start at (to damp its start's error); beyond, the series is used.
const MAX_EXTRA_LEVELS: usize = 64;
/// Number of terms tabulated (more are never needed for `ξ ≥ MIN_XI`).
const MAX_TERMS: usize = 48;

/// Dimensions whose Hankel step ratios are tabulated.
const TABULATED_DIMENSIONS: usize = 8;

/// `[α_k/α_{k−1}, β_k/β_{k−1}] = [((2k−1)² − (n−2)²)/(8k), ((2k−1)² − n²)/(8k)]`
/// for `n = 1..=8` (row `n − 1`) and `k < MAX_TERMS` (entry 0 unused).
static HANKEL_COEFFICIENTS: [[[f64; 2]; MAX_TERMS]; TABULATED_DIMENSIONS] = {
    let mut table = [[[0.0; 2]; MAX_TERMS]; TABULATED_DIMENSIONS];
    let mut row = 0;
    while row < TABULATED_DIMENSIONS {
        let n = (row + 1) as f64;
        let mut k = 1;
        while k < MAX_TERMS {
            let odd = (2 * k - 1) as f64;
            let eight_k = 8.0 * k as f64;
            table[row][k] = [
                (odd * odd - (n - 2.0) * (n - 2.0)) / eight_k,
                (odd * odd - n * n) / eight_k,
            ];
            k += 1;
        }
        row += 1;
    }
    table
};

/// `1/(k − ½)` for `k < MAX_TERMS` (entry 0 unused).
static INV_K_MINUS_HALF: [f64; MAX_TERMS] = {
    let mut table = [0.0; MAX_TERMS];
    let mut k = 1;
    while k < MAX_TERMS {
        table[k] = 2.0 / (2 * k - 1) as f64;
        k += 1;
    }
    table
};

/// `F`, `1 − F` and `G` (`∂F/∂d = −(d/s²) G`), or `None` where the expansion
/// is not used (see the module doc). Inputs: dimension `n ≥ 1`, distance
/// `d > 0`, radius `R > 0`, variance `s² > 0`, with `a = d/s`, `b = R/s`
/// precomputed by the caller.
#[inline]
pub(super) fn large_xi_expansion(
    dimension: u32,
    distance: f64,
    radius: f64,
    variance: f64,
    a: f64,
    b: f64,
) -> Option<MixtureSums> {
    let xi = a * b;
    if xi < MIN_XI {
        return None;
    }
    // z = (R − d)²/(2 s²) in double-double (`None` for extreme s²: the series
    // takes those).
    let tail_exponent = TailExponent::new(radius, distance, variance)?;
    let z = tail_exponent.z;
    // One division for 1/ξ, ρ = b/a = b²/ξ and 1/ρ = a²/ξ.
    let inv_xi = 1.0 / xi;
    let sigma = z * inv_xi;
    // Beyond σ = MAX_SIGMA only odd dimensions, whose expansion ends after
    // (n + 1)/2 terms so that the downward recurrence starts close to its
    // target; even ones (15–30 terms there, a slow recurrence) take the series.
    if z > MAX_Z || (sigma > MAX_SIGMA && dimension % 2 == 0) {
        return None;
    }
    let rho = b * b * inv_xi;
    let inv_rho = a * a * inv_xi;
    // e^{−z} with the low part folded in; erfc(√z) = e^{−z} erfcx(√z), where
    // rounding √z moves erfcx only by O(eps) relative (d ln erfcx/dw ≈ −1/w).
    let exp_neg_z = tail_exponent.exp_neg();
    let w = z.sqrt();
    let scaled_erfc = if w > 0.46875 {
        erfcx(w)
    } else {
        libm::erfc(w) / exp_neg_z
    };
    let sqrt_rho = rho.sqrt();
    let rho_pow_h_minus_half = half_power(rho, sqrt_rho, dimension - 1); // ρ^{h−½}
    let rho_pow_h = rho_pow_h_minus_half * sqrt_rho; // ρ^h
    let psi0 = 0.5 * rho_pow_h_minus_half * exp_neg_z * scaled_erfc; // ½ ρ^{h−½} erfc
    const INV_SQRT_8PI: f64 = 0.199_471_140_200_716_34; // 1/√(8π)
    const SQRT_TAU: f64 = 2.506_628_274_631_000_5; // √(2π)
    const SQRT_PI: f64 = 1.772_453_850_905_516; // √π
    let sqrt_xi = xi.sqrt();

    // Σ_{k≥1} Ψ_k = ρ^h/√(8π) · e^{−z} √ξ · Σ_k (A_k − B_k/ρ) φ̂_k with
    // A_k = α_k ξ^{−k}, B_k = β_k ξ^{−k} (the Hankel terms) and the scaled
    // φ̂_k = Φ_k e^{z} ξ^{k−½} = z^{k−½} e^{z} Γ(½−k, z), which obey
    // φ̂_k = (1 − z φ̂_{k−1})/(k − ½), z φ̂₀ = √(πz) erfcx(√z).
    let scale = rho_pow_h * INV_SQRT_8PI * exp_neg_z * sqrt_xi;
    // |Ψ_k| ≤ TOLERANCE·Ψ₀ ⟺ |term_k| ≤ TOLERANCE·√(2π) erfcx(√z)/b, since
    // Ψ₀/scale = √(2π) erfcx/√(ρξ) and ρξ = b².
    let threshold = TOLERANCE * SQRT_TAU * scaled_erfc / b;
    let z_phi = SQRT_PI * w * scaled_erfc; // z φ̂₀
    let ratios = HankelRatios::new(dimension);
    let HankelSums {
        tail,
        tail_abs,
        hankel,
    } = if sigma <= MAX_SIGMA {
        forward_sum(&ratios, z, z_phi, inv_xi, inv_rho, threshold)?
    } else {
        backward_sum(&ratios, z, inv_xi, inv_rho, threshold)?
    };
    let (tail, tail_abs) = (scale * tail, scale * tail_abs);
    const INV_SQRT_TAU: f64 = 0.398_942_280_401_432_7; // 1/√(2π)
    // G = e^{−z} ρ^h (2πξ)^{−½} Σ B_k, with 1/√ξ = √ξ/ξ.
    let bessel_sum = exp_neg_z * rho_pow_h * hankel * INV_SQRT_TAU * (sqrt_xi * inv_xi);
    if radius >= distance {
        let complement = psi0 + tail;
        Some(MixtureSums {
            probability: 1.0 - complement,
            complement,
            bessel_sum,
        })
    } else {
        let probability = psi0 - tail;
        if !(probability > 0.0 && tail_abs <= MAX_CANCELLATION * probability) {
            return None;
        }
        Some(MixtureSums {
            probability,
            complement: 1.0 - probability,
            bessel_sum,
        })
    }
}

/// The three sums of the expansion's terms: `Σ_k c_k φ̂_k`, `Σ_k |c_k φ̂_k|`
/// (with `c_k = A_k − B_k/ρ`) and the Hankel sum `Σ_k B_k` (`B_0 = 1`).
#[derive(Debug, Clone, Copy)]
struct HankelSums {
    /// `Σ_{k≥1} c_k φ̂_k`.
    tail: f64,
    /// `Σ_{k≥1} |c_k φ̂_k|`, the cancellation measure of `tail`.
    tail_abs: f64,
    /// `Σ_{k≥0} B_k`.
    hankel: f64,
}

/// The Hankel step ratios `[α_k/α_{k−1}, β_k/β_{k−1}]`, tabulated for small
/// dimensions and computed otherwise.
struct HankelRatios {
    table: Option<&'static [[f64; 2]; MAX_TERMS]>,
    /// `4h² = n²`.
    n_sq: f64,
    /// `4(h−1)² = (n−2)²`.
    m_sq: f64,
}

impl HankelRatios {
    fn new(dimension: u32) -> Self {
        let n = dimension as f64;
        Self {
            table: HANKEL_COEFFICIENTS.get(dimension as usize - 1),
            n_sq: n * n,
            m_sq: (n - 2.0) * (n - 2.0),
        }
    }

    #[inline(always)]
    fn at(&self, k: usize) -> [f64; 2] {
        match self.table {
            Some(table) => table[k],
            None => {
                let odd_sq = ((2 * k - 1) * (2 * k - 1)) as f64;
                let inv_eight_k = 0.125 / k as f64;
                [
                    (odd_sq - self.m_sq) * inv_eight_k,
                    (odd_sq - self.n_sq) * inv_eight_k,
                ]
            }
        }
    }
}

/// The [`HankelSums`] with the
/// `φ̂_k` by the upward recurrence from `z φ̂₀` (for `σ ≤ MAX_SIGMA`, where
/// it loses at most a factor `(σ/2)^k` on terms already `ξ^{−k}` smaller).
/// `None` if the Hankel terms grow before the sums converge.
#[inline(always)]
fn forward_sum(
    ratios: &HankelRatios,
    z: f64,
    z_phi: f64,
    inv_xi: f64,
    inv_rho: f64,
    threshold: f64,
) -> Option<HankelSums> {
    match ratios.table {
        // Iterating the table rows avoids a bounds check and a branch per term.
        Some(table) => forward_sum_over(
            table[1..]
                .iter()
                .zip(&INV_K_MINUS_HALF[1..])
                .map(|(&[ratio_a, ratio_b], &c)| (ratio_a, ratio_b, c)),
            z,
            z_phi,
            inv_xi,
            inv_rho,
            threshold,
        ),
        None => forward_sum_over(
            (1..MAX_TERMS).map(|k| {
                let [ratio_a, ratio_b] = ratios.at(k);
                (ratio_a, ratio_b, INV_K_MINUS_HALF[k])
            }),
            z,
            z_phi,
            inv_xi,
            inv_rho,
            threshold,
        ),
    }
}

/// The loop of [`forward_sum`] over `(α_k/α_{k−1}, β_k/β_{k−1}, 1/(k − ½))`.
#[inline(always)]
fn forward_sum_over(
    steps: impl Iterator<Item = (f64, f64, f64)>,
    z: f64,
    mut z_phi: f64,
    inv_xi: f64,
    inv_rho: f64,
    threshold: f64,
) -> Option<HankelSums> {
    let (mut a_term, mut b_term) = (1.0, 1.0);
    let (mut tail, mut tail_abs, mut hankel) = (0.0, 0.0, 1.0);
    let mut last_b = f64::INFINITY;
    for (ratio_a, ratio_b, inv_k_minus_half) in steps {
        let phi = (1.0 - z_phi) * inv_k_minus_half;
        z_phi = z * phi;
        a_term *= ratio_a * inv_xi;
        b_term *= ratio_b * inv_xi;
        let term = (a_term - b_term * inv_rho) * phi;
        tail += term;
        tail_abs += term.abs();
        hankel += b_term;
        let b_size = b_term.abs();
        if term.abs() <= threshold && b_size <= HANKEL_TOLERANCE {
            return Some(HankelSums {
                tail,
                tail_abs,
                hankel,
            });
        }
        // An asymptotic series: once its terms grow, no more precision is had.
        if b_size > last_b {
            return None;
        }
        last_b = b_size;
    }
    None
}

/// As [`forward_sum`], for `σ > MAX_SIGMA` (`z > 2ξ`, the tails), where the
/// upward recurrence for `φ̂_k` would cancel. The number of terms `K` is
/// fixed first from the coefficients (`0 < φ̂_k ≤ 1/z`, as
/// `φ̂_k = ∫₀^∞ e^{−zt}(1+t)^{−k−½} dt`); then Laplace's approximation of that
/// integral at a level `L ≥ K` (relative error below `(c/(z+c))²`,
/// `c = L + ½`) is recurred downwards, `φ̂_{k−1} = (1 − (k − ½) φ̂_k)/z`, which
/// damps the error by `(k − ½)/z < 1` per step; `L` is chosen so that it is
/// below `1e-17` at `K`. Further down, the coefficients grow by about `2ξ/k`
/// per step while the error shrinks by `k/z`, so its share of the sum keeps
/// shrinking (by `2/σ < 1`). `None` if the Hankel terms grow first, if
/// `z < K·`[`MIN_DAMPING_RATIO`], or if `L` would exceed `K +` [`MAX_EXTRA_LEVELS`].
#[inline(always)]
fn backward_sum(
    ratios: &HankelRatios,
    z: f64,
    inv_xi: f64,
    inv_rho: f64,
    threshold: f64,
) -> Option<HankelSums> {
    let mut coefficients = [0.0; MAX_TERMS];
    let (mut a_term, mut b_term) = (1.0, 1.0);
    let mut hankel = 1.0;
    let mut last_b = f64::INFINITY;
    let bound = threshold * z; // |c_k| ≤ threshold·z ⇒ |c_k φ̂_k| ≤ threshold
    let mut count = 0;
    for (k, coefficient) in coefficients.iter_mut().enumerate().skip(1) {
        let [ratio_a, ratio_b] = ratios.at(k);
        a_term *= ratio_a * inv_xi;
        b_term *= ratio_b * inv_xi;
        *coefficient = a_term - b_term * inv_rho;
        hankel += b_term;
        let b_size = b_term.abs();
        if coefficient.abs() <= bound && b_size <= HANKEL_TOLERANCE {
            count = k;
            break;
        }
        if b_size > last_b {
            return None;
        }
        last_b = b_size;
    }
    // Near K ≈ z the downward recurrence damps too slowly to pay: leave
    // such points to the series.
    if count == 0 || (count as f64) * MIN_DAMPING_RATIO > z {
        return None;
    }
    // Start at a level L high enough that the start's error, below
    // (c/(z+c))² < c²/z² with c = L + ½ and damped by (j − ½)/z per step, is
    // below 1e-17 of φ̂_K by the time the recurrence reaches K.
    let inv_z = 1.0 / z;
    let limit = 1e-17 * z * z;
    let mut start = count;
    let mut damped_error = 1.0;
    while damped_error * (start as f64 + 0.5) * (start as f64 + 0.5) > limit {
        start += 1;
        damped_error *= (start as f64 - 0.5) * inv_z;
        if start > count + MAX_EXTRA_LEVELS {
            return None;
        }
    }
    let c = start as f64 + 0.5;
    let shifted = z + c;
    // Laplace's approximation of the integral, φ̂ ≈ 1/(z + c) + c/(z + c)³.
    let mut phi = (1.0 + c / (shifted * shifted)) / shifted;
    for k in (count + 1..=start).rev() {
        phi = (1.0 - (k as f64 - 0.5) * phi) * inv_z; // φ̂_{k−1}
    }
    let (mut tail, mut tail_abs) = (0.0, 0.0);
    for k in (1..=count).rev() {
        let term = coefficients[k] * phi;
        tail += term;
        tail_abs += term.abs();
        phi = (1.0 - (k as f64 - 0.5) * phi) * inv_z; // φ̂_{k−1}
    }
    Some(HankelSums {
        tail,
        tail_abs,
        hankel,
    })
}

/// `ρ^{k/2}` from `ρ` and `√ρ` by multiplications (`k ≥ 0`).
#[inline]
fn half_power(rho: f64, sqrt_rho: f64, k: u32) -> f64 {
    let whole = match k / 2 {
        0 => 1.0,
        1 => rho,
        2 => rho * rho,
        p => rho.powi(p as i32),
    };
    if k % 2 == 1 { whole * sqrt_rho } else { whole }
}
