//! The solver behind [`super::tube_probability_with`]: the nearest
//! segment and polar frame, the choice between Voronoi pieces and rays, the
//! ray tolerance ladder, and the mass sums of each method.

use super::*;

/// Distance from the origin to the polyline and the index of the nearest
/// segment (`0` for a one-point path).
fn nearest<const D: usize>(points: &[[f64; D]]) -> (f64, usize) {
    if points.len() == 1 {
        return (geometry::norm(&points[0]), 0);
    }
    let origin = [0.0; D];
    let mut best = (f64::INFINITY, 0);
    for (k, pair) in points.windows(2).enumerate() {
        let d = Capsule::new(pair[0], pair[1]).distance_squared(&origin);
        if d < best.0 {
            best = (d, k);
        }
    }
    (best.0.sqrt(), best.1)
}

/// An orthonormal frame `(e1, e2, e3)` with `e3` along the path near the
/// mean (the first segment of positive length from the nearest outwards),
/// so that the tube there runs along meridians.
fn polar_frame(points: &[[f64; 3]], nearest_segment: usize) -> [[f64; 3]; 3] {
    let segments = points.len().saturating_sub(1);
    let mut axis = [0.0, 0.0, 1.0];
    'search: for offset in 0..segments {
        for k in [
            nearest_segment.checked_sub(offset),
            Some(nearest_segment + offset),
        ]
        .into_iter()
        .flatten()
        {
            if k < segments {
                let d = geometry::sub(&points[k + 1], &points[k]);
                let length = geometry::norm(&d);
                if length > 0.0 {
                    axis = geometry::scale(1.0 / length, &d);
                    break 'search;
                }
            }
        }
    }
    // The coordinate axis least aligned with e3 completes the frame.
    let mut helper = [0.0; 3];
    let smallest = (0..3)
        .min_by(|&i, &j| axis[i].abs().total_cmp(&axis[j].abs()))
        .unwrap_or(0);
    helper[smallest] = 1.0;
    let e1 = geometry::add_scaled(&helper, -geometry::dot(&helper, &axis), &axis);
    let e1 = geometry::scale(1.0 / geometry::norm(&e1), &e1);
    let e2 = [
        axis[1] * e1[2] - axis[2] * e1[1],
        axis[2] * e1[0] - axis[0] * e1[2],
        axis[0] * e1[1] - axis[1] * e1[0],
    ];
    [e1, e2, axis]
}

pub(super) fn solve<const N: usize, const D: usize>(
    path: &[SVector<f64, N>],
    radius: f64,
    mean: &SVector<f64, N>,
    variance: f64,
    options: &TubeOptions,
) -> Result<TubeProbability, RiskError>
where
    Tube<D>: DirectionIntegral,
    Pieces<D>: PieceMasses,
{
    // Coordinates relative to the mean; consecutive points closer than
    // 1e-12 R are merged (the tube moves by less than that).
    let mut points: Vec<[f64; D]> = Vec::with_capacity(path.len());
    for q in path {
        let mut p = [0.0; D];
        for (j, x) in p.iter_mut().enumerate() {
            *x = q[j] - mean[j];
        }
        if points
            .last()
            .is_some_and(|last| geometry::norm(&geometry::sub(&p, last)) <= 1e-12 * radius)
        {
            continue;
        }
        points.push(p);
    }
    let (distance, nearest_segment) = nearest(&points);
    let inside = distance <= radius;
    if radius == 0.0 {
        return Ok(exact(false));
    }
    let std_dev = variance.sqrt();
    if std_dev == 0.0 || !(radius / std_dev).is_finite() || !(distance / std_dev).is_finite() {
        return Ok(exact(inside));
    }
    let r = radius / std_dev;
    let d = distance / std_dev;
    let ball = collision_probability(D as u32, d, r, 1.0)?;
    if points.len() == 1 {
        return Ok(TubeProbability {
            probability: ball.probability,
            complement: ball.complement,
            error_estimate: 0.0,
            rays: 0,
        });
    }
    // Rigorous lower bounds: the ball around the nearest path point is in
    // the tube; outside, the ball around the mean misses it.
    let lower_p = ball.probability;
    let lower_q = if d > r {
        collision_probability(D as u32, 0.0, d - r, 1.0)?.probability
    } else {
        0.0
    };
    let lower = if inside { 0.0 } else { lower_p.min(lower_q) };
    let capsules = (points.len() - 1) as f64;
    let first_threshold = CULL_RELATIVE * if inside { lower_p } else { lower } / capsules;

    // The fast exact method where the path is a clean strip.
    let mut threshold = first_threshold;
    let mut relative = options.relative_tolerance;
    for _ in 0..6 {
        if options.method == TubeMethod::Rays {
            break;
        }
        let Some(pieces) = pieces::decompose(&points, radius, std_dev, threshold) else {
            break;
        };
        let items = (pieces.pieces.len() + pieces.wedges.len()).max(1) as f64;
        let accuracy = Accuracy {
            relative,
            floor: 0.1 * options.relative_tolerance * lower_p / items,
        };
        let (mass, error, converged) = pieces.masses(accuracy);
        let probability = mass.clamp(0.0, 1.0);
        let complement = 1.0 - probability;
        let small = probability.min(complement);
        let retry = CULL_RELATIVE * small / capsules;
        if pieces.culled_mass > 1e2 * CULL_RELATIVE * small && retry < 0.5 * threshold {
            threshold = retry;
            continue;
        }
        if inside && complement < 1e-8 {
            // 1 − P from the sum has lost its relative accuracy: rays sum
            // the complement directly.
            break;
        }
        let error_estimate = error + pieces.culled_mass;
        if error > options.relative_tolerance * small && relative > 1e-15 && converged {
            // Each item met `relative` of its own mass; 1 − P is the
            // smaller side: ask more of every item.
            relative = (0.5 * relative * small / probability.max(small)).max(1e-15);
            continue;
        }
        if !converged && error_estimate > FAILURE_ERROR {
            break;
        }
        return Ok(TubeProbability {
            probability,
            complement,
            error_estimate,
            rays: 0,
        });
    }

    // The general method: rays from the mean.
    if D == 3 {
        let mut as3: Vec<[f64; 3]> = points
            .iter()
            .map(|p| [p[0], p[1], p.get(2).copied().unwrap_or(0.0)])
            .collect();
        let frame = polar_frame(&as3, nearest_segment);
        for p in &mut as3 {
            *p = [
                geometry::dot(&frame[0], p),
                geometry::dot(&frame[1], p),
                geometry::dot(&frame[2], p),
            ];
        }
        for (p, q) in points.iter_mut().zip(&as3) {
            p.copy_from_slice(&q[..D]);
        }
    }
    // Tolerances from 1e-4 down to the one asked, a hundredfold at a time,
    // each with the whole ray budget: the last run that converged stands
    // (the kinks make the cost grow fast as the tolerance shrinks).
    let asked = options.relative_tolerance;
    let mut ladder = vec![asked];
    while ladder.last().is_some_and(|&t| t < 1e-4) {
        let next = ladder.last().map_or(asked, |t| (t * 100.0).min(1e-4));
        ladder.push(next);
    }
    ladder.reverse();
    let mut best: Option<TubeProbability> = None;
    for relative in ladder {
        let options = TubeOptions {
            relative_tolerance: relative / RAY_SAFETY,
            ..*options
        };
        match rays_at(
            &points,
            radius,
            std_dev,
            first_threshold,
            lower,
            capsules,
            &options,
        )? {
            (result, true) => best = Some(result),
            (result, false) => {
                if best.is_none() {
                    if result.error_estimate > FAILURE_ERROR {
                        return Err(RiskError::NoConvergence {
                            probability: result.probability,
                            error_estimate: result.error_estimate,
                            panels: result.rays,
                        });
                    }
                    best = Some(result);
                }
                break;
            }
        }
    }
    best.ok_or(RiskError::NoConvergence {
        probability: f64::NAN,
        error_estimate: f64::INFINITY,
        panels: 0,
    })
}

/// One ray quadrature at `options` (its tolerance already divided by
/// [`RAY_SAFETY`]), with the culling threshold lowered as needed; the flag
/// says whether it converged.
fn rays_at<const D: usize>(
    points: &[[f64; D]],
    radius: f64,
    std_dev: f64,
    first_threshold: f64,
    lower: f64,
    capsules: f64,
    options: &TubeOptions,
) -> Result<(TubeProbability, bool), RiskError>
where
    Tube<D>: DirectionIntegral,
{
    let floor = 1e-300;
    let mut threshold = first_threshold;
    for attempt in 0..5 {
        let tube = Tube::<D>::new(
            points,
            radius,
            std_dev,
            if attempt == 4 { 0.0 } else { threshold },
        );
        if tube.capsules.is_empty() {
            let result = TubeProbability {
                probability: 0.0,
                complement: 1.0,
                error_estimate: tube.culled_mass,
                rays: 0,
            };
            return Ok((result, true));
        }
        let (estimate, rays) = tube.integrate(options, floor, lower)?;
        let small = estimate.inside.min(estimate.outside).max(0.0);
        let retry = CULL_RELATIVE * small / capsules;
        if attempt < 4 && tube.culled_mass > 1e2 * CULL_RELATIVE * small && retry < 0.5 * threshold
        {
            threshold = retry;
            continue;
        }
        let result = TubeProbability {
            probability: estimate.inside.clamp(0.0, 1.0),
            complement: estimate.outside.clamp(0.0, 1.0),
            error_estimate: RAY_SAFETY * estimate.error + tube.culled_mass,
            rays,
        };
        return Ok((result, estimate.converged));
    }
    Err(RiskError::NoConvergence {
        probability: f64::NAN,
        error_estimate: f64::INFINITY,
        panels: 0,
    })
}

/// The summed piece masses of a decomposition of one dimension.
pub(super) trait PieceMasses {
    /// `(Σ mass, Σ error, all converged)`.
    fn masses(&self, accuracy: Accuracy) -> (f64, f64, bool);
}

/// Sums the `(bound, value)` of every piece and wedge (Neumaier summation);
/// bounds of items that were not integrated count as error.
fn sum_masses<P, W>(
    pieces: &[P],
    wedges: &[W],
    piece: impl Fn(&P) -> (f64, smooth::Value),
    wedge: impl Fn(&W) -> (f64, smooth::Value),
) -> (f64, f64, bool) {
    let mut sum = 0.0;
    let mut compensation = 0.0;
    let mut error = 0.0;
    let mut converged = true;
    for (bound, value) in pieces.iter().map(piece).chain(wedges.iter().map(wedge)) {
        error += bound;
        // Neumaier summation: many small terms.
        let t = sum + value.value;
        if sum.abs() >= value.value.abs() {
            compensation += (sum - t) + value.value;
        } else {
            compensation += (value.value - t) + sum;
        }
        sum = t;
        error += value.error;
        converged &= value.converged;
    }
    (sum + compensation, error, converged)
}

/// `(bound, value)`: the bound alone when it is below `skip`.
fn bounded(bound: f64, skip: f64, value: impl FnOnce() -> smooth::Value) -> (f64, smooth::Value) {
    if bound <= skip {
        (
            bound,
            smooth::Value {
                value: 0.0,
                error: 0.0,
                converged: true,
            },
        )
    } else {
        (0.0, value())
    }
}

/// The masses of `pieces` with the per-dimension integrals `piece_mass`
/// and `wedge_mass`; an item whose upper bound is below `0.1·accuracy.floor`
/// is not integrated (its bound is added to the error instead).
fn masses_with<const D: usize>(
    pieces: &Pieces<D>,
    accuracy: Accuracy,
    piece_mass: fn(&pieces::Piece<D>, f64, Accuracy) -> smooth::Value,
    wedge_mass: fn(&pieces::Wedge<D>, f64, Accuracy) -> smooth::Value,
) -> (f64, f64, bool) {
    let r = pieces.radius;
    let skip = 0.1 * accuracy.floor;
    sum_masses(
        &pieces.pieces,
        &pieces.wedges,
        |p| {
            bounded(piece_mass::piece_bound(p, r), skip, || {
                piece_mass(p, r, accuracy)
            })
        },
        |w| {
            bounded(piece_mass::wedge_bound(w, r), skip, || {
                wedge_mass(w, r, accuracy)
            })
        },
    )
}

impl PieceMasses for Pieces<2> {
    fn masses(&self, accuracy: Accuracy) -> (f64, f64, bool) {
        masses_with(self, accuracy, piece_mass::piece_2d, piece_mass::wedge_2d)
    }
}

impl PieceMasses for Pieces<3> {
    fn masses(&self, accuracy: Accuracy) -> (f64, f64, bool) {
        masses_with(self, accuracy, piece_mass::piece_3d, piece_mass::wedge_3d)
    }
}

/// The direction quadrature of a standardised tube of one dimension.
pub(super) trait DirectionIntegral {
    /// `(P, 1 − P)` estimate and the rays cast.
    fn integrate(
        &self,
        options: &TubeOptions,
        floor: f64,
        lower: f64,
    ) -> Result<(Estimate, usize), RiskError>;
}

impl DirectionIntegral for Tube<2> {
    fn integrate(
        &self,
        options: &TubeOptions,
        floor: f64,
        _lower: f64,
    ) -> Result<(Estimate, usize), RiskError> {
        tube_2d::integrate_2d(self, options, floor)
    }
}

impl DirectionIntegral for Tube<3> {
    fn integrate(
        &self,
        options: &TubeOptions,
        floor: f64,
        lower: f64,
    ) -> Result<(Estimate, usize), RiskError> {
        tube_3d::integrate_3d(self, options, floor, lower)
    }
}
