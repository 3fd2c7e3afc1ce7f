//! The tube in standardised coordinates: the Gaussian mean at the origin,
//! lengths in units of the standard deviation `s`, so that `Y ~ N(0, I)`.
//!
//! The tube is kept as its capsules (for the exposure test of tangent
//! points) and as the primitives rays are cast against: one ball per
//! distinct path point and one finite cylinder per segment of positive
//! length (their union is the union of the capsules). Capsules whose
//! Gaussian mass is provably negligible are culled, and far-reaching
//! segments are clipped to the ball of radius [`CLIP_RADIUS`]` + R`, with
//! the bound on what was discarded kept in [`Tube::culled_mass`].

use crate::probability::special::normal_cdf_pair;

/// Standardised distance beyond which no mass is kept: `P(|Y| > 40) <
/// 1e-340` in two and three dimensions, below the smallest double.
pub(crate) const CLIP_RADIUS: f64 = 40.0;

/// Segments shorter than this (relative to the radius) are treated as their
/// end balls: the cylinder they would add lies within this distance of the
/// balls' union.
const SHORT_SEGMENT: f64 = 1e-13;

/// `a·b`.
#[inline]
pub(crate) fn dot<const D: usize>(a: &[f64; D], b: &[f64; D]) -> f64 {
    let mut sum = 0.0;
    for i in 0..D {
        sum += a[i] * b[i];
    }
    sum
}

/// `a − b`.
#[inline]
pub(crate) fn sub<const D: usize>(a: &[f64; D], b: &[f64; D]) -> [f64; D] {
    let mut out = [0.0; D];
    for i in 0..D {
        out[i] = a[i] - b[i];
    }
    out
}

/// `a + t b`.
#[inline]
pub(crate) fn add_scaled<const D: usize>(a: &[f64; D], t: f64, b: &[f64; D]) -> [f64; D] {
    let mut out = [0.0; D];
    for i in 0..D {
        out[i] = a[i] + t * b[i];
    }
    out
}

/// `t a`.
#[inline]
pub(crate) fn scale<const D: usize>(t: f64, a: &[f64; D]) -> [f64; D] {
    let mut out = [0.0; D];
    for i in 0..D {
        out[i] = t * a[i];
    }
    out
}

/// `|a|`.
#[inline]
pub(crate) fn norm<const D: usize>(a: &[f64; D]) -> f64 {
    dot(a, a).sqrt()
}

/// `x² − y²` as `(x − y)(x + y)`, without the cancellation of the squares.
#[inline]
pub(crate) fn difference_of_squares(x: f64, y: f64) -> f64 {
    (x - y) * (x + y)
}

/// A segment `start + t·direction`, `t ∈ [0, length]` (`direction` a unit
/// vector, or zero when `length = 0`), inflated by the tube radius.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Capsule<const D: usize> {
    /// First end point.
    pub start: [f64; D],
    /// Unit direction (zero for a point).
    pub direction: [f64; D],
    /// Length, `≥ 0`.
    pub length: f64,
}

impl<const D: usize> Capsule<D> {
    /// The segment from `start` to `end`.
    pub fn new(start: [f64; D], end: [f64; D]) -> Self {
        let difference = sub(&end, &start);
        let length = norm(&difference);
        if length > 0.0 {
            Self {
                start,
                direction: scale(1.0 / length, &difference),
                length,
            }
        } else {
            Self {
                start,
                direction: [0.0; D],
                length: 0.0,
            }
        }
    }

    /// The second end point.
    pub fn end(&self) -> [f64; D] {
        add_scaled(&self.start, self.length, &self.direction)
    }

    /// Squared distance from `p` to the segment.
    #[inline]
    pub fn distance_squared(&self, p: &[f64; D]) -> f64 {
        let w = sub(p, &self.start);
        let t = dot(&w, &self.direction).clamp(0.0, self.length);
        let q = add_scaled(&w, -t, &self.direction);
        dot(&q, &q)
    }
}

/// The ball around one path point.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Ball<const D: usize> {
    /// Centre.
    pub centre: [f64; D],
    /// `|centre|`.
    pub distance: f64,
    /// `|centre|² − R²`, negative when the origin is inside.
    pub excess: f64,
    /// A capsule the ball belongs to (where the exposure test starts).
    pub capsule: usize,
}

/// The lateral part of a capsule: `{x : 0 ≤ (x − a)·d ≤ L, dist(x, axis) ≤ R}`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Cylinder<const D: usize> {
    /// Unit axis direction `d`.
    pub direction: [f64; D],
    /// `L`.
    pub length: f64,
    /// `a·d`: the axial coordinate of the start point (the origin at 0).
    pub axial_start: f64,
    /// The point of the axis line nearest the origin, `a − (a·d) d`.
    pub foot: [f64; D],
    /// `|foot|`, the origin's distance from the axis line.
    pub axis_distance: f64,
    /// `|foot|² − R²`, negative when the origin is inside the infinite cylinder.
    pub excess: f64,
    /// The capsule it is the side of.
    pub capsule: usize,
}

/// The standardised tube.
#[derive(Debug, Clone)]
pub(crate) struct Tube<const D: usize> {
    /// `R/s`.
    pub radius: f64,
    /// Capsules kept (after culling and clipping), in path order.
    pub capsules: Vec<Capsule<D>>,
    /// One ball per distinct end point of the kept capsules.
    pub balls: Vec<Ball<D>>,
    /// The sides of the kept capsules of positive length.
    pub cylinders: Vec<Cylinder<D>>,
    /// Upper bound on the Gaussian mass of the culled capsules, `Σ Φ̄(D_k)`
    /// with `D_k` the origin's distance from capsule `k` (each capsule lies
    /// in a half-space at that distance).
    pub culled_mass: f64,
}

impl<const D: usize> Tube<D> {
    /// Builds the standardised tube of `radius` around the polyline
    /// `points` (at least one point, coordinates relative to the mean, not
    /// yet divided by `std_dev > 0`), culling every capsule whose
    /// half-space bound `Φ̄(D_k)` is at most `cull_threshold`. Segments are
    /// clipped in the original units before the division, so nothing
    /// overflows for tiny `std_dev`.
    pub fn new(points: &[[f64; D]], radius: f64, std_dev: f64, cull_threshold: f64) -> Self {
        let raw: Vec<Capsule<D>> = if points.len() == 1 {
            vec![Capsule::new(points[0], points[0])]
        } else {
            points
                .windows(2)
                .map(|pair| Capsule::new(pair[0], pair[1]))
                .collect()
        };
        let origin = [0.0; D];
        let mut culled_mass = 0.0;
        let mut capsules = Vec::new();
        let clip = CLIP_RADIUS * std_dev + radius;
        let inverse = 1.0 / std_dev;
        for capsule in raw {
            let distance = capsule.distance_squared(&origin).sqrt();
            let gap = (distance - radius) * inverse;
            let bound = if gap > 0.0 {
                normal_cdf_pair(gap).1
            } else {
                1.0
            };
            if bound <= cull_threshold {
                culled_mass += bound;
                continue;
            }
            let Some(clipped) = clip_capsule(&capsule, clip) else {
                culled_mass += bound;
                continue;
            };
            capsules.push(Capsule {
                start: scale(inverse, &clipped.start),
                direction: clipped.direction,
                length: clipped.length * inverse,
            });
        }
        let radius = radius * inverse;
        let mut balls: Vec<Ball<D>> = Vec::new();
        let mut cylinders = Vec::new();
        let r2 = radius * radius;
        for (index, capsule) in capsules.iter().enumerate() {
            let end = capsule.end();
            for centre in [capsule.start, end] {
                if balls.last().is_some_and(|b| b.centre == centre) {
                    continue;
                }
                let distance = norm(&centre);
                balls.push(Ball {
                    centre,
                    distance,
                    excess: difference_of_squares(distance, radius),
                    capsule: index,
                });
            }
            if capsule.length > SHORT_SEGMENT * radius.max(f64::MIN_POSITIVE) {
                let axial_start = dot(&capsule.start, &capsule.direction);
                let foot = add_scaled(&capsule.start, -axial_start, &capsule.direction);
                let axis_distance = norm(&foot);
                cylinders.push(Cylinder {
                    direction: capsule.direction,
                    length: capsule.length,
                    axial_start,
                    foot,
                    axis_distance,
                    excess: if axis_distance > radius {
                        difference_of_squares(axis_distance, radius)
                    } else {
                        dot(&foot, &foot) - r2
                    },
                    capsule: index,
                });
            }
        }
        Self {
            radius,
            capsules,
            balls,
            cylinders,
            culled_mass,
        }
    }

    /// Whether `p` is strictly inside some kept capsule, by a margin that
    /// covers the rounding of `p` (so that points on the union's boundary,
    /// however computed, count as not hidden). The search starts at capsule
    /// `hint` and moves outwards along the path, where hiding neighbours are.
    pub fn hidden(&self, p: &[f64; D], hint: usize) -> bool {
        let margin = (1e-10 * self.radius).max(1e-13 * norm(p));
        let limit = self.radius - margin;
        if limit <= 0.0 {
            return false;
        }
        let limit2 = limit * limit;
        let n = self.capsules.len();
        let hint = hint.min(n.saturating_sub(1));
        if self.capsules[hint].distance_squared(p) < limit2 {
            return true;
        }
        for offset in 1..n {
            let mut any = false;
            if let Some(below) = hint.checked_sub(offset) {
                any = true;
                if self.capsules[below].distance_squared(p) < limit2 {
                    return true;
                }
            }
            if hint + offset < n {
                any = true;
                if self.capsules[hint + offset].distance_squared(p) < limit2 {
                    return true;
                }
            }
            if !any {
                break;
            }
        }
        false
    }
}

/// The part of `capsule`'s segment within distance `clip` of the origin
/// (unchanged when both ends are), or `None` when there is none. The
/// clipped capsule agrees with the original inside the ball of radius
/// `clip − R` around the origin.
fn clip_capsule<const D: usize>(capsule: &Capsule<D>, clip: f64) -> Option<Capsule<D>> {
    let start_norm = norm(&capsule.start);
    let end = capsule.end();
    if start_norm <= clip && norm(&end) <= clip {
        return Some(*capsule);
    }
    if capsule.length == 0.0 {
        return None;
    }
    // |a + t d|² ≤ clip²: t² + 2t(a·d) + |a|² − clip² ≤ 0.
    let half_b = dot(&capsule.start, &capsule.direction);
    let foot = add_scaled(&capsule.start, -half_b, &capsule.direction);
    let foot2 = dot(&foot, &foot);
    let disc = clip * clip - foot2;
    if disc <= 0.0 {
        return None;
    }
    let root = disc.sqrt();
    let lo = (-half_b - root).max(0.0);
    let hi = (-half_b + root).min(capsule.length);
    if hi <= lo {
        return None;
    }
    let start = add_scaled(&capsule.start, lo, &capsule.direction);
    Some(Capsule {
        start,
        direction: capsule.direction,
        length: hi - lo,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_keeps_the_part_near_the_origin() {
        let capsule = Capsule::new([-1e6, 1.0], [1e6, 1.0]);
        let clipped = clip_capsule(&capsule, 41.0).expect("crosses the ball");
        let end = clipped.end();
        assert!((norm(&clipped.start) - 41.0).abs() < 1e-9);
        assert!((norm(&end) - 41.0).abs() < 1e-9);
        assert!((clipped.start[1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn joint_balls_are_shared() {
        let tube = Tube::new(
            &[[3.0, 0.0], [3.0, 1.0], [3.0, 1.0], [4.0, 1.0]],
            0.5,
            1.0,
            0.0,
        );
        assert_eq!(tube.capsules.len(), 3);
        assert_eq!(tube.balls.len(), 3);
        assert_eq!(tube.cylinders.len(), 2);
    }

    #[test]
    fn hidden_points() {
        let tube = Tube::new(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], 1.0, 1.0, 0.0);
        assert!(tube.hidden(&[0.5, 0.5, 0.0], 0));
        assert!(!tube.hidden(&[0.5, 1.0, 0.0], 0));
        assert!(!tube.hidden(&[2.0, 0.0, 0.0], 0));
    }
}
