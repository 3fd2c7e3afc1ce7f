//! Three dimensions: `P = ∫₀^π sin θ ∫₀^{2π} h(u(θ, φ)) dφ dθ`, with
//! `h(u) = P(|Y| ∈ U(u))/(4π)` and `u(θ, φ) = (sin θ cos φ, sin θ sin φ,
//! cos θ)` in a frame whose polar axis is the direction of the segment
//! nearest the mean (so that near the mean the tube runs along meridians and
//! the outer integrand is smooth).
//!
//! `h` is analytic on the sphere except on the *silhouette* of the tube
//! (rays tangent to its boundary: a square-root onset) and where rays pass
//! an edge of the union (a kink). The silhouette of a capsule seen from the
//! mean is made of small circles (its end balls, `u·ĉ = cos ρ`,
//! `sin ρ = R/|c|`) and arcs of two great circles (the cylinder's contact
//! generators); only the parts whose tangent point is not strictly inside
//! another capsule matter.
//!
//! * Inner integral (a ring of constant `θ`): its crossings with those
//!   circles are in closed form; the exposed ones are the panel ends, so
//!   the inner integrand is analytic between them up to kinks.
//! * Outer integral: `I(θ)` has a kink where a ring becomes tangent to an
//!   exposed silhouette arc, i.e. at the polar angle of a silhouette
//!   extreme (`θ_c ± ρ` for a ball, the polar-extreme point of a generator's
//!   great circle when it lies on the arc); those and the poles are its
//!   panel ends.
//!
//! Both levels are adaptive; each ring is integrated to `1/20` of the
//! relative tolerance and its error enters the outer estimate.

use super::geometry::{Tube, add_scaled, dot, norm, scale};
use super::quadrature::{Estimate, Integrand, Sample, Target, integrate, sort_dedup, start_panels};
use super::rays::{Intervals, item_interval, radial_mass_3d};
use super::{RiskError, TubeOptions};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, FRAC_PI_8, PI, TAU};

const FOUR_PI: f64 = 2.0 * TAU;

/// Polar angle of a (not necessarily unit) direction.
#[inline]
fn polar(u: &[f64; 3]) -> f64 {
    u[0].hypot(u[1]).atan2(u[2])
}

#[inline]
fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline]
fn direction(sin_theta: f64, cos_theta: f64, phi: f64) -> [f64; 3] {
    let (s, c) = phi.sin_cos();
    [sin_theta * c, sin_theta * s, cos_theta]
}

/// The directions of a primitive's rays: a spherical cap.
#[derive(Debug, Clone, Copy)]
struct Cap {
    /// Unit axis.
    axis: [f64; 3],
    /// `cos` of the half-angle.
    cos_half: f64,
    /// The cap is the whole sphere.
    full: bool,
    /// Polar-angle range `[lo, hi]`.
    theta_lo: f64,
    theta_hi: f64,
}

/// Part of a ring (constant `θ`) in a cap.
#[derive(Debug, Clone, Copy)]
enum Arc {
    Full,
    Between(f64, f64),
}

impl Cap {
    fn of(centre: [f64; 3], bounding_radius: f64) -> Self {
        let distance = norm(&centre);
        if distance <= bounding_radius {
            return Self {
                axis: [0.0, 0.0, 1.0],
                cos_half: -1.0,
                full: true,
                theta_lo: 0.0,
                theta_hi: PI,
            };
        }
        let axis = scale(1.0 / distance, &centre);
        let sin_half = bounding_radius / distance;
        let half = sin_half.asin();
        let theta = polar(&axis);
        Self {
            axis,
            cos_half: ((1.0 - sin_half) * (1.0 + sin_half)).sqrt(),
            full: false,
            theta_lo: (theta - half).max(0.0),
            theta_hi: (theta + half).min(PI),
        }
    }

    #[inline]
    fn meets_band(&self, a: f64, b: f64) -> bool {
        self.theta_lo <= b + 1e-12 && self.theta_hi >= a - 1e-12
    }

    /// The part of the ring `θ` inside the cap (`None`: nothing).
    #[inline]
    fn ring(&self, sin_theta: f64, cos_theta: f64) -> Option<Arc> {
        if self.full {
            return Some(Arc::Full);
        }
        let planar = self.axis[0].hypot(self.axis[1]);
        let denominator = sin_theta * planar;
        let numerator = self.cos_half - cos_theta * self.axis[2];
        if denominator <= 1e-300 {
            return (numerator <= 1e-12).then_some(Arc::Full);
        }
        let kappa = numerator / denominator;
        if kappa <= -1.0 {
            return Some(Arc::Full);
        }
        if kappa > 1.0 + 1e-12 {
            return None;
        }
        let half = kappa.min(1.0).acos() + 1e-12;
        let centre = self.axis[1].atan2(self.axis[0]);
        Some(Arc::Between(centre - half, centre + half))
    }
}

impl Arc {
    /// Whether the arc meets `[a, b]` (`b − a ≤ 2π`).
    #[inline]
    fn meets(&self, a: f64, b: f64) -> bool {
        match *self {
            Arc::Full => true,
            Arc::Between(lo, hi) => {
                let centre = 0.5 * (lo + hi);
                let offset = centre - 0.5 * (a + b);
                let wrapped = offset - TAU * (offset / TAU).round();
                wrapped.abs() <= 0.5 * (hi - lo) + 0.5 * (b - a) + 1e-12
            }
        }
    }
}

/// A ball's silhouette circle `u·axis = cos ρ` and its tangent length.
#[derive(Debug, Clone, Copy)]
struct Circle {
    axis: [f64; 3],
    cos_rho: f64,
    sin_rho: f64,
    reach: f64,
    capsule: usize,
}

/// A cylinder's contact generator `contact + τ d`, `τ ∈ [lo, hi]`, and the
/// normal of its great circle.
#[derive(Debug, Clone, Copy)]
struct Generator {
    contact: [f64; 3],
    contact_norm: f64,
    direction: [f64; 3],
    normal: [f64; 3],
    lo: f64,
    hi: f64,
    capsule: usize,
}

impl Generator {
    /// The tangent point on the generator hit by the ray `u` (on the great
    /// circle), if it is on the finite generator.
    #[inline]
    fn tangent_point(&self, u: &[f64; 3]) -> Option<[f64; 3]> {
        let across = dot(u, &self.contact);
        if across <= 0.0 {
            return None;
        }
        let tau = self.contact_norm * self.contact_norm * dot(u, &self.direction) / across;
        (tau >= self.lo && tau <= self.hi).then(|| add_scaled(&self.contact, tau, &self.direction))
    }
}

struct Rays3<'a> {
    tube: &'a Tube<3>,
    caps: Vec<Cap>,
    circles: Vec<Circle>,
    generators: Vec<Generator>,
    intervals: Intervals,
    ring: Vec<(u32, Arc)>,
    breaks: Vec<f64>,
    inner: Target,
    rays: usize,
    max_rays: usize,
}

struct Ring<'b> {
    tube: &'b Tube<3>,
    candidates: &'b [(u32, Arc)],
    sin_theta: f64,
    cos_theta: f64,
    intervals: &'b mut Intervals,
    rays: &'b mut usize,
    max_rays: usize,
}

impl Integrand for Ring<'_> {
    type Context = Vec<u32>;

    fn restrict(&self, parent: &Vec<u32>, a: f64, b: f64) -> Vec<u32> {
        parent
            .iter()
            .copied()
            .filter(|&k| self.candidates[k as usize].1.meets(a, b))
            .collect()
    }

    fn exact(&self, context: &Vec<u32>, a: f64, b: f64) -> Option<(f64, f64)> {
        context.is_empty().then(|| (0.0, (b - a) / FOUR_PI))
    }

    fn sample(&mut self, phi: f64, context: &Vec<u32>) -> Result<Sample, RiskError> {
        *self.rays += 1;
        let u = direction(self.sin_theta, self.cos_theta, phi);
        self.intervals.clear();
        for &k in context {
            let id = self.candidates[k as usize].0 as usize;
            if let Some((lo, hi)) = item_interval(self.tube, id, &u) {
                self.intervals.insert(lo, hi);
            }
        }
        let (inside, outside) = radial_mass_3d(self.intervals.spans());
        Ok(Sample {
            inside: inside / FOUR_PI,
            outside: outside / FOUR_PI,
            error: 0.0,
        })
    }

    fn exhausted(&self) -> bool {
        *self.rays >= self.max_rays
    }
}

impl Integrand for Rays3<'_> {
    type Context = Vec<u32>;

    fn restrict(&self, parent: &Vec<u32>, a: f64, b: f64) -> Vec<u32> {
        parent
            .iter()
            .copied()
            .filter(|&id| self.caps[id as usize].meets_band(a, b))
            .collect()
    }

    fn exact(&self, context: &Vec<u32>, a: f64, b: f64) -> Option<(f64, f64)> {
        context.is_empty().then(|| (0.0, 0.5 * (a.cos() - b.cos())))
    }

    fn sample(&mut self, theta: f64, context: &Vec<u32>) -> Result<Sample, RiskError> {
        let (sin_theta, cos_theta) = theta.sin_cos();
        let balls = self.tube.balls.len();
        self.ring.clear();
        self.breaks.clear();
        for &id in context {
            if let Some(arc) = self.caps[id as usize].ring(sin_theta, cos_theta) {
                self.ring.push((id, arc));
            }
        }
        if self.ring.is_empty() {
            return Ok(Sample {
                inside: 0.0,
                outside: 0.5 * sin_theta,
                error: 0.0,
            });
        }
        // Exposed silhouette crossings.
        for &(id, _) in &self.ring {
            let id = id as usize;
            if id < balls {
                let circle = &self.circles[id];
                if circle.reach > 0.0 {
                    crossings(
                        sin_theta,
                        cos_theta,
                        &circle.axis,
                        circle.cos_rho,
                        &mut |phi, u| {
                            let p = scale(circle.reach, u);
                            if !self.tube.hidden(&p, circle.capsule) {
                                self.breaks.push(phi);
                            }
                        },
                    );
                }
            } else {
                for generator in &self.generators[2 * (id - balls)..2 * (id - balls) + 2] {
                    if generator.contact_norm <= 0.0 {
                        continue;
                    }
                    crossings(
                        sin_theta,
                        cos_theta,
                        &generator.normal,
                        0.0,
                        &mut |phi, u| {
                            if let Some(p) = generator.tangent_point(u) {
                                if !self.tube.hidden(&p, generator.capsule) {
                                    self.breaks.push(phi);
                                }
                            }
                        },
                    );
                }
            }
        }
        let breaks = &mut self.breaks;
        let (lo, singular) = match breaks.iter().copied().reduce(f64::min) {
            Some(first) => (first, true),
            None => (0.0, false),
        };
        for x in breaks.iter_mut() {
            *x = lo + (*x - lo).rem_euclid(TAU);
        }
        sort_dedup(breaks, 1e-13);
        let mut ring = Ring {
            tube: self.tube,
            candidates: &self.ring,
            sin_theta,
            cos_theta,
            intervals: &mut self.intervals,
            rays: &mut self.rays,
            max_rays: self.max_rays,
        };
        let all: Vec<u32> = (0..ring.candidates.len() as u32).collect();
        let start = start_panels(
            lo,
            lo + TAU,
            breaks.get(1..).unwrap_or(&[]),
            singular,
            singular,
            FRAC_PI_4,
            |a, b| ring.restrict(&all, a, b),
        );
        let estimate = integrate(&mut ring, start, self.inner)?;
        Ok(Sample {
            inside: sin_theta * estimate.inside,
            outside: sin_theta * estimate.outside,
            error: sin_theta * estimate.error,
        })
    }

    fn exhausted(&self) -> bool {
        self.rays >= self.max_rays
    }
}

/// Calls `visit(φ, u(θ, φ))` for the (up to two) directions on the ring `θ`
/// with `u·axis = level`.
#[inline]
fn crossings(
    sin_theta: f64,
    cos_theta: f64,
    axis: &[f64; 3],
    level: f64,
    visit: &mut impl FnMut(f64, &[f64; 3]),
) {
    // sinθ·ρ_a·cos(φ − φ_a) + cosθ·a_z = level.
    let planar = axis[0].hypot(axis[1]);
    let amplitude = sin_theta * planar;
    if amplitude <= 1e-300 {
        return;
    }
    let kappa = (level - cos_theta * axis[2]) / amplitude;
    if !(-1.0..=1.0).contains(&kappa) {
        return;
    }
    let centre = axis[1].atan2(axis[0]);
    let half = kappa.acos();
    for phi in [centre - half, centre + half] {
        let u = direction(sin_theta, cos_theta, phi);
        visit(phi, &u);
    }
}

/// `(P, 1 − P)` of the standardised 3-D tube (already in the polar frame),
/// and the rays cast. `lower` is a lower bound on `min(P, 1 − P)` (or 0).
pub(crate) fn integrate_3d(
    tube: &Tube<3>,
    options: &TubeOptions,
    floor: f64,
    lower: f64,
) -> Result<(Estimate, usize), RiskError> {
    let r = tube.radius;
    let balls = tube.balls.len();
    let mut caps = Vec::with_capacity(balls + tube.cylinders.len());
    let mut circles = Vec::with_capacity(balls);
    let mut generators = Vec::with_capacity(2 * tube.cylinders.len());
    let mut outer_breaks = Vec::new();
    for ball in &tube.balls {
        caps.push(Cap::of(ball.centre, r));
        if ball.excess > 0.0 {
            let axis = scale(1.0 / ball.distance, &ball.centre);
            let sin_rho = r / ball.distance;
            let reach = ball.excess.sqrt();
            let circle = Circle {
                axis,
                cos_rho: reach / ball.distance,
                sin_rho,
                reach,
                capsule: ball.capsule,
            };
            // Polar extremes: on the meridian through the axis, ρ either way.
            let planar = axis[0].hypot(axis[1]);
            if planar > 1e-12 {
                let north = scale(1.0 / planar, &add_scaled(&[0.0, 0.0, 1.0], -axis[2], &axis));
                for sign in [1.0, -1.0] {
                    let u =
                        add_scaled(&scale(circle.cos_rho, &axis), sign * circle.sin_rho, &north);
                    if !tube.hidden(&scale(reach, &u), ball.capsule) {
                        outer_breaks.push(polar(&u));
                    }
                }
            } else {
                let theta = polar(&axis);
                let rho = sin_rho.asin();
                outer_breaks.push((theta - rho).abs());
                outer_breaks.push(PI - (PI - theta - rho).abs());
            }
            circles.push(circle);
        } else {
            circles.push(Circle {
                axis: [0.0, 0.0, 1.0],
                cos_rho: 1.0,
                sin_rho: 0.0,
                reach: 0.0,
                capsule: ball.capsule,
            });
        }
    }
    for cylinder in &tube.cylinders {
        let capsule = &tube.capsules[cylinder.capsule];
        let half = 0.5 * capsule.length;
        caps.push(Cap::of(
            add_scaled(&capsule.start, half, &capsule.direction),
            half.hypot(r),
        ));
        let h = cylinder.axis_distance;
        if cylinder.excess > 0.0 && h > r {
            let w = scale(1.0 / h, &cylinder.foot);
            let v = cross(&cylinder.direction, &w);
            let inward = h - r * (r / h);
            let sideways = r * ((1.0 - r / h) * (1.0 + r / h)).sqrt();
            for sign in [1.0, -1.0] {
                let contact = add_scaled(&scale(inward, &w), sign * sideways, &v);
                let contact_norm = norm(&contact);
                let normal = scale(1.0 / contact_norm, &cross(&contact, &cylinder.direction));
                let generator = Generator {
                    contact,
                    contact_norm,
                    direction: cylinder.direction,
                    normal,
                    lo: cylinder.axial_start,
                    hi: cylinder.axial_start + cylinder.length,
                    capsule: cylinder.capsule,
                };
                // Polar extremes of the great circle, if on the arc.
                let top = add_scaled(&[0.0, 0.0, 1.0], -normal[2], &normal);
                let top_norm = norm(&top);
                if top_norm <= 1e-12 {
                    // The great circle is the equator: the ring θ = π/2.
                    outer_breaks.push(FRAC_PI_2);
                } else {
                    for sign in [1.0, -1.0] {
                        let u = scale(sign / top_norm, &top);
                        if let Some(p) = generator.tangent_point(&u) {
                            if !tube.hidden(&p, cylinder.capsule) {
                                outer_breaks.push(polar(&u));
                            }
                        }
                    }
                }
                generators.push(generator);
            }
        } else {
            for _ in 0..2 {
                generators.push(Generator {
                    contact: [0.0; 3],
                    contact_norm: 0.0,
                    direction: cylinder.direction,
                    normal: [0.0, 0.0, 1.0],
                    lo: 0.0,
                    hi: 0.0,
                    capsule: cylinder.capsule,
                });
            }
        }
    }
    sort_dedup(&mut outer_breaks, 1e-13);
    let relative = options.relative_tolerance / 20.0;
    let mut rays = Rays3 {
        tube,
        caps,
        circles,
        generators,
        intervals: Intervals::default(),
        ring: Vec::new(),
        breaks: Vec::new(),
        inner: Target {
            relative,
            floor: floor.max(0.5 * relative * lower),
            max_panels: options.max_panels / 8 + 16,
        },
        rays: 0,
        max_rays: options.max_rays,
    };
    let all: Vec<u32> = (0..rays.caps.len() as u32).collect();
    let start = start_panels(0.0, PI, &outer_breaks, true, true, FRAC_PI_8, |a, b| {
        rays.restrict(&all, a, b)
    });
    let target = Target {
        relative: options.relative_tolerance,
        floor,
        max_panels: options.max_panels / 8 + 16,
    };
    let estimate = integrate(&mut rays, start, target)?;
    Ok((estimate, rays.rays))
}
