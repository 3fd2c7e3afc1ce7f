//! Stage two of scenario parsing: raw values → validated [`Scenario`].

use toml::de::DeTable;

use super::error::ScenarioError;
use super::locate::{line_column, path_at};
use super::raw::{RawExpect, RawExpectTrials, RawK, RawScenario, RawSensor, RawTruth};
use super::{
    AdmissibilityPolicy, ControllerKind, ControllerSpec, EstimatorKind, Expectation, KChoice,
    MAX_EXPECTED_TRIALS, ObstacleSpec, PhysicsKind, RobotSpec, Scenario, SensorSpec, SensorsSpec,
    SimulationSpec, ThresholdSpec, TrialExpectation, TruthSpec,
};
use crate::outcome::Termination;

/// Most simulation steps a scenario may ask for (`time_limit / time_step`).
pub(crate) const MAX_STEPS: f64 = 1.0e8;

/// Largest magnitude of any number in a scenario: rapier computes in `f32`,
/// whose resolution at 1e6 is already 0.06.
pub(crate) const MAX_MAGNITUDE: f64 = 1.0e6;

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

/// Render a vector as written: `[1, 2.5]`.
pub(crate) fn format_vector(values: &[f64]) -> String {
    let parts: Vec<String> = values.iter().map(|v| v.to_string()).collect();
    format!("[{}]", parts.join(", "))
}

/// Value checks that name the file in their errors.
struct Check<'a> {
    file: &'a str,
}

impl Check<'_> {
    fn finite(&self, path: &str, value: f64) -> Result<f64, ScenarioError> {
        if !value.is_finite() {
            return Err(ScenarioError::NonFinite {
                file: self.file.to_string(),
                path: path.to_string(),
                value,
            });
        }
        if value.abs() > MAX_MAGNITUDE {
            return Err(self.invalid(
                path,
                value,
                "must have magnitude at most 1000000 (the physics engine computes in f32)",
            ));
        }
        Ok(value)
    }

    fn positive(&self, path: &str, value: f64) -> Result<f64, ScenarioError> {
        let value = self.finite(path, value)?;
        if value > 0.0 {
            Ok(value)
        } else {
            Err(ScenarioError::NotPositive {
                file: self.file.to_string(),
                path: path.to_string(),
                value,
            })
        }
    }

    fn non_negative(&self, path: &str, value: f64) -> Result<f64, ScenarioError> {
        let value = self.finite(path, value)?;
        if value >= 0.0 {
            Ok(value)
        } else {
            Err(ScenarioError::Negative {
                file: self.file.to_string(),
                path: path.to_string(),
                value,
            })
        }
    }

    fn open_unit(&self, path: &str, value: f64) -> Result<f64, ScenarioError> {
        let value = self.finite(path, value)?;
        if value > 0.0 && value < 1.0 {
            Ok(value)
        } else {
            Err(ScenarioError::OutsideUnitInterval {
                file: self.file.to_string(),
                path: path.to_string(),
                value,
            })
        }
    }

    fn vector(
        &self,
        path: &str,
        values: &[f64],
        dimension: usize,
    ) -> Result<Vec<f64>, ScenarioError> {
        if values.len() != dimension {
            return Err(ScenarioError::VectorLength {
                file: self.file.to_string(),
                path: path.to_string(),
                expected: dimension,
                found: values.len(),
                value: format_vector(values),
            });
        }
        for (index, &value) in values.iter().enumerate() {
            self.finite(&format!("{path}[{index}]"), value)?;
        }
        Ok(values.to_vec())
    }

    fn choice<T: Copy>(
        &self,
        path: &str,
        word: &str,
        options: &[(&str, T)],
    ) -> Result<T, ScenarioError> {
        options
            .iter()
            .find(|(name, _)| *name == word)
            .map(|(_, value)| *value)
            .ok_or_else(|| {
                let expected: Vec<String> = options
                    .iter()
                    .map(|(name, _)| format!("\"{name}\""))
                    .collect();
                ScenarioError::InvalidChoice {
                    file: self.file.to_string(),
                    path: path.to_string(),
                    value: word.to_string(),
                    expected: expected.join(", "),
                }
            })
    }

    fn invalid(&self, path: &str, value: impl ToString, message: &str) -> ScenarioError {
        ScenarioError::Invalid {
            file: self.file.to_string(),
            path: path.to_string(),
            value: value.to_string(),
            message: message.to_string(),
        }
    }

    /// A ball of `radius` centred at `position` must lie strictly inside the
    /// world ball.
    fn inside_world(
        &self,
        path: &str,
        position: &[f64],
        radius: f64,
        world_radius: f64,
    ) -> Result<(), ScenarioError> {
        let distance = norm(position);
        if distance + radius < world_radius {
            Ok(())
        } else {
            Err(ScenarioError::OutsideWorld {
                file: self.file.to_string(),
                path: path.to_string(),
                value: format_vector(position),
                radius,
                world_radius,
                distance,
            })
        }
    }
}

fn norm(values: &[f64]) -> f64 {
    values.iter().map(|v| v * v).sum::<f64>().sqrt()
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// Stage two: check every value and build the [`Scenario`].
pub(crate) fn validate(raw: RawScenario, file: &str) -> Result<Scenario, ScenarioError> {
    let check = Check { file };
    let dimension = match raw.dimension {
        2 => 2,
        3 => 3,
        value => {
            return Err(ScenarioError::InvalidDimension {
                file: file.to_string(),
                path: "dimension".to_string(),
                value,
            });
        }
    };
    let world_radius = check.positive("world_radius", raw.world_radius)?;

    let robot = RobotSpec {
        radius: check.positive("robot.radius", raw.robot.radius)?,
        mean: check.vector("robot.mean", &raw.robot.mean, dimension)?,
        std: check.non_negative("robot.std", raw.robot.std)?,
        speed_limit: check.positive("robot.speed_limit", raw.robot.speed_limit)?,
    };
    let target = check.vector("target", &raw.target, dimension)?;
    let target_tolerance =
        check.positive("target_tolerance", raw.target_tolerance.unwrap_or(0.5))?;

    let mut obstacles = Vec::with_capacity(raw.obstacles.len());
    for (index, obstacle) in raw.obstacles.iter().enumerate() {
        let path = format!("obstacles[{index}]");
        obstacles.push(ObstacleSpec {
            radius: check.positive(&format!("{path}.radius"), obstacle.radius)?,
            mean: check.vector(&format!("{path}.mean"), &obstacle.mean, dimension)?,
            std: check.non_negative(&format!("{path}.std"), obstacle.std)?,
        });
    }

    let controller = {
        let raw = &raw.controller;
        let kind = match &raw.kind {
            None => ControllerKind::Pnf,
            Some(word) => check.choice(
                "controller.kind",
                word,
                &[("pnf", ControllerKind::Pnf), ("nf", ControllerKind::Nf)],
            )?,
        };
        let k = match &raw.k {
            RawK::Number(value) => {
                let value = check.finite("controller.k", *value)?;
                if value < 1.0 {
                    return Err(check.invalid(
                        "controller.k",
                        value,
                        "must be a number >= 1 or \"auto\"",
                    ));
                }
                KChoice::Value(value)
            }
            RawK::Word(word) if word == "auto" => KChoice::Auto,
            RawK::Word(word) => {
                return Err(check.invalid(
                    "controller.k",
                    format!("\"{word}\""),
                    "must be a number >= 1 or \"auto\"",
                ));
            }
        };
        let threshold = match (raw.max_collision_probability, raw.confidence) {
            (Some(delta), None) => ThresholdSpec::MaxCollisionProbability(
                check.open_unit("controller.max_collision_probability", delta)?,
            ),
            (None, Some(confidence)) => {
                ThresholdSpec::Confidence(check.open_unit("controller.confidence", confidence)?)
            }
            (Some(delta), Some(confidence)) => {
                return Err(check.invalid(
                    "controller",
                    format!("max_collision_probability = {delta} and confidence = {confidence}"),
                    "give exactly one of `max_collision_probability` and `confidence`",
                ));
            }
            (None, None) => {
                return Err(check.invalid(
                    "controller",
                    "neither",
                    "give exactly one of `max_collision_probability` and `confidence`",
                ));
            }
        };
        let slow_radius = match raw.slow_radius {
            Some(value) => check.positive("controller.slow_radius", value)?,
            None => 5.0 * target_tolerance,
        };
        let admissibility = match &raw.admissibility {
            None => AdmissibilityPolicy::Require,
            Some(word) => check.choice(
                "controller.admissibility",
                word,
                &[
                    ("require", AdmissibilityPolicy::Require),
                    ("ignore", AdmissibilityPolicy::Ignore),
                ],
            )?,
        };
        ControllerSpec {
            kind,
            k,
            threshold,
            slow_radius,
            admissibility,
        }
    };

    let sensor = |path: &str, raw: &Option<RawSensor>| -> Result<SensorSpec, ScenarioError> {
        match raw {
            None => Ok(SensorSpec::OFF),
            Some(raw) => Ok(SensorSpec {
                std: check.non_negative(&format!("{path}.std"), raw.std)?,
                rate: check.non_negative(&format!("{path}.rate"), raw.rate)?,
            }),
        }
    };
    let sensors = match &raw.sensors {
        None => SensorsSpec {
            robot: SensorSpec::OFF,
            obstacles: SensorSpec::OFF,
        },
        Some(raw) => SensorsSpec {
            robot: sensor("sensors.robot", &raw.robot)?,
            obstacles: sensor("sensors.obstacles", &raw.obstacles)?,
        },
    };

    let simulation = {
        let raw = raw.simulation.as_ref();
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
        SimulationSpec {
            estimator,
            process_noise,
            physics,
            time_step,
            time_limit,
        }
    };

    let truth = validate_truth(&check, raw.truth.as_ref(), dimension, obstacles.len())?;
    let expect = validate_expect(&check, raw.expect.as_ref())?;

    // Geometry: start and target inside the world, target clear of obstacles.
    check.inside_world("robot.mean", &robot.mean, robot.radius, world_radius)?;
    check.inside_world("target", &target, robot.radius, world_radius)?;
    if let TruthSpec::Given {
        robot: true_start, ..
    } = &truth
    {
        check.inside_world("truth.robot", true_start, robot.radius, world_radius)?;
    }
    for (index, obstacle) in obstacles.iter().enumerate() {
        let combined = robot.radius + obstacle.radius;
        let gap = distance(&target, &obstacle.mean);
        if gap <= combined {
            return Err(ScenarioError::TargetInsideObstacle {
                file: file.to_string(),
                path: "target".to_string(),
                value: format_vector(&target),
                index,
                centre: format_vector(&obstacle.mean),
                radius: combined,
                distance: gap,
            });
        }
    }

    Ok(Scenario {
        file: file.to_string(),
        description: raw.description,
        dimension,
        world_radius,
        target,
        target_tolerance,
        seed: raw.seed.unwrap_or(0),
        robot,
        obstacles,
        controller,
        sensors,
        simulation,
        truth,
        expect,
    })
}

fn validate_truth(
    check: &Check<'_>,
    raw: Option<&RawTruth>,
    dimension: usize,
    obstacle_count: usize,
) -> Result<TruthSpec, ScenarioError> {
    let Some(raw) = raw else {
        return Ok(TruthSpec::Sampled);
    };
    let mode = check.choice(
        "truth.mode",
        raw.mode.as_deref().unwrap_or("sampled"),
        &[("sampled", false), ("given", true)],
    )?;
    if !mode {
        if raw.robot.is_some() || raw.obstacles.is_some() {
            return Err(check.invalid(
                "truth.mode",
                "\"sampled\"",
                "positions under [truth] need mode = \"given\"",
            ));
        }
        return Ok(TruthSpec::Sampled);
    }
    let robot = match &raw.robot {
        Some(values) => check.vector("truth.robot", values, dimension)?,
        None => {
            return Err(ScenarioError::MissingKey {
                file: check.file.to_string(),
                path: "truth.robot".to_string(),
            });
        }
    };
    let given = match &raw.obstacles {
        Some(list) => list.as_slice(),
        None if obstacle_count == 0 => &[],
        None => {
            return Err(ScenarioError::MissingKey {
                file: check.file.to_string(),
                path: "truth.obstacles".to_string(),
            });
        }
    };
    if given.len() != obstacle_count {
        return Err(check.invalid(
            "truth.obstacles",
            format!("{} positions", given.len()),
            &format!("must give one position per obstacle ({obstacle_count})"),
        ));
    }
    let mut obstacles = Vec::with_capacity(given.len());
    for (index, values) in given.iter().enumerate() {
        obstacles.push(check.vector(&format!("truth.obstacles[{index}]"), values, dimension)?);
    }
    Ok(TruthSpec::Given { robot, obstacles })
}

fn validate_expect(
    check: &Check<'_>,
    raw: Option<&RawExpect>,
) -> Result<Expectation, ScenarioError> {
    let Some(raw) = raw else {
        return Ok(Expectation::default());
    };
    let termination = match raw.termination.as_deref() {
        None => None,
        Some(word) => Some(check.choice(
            "expect.termination",
            word,
            &[
                ("reached", Termination::Reached),
                ("timeout", Termination::Timeout),
                ("stalled", Termination::Stalled),
                ("left_world", Termination::LeftWorld),
            ],
        )?),
    };
    let path_length = raw
        .path_length
        .as_deref()
        .map(|range| length_range(check, "expect.path_length", range))
        .transpose()?;
    let min_clearance = raw
        .min_clearance
        .map(|v| check.finite("expect.min_clearance", v))
        .transpose()?;
    let max_collision_probability = match raw.max_collision_probability {
        None => None,
        Some(value) => {
            let value = check.finite("expect.max_collision_probability", value)?;
            if !(0.0..=1.0).contains(&value) {
                return Err(check.invalid(
                    "expect.max_collision_probability",
                    value,
                    "must lie in [0, 1]",
                ));
            }
            Some(value)
        }
    };
    let digest = match &raw.digest {
        None => None,
        Some(text) => Some(parse_digest(text).ok_or_else(|| {
            check.invalid(
                "expect.digest",
                format!("\"{text}\""),
                "must be \"0x\" followed by 1 to 16 hex digits",
            )
        })?),
    };
    let trials = raw
        .trials
        .as_ref()
        .map(|t| validate_trials(check, t))
        .transpose()?;
    Ok(Expectation {
        trials,
        reached: raw.reached,
        termination,
        max_contacts: raw.max_contacts,
        path_length,
        min_clearance,
        max_collision_probability,
        digest,
    })
}

/// `[min, max]` with `0 <= min <= max`, both finite.
fn length_range(check: &Check<'_>, path: &str, range: &[f64]) -> Result<(f64, f64), ScenarioError> {
    let message = "must be [min, max] with 0 <= min <= max";
    if range.len() != 2 {
        return Err(check.invalid(path, format_vector(range), message));
    }
    let low = check.finite(&format!("{path}[0]"), range[0])?;
    let high = check.finite(&format!("{path}[1]"), range[1])?;
    if !(0.0 <= low && low <= high) {
        return Err(check.invalid(path, format_vector(range), message));
    }
    Ok((low, high))
}

fn validate_trials(
    check: &Check<'_>,
    raw: &RawExpectTrials,
) -> Result<TrialExpectation, ScenarioError> {
    if !(1..=MAX_EXPECTED_TRIALS as i64).contains(&raw.trials) {
        return Err(check.invalid(
            "expect.trials.trials",
            raw.trials,
            &format!("must be between 1 and {MAX_EXPECTED_TRIALS}"),
        ));
    }
    let kinds = [("pnf", ControllerKind::Pnf), ("nf", ControllerKind::Nf)];
    let controllers = match (&raw.controller, &raw.controllers) {
        (Some(_), Some(_)) => {
            return Err(check.invalid(
                "expect.trials.controllers",
                "both `controller` and `controllers`",
                "give exactly one of them",
            ));
        }
        (Some(word), None) => vec![check.choice("expect.trials.controller", word, &kinds)?],
        (None, Some(words)) => {
            let mut list = Vec::with_capacity(words.len());
            for (index, word) in words.iter().enumerate() {
                let kind =
                    check.choice(&format!("expect.trials.controllers[{index}]"), word, &kinds)?;
                if list.contains(&kind) {
                    return Err(check.invalid(
                        &format!("expect.trials.controllers[{index}]"),
                        format!("\"{word}\""),
                        "is listed twice",
                    ));
                }
                list.push(kind);
            }
            if list.is_empty() {
                return Err(check.invalid("expect.trials.controllers", "[]", "must not be empty"));
            }
            list
        }
        (None, None) => Vec::new(),
    };
    let rate = |path: &str, value: Option<f64>| -> Result<Option<f64>, ScenarioError> {
        match value {
            None => Ok(None),
            Some(v) => {
                let v = check.finite(path, v)?;
                if (0.0..=1.0).contains(&v) {
                    Ok(Some(v))
                } else {
                    Err(check.invalid(path, v, "must lie in [0, 1]"))
                }
            }
        }
    };
    Ok(TrialExpectation {
        trials: raw.trials as u64,
        seed: raw.seed,
        controllers,
        failure_rate_max: rate("expect.trials.failure_rate_max", raw.failure_rate_max)?,
        reached_rate_min: rate("expect.trials.reached_rate_min", raw.reached_rate_min)?,
        path_length_mean: raw
            .path_length_mean
            .as_deref()
            .map(|range| length_range(check, "expect.trials.path_length_mean", range))
            .transpose()?,
    })
}

/// `"0x0123abcd…"` → the 64-bit value.
fn parse_digest(text: &str) -> Option<u64> {
    let hex = text.strip_prefix("0x")?;
    if hex.is_empty() || hex.len() > 16 || !hex.bytes().all(|b| b.is_ascii_hexdigit()) {
        return None;
    }
    u64::from_str_radix(hex, 16).ok()
}
