//! The fast exact method: the tube as disjoint Voronoi pieces.
//!
//! Assign each point of the tube to its nearest point on the path. Where
//! that is inside segment `k` the point lies in the finite cylinder of `k`;
//! where it is the joint `p_j` the point lies in the ball of `p_j` beyond
//! the end of segment `j−1` and before the start of segment `j` (the outer
//! side of the bend). When the path is a clean strip around itself, the
//! cells are explicit:
//!
//! * **piece** `k`: the finite cylinder of segment `k` cut by the *mitre*
//!   planes at its ends (through the joint, normal `(d_{j−1} + d_j)/|·|`,
//!   which bisects the two axes; at the path ends the plane normal to the
//!   segment);
//! * **wedge** `j`: the ball of `p_j` ∩ `{(x − p_j)·d_{j−1} ≥ 0}` ∩
//!   `{(x − p_j)·d_j ≤ 0}`, a dihedral wedge of the turn angle; the path
//!   ends get half-balls.
//!
//! The pieces and wedges are disjoint and cover the tube, so
//! `P = Σ mass(piece) + Σ mass(wedge)`: no union, hence no kinks — each mass
//! is a smooth integral of low dimension ([`super::piece_mass`]).
//!
//! **When it applies** (checked; otherwise the ray method is used), over
//! the capsules that are not culled:
//! 1. every turn is at most `2π/3`;
//! 2. the two mitre planes of each segment do not cross inside its
//!    cylinder: `L_k ≥ R·|σ_e − σ_s|`, `σ = (m − (m·d)d)/(m·d)` the tilt of
//!    a mitre normal `m` (the pieces are then well formed and, in the strip,
//!    ordered along the path: each mitre section spans the tube and separates
//!    the pieces before it from those after it);
//! 3. any two segments closer than `2R` are joined by a stretch of path
//!    turning by at most `π/2` in total (the strip does not fold back onto
//!    itself: tubes of distant parts of the path never meet).
//!
//! Dense smooth paths whose curvature radius exceeds about `R` (the planner's
//! paths around obstacles) and coarse polylines with long legs and moderate
//! corners satisfy them; hairpins, self-approaches, and short legs at a
//! sharp corner do not.

use super::geometry::{CLIP_RADIUS, add_scaled, dot, norm, scale, sub};
use crate::probability::special::normal_cdf_pair;
use std::f64::consts::FRAC_PI_2;

/// A mitre-cut cylinder in standardised coordinates (mean at the origin).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Piece<const D: usize> {
    /// Start of the segment.
    pub start: [f64; D],
    /// Unit direction `d`.
    pub direction: [f64; D],
    /// Length `L`.
    pub length: f64,
    /// `σ_s`: the piece starts at axial coordinate `max(0, −y·σ_s)` at the
    /// cross-section offset `y ⟂ d`.
    pub start_tilt: [f64; D],
    /// `σ_e`: it ends at `min(L, L − y·σ_e)`.
    pub end_tilt: [f64; D],
}

/// The part of the ball at `centre` in the half-spaces `(x − c)·n ≥ 0` of
/// one or two unit normals through the centre.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Wedge<const D: usize> {
    /// Ball centre.
    pub centre: [f64; D],
    /// First normal.
    pub first: [f64; D],
    /// Second normal (`None`: a half-ball).
    pub second: Option<[f64; D]>,
}

/// The decomposition of the (culled) tube.
#[derive(Debug, Clone)]
pub(crate) struct Pieces<const D: usize> {
    /// `R/s`.
    pub radius: f64,
    /// Mitre-cut cylinders.
    pub pieces: Vec<Piece<D>>,
    /// Wedges at joints and half-balls at the path ends.
    pub wedges: Vec<Wedge<D>>,
    /// Bound on the mass of the culled capsules.
    pub culled_mass: f64,
}

/// Largest turn at a joint.
const MAX_TURN: f64 = 2.0 * std::f64::consts::FRAC_PI_3;

/// The decomposition of the tube of `radius` around `points` (relative to
/// the mean, at least two distinct consecutive points, no repeated
/// consecutive points), standardised by `std_dev`, with the capsules of
/// half-space bound at most `cull_threshold` culled; `None` when the
/// conditions of the module docs fail.
pub(crate) fn decompose<const D: usize>(
    points: &[[f64; D]],
    radius: f64,
    std_dev: f64,
    cull_threshold: f64,
) -> Option<Pieces<D>> {
    let segments = points.len().checked_sub(1)?;
    if segments == 0 {
        return None;
    }
    let mut direction = Vec::with_capacity(segments);
    let mut length = Vec::with_capacity(segments);
    let mut kept = Vec::with_capacity(segments);
    let mut culled_mass = 0.0;
    let inverse = 1.0 / std_dev;
    for pair in points.windows(2) {
        let difference = sub(&pair[1], &pair[0]);
        let l = norm(&difference);
        if l <= 0.0 {
            return None;
        }
        let d = scale(1.0 / l, &difference);
        let distance = segment_distance(&pair[0], &d, l, &[0.0; D]);
        let gap = (distance - radius) * inverse;
        let bound = if gap > 0.0 {
            normal_cdf_pair(gap).1
        } else {
            1.0
        };
        let keep = bound > cull_threshold;
        if !keep {
            culled_mass += bound;
        }
        direction.push(d);
        length.push(l);
        kept.push(keep);
    }
    let Some(first) = kept.iter().position(|&k| k) else {
        return Some(Pieces {
            radius: radius * inverse,
            pieces: Vec::new(),
            wedges: Vec::new(),
            culled_mass,
        });
    };
    let last = kept.iter().rposition(|&k| k).unwrap_or(first);
    // Turns at joints 1..segments−1 (joint j between segments j−1 and j),
    // and their running sum.
    let mut turn = vec![0.0; segments + 1];
    let mut total_turn = vec![0.0; segments + 1];
    for j in 1..segments {
        let chord = norm(&sub(&direction[j - 1], &direction[j]));
        turn[j] = 2.0 * (0.5 * chord).min(1.0).asin();
        total_turn[j] = total_turn[j - 1] + turn[j];
    }
    total_turn[segments] = total_turn[segments - 1];
    let joints = first.max(1)..=(last + 1).min(segments - 1);
    if joints.into_iter().any(|j| turn[j] > MAX_TURN) {
        return None;
    }
    let mitre = |j: usize| -> [f64; D] {
        if j == 0 {
            direction[0]
        } else if j == segments {
            direction[segments - 1]
        } else {
            let sum = add_scaled(&direction[j - 1], 1.0, &direction[j]);
            scale(1.0 / norm(&sum), &sum)
        }
    };
    let tilt = |m: &[f64; D], d: &[f64; D]| -> [f64; D] {
        let along = dot(m, d);
        scale(1.0 / along, &add_scaled(m, -along, d))
    };
    let clip = CLIP_RADIUS * std_dev + radius;
    let mut pieces = Vec::new();
    let mut wedges = Vec::new();
    // Per kept segment, its items in original units (for condition 3).
    let mut items: Vec<(usize, Vec<Item<D>>)> = Vec::new();
    for k in first..=last {
        let d = &direction[k];
        let mut start = points[k];
        let mut l = length[k];
        let mut start_normal = mitre(k);
        let mut end_normal = mitre(k + 1);
        let mut start_open = false;
        let mut end_open = false;
        if kept[k] && (norm(&points[k]) > clip || norm(&points[k + 1]) > clip) {
            // Keep the part within `clip` of the mean; the cut ends are
            // planes normal to the segment with no cap (the mass beyond
            // is below 1e-340).
            let along = dot(&points[k], d);
            let foot = add_scaled(&points[k], -along, d);
            let room = clip * clip - dot(&foot, &foot);
            if room <= 0.0 {
                continue;
            }
            let root = room.sqrt();
            let lo = (-along - root).max(0.0);
            let hi = (-along + root).min(l);
            if hi <= lo {
                continue;
            }
            if lo > 0.0 {
                start = add_scaled(&points[k], lo, d);
                start_normal = *d;
                start_open = true;
            }
            if hi < l {
                end_normal = *d;
                end_open = true;
            }
            l = hi - lo;
        }
        let start_tilt = tilt(&start_normal, d);
        let end_tilt = tilt(&end_normal, d);
        let spread = norm(&sub(&end_tilt, &start_tilt));
        if l < radius * spread * (1.0 + 1e-9) {
            return None;
        }
        if !kept[k] {
            continue;
        }
        let end = add_scaled(&start, l, d);
        let mut own = vec![Item {
            shape: Shape::Cylinder {
                start,
                end,
                direction: *d,
            },
            bounds: vec![(end, end_normal), (start, scale(-1.0, &start_normal))],
        }];
        pieces.push(Piece {
            start: scale(inverse, &start),
            direction: *d,
            length: l * inverse,
            start_tilt,
            end_tilt,
        });
        let mut wedge = |centre: [f64; D], first: [f64; D], second: Option<[f64; D]>, bounds| {
            own.push(Item {
                shape: Shape::Wedge {
                    centre,
                    first,
                    second,
                },
                bounds,
            });
            wedges.push(Wedge {
                centre: scale(inverse, &centre),
                first,
                second,
            });
        };
        if k == 0 && !start_open {
            // The start cap lies before the plane normal to d at p_0.
            wedge(points[0], scale(-1.0, d), None, vec![(points[0], *d)]);
        }
        if !end_open {
            let j = k + 1;
            let p = points[j];
            if j == segments {
                wedge(p, *d, None, vec![(p, scale(-1.0, d))]);
            } else if turn[j] > 0.0 {
                let next = direction[j];
                wedge(
                    p,
                    *d,
                    Some(scale(-1.0, &next)),
                    vec![(p, next), (p, scale(-1.0, d))],
                );
            }
        }
        if !start_open && k > 0 && !kept[k - 1] && turn[k] > 0.0 {
            let p = points[k];
            let previous = direction[k - 1];
            wedge(
                p,
                previous,
                Some(scale(-1.0, d)),
                vec![(p, *d), (p, scale(-1.0, &previous))],
            );
        }
        items.push((k, own));
    }
    if !separated(points, &items, &total_turn, radius) {
        return None;
    }
    Some(Pieces {
        radius: radius * inverse,
        pieces,
        wedges,
        culled_mass,
    })
}

/// A piece or wedge as condition 3 sees it (original units).
#[derive(Debug, Clone)]
struct Item<const D: usize> {
    shape: Shape<D>,
    /// Half-spaces `{x : (x − p)·n ≤ 0}` (`n` unit) that contain the item.
    bounds: Vec<([f64; D], [f64; D])>,
}

#[derive(Debug, Clone, Copy)]
enum Shape<const D: usize> {
    /// The finite cylinder around `[start, end]` (contains the piece).
    Cylinder {
        start: [f64; D],
        end: [f64; D],
        direction: [f64; D],
    },
    /// The ball at `centre` in `{(x − c)·first ≥ 0} ∩ {(x − c)·second ≥ 0}`.
    Wedge {
        centre: [f64; D],
        first: [f64; D],
        second: Option<[f64; D]>,
    },
}

impl<const D: usize> Shape<D> {
    /// `min over the shape of (x − p)·n`, `n` unit, exactly.
    fn extent(&self, p: &[f64; D], n: &[f64; D], radius: f64) -> f64 {
        match self {
            Shape::Cylinder {
                start,
                end,
                direction,
            } => {
                let lateral = norm(&add_scaled(n, -dot(n, direction), direction));
                dot(&sub(start, p), n).min(dot(&sub(end, p), n)) - radius * lateral
            }
            Shape::Wedge {
                centre,
                first,
                second,
            } => dot(&sub(centre, p), n) + radius * cone_min(first, second.as_ref(), n),
        }
    }
}

/// `min(0, min of y·n over unit y with y·n1 ≥ 0 (and y·n2 ≥ 0))`: −1 when
/// `−n` is in the cone, else attained on a face (or, in 3-D, the edge).
fn cone_min<const D: usize>(n1: &[f64; D], n2: Option<&[f64; D]>, n: &[f64; D]) -> f64 {
    let admits = |y: &[f64; D], g: Option<&[f64; D]>| g.is_none_or(|g| dot(y, g) >= -1e-12);
    let minus = scale(-1.0, n);
    if admits(&minus, Some(n1)) && admits(&minus, n2) {
        return -1.0;
    }
    let mut best = 0.0_f64;
    let mut faces = vec![(n1, n2)];
    if let Some(m) = n2 {
        faces.push((m, Some(n1)));
    }
    for (face, other) in faces {
        if D == 2 {
            let mut t = [0.0; D];
            t[0] = -face[1];
            t[1] = face[0];
            for y in [t, scale(-1.0, &t)] {
                if admits(&y, other) {
                    best = best.min(dot(&y, n));
                }
            }
        } else {
            let projected = add_scaled(n, -dot(n, face), face);
            let size = norm(&projected);
            if size > 1e-15 {
                let y = scale(-1.0 / size, &projected);
                if admits(&y, other) {
                    best = best.min(dot(&y, n));
                }
            }
        }
    }
    if D == 3 {
        if let Some(m) = n2 {
            let mut edge = [0.0; D];
            edge[0] = n1[1] * m[2] - n1[2] * m[1];
            edge[1] = n1[2] * m[0] - n1[0] * m[2];
            edge[2] = n1[0] * m[1] - n1[1] * m[0];
            let size = norm(&edge);
            if size > 1e-15 {
                best = best.min(-(dot(&edge, n) / size).abs());
            }
        }
    }
    best
}

/// Condition 3: the items of any two kept segments closer than `2R` and
/// joined by more than `π/2` of turning are separated by a plane that
/// bounds one of them (its mitre or end plane) with the other entirely on
/// the far side. Sweep and prune along the axis of largest extent.
fn separated<const D: usize>(
    points: &[[f64; D]],
    items: &[(usize, Vec<Item<D>>)],
    total_turn: &[f64],
    radius: f64,
) -> bool {
    if items.len() < 3 {
        return true;
    }
    let mut lo = [f64::INFINITY; D];
    let mut hi = [f64::NEG_INFINITY; D];
    for (k, _) in items {
        for p in [&points[*k], &points[k + 1]] {
            for i in 0..D {
                lo[i] = lo[i].min(p[i]);
                hi[i] = hi[i].max(p[i]);
            }
        }
    }
    let axis = (0..D)
        .max_by(|&i, &j| (hi[i] - lo[i]).total_cmp(&(hi[j] - lo[j])))
        .unwrap_or(0);
    let reach = 2.0 * radius * (1.0 + 1e-9);
    let slack = -1e-12 * radius;
    let mut spans: Vec<(f64, f64, usize)> = items
        .iter()
        .enumerate()
        .map(|(n, (k, _))| {
            let (a, b) = (points[*k][axis], points[k + 1][axis]);
            (a.min(b), a.max(b), n)
        })
        .collect();
    spans.sort_by(|x, y| x.0.total_cmp(&y.0));
    for (n, &(_, top, x)) in spans.iter().enumerate() {
        for &(bottom, _, y) in &spans[n + 1..] {
            if bottom > top + reach {
                break;
            }
            let (first, second) = if items[x].0 < items[y].0 {
                (&items[x], &items[y])
            } else {
                (&items[y], &items[x])
            };
            let (a, b) = (first.0, second.0);
            if b < a + 2 || total_turn[b] - total_turn[a] <= FRAC_PI_2 {
                continue;
            }
            let da = sub(&points[a + 1], &points[a]);
            let db = sub(&points[b + 1], &points[b]);
            let (la, lb) = (norm(&da), norm(&db));
            let gap = segment_segment_distance(
                &points[a],
                &scale(1.0 / la, &da),
                la,
                &points[b],
                &scale(1.0 / lb, &db),
                lb,
            );
            if gap >= reach {
                continue;
            }
            for u in &first.1 {
                for v in &second.1 {
                    let apart = u
                        .bounds
                        .iter()
                        .any(|(p, m)| v.shape.extent(p, m, radius) >= slack)
                        || v.bounds
                            .iter()
                            .any(|(p, m)| u.shape.extent(p, m, radius) >= slack);
                    if !apart {
                        return false;
                    }
                }
            }
        }
    }
    true
}

/// Distance from `p` to the segment `start + t d`, `t ∈ [0, l]`.
fn segment_distance<const D: usize>(start: &[f64; D], d: &[f64; D], l: f64, p: &[f64; D]) -> f64 {
    let w = sub(p, start);
    let t = dot(&w, d).clamp(0.0, l);
    norm(&add_scaled(&w, -t, d))
}

/// Distance between two segments (unit directions, lengths).
fn segment_segment_distance<const D: usize>(
    a: &[f64; D],
    da: &[f64; D],
    la: f64,
    b: &[f64; D],
    db: &[f64; D],
    lb: f64,
) -> f64 {
    // Minimise |a + s da − b − t db| over the rectangle: the interior
    // critical point if it is inside, else the best of the four edges.
    let w = sub(a, b);
    let c = dot(da, db);
    let p = dot(da, &w);
    let q = dot(db, &w);
    let det = 1.0 - c * c;
    let mut best = f64::INFINITY;
    if det > 1e-14 {
        let s = (c * q - p) / det;
        let t = (q - c * p) / det;
        if (0.0..=la).contains(&s) && (0.0..=lb).contains(&t) {
            best = norm(&add_scaled(&add_scaled(&w, s, da), -t, db));
        }
    }
    let b_end = add_scaled(b, lb, db);
    let a_end = add_scaled(a, la, da);
    best = best
        .min(segment_distance(b, db, lb, a))
        .min(segment_distance(b, db, lb, &a_end))
        .min(segment_distance(a, da, la, b))
        .min(segment_distance(a, da, la, &b_end));
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_corner_is_valid() {
        let points = [[-5.0, 3.0], [5.0, 3.0], [5.0, 13.0]];
        let pieces = decompose(&points, 1.0, 1.0, 0.0).expect("valid");
        assert_eq!(pieces.pieces.len(), 2);
        // Start cap, corner wedge, end cap.
        assert_eq!(pieces.wedges.len(), 3);
    }

    #[test]
    fn hairpin_is_rejected() {
        let points = [[0.0, 0.0], [10.0, 0.0], [10.0, 1.0], [0.0, 1.0]];
        assert!(decompose(&points, 1.0, 1.0, 0.0).is_none());
    }

    #[test]
    fn cone_minimum() {
        // Half-disc {y·(0,1) ≥ 0}: min of y·(0,1) is 0, of y·(1,0) is −1.
        assert_eq!(cone_min(&[0.0, 1.0], None, &[0.0, 1.0]), 0.0);
        assert_eq!(cone_min(&[0.0, 1.0], None, &[1.0, 0.0]), -1.0);
        // Quarter space y_x ≥ 0, y_y ≥ 0 in 3-D: along (1,1,0)/√2 the
        // minimum is 0 (at the edge and the faces' ends).
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let m = cone_min(&[1.0, 0.0, 0.0], Some(&[0.0, 1.0, 0.0]), &[h, h, 0.0]);
        assert!(m.abs() < 1e-15);
        // Along (1,−1,0)/√2: on the face y_x = 0, y = (0,1,0): −h.
        let m = cone_min(&[1.0, 0.0, 0.0], Some(&[0.0, 1.0, 0.0]), &[h, -h, 0.0]);
        assert!((m + h).abs() < 1e-15);
    }

    #[test]
    fn tight_arc_is_valid_and_converging_legs_are_not() {
        // An arc of radius 1.2 R over 150°: the pieces are disjoint.
        let arc: Vec<[f64; 2]> = (0..60)
            .map(|i| {
                let a = 150f64.to_radians() * i as f64 / 59.0;
                [1.2 * a.cos(), 1.2 * a.sin()]
            })
            .collect();
        assert!(decompose(&arc, 1.0, 1.0, 0.0).is_some());
        // A U-turn of radius 1.2 R whose second leg converges on the first.
        let mut legs = vec![[-10.0, -1.2], [0.0, -1.2]];
        legs.extend((1..30).map(|i| {
            let a = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * i as f64 / 30.0;
            [1.2 * a.cos(), 1.2 * a.sin()]
        }));
        legs.push([0.0, 1.2]);
        legs.push([-10.0, 0.2]);
        assert!(decompose(&legs, 1.0, 1.0, 0.0).is_none());
    }

    #[test]
    fn segment_distances() {
        let d = segment_segment_distance(
            &[0.0, 0.0, 0.0],
            &[1.0, 0.0, 0.0],
            2.0,
            &[1.0, 1.0, -1.0],
            &[0.0, 0.0, 1.0],
            2.0,
        );
        assert!((d - 1.0).abs() < 1e-15);
        let d =
            segment_segment_distance(&[0.0, 0.0], &[1.0, 0.0], 1.0, &[3.0, 1.0], &[1.0, 0.0], 1.0);
        assert!((d - 5f64.sqrt()).abs() < 1e-15);
    }
}
