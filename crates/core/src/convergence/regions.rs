//! Δ-regions and the free world as **star-shaped sets** (beliefs with a
//! full covariance, docs/math.md §6.1 and docs/covariance.md).
//!
//! The rule. Obstacle `i`'s Δ-region is `{q : β_i(q) ≤ 0}` and the free
//! world is `{q : β_0(q) > 0}`, with the field's own `β`
//! ([`PnfField::beta`], floored covariances included), so these are exactly
//! the sets the field is built on. For `X ~ N(g, Σ)` the probability
//! `P(|X| ≤ R)` is non-increasing along every ray `g = t u`, `t ≥ 0`
//! (Anderson's theorem, 1955: the ball is convex and symmetric about 0 and
//! the centred Gaussian density is symmetric and unimodal). Hence each
//! Δ-region is star-shaped about its belief mean and the free world about
//! the world centre, every ray from the centre crosses the boundary once,
//! and the boundary is the radial function `r(u)`: the root of `β` along
//! the ray (bracketed, then Brent). With isotropic beliefs `r(u)` is the
//! ball radius of [`level_radius`](crate::threshold::level_radius); the
//! isotropic check keeps its closed-form path and never comes here.
//!
//! Extremes over a boundary (the region's smallest and largest extent, the
//! smallest `β_j` on `∂A_i` for the overlap test, the smallest `β_0` on
//! `∂A_i` for the boundary test) are **numerical**: the function of the
//! direction is sampled at [`DIRECTIONS_2D`] equally spaced angles (2-D) or
//! [`DIRECTIONS_3D`] Fibonacci directions (3-D), and the best
//! [`REFINED`] local extremes are refined by a pattern search on the unit
//! sphere (steps halved from the sampling spacing to `1e-9` rad). A
//! touching narrower than the sampling that the refinement does not reach
//! can be missed; the radial functions are smooth (the β are analytic in
//! `q`), and the covariances the field uses have every eigenvalue at least
//! `(κR_i)²`, which bounds how sharp a region's corners can be.
//!
//! Why the overlap test is on the boundary. `β_j` has no interior minimum on
//! `A_i` away from `q_j` (it is strictly increasing along rays from `q_j`),
//! so `A_i ∩ A_j ≠ ∅` exactly when `q_j ∈ A_i`, `q_i ∈ A_j` or `β_j ≤ 0`
//! somewhere on `∂A_i`. Likewise `A_i` lies inside the free world exactly
//! when `β_0 > 0` on all of `∂A_i` (the free world is star-shaped, so it
//! holds every point enclosed by a closed surface it holds).

use crate::field::{FieldError, NavigationField, PnfField};
use crate::roots::{RootFailure, brent};
use nalgebra::SVector;
use std::cell::OnceCell;

/// Directions sampled on a 2-D boundary.
pub const DIRECTIONS_2D: usize = 256;
/// Directions sampled on a 3-D boundary.
pub const DIRECTIONS_3D: usize = 512;
/// Local extremes of the samples refined by the pattern search.
pub const REFINED: usize = 3;
/// Smallest pattern-search step (rad).
const SMALLEST_STEP: f64 = 1e-9;
/// Most pattern-search rounds per start (each tries `2(N − 1)` moves).
const MAX_MOVES: usize = 400;

/// A star-shaped set of a field: a Δ-region or the free world. Its
/// boundary, sampled at the module's directions, is computed once (on
/// first use) and shared by every extreme asked of it.
#[derive(Debug, Clone)]
pub struct StarRegion<'a, const N: usize> {
    field: &'a PnfField<N>,
    /// The field term (0: workspace, `i + 1`: obstacle `i`).
    term: usize,
    /// The centre the set is star-shaped about.
    centre: SVector<f64, N>,
    /// A length scale to start the bracket from.
    scale: f64,
    /// `(u, r(u))` at the sampled directions.
    samples: OnceCell<Vec<(SVector<f64, N>, f64)>>,
}

/// A point on a boundary where a function of it is extreme.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundaryExtreme<const N: usize> {
    /// The extreme value found.
    pub value: f64,
    /// The boundary point where it is taken.
    pub point: SVector<f64, N>,
}

impl<'a, const N: usize> StarRegion<'a, N> {
    /// Obstacle `i`'s Δ-region, or `None` when it is empty (`β_i > 0` at
    /// the mean, where `p_i` is largest).
    pub fn obstacle(field: &'a PnfField<N>, i: usize) -> Result<Option<Self>, FieldError> {
        let scene = field.scene();
        let centre = scene.obstacles[i].mean;
        if field.beta(i + 1, &centre)? > 0.0 {
            return Ok(None);
        }
        let spread = scene
            .offset_covariance(i)
            .map_or_else(
                || {
                    let o = &scene.obstacles[i];
                    (scene.robot.std * scene.robot.std + o.std * o.std).sqrt()
                },
                |c| crate::field::envelope_std(&c),
            )
            .max(0.0);
        let scale = scene.robot.radius + scene.obstacles[i].radius + 3.0 * spread;
        Ok(Some(StarRegion {
            field,
            term: i + 1,
            centre,
            scale: scale.max(f64::MIN_POSITIVE),
            samples: OnceCell::new(),
        }))
    }

    /// The free world, or `None` when it is empty (`β_0 ≤ 0` at the world
    /// centre, where leaving is least likely).
    pub fn free_world(field: &'a PnfField<N>) -> Result<Option<Self>, FieldError> {
        let centre = SVector::<f64, N>::zeros();
        if field.beta(0, &centre)? <= 0.0 {
            return Ok(None);
        }
        let scene = field.scene();
        Ok(Some(StarRegion {
            field,
            term: 0,
            centre,
            scale: (scene.world_radius - scene.robot.radius).max(f64::MIN_POSITIVE),
            samples: OnceCell::new(),
        }))
    }

    /// The centre.
    pub fn centre(&self) -> SVector<f64, N> {
        self.centre
    }

    /// Whether `q` is in the set (closed Δ-region; open free world).
    pub fn contains(&self, q: &SVector<f64, N>) -> Result<bool, FieldError> {
        let beta = self.field.beta(self.term, q)?;
        Ok(if self.term == 0 {
            beta > 0.0
        } else {
            beta <= 0.0
        })
    }

    fn name(&self) -> String {
        if self.term == 0 {
            "the free world".to_string()
        } else {
            format!("obstacles[{}]'s Δ-region", self.term - 1)
        }
    }

    /// `r(u)`: the distance from the centre to the boundary along the unit
    /// direction `u` (the module's rule).
    pub fn radius_along(&self, u: &SVector<f64, N>) -> Result<f64, FieldError> {
        // h < 0 inside, > 0 outside, increasing in r.
        let sign = if self.term == 0 { -1.0 } else { 1.0 };
        let h = |r: f64| -> Result<f64, FieldError> {
            Ok(sign * self.field.beta(self.term, &(self.centre + u * r))?)
        };
        let failure = |reason: &'static str| FieldError::RegionBoundary {
            region: self.name(),
            direction: u.iter().copied().collect(),
            reason,
        };
        let h0 = h(0.0)?;
        if h0 == 0.0 {
            return Ok(0.0);
        }
        let mut lo = 0.0;
        let mut h_lo = h0;
        let mut hi = self.scale;
        let mut h_hi = h(hi)?;
        let mut doublings = 0;
        while h_hi <= 0.0 {
            lo = hi;
            h_lo = h_hi;
            hi *= 2.0;
            h_hi = h(hi)?;
            doublings += 1;
            if doublings > 1100 || !hi.is_finite() {
                return Err(failure("no point outside the set along the ray"));
            }
        }
        if h_lo > 0.0 {
            // The centre itself is outside (an empty set is filtered by the
            // constructors, so only rounding at the boundary gets here).
            return Ok(0.0);
        }
        brent(h, lo, hi, h_lo, h_hi, |f| match f {
            RootFailure::NoSignChange => failure("no sign change in the bracket"),
            RootFailure::NoConvergence => failure("Brent's method did not converge"),
        })
    }

    /// The boundary point along `u`.
    pub fn boundary_point(&self, u: &SVector<f64, N>) -> Result<SVector<f64, N>, FieldError> {
        Ok(self.centre + u * self.radius_along(u)?)
    }

    /// `(u, r(u))` at the sampled directions, computed on first use.
    fn samples(&self) -> Result<&[(SVector<f64, N>, f64)], FieldError> {
        if self.samples.get().is_none() {
            let sampled = directions::<N>()
                .into_iter()
                .map(|u| Ok((u, self.radius_along(&u)?)))
                .collect::<Result<Vec<_>, FieldError>>()?;
            // Set only here, after the `get` above: cannot be full.
            let _ = self.samples.set(sampled);
        }
        Ok(self.samples.get().map_or(&[], Vec::as_slice))
    }

    /// The smallest value of `objective(boundary point)` over the boundary
    /// (numerical, module docs).
    pub fn minimum_on_boundary(
        &self,
        objective: impl Fn(&SVector<f64, N>) -> Result<f64, FieldError>,
    ) -> Result<BoundaryExtreme<N>, FieldError> {
        let value_at =
            |u: &SVector<f64, N>, r: f64| -> Result<(f64, SVector<f64, N>), FieldError> {
                let point = self.centre + u * r;
                Ok((objective(&point)?, point))
            };
        let (value, point) = self.minimize(value_at)?;
        Ok(BoundaryExtreme { value, point })
    }

    /// `(smallest, largest)` distance from the centre to the boundary
    /// (numerical, module docs).
    pub fn extent(&self) -> Result<(f64, f64), FieldError> {
        let (smallest, _) = self.minimize(|u, r| Ok((r, self.centre + u * r)))?;
        let (negated, _) = self.minimize(|u, r| Ok((-r, self.centre + u * r)))?;
        Ok((smallest, -negated))
    }

    /// The smallest `f(u, r(u)).0` over the boundary: at the cached
    /// samples, then refined from the [`REFINED`] best local minima by a
    /// pattern search (module docs). Returns the value and `f`'s point.
    fn minimize(
        &self,
        f: impl Fn(&SVector<f64, N>, f64) -> Result<(f64, SVector<f64, N>), FieldError>,
    ) -> Result<(f64, SVector<f64, N>), FieldError> {
        let samples = self.samples()?;
        let values = samples
            .iter()
            .map(|(u, r)| f(u, *r))
            .collect::<Result<Vec<_>, FieldError>>()?;
        let directions: Vec<SVector<f64, N>> = samples.iter().map(|(u, _)| *u).collect();
        refine(&directions, &values, |u| f(u, self.radius_along(u)?))
    }
}

/// The sampled directions: equally spaced angles (2-D), a Fibonacci
/// lattice (3-D); other dimensions have no full covariance and get the
/// coordinate axes and their opposites.
fn directions<const N: usize>() -> Vec<SVector<f64, N>> {
    let mut out = Vec::new();
    match N {
        2 => {
            for k in 0..DIRECTIONS_2D {
                let angle = std::f64::consts::TAU * k as f64 / DIRECTIONS_2D as f64;
                let mut u = SVector::<f64, N>::zeros();
                u[0] = angle.cos();
                u[1] = angle.sin();
                out.push(u);
            }
        }
        3 => {
            let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
            for k in 0..DIRECTIONS_3D {
                let z = 1.0 - (2.0 * k as f64 + 1.0) / DIRECTIONS_3D as f64;
                let ring = (1.0 - z * z).max(0.0).sqrt();
                let angle = golden * k as f64;
                let mut u = SVector::<f64, N>::zeros();
                u[0] = ring * angle.cos();
                u[1] = ring * angle.sin();
                u[2] = z;
                out.push(u);
            }
        }
        _ => {
            for axis in 0..N {
                for sign in [1.0, -1.0] {
                    let mut u = SVector::<f64, N>::zeros();
                    u[axis] = sign;
                    out.push(u);
                }
            }
        }
    }
    out
}

/// The angular spacing of [`directions`] (rad).
fn spacing<const N: usize>() -> f64 {
    match N {
        2 => std::f64::consts::TAU / DIRECTIONS_2D as f64,
        3 => (4.0 * std::f64::consts::PI / DIRECTIONS_3D as f64).sqrt(),
        _ => std::f64::consts::FRAC_PI_2,
    }
}

/// An orthonormal basis of the plane perpendicular to the unit `u`.
fn tangent_basis<const N: usize>(u: &SVector<f64, N>) -> Vec<SVector<f64, N>> {
    let mut basis: Vec<SVector<f64, N>> = Vec::with_capacity(N - 1);
    for axis in 0..N {
        let mut v = SVector::<f64, N>::zeros();
        v[axis] = 1.0;
        v -= u * u.dot(&v);
        for b in &basis {
            v -= b * b.dot(&v);
        }
        let norm = v.norm();
        if norm > 1e-6 {
            basis.push(v / norm);
        }
        if basis.len() + 1 == N {
            break;
        }
    }
    basis
}

/// The smallest of `values` (`(value, point)` at the unit `directions`),
/// refined from the [`REFINED`] best local minima of the samples by a
/// pattern search on `f` (module docs). Returns the value and its point.
fn refine<const N: usize>(
    directions: &[SVector<f64, N>],
    values: &[(f64, SVector<f64, N>)],
    f: impl Fn(&SVector<f64, N>) -> Result<(f64, SVector<f64, N>), FieldError>,
) -> Result<(f64, SVector<f64, N>), FieldError> {
    // Local minima of the samples: no better sample within 1.5 spacings.
    let spacing = spacing::<N>();
    let mut order: Vec<usize> = (0..directions.len()).collect();
    order.sort_by(|&a, &b| values[a].0.total_cmp(&values[b].0));
    let mut starts: Vec<usize> = Vec::new();
    for &index in &order {
        if starts.len() == REFINED {
            break;
        }
        let u = &directions[index];
        let is_local = order
            .iter()
            .take_while(|&&other| values[other].0 < values[index].0)
            .all(|&other| directions[other].dot(u) < (1.5 * spacing).cos());
        if is_local {
            starts.push(index);
        }
    }
    let mut best = values[order[0]];
    for start in starts {
        let mut u = directions[start];
        let (mut value, mut point) = values[start];
        let mut step = spacing;
        let mut moves = 0;
        while step > SMALLEST_STEP && moves < MAX_MOVES {
            moves += 1;
            let mut improved = false;
            for t in tangent_basis(&u) {
                for sign in [1.0, -1.0] {
                    let candidate = (u + t * (sign * step)).normalize();
                    let (v, p) = f(&candidate)?;
                    if v < value {
                        u = candidate;
                        value = v;
                        point = p;
                        improved = true;
                    }
                }
            }
            if !improved {
                step *= 0.5;
            }
        }
        if value < best.0 {
            best = (value, point);
        }
    }
    Ok(best)
}
