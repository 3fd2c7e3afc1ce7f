//! Geometry that ties sections together: the start, the target and a given
//! true start lie inside the world; the target is clear of every obstacle
//! (by the believed means: a target inside an obstacle can never be
//! reached).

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
