//! `[sensors]` and `[simulation]`: observation noise and rates, estimator,
//! physics and timing.

use super::super::error::ScenarioError;
use super::super::raw::{RawSensor, RawSensors, RawSimulation, RawStd};
use super::super::{EstimatorKind, PhysicsKind, SensorSpec, SensorsSpec, SimulationSpec};
use super::bodies::axes;
use super::check::Check;

/// Most simulation steps a scenario may ask for (`time_limit / time_step`).
pub(crate) const MAX_STEPS: f64 = 1.0e8;

/// The `[sensors]` table (absent sensors are off).
pub(super) fn sensors<const N: usize>(
    check: &Check<'_>,
    raw: Option<&RawSensors>,
) -> Result<SensorsSpec, ScenarioError> {
    type Axes = Option<[f64; 3]>;
    let sensor =
        |path: &str, raw: &Option<RawSensor>| -> Result<(SensorSpec, Axes), ScenarioError> {
            match raw {
                None => Ok((SensorSpec::OFF, None)),
                Some(raw) => {
                    let (std, covariance) = axes::<N>(check, &format!("{path}.std"), &raw.std)?;
                    let axes = match (&raw.std, covariance) {
                        (RawStd::Axes(values), Some(_)) => {
                            let mut out = [0.0; 3];
                            out[..N].copy_from_slice(&values[..N]);
                            Some(out)
                        }
                        _ => None,
                    };
                    let spec = SensorSpec {
                        std,
                        rate: check.non_negative(&format!("{path}.rate"), raw.rate)?,
                    };
                    Ok((spec, axes))
                }
            }
        };
    Ok(match raw {
        None => SensorsSpec {
            robot: SensorSpec::OFF,
            obstacles: SensorSpec::OFF,
            robot_axes: None,
            obstacle_axes: None,
        },
        Some(raw) => {
            let (robot, robot_axes) = sensor("sensors.robot", &raw.robot)?;
            let (obstacles, obstacle_axes) = sensor("sensors.obstacles", &raw.obstacles)?;
            SensorsSpec {
                robot,
                obstacles,
                robot_axes,
                obstacle_axes,
            }
        }
    })
}

/// The `[simulation]` table with its defaults.
pub(super) fn simulation(
    check: &Check<'_>,
    raw: Option<&RawSimulation>,
) -> Result<SimulationSpec, ScenarioError> {
    let estimator = match raw.and_then(|r| r.estimator.as_deref()) {
        None => EstimatorKind::Static,
        Some(word) => check.choice(
            "simulation.estimator",
            word,
            &[
                ("static", EstimatorKind::Static),
                ("kalman", EstimatorKind::Kalman),
            ],
        )?,
    };
    let physics = match raw.and_then(|r| r.physics.as_deref()) {
        None => PhysicsKind::Kinematic,
        Some(word) => check.choice(
            "simulation.physics",
            word,
            &[
                ("kinematic", PhysicsKind::Kinematic),
                ("dynamic", PhysicsKind::Dynamic),
            ],
        )?,
    };
    let process_noise = check.non_negative(
        "simulation.process_noise",
        raw.and_then(|r| r.process_noise).unwrap_or(0.0),
    )?;
    let time_step = check.positive(
        "simulation.time_step",
        raw.and_then(|r| r.time_step).unwrap_or(0.01),
    )?;
    let time_limit = check.positive(
        "simulation.time_limit",
        raw.and_then(|r| r.time_limit).unwrap_or(60.0),
    )?;
    if time_limit / time_step > MAX_STEPS {
        return Err(check.invalid(
            "simulation.time_step",
            time_step,
            &format!("time_limit / time_step must be at most {MAX_STEPS} steps (time_limit = {time_limit})"),
        ));
    }
    Ok(SimulationSpec {
        estimator,
        process_noise,
        physics,
        time_step,
        time_limit,
    })
}
