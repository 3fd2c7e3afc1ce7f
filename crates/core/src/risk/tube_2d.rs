//! Two dimensions: `P = ∫₀^{2π} g(θ) dθ` with `g(θ) = P(|Y| ∈ U(θ))/(2π)`,
//! `U(θ)` the radii where the ray of direction `θ` is in the tube.
//!
//! `g` is analytic except where a ray is tangent to the tube's boundary (a
//! square-root onset, or a jump when the ray runs along a flat side) and
//! where it passes a corner of the union (a kink). Tangent rays from the
//! mean touch the tube's boundary at a tangent point of one of its balls
//! (the boundary is made of ball arcs and flat sides, which a ray from the
//! mean can only touch along their own line, again at a ball's tangent
//! point), so the singular directions are the ball tangents `θ_c ± asin(R/D)`
//! whose tangent point is not strictly inside another capsule. They are the
//! panel ends; corners are left to the adaptive bisection.

use super::geometry::Tube;
use super::quadrature::{Estimate, Integrand, Sample, Target, integrate, sort_dedup, start_panels};
use super::rays::{Intervals, item_interval, radial_mass_2d};
use super::{RiskError, TubeOptions};
use std::f64::consts::{FRAC_PI_4, PI, TAU};

/// The directions a primitive's rays can take: `centre ± half_width`
/// (everything when `half_width ≥ π`).
#[derive(Debug, Clone, Copy)]
struct Cone {
    centre: f64,
    half_width: f64,
}

impl Cone {
    fn of(centre: [f64; 2], bounding_radius: f64) -> Self {
        let distance = centre[0].hypot(centre[1]);
        if distance <= bounding_radius {
            Self {
                centre: 0.0,
                half_width: PI,
            }
        } else {
            Self {
                centre: centre[1].atan2(centre[0]),
                half_width: (bounding_radius / distance).asin(),
            }
        }
    }

    /// Whether the cone meets the directions `[a, b]` (`b − a ≤ 2π`).
    #[inline]
    fn meets(&self, a: f64, b: f64) -> bool {
        if self.half_width >= PI {
            return true;
        }
        let mid = 0.5 * (a + b);
        let offset = self.centre - mid;
        let wrapped = offset - TAU * (offset / TAU).round();
        wrapped.abs() <= self.half_width + 0.5 * (b - a) + 1e-12
    }
}

struct Rays2<'a> {
    tube: &'a Tube<2>,
    /// Cones of the balls, then of the cylinders.
    cones: Vec<Cone>,
    intervals: Intervals,
    rays: usize,
    max_rays: usize,
}

impl Integrand for Rays2<'_> {
    type Context = Vec<u32>;

    fn restrict(&self, parent: &Vec<u32>, a: f64, b: f64) -> Vec<u32> {
        parent
            .iter()
            .copied()
            .filter(|&id| self.cones[id as usize].meets(a, b))
            .collect()
    }

    fn exact(&self, context: &Vec<u32>, a: f64, b: f64) -> Option<(f64, f64)> {
        context.is_empty().then(|| (0.0, (b - a) / TAU))
    }

    fn sample(&mut self, theta: f64, context: &Vec<u32>) -> Result<Sample, RiskError> {
        self.rays += 1;
        let u = [theta.cos(), theta.sin()];
        self.intervals.clear();
        for &id in context {
            if let Some((lo, hi)) = item_interval(self.tube, id as usize, &u) {
                self.intervals.insert(lo, hi);
            }
        }
        let (inside, outside) = radial_mass_2d(self.intervals.spans());
        Ok(Sample {
            inside: inside / TAU,
            outside: outside / TAU,
            error: 0.0,
        })
    }

    fn exhausted(&self) -> bool {
        self.rays >= self.max_rays
    }
}

/// `(P, 1 − P)` of the standardised 2-D tube, and the rays cast.
pub(crate) fn integrate_2d(
    tube: &Tube<2>,
    options: &TubeOptions,
    floor: f64,
) -> Result<(Estimate, usize), RiskError> {
    let r = tube.radius;
    let mut cones = Vec::with_capacity(tube.balls.len() + tube.cylinders.len());
    let mut breaks = Vec::new();
    for ball in &tube.balls {
        cones.push(Cone::of(ball.centre, r));
        if ball.excess > 0.0 {
            let centre = ball.centre[1].atan2(ball.centre[0]);
            let half = (r / ball.distance).asin();
            let reach = ball.excess.sqrt();
            for theta in [centre - half, centre + half] {
                let p = [reach * theta.cos(), reach * theta.sin()];
                if !tube.hidden(&p, ball.capsule) {
                    breaks.push(theta.rem_euclid(TAU));
                }
            }
        }
    }
    for cylinder in &tube.cylinders {
        let capsule = &tube.capsules[cylinder.capsule];
        let half = 0.5 * capsule.length;
        let mid = [
            capsule.start[0] + half * capsule.direction[0],
            capsule.start[1] + half * capsule.direction[1],
        ];
        cones.push(Cone::of(mid, half.hypot(r)));
    }
    sort_dedup(&mut breaks, 1e-13);
    let all: Vec<u32> = (0..cones.len() as u32).collect();
    let mut rays = Rays2 {
        tube,
        cones,
        intervals: Intervals::default(),
        rays: 0,
        max_rays: options.max_rays,
    };
    let (lo, singular) = match breaks.first() {
        Some(&first) => (first, true),
        None => (0.0, false),
    };
    let shifted: Vec<f64> = breaks.iter().skip(1).copied().collect();
    let start = start_panels(
        lo,
        lo + TAU,
        &shifted,
        singular,
        singular,
        FRAC_PI_4,
        |a, b| rays.restrict(&all, a, b),
    );
    let target = Target {
        relative: options.relative_tolerance,
        floor,
        max_panels: options.max_panels,
    };
    let estimate = integrate(&mut rays, start, target)?;
    Ok((estimate, rays.rays))
}
