//! The scene as the figure draws it ([`Geometry`]): the slice `z =
//! z_target` of a 3-D scene, each believed obstacle's centre, radius and
//! cross-section, its Δ-boundary radius (from [`level_radius`] at the
//! levels of [`PnfField::obstacle_levels`]), the NF inflated radius, and
//! the world and free-world radii (PNF: [`complement_level_radius`]; NF:
//! the inflated world radius).
//!
//! **Anisotropic terms.** Where a belief carries a full covariance (the
//! robot's, or obstacle `i`'s) the Δ-region is no ball and has no radius:
//! its boundary is traced instead as the level set `p_i = ℓ_i` of the PNF's
//! own collision probability, sampled on the figure's grid (the free
//! world's boundary likewise as `P(exit) = ℓ₀` when the robot's belief is
//! anisotropic) and contoured by marching squares; the outline is exact at
//! the grid's nodes and linear between them.

use super::sampling::world_grid;
use super::spec::{FieldFigure, FieldKind, PlotScene};
use crate::PlotError;
use crate::contour::{Grid, marching_squares};
use nalgebra::SVector;
use pnf_core::field::{NavigationField, NfField, PnfField, Scene};
use pnf_core::threshold::{complement_level_radius, level_radius};

/// One believed obstacle in plot coordinates.
#[derive(Debug, Clone)]
pub(super) struct ObstacleGeometry {
    /// Centre `(x, y)` of its mean.
    pub(super) center: [f64; 2],
    /// Its radius (the x–y outline when the slice misses it).
    pub(super) radius: f64,
    /// Cross-section with the plot plane (the radius itself in 2-D).
    pub(super) slice_radius: Option<f64>,
    /// Cross-section of its Δ-boundary, if drawn and it reaches the plane.
    pub(super) delta_radius: Option<f64>,
    /// The Δ-boundary of an anisotropic term, traced as polylines (module
    /// docs); empty where the boundary is a circle (`delta_radius`).
    pub(super) delta_outline: Vec<Vec<[f64; 2]>>,
    /// Cross-section of its NF inflated ball, if drawn.
    pub(super) nf_radius: Option<f64>,
}

/// Everything of the scene that the figure draws or lays out.
#[derive(Debug, Clone)]
pub(super) struct Geometry {
    /// The world's radius in the plot plane.
    pub(super) world_radius: f64,
    /// Radius of the free world of the robot centre, if it has one.
    pub(super) free_world_radius: Option<f64>,
    /// The free world's boundary traced as polylines where the robot's
    /// belief is anisotropic (PNF figures); empty otherwise.
    pub(super) free_world_outline: Vec<Vec<[f64; 2]>>,
    /// The robot's radius.
    pub(super) robot_radius: f64,
    /// The target `(x, y)`.
    pub(super) target: [f64; 2],
    /// `z` of the plot plane of a 3-D scene.
    pub(super) slice: Option<f64>,
    /// The field's `k`.
    pub(super) k: f64,
    /// The believed obstacles, in scene order.
    pub(super) obstacles: Vec<ObstacleGeometry>,
}

/// Radius of the cross-section of a ball of `radius` whose centre is `dz`
/// off the plane.
fn cut(radius: f64, dz: f64) -> Option<f64> {
    (dz.abs() < radius).then(|| ((radius - dz.abs()) * (radius + dz.abs())).sqrt())
}

/// The geometry of `spec`'s scene (planar or sliced).
pub(super) fn geometry(spec: &FieldFigure) -> Result<Geometry, PlotError> {
    match &spec.scene {
        PlotScene::Planar(scene) => geometry_of(scene, spec, [scene.target[0], scene.target[1]]),
        PlotScene::Spatial(scene) => geometry_of(scene, spec, [scene.target[0], scene.target[1]]),
    }
}

fn geometry_of<const N: usize>(
    scene: &Scene<N>,
    spec: &FieldFigure,
    target: [f64; 2],
) -> Result<Geometry, PlotError> {
    let pnf = PnfField::new(scene)?;
    let nf = if spec.show_nf_inflation || spec.field == FieldKind::Nf {
        Some(NfField::new(scene)?)
    } else {
        None
    };
    let slice = (N == 3).then(|| scene.target.get(2).copied().unwrap_or(0.0));
    let z_offset = |center: &SVector<f64, N>| -> f64 {
        match slice {
            Some(z) => center.get(2).copied().unwrap_or(0.0) - z,
            None => 0.0,
        }
    };
    let dimension = N as u32;
    let levels = pnf.obstacle_levels();
    let robot_anisotropic = scene
        .covariances
        .as_ref()
        .is_some_and(|c| c.robot.is_some());
    let anisotropic: Vec<bool> = (0..scene.obstacles.len())
        .map(|i| {
            robot_anisotropic
                || scene
                    .covariances
                    .as_ref()
                    .is_some_and(|c| c.obstacles.get(i).is_some_and(Option::is_some))
        })
        .collect();
    let trace_free_world = robot_anisotropic && spec.field == FieldKind::Pnf;
    let traced = if (spec.show_delta_boundaries && anisotropic.contains(&true)) || trace_free_world
    {
        Some(trace_levels(&pnf, scene, spec, slice)?)
    } else {
        None
    };
    let inflated = nf.as_ref().map(NfField::inflated_radii);
    let mut obstacles = Vec::with_capacity(scene.obstacles.len());
    for (i, obstacle) in scene.obstacles.iter().enumerate() {
        let dz = z_offset(&obstacle.mean);
        let combined = scene.robot.radius + obstacle.radius;
        let variance = scene.robot.std * scene.robot.std + obstacle.std * obstacle.std;
        let anisotropic_term = anisotropic.get(i).copied().unwrap_or(false);
        let delta_radius = match levels.get(i) {
            Some(&level) if spec.show_delta_boundaries && !anisotropic_term => {
                level_radius(dimension, combined, variance, level)?.and_then(|r| cut(r, dz))
            }
            _ => None,
        };
        let delta_outline = match (&traced, levels.get(i)) {
            (Some(traced), Some(&level)) if spec.show_delta_boundaries && anisotropic_term => {
                traced.obstacle_outline(i, level)
            }
            _ => Vec::new(),
        };
        let nf_radius = match (&inflated, spec.show_nf_inflation) {
            (Some(radii), true) => radii.get(i).and_then(|&r| cut(r, dz)),
            _ => None,
        };
        obstacles.push(ObstacleGeometry {
            center: [
                obstacle.mean.get(0).copied().unwrap_or(0.0),
                obstacle.mean.get(1).copied().unwrap_or(0.0),
            ],
            radius: obstacle.radius,
            slice_radius: cut(obstacle.radius, dz),
            delta_radius,
            delta_outline,
            nf_radius,
        });
    }
    let z_target = slice.unwrap_or(0.0);
    let world_radius = cut(scene.world_radius, z_target).unwrap_or(0.0);
    let free_world_outline = match &traced {
        Some(traced) if trace_free_world => traced.exit_outline(pnf.workspace_level()),
        _ => Vec::new(),
    };
    let free_world_radius = match (&spec.field, &nf) {
        (FieldKind::Nf, Some(nf)) => cut(nf.inflated_world_radius(), z_target),
        _ if trace_free_world => None,
        _ => complement_level_radius(
            dimension,
            scene.world_radius - scene.robot.radius,
            scene.robot.std * scene.robot.std,
            pnf.workspace_level(),
        )?
        .and_then(|r| cut(r, z_target)),
    };
    Ok(Geometry {
        world_radius,
        free_world_radius,
        free_world_outline,
        robot_radius: scene.robot.radius,
        target,
        slice,
        k: scene.k,
        obstacles,
    })
}

/// The PNF's per-obstacle collision probabilities and exit probability on
/// the figure's grid (in the plot plane), for tracing level sets.
struct Traced {
    probabilities: Vec<Grid>,
    exit: Grid,
}

impl Traced {
    /// The polylines of `p_i = level`.
    fn obstacle_outline(&self, i: usize, level: f64) -> Vec<Vec<[f64; 2]>> {
        self.probabilities
            .get(i)
            .map(|grid| marching_squares(grid, level))
            .unwrap_or_default()
    }

    /// The polylines of `P(exit) = level`.
    fn exit_outline(&self, level: f64) -> Vec<Vec<[f64; 2]>> {
        marching_squares(&self.exit, level)
    }
}

/// Samples the PNF's probabilities at the nodes of the figure's contour grid
/// (the same nodes as the contours: `resolution + 1` per side over the
/// world square; obstacle probabilities at nodes within a cell of the world,
/// `NaN` beyond — below every level for marching squares). The exit
/// probability is set to 1 outside the world: a centre there is outside,
/// and `NaN` (below) would give the free world a second, spurious boundary
/// along the world's edge.
fn trace_levels<const N: usize>(
    pnf: &PnfField<N>,
    scene: &Scene<N>,
    spec: &FieldFigure,
    slice: Option<f64>,
) -> Result<Traced, PlotError> {
    let rho = cut(scene.world_radius, slice.unwrap_or(0.0)).unwrap_or(0.0);
    let resolution = spec.contours.resolution;
    let n = resolution + 1;
    let step = 2.0 * rho.max(1e-9) / resolution as f64;
    let empty = world_grid(rho, resolution, step);
    let mut probabilities = vec![empty.clone(); scene.obstacles.len()];
    let mut exit = empty;
    let reach = rho + step;
    for j in 0..n {
        for i in 0..n {
            let [x, y] = exit.point(i, j);
            if x * x + y * y > rho * rho
                && let Some(slot) = exit.values.get_mut(j * n + i)
            {
                *slot = 1.0;
            }
            if x * x + y * y > reach * reach {
                continue;
            }
            let mut point = SVector::<f64, N>::zeros();
            point[0] = x;
            point[1] = y;
            if let (Some(z), Some(slot)) = (slice, point.get_mut(2)) {
                *slot = z;
            }
            let sample = pnf.sample(&point)?;
            let at = j * n + i;
            for (grid, &p) in probabilities
                .iter_mut()
                .zip(&sample.collision_probabilities)
            {
                if let Some(slot) = grid.values.get_mut(at) {
                    *slot = p;
                }
            }
            if x * x + y * y <= rho * rho
                && let Some(slot) = exit.values.get_mut(at)
            {
                *slot = sample.exit_probability;
            }
        }
    }
    Ok(Traced {
        probabilities,
        exit,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cross_sections() {
        assert_eq!(cut(2.0, 0.0), Some(2.0));
        assert_eq!(cut(2.0, 2.0), None);
        assert!((cut(5.0, 3.0).unwrap_or(0.0) - 4.0).abs() < 1e-15);
    }
}
