//! `[robot]`, `target` and `[[obstacles]]`: radii, deviations and positions.

use nalgebra::SVector;

use super::super::error::ScenarioError;
use super::super::raw::{RawObstacle, RawRobot};
use super::super::{ObstacleSpec, RobotSpec};
use super::check::Check;

/// The robot's spec and start-belief mean.
pub(super) fn robot<const N: usize>(
    check: &Check<'_>,
    raw: &RawRobot,
) -> Result<(RobotSpec, SVector<f64, N>), ScenarioError> {
    let radius = check.positive("robot.radius", raw.radius)?;
    let mean = check.vector::<N>("robot.mean", &raw.mean)?;
    let spec = RobotSpec {
        radius,
        std: check.non_negative("robot.std", raw.std)?,
        speed_limit: check.positive("robot.speed_limit", raw.speed_limit)?,
    };
    Ok((spec, mean))
}

/// Every obstacle's spec and belief mean, in file order.
pub(super) fn obstacles<const N: usize>(
    check: &Check<'_>,
    raw: &[RawObstacle],
) -> Result<(Vec<ObstacleSpec>, Vec<SVector<f64, N>>), ScenarioError> {
    let mut specs = Vec::with_capacity(raw.len());
    let mut means = Vec::with_capacity(raw.len());
    for (index, obstacle) in raw.iter().enumerate() {
        let path = format!("obstacles[{index}]");
        let radius = check.positive(&format!("{path}.radius"), obstacle.radius)?;
        means.push(check.vector::<N>(&format!("{path}.mean"), &obstacle.mean)?);
        specs.push(ObstacleSpec {
            radius,
            std: check.non_negative(&format!("{path}.std"), obstacle.std)?,
        });
    }
    Ok((specs, means))
}
