//! One ray from the mean: where it is inside the tube, and how much of the
//! radial Gaussian law lies there.
//!
//! In standardised coordinates a ray is `r u`, `r ≥ 0`, `|u| = 1`. Its
//! intersection with a ball or a finite cylinder is an interval of `r` in
//! closed form (a quadratic, solved without cancellation); the union over
//! the primitives is kept as sorted disjoint intervals ([`Intervals`]).
//! Along the ray the radius `|Y|` has the chi law with `n` degrees of
//! freedom, independent of the direction, so the ray's share is
//! `P(|Y| ∈ union)`:
//! * `n = 2`: `P(a ≤ |Y| ≤ b) = e^{−a²/2} − e^{−b²/2}`, evaluated as
//!   `e^{−a²/2}·(−expm1(−(b−a)(b+a)/2))`;
//! * `n = 3`: `S(a) − S(b)` with `S(x) = erfc(x/√2) + √(2/π) x e^{−x²/2}`
//!   (or `C(b) − C(a)` with the lower tail `C = 1 − S` from its series
//!   below 1.5).
//!
//! The inside and the outside shares are both summed from differences of
//! one tail, so each keeps its relative accuracy when it is the small one.

use super::geometry::{Ball, Cylinder, dot};

/// The union of intervals `[lo, hi] ⊂ [0, ∞)` along one ray, sorted and
/// disjoint.
#[derive(Debug, Clone, Default)]
pub(crate) struct Intervals {
    spans: Vec<(f64, f64)>,
}

impl Intervals {
    /// Empties the union (keeping the allocation).
    #[inline]
    pub fn clear(&mut self) {
        self.spans.clear();
    }

    /// The disjoint intervals, by increasing `lo`.
    #[inline]
    pub fn spans(&self) -> &[(f64, f64)] {
        &self.spans
    }

    /// Adds `[lo, hi]` (`lo < hi`), merging what it overlaps or touches.
    #[inline]
    pub fn insert(&mut self, lo: f64, hi: f64) {
        let spans = &mut self.spans;
        let n = spans.len();
        let mut i = 0;
        while i < n && spans[i].1 < lo {
            i += 1;
        }
        if i == n || spans[i].0 > hi {
            spans.insert(i, (lo, hi));
            return;
        }
        let mut j = i;
        let mut top = hi;
        while j < n && spans[j].0 <= top {
            top = top.max(spans[j].1);
            j += 1;
        }
        spans[i] = (spans[i].0.min(lo), top);
        spans.drain(i + 1..j);
    }
}

/// The interval of ray `u` inside item `id` of `tube`: its balls are
/// numbered first, then its cylinders (the ids of the candidate lists).
pub(crate) fn item_interval<const D: usize>(
    tube: &super::geometry::Tube<D>,
    id: usize,
    u: &[f64; D],
) -> Option<(f64, f64)> {
    let balls = tube.balls.len();
    if id < balls {
        ball_interval(&tube.balls[id], u)
    } else {
        cylinder_interval(&tube.cylinders[id - balls], u)
    }
}

/// The interval of `r ≥ 0` with `r u` in `ball` (radius² `r2`), if any.
#[inline]
pub(crate) fn ball_interval<const D: usize>(ball: &Ball<D>, u: &[f64; D]) -> Option<(f64, f64)> {
    let b = dot(&ball.centre, u);
    // |r u − c|² ≤ R²  ⇔  r² − 2br + (|c|² − R²) ≤ 0.
    let disc = b * b - ball.excess;
    if disc <= 0.0 {
        return None;
    }
    let far = b + disc.sqrt();
    if far <= 0.0 {
        return None;
    }
    let near = if ball.excess <= 0.0 {
        0.0
    } else {
        ball.excess / far
    };
    Some((near, far))
}

/// The interval of `r ≥ 0` with `r u` in the finite `cylinder`, if any.
#[inline]
pub(crate) fn cylinder_interval<const D: usize>(
    cylinder: &Cylinder<D>,
    u: &[f64; D],
) -> Option<(f64, f64)> {
    let along = dot(u, &cylinder.direction);
    // Slab 0 ≤ r·along − a·d ≤ L.
    let (mut lo, mut hi) = if along > 0.0 {
        (
            cylinder.axial_start / along,
            (cylinder.axial_start + cylinder.length) / along,
        )
    } else if along < 0.0 {
        (
            (cylinder.axial_start + cylinder.length) / along,
            cylinder.axial_start / along,
        )
    } else if cylinder.axial_start <= 0.0 && -cylinder.axial_start <= cylinder.length {
        (0.0, f64::INFINITY)
    } else {
        return None;
    };
    lo = lo.max(0.0);
    if hi <= lo {
        return None;
    }
    // Lateral: |r u⊥ − foot|² ≤ R², u⊥ = u − (u·d) d: A r² − 2 B r + C ≤ 0.
    let a = (1.0 - along) * (1.0 + along);
    let b = dot(u, &cylinder.foot);
    let c = cylinder.excess;
    if a <= 1e-300 {
        if c > 0.0 {
            return None;
        }
    } else {
        let disc = b * b - a * c;
        if disc < 0.0 {
            return None;
        }
        let q = b + disc.sqrt().copysign(b);
        let (r1, r2) = if q == 0.0 {
            (0.0, 0.0)
        } else {
            let x = q / a;
            let y = c / q;
            if x < y { (x, y) } else { (y, x) }
        };
        lo = lo.max(r1);
        hi = hi.min(r2);
    }
    if hi > lo { Some((lo, hi)) } else { None }
}

/// `(P(|Y| ∈ U), P(|Y| ∉ U))` for `Y ~ N(0, I_2)` and the union `U`.
pub(crate) fn radial_mass_2d(spans: &[(f64, f64)]) -> (f64, f64) {
    #[inline]
    fn between(a: f64, b: f64) -> f64 {
        // e^{−a²/2} − e^{−b²/2}, b ≥ a ≥ 0.
        (-0.5 * a * a).exp() * -(-0.5 * (b - a) * (b + a)).exp_m1()
    }
    let Some(&(first, _)) = spans.first() else {
        return (0.0, 1.0);
    };
    let mut inside = 0.0;
    let mut outside = -(-0.5 * first * first).exp_m1();
    let mut previous_hi = f64::NAN;
    for (index, &(lo, hi)) in spans.iter().enumerate() {
        if index > 0 {
            outside += between(previous_hi, lo);
        }
        inside += between(lo, hi);
        previous_hi = hi;
    }
    outside += (-0.5 * previous_hi * previous_hi).exp();
    (inside, outside)
}

/// Above this radius the 3-D masses are differences of the upper tail `S`.
const CHI3_SPLIT: f64 = 1.5;

/// `S(x) = P(χ₃ > x) = erfc(x/√2) + √(2/π) x e^{−x²/2}`.
#[inline]
pub(crate) fn chi3_upper(x: f64) -> f64 {
    const SQRT_2_OVER_PI: f64 = 0.797_884_560_802_865_4;
    libm::erfc(x * std::f64::consts::FRAC_1_SQRT_2) + SQRT_2_OVER_PI * x * (-0.5 * x * x).exp()
}

/// `C(x) = P(χ₃ ≤ x)`: the series of the regularized lower incomplete gamma
/// `P(3/2, x²/2)` below [`CHI3_SPLIT`] (no cancellation near 0), `1 − S(x)`
/// above.
#[inline]
pub(crate) fn chi3_lower(x: f64) -> f64 {
    if x >= CHI3_SPLIT {
        return 1.0 - chi3_upper(x);
    }
    // P(a, y) = y^a e^{−y} Σ_k y^k / Γ(a + k + 1), a = 3/2, y = x²/2 ≤ 1.125.
    const INV_GAMMA_5_2: f64 = 0.752_252_778_063_675_1; // 1/Γ(5/2) = 4/(3√π)
    let y = 0.5 * x * x;
    let mut term = INV_GAMMA_5_2;
    let mut sum = term;
    let mut k = 1.0;
    while term > 1e-17 * sum {
        term *= y / (1.5 + k);
        sum += term;
        k += 1.0;
    }
    y * y.sqrt() * (-y).exp() * sum
}

/// `P(a ≤ χ₃ ≤ b)`, `0 ≤ a ≤ b`, from the tail that is small at `a`.
#[inline]
fn chi3_between(a: f64, b: f64) -> f64 {
    if a >= CHI3_SPLIT {
        chi3_upper(a) - chi3_upper(b)
    } else {
        chi3_lower(b) - chi3_lower(a)
    }
}

/// `(P(|Y| ∈ U), P(|Y| ∉ U))` for `Y ~ N(0, I_3)` and the union `U`.
pub(crate) fn radial_mass_3d(spans: &[(f64, f64)]) -> (f64, f64) {
    let Some(&(first, _)) = spans.first() else {
        return (0.0, 1.0);
    };
    let mut inside = 0.0;
    let mut outside = if first > 0.0 { chi3_lower(first) } else { 0.0 };
    let mut previous_hi = f64::NAN;
    for (index, &(lo, hi)) in spans.iter().enumerate() {
        if index > 0 {
            outside += chi3_between(previous_hi, lo);
        }
        inside += chi3_between(lo, hi);
        previous_hi = hi;
    }
    outside += chi3_upper(previous_hi);
    (inside, outside)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::risk::geometry::Tube;

    #[test]
    fn union_merges() {
        let mut u = Intervals::default();
        u.insert(5.0, 6.0);
        u.insert(1.0, 2.0);
        u.insert(3.0, 4.0);
        u.insert(1.5, 3.5);
        assert_eq!(u.spans(), &[(1.0, 4.0), (5.0, 6.0)]);
        u.insert(0.0, 10.0);
        assert_eq!(u.spans(), &[(0.0, 10.0)]);
    }

    #[test]
    fn chi3_tails_meet() {
        for x in [0.0, 1e-3, 0.3, 1.0, 1.4999, 1.5, 2.0, 5.0] {
            let total = chi3_lower(x) + chi3_upper(x);
            assert!((total - 1.0).abs() < 1e-15, "x = {x}: {total}");
        }
        // C(x) ≈ √(2/π) x³/3 for small x.
        let x = 1e-4;
        let expected = 0.797_884_560_802_865_4 * x * x * x / 3.0;
        assert!((chi3_lower(x) / expected - 1.0).abs() < 1e-8);
    }

    #[test]
    fn masses_sum_to_one() {
        let spans = [(0.5, 1.0), (1.2, 3.0), (3.5, 3.6)];
        let (a, b) = radial_mass_2d(&spans);
        assert!((a + b - 1.0).abs() < 1e-15);
        let (a, b) = radial_mass_3d(&spans);
        assert!((a + b - 1.0).abs() < 1e-15);
    }

    #[test]
    fn ray_hits_capsule_parts() {
        let tube = Tube::new(&[[2.0, -1.0, 0.0], [2.0, 1.0, 0.0]], 0.5, 1.0, 0.0);
        let u = [1.0, 0.0, 0.0];
        let (lo, hi) = cylinder_interval(&tube.cylinders[0], &u).expect("hits the side");
        assert!((lo - 1.5).abs() < 1e-15 && (hi - 2.5).abs() < 1e-15);
        assert!(ball_interval(&tube.balls[0], &u).is_none());
        let v = [2.0 / 5f64.sqrt(), -1.0 / 5f64.sqrt(), 0.0];
        let (lo, hi) = ball_interval(&tube.balls[0], &v).expect("through the centre");
        assert!((lo - (5f64.sqrt() - 0.5)).abs() < 1e-14);
        assert!((hi - (5f64.sqrt() + 0.5)).abs() < 1e-14);
    }
}
