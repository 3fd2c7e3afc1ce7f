//! `[sensors]` and `[simulation]`: observation noise and rates, estimator,
//! physics and timing.

use super::super::error::ScenarioError;
use super::super::raw::{RawSensor, RawSensors, RawSimulation};
use super::super::{EstimatorKind, PhysicsKind, SensorSpec, SensorsSpec, SimulationSpec};
use super::check::Check;

/// Most simulation steps a scenario may ask for (`time_limit / time_step`).
pub(crate) const MAX_STEPS: f64 = 1.0e8;

/// The `[sensors]` table (absent sensors are off).
pub(super) fn sensors(
    check: &Check<'_>,
    raw: Option<&RawSensors>,
) -> Result<SensorsSpec, ScenarioError> {
    let sensor = |path: &str, raw: &Option<RawSensor>| -> Result<SensorSpec, ScenarioError> {
        match raw {
            None => Ok(SensorSpec::OFF),
            Some(raw) => Ok(SensorSpec {
                std: check.non_negative(&format!("{path}.std"), raw.std)?,
                rate: check.non_negative(&format!("{path}.rate"), raw.rate)?,
            }),
        }
    };
    Ok(match raw {
        None => SensorsSpec {
            robot: SensorSpec::OFF,
            obstacles: SensorSpec::OFF,
        },
        Some(raw) => SensorsSpec {
            robot: sensor("sensors.robot", &raw.robot)?,
            obstacles: sensor("sensors.obstacles", &raw.obstacles)?,
        },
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
