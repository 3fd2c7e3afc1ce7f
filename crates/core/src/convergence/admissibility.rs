//! Part 1 of the convergence check, **admissibility** (docs/math.md §6.1).
//!
//! The rule: obstacle `i`'s Δ-region is the ball `|q − q_i| ≤ r_i^Δ` where
//! `p_i ≥ ℓ_i`, `r_i^Δ` the root of `F_n(r; R_i, s_i²) = ℓ_i`
//! ([`level_radius`]; no region if `F_n(0) < ℓ_i`, the obstacle never
//! binds). The free world is `|q| < ρ_f` with `Q_in(ρ_f) = Δ_0`
//! ([`complement_level_radius`]; empty if `Q_in(0) > Δ_0`). A scene is
//! admissible when the start and the target are inside `ρ_f` and outside
//! every region, the regions are pairwise disjoint
//! (`|q_i − q_j| > r_i^Δ + r_j^Δ`) and none reaches the boundary
//! (`|q_i| + r_i^Δ < ρ_f`). In both threshold modes `p_i` decreases with
//! the distance, so these balls are exactly the complement of the free set.
//! Every violated condition is reported, not only the first.
//!
//! **Beliefs with a full covariance.** Then a Δ-region is no ball (a
//! roughly elliptical, in general non-convex set whose boundary has no
//! closed form), and the rule above is applied to the sets themselves: the
//! Δ-regions `{β_i ≤ 0}` and the free world `{β_0 > 0}` are star-shaped
//! about their centres ([`super::regions`]), membership of the start and
//! the target is the sign of `β` there, two regions overlap when one
//! holds the other's mean or the smallest `β_j` on `∂A_i` is `≤ 0`, and a
//! region reaches the workspace boundary when the smallest `β_0` on its
//! boundary is `≤ 0` (numerical extremes over the boundary, see there).
//! [`Admissibility::region_extents`] then holds each region's smallest and
//! largest distance from its mean, `region_radii` the largest.

use super::radius_and_variance;
use super::regions::StarRegion;
use crate::field::{FieldError, NavigationField, PnfField};
use crate::threshold::{complement_level_radius, level_radius};
use nalgebra::SVector;

/// One failed admissibility condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AdmissibilityIssue {
    /// Even the world centre has `Q_in(0) > Δ_0`: the free set is empty.
    EmptyFreeWorld,
    /// The start is in obstacle `obstacle`'s Δ-region.
    StartInRegion {
        /// Obstacle index.
        obstacle: usize,
    },
    /// The target is in obstacle `obstacle`'s Δ-region.
    TargetInRegion {
        /// Obstacle index.
        obstacle: usize,
    },
    /// The start is not inside the free world `|q| < ρ_f`.
    StartOutsideWorld,
    /// The target is not inside the free world `|q| < ρ_f`.
    TargetOutsideWorld,
    /// Two Δ-regions intersect.
    RegionsOverlap {
        /// First obstacle index.
        first: usize,
        /// Second obstacle index.
        second: usize,
    },
    /// A Δ-region reaches the workspace boundary `|q| = ρ_f`.
    RegionTouchesBoundary {
        /// Obstacle index.
        obstacle: usize,
    },
}

/// Admissibility of a scene (part 1 of the check, see [`admissibility`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Admissibility {
    /// `r_i^Δ` per obstacle (`None`: the obstacle never binds).
    pub region_radii: Vec<Option<f64>>,
    /// `ρ_f` (`None`: empty free world); with a full covariance the
    /// largest distance of the free world's boundary from the centre.
    pub free_world_radius: Option<f64>,
    /// `(smallest, largest)` distance of each Δ-region's boundary from its
    /// mean (both `r_i^Δ` for a ball).
    pub region_extents: Vec<Option<(f64, f64)>>,
    /// The same for the free world's boundary from the world centre.
    pub free_world_extent: Option<(f64, f64)>,
    /// Every violated condition (empty when admissible).
    pub issues: Vec<AdmissibilityIssue>,
    /// The start that was checked (for messages).
    pub start: Vec<f64>,
    /// The target (for messages).
    pub target: Vec<f64>,
    /// The obstacle belief means (for messages).
    pub obstacle_means: Vec<Vec<f64>>,
}

impl Admissibility {
    /// The report from the extents (the radii are their largest values)
    /// and the issues found, with the positions messages need.
    fn new<const N: usize>(
        scene: &crate::field::Scene<N>,
        start: &SVector<f64, N>,
        region_extents: Vec<Option<(f64, f64)>>,
        free_world_extent: Option<(f64, f64)>,
        issues: Vec<AdmissibilityIssue>,
    ) -> Self {
        Admissibility {
            region_radii: region_extents.iter().map(|e| e.map(|e| e.1)).collect(),
            free_world_radius: free_world_extent.map(|e| e.1),
            region_extents,
            free_world_extent,
            issues,
            start: start.iter().copied().collect(),
            target: scene.target.iter().copied().collect(),
            obstacle_means: scene
                .obstacles
                .iter()
                .map(|o| o.mean.iter().copied().collect())
                .collect(),
        }
    }

    /// Whether no condition is violated.
    pub fn is_admissible(&self) -> bool {
        self.issues.is_empty()
    }
}

/// Part 1 for a built field and a start point: the Δ-region radii, the
/// free-world radius and every violated condition (the rule in the
/// [module docs](crate::convergence)). Fails if `start` is not finite or a
/// radius cannot be solved (not observed).
pub fn admissibility<const N: usize>(
    field: &PnfField<N>,
    start: &SVector<f64, N>,
) -> Result<Admissibility, FieldError> {
    crate::field::check_query(start)?;
    let scene = field.scene();
    if !scene.is_isotropic() {
        return star_admissibility(field, start);
    }
    let dimension = N as u32;
    let robot_variance = scene.robot.std * scene.robot.std;
    let mut issues = Vec::new();
    let free_world_radius = complement_level_radius(
        dimension,
        scene.world_radius - scene.robot.radius,
        robot_variance,
        field.workspace_level(),
    )?;
    let levels = field.obstacle_levels();
    let mut region_radii = Vec::with_capacity(levels.len());
    for (i, level) in levels.iter().enumerate() {
        let (radius, variance) = radius_and_variance(scene, i);
        region_radii.push(level_radius(dimension, radius, variance, *level)?);
    }
    match free_world_radius {
        None => issues.push(AdmissibilityIssue::EmptyFreeWorld),
        Some(rho) => {
            if start.norm() >= rho {
                issues.push(AdmissibilityIssue::StartOutsideWorld);
            }
            if scene.target.norm() >= rho {
                issues.push(AdmissibilityIssue::TargetOutsideWorld);
            }
        }
    }
    for (i, radius) in region_radii.iter().enumerate() {
        let Some(r) = radius else { continue };
        let center = scene.obstacles[i].mean;
        if (start - center).norm() <= *r {
            issues.push(AdmissibilityIssue::StartInRegion { obstacle: i });
        }
        if (scene.target - center).norm() <= *r {
            issues.push(AdmissibilityIssue::TargetInRegion { obstacle: i });
        }
        if free_world_radius.is_some_and(|rho| center.norm() + r >= rho) {
            issues.push(AdmissibilityIssue::RegionTouchesBoundary { obstacle: i });
        }
        for (j, other) in region_radii.iter().enumerate().skip(i + 1) {
            let Some(s) = other else { continue };
            if (scene.obstacles[j].mean - center).norm() <= r + s {
                issues.push(AdmissibilityIssue::RegionsOverlap {
                    first: i,
                    second: j,
                });
            }
        }
    }
    Ok(Admissibility::new(
        scene,
        start,
        region_radii.iter().map(|r| r.map(|r| (r, r))).collect(),
        free_world_radius.map(|r| (r, r)),
        issues,
    ))
}

/// [`admissibility`] for a scene with a full covariance: the same
/// conditions on the star-shaped sets of [`super::regions`].
fn star_admissibility<const N: usize>(
    field: &PnfField<N>,
    start: &SVector<f64, N>,
) -> Result<Admissibility, FieldError> {
    let scene = field.scene();
    let mut issues = Vec::new();
    let free_world = StarRegion::free_world(field)?;
    let free_world_extent = match &free_world {
        None => {
            issues.push(AdmissibilityIssue::EmptyFreeWorld);
            None
        }
        Some(world) => {
            if !world.contains(start)? {
                issues.push(AdmissibilityIssue::StartOutsideWorld);
            }
            if !world.contains(&scene.target)? {
                issues.push(AdmissibilityIssue::TargetOutsideWorld);
            }
            Some(world.extent()?)
        }
    };
    let mut regions = Vec::with_capacity(scene.obstacles.len());
    let mut region_extents = Vec::with_capacity(scene.obstacles.len());
    for i in 0..scene.obstacles.len() {
        let region = StarRegion::obstacle(field, i)?;
        region_extents.push(match &region {
            Some(r) => Some(r.extent()?),
            None => None,
        });
        regions.push(region);
    }
    for (i, region) in regions.iter().enumerate() {
        let Some(region) = region else { continue };
        if region.contains(start)? {
            issues.push(AdmissibilityIssue::StartInRegion { obstacle: i });
        }
        if region.contains(&scene.target)? {
            issues.push(AdmissibilityIssue::TargetInRegion { obstacle: i });
        }
        if free_world.is_some() {
            let touches = field.beta(0, &region.centre())? <= 0.0
                || region.minimum_on_boundary(|q| field.beta(0, q))?.value <= 0.0;
            if touches {
                issues.push(AdmissibilityIssue::RegionTouchesBoundary { obstacle: i });
            }
        }
        let largest = region_extents[i].map_or(0.0, |e| e.1);
        for (j, other) in regions.iter().enumerate().skip(i + 1) {
            let Some(other) = other else { continue };
            let distance = (other.centre() - region.centre()).norm();
            let other_largest = region_extents[j].map_or(0.0, |e| e.1);
            // Clearly apart (1 % margin over the refined largest extents).
            if distance > 1.01 * (largest + other_largest) {
                continue;
            }
            let overlap = region.contains(&other.centre())?
                || other.contains(&region.centre())?
                || region.minimum_on_boundary(|q| field.beta(j + 1, q))?.value <= 0.0;
            if overlap {
                issues.push(AdmissibilityIssue::RegionsOverlap {
                    first: i,
                    second: j,
                });
            }
        }
    }
    Ok(Admissibility::new(
        scene,
        start,
        region_extents,
        free_world_extent,
        issues,
    ))
}

impl std::fmt::Display for AdmissibilityIssue {
    /// One clause naming the bodies involved (`obstacles[i]`, the start,
    /// the target), without values; [`Admissibility`]'s `Display` adds them.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            AdmissibilityIssue::EmptyFreeWorld => {
                f.write_str("the free world is empty (leaving the world is too likely everywhere)")
            }
            AdmissibilityIssue::StartInRegion { obstacle } => {
                write!(f, "the start is inside obstacles[{obstacle}]'s Δ-region")
            }
            AdmissibilityIssue::TargetInRegion { obstacle } => {
                write!(f, "the target is inside obstacles[{obstacle}]'s Δ-region")
            }
            AdmissibilityIssue::StartOutsideWorld => {
                f.write_str("the start is outside the free world")
            }
            AdmissibilityIssue::TargetOutsideWorld => {
                f.write_str("the target is outside the free world")
            }
            AdmissibilityIssue::RegionsOverlap { first, second } => {
                write!(
                    f,
                    "the Δ-regions of obstacles[{first}] and obstacles[{second}] overlap"
                )
            }
            AdmissibilityIssue::RegionTouchesBoundary { obstacle } => write!(
                f,
                "obstacles[{obstacle}]'s Δ-region reaches the workspace boundary"
            ),
        }
    }
}

impl std::fmt::Display for Admissibility {
    /// Every issue with the positions, distances and radii it involves,
    /// `; `-separated (`admissible` when there is none).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.issues.is_empty() {
            return f.write_str("admissible");
        }
        let point = |p: &[f64]| {
            let parts: Vec<String> = p.iter().map(|x| format!("{x}")).collect();
            format!("[{}]", parts.join(", "))
        };
        let mean = |i: usize| {
            self.obstacle_means
                .get(i)
                .map_or("?".to_string(), |m| point(m))
        };
        let distance = |a: &[f64], i: usize| {
            self.obstacle_means.get(i).map_or(f64::NAN, |m| {
                a.iter()
                    .zip(m)
                    .map(|(x, y)| (x - y) * (x - y))
                    .sum::<f64>()
                    .sqrt()
            })
        };
        let region = |i: usize| match self.region_extents.get(i).copied().flatten() {
            Some((a, b)) if a == b => format!("Δ-region radius {b:.3}"),
            Some((a, b)) => format!("Δ-region extent {a:.3} to {b:.3} from the mean"),
            None => "no Δ-region".to_string(),
        };
        let free = match self.free_world_extent {
            None => "empty".to_string(),
            Some((a, b)) if a == b => format!("{b:.3}"),
            Some((a, b)) => format!("{a:.3} to {b:.3} (by direction)"),
        };
        let norm = |p: &[f64]| p.iter().map(|x| x * x).sum::<f64>().sqrt();
        for (position, issue) in self.issues.iter().enumerate() {
            if position > 0 {
                f.write_str("; ")?;
            }
            write!(f, "{issue}")?;
            match *issue {
                AdmissibilityIssue::EmptyFreeWorld => Ok(()),
                AdmissibilityIssue::StartInRegion { obstacle } => write!(
                    f,
                    " (start {} at distance {:.3} from the mean {}; {})",
                    point(&self.start),
                    distance(&self.start, obstacle),
                    mean(obstacle),
                    region(obstacle)
                ),
                AdmissibilityIssue::TargetInRegion { obstacle } => write!(
                    f,
                    " (target {} at distance {:.3} from the mean {}; {})",
                    point(&self.target),
                    distance(&self.target, obstacle),
                    mean(obstacle),
                    region(obstacle)
                ),
                AdmissibilityIssue::StartOutsideWorld => write!(
                    f,
                    " (start {} at |q| = {:.3}, free world radius {free})",
                    point(&self.start),
                    norm(&self.start)
                ),
                AdmissibilityIssue::TargetOutsideWorld => write!(
                    f,
                    " (target {} at |q| = {:.3}, free world radius {free})",
                    point(&self.target),
                    norm(&self.target)
                ),
                AdmissibilityIssue::RegionsOverlap { first, second } => {
                    let between = self
                        .obstacle_means
                        .get(first)
                        .map_or(f64::NAN, |m| distance(m, second));
                    write!(
                        f,
                        " (means {} and {} at distance {between:.3}; {} and {})",
                        mean(first),
                        mean(second),
                        region(first),
                        region(second)
                    )
                }
                AdmissibilityIssue::RegionTouchesBoundary { obstacle } => write!(
                    f,
                    " (mean {}, {}, free world radius {free})",
                    mean(obstacle),
                    region(obstacle)
                ),
            }?;
        }
        Ok(())
    }
}
