//! The scene as the figure draws it ([`Geometry`]): the slice `z =
//! z_target` of a 3-D scene, each believed obstacle's centre, radius and
//! cross-section, its Δ-boundary radius (from [`level_radius`] at the
//! levels of [`PnfField::obstacle_levels`]), the NF inflated radius, and
//! the world and free-world radii (PNF: [`complement_level_radius`]; NF:
//! the inflated world radius).

use super::spec::{FieldFigure, FieldKind, PlotScene};
use crate::PlotError;
use nalgebra::SVector;
use pnf_core::field::{NfField, PnfField, Scene};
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
    let inflated = nf.as_ref().map(NfField::inflated_radii);
    let mut obstacles = Vec::with_capacity(scene.obstacles.len());
    for (i, obstacle) in scene.obstacles.iter().enumerate() {
        let dz = z_offset(&obstacle.mean);
        let combined = scene.robot.radius + obstacle.radius;
        let variance = scene.robot.std * scene.robot.std + obstacle.std * obstacle.std;
        let delta_radius = match levels.get(i) {
            Some(&level) if spec.show_delta_boundaries => {
                level_radius(dimension, combined, variance, level)?.and_then(|r| cut(r, dz))
            }
            _ => None,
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
            nf_radius,
        });
    }
    let z_target = slice.unwrap_or(0.0);
    let world_radius = cut(scene.world_radius, z_target).unwrap_or(0.0);
    let free_world_radius = match (&spec.field, &nf) {
        (FieldKind::Nf, Some(nf)) => cut(nf.inflated_world_radius(), z_target),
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
        robot_radius: scene.robot.radius,
        target,
        slice,
        k: scene.k,
        obstacles,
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
