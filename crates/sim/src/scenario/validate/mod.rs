//! Stage two of scenario parsing: raw values → validated [`Scenario`], one
//! function per section of the file.
//!
//! Order (the first error wins, so messages are deterministic): dimension,
//! world, robot and target ([`bodies`]), obstacles, controller, sensors,
//! simulation ([`run`]), truth, expectations, then the geometry that ties
//! sections together ([`geometry`]).

mod bodies;
mod check;
mod controller;
mod covariance;
mod expect;
mod geometry;
mod run;
mod truth;

use toml::de::DeTable;

use super::error::ScenarioError;
use super::locate::{line_column, path_at};
use super::raw::RawScenario;
use super::{Placement, Positions, Scenario, ThresholdSpec, TruthMode};
use check::Check;

/// Stage one: TOML syntax, then serde into the raw structs.
pub(crate) fn parse_raw(text: &str, file: &str) -> Result<RawScenario, ScenarioError> {
    let document = DeTable::parse(text).map_err(|error| {
        let offset = error.span().map_or(0, |span| span.start);
        let position = line_column(text, offset);
        ScenarioError::Syntax {
            file: file.to_string(),
            line: position.line,
            column: position.column,
            message: error.message().to_string(),
            text: text
                .lines()
                .nth(position.line - 1)
                .unwrap_or("")
                .trim()
                .to_string(),
        }
    })?;
    toml::from_str::<RawScenario>(text)
        .map_err(|error| serde_error(text, file, document.get_ref(), &error))
}

/// Translate a serde error into the matching [`ScenarioError`].
fn serde_error(
    text: &str,
    file: &str,
    document: &DeTable<'_>,
    error: &toml::de::Error,
) -> ScenarioError {
    let span = error.span().unwrap_or(0..0);
    let position = line_column(text, span.start);
    let path = path_at(document, span.start);
    let snippet = text.get(span.clone()).unwrap_or("").to_string();
    let message = error.message().to_string();
    let file = file.to_string();
    if let Some(rest) = message.strip_prefix("unknown field `") {
        let key = rest.split('`').next().unwrap_or("").to_string();
        let allowed = rest
            .split_once(", expected ")
            .map(|(_, allowed)| allowed.replace(" or ", ", ").replace("one of ", ""))
            .unwrap_or_else(|| "none".to_string());
        return ScenarioError::UnknownKey {
            file,
            line: position.line,
            column: position.column,
            path,
            key,
            allowed,
        };
    }
    if let Some(rest) = message.strip_prefix("missing field `") {
        let key = rest.split('`').next().unwrap_or("");
        return ScenarioError::MissingKey {
            file,
            path: join(&path, key),
        };
    }
    ScenarioError::WrongType {
        file,
        line: position.line,
        column: position.column,
        path,
        value: snippet,
        message,
    }
}

/// `parent.key`, or `key` at the root.
fn join(parent: &str, key: &str) -> String {
    if parent.is_empty() {
        key.to_string()
    } else {
        format!("{parent}.{key}")
    }
}

/// Stage two: check every value and build the [`Scenario`].
pub(crate) fn validate(raw: RawScenario, file: &str) -> Result<Scenario, ScenarioError> {
    match raw.dimension {
        2 => validate_at::<2>(raw, file, Placement::Planar),
        3 => validate_at::<3>(raw, file, Placement::Spatial),
        value => Err(ScenarioError::InvalidDimension {
            file: file.to_string(),
            path: "dimension".to_string(),
            value,
        }),
    }
}

fn validate_at<const N: usize>(
    raw: RawScenario,
    file: &str,
    place: fn(Positions<N>) -> Placement,
) -> Result<Scenario, ScenarioError> {
    let check = Check { file };
    let world_radius = check.positive("world_radius", raw.world_radius)?;
    let (robot, robot_mean, robot_covariance) = bodies::robot::<N>(&check, &raw.robot)?;
    let target = check.vector::<N>("target", &raw.target)?;
    let target_tolerance =
        check.positive("target_tolerance", raw.target_tolerance.unwrap_or(0.5))?;
    let (obstacles, obstacle_means, obstacle_covariances) =
        bodies::obstacles::<N>(&check, &raw.obstacles)?;
    let controller = controller::controller(&check, &raw.controller, target_tolerance)?;
    let sensors = run::sensors::<N>(&check, raw.sensors.as_ref())?;
    let simulation = run::simulation(&check, raw.simulation.as_ref())?;
    let given_truth = truth::truth::<N>(&check, raw.truth.as_ref(), obstacles.len())?;
    let reject_start_overlap = truth::reject_start_overlap(&check, raw.truth.as_ref())?;
    let expect = expect::expectation(&check, raw.expect.as_ref())?;
    let positions = Positions {
        target,
        robot_mean,
        obstacle_means,
        given_truth,
        robot_covariance,
        obstacle_covariances,
    };
    geometry::check(&check, world_radius, &robot, &obstacles, &positions)?;
    geometry::f32_resolution(
        &check,
        world_radius,
        robot.speed_limit,
        simulation.time_step,
    )?;
    let anisotropic = positions.robot_covariance.is_some()
        || positions.obstacle_covariances.iter().any(Option::is_some)
        || (simulation.estimator == super::EstimatorKind::Kalman
            && (sensors.robot_axes.is_some()
                || sensors.obstacle_axes.is_some()
                || sensors.obstacle_range_bearing.is_some()));
    if anisotropic {
        covariance::supported(&check, &controller)?;
    }
    Ok(Scenario {
        file: file.to_string(),
        description: raw.description,
        world_radius,
        target_tolerance,
        seed: raw.seed.unwrap_or(0),
        robot,
        obstacles,
        controller,
        sensors,
        simulation,
        truth: if positions.given_truth.is_some() {
            TruthMode::Given
        } else {
            TruthMode::Sampled
        },
        reject_start_overlap,
        expect,
        placement: place(positions),
    })
}

/// `controller.k` as a number: finite and >= 1.
pub(crate) fn check_k(file: &str, value: f64) -> Result<f64, ScenarioError> {
    controller::k_value(&Check { file }, value)
}

/// An anisotropic scenario's threshold must be `max_collision_probability`.
pub(crate) fn check_anisotropic_threshold(
    file: &str,
    threshold: ThresholdSpec,
) -> Result<(), ScenarioError> {
    covariance::threshold(&Check { file }, threshold)
}

/// A threshold's value lies in (0, 1).
pub(crate) fn check_threshold(file: &str, threshold: ThresholdSpec) -> Result<(), ScenarioError> {
    let check = Check { file };
    match threshold {
        ThresholdSpec::MaxCollisionProbability(delta) => {
            check.open_unit("controller.max_collision_probability", delta)?;
        }
        ThresholdSpec::Confidence(c) => {
            check.open_unit("controller.confidence", c)?;
        }
        ThresholdSpec::PathRisk { budget, .. } => {
            check.open_unit("controller.path_risk", budget)?;
        }
    }
    Ok(())
}
