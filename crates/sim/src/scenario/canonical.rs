//! The canonical text of a scenario, hashed by shard fingerprints.
//!
//! Rule: one `key = value` line per value, keys in a fixed order (the order
//! of the scenario format), numbers as the 16 hex digits of their IEEE-754
//! bit pattern (exact, no formatting choice involved), enums as their file
//! words, absent optional values as `none`. The file label is excluded.
//! Every struct is destructured exhaustively, so a new field that is not
//! written here does not compile. The text changes only when the scenario
//! format does (then fingerprints of older shards no longer match, which
//! is the point).

use std::fmt::Write as _;

use super::{
    ControllerSpec, CovarianceModel, KChoice, ObstacleSpec, Placement, RiskAllocation, RobotSpec,
    Scenario, SensorSpec, SensorsSpec, SimulationSpec, ThresholdSpec, TruthMode,
};
use crate::expect::{Expectation, LengthRange, RunExpectation, TrialExpectation};

struct Text(String);

impl Text {
    fn number(&mut self, key: &str, value: f64) {
        let _ = writeln!(self.0, "{key} = {:016x}", value.to_bits());
    }
    fn word(&mut self, key: &str, value: impl std::fmt::Display) {
        let _ = writeln!(self.0, "{key} = {value}");
    }
    fn numbers(&mut self, key: &str, values: &[f64]) {
        let parts: Vec<String> = values
            .iter()
            .map(|v| format!("{:016x}", v.to_bits()))
            .collect();
        let _ = writeln!(self.0, "{key} = [{}]", parts.join(","));
    }
    fn optional_number(&mut self, key: &str, value: Option<f64>) {
        match value {
            Some(v) => self.number(key, v),
            None => self.word(key, "none"),
        }
    }
    fn optional_word<T: std::fmt::Display>(&mut self, key: &str, value: Option<T>) {
        match value {
            Some(v) => self.word(key, v),
            None => self.word(key, "none"),
        }
    }
    fn range(&mut self, key: &str, value: Option<LengthRange>) {
        match value {
            Some(r) => self.numbers(key, &[r.min, r.max]),
            None => self.word(key, "none"),
        }
    }
}

/// See the module documentation.
pub(super) fn text(scenario: &Scenario) -> String {
    let Scenario {
        file: _,
        description,
        world_radius,
        target_tolerance,
        seed,
        robot,
        obstacles,
        controller,
        sensors,
        simulation,
        truth,
        reject_start_overlap,
        expect,
        placement,
    } = scenario;
    let mut out = Text(String::from("pnf-scenario canonical v1\n"));
    out.optional_word("description", description.as_deref().map(escape));
    out.word("dimension", scenario.dimension());
    out.number("world_radius", *world_radius);
    out.number("target_tolerance", *target_tolerance);
    out.word("seed", seed);
    let RobotSpec {
        radius,
        std,
        speed_limit,
    } = robot;
    out.number("robot.radius", *radius);
    out.number("robot.std", *std);
    out.number("robot.speed_limit", *speed_limit);
    for (index, ObstacleSpec { radius, std }) in obstacles.iter().enumerate() {
        out.number(&format!("obstacles[{index}].radius"), *radius);
        out.number(&format!("obstacles[{index}].std"), *std);
    }
    positions(&mut out, placement);
    let ControllerSpec {
        kind,
        k,
        threshold,
        slow_radius,
        admissibility,
        nf_inflation,
        covariance_model,
    } = controller;
    out.word("controller.kind", kind.as_str());
    match k {
        KChoice::Value(k) => out.number("controller.k", *k),
        KChoice::Auto => out.word("controller.k", "auto"),
    }
    match threshold {
        ThresholdSpec::MaxCollisionProbability(d) => {
            out.number("controller.max_collision_probability", *d)
        }
        ThresholdSpec::Confidence(c) => out.number("controller.confidence", *c),
        ThresholdSpec::PathRisk { budget, allocation } => {
            out.number("controller.path_risk", *budget);
            // Uniform is the default and printed as before, so the
            // fingerprints of existing files do not move.
            if *allocation != RiskAllocation::Uniform {
                out.word("controller.risk_allocation", allocation.as_str());
            }
        }
    }
    out.number("controller.slow_radius", *slow_radius);
    out.word("controller.admissibility", format!("{admissibility:?}"));
    if *nf_inflation != pnf_core::field::NfInflation::Combined {
        out.word("controller.nf_inflation", nf_inflation.as_str());
    }
    // Exact is the default and not printed, so fingerprints do not move.
    if *covariance_model != CovarianceModel::Exact {
        out.word("controller.covariance_model", covariance_model.as_str());
    }
    let SensorsSpec {
        robot: robot_sensor,
        obstacles: obstacle_sensor,
        robot_axes,
        obstacle_axes,
        obstacle_range_bearing,
    } = sensors;
    let dimension = match placement {
        Placement::Planar(_) => 2,
        Placement::Spatial(_) => 3,
    };
    for (name, SensorSpec { std, rate }, axes) in [
        ("robot", robot_sensor, robot_axes),
        ("obstacles", obstacle_sensor, obstacle_axes),
    ] {
        out.number(&format!("sensors.{name}.std"), *std);
        out.number(&format!("sensors.{name}.rate"), *rate);
        // Per-axis STDs only where given (isotropic texts unchanged).
        if let Some(axes) = axes {
            out.numbers(&format!("sensors.{name}.axes"), &axes[..dimension]);
        }
    }
    if let Some(range_bearing) = obstacle_range_bearing {
        out.numbers("sensors.obstacles.range_bearing", range_bearing);
    }
    let SimulationSpec {
        estimator,
        process_noise,
        physics,
        time_step,
        time_limit,
    } = simulation;
    out.word("simulation.estimator", estimator.as_str());
    out.number("simulation.process_noise", *process_noise);
    out.word("simulation.physics", physics.as_str());
    out.number("simulation.time_step", *time_step);
    out.number("simulation.time_limit", *time_limit);
    out.word(
        "truth.mode",
        match truth {
            TruthMode::Sampled => "sampled",
            TruthMode::Given => "given",
        },
    );
    if *reject_start_overlap {
        out.word("truth.reject_start_overlap", true);
    }
    expectation(&mut out, expect);
    out.0
}

fn positions(out: &mut Text, placement: &Placement) {
    fn write<const N: usize>(out: &mut Text, p: &super::Positions<N>) {
        out.numbers("target", p.target.as_slice());
        out.numbers("robot.mean", p.robot_mean.as_slice());
        for (index, mean) in p.obstacle_means.iter().enumerate() {
            out.numbers(&format!("obstacles[{index}].mean"), mean.as_slice());
        }
        // Full covariances (row-major) only where given, so the texts of
        // isotropic scenarios are unchanged.
        if let Some(covariance) = &p.robot_covariance {
            out.numbers("robot.cov", covariance.transpose().as_slice());
        }
        for (index, covariance) in p.obstacle_covariances.iter().enumerate() {
            if let Some(covariance) = covariance {
                out.numbers(
                    &format!("obstacles[{index}].cov"),
                    covariance.transpose().as_slice(),
                );
            }
        }
        if let Some(truth) = &p.given_truth {
            out.numbers("truth.robot", truth.robot.as_slice());
            for (index, centre) in truth.obstacles.iter().enumerate() {
                out.numbers(&format!("truth.obstacles[{index}]"), centre.as_slice());
            }
        }
    }
    match placement {
        Placement::Planar(p) => write(out, p),
        Placement::Spatial(p) => write(out, p),
    }
}

fn expectation(out: &mut Text, expect: &Expectation) {
    let Expectation { run, trials } = expect;
    let RunExpectation {
        reached,
        termination,
        max_contacts,
        path_length,
        min_clearance,
        max_collision_probability,
        digest,
    } = run;
    out.optional_word("expect.reached", *reached);
    out.optional_word("expect.termination", *termination);
    out.optional_word("expect.max_contacts", *max_contacts);
    out.range("expect.path_length", *path_length);
    out.optional_number("expect.min_clearance", *min_clearance);
    out.optional_number(
        "expect.max_collision_probability",
        *max_collision_probability,
    );
    out.optional_word("expect.digest", *digest);
    if let Some(TrialExpectation {
        trials,
        seed,
        controllers,
        failure_rate_max,
        reached_rate_min,
        path_length_mean,
    }) = trials
    {
        out.word("expect.trials.trials", trials);
        out.optional_word("expect.trials.seed", *seed);
        let names: Vec<&str> = controllers.iter().map(|c| c.as_str()).collect();
        out.word("expect.trials.controllers", names.join(","));
        out.optional_number("expect.trials.failure_rate_max", *failure_rate_max);
        out.optional_number("expect.trials.reached_rate_min", *reached_rate_min);
        out.range("expect.trials.path_length_mean", *path_length_mean);
    }
}

/// Newlines and backslashes escaped, so a description stays one line.
fn escape(text: &str) -> String {
    text.replace('\\', "\\\\").replace('\n', "\\n")
}
