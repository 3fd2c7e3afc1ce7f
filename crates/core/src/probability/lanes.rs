//! `exp` and `sin_cos` on lanes of `f64`, branch-free so that the compiler
//! vectorises them, for the 3-D contour rule's node batches
//! (`covariance_contour`), where the library calls were a quarter of the
//! time and, being opaque, kept consecutive nodes from overlapping.
//!
//! Rule: every lane is computed by the same IEEE operations (no fused
//! multiply–add, no lane-dependent path except the documented fallback), so
//! a result does not depend on the lane it was computed in or on the
//! vector width the compiler chose.
//!
//! Accuracy (checked against the standard library in the tests below on
//! 10⁶ arguments each): `exp` within 2 ulp on `[−708, 709]`, 0 below −708
//! (where the contour rule's nodes are negligible by 300 orders of
//! magnitude), the standard library above 709; `sin_cos` within 2 ulp of the
//! standard library for `|x| < 2¹⁹·π/2` (Cody–Waite reduction with a
//! three-part π/2, fdlibm's kernels), the standard library beyond.

/// Round to nearest by the `1.5·2⁵²` shift (exact for `|x| < 2⁵¹`).
const SHIFT: f64 = 6_755_399_441_055_744.0;

/// `e^x` in every lane (module doc: accuracy and limits).
#[inline]
pub(crate) fn exp<const L: usize>(x: [f64; L]) -> [f64; L] {
    const LOG2_E: f64 = std::f64::consts::LOG2_E;
    // fdlibm's split of ln 2 (0x3fe62e42fee00000, 0x3dea39ef35793c76):
    // `k·LN2_HI` is exact for |k| < 2¹¹.
    const LN2_HI: f64 = 0.6931471803691238;
    const LN2_LO: f64 = 1.9082149292705877e-10;
    let mut out = [0.0; L];
    let mut large = false;
    for l in 0..L {
        let v = x[l];
        let shifted = v * LOG2_E + SHIFT;
        let k = shifted - SHIFT;
        let r = (v - k * LN2_HI) - k * LN2_LO;
        // e^r, |r| ≤ ln2/2: Taylor to degree 13 (truncation 4e-18).
        let mut p = 1.0 / 6_227_020_800.0;
        p = p * r + 1.0 / 479_001_600.0;
        p = p * r + 1.0 / 39_916_800.0;
        p = p * r + 1.0 / 3_628_800.0;
        p = p * r + 1.0 / 362_880.0;
        p = p * r + 1.0 / 40_320.0;
        p = p * r + 1.0 / 5_040.0;
        p = p * r + 1.0 / 720.0;
        p = p * r + 1.0 / 120.0;
        p = p * r + 1.0 / 24.0;
        p = p * r + 1.0 / 6.0;
        p = p * r + 0.5;
        p = p * r + 1.0;
        p = p * r + 1.0;
        // 2^k from the shifted value's low bits (k in [−1022, 1023] here).
        let scale = f64::from_bits(shifted.to_bits().wrapping_add(1023) << 52);
        let value = p * scale;
        large |= v > 709.0;
        out[l] = if v < -708.0 { 0.0 } else { value };
    }
    if large {
        for l in 0..L {
            if x[l] > 709.0 {
                out[l] = x[l].exp();
            }
        }
    }
    out
}

/// Largest `|x|` reduced by the three-part π/2 (`|k| < 2¹⁹`).
const REDUCTION_LIMIT: f64 = 823_550.0;

/// Whether `sin_cos` leaves `x` to the standard library (beyond the
/// reduction's reach, or NaN).
#[inline]
fn beyond_reduction(x: f64) -> bool {
    x.abs() >= REDUCTION_LIMIT || x.is_nan()
}

/// `(sin x, cos x)` in every lane (module doc: accuracy and limits).
#[inline]
pub(crate) fn sin_cos<const L: usize>(x: [f64; L]) -> ([f64; L], [f64; L]) {
    const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;
    // fdlibm's 33-bit parts of π/2 (pio2_1, pio2_2, pio2_3): k·P1 and k·P2
    // are exact for |k| < 2²⁰.
    const P1: f64 = 1.5707963267341256;
    const P2: f64 = 6.077100506303966e-11;
    const P3: f64 = 2.0222662487111665e-21;
    // fdlibm's __kernel_sin and __kernel_cos coefficients.
    const S1: f64 = -0.16666666666666632;
    const S2: f64 = 0.00833333333332249;
    const S3: f64 = -0.0001984126982985795;
    const S4: f64 = 2.7557313707070068e-06;
    const S5: f64 = -2.5050760253406863e-08;
    const S6: f64 = 1.58969099521155e-10;
    const C1: f64 = 0.0416666666666666;
    const C2: f64 = -0.001388888888887411;
    const C3: f64 = 2.480158728947673e-05;
    const C4: f64 = -2.7557314351390663e-07;
    const C5: f64 = 2.087572321298175e-09;
    const C6: f64 = -1.1359647557788195e-11;
    let mut sin = [0.0; L];
    let mut cos = [0.0; L];
    let mut large = false;
    for l in 0..L {
        let v = x[l];
        large |= beyond_reduction(v);
        let shifted = v * TWO_OVER_PI + SHIFT;
        let k = shifted - SHIFT;
        let quadrant = shifted.to_bits() & 3;
        let r = ((v - k * P1) - k * P2) - k * P3;
        let z = r * r;
        let s = r + r * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
        let h = 0.5 * z;
        let w = 1.0 - h;
        // fdlibm: cos r = w + (((1 − w) − h) + z²·poly), the rounding of
        // 1 − h recovered.
        let c = w
            + (((1.0 - w) - h) + z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6))))));
        // Quadrant q: (sin, cos) = (s, c), (c, −s), (−s, −c), (−c, s).
        let (a, b) = if quadrant & 1 == 1 { (c, s) } else { (s, c) };
        sin[l] = f64::from_bits(a.to_bits() ^ (((quadrant >> 1) & 1) << 63));
        cos[l] = f64::from_bits(b.to_bits() ^ ((((quadrant + 1) >> 1) & 1) << 63));
    }
    if large {
        for l in 0..L {
            if beyond_reduction(x[l]) {
                (sin[l], cos[l]) = x[l].sin_cos();
            }
        }
    }
    (sin, cos)
}

#[cfg(test)]
mod tests {
    use rand::{RngExt, SeedableRng, rngs::StdRng};

    /// Distance in units in the last place (both finite, same sign or 0).
    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        let spacing = f64::EPSILON * a.abs().max(b.abs()).max(f64::MIN_POSITIVE);
        (a - b).abs() / spacing
    }

    // Guards the lane `exp` against the standard library: within 2 ulp on
    // 10⁶ arguments uniform in [−708, 709] and in [−1, 1]; 0 below −708,
    // the standard library above 709 (∞ beyond 709.79), and the same in
    // every lane.
    #[test]
    fn exp_agrees_with_the_standard_library() {
        let mut rng = StdRng::seed_from_u64(11);
        let mut worst = 0.0f64;
        for i in 0..250_000 {
            let x: [f64; 4] = std::array::from_fn(|_| {
                if i % 2 == 0 {
                    rng.random_range(-708.0..709.0)
                } else {
                    rng.random_range(-1.0..1.0)
                }
            });
            let got = super::exp(x);
            for l in 0..4 {
                worst = worst.max(ulps(got[l], x[l].exp()));
                assert_eq!(
                    got[l].to_bits(),
                    super::exp([x[l]])[0].to_bits(),
                    "lane {l}"
                );
            }
        }
        assert!(worst <= 2.0, "worst {worst} ulp");
        assert_eq!(
            super::exp([-708.5, -1e300, 709.5, 1e300]),
            [0.0, 0.0, 709.5f64.exp(), f64::INFINITY]
        );
        assert_eq!(super::exp([0.0])[0], 1.0);
        assert!(super::exp([f64::NAN])[0].is_nan());
    }

    // Guards the lane `sin_cos` against the standard library: within 2 ulp
    // of |sin|, |cos| where they exceed 1e-3 and within 2e-16 absolute
    // elsewhere (near a zero an ulp of the result is no measure of the
    // reduction), on 10⁶ arguments in (0, π), |x| < 1000 and up to the
    // reduction limit; beyond it the standard library itself.
    #[test]
    fn sin_cos_agrees_with_the_standard_library() {
        let mut rng = StdRng::seed_from_u64(12);
        let mut worst = [0.0f64; 2];
        for i in 0..250_000 {
            let x: [f64; 4] = std::array::from_fn(|_| match i % 3 {
                0 => rng.random_range(0.0..std::f64::consts::PI),
                1 => rng.random_range(-1000.0..1000.0),
                _ => rng.random_range(-8e5..8e5),
            });
            let (s, c) = super::sin_cos(x);
            for l in 0..4 {
                let (ws, wc) = x[l].sin_cos();
                for (k, (got, want)) in [(s[l], ws), (c[l], wc)].into_iter().enumerate() {
                    let error = if want.abs() > 1e-3 {
                        ulps(got, want)
                    } else {
                        (got - want).abs() / 2e-16 * 2.0
                    };
                    worst[k] = worst[k].max(error);
                }
            }
        }
        assert!(
            worst[0] <= 2.0 && worst[1] <= 2.0,
            "worst sin {} cos {}",
            worst[0],
            worst[1]
        );
        let (s, c) = super::sin_cos([f64::NAN]);
        assert!(s[0].is_nan() && c[0].is_nan());
        let big = [1e6, -3e7, 1e300, 0.5];
        let (s, c) = super::sin_cos(big);
        for l in 0..4 {
            let (ws, wc) = big[l].sin_cos();
            assert!(ulps(s[l], ws) <= 2.0 && ulps(c[l], wc) <= 2.0, "{}", big[l]);
        }
    }
}
