//! Geometry that ties sections together: the start, the target and a given
//! true start lie inside the world; the target is clear of every obstacle
//! (by the believed means: a target inside an obstacle can never be
//! reached); the per-step displacement is resolved by the f32 physics at
//! the world's scale ([`f32_resolution`]).

use super::super::error::ScenarioError;
use super::super::{ObstacleSpec, Positions, RobotSpec};
use super::check::{Check, distance, format_vector};

/// See the module documentation.
pub(super) fn check<const N: usize>(
    check: &Check<'_>,
    world_radius: f64,
    robot: &RobotSpec,
    obstacles: &[ObstacleSpec],
    positions: &Positions<N>,
) -> Result<(), ScenarioError> {
    let target = positions.target.as_slice();
    check.inside_world(
        "robot.mean",
        positions.robot_mean.as_slice(),
        robot.radius,
        world_radius,
    )?;
    check.inside_world("target", target, robot.radius, world_radius)?;
    if let Some(truth) = &positions.given_truth {
        check.inside_world(
            "truth.robot",
            truth.robot.as_slice(),
            robot.radius,
            world_radius,
        )?;
    }
    for (index, (obstacle, mean)) in obstacles.iter().zip(&positions.obstacle_means).enumerate() {
        let combined = robot.radius + obstacle.radius;
        let gap = distance(target, mean.as_slice());
        if gap <= combined {
            return Err(ScenarioError::TargetInsideObstacle {
                file: check.file.to_string(),
                path: "target".to_string(),
                value: format_vector(target),
                index,
                centre: format_vector(mean.as_slice()),
                radius: combined,
                distance: gap,
            });
        }
    }
    Ok(())
}

/// `2^6`: the safety factor of [`f32_resolution`].
pub(crate) const F32_STEP_FACTOR: f64 = 64.0;

/// `ulp_f32(x)`, the spacing of `f32` values at magnitude `x > 0`:
/// `2^(⌊log2 x⌋ − 23)` (for normal `x`).
pub(crate) fn ulp_f32(x: f64) -> f64 {
    let x = x as f32;
    let next = f32::from_bits(x.to_bits() + 1);
    f64::from(next) - f64::from(x)
}

/// rapier and parry run in `f32`: a position of magnitude up to the world
/// radius `ρ_0` is stored to `ulp_f32(ρ_0)`, so a step of
/// `δ = speed_limit · time_step` is rounded by up to half that. Requiring
/// `δ ≥ 2^6 · ulp_f32(ρ_0)` keeps the relative rounding of every full-speed
/// step below `2^-7 ≈ 0.8 %`; below it the robot creeps, never moves, or
/// moves faster than commanded (at `ρ_0 = 10⁵` a step of 0.1 is 12.8 ulp
/// and ran faster than its speed limit, 0.02 is 2.6 ulp and never moved). Every position the robot, its
/// target and any obstacle it can touch take lies within `ρ_0` (+ radii)
/// of the origin by the checks above, so `ρ_0` is the scale to test
/// (docs/math.md §10, scenarios/README.md).
pub(super) fn f32_resolution(
    check: &Check<'_>,
    world_radius: f64,
    speed_limit: f64,
    time_step: f64,
) -> Result<(), ScenarioError> {
    let step = speed_limit * time_step;
    let needed = F32_STEP_FACTOR * ulp_f32(world_radius);
    if step >= needed {
        return Ok(());
    }
    Err(check.invalid(
        "robot.speed_limit",
        speed_limit,
        &format!(
            "the per-step displacement robot.speed_limit × simulation.time_step = {speed_limit} × {time_step} = {step} is below what the f32 physics resolves at world_radius = {world_radius} (2^6 · ulp_f32({world_radius}) = {needed}); raise speed_limit or time_step, or shrink the world"
        ),
    ))
}

#[cfg(test)]
mod tests {
    //! Guards the f32 resolution bound's arithmetic: ulp_f32 against the
    //! closed form 2^(⌊log2 x⌋ − 23) at the scales of the issue.
    use super::*;

    #[test]
    fn ulp_matches_the_closed_form() {
        for (x, exponent) in [(45.0, 5), (1e5, 16), (1e6, 19), (1.0, 0), (0.75, -1)] {
            let expected = 2f64.powi(exponent - 23);
            assert_eq!(ulp_f32(x), expected, "x = {x}");
        }
    }
}
