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
    let sensor = |path: &str,
                  raw: &Option<RawSensor>|
     -> Result<(SensorSpec, Axes, Option<[f64; 2]>), ScenarioError> {
        let Some(raw) = raw else {
            return Ok((SensorSpec::OFF, None, None));
        };
        let rate = check.non_negative(&format!("{path}.rate"), raw.rate)?;
        let range_bearing = match (raw.range_std, raw.bearing_std) {
            (None, None) => None,
            (Some(range), Some(bearing)) => {
                if let Some(std) = &raw.std {
                    let value = match std {
                        RawStd::Scalar(v) => v.to_string(),
                        RawStd::Axes(values) => super::check::format_vector(values),
                    };
                    return Err(check.invalid(
                        &format!("{path}.std"),
                        value,
                        "give either std or range_std and bearing_std, not both",
                    ));
                }
                if path != "sensors.obstacles" {
                    return Err(check.invalid(
                        &format!("{path}.range_std"),
                        range,
                        "a range-bearing sensor exists for the obstacles only (observed from the robot)",
                    ));
                }
                Some([
                    check.non_negative(&format!("{path}.range_std"), range)?,
                    check.positive(&format!("{path}.bearing_std"), bearing)?,
                ])
            }
            (Some(range), None) => {
                return Err(check.invalid(
                    &format!("{path}.range_std"),
                    range,
                    "needs bearing_std as well (a range-bearing sensor)",
                ));
            }
            (None, Some(bearing)) => {
                return Err(check.invalid(
                    &format!("{path}.bearing_std"),
                    bearing,
                    "needs range_std as well (a range-bearing sensor)",
                ));
            }
        };
        if let Some([range, _]) = range_bearing {
            // `std` is the range STD (the largest position noise along the
            // line of sight is at least that).
            return Ok((SensorSpec { std: range, rate }, None, range_bearing));
        }
        let Some(raw_std) = &raw.std else {
            return Err(ScenarioError::MissingKey {
                file: check.file.to_string(),
                path: format!("{path}.std"),
            });
        };
        let (std, covariance) = axes::<N>(check, &format!("{path}.std"), raw_std)?;
        let axes = match (raw_std, covariance) {
            (RawStd::Axes(values), Some(_)) => {
                let mut out = [0.0; 3];
                out[..N].copy_from_slice(&values[..N]);
                Some(out)
            }
            _ => None,
        };
        Ok((SensorSpec { std, rate }, axes, None))
    };
    Ok(match raw {
        None => SensorsSpec {
            robot: SensorSpec::OFF,
            obstacles: SensorSpec::OFF,
            robot_axes: None,
            obstacle_axes: None,
            obstacle_range_bearing: None,
        },
        Some(raw) => {
            let (robot, robot_axes, _) = sensor("sensors.robot", &raw.robot)?;
            let (obstacles, obstacle_axes, obstacle_range_bearing) =
                sensor("sensors.obstacles", &raw.obstacles)?;
            SensorsSpec {
                robot,
                obstacles,
                robot_axes,
                obstacle_axes,
                obstacle_range_bearing,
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
