//! Fixed-grid fast paths for the full-covariance collision probability.
//!
//! All routines work in the eigenbasis of `Σ` (independent coordinates
//! `y_j ~ N(m_j, s_j²)`, every `s_j > 0`) and return `None` whenever they
//! cannot certify their result, in which case the caller falls back to the
//! adaptive routine of the parent module. The formulas, the certification
//! and the routing are documented in the `covariance` module doc
//! ("Fast path"); the constants are here.

use super::special::{ERF_SMALL_LIMIT, erf_small, erfcx};
use std::f64::consts::{FRAC_1_SQRT_2, LN_2, PI};
use std::sync::OnceLock;

/// Points of the node table on the full circle (`3·2¹⁰`, so that levels
/// `2^k` and `3·2^k` both fall on it).
const GRID: usize = 3072;
/// The finest chord level on `[0, π]` (intervals).
const MAX_CHORD: usize = 768;
/// The finest Fejér level of the 3-D outer rule (a power of two).
const MAX_HALF: usize = 512;
/// The finest polar level (directions on the circle).
const MAX_POLAR: usize = 1536;
/// Largest difference between a level and its half level, relative, for
/// the error estimate to be trusted.
const CHECK: f64 = 1e-3;
/// Cap on the estimated convergence exponent `d₁/d₂` (4 for the ideal
/// Gaussian-type rate; larger values mean a pre-asymptotic quarter level).
const MAX_RATE: f64 = 3.0;
/// [`CHECK`] for the polar rule's geometric estimate.
const CHECK_GEOMETRIC: f64 = 1e-7;
/// [`TOLERANCE`] for the polar rule's geometric estimate.
const TOLERANCE_GEOMETRIC: f64 = 1e-14;
/// Target relative error of an accepted level.
const TOLERANCE: f64 = 1e-15;
/// `ln` [`TOLERANCE`].
const LN_TOLERANCE: f64 = -34.538_776_394_910_684;
/// Starting level of the 2-D chord rule: `N ≥ 5.4/w` intervals on `[0, π]`
/// and at least 16 (the fewest instructions on the benchmark inputs).
pub(crate) const DISC_START: (f64, usize) = (5.4, 16);
/// The same for the 2-D slices of the 3-D rule (`6.8/w`, at least 12).
const SLICE_START: (f64, usize) = (6.8, 12);
/// The same for the 3-D outer Fejér rule.
const NODES_PER_WIDTH_OUTER: f64 = 8.0;
/// Below this `q` the complement `1 − p` of the chord rule is not used when
/// the polar rule is available (it loses `eps/q` relative).
const COMPLEMENT_PREFERRED: f64 = 1.0 / 64.0;
/// Nodes whose exponential is below `e^{−55}` (≈ 1e-24) of the largest are
/// skipped: with at most 1536 of them, each bounded by a few times that
/// exponential, they change no sum by more than ~1e-20 relative.
const NEGLIGIBLE: f64 = 55.0;
/// `√(2 ln 64)`: a mean this many largest stds inside has `q < 1/64`.
const POLAR_FIRST_DEPTH: f64 = 2.884;
/// Below this `q` the complement `1 − p` is never used (`eps/q ≈ 1e-13`).
const COMPLEMENT_LIMIT: f64 = 1e-3;
/// `√(2π)`.
const SQRT_2PI: f64 = 2.506_628_274_631_000_5;

/// The node table and the Fejér weights, built once.
struct Tables {
    /// `(cos, sin)(2πj/GRID)`, `j = 0..GRID`.
    circle: Vec<(f64, f64)>,
    /// Fejér's second rule on `[−1, 1]` for `N = 2^L` intervals
    /// (`fejer[L]`, nodes `cos(kπ/N)`, `k = 1..N−1`).
    fejer: Vec<Vec<f64>>,
    /// The chord rule's nodes `(cos, sin)(kπ/n)`, `k = 0..=n`, for each
    /// level `n` of [`flexible_level`] up to [`MAX_CHORD`], contiguous (the
    /// same values as `circle`, read in order instead of with a stride).
    chord_circles: Vec<Vec<(f64, f64)>>,
}

/// Index of a [`flexible_level`] `n` (`2^k` or `3·2^k`) in
/// `Tables::chord_circles`.
fn chord_circle_index(n: usize) -> usize {
    let k = n.trailing_zeros() as usize;
    2 * k + usize::from(n >> k == 3)
}

/// The shared [`Tables`] (built on first use, ~1 ms).
fn tables() -> &'static Tables {
    static TABLES: OnceLock<Tables> = OnceLock::new();
    TABLES.get_or_init(|| {
        let circle: Vec<(f64, f64)> = (0..GRID)
            .map(|j| {
                let (s, c) = (2.0 * PI * j as f64 / GRID as f64).sin_cos();
                (c, s)
            })
            .collect();
        let mut fejer = vec![Vec::new()];
        let mut n = 2usize;
        while n <= MAX_HALF {
            // w_k = (4 sin θ_k / N) Σ_{j=1}^{N/2} sin((2j−1)θ_k)/(2j−1),
            // θ_k = kπ/N; sin((2j−1)kπ/N) from the table (exact index).
            let step = GRID / (2 * n);
            let weights = (1..n)
                .map(|k| {
                    let sum: f64 = (1..=n / 2)
                        .map(|j| {
                            let index = ((2 * j - 1) * k * step) % GRID;
                            circle[index].1 / (2 * j - 1) as f64
                        })
                        .sum();
                    4.0 * circle[k * step].1 / n as f64 * sum
                })
                .collect();
            fejer.push(weights);
            n *= 2;
        }
        let mut chord_circles = Vec::new();
        for k in 2..usize::BITS as usize {
            for n in [1usize << k, 3usize << k] {
                if (8..=MAX_CHORD).contains(&n) {
                    debug_assert!(GRID % (2 * n) == 0, "GRID must hold the level {n}");
                    let index = chord_circle_index(n);
                    if chord_circles.len() <= index {
                        chord_circles.resize(index + 1, Vec::new());
                    }
                    let step = GRID / (2 * n);
                    chord_circles[index] = (0..=n).map(|j| circle[j * step]).collect();
                }
            }
            if 1usize << k > MAX_CHORD {
                break;
            }
        }
        Tables {
            circle,
            fejer,
            chord_circles,
        }
    })
}

/// Results in the eigenbasis as mantissas and logarithmic shifts: a value
/// is `mantissa · e^{shift}`, so tails far below the double range of the
/// single factors are carried without underflow.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Scaled {
    /// `p` mantissa (shift `shift_p`).
    pub p: f64,
    /// `ln` scale of `p`.
    pub shift_p: f64,
    /// `q` mantissa (shift `shift_q`).
    pub q: f64,
    /// `ln` scale of `q`.
    pub shift_q: f64,
    /// `∂p/∂m₁`, `∂p/∂m₂` mantissas (shift `shift_g`).
    pub d_m: [f64; 2],
    /// `(∂p/∂R)/R` mantissa (shift `shift_g`).
    pub d_r_over_r: f64,
    /// `ln` scale of the derivatives.
    pub shift_g: f64,
}

/// `mantissa · e^{shift}` without intermediate underflow.
#[inline]
pub(crate) fn unscale(mantissa: f64, shift: f64) -> f64 {
    if mantissa == 0.0 || shift == 0.0 {
        mantissa
    } else if shift > -600.0 && mantissa.abs() > 1e-30 && mantissa.abs() < 1e30 {
        // The product stays normal: one exponential.
        mantissa * shift.exp()
    } else {
        mantissa.signum() * (mantissa.abs().ln() + shift).exp()
    }
}

/// [`unscale`] for several mantissas of one shift: `e^{shift}` is computed
/// once, on first use (the results are those of [`unscale`], bit for bit).
pub(crate) struct Unscaler {
    shift: f64,
    exp: Option<f64>,
}

impl Unscaler {
    /// An unscaler for `shift`.
    pub(crate) fn new(shift: f64) -> Self {
        Self { shift, exp: None }
    }

    /// `mantissa · e^{shift}`, as [`unscale`].
    #[inline]
    pub(crate) fn apply(&mut self, mantissa: f64) -> f64 {
        let shift = self.shift;
        if mantissa == 0.0 || shift == 0.0 {
            mantissa
        } else if shift > -600.0 && mantissa.abs() > 1e-30 && mantissa.abs() < 1e30 {
            mantissa * *self.exp.get_or_insert_with(|| shift.exp())
        } else {
            mantissa.signum() * (mantissa.abs().ln() + shift).exp()
        }
    }
}

/// Whether a level is certified from its value and those of the half and
/// quarter levels (every second and fourth node of the same evaluation),
/// `e₁ = |T_N − T_{N/2}|`, `e₂ = |T_{N/2} − T_{N/4}|`:
///
/// * `geometric` (the polar rule, whose integrands have poles near the real
///   axis, so the error falls like `C ρ^N`): the error of `T_N` is about
///   `e₁²/e₂`; accepted when that is below [`TOLERANCE_GEOMETRIC`]·scale and
///   `e₁ ≤` [`CHECK_GEOMETRIC`]·scale;
/// * otherwise (the chord and Fejér rules on Gaussian-like integrands, error
///   `exp(−c/Δ²)`): with `d = ln(e/scale)` the estimate is
///   `exp(min(d₁/d₂, 3)·d₁)` (Bailey's `exp(d₁²/d₂)`, exact for that rate
///   where `d₁/d₂ = 4`, with the rate capped at 3 for safety); accepted when
///   below [`TOLERANCE`], with `e₁ ≤` [`CHECK`]·scale and `e₂ > e₁`;
/// * or when `e₁` alone is below the tolerance.
#[inline]
fn certified(full: f64, half: f64, quarter: f64, scale: f64, geometric: bool) -> bool {
    let e1 = (full - half).abs();
    let e2 = (half - quarter).abs();
    let tolerance = if geometric {
        TOLERANCE_GEOMETRIC
    } else {
        TOLERANCE
    };
    if e1 <= tolerance * scale {
        return true;
    }
    if geometric {
        return e1 <= CHECK_GEOMETRIC * scale && e1 * e1 <= tolerance * scale * e2;
    }
    if !(e1 <= CHECK * scale && e2 > e1) {
        return false;
    }
    let (x1, x2) = (e1 / scale, e2 / scale);
    // Decided from the binary exponents where that is certain (the same
    // decision as with the logarithms, without two `ln` calls): with
    // `d ∈ [k ln 2, (k + 1) ln 2)` for `x ∈ [2^k, 2^{k+1})`, the estimate
    // `min(d₁/d₂, 3)·d₁` is bracketed, and only a bracket that straddles
    // `ln tol` needs the logarithms.
    if let (Some(k1), Some(k2)) = (binary_exponent(x1), binary_exponent(x2)) {
        let (lo1, hi1) = (k1 * LN_2, (k1 + 1.0) * LN_2);
        let (lo2, hi2) = (k2 * LN_2, (k2 + 1.0) * LN_2);
        // d₁, d₂ < 0 (x < 1): the ratio d₁/d₂ lies in [hi1/lo2, lo1/hi2]
        // when hi1, hi2 < 0, the estimate in [min(r_max, 3)·lo1, min(r_min,
        // 3)·hi1].
        if hi1 < 0.0 && hi2 < 0.0 {
            let (r_min, r_max) = (hi1 / lo2, lo1 / hi2);
            let most = r_min.min(MAX_RATE) * hi1;
            let least = r_max.min(MAX_RATE) * lo1;
            // A margin of 1e-9 in the logarithm covers their rounding.
            if most <= LN_TOLERANCE - 1e-9 {
                return true;
            }
            if least > LN_TOLERANCE + 1e-9 {
                return false;
            }
        }
    }
    let d1 = x1.ln();
    let d2 = x2.ln();
    (d1 / d2).min(MAX_RATE) * d1 <= LN_TOLERANCE
}

/// `⌊log₂ x⌋` for a positive normal `x`, from its bits (`None` otherwise).
#[inline]
fn binary_exponent(x: f64) -> Option<f64> {
    let biased = (x.to_bits() >> 52) & 0x7ff;
    (x > 0.0 && biased != 0 && biased != 0x7ff).then_some(biased as f64 - 1023.0)
}

/// Smallest power of two `≥ NODES_PER_WIDTH_OUTER/w`, at least `minimum`.
fn start_level(width: f64, minimum: usize) -> Option<usize> {
    let want = NODES_PER_WIDTH_OUTER / width;
    if want.is_nan() || want > MAX_HALF as f64 {
        return None;
    }
    Some((want.ceil() as usize).next_power_of_two().max(minimum))
}

/// Smallest level of the form `2^k` or `3·2^k` (`≥ 8`, divisible by 4) at
/// least `want` and `minimum`, or `None` above `maximum`.
fn flexible_level(want: f64, minimum: usize, maximum: usize) -> Option<usize> {
    if want.is_nan() || want > maximum as f64 {
        return None;
    }
    // ⌈want⌉ without a `ceil` call (a library call on the baseline target).
    let truncated = want as usize;
    let want = (truncated + usize::from((truncated as f64) < want))
        .max(minimum)
        .max(8);
    let power = want.next_power_of_two();
    let triple = 3 * want.div_ceil(3).next_power_of_two();
    let n = power.min(triple);
    (n <= maximum).then_some(n)
}

/// The narrowest Gaussian width, in `θ`, of `exp(−(R cos θ − c₁)²/(2s₁²)
/// − (R sin θ − c₂)²/(2s₂²))`: `1/√max|e''|` with `|e''| ≤ R(R + |c₁|)/s₁²
/// + R(R + |c₂|)/s₂²`.
fn narrowest_width(radius: f64, c1: f64, s1: f64, c2: f64, s2: f64) -> f64 {
    1.0 / (radius * (radius + c1.abs()) / (s1 * s1) + radius * (radius + c2.abs()) / (s2 * s2))
        .sqrt()
}

/// The 2-D disc `P(y₁² + y₂² ≤ R²)`, `0 < s₁ ≤ s₂`: the polar rule when
/// `q < 1/64` is certain from the depth of the mean; else the chord rule, with
/// `q = 1 − p` where that is accurate (`q ≥ 1/64`), else the polar rule for
/// all of `p`, `q`, `∇p` (the mean is then inside), else `q = 1 − p` down to
/// `q = 1e-3`. `None` when none of these certifies.
pub(crate) fn disc(
    m1: f64,
    m2: f64,
    s1: f64,
    s2: f64,
    radius: f64,
    (nodes_per_width, minimum): (f64, usize),
) -> Option<Scaled> {
    let distance = (m1 * m1 + m2 * m2).sqrt();
    let inside = distance < radius;
    // q ≤ P(χ₂ > (R − |m|)/s₂) = exp(−depth²/2) < 1/64: straight to polar.
    if inside && (radius - distance) / s2 >= POLAR_FIRST_DEPTH {
        if let Some(v) = polar(m1, m2, s1, s2, radius) {
            return Some(v);
        }
    }
    let mut c = chord(m1, m2, s1, s2, radius, nodes_per_width, minimum)?;
    let p = unscale(c.p, c.shift_p);
    if p <= 1.0 - COMPLEMENT_PREFERRED {
        c.q = 1.0 - p;
        return Some(c);
    }
    if inside {
        if let Some(v) = polar(m1, m2, s1, s2, radius) {
            return Some(v);
        }
    }
    if 1.0 - p >= COMPLEMENT_LIMIT {
        c.q = 1.0 - p;
        return Some(c);
    }
    None
}

/// Chord rule: the trapezoid rule in `θ` on the integrals of the parent
/// module (`y₁ = R cos θ`, `h = R sin θ`), which extend to even
/// `2π`-periodic analytic functions. `q` is left 0 (the caller sets it).
fn chord(
    m1: f64,
    m2: f64,
    s1: f64,
    s2: f64,
    radius: f64,
    nodes_per_width: f64,
    minimum: usize,
) -> Option<Scaled> {
    let width = narrowest_width(radius, m1, s1, m2, s2);
    let mut n = flexible_level(nodes_per_width / width, minimum, MAX_CHORD)?;
    while n <= MAX_CHORD {
        if let Some(v) = chord_level(m1, m2, s1, s2, radius, n)? {
            return Some(v);
        }
        n *= 2;
    }
    None
}

/// One chord level with `n` intervals: `Some(Some(v))` if certified,
/// `Some(None)` if the halves disagree, `None` if the sums are unusable.
fn chord_level(
    m1: f64,
    m2: f64,
    s1: f64,
    s2: f64,
    radius: f64,
    n: usize,
) -> Option<Option<Scaled>> {
    let circle = tables().chord_circles[chord_circle_index(n)].as_slice();
    let mu = m2.abs();
    let (inv1, inv2) = (1.0 / s1, 1.0 / s2);
    // Pass 1: each node's exponent bound (its terms are at most 2R times
    // its exponential); the largest becomes the shift. Pass 2 recomputes
    // the same expression (bit for bit) instead of storing it.
    let exponent = |c: f64, s: f64| {
        let a = (radius * c - m1) * inv1;
        let u = (radius * s - mu) * inv2;
        if u > 0.0 {
            -0.5 * a * a
        } else {
            -0.5 * (a * a + u * u)
        }
    };
    let mut shift = f64::NEG_INFINITY;
    for &(c, s) in circle {
        shift = shift.max(exponent(c, s));
    }
    if !shift.is_finite() {
        return None;
    }
    // Pass 2: [h·D̃, −(E_u + E_b) cos θ, h·(E_b − E_u), E_u + E_b] at the
    // nodes, accumulated by residue class of k (mod 4) for the three levels.
    let mut sums = [[0.0f64; 4]; 3];
    let mut modulus = [0.0f64; 2];
    for (k, &(c, s)) in circle.iter().enumerate() {
        if exponent(c, s) < shift - NEGLIGIBLE {
            continue;
        }
        let h = radius * s;
        let a = (radius * c - m1) * inv1;
        let u = (h - mu) * inv2;
        let beta = (h + mu) * inv2;
        let ea = -0.5 * a * a - shift;
        let eu = (ea - 0.5 * u * u).exp();
        let eb = (ea - 0.5 * beta * beta).exp();
        let d = if u > 0.0 {
            // E_a·erf(x) = E_a − erfcx(x)·E_a e^{−x²}, with E_a e^{−u²/2} =
            // E_u and E_a e^{−β²/2} = E_b (erf ≥ 0.49 there: no cancellation).
            let e_a = ea.exp();
            let scaled_erf = |x: f64, e: f64| {
                if x <= ERF_SMALL_LIMIT {
                    e_a * erf_small(x)
                } else {
                    e_a - erfcx(x) * e
                }
            };
            0.5 * (scaled_erf(u * FRAC_1_SQRT_2, eu) + scaled_erf(beta * FRAC_1_SQRT_2, eb))
        } else {
            0.5 * (erfcx(-u * FRAC_1_SQRT_2) * eu - erfcx(beta * FRAC_1_SQRT_2) * eb)
        };
        let flux = eu + eb;
        // E_b − E_u directly: where it cancels (small h|m₂|) its rounding,
        // eps·E_u, is far below the gradient scale the check uses.
        let mut terms = [h * d, -flux * c, h * (eb - eu), flux];
        // The trapezoid's end weights ½ (interior weights 1 are exact and
        // not multiplied).
        if k == 0 || k == n {
            terms = terms.map(|t| 0.5 * t);
        }
        modulus[0] += terms[1].abs();
        modulus[1] += terms[2].abs();
        // By residue class: 0 = k ≡ 0 (mod 4), 1 = k ≡ 2 (mod 4), 2 = odd.
        let class = if k % 2 == 1 { 2 } else { (k / 2) % 2 };
        for (sum, term) in sums[class].iter_mut().zip(terms) {
            *sum += term;
        }
    }
    // Level sums: T_N over all nodes, T_{N/2} over the even, T_{N/4} over
    // the multiples of 4.
    let sums = [
        std::array::from_fn::<f64, 4, _>(|t| sums[0][t] + sums[1][t] + sums[2][t]),
        std::array::from_fn(|t| sums[0][t] + sums[1][t]),
        sums[0],
    ];
    if !(sums[0].iter().all(|v| v.is_finite()) && sums[0][0] > 0.0) {
        return None;
    }
    // T_N, T_{N/2}, T_{N/4} in units of π/N.
    let t = |i: usize| (sums[0][i], 2.0 * sums[1][i], 4.0 * sums[2][i]);
    let ok = |i: usize, scale: f64| {
        let (a, b, c) = t(i);
        certified(a, b, c, scale, false)
    };
    let grad_scale = (modulus[0] * modulus[0] + (modulus[1] / radius).powi(2)).sqrt();
    let converged =
        ok(0, sums[0][0]) && ok(1, grad_scale) && ok(2, radius * grad_scale) && ok(3, sums[0][3]);
    if !converged {
        return Some(None);
    }
    let delta = PI / n as f64;
    let c_p = delta / (s1 * SQRT_2PI);
    let c_g = delta / (2.0 * PI * s1 * s2);
    Some(Some(Scaled {
        p: c_p * sums[0][0],
        shift_p: shift,
        q: 0.0,
        shift_q: 0.0,
        d_m: [c_g * radius * sums[0][1], m2.signum() * c_g * sums[0][2]],
        d_r_over_r: c_g * sums[0][3],
        shift_g: shift,
    }))
}

/// Polar rule about the mean (`|m| < R`): with `y = m + r (s₁ cos α,
/// s₂ sin α)` the whitened radius `r` is `χ₂`-distributed independently of
/// `α`, so `q = ⟨e^{−r₊²/2}⟩_α`, `p = ⟨1 − e^{−r₊²/2}⟩_α` with `r₊(α)` the
/// exit radius; the trapezoid rule on the periodic integrands.
///
/// The integrands have poles at `Im α = ±atanh(s₁/s₂)` (where the
/// direction's whitened length `s₁²cos²α + s₂²sin²α` vanishes), so the
/// error falls like `exp(−N atanh(s₁/s₂))`: the start level is the power of
/// two, or three times one, above `36/atanh(s₁/s₂)` (error ~1e-16 at the
/// pole's unit residue).
fn polar(m1: f64, m2: f64, s1: f64, s2: f64, radius: f64) -> Option<Scaled> {
    let (small, large) = if s1 <= s2 { (s1, s2) } else { (s2, s1) };
    let want = 36.0 / (small / large).atanh();
    let mut n = flexible_level(want, 32, MAX_POLAR)?;
    while n <= MAX_POLAR {
        if let Some(v) = polar_level(m1, m2, s1, s2, radius, n)? {
            return Some(v);
        }
        n *= 2;
    }
    None
}

/// The exit radius and `Y·S e = √(B² − AC)` for direction `(c, s)`.
#[inline]
fn exit(m1: f64, m2: f64, s1: f64, s2: f64, depth: f64, c: f64, s: f64) -> (f64, f64) {
    let (x, y) = (s1 * c, s2 * s);
    let a = x * x + y * y;
    let b = m1 * x + m2 * y;
    let root = (b * b + a * depth).sqrt();
    let r = if b >= 0.0 {
        depth / (b + root)
    } else {
        (root - b) / a
    };
    (r, root)
}

/// One polar level with `n` directions (see [`chord_level`] for the
/// return convention).
fn polar_level(
    m1: f64,
    m2: f64,
    s1: f64,
    s2: f64,
    radius: f64,
    n: usize,
) -> Option<Option<Scaled>> {
    let circle = &tables().circle;
    let step = GRID / n;
    let distance = (m1 * m1 + m2 * m2).sqrt();
    // −C = R² − |m|² > 0.
    let depth = (radius - distance) * (radius + distance);
    if depth.is_nan() || depth <= 0.0 {
        return None;
    }
    let mut exits = Vec::with_capacity(n);
    let mut shift = f64::NEG_INFINITY;
    for j in 0..n {
        let (c, s) = circle[j * step];
        let (r, root) = exit(m1, m2, s1, s2, depth, c, s);
        exits.push((r, root));
        shift = shift.max(-0.5 * r * r);
    }
    if !shift.is_finite() {
        return None;
    }
    // [1 − e^{−r²/2}, e^{−r²/2−S}, −r e Y₁/√…, −r e Y₂/√…, r e/√…].
    let mut sums = [[0.0f64; 5]; 3];
    let mut modulus = [0.0f64; 2];
    for j in 0..n {
        let (c, s) = circle[j * step];
        let (r, root) = exits[j];
        let half_square = 0.5 * r * r;
        // Negligible directions (e^{−r²/2} below e^{−55} of the largest,
        // and below eps since the shift is ≤ 0): p's term is exactly 1.
        let terms = if -half_square < shift - NEGLIGIBLE {
            [1.0, 0.0, 0.0, 0.0, 0.0]
        } else {
            let inside = -(-half_square).exp_m1();
            let e = (-half_square - shift).exp();
            let flux = r * e / root;
            let (y1, y2) = (m1 + r * s1 * c, m2 + r * s2 * s);
            [inside, e, -flux * y1, -flux * y2, flux]
        };
        modulus[0] += terms[2].abs();
        modulus[1] += terms[3].abs();
        // By residue class, as in `chord_level`.
        let class = if j % 2 == 1 { 2 } else { (j / 2) % 2 };
        for (sum, term) in sums[class].iter_mut().zip(terms) {
            *sum += term;
        }
    }
    let sums = [
        std::array::from_fn::<f64, 5, _>(|t| sums[0][t] + sums[1][t] + sums[2][t]),
        std::array::from_fn(|t| sums[0][t] + sums[1][t]),
        sums[0],
    ];
    if !(sums[0].iter().all(|v| v.is_finite()) && sums[0][0] > 0.0 && sums[0][1] > 0.0) {
        return None;
    }
    // The three levels' means in units of 1/N.
    let ok = |i: usize, scale: f64| {
        certified(sums[0][i], 2.0 * sums[1][i], 4.0 * sums[2][i], scale, true)
    };
    let grad_scale = (modulus[0] * modulus[0] + modulus[1] * modulus[1]).sqrt();
    let converged = ok(0, sums[0][0])
        && ok(1, sums[0][1])
        && ok(2, grad_scale)
        && ok(3, grad_scale)
        && ok(4, sums[0][4]);
    if !converged {
        return Some(None);
    }
    let mean = 1.0 / n as f64;
    Some(Some(Scaled {
        p: mean * sums[0][0],
        shift_p: 0.0,
        q: mean * sums[0][1],
        shift_q: shift,
        d_m: [mean * sums[0][2], mean * sums[0][3]],
        d_r_over_r: mean * sums[0][4],
        shift_g: shift,
    }))
}

/// 3-D results in the eigenbasis, linear.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Ball {
    /// `p`.
    pub p: f64,
    /// `q`.
    pub q: f64,
    /// `∂p/∂m`.
    pub d_m: [f64; 3],
}

/// The 3-D ball, `0 < s₁ ≤ s₂ ≤ s₃`: Fejér's second rule in `y₁` on
/// `p = ∫ φ₁ P₂(ρ) dy₁`, `q = P(|y₁| > R) + ∫ φ₁ Q₂(ρ) dy₁`, `∂p/∂m₁ =
/// −∫ φ₁ y₁ (∂P₂/∂ρ)/ρ dy₁`, `∂p/∂m₂,₃ = ∫ φ₁ ∂P₂/∂m₂,₃ dy₁` with
/// `ρ = √(R² − y₁²)` and the slice values from [`disc`] (all analytic in
/// `y₁`: `P₂` is even in `ρ`).
pub(crate) fn ball(m: [f64; 3], s: [f64; 3], radius: f64) -> Option<Ball> {
    let width = narrowest_width(radius, m[0], s[0], m[1].hypot(m[2]), s[1]);
    let mut n = start_level(width, 8)?;
    let mut nodes = Vec::with_capacity(MAX_HALF);
    while n <= MAX_HALF {
        if let Some(v) = ball_level(m, s, radius, n, &mut nodes)? {
            return Some(v);
        }
        n *= 2;
    }
    None
}

/// One 3-D level with `n` Fejér intervals (see [`chord_level`] for the
/// return convention); `nodes` is scratch space.
fn ball_level(
    m: [f64; 3],
    s: [f64; 3],
    radius: f64,
    n: usize,
    nodes: &mut Vec<[f64; 8]>,
) -> Option<Option<Ball>> {
    let t = tables();
    let step = GRID / (2 * n);
    let inv1 = 1.0 / s[0];
    nodes.clear();
    // Outer exponents; slices are evaluated first where φ₁ is within e^{−55}
    // of its largest node value (the core), then elsewhere only where the
    // bound e^{e_k}·(1, 1, G) of the node's p, q and gradient terms (P₂,
    // Q₂ ≤ 1, |∂P₂| ≤ G = R/(s₂s₃) + 1/s₂) is not below e^{−55} of the
    // largest core term of the same kind.
    let mut exponents = vec![f64::NEG_INFINITY; n];
    let mut largest = f64::NEG_INFINITY;
    for (k, slot) in exponents.iter_mut().enumerate().skip(1) {
        let c = t.circle[k * step].0;
        let a = (radius * c - m[0]) * inv1;
        *slot = -0.5 * a * a;
        largest = largest.max(*slot);
    }
    let ln_bound = (radius / (s[1] * s[2]) + 1.0 / s[1]).ln();
    let empty = [
        f64::NEG_INFINITY,
        0.0,
        f64::NEG_INFINITY,
        0.0,
        f64::NEG_INFINITY,
        0.0,
        0.0,
        0.0,
    ];
    nodes.resize(n - 1, empty);
    let mut core = [f64::NEG_INFINITY; 3];
    for pass in 0..2 {
        let threshold = if pass == 0 {
            largest - NEGLIGIBLE
        } else {
            core[0].min(core[1]).min(core[2] - ln_bound) - NEGLIGIBLE
        };
        for k in 1..n {
            let e = exponents[k];
            let in_core = e >= largest - NEGLIGIBLE;
            if (pass == 0) != in_core || e < threshold {
                continue;
            }
            let (c, sn) = t.circle[k * step];
            let y1 = radius * c;
            let slice = disc(m[1], m[2], s[1], s[2], radius * sn, SLICE_START)?;
            let node = [
                e + slice.shift_p,
                slice.p,
                e + slice.shift_q,
                slice.q,
                e + slice.shift_g,
                -y1 * slice.d_r_over_r,
                slice.d_m[0],
                slice.d_m[1],
            ];
            if pass == 0 {
                let g = node[5].abs().max(node[6].abs()).max(node[7].abs());
                core[0] = core[0].max(node[0] + node[1].ln());
                core[1] = core[1].max(node[2] + node[3].ln());
                core[2] = core[2].max(node[4] + g.ln());
            }
            nodes[k - 1] = node;
        }
    }
    let (mut sp, mut sq, mut sg) = (f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    for node in nodes.iter() {
        sp = sp.max(node[0]);
        sq = sq.max(node[2]);
        sg = sg.max(node[4]);
    }
    if !(sp.is_finite() && sq.is_finite() && sg.is_finite()) {
        return None;
    }
    let level = n.trailing_zeros() as usize;
    let weights = [&t.fejer[level], &t.fejer[level - 1], &t.fejer[level - 2]];
    // [p, q, g₁, g₂, g₃] at the level, the half and the quarter level.
    let mut sums = [[0.0f64; 5]; 3];
    let mut modulus = [0.0f64; 3];
    for (i, node) in nodes.iter().enumerate() {
        let k = i + 1;
        let wp = (node[0] - sp).exp();
        let wq = (node[2] - sq).exp();
        let wg = (node[4] - sg).exp();
        let terms = [
            wp * node[1],
            wq * node[3],
            wg * node[5],
            wg * node[6],
            wg * node[7],
        ];
        let w = weights[0][i];
        for (acc, term) in modulus.iter_mut().zip(&terms[2..]) {
            *acc += w * term.abs();
        }
        for (l, level_weights) in weights.iter().enumerate() {
            if k % (1 << l) == 0 {
                let w = level_weights[(k >> l) - 1];
                for (sum, term) in sums[l].iter_mut().zip(terms) {
                    *sum += w * term;
                }
            }
        }
    }
    if !(sums[0].iter().all(|v| v.is_finite()) && sums[0][0] > 0.0 && sums[0][1] > 0.0) {
        return None;
    }
    let constant = radius * inv1 / SQRT_2PI;
    let outside = 0.5
        * (libm::erfc((radius - m[0]) * inv1 * FRAC_1_SQRT_2)
            + libm::erfc((radius + m[0]) * inv1 * FRAC_1_SQRT_2));
    let q_integral = unscale(constant * sums[0][1], sq);
    let q = outside + q_integral;
    let ok = |i: usize, scale: f64| certified(sums[0][i], sums[1][i], sums[2][i], scale, false);
    let grad_scale = modulus.iter().map(|x| x * x).sum::<f64>().sqrt();
    // q's integral is judged against q itself (the closed-form part
    // included): scale = q / (constant · e^{S_q}).
    let q_scale = (q.ln() - sq).exp() / constant;
    let converged = ok(0, sums[0][0]) && ok(1, q_scale) && (2..5).all(|i| ok(i, grad_scale));
    if !converged {
        return Some(None);
    }
    Some(Some(Ball {
        p: unscale(constant * sums[0][0], sp),
        q,
        d_m: {
            let mut gradient = Unscaler::new(sg);
            [
                gradient.apply(constant * sums[0][2]),
                gradient.apply(constant * sums[0][3]),
                gradient.apply(constant * sums[0][4]),
            ]
        },
    }))
}

/// One 3-D input of `benches/covariance.rs` in the eigenbasis (tests only).
#[cfg(test)]
pub(crate) struct BenchmarkCase3 {
    /// The offset.
    pub g: nalgebra::Vector3<f64>,
    /// The covariance.
    pub sigma: nalgebra::Matrix3<f64>,
    /// Eigenvectors, by ascending eigenvalue.
    pub vectors: [nalgebra::Vector3<f64>; 3],
    /// The offset in the eigenbasis.
    pub m: [f64; 3],
    /// Eigenvalues, ascending.
    pub lambda: [f64; 3],
}

/// The benchmark's input generators (`benches/support/covariance_inputs.rs`,
/// shared with `benches/covariance.rs`).
#[cfg(test)]
#[path = "../../benches/support/covariance_inputs.rs"]
pub(crate) mod benchmark_inputs;

/// The 64 3-D inputs of `benches/covariance.rs` with their
/// eigen-decomposition, for the tests that guard the benchmark's premises.
#[cfg(test)]
pub(crate) fn benchmark_inputs3() -> Vec<BenchmarkCase3> {
    benchmark_inputs::inputs3()
        .into_iter()
        .map(|(g, sigma)| {
            // The decomposition the public function uses, so that m and λ
            // are the ones it passes to the contour rule.
            let (values, columns) = crate::probability::covariance::symmetric_eigen3(&sigma);
            let mut order = [0usize, 1, 2];
            order.sort_by(|&x, &y| values[x].total_cmp(&values[y]));
            let vectors = order.map(|j| columns[j]);
            BenchmarkCase3 {
                g,
                sigma,
                vectors,
                m: vectors.map(|c| c.dot(&g)),
                lambda: order.map(|j| values[j]),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::benchmark_inputs3;

    // Guards the chord rule's contiguous node tables: every level the rule
    // can reach (`flexible_level` starts, doubled up to MAX_CHORD) has one,
    // holding exactly the strided values of the full circle.
    #[test]
    fn chord_tables_cover_every_level() {
        let t = super::tables();
        let mut n = 8usize;
        let mut levels = Vec::new();
        while n <= super::MAX_CHORD {
            levels.push(n);
            if n % 3 != 0 && 3 * n / 2 <= super::MAX_CHORD && (3 * n / 2) % 4 == 0 {
                levels.push(3 * n / 2);
            }
            n *= 2;
        }
        for want in [
            1.0, 7.5, 8.0, 9.0, 13.0, 17.0, 25.0, 33.0, 50.0, 97.0, 200.0, 385.0, 700.0,
        ] {
            let mut n = super::flexible_level(want, 16, super::MAX_CHORD).expect("within the cap");
            while n <= super::MAX_CHORD {
                levels.push(n);
                n *= 2;
            }
        }
        for n in levels {
            let table = &t.chord_circles[super::chord_circle_index(n)];
            assert_eq!(table.len(), n + 1, "level {n}");
            let step = super::GRID / (2 * n);
            for (k, value) in table.iter().enumerate() {
                assert_eq!(value, &t.circle[k * step], "level {n}, node {k}");
            }
        }
    }

    // Guards the log-free shortcut in `certified`: on random and boundary
    // pairs of level differences it decides exactly as the formula with
    // the logarithms, `min(d₁/d₂, 3)·d₁ ≤ ln 1e-15`.
    #[test]
    fn certified_shortcut_decides_as_the_logarithms() {
        use rand::{RngExt, SeedableRng, rngs::StdRng};
        let by_logs = |e1: f64, e2: f64, scale: f64| {
            if e1 <= super::TOLERANCE * scale {
                return true;
            }
            if !(e1 <= super::CHECK * scale && e2 > e1) {
                return false;
            }
            let d1 = (e1 / scale).ln();
            let d2 = (e2 / scale).ln();
            (d1 / d2).min(super::MAX_RATE) * d1 <= super::TOLERANCE.ln()
        };
        let mut rng = StdRng::seed_from_u64(99);
        let (mut trues, mut falses) = (0, 0);
        for i in 0..200_000 {
            let scale = 10f64.powf(rng.random_range(-300.0..300.0));
            let x1 = 10f64.powf(rng.random_range(-16.0..-2.5));
            let x2 = if i % 2 == 0 {
                10f64.powf(rng.random_range(-16.0..0.5))
            } else {
                // Near the boundary: x₂ with min(d₁/d₂, 3)·d₁ ≈ ln tol.
                let d1 = x1.ln();
                let d2 = d1 * d1 / super::TOLERANCE.ln();
                (d2 * (1.0 + rng.random_range(-1e-6..1e-6))).exp()
            };
            let (e1, e2) = (x1 * scale, x2 * scale);
            // full = e₁, half = 0, quarter = e₂: the differences are e₁, e₂.
            let fast = super::certified(e1, 0.0, e2, scale, false);
            let slow = by_logs(e1, e2, scale);
            assert_eq!(fast, slow, "e1 {e1:e} e2 {e2:e} scale {scale:e}");
            if fast { trues += 1 } else { falses += 1 }
        }
        assert!(
            trues > 10_000 && falses > 10_000,
            "{trues} accepted, {falses} refused"
        );
    }

    // Guards the benchmark's premise: every input of
    // `benches/covariance.rs` (the same generators) is certified by
    // the fast path, none falls back to the adaptive routine.
    #[test]
    fn benchmark_inputs_take_the_fast_path() {
        let mut fails = 0;
        for (g, sigma) in super::benchmark_inputs::inputs2() {
            let (values, columns) = crate::probability::covariance::symmetric_eigen2(&sigma);
            let (a, b) = if values[0] <= values[1] {
                (0, 1)
            } else {
                (1, 0)
            };
            let (m1, m2) = (columns[a].dot(&g), columns[b].dot(&g));
            let (s1, s2) = (values[a].sqrt(), values[b].sqrt());
            if super::disc(m1, m2, s1, s2, 1.0, super::DISC_START).is_none() {
                fails += 1;
            }
        }
        let mut fails3 = 0;
        for case in benchmark_inputs3() {
            let s = case.lambda.map(f64::sqrt);
            let far = (case.g.norm() - 1.0) / s[2] > 3f64.sqrt() + 37.2;
            if !far && super::ball(case.m, s, 1.0).is_none() {
                fails3 += 1;
            }
        }
        assert_eq!(
            (fails, fails3),
            (0, 0),
            "fast-path failures: 2-D of 256, 3-D of 64"
        );
    }
}
