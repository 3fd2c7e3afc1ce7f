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
//! **Isotropy.** All of this assumes isotropic beliefs: only then is a
//! Δ-region a ball (with a full covariance it is a non-convex-in-general,
//! roughly elliptical set whose boundary has no closed form) and only then
//! does the paper's `N(ε)` (its gradient lemma is in `s_i²`) apply. A scene
//! with a full covariance ([`crate::field::Scene::is_isotropic`]) is
//! refused with [`FieldError::Anisotropic`] rather than given a verdict
//! computed on balls.

use super::radius_and_variance;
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
    /// `ρ_f` (`None`: empty free world).
    pub free_world_radius: Option<f64>,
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
        return Err(FieldError::Anisotropic(
            "the admissibility check (Δ-regions as balls, the paper's N(ε))",
        ));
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
    Ok(Admissibility {
        region_radii,
        free_world_radius,
        issues,
        start: start.iter().copied().collect(),
        target: scene.target.iter().copied().collect(),
        obstacle_means: scene
            .obstacles
            .iter()
            .map(|o| o.mean.iter().copied().collect())
            .collect(),
    })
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
        let region = |i: usize| match self.region_radii.get(i).copied().flatten() {
            Some(r) => format!("Δ-region radius {r:.3}"),
            None => "no Δ-region".to_string(),
        };
        let free = self
            .free_world_radius
            .map_or("empty".to_string(), |r| format!("{r:.3}"));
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
