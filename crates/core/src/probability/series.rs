//! The Poisson-mixture series for `F_n(d; R, s²)` and its complement, summed
//! from its peak outwards with every term positive and no special function
//! evaluated at the start.
//!
//! With `h = n/2`, `μ = d²/(2s²)`, `y = R²/(2s²)`, Poisson weights
//! `p_j = e^{-μ} μ^j / j!` and `t_j = e^{-y} y^{h+j} / Γ(h+j+1)`:
//!
//! * `F = Σ_j p_j P(h+j, y)` (the paper's Eq. P_total2),
//! * `1 − F = Σ_j p_j Q(h+j, y)`,
//! * `G = Σ_j p_j t_j`, with `∂F/∂d = −(d/s²) G` (from the exact identity
//!   `∂F/∂λ = (F_{n+2} − F_n)/2`, `λ = d²/s²`, and `P(a,y) − P(a+1,y) = t`).
//!
//! The regularised gamma functions satisfy `P_j = P_{j+1} + t_j` and
//! `Q_{j+1} = Q_j + t_j` (`P_j = P(h+j, y)`). Run the wrong way either
//! recurrence subtracts and loses everything in the tails, so each side of
//! the start index `j₀` is rearranged into sums of positive terms:
//!
//! * **F directly** (used when `y < μ + h`, where `F ≲ ½`):
//!   `F = P_{j₀} Σ_{j≤j₀} p_j + Σ_{j<j₀} p_j P̂_j + Σ_{m>j₀} t_m S_m`, with
//!   `P̂_j = Σ_{j≤m<j₀} t_m`, `S_m = Σ_{j₀<j≤m} p_j` and the anchor
//!   `P_{j₀} = Σ_{m≥j₀} t_m` summed by the same upward sweep;
//! * **1 − F directly** (otherwise):
//!   `1 − F = Q_{j₀} Σ_{j≥j₀} p_j + Σ_{j>j₀} p_j Q̂_j + Σ_{m≤j₀−2} t_m U_m
//!   + Q(h, y) U_{−1}`, with `Q̂_j = Σ_{j₀≤m<j} t_m`, `U_m = Σ_{m<j<j₀} p_j`
//!   and the anchor `Q_{j₀} = Q(h, y) + Σ_{m<j₀} t_m` summed by the downward
//!   sweep. `Q(h, y)` is needed only if that sweep reaches `m = 0` before its
//!   tail is negligible (small `j₀`); otherwise it is bounded and dropped.
//!
//! `j₀` is the peak of `p_j t_j` (the Bessel-series peak), near which every
//! series here peaks too. All terms are kept relative to `p_{j₀} t_{j₀}`,
//! whose logarithm is formed in Loader's saddle-point form, so nothing under-
//! or overflows while the result is representable. Every series is
//! log-concave in its index, so once a term is below its predecessor the
//! rest is bounded by the geometric tail `term · r/(1 − r)`, `r` the last
//! ratio; a series stops when that bound is below [`TOLERANCE`] of its sum (tested every
//! [`CHECK_EVERY`] terms).
//! The two sweeps are interleaved in one loop so that their dependency
//! chains overlap in the processor.

use super::MixtureSums;
use super::special::{log_poisson_like, lower_gamma_series};

/// Relative size of a neglected tail at which a series stops.
pub(super) const TOLERANCE: f64 = 2e-17;
/// Largest number of terms on either side of the peak before giving up.
const MAX_TERMS: usize = 2_000_000;
/// Size of the table of reciprocals `1/k` (replaces divisions in the sweeps).
const RECIPROCAL_TABLE_SIZE: usize = 4096;

/// `1/k` for `k < RECIPROCAL_TABLE_SIZE` (entry 0 unused), each correctly rounded.
static RECIPROCALS: [f64; RECIPROCAL_TABLE_SIZE] = reciprocal_table();

const fn reciprocal_table() -> [f64; RECIPROCAL_TABLE_SIZE] {
    let mut table = [0.0; RECIPROCAL_TABLE_SIZE];
    let mut k = 1;
    while k < RECIPROCAL_TABLE_SIZE {
        table[k] = 1.0 / k as f64;
        k += 1;
    }
    table
}

/// The upward sweep's step factors `μ/m` and `y/(h+m) = 2y/(n+2m)` for
/// `m = j₀+1, j₀+2, …`, from the reciprocal table while it lasts (`m < n + 2m`,
/// so one comparison bounds both lookups), by division after.
#[derive(Debug, Clone, Copy)]
pub(super) struct UpwardFactors {
    mu: f64,
    twice_y: f64,
    /// `m` as an index into the table.
    m: usize,
    /// `n + 2m`: `y/(h+m) = 2y/(n+2m)`.
    twice_shifted: usize,
}

impl UpwardFactors {
    pub(super) fn new(dimension: u32, top: usize, mu: f64, y: f64) -> Self {
        Self {
            mu,
            twice_y: 2.0 * y,
            m: top,
            twice_shifted: dimension as usize + 2 * top,
        }
    }

    #[inline(always)]
    pub(super) fn next(&mut self) -> (f64, f64) {
        self.m += 1;
        self.twice_shifted += 2;
        if self.twice_shifted < RECIPROCAL_TABLE_SIZE {
            (
                self.mu * RECIPROCALS[self.m],
                self.twice_y * RECIPROCALS[self.twice_shifted],
            )
        } else {
            (
                self.mu / self.m as f64,
                self.twice_y / self.twice_shifted as f64,
            )
        }
    }
}

/// Running sum of a log-concave series with its geometric-tail stop test.
#[derive(Debug, Clone, Copy)]
struct LogConcaveSum {
    sum: f64,
    /// The last term added.
    last: f64,
    /// The term before it.
    previous: f64,
}

impl LogConcaveSum {
    /// A series whose term before the first one added is `previous`
    /// (0 for a series that starts here, the anchor term for a continuation).
    fn new(previous: f64) -> Self {
        Self {
            sum: 0.0,
            last: previous,
            previous,
        }
    }

    #[inline(always)]
    fn push(&mut self, term: f64) {
        self.sum += term;
        self.previous = self.last;
        self.last = term;
    }

    /// Whether the rest of the series is below `TOLERANCE · total`: past the
    /// peak (last < previous) log-concavity bounds the tail by `last·r/(1−r)`,
    /// `r = last/previous`; the test is multiplied out to avoid a division.
    #[inline(always)]
    fn tail_negligible(&self, total: f64) -> bool {
        self.last == 0.0
            || (self.last < self.previous
                && self.last * self.last <= TOLERANCE * total * (self.previous - self.last))
    }
}

/// Sweeps test convergence every `CHECK_EVERY` steps (a few extra terms are
/// far cheaper than testing six series on every step).
const CHECK_EVERY: usize = 8;

/// `exp(log_scale) · sum` for each sum, without the `exp` underflowing while
/// a product is still representable.
#[inline]
pub(super) fn rescale(log_scale: f64, sums: [f64; 2]) -> [f64; 2] {
    if log_scale > -700.0 {
        let scale = log_scale.exp();
        sums.map(|sum| scale * sum)
    } else {
        sums.map(|sum| (log_scale + sum.ln()).exp())
    }
}

/// `ln(p(x₁; m₁) p(x₂; m₂))` for two [`log_poisson_like`] factors, with one
/// logarithm for both normalising square roots.
#[inline]
pub(super) fn log_poisson_pair(x1: f64, m1: f64, x2: f64, m2: f64) -> f64 {
    use super::special::{deviance, stirling_error};
    let (mut log, mut product) = (0.0, 1.0);
    for (x, m) in [(x1, m1), (x2, m2)] {
        if x == 0.0 {
            log -= m;
        } else {
            log -= stirling_error(x) + deviance(x, m);
            product *= std::f64::consts::TAU * x;
        }
    }
    log - 0.5 * product.ln()
}

/// `Q(h, y)/t_{j₀}` for the lump term of the complement, given
/// `t₀/t_{j₀}` (`weight_ratio`, the downward sweep's last weight) and
/// `j₀`, `t_m = e^{−y} y^{h+m}/Γ(h+m+1)`, for `h = n/2` and `y ≥ h` (the
/// complement side).
///
/// `Q(h, y)/t₀` needs no exponential: for integer `h` (even `n`) it is the
/// finite sum `Σ_{i=1}^{h} h!/((h−i)! y^i)`; for `h = k + ½` (odd `n`),
/// `Q(h, y) = erfc(√y) + e^{−y} Σ_{i=1}^{k} y^{i−½}/Γ(i+½)` gives
/// `Q/t₀ = Γ(h+1) y^{−h} [erfcx(√y) + Σ_{i=1}^{k} y^{i−½}/Γ(i+½)]`, every term
/// positive. For `y < h` (not reached from the complement side) it falls
/// back to the lower series.
pub(super) fn scaled_upper_gamma(
    dimension: u32,
    y: f64,
    j0: f64,
    weight_ratio: f64,
) -> Option<f64> {
    let h = 0.5 * dimension as f64;
    if dimension % 2 == 0 {
        let (mut term, mut sum) = (1.0, 0.0);
        let mut factor = h;
        while factor >= 1.0 {
            term *= factor / y;
            sum += term;
            factor -= 1.0;
            // Large n: the terms fall off like e^{−i²/(2h)} once past y ≈ h;
            // stop when the rest (each ≤ the last, at most h of them) is
            // negligible instead of running all h of them.
            if dimension > LARGE_ODD_DIMENSION && term * factor <= 1e-17 * sum {
                break;
            }
        }
        Some(weight_ratio * sum)
    } else if dimension > LARGE_ODD_DIMENSION && y >= h {
        // The bracket's terms below grow like e^y and its prefactor shrinks
        // like e^{−y}: both leave the double range once y is in the hundreds.
        Some(weight_ratio * h * upper_gamma_fraction(h, y)?)
    } else if y >= h {
        const SQRT_PI: f64 = 1.772_453_850_905_516;
        let root = y.sqrt();
        // Bracket: erfcx(√y) + Σ_{i=1}^{k} y^{i−½}/Γ(i+½), from 2√y/√π upwards.
        let mut term = 2.0 * root / SQRT_PI;
        let mut bracket = super::special::erfcx(root);
        // Γ(h+1)/y^h = (√π/√y)·½·Π_{i=1}^{k} (i+½)/y.
        let mut prefactor = 0.5 * SQRT_PI / root;
        let mut i = 1.0;
        while i < h {
            bracket += term;
            term *= y / (i + 0.5);
            prefactor *= (i + 0.5) / y;
            i += 1.0;
        }
        Some(weight_ratio * prefactor * bracket)
    } else {
        let weight = log_poisson_like(h, y).exp();
        let upper = 1.0 - weight * lower_gamma_series(h, y)?;
        Some(upper * (-log_poisson_like(h + j0, y)).exp()) // ÷ t_{j₀}
    }
}

/// Odd dimensions above this take Legendre's continued fraction for
/// `Q(h, y)/t₀` (the finite erfc form overflows for large `y`); even ones
/// stop their finite sum once its rest is negligible.
const LARGE_ODD_DIMENSION: u32 = 8;

/// `Γ(h, y) e^{y} y^{−h}` for `y ≥ h > 0` by Legendre's continued fraction
/// `1/(y + 1 − h − 1·(1 − h)/(y + 3 − h − 2·(2 − h)/(y + 5 − h − …)))`
/// (modified Lentz; it converges for every `y > 0`, in `O(√h)` steps where
/// `y ≈ h`). All partial denominators are positive for `y ≥ h`, so the
/// evaluation is stable. `None` if it has not converged in 10⁶ steps.
fn upper_gamma_fraction(h: f64, y: f64) -> Option<f64> {
    const TINY: f64 = 1e-300;
    let mut b = y + 1.0 - h;
    let mut c = 1.0 / TINY;
    let mut d = 1.0 / b;
    let mut value = d;
    let mut i = 1.0;
    while i < 1e6 {
        let an = -i * (i - h);
        b += 2.0;
        d = an * d + b;
        if d.abs() < TINY {
            d = TINY;
        }
        c = b + an / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        let delta = d * c;
        value *= delta;
        if (delta - 1.0).abs() <= f64::EPSILON {
            return Some(value);
        }
        i += 1.0;
    }
    None
}

/// Downward step factors `m/μ` and `(h+m)/y` for `m = j₀, j₀−1, …, 1`.
#[derive(Debug, Clone, Copy)]
struct DownwardFactors {
    h: f64,
    inv_mu: f64,
    inv_y: f64,
    /// The index being left (the step goes from `m` to `m − 1`).
    m: f64,
}

impl DownwardFactors {
    #[inline(always)]
    fn next(&mut self) -> (f64, f64) {
        let factors = (self.m * self.inv_mu, (self.h + self.m) * self.inv_y);
        self.m -= 1.0;
        factors
    }

    /// Steps left before index 0 is reached.
    #[inline(always)]
    fn remaining(&self) -> f64 {
        self.m
    }
}

/// The three series one sweep accumulates, in their roles for the caller:
/// `single` (one weight alone), `paired` (a weight times a running sum of
/// the other) and `bessel` (`p·t`, the derivative's series).
#[derive(Debug, Clone, Copy)]
struct SweepSums {
    single: LogConcaveSum,
    paired: LogConcaveSum,
    bessel: LogConcaveSum,
}

impl SweepSums {
    fn new(paired_previous: f64) -> Self {
        Self {
            single: LogConcaveSum::new(1.0),
            paired: LogConcaveSum::new(paired_previous),
            bessel: LogConcaveSum::new(1.0),
        }
    }

    #[inline(always)]
    fn push(&mut self, single: f64, paired: f64, bessel: f64) {
        self.single.push(single);
        self.paired.push(paired);
        self.bessel.push(bessel);
    }

    /// All three tails negligible, `single` and `paired` relative to their
    /// own totals (passed in), `bessel` relative to the whole Bessel sum.
    #[inline(always)]
    fn converged(&self, single_total: f64, paired_total: f64, bessel_total: f64) -> bool {
        self.single.tail_negligible(single_total)
            && self.paired.tail_negligible(paired_total)
            && self.bessel.tail_negligible(bessel_total)
    }
}

/// Sums the mixture for dimension `n ≥ 1`, `μ ≥ 0`, `y > 0`.
///
/// Returns `None` only if a series fails to converge within `MAX_TERMS`
/// terms, which does not happen for `μ, y ≤ 5·10⁷` (the range the caller
/// sends here).
pub(super) fn poisson_mixture(dimension: u32, mu: f64, y: f64) -> Option<MixtureSums> {
    let top = peak_index(dimension, mu, y);
    if top <= super::small_peak::MAX_PEAK {
        if let Some(sums) = super::small_peak::small_peak_mixture(dimension, mu, y, top) {
            return Some(sums);
        }
    }
    peak_mixture(dimension, mu, y, top as f64)
}

/// The peak index of `p_j t_j`, `j₀ = round((√(h² + 4μy) − h)/2)` (0 for
/// `μ = 0`), by truncation of `x + ½` (an `as` cast, no libm call).
#[inline]
pub(super) fn peak_index(dimension: u32, mu: f64, y: f64) -> usize {
    if mu == 0.0 {
        return 0;
    }
    let h = 0.5 * dimension as f64;
    ((0.5 * ((h * h + 4.0 * mu * y).sqrt() - h)).max(0.0) + 0.5) as usize
}

/// The general routine: both sweeps interleaved from the peak index `j0`
/// (any `j0 ≥ 0`; the caller passes the Bessel peak). `None` only if a
/// series fails to converge within `MAX_TERMS` terms.
pub(super) fn peak_mixture(dimension: u32, mu: f64, y: f64, j0: f64) -> Option<MixtureSums> {
    peak_mixture_scaled(dimension, mu, y, j0, None)
}

/// [`peak_mixture`] at the Bessel peak with `bessel_sum` multiplied by
/// `e^{log_factor}` before it is rescaled (so that `(d/s²)·G` survives where
/// `G` alone would underflow: the far tail with a tiny `s`).
pub(super) fn far_tail_mixture(
    dimension: u32,
    mu: f64,
    y: f64,
    log_factor: f64,
) -> Option<MixtureSums> {
    let top = peak_index(dimension, mu, y);
    peak_mixture_scaled(dimension, mu, y, top as f64, Some(log_factor))
}

#[inline(always)]
fn rescale_pair(log_peak: f64, sums: [f64; 2], log_factor: Option<f64>) -> [f64; 2] {
    match log_factor {
        None => rescale(log_peak, sums),
        Some(extra) => [
            rescale(log_peak, [sums[0], 0.0])[0],
            rescale(log_peak + extra, [sums[1], 0.0])[0],
        ],
    }
}

#[inline(always)]
fn peak_mixture_scaled(
    dimension: u32,
    mu: f64,
    y: f64,
    j0: f64,
    log_factor: Option<f64>,
) -> Option<MixtureSums> {
    let h = 0.5 * dimension as f64;
    let top = j0 as usize;
    let log_peak = log_poisson_pair(j0, mu, h + j0, y); // ln(p_{j0} t_{j0})
    let mut up_factors = UpwardFactors::new(dimension, top, mu, y);
    let mut down_factors = DownwardFactors {
        h,
        inv_mu: 1.0 / mu,
        inv_y: 1.0 / y,
        m: j0,
    };
    // Weights relative to p_{j0} and t_{j0}, and the sweeps' running sums.
    let (mut p_up, mut t_up, mut acc_up) = (1.0, 1.0, 0.0);
    let (mut p_dn, mut t_dn, mut acc_dn) = (1.0, 1.0, 0.0);
    let mut up = SweepSums::new(0.0);
    let mut down = SweepSums::new(0.0);
    let mut up_done = false;
    let mut down_done = top == 0;
    let mut blocks = 0usize;

    if y < mu + h {
        // ----- F directly.
        // Upward, m > j0:   single Σ t_m (anchor tail), paired Σ t_m S_m.
        // Downward, j < j0: single Σ p_j,              paired Σ p_j P̂_j.
        let up_step = |p: &mut f64,
                       t: &mut f64,
                       acc: &mut f64,
                       sums: &mut SweepSums,
                       f: &mut UpwardFactors| {
            let (ratio_p, ratio_t) = f.next();
            *p *= ratio_p;
            *t *= ratio_t;
            *acc += *p; // S_m
            sums.push(*t, *t * *acc, *p * *t);
        };
        let down_step = |p: &mut f64,
                         t: &mut f64,
                         acc: &mut f64,
                         sums: &mut SweepSums,
                         f: &mut DownwardFactors| {
            let (ratio_p, ratio_t) = f.next();
            *p *= ratio_p;
            *t *= ratio_t;
            *acc += *t; // P̂_j
            sums.push(*p, *p * *acc, *p * *t);
        };
        while !(up_done && down_done) {
            if !up_done && !down_done && down_factors.remaining() >= CHECK_EVERY as f64 {
                for _ in 0..CHECK_EVERY {
                    up_step(&mut p_up, &mut t_up, &mut acc_up, &mut up, &mut up_factors);
                    down_step(
                        &mut p_dn,
                        &mut t_dn,
                        &mut acc_dn,
                        &mut down,
                        &mut down_factors,
                    );
                }
            } else {
                if !up_done {
                    for _ in 0..CHECK_EVERY {
                        up_step(&mut p_up, &mut t_up, &mut acc_up, &mut up, &mut up_factors);
                    }
                }
                if !down_done && down_factors.remaining() > 0.0 {
                    down_step(
                        &mut p_dn,
                        &mut t_dn,
                        &mut acc_dn,
                        &mut down,
                        &mut down_factors,
                    );
                }
            }
            // Each tail is judged against the whole of F (or G) it feeds:
            // F/t·p = anchor·(1 + Σp) + ΣpP̂ + ΣtS, anchor = 1 + Σt.
            let bessel_total = 1.0 + up.bessel.sum + down.bessel.sum;
            let anchor = 1.0 + up.single.sum;
            let poisson = 1.0 + down.single.sum;
            let total = anchor * poisson + down.paired.sum + up.paired.sum;
            up_done = up_done || up.converged(total / poisson, total, bessel_total);
            down_done = down_done
                || down_factors.remaining() == 0.0
                || down.converged(total / anchor, total, bessel_total);
            blocks += 1;
            if blocks > MAX_TERMS {
                return None;
            }
        }
        let anchor = 1.0 + up.single.sum; // P_{j0} / t_{j0}
        let sum_f = anchor * (1.0 + down.single.sum) + down.paired.sum + up.paired.sum;
        let sum_g = 1.0 + up.bessel.sum + down.bessel.sum;
        let [probability, bessel_sum] = rescale_pair(log_peak, [sum_f, sum_g], log_factor);
        Some(MixtureSums {
            probability,
            complement: 1.0 - probability,
            bessel_sum,
        })
    } else {
        // ----- 1 − F directly.
        // Downward, m < j0: single Σ t_m (anchor), paired Σ t_m U_m.
        // Upward, j > j0:   single Σ p_j,          paired Σ p_j Q̂_j.
        let down_step = |p: &mut f64,
                         t: &mut f64,
                         acc: &mut f64,
                         sums: &mut SweepSums,
                         f: &mut DownwardFactors,
                         j0: f64| {
            if f.m < j0 {
                *acc += *p; // U_{m-1} = U_m + p_m
            }
            let (ratio_p, ratio_t) = f.next();
            *p *= ratio_p;
            *t *= ratio_t;
            sums.push(*t, *t * *acc, *p * *t);
        };
        let up_step = |p: &mut f64,
                       t: &mut f64,
                       acc: &mut f64,
                       sums: &mut SweepSums,
                       f: &mut UpwardFactors| {
            let (ratio_p, ratio_t) = f.next();
            *acc += *t; // Q̂_j = Q̂_{j-1} + t_{j-1}
            *p *= ratio_p;
            *t *= ratio_t;
            sums.push(*p, *p * *acc, *p * *t);
        };
        // The whole Poisson mass relative to p_{j0}: a bound on U_{-1}.
        let poisson_mass = (-log_poisson_like(j0, mu)).exp();
        let lump_negligible =
            |f: &DownwardFactors, p: f64, t: f64, u: f64, poisson: f64, total: f64| {
                // The rest of the anchor (Σ_{i<m} t_i + Q(h,y) ≤ t_m r/(1−r), with
                // r = (h+m)/y < 1) enters multiplied by `poisson` = 1 + Σ_{j>j0} p_j,
                // and Q(h,y) again times U_{-1} ≤ U_m + C_m, where the Poisson mass
                // below is C_m ≤ p_m/(1 − m/μ) when m < μ and at most the whole
                // mass 1/p_{j0} in any case.
                let ratio = (f.h + f.m) * f.inv_y;
                let poisson_ratio = f.m * f.inv_mu;
                ratio < 1.0 && {
                    let below = if poisson_ratio < 1.0 {
                        (p / (1.0 - poisson_ratio)).min(poisson_mass)
                    } else {
                        poisson_mass
                    };
                    let tail = t * ratio / (1.0 - ratio);
                    if below.is_finite() {
                        tail * (u + below + poisson) <= TOLERANCE * total
                    } else {
                        // The whole Poisson mass relative to p_{j0} overflows
                        // (large n, j0 far above μ): the same bound in logs
                        // (ln 0 = −∞ for an underflowed t is harmless).
                        let log_below = -log_poisson_like(j0, mu);
                        tail * (u + poisson) + (tail.ln() + log_below).exp() <= TOLERANCE * total
                    }
                }
            };
        while !(up_done && down_done) {
            if !up_done && !down_done && down_factors.remaining() >= CHECK_EVERY as f64 {
                for _ in 0..CHECK_EVERY {
                    down_step(
                        &mut p_dn,
                        &mut t_dn,
                        &mut acc_dn,
                        &mut down,
                        &mut down_factors,
                        j0,
                    );
                    up_step(&mut p_up, &mut t_up, &mut acc_up, &mut up, &mut up_factors);
                }
            } else {
                if !up_done {
                    for _ in 0..CHECK_EVERY {
                        up_step(&mut p_up, &mut t_up, &mut acc_up, &mut up, &mut up_factors);
                    }
                }
                if !down_done && down_factors.remaining() > 0.0 {
                    down_step(
                        &mut p_dn,
                        &mut t_dn,
                        &mut acc_dn,
                        &mut down,
                        &mut down_factors,
                        j0,
                    );
                }
            }
            // Each tail is judged against the whole of 1 − F (or G) it feeds:
            // (1−F)/t·p = anchor·(1 + Σp) + ΣpQ̂ + ΣtU (+ lump), anchor = Σt.
            let bessel_total = 1.0 + up.bessel.sum + down.bessel.sum;
            let poisson = 1.0 + up.single.sum;
            let total = down.single.sum * poisson + up.paired.sum + down.paired.sum;
            up_done =
                up_done || up.converged(total / down.single.sum.max(1.0), total, bessel_total);
            down_done = down_done
                || down_factors.remaining() == 0.0
                || (down.converged(total / poisson, total, bessel_total)
                    && lump_negligible(&down_factors, p_dn, t_dn, acc_dn, poisson, total));
            blocks += 1;
            if blocks > MAX_TERMS {
                return None;
            }
        }
        let mut anchor = down.single.sum; // Q_{j0}/t_{j0} without Q(h,y)
        let mut lump = 0.0;
        if down_factors.remaining() == 0.0 {
            // The sweep reached the bottom (or j0 = 0): add Q(h,y) exactly.
            let base = scaled_upper_gamma(dimension, y, j0, t_dn)?; // Q(h,y)/t_{j0}
            anchor += base;
            if top > 0 {
                lump = base * (acc_dn + p_dn); // U_{-1} = U_0 + p_0
            }
        }
        let sum_q = anchor * (1.0 + up.single.sum) + up.paired.sum + down.paired.sum + lump;
        let sum_g = 1.0 + up.bessel.sum + down.bessel.sum;
        let [complement, bessel_sum] = rescale_pair(log_peak, [sum_q, sum_g], log_factor);
        Some(MixtureSums {
            probability: 1.0 - complement,
            complement,
            bessel_sum,
        })
    }
}
