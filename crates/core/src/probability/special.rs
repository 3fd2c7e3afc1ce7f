//! Building blocks for the collision probability, all accurate to a few ulps
//! in *relative* terms over their whole range (this is what lets the series in
//! the Poisson-mixture series reach full precision in the far tails). The
//! Stirling error and the deviance are also the ones [`crate::stats`] uses
//! (Loader's form of the incomplete-beta prefactor and `ln Γ`).
//!
//! * [`stirling_error`]: `ln Γ(x+1) − (x+½) ln x + x − ln √(2π)` for `x > 0`
//!   (tabulated at half-integers up to 30, [`stirling_series`] from
//!   [`STIRLING_SERIES_FROM`], [`lanczos_ln_gamma`] below).
//! * [`deviance`], [`deviance_with_difference`]: `x ln(x/m) + m − x` without
//!   cancellation (Loader's `bd0`).
//! * [`log_poisson_like`]: `ln(e^{-m} m^x / Γ(x+1))` in Loader's saddle-point
//!   form, for real `x ≥ 0` (the Poisson pmf when `x` is an integer).
//! * [`lower_gamma_series`], [`upper_gamma_fraction`]: the incomplete gamma
//!   functions relative to `e^{-y} y^a / Γ(a+1)`.
//! * [`normal_cdf_pair`]: `Φ(z)` and `1 − Φ(z)`, each computed directly.

/// `stirling_error(k/2)` for `k = 0..=60`, computed with mpmath at 40 digits
/// (`loggamma(x+1) - (x+1/2) log x + x - log sqrt(2 pi)`); entry 0 is unused.
#[allow(clippy::excessive_precision)] // digits kept as computed, for the record
const STIRLING_ERROR_HALVES: [f64; 61] = [
    0.0,                        // 0.0
    0.1534264097200273452914,   // 0.5
    0.08106146679532725821967,  // 1.0
    0.05481412105191765389614,  // 1.5
    0.04134069595540929409382,  // 2.0
    0.03316287351993628748511,  // 2.5
    0.02767792568499833914879,  // 3.0
    0.02374616365629749597133,  // 3.5
    0.02079067210376509311152,  // 4.0
    0.01848845053267318523078,  // 4.5
    0.01664469118982119216319,  // 5.0
    0.01513497322191737887351,  // 5.5
    0.01387612882307074799875,  // 6.0
    0.01281046524292022692425,  // 6.5
    0.01189670994589177009506,  // 7.0
    0.01110455975820691732663,  // 7.5
    0.01041126526197209649748,  // 8.0
    0.00979941612615880329839,  // 8.5
    0.009255462182712732917729, // 9.0
    0.008768700134139385462955, // 9.5
    0.008330563433362871256469, // 10.0
    0.00793411456431402054725,  // 10.5
    0.007573675487951840794972, // 11.0
    0.007244554301320383179546, // 11.5
    0.006942840107209529865664, // 12.0
    0.006665247032707682442356, // 12.5
    0.00640899418800420706844,  // 13.0
    0.006171712263039457647535, // 13.5
    0.005951370112758847735624, // 14.0
    0.005746216513010115682026, // 14.5
    0.005554733551962801371039, // 15.0
    0.005375599032926834493642, // 15.5
    0.005207655919609640440718, // 16.0
    0.00504988733158300204525,  // 16.5
    0.004901395948434737860717, // 17.0
    0.004761386941714449813554, // 17.5
    0.004629153749334028592427, // 18.0
    0.00450406615512068589785,  // 18.5
    0.004385560249232324268288, // 19.0
    0.004273129932103007365747, // 19.5
    0.004166319691996922457463, // 20.0
    0.004064718438875479005133, // 20.5
    0.003967954218640859617288, // 21.0
    0.003875689664528467277471, // 21.5
    0.003787618068444434577867, // 22.0
    0.00370345997586712107251,  // 22.5
    0.003622960224683094707381, // 23.0
    0.00354588536187404418939,  // 23.5
    0.003472021382978766962945, // 24.0
    0.003401171748241482835275, // 24.5
    0.003333155636728092875807, // 25.0
    0.003267806405762446983416, // 25.5
    0.003204970228055038011184, // 26.0
    0.003144504883064821991494, // 26.5
    0.003086278682608777063256, // 27.0
    0.003030169513639539999182, // 27.5
    0.002976063983550408826021, // 28.0
    0.002923856655421023235229, // 28.5
    0.002873449362352466387552, // 29.0
    0.002824750591511346093676, // 29.5
    0.002777674929752693603595, // 30.0
];

/// `½ ln 2π`.
pub const HALF_LN_TAU: f64 = 0.918_938_533_204_672_8;

/// Where [`stirling_error`] (away from its table) and `stats::ln_gamma`
/// switch from [`lanczos_ln_gamma`] to [`stirling_series`].
pub const STIRLING_SERIES_FROM: f64 = 15.0;

/// The error of Stirling's approximation,
/// `δ(x) = ln Γ(x+1) − (x + ½) ln x + x − ½ ln(2π)`, for `x > 0`.
///
/// * `x` a multiple of ½ up to 30: the table, exact to rounding (what the
///   collision probability passes: `j` and `n/2 + j`);
/// * other `x ≥` [`STIRLING_SERIES_FROM`]` = 15`: [`stirling_series`], whose
///   first omitted term is below `3e-16` there (`1e-19` beyond 30);
/// * other `x < 15`: from [`lanczos_ln_gamma`]`(x + 1)`, accurate to about
///   `1e-15` absolute (for `x` near 0 the subtraction of `(x + ½) ln x`
///   keeps that absolute accuracy).
pub fn stirling_error(x: f64) -> f64 {
    if x <= 30.0 {
        let twice = x + x;
        if twice == twice.floor() && twice >= 1.0 {
            return STIRLING_ERROR_HALVES[twice as usize];
        }
    }
    if x >= STIRLING_SERIES_FROM {
        stirling_series(x)
    } else {
        lanczos_ln_gamma(x + 1.0) - (x + 0.5) * x.ln() + x - HALF_LN_TAU
    }
}

/// Stirling's series for [`stirling_error`],
/// `1/(12x) − 1/(360x³) + 1/(1260x⁵) − 1/(1680x⁷) + 1/(1188x⁹)`; the first
/// omitted term, `691/(360360 x¹¹)`, is below `3e-16` for `x ≥ 15`.
pub fn stirling_series(x: f64) -> f64 {
    const S0: f64 = 1.0 / 12.0;
    const S1: f64 = 1.0 / 360.0;
    const S2: f64 = 1.0 / 1260.0;
    const S3: f64 = 1.0 / 1680.0;
    const S4: f64 = 1.0 / 1188.0;
    let xx = x * x;
    (S0 - (S1 - (S2 - (S3 - S4 / xx) / xx) / xx) / xx) / x
}

/// `ln Γ(x)` for `x ≥ 0.5` by Lanczos' approximation (`g = 7`, nine
/// coefficients), accurate to about `1e-15` absolute.
#[allow(clippy::excessive_precision)] // published coefficients, kept as printed
pub fn lanczos_ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const COEFFICIENTS: [f64; 9] = [
        0.999_999_999_999_809_93,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_13,
        -176.615_029_162_140_59,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_571_6e-6,
        1.505_632_735_149_311_6e-7,
    ];
    let z = x - 1.0;
    let mut sum = COEFFICIENTS[0];
    for (i, c) in COEFFICIENTS.iter().enumerate().skip(1) {
        sum += c / (z + i as f64);
    }
    let t = z + G + 0.5;
    HALF_LN_TAU + (z + 0.5) * t.ln() - t + sum.ln()
}

/// Loader's deviance term `x ln(x/m) + m − x ≥ 0` for `x ≥ 0`, `m > 0`,
/// accurate in relative terms also when `x ≈ m` (where the naive formula
/// cancels completely): [`deviance_with_difference`] with `x − m` formed
/// here (`m` itself at `x = 0`).
pub fn deviance(x: f64, m: f64) -> f64 {
    if x == 0.0 {
        return m;
    }
    deviance_with_difference(x, m, x - m)
}

/// The deviance `D(x, m) = x ln(x/m) + m − x` for `x, m > 0` given
/// `diff = x − m` by the caller (who may know it more accurately than the
/// rounded `x − m`). Where `|x − m| < 0.1 (x + m)` the series
/// `D = (x − m) v + 2x Σ_{j≥1} v^{2j+1}/(2j+1)`, `v = (x − m)/(x + m)`, all
/// of whose terms have one sign (no cancellation; it stops when a term no
/// longer changes the sum, after at most 40 terms, far more than the ~10
/// that `|v| < 0.1` needs); elsewhere `x/m ∉ [0.8, 1.25]` and the direct
/// formula does not cancel.
pub fn deviance_with_difference(x: f64, m: f64, diff: f64) -> f64 {
    let sum_xm = x + m;
    if diff.abs() < 0.1 * sum_xm {
        let v = diff / sum_xm;
        let mut sum = diff * v;
        let mut power = 2.0 * x * v;
        let v2 = v * v;
        let mut j = 1.0;
        for _ in 0..40 {
            power *= v2;
            let next = sum + power / (2.0 * j + 1.0);
            if next == sum {
                break;
            }
            sum = next;
            j += 1.0;
        }
        return sum;
    }
    x * (x / m).ln() + m - x
}

/// `ln(e^{-m} m^x / Γ(x+1))` for `x ≥ 0`, `m > 0`: the log of a Poisson
/// probability generalised to real `x`, as `−stirling_error(x) − deviance(x, m)
/// − ½ ln(2πx)` (Loader 2000), so that the absolute error stays a few ulps
/// of the exponent's *parts* rather than of `m` or `x ln m`.
pub fn log_poisson_like(x: f64, m: f64) -> f64 {
    if x == 0.0 {
        return -m;
    }
    -stirling_error(x) - deviance(x, m) - 0.5 * (std::f64::consts::TAU * x).ln()
}

/// `P(a, y) / w` with `w = e^{-y} y^a / Γ(a+1)`: the series
/// `Σ_{k≥0} y^k / ((a+1)(a+2)…(a+k))`, all terms positive.
///
/// Converges for every `y ≥ 0`; it is used where `y ≤ a + 1`, where it needs
/// about `9√a` terms at worst. Returns `None` if it fails to converge in
/// 100 000 terms (not reachable for the arguments this crate passes).
pub fn lower_gamma_series(a: f64, y: f64) -> Option<f64> {
    let mut term = 1.0;
    let mut sum = 1.0;
    let mut denominator = a;
    for _ in 0..100_000 {
        denominator += 1.0;
        term *= y / denominator;
        sum += term;
        if term <= sum * 1e-17 {
            return Some(sum);
        }
    }
    None
}

/// `Q(a, y) / w` with `w = e^{-y} y^a / Γ(a+1)`, from the continued fraction
/// `Q(a,y) = e^{-y} y^a/Γ(a) · 1/(y+1−a− 1(1−a)/(y+3−a− 2(2−a)/(y+5−a− …)))`
/// evaluated by the modified Lentz method.
///
/// Used where `y > a + 1`, where every partial denominator is positive and
/// the fraction converges quickly. Returns `None` if it fails to converge in
/// 100 000 steps (not reachable for the arguments this crate passes).
pub fn upper_gamma_fraction(a: f64, y: f64) -> Option<f64> {
    const TINY: f64 = 1e-300;
    let mut b = y + 1.0 - a;
    let mut c = 1.0 / TINY;
    let mut d = 1.0 / b;
    let mut h = d;
    for i in 1..100_000 {
        let i = i as f64;
        let an = -i * (i - a);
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
        h *= delta;
        if (delta - 1.0).abs() <= 1e-16 {
            return Some(a * h);
        }
    }
    None
}

/// `(Φ(z), 1 − Φ(z))` for the standard normal distribution, each computed
/// directly from `erfc` so that neither loses relative precision in its tail.
pub fn normal_cdf_pair(z: f64) -> (f64, f64) {
    let lower = 0.5 * libm::erfc(-z * std::f64::consts::FRAC_1_SQRT_2);
    let upper = 0.5 * libm::erfc(z * std::f64::consts::FRAC_1_SQRT_2);
    (lower, upper)
}

/// Upper end of the range of [`erf_small`].
pub const ERF_SMALL_LIMIT: f64 = 0.46875;

/// `erf(x)` for `|x| ≤ 0.46875` by Cody's rational approximation (the
/// first coefficient set of [`erfcx`]), a few ulps, no exponential.
#[allow(clippy::excessive_precision)] // Cody's coefficients as published
#[inline]
pub fn erf_small(x: f64) -> f64 {
    const A: [f64; 5] = [
        3.16112374387056560e0,
        1.13864154151050156e2,
        3.77485237685302021e2,
        3.20937758913846947e3,
        1.85777706184603153e-1,
    ];
    const B: [f64; 4] = [
        2.36012909523441209e1,
        2.44024637934444173e2,
        1.28261652607737228e3,
        2.84423683343917062e3,
    ];
    let square = x * x;
    let mut numerator = A[4] * square;
    let mut denominator = square;
    for i in 0..3 {
        numerator = (numerator + A[i]) * square;
        denominator = (denominator + B[i]) * square;
    }
    x * (numerator + A[3]) / (denominator + B[3])
}

/// The scaled complementary error function `erfcx(x) = e^{x²} erfc(x)` for
/// `x ≥ 0`, accurate to a few ulps in relative terms and free of overflow.
///
/// W. J. Cody's rational Chebyshev approximations (Math. Comp. 23 (1969)
/// 631–637; the coefficient sets of Netlib SPECFUN `CALERF`): `erf` on
/// `[0, 0.46875]` (then `erfcx = e^{x²}(1 − erf)`), `erfcx` directly on
/// `(0.46875, 4]`, and in `1/x²` with the `1/(x√π)` asymptote beyond. Callers
/// that already hold `e^{−x²}` accurately get `erfc(x)` as their product with
/// one exponential instead of the two inside `libm::erfc`.
#[allow(clippy::excessive_precision)] // Cody's coefficients as published
#[inline]
pub fn erfcx(x: f64) -> f64 {
    const C: [f64; 9] = [
        5.64188496988670089e-1,
        8.88314979438837594e0,
        6.61191906371416295e1,
        2.98635138197400131e2,
        8.81952221241769090e2,
        1.71204761263407058e3,
        2.05107837782607147e3,
        1.23033935479799725e3,
        2.15311535474403846e-8,
    ];
    const D: [f64; 8] = [
        1.57449261107098347e1,
        1.17693950891312499e2,
        5.37181101862009858e2,
        1.62138957456669019e3,
        3.29079923573345963e3,
        4.36261909014324716e3,
        3.43936767414372164e3,
        1.23033935480374942e3,
    ];
    const P: [f64; 6] = [
        3.05326634961232344e-1,
        3.60344899949804439e-1,
        1.25781726111229246e-1,
        1.60837851487422766e-2,
        6.58749161529837803e-4,
        1.63153871373020978e-2,
    ];
    const Q: [f64; 5] = [
        2.56852019228982242e0,
        1.87295284992346047e0,
        5.27905102951428412e-1,
        6.05183413124413191e-2,
        2.33520497626869185e-3,
    ];
    const INV_SQRT_PI: f64 = 0.564_189_583_547_756_286_95;
    if x <= ERF_SMALL_LIMIT {
        (x * x).exp() * (1.0 - erf_small(x))
    } else if x <= 4.0 {
        let mut numerator = C[8] * x;
        let mut denominator = x;
        for i in 0..7 {
            numerator = (numerator + C[i]) * x;
            denominator = (denominator + D[i]) * x;
        }
        (numerator + C[7]) / (denominator + D[7])
    } else {
        let inv_square = 1.0 / (x * x);
        let mut numerator = P[5] * inv_square;
        let mut denominator = inv_square;
        for i in 0..4 {
            numerator = (numerator + P[i]) * inv_square;
            denominator = (denominator + Q[i]) * inv_square;
        }
        let correction = inv_square * (numerator + P[4]) / (denominator + Q[4]);
        (INV_SQRT_PI - correction) / x
    }
}

/// The tail exponent `z = (R − d)²/(2s²)` as a double-double `z + z_low`:
/// exact difference, exact square and the exact residual of the scaling, so
/// that [`TailExponent::exp_neg`] carries only its own rounding even when `z`
/// is in the hundreds (a plain `z` would err by `z·eps` in the exponent).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TailExponent {
    /// `z`, rounded.
    pub z: f64,
    /// `z − z_rounded`, the low part.
    pub z_low: f64,
}

impl TailExponent {
    /// The exponent for radius `R`, distance `d` and variance `s²`, or
    /// `None` for `s²` outside `[1e-250, 1e250]`, where the square of
    /// `R − d` (up to ~40 s) or its split could over- or underflow.
    #[inline]
    pub fn new(radius: f64, distance: f64, variance: f64) -> Option<Self> {
        if !(1e-250..=1e250).contains(&variance) {
            return None;
        }
        let (diff, diff_low) = two_difference(radius, distance);
        let (square, square_error) = two_product(diff, diff);
        let square_low = square_error + 2.0 * diff * diff_low;
        let twice_variance = 2.0 * variance;
        let inv_twice_variance = 0.5 / variance;
        let z = square * inv_twice_variance;
        let (back, back_error) = two_product(z, twice_variance);
        let z_low = (((square - back) - back_error) + square_low) * inv_twice_variance;
        Some(Self { z, z_low })
    }

    /// `e^{−(z + z_low)} = exp(−z)·(1 − z_low)` to rounding.
    #[inline]
    pub fn exp_neg(&self) -> f64 {
        (-self.z).exp() * (1.0 - self.z_low)
    }
}

/// `x − y` as an unevaluated sum `(difference, error)`, exactly (Knuth's TwoSum).
#[inline]
pub fn two_difference(x: f64, y: f64) -> (f64, f64) {
    let difference = x - y;
    let virtual_x = difference + y;
    let virtual_y = virtual_x - difference;
    let error = (x - virtual_x) + (virtual_y - y);
    (difference, error)
}

/// `x·y` as an unevaluated sum `(product, error)`, exactly (Dekker's product
/// with Veltkamp's split; no fused multiply-add needed). Exact unless the
/// product over- or underflows, far outside the range used here.
#[inline]
pub fn two_product(x: f64, y: f64) -> (f64, f64) {
    const SPLITTER: f64 = 134_217_729.0; // 2^27 + 1
    let split = |v: f64| {
        let scaled = SPLITTER * v;
        let high = scaled - (scaled - v);
        (high, v - high)
    };
    let product = x * y;
    let (x_high, x_low) = split(x);
    let (y_high, y_low) = split(y);
    let error = ((x_high * y_high - product) + x_high * y_low + x_low * y_high) + x_low * y_low;
    (product, error)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table must agree with the Stirling series where both are valid:
    /// the first omitted series term, 691/(360360 x¹¹), is below 2.3e-16 at
    /// x = 15 and below 1e-19 at x = 30, so the seam must match to 3e-16.
    #[test]
    fn stirling_table_matches_series_at_the_seam() {
        for twice in 30..=60 {
            let x = twice as f64 / 2.0;
            let xx = x * x;
            let series = (1.0 / 12.0
                - (1.0 / 360.0 - (1.0 / 1260.0 - (1.0 / 1680.0 - 1.0 / (1188.0 * xx)) / xx) / xx)
                    / xx)
                / x;
            let table = stirling_error(x);
            assert!(
                (series - table).abs() <= 3e-16,
                "x={x}: {series} vs {table}"
            );
        }
    }

    /// Γ(a+1) for small integers, through the Poisson form at m = 1:
    /// ln(e^{-1}/k!) must equal -1 - ln k! to 1e-15 relative.
    #[test]
    fn log_poisson_like_reproduces_factorials() {
        let mut log_factorial = 0.0f64;
        for k in 1..=40u32 {
            log_factorial += (k as f64).ln();
            let expected = -1.0 - log_factorial;
            let got = log_poisson_like(k as f64, 1.0);
            assert!(
                (got - expected).abs() <= 1e-15 * expected.abs().max(1.0),
                "k={k}: {got} vs {expected}"
            );
        }
    }

    /// Near x = m the deviance is ~(x-m)²/(2m) and the naive formula cancels
    /// to a few digits; the series branch must keep full relative precision.
    /// Reference: mpmath at 40 digits, x ln(x/m) + m − x at x = 1000.5, m = 1000.
    #[test]
    fn deviance_is_relatively_accurate_near_the_mode() {
        let expected = 0.000_124_979_171_873_438_02;
        let got = deviance(1000.5, 1000.0);
        assert!(
            (got - expected).abs() <= 4.0 * f64::EPSILON * expected,
            "{got} vs {expected}"
        );
    }

    /// P(1, y) = 1 - e^{-y} and Q(1, y) = e^{-y}: both ratios have closed
    /// forms, (e^y - 1)/y and 1/y times y = ... checked to 1e-15.
    #[test]
    fn incomplete_gamma_ratios_match_the_exponential_case() {
        for &y in &[0.1f64, 0.5, 1.0, 1.9] {
            let expected = y.exp_m1() / y; // P(1,y)/(e^{-y} y)
            let got = lower_gamma_series(1.0, y).expect("converges");
            assert!((got - expected).abs() <= 2e-15 * expected, "y={y}");
        }
        for &y in &[2.5, 5.0, 30.0, 700.0] {
            let expected = 1.0 / y; // Q(1,y)/(e^{-y} y) = 1/y
            let got = upper_gamma_fraction(1.0, y).expect("converges");
            assert!((got - expected).abs() <= 2e-15 * expected, "y={y}");
        }
    }

    /// Φ(−40) ≈ 3.655893540915e-350 underflows; Φ(−30) = 4.906713927148187e-198
    /// (tabulated, e.g. mpmath ncdf) must come out with full relative precision.
    #[test]
    fn normal_tail_is_computed_directly() {
        let (lower, upper) = normal_cdf_pair(-30.0);
        assert!((lower - 4.906713927148187e-198).abs() <= 1e-13 * 4.906713927148187e-198);
        assert_eq!(upper, 1.0);
    }

    /// erfcx against mpmath (`exp(x**2)*erfc(x)` at 40 digits) across Cody's
    /// three intervals and their seams; Cody's approximations are accurate
    /// to about 1e-17, so the evaluation must agree to 4 ulps (9e-16).
    #[test]
    #[allow(clippy::excessive_precision)] // digits as printed by mpmath
    fn erfcx_matches_high_precision_values() {
        let table = [
            (0.0, 1.0),
            (0.1, 0.896_456_979_969_126_64),
            (0.46875, 0.632_069_689_249_556_08),
            (0.5, 0.615_690_344_192_925_87),
            (1.0, 0.427_583_576_155_807_00),
            (2.0, 0.255_395_676_310_505_74),
            (4.0, 0.136_999_457_625_061_39),
            (4.5, 0.122_484_804_273_841_42),
            (10.0, 0.056_140_992_743_822_586),
            (26.5, 0.021_275_046_685_371_106),
            (100.0, 0.005_641_613_782_989_432_9),
        ];
        for (x, want) in table {
            let got = erfcx(x);
            assert!(
                (got - want).abs() <= 9e-16 * want,
                "erfcx({x}) = {got:e}, want {want:e}"
            );
        }
    }
}
