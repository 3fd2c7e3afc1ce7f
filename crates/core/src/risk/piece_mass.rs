//! Gaussian masses of the Voronoi pieces ([`super::pieces`]) for
//! `Y ~ N(0, I)`, each a smooth integral of low dimension done by adaptive
//! Gauss–Kronrod ([`super::smooth`]):
//!
//! * **cylinder piece**, axis `a + z d`, cross-section offset `y ⟂ d`,
//!   `|y| ≤ R`, axial range `[z_lo(y), z_hi(y)]` (piecewise linear in `y`):
//!   with `Y − a = z d + y` the two parts are independent, so
//!   `mass = ∫_{|y|≤R} φ_{n−1}(y − w⊥) [Φ(z_hi − w_z) − Φ(z_lo − w_z)] dy`,
//!   `w = −a`: one dimension in 2-D; polar coordinates on the disc in 3-D,
//!   split where `z_lo`, `z_hi` change slope (lines through the centre);
//! * **wedge** of the ball at `c`: in polar (2-D) or cylindrical (3-D, axis
//!   along the wedge's edge) coordinates about `c`, the radial integral of
//!   the Gaussian along a ray from `c`, `∫₀^ρ r e^{−(r+t)²/2} dr`, is closed
//!   form; the angle (and in 3-D the axial coordinate, `w = R sin η` so
//!   that the radial limit `R cos η` is smooth) are integrated numerically.
//!
//! Integration ranges are clipped to 40 standard deviations around the
//! mean's projection and cut into panels of a few standard deviations, so
//! a narrow Gaussian bump on a wide piece is never stepped over.

use super::geometry::{add_scaled, dot, norm, scale};
use super::pieces::{Piece, Wedge};
use super::smooth::{Goal, Rule, Value, cuts, integrate};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_8, TAU};

const FRAC_1_SQRT_2: f64 = std::f64::consts::FRAC_1_SQRT_2;
/// √(2π).
const SQRT_TAU: f64 = 2.506_628_274_631_000_7;
/// √(π/2).
const SQRT_HALF_PI: f64 = 1.253_314_137_315_500_3;
/// Half-width of the window kept around the mean (standard deviations).
const WINDOW: f64 = 40.0;

/// `Φ(b) − Φ(a)`, `a ≤ b`, from the tail that keeps its relative accuracy.
#[inline]
pub(crate) fn normal_between(a: f64, b: f64) -> f64 {
    if b <= a {
        return 0.0;
    }
    if a >= 0.0 {
        0.5 * (libm::erfc(a * FRAC_1_SQRT_2) - libm::erfc(b * FRAC_1_SQRT_2))
    } else if b <= 0.0 {
        0.5 * (libm::erfc(-b * FRAC_1_SQRT_2) - libm::erfc(-a * FRAC_1_SQRT_2))
    } else {
        1.0 - 0.5 * (libm::erfc(b * FRAC_1_SQRT_2) + libm::erfc(-a * FRAC_1_SQRT_2))
    }
}

/// `e^{−q²/2} ∫₀^ρ r e^{−(r+t)²/2} dr`: the Gaussian `e^{−|x|²/2}` along a
/// ray `x = c + r e` with `t = c·e` and `q² = |c|² − t²` (passed exactly).
#[inline]
pub(crate) fn weighted_ray(q2: f64, t: f64, rho: f64) -> f64 {
    if rho <= 0.0 {
        return 0.0;
    }
    if t >= 0.0 {
        // e^{−(q²+t²)/2} [(1 − E) − t√(π/2)(erfcx(t/√2) − E erfcx((ρ+t)/√2))],
        // E = e^{−ρ(ρ+2t)/2}.
        let e = (-0.5 * rho * (rho + 2.0 * t)).exp();
        let bracket = -(-0.5 * rho * (rho + 2.0 * t)).exp_m1()
            - t * SQRT_HALF_PI
                * (crate::probability::special::erfcx(t * FRAC_1_SQRT_2)
                    - e * crate::probability::special::erfcx((rho + t) * FRAC_1_SQRT_2));
        (-0.5 * (q2 + t * t)).exp() * bracket.max(0.0)
    } else {
        let direct = (-0.5 * t * t).exp()
            - (-0.5 * (rho + t) * (rho + t)).exp()
            - t * SQRT_TAU * normal_between(t, rho + t);
        (-0.5 * q2).exp() * direct.max(0.0)
    }
}

/// Accuracy asked of one piece: relative, plus an absolute floor.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Accuracy {
    /// Relative tolerance.
    pub relative: f64,
    /// Absolute floor.
    pub floor: f64,
}

impl Accuracy {
    fn goal(&self) -> Goal {
        Goal {
            relative: self.relative,
            floor: self.floor,
            max_panels: 400,
            narrow: 0.0,
        }
    }

    /// The goal for an angle, whose narrow panels (between close kinks)
    /// are nearly linear and get the 7-point rule.
    #[cfg(test)]
    fn angular_goal(&self) -> Goal {
        Goal {
            narrow: 0.1,
            ..self.goal()
        }
    }

    /// The accuracy for an inner integral under an outer range `width`.
    fn inner(&self, width: f64) -> Accuracy {
        Accuracy {
            relative: 0.1 * self.relative,
            floor: 0.1 * self.floor / width.max(1e-300),
        }
    }
}

/// An upper bound on a piece's mass: it lies in the slab `0 ≤ z ≤ L` times
/// the disc `|y| ≤ R`, which are independent, so `mass ≤ [Φ(L − w_z) −
/// Φ(−w_z)]·F_{n−1}(|w⊥|; R, 1)`.
pub(crate) fn piece_bound<const D: usize>(piece: &Piece<D>, r: f64) -> f64 {
    let w = scale(-1.0, &piece.start);
    let wz = dot(&w, &piece.direction);
    let perp = norm(&add_scaled(&w, -wz, &piece.direction));
    let slab = normal_between(-wz, piece.length - wz);
    let disc = crate::probability::collision_probability((D - 1) as u32, perp, r, 1.0)
        .map_or(1.0, |c| c.probability);
    slab * disc
}

/// An upper bound on a wedge's mass: its ball's, `F_n(|c|; R, 1)`.
pub(crate) fn wedge_bound<const D: usize>(wedge: &Wedge<D>, r: f64) -> f64 {
    crate::probability::collision_probability(D as u32, norm(&wedge.centre), r, 1.0)
        .map_or(1.0, |c| c.probability)
}

/// Mass of a 2-D cylinder piece of radius `r`.
pub(crate) fn piece_2d(piece: &Piece<2>, r: f64, accuracy: Accuracy) -> Value {
    let d = piece.direction;
    let n = [-d[1], d[0]];
    let w = scale(-1.0, &piece.start);
    let wz = dot(&w, &d);
    let wy = dot(&w, &n);
    let ss = dot(&piece.start_tilt, &n);
    let se = dot(&piece.end_tilt, &n);
    let l = piece.length;
    let lo = (-r).max(wy - WINDOW);
    let hi = r.min(wy + WINDOW);
    if lo >= hi {
        return Value {
            value: 0.0,
            error: 0.0,
            converged: true,
        };
    }
    let mut f = |y: f64| {
        let z_lo = (-y * ss).max(0.0);
        let z_hi = (l - y * se).min(l);
        let g = (-0.5 * (y - wy) * (y - wy)).exp() / SQRT_TAU;
        (g * normal_between(z_lo - wz, z_hi - wz), 0.0)
    };
    integrate(
        &mut f,
        &cuts(lo, hi, &[0.0], 4.0),
        Rule::Fifteen,
        accuracy.goal(),
    )
}

/// Mass of a 2-D wedge of radius `r`.
pub(crate) fn wedge_2d(wedge: &Wedge<2>, r: f64, accuracy: Accuracy) -> Value {
    let angle = |v: &[f64; 2]| v[1].atan2(v[0]);
    // Directions e with e·n ≥ 0: [θ_n − π/2, θ_n + π/2].
    let first = angle(&wedge.first);
    let (mut lo, mut hi) = (first - FRAC_PI_2, first + FRAC_PI_2);
    if let Some(second) = &wedge.second {
        let mut s = angle(second);
        s += TAU * ((first - s) / TAU).round();
        lo = lo.max(s - FRAC_PI_2);
        hi = hi.min(s + FRAC_PI_2);
    }
    let c = wedge.centre;
    let c_norm = norm(&c);
    let mut breaks = Vec::new();
    let mut width = FRAC_PI_8;
    if c_norm > 1.0 {
        // The mass comes from directions towards the mean, within an
        // angle ~1/|c| of it when the centre is far.
        let toward = angle(&scale(-1.0, &c));
        let toward = toward + TAU * ((0.5 * (lo + hi) - toward) / TAU).round();
        breaks.push(toward);
        width = width.min(2.0 / c_norm);
        if c_norm > WINDOW {
            let half = (WINDOW / c_norm).asin() * 1.1;
            lo = lo.max(toward - half);
            hi = hi.min(toward + half);
        }
    }
    if lo >= hi {
        return Value {
            value: 0.0,
            error: 0.0,
            converged: true,
        };
    }
    let mut f = |zeta: f64| {
        let (s, co) = zeta.sin_cos();
        let t = c[0] * co + c[1] * s;
        let q = -c[0] * s + c[1] * co;
        (weighted_ray(q * q, t, r) / TAU, 0.0)
    };
    let rule = if hi - lo < 0.5 {
        Rule::Seven
    } else {
        Rule::Fifteen
    };
    integrate(&mut f, &cuts(lo, hi, &breaks, width), rule, accuracy.goal())
}

/// An orthonormal pair spanning the plane normal to the unit `d`.
fn plane_basis(d: &[f64; 3]) -> ([f64; 3], [f64; 3]) {
    let smallest = (0..3)
        .min_by(|&i, &j| d[i].abs().total_cmp(&d[j].abs()))
        .unwrap_or(0);
    let mut helper = [0.0; 3];
    helper[smallest] = 1.0;
    let e1 = add_scaled(&helper, -dot(&helper, d), d);
    let e1 = scale(1.0 / norm(&e1), &e1);
    let e2 = [
        d[1] * e1[2] - d[2] * e1[1],
        d[2] * e1[0] - d[0] * e1[2],
        d[0] * e1[1] - d[1] * e1[0],
    ];
    (e1, e2)
}

/// Mass of a 3-D cylinder piece of radius `r`.
///
/// `mass = ∫_disc φ₂(y − w⊥) [Φ(z_hi(y) − w_z) − Φ(z_lo(y) − w_z)] dy`
/// splits into one integral per end plane, and each end's `z(y)` depends
/// on `y` only through `u = y·σ̂` (`z_lo = max(0, −|σ_s| u)`, `z_hi = L −
/// |σ_e| max(0, u)`). In the basis `(σ̂, v̂)` of the disc the Gaussian
/// factorises, `φ(u − w_u) φ(v − w_v)`, and the `v`-integral over the chord
/// `|v| ≤ √(R² − u²)` is `Φ(h − w_v) − Φ(−h − w_v)`: each end is a 1-D
/// integral in `u = R sin α` (smooth chord), split at the kink `u = 0`.
/// Both ends use the tail of `Φ` that is small on the axis, and their
/// tolerance is tightened by the ratio of that tail to the difference.
pub(crate) fn piece_3d(piece: &Piece<3>, r: f64, accuracy: Accuracy) -> Value {
    let d = piece.direction;
    let w = scale(-1.0, &piece.start);
    let wz = dot(&w, &d);
    let w_perp = add_scaled(&w, -wz, &d);
    let l = piece.length;
    // Φ̄ differences when the mean is before the middle, Φ ones after.
    let upper = wz < 0.5 * l;
    let tail = |x: f64| {
        if upper {
            0.5 * libm::erfc(x * FRAC_1_SQRT_2)
        } else {
            0.5 * libm::erfc(-x * FRAC_1_SQRT_2)
        }
    };
    let (near, far) = (tail(-wz), tail(l - wz));
    let difference = normal_between(-wz, l - wz);
    if difference <= 0.0 {
        return Value {
            value: 0.0,
            error: 0.0,
            converged: true,
        };
    }
    let ratio = (near.max(far) / difference).clamp(1.0, 1e6);
    let end_accuracy = Accuracy {
        relative: accuracy.relative / (2.0 * ratio),
        floor: 0.5 * accuracy.floor,
    };
    // z at the start: max(0, −|σ_s| u); at the end: L − |σ_e| max(0, u).
    let start = end_integral(
        &piece.start_tilt,
        &d,
        &w_perp,
        r,
        |u, slope| tail((-slope * u).max(0.0) - wz),
        end_accuracy,
    );
    let end = end_integral(
        &piece.end_tilt,
        &d,
        &w_perp,
        r,
        |u, slope| tail(l - slope * u.max(0.0) - wz),
        end_accuracy,
    );
    let (value, error) = if upper {
        (start.value - end.value, start.error + end.error)
    } else {
        (end.value - start.value, start.error + end.error)
    };
    Value {
        value: value.max(0.0),
        error,
        converged: start.converged && end.converged,
    }
}

/// `∫_disc φ₂(y − w⊥) T(y·σ̂, |σ|) dy` for a tilt `σ ⟂ d` (any `σ̂` when it
/// is zero): the 1-D integral of [`piece_3d`].
fn end_integral(
    tilt: &[f64; 3],
    d: &[f64; 3],
    w_perp: &[f64; 3],
    r: f64,
    t: impl Fn(f64, f64) -> f64,
    accuracy: Accuracy,
) -> Value {
    // The tilt is normal to d up to rounding; a rounding-sized one is zero
    // (it moves z by 1e-14 R at most).
    let tilt = add_scaled(tilt, -dot(tilt, d), d);
    let size = norm(&tilt);
    let (slope, eu) = if size > 1e-14 {
        (size, scale(1.0 / size, &tilt))
    } else {
        (0.0, plane_basis(d).0)
    };
    let ev = [
        d[1] * eu[2] - d[2] * eu[1],
        d[2] * eu[0] - d[0] * eu[2],
        d[0] * eu[1] - d[1] * eu[0],
    ];
    let (wu, wv) = (dot(w_perp, &eu), dot(w_perp, &ev));
    let u_lo = (-r).max(wu - WINDOW);
    let u_hi = r.min(wu + WINDOW);
    if u_lo >= u_hi {
        return Value {
            value: 0.0,
            error: 0.0,
            converged: true,
        };
    }
    let alpha = |u: f64| (u / r).clamp(-1.0, 1.0).asin();
    // Breaks: the kink u = 0 and, on wide discs, every 3 standard
    // deviations around the bump u = w_u.
    let mut breaks = vec![0.0];
    let mut k = -13.0;
    while k <= 13.0 {
        let u = wu + 3.0 * k;
        if u > u_lo && u < u_hi {
            breaks.push(alpha(u));
        }
        k += 1.0;
    }
    let mut f = |angle: f64| {
        let (sn, cs) = angle.sin_cos();
        let u = r * sn;
        let h = r * cs;
        let chord = normal_between(-h - wv, h - wv);
        let weight = r * cs * (-0.5 * (u - wu) * (u - wu)).exp() / SQRT_TAU;
        (weight * chord * t(u, slope), 0.0)
    };
    integrate(
        &mut f,
        &cuts(alpha(u_lo), alpha(u_hi), &breaks, FRAC_PI_2),
        Rule::Fifteen,
        accuracy.goal(),
    )
}

/// Mass of a 3-D cylinder piece of radius `r` (polar; reference).
#[cfg(test)]
pub(crate) fn piece_3d_polar(piece: &Piece<3>, r: f64, accuracy: Accuracy) -> Value {
    use std::f64::consts::PI;
    let d = piece.direction;
    let (e1, e2) = plane_basis(&d);
    let w = scale(-1.0, &piece.start);
    let wz = dot(&w, &d);
    let (w1, w2) = (dot(&w, &e1), dot(&w, &e2));
    let w_perp = w1.hypot(w2);
    let (s1, s2) = (dot(&piece.start_tilt, &e1), dot(&piece.start_tilt, &e2));
    let (t1, t2) = (dot(&piece.end_tilt, &e1), dot(&piece.end_tilt, &e2));
    let l = piece.length;
    let rho_lo = (w_perp - WINDOW).max(0.0);
    let rho_hi = r.min(w_perp + WINDOW);
    if rho_lo >= rho_hi {
        return Value {
            value: 0.0,
            error: 0.0,
            converged: true,
        };
    }
    // Where z_lo or z_hi changes slope: e(ψ) normal to a tilt.
    let mut breaks = Vec::new();
    for (x, y) in [(s1, s2), (t1, t2)] {
        if x != 0.0 || y != 0.0 {
            let a = y.atan2(x);
            breaks.extend([a - FRAC_PI_2, a + FRAC_PI_2]);
        }
    }
    let toward = w2.atan2(w1);
    let mut lo = toward - PI;
    let mut hi = toward + PI;
    let mut width = PI;
    let spread = r * w_perp;
    if spread > 1.0 {
        breaks.push(toward);
        width = width.min(8.0 / spread.sqrt());
        if spread > 400.0 {
            let half = 2.0 * (20.0 / spread.sqrt()).asin() * 1.1;
            lo = toward - half;
            hi = toward + half;
        }
    }
    let breaks: Vec<f64> = breaks
        .iter()
        .map(|&b| b + TAU * ((toward - b) / TAU).round())
        .collect();
    let outer_width = hi - lo;
    let inner_accuracy = accuracy.inner(outer_width);
    let rho_cuts = cuts(rho_lo, rho_hi, &[], 4.0);
    let mut f = |psi: f64| {
        let (sn, cs) = psi.sin_cos();
        let along = w1 * cs + w2 * sn;
        let across = -w1 * sn + w2 * cs;
        let slope_lo = s1 * cs + s2 * sn;
        let slope_hi = t1 * cs + t2 * sn;
        let prefactor = (-0.5 * across * across).exp() / TAU;
        let mut g = |rho: f64| {
            let z_lo = (-rho * slope_lo).max(0.0);
            let z_hi = (l - rho * slope_hi).min(l);
            let radial = (-0.5 * (rho - along) * (rho - along)).exp();
            (rho * radial * normal_between(z_lo - wz, z_hi - wz), 0.0)
        };
        let inner = integrate(&mut g, &rho_cuts, Rule::Fifteen, inner_accuracy.goal());
        (prefactor * inner.value, prefactor * inner.error)
    };
    integrate(
        &mut f,
        &cuts(lo, hi, &breaks, width),
        Rule::Fifteen,
        accuracy.angular_goal(),
    )
}

/// Mass of a 3-D wedge of radius `r`.
pub(crate) fn wedge_3d(wedge: &Wedge<3>, r: f64, accuracy: Accuracy) -> Value {
    let n1 = wedge.first;
    let axis = match &wedge.second {
        Some(n2) => {
            let cross = [
                n1[1] * n2[2] - n1[2] * n2[1],
                n1[2] * n2[0] - n1[0] * n2[2],
                n1[0] * n2[1] - n1[1] * n2[0],
            ];
            let size = norm(&cross);
            if size <= 1e-15 {
                if dot(&n1, n2) < 0.0 {
                    return Value {
                        value: 0.0,
                        error: 0.0,
                        converged: true,
                    };
                }
                plane_basis(&n1).0
            } else {
                scale(1.0 / size, &cross)
            }
        }
        None => plane_basis(&n1).0,
    };
    let (f1, f2) = plane_basis(&axis);
    let angle = |v: &[f64; 3]| dot(v, &f2).atan2(dot(v, &f1));
    let first = angle(&n1);
    let (mut lo, mut hi) = (first - FRAC_PI_2, first + FRAC_PI_2);
    if let Some(second) = &wedge.second {
        let mut s = angle(second);
        s += TAU * ((first - s) / TAU).round();
        lo = lo.max(s - FRAC_PI_2);
        hi = hi.min(s + FRAC_PI_2);
    }
    let c = wedge.centre;
    let ca = dot(&c, &axis);
    let (c1, c2) = (dot(&c, &f1), dot(&c, &f2));
    let c_perp = c1.hypot(c2);
    let mut breaks = Vec::new();
    let mut width = FRAC_PI_8;
    if c_perp > 1.0 {
        let toward = (-c2).atan2(-c1);
        let toward = toward + TAU * ((0.5 * (lo + hi) - toward) / TAU).round();
        breaks.push(toward);
        width = width.min(2.0 / c_perp);
        if c_perp > WINDOW {
            let half = (WINDOW / c_perp).asin() * 1.1;
            lo = lo.max(toward - half);
            hi = hi.min(toward + half);
        }
    }
    // Axial coordinate w = r sin η within the window around −c·a.
    let w_lo = (-r).max(-ca - WINDOW);
    let w_hi = r.min(-ca + WINDOW);
    if lo >= hi || w_lo >= w_hi {
        return Value {
            value: 0.0,
            error: 0.0,
            converged: true,
        };
    }
    let eta_lo = (w_lo / r).clamp(-1.0, 1.0).asin();
    let eta_hi = (w_hi / r).clamp(-1.0, 1.0).asin();
    let pieces = ((w_hi - w_lo) / 3.0).ceil().clamp(1.0, 64.0) as usize;
    let eta_cuts: Vec<f64> = (0..=pieces)
        .map(|k| {
            let w = w_lo + (w_hi - w_lo) * k as f64 / pieces as f64;
            if k == 0 {
                eta_lo
            } else if k == pieces {
                eta_hi
            } else {
                (w / r).clamp(-1.0, 1.0).asin()
            }
        })
        .collect();
    let inner_accuracy = accuracy.inner(hi - lo);
    const INV_TAU_3_2: f64 = 0.063_493_635_934_240_97; // (2π)^{−3/2}
    let mut f = |zeta: f64| {
        let (sn, cs) = zeta.sin_cos();
        let t = c1 * cs + c2 * sn;
        let q = -c1 * sn + c2 * cs;
        let mut g = |eta: f64| {
            let (se, ce) = eta.sin_cos();
            let w = r * se;
            let axial = (-0.5 * (w + ca) * (w + ca)).exp();
            (r * ce * axial * weighted_ray(q * q, t, r * ce), 0.0)
        };
        let inner = integrate(&mut g, &eta_cuts, Rule::Fifteen, inner_accuracy.goal());
        (INV_TAU_3_2 * inner.value, INV_TAU_3_2 * inner.error)
    };
    let rule = if hi - lo < 0.5 {
        Rule::Seven
    } else {
        Rule::Fifteen
    };
    integrate(&mut f, &cuts(lo, hi, &breaks, width), rule, accuracy.goal())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_integral_matches_quadrature() {
        for (q2, t, rho) in [
            (0.3, 0.5, 2.0),
            (1.0, -1.5, 3.0),
            (0.0, 6.0, 1.0),
            (4.0, -8.0, 20.0),
        ] {
            let goal = Goal {
                relative: 1e-14,
                floor: 0.0,
                max_panels: 200,
                narrow: 0.0,
            };
            let v = integrate(
                &mut |x: f64| ((-0.5 * (q2 + (x + t) * (x + t))).exp() * x, 0.0),
                &cuts(0.0, rho, &[], 1.0),
                Rule::Fifteen,
                goal,
            );
            let closed = weighted_ray(q2, t, rho);
            assert!(
                (closed - v.value).abs() <= 1e-13 * v.value,
                "{q2} {t} {rho}: {closed} vs {}",
                v.value
            );
        }
    }

    #[test]
    fn cartesian_and_polar_pieces_agree() {
        let accuracy = Accuracy {
            relative: 1e-13,
            floor: 0.0,
        };
        for (start, direction, length, s, e) in [
            (
                [-3.0, 0.7, 0.0],
                [1.0, 0.0, 0.0],
                6.0,
                [0.0, 0.0, 0.0],
                [0.0, 0.0, 0.0],
            ),
            (
                [-3.0, 0.0, 0.7],
                [1.0, 0.0, 0.0],
                6.0,
                [0.0, 0.0, 0.0],
                [0.0, 0.0, 0.0],
            ),
            (
                [5.0, -0.5, -0.3],
                [0.0, 1.0, 0.0],
                0.3,
                [0.02, 0.0, 0.0],
                [-0.03, 0.0, 0.01],
            ),
            (
                [0.3, -0.5, 0.2],
                [0.6, 0.8, 0.0],
                2.0,
                [0.0, 0.0, 0.3],
                [0.2, -0.15, -0.1],
            ),
            (
                [-2.0, 1.0, 3.0],
                [0.0, 0.0, 1.0],
                0.1,
                [0.0, 0.0, 0.0],
                [0.0, 0.0, 0.0],
            ),
        ] {
            let piece = Piece {
                start,
                direction,
                length,
                start_tilt: s,
                end_tilt: e,
            };
            let a = piece_3d(&piece, 1.7, accuracy).value;
            let b = piece_3d_polar(&piece, 1.7, accuracy).value;
            assert!((a - b).abs() <= 1e-12 * b, "{a} vs {b}");
        }
    }

    #[test]
    fn half_disc_and_half_ball() {
        let accuracy = Accuracy {
            relative: 1e-12,
            floor: 0.0,
        };
        // A half-disc of radius 1 centred at the mean: half the disc mass.
        let half = wedge_2d(
            &Wedge {
                centre: [0.0, 0.0],
                first: [0.0, 1.0],
                second: None,
            },
            1.0,
            accuracy,
        );
        let disc = -(-0.5f64).exp_m1();
        assert!((half.value - 0.5 * disc).abs() < 1e-13);
        // Two quarter balls off centre add up to the half ball.
        let c = [0.3, -0.4, 1.2];
        let q1 = wedge_3d(
            &Wedge {
                centre: c,
                first: [1.0, 0.0, 0.0],
                second: Some([0.0, 1.0, 0.0]),
            },
            1.5,
            accuracy,
        );
        let q2 = wedge_3d(
            &Wedge {
                centre: c,
                first: [1.0, 0.0, 0.0],
                second: Some([0.0, -1.0, 0.0]),
            },
            1.5,
            accuracy,
        );
        let h = wedge_3d(
            &Wedge {
                centre: c,
                first: [1.0, 0.0, 0.0],
                second: None,
            },
            1.5,
            accuracy,
        );
        assert!((q1.value + q2.value - h.value).abs() < 1e-12);
    }
}
