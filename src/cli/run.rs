//! `pnf run SCENARIO`: one closed-loop run, its outcome printed, its log
//! recorded (unless `--no-log`).
//!
//! Order of events, so that nothing is lost and no half file is written
//! for bad input: the scenario is parsed and validated and the simulation
//! built *before* the log file is created; an existing log is refused
//! unless `--force`. During the run a recorder observes every step. SIGINT
//! (Ctrl-C) stops the run after the current step, finishes the log with an
//! `interrupted` outcome and exits 130; a simulation error mid-run also
//! finishes the log before the error is reported.

use super::Status;
use super::observer::LogObserver;
use anyhow::{Context, Result, bail};
use pnf_log::{Recorder, RecorderOptions};
use pnf_sim::{ControllerKind, Observer, Scenario, ScenarioVisitor, Simulation, TypedScenario};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Where the log goes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LogTarget {
    /// `logs/<scenario>-<controller>-seed<N>.mcap`.
    Default,
    /// `--log PATH`.
    Path(PathBuf),
    /// `--no-log`.
    Disabled,
}

/// Validated arguments of `pnf run`.
#[derive(Debug, Clone)]
pub struct RunArgs {
    /// The scenario file.
    pub scenario: PathBuf,
    /// `--seed`, else the scenario's own seed.
    pub seed: Option<u64>,
    /// `--controller`, else the scenario's.
    pub controller: Option<ControllerKind>,
    /// `--json`: print the full outcome as JSON.
    pub json: bool,
    /// Log destination.
    pub log: LogTarget,
    /// `--force`: overwrite an existing log.
    pub force: bool,
}

/// The file stem used in log names and metadata.
pub fn scenario_stem(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scenario".to_string())
}

/// `logs/<scenario>-<controller>-seed<N>.mcap`.
pub fn default_log_path(scenario: &Path, controller: ControllerKind, seed: u64) -> PathBuf {
    PathBuf::from("logs").join(format!(
        "{}-{}-seed{seed}.mcap",
        scenario_stem(scenario),
        controller.as_str()
    ))
}

/// Runs the command; see the module documentation.
pub fn run(args: &RunArgs, interrupted: Arc<AtomicBool>) -> Result<Status> {
    // Read once: the same text is parsed and attached to the log.
    let text = pnf_sim::scenario::read_scenario_text(&args.scenario)?;
    let scenario = Scenario::from_toml_str(&text, &args.scenario.display().to_string())?;
    let seed = args.seed.unwrap_or(scenario.seed());
    let controller = args.controller.unwrap_or(scenario.controller().kind);
    let log_path = match &args.log {
        LogTarget::Default => Some(default_log_path(&args.scenario, controller, seed)),
        LogTarget::Path(path) => Some(path.clone()),
        LogTarget::Disabled => None,
    };
    if let Some(path) = &log_path {
        check_log_path(path, &args.scenario, args.force)?;
    }
    scenario.visit(Drive {
        scenario: &scenario,
        text: &text,
        args,
        seed,
        controller,
        log_path,
        interrupted,
    })
}

/// Refuses a log path that is a directory, the run's own scenario file, or
/// an existing file without `--force`.
fn check_log_path(path: &Path, scenario: &Path, force: bool) -> Result<()> {
    if path.is_dir() {
        bail!(
            "{}: --log: is a directory (give a file path such as {}/run.mcap)",
            path.display(),
            path.display()
        );
    }
    let same_file = match (std::fs::canonicalize(path), std::fs::canonicalize(scenario)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if same_file {
        bail!(
            "{}: --log: is the scenario file being run; refusing to overwrite it (even with --force)",
            path.display()
        );
    }
    if path.exists() && !force {
        bail!(
            "{}: log file already exists (use --force to overwrite, or --log PATH / --no-log)",
            path.display()
        );
    }
    Ok(())
}

/// The run at the scenario's dimension.
struct Drive<'a> {
    scenario: &'a Scenario,
    text: &'a str,
    args: &'a RunArgs,
    seed: u64,
    controller: ControllerKind,
    log_path: Option<PathBuf>,
    interrupted: Arc<AtomicBool>,
}

impl ScenarioVisitor for Drive<'_> {
    type Output = Result<Status>;
    fn visit<const N: usize>(self, typed: TypedScenario<'_, N>) -> Result<Status> {
        let simulation = Simulation::new(&typed, self.seed, Some(self.controller))?;
        drive(
            simulation,
            self.scenario,
            self.text,
            self.args,
            self.seed,
            self.log_path,
            self.interrupted,
        )
    }
}

fn drive<const N: usize>(
    mut simulation: Simulation<N>,
    scenario: &Scenario,
    text: &str,
    args: &RunArgs,
    seed: u64,
    log_path: Option<PathBuf>,
    interrupted: Arc<AtomicBool>,
) -> Result<Status> {
    let recorder = match &log_path {
        Some(path) => {
            let info = super::observer::run_info(scenario, &args.scenario, text, seed, &simulation);
            let options = RecorderOptions {
                overwrite: args.force,
                ..RecorderOptions::default()
            };
            Some(Recorder::create(path, info, options)?)
        }
        None => None,
    };
    let mut observer = LogObserver::new(recorder, &simulation);
    let step_result = loop {
        if interrupted.load(Ordering::SeqCst) {
            break Ok(None);
        }
        match simulation.step_observed(&mut observer) {
            Ok(Some(termination)) => break Ok(Some(termination)),
            Ok(None) => {}
            Err(error) => break Err(error),
        }
    };
    // Episodes still open (the run ended, was interrupted or failed while
    // touching) get their `ended` record at the last time, as in recorded
    // trials.
    observer.close_episodes(&simulation.contacts().close_open_episodes(simulation.time()));
    let outcome = simulation.outcome();
    if let Some(outcome) = &outcome {
        observer.on_finish(outcome);
    }
    let log_error = observer.take_error();
    let outcome_json = match (&step_result, &outcome) {
        (Ok(_), Some(outcome)) => serde_json::to_value(outcome)?,
        (Ok(_), None) => serde_json::json!({
            "interrupted": true, "time": simulation.time(), "steps": simulation.steps(), "seed": seed,
        }),
        (Err(error), _) => {
            serde_json::json!({ "error": error.to_string(), "time": simulation.time() })
        }
    };
    let written = observer.finish(&outcome_json)?;
    if let Some(error) = log_error {
        return Err(error).context("recording the log failed (the file was finalised)");
    }
    let termination = step_result?;
    let mut stdout = std::io::stdout().lock();
    let Some(outcome) = outcome.filter(|_| termination.is_some()) else {
        writeln!(
            stdout,
            "interrupted at t = {:.3} s after {} steps",
            simulation.time(),
            simulation.steps()
        )?;
        if let Some(path) = &written {
            writeln!(stdout, "log: {} (finalised)", path.display())?;
        }
        return Ok(Status::Interrupted);
    };
    // A file's single-run `[expect]` describes its own seed and controller:
    // checked only for that run (`pnf regress` checks every expectation).
    let own_run = seed == scenario.seed() && outcome.controller == scenario.controller().kind;
    let failures = if own_run {
        scenario.expect().run.check(&outcome)
    } else {
        Vec::new()
    };
    if args.json {
        let mut value = serde_json::to_value(&outcome)?;
        if let Some(object) = value.as_object_mut() {
            object.insert(
                "log".into(),
                serde_json::json!(written.as_ref().map(|p| p.display().to_string())),
            );
            object.insert(
                "expectation_failures".into(),
                serde_json::json!(failures.iter().map(|f| f.to_string()).collect::<Vec<_>>()),
            );
        }
        serde_json::to_writer_pretty(&mut stdout, &value)?;
        writeln!(stdout)?;
    } else {
        let clearance = outcome
            .min_clearance
            .map_or("n/a".to_string(), |c| format!("{c:.3}"));
        writeln!(
            stdout,
            "{}: {} with {} (seed {}, k = {}): {} at t = {:.2} s",
            scenario_stem(&args.scenario),
            if outcome.reached {
                "reached the target"
            } else {
                "did not reach the target"
            },
            outcome.controller.as_str(),
            outcome.seed,
            outcome.k,
            outcome.termination.as_str(),
            outcome.time
        )?;
        writeln!(
            stdout,
            "  path length {:.3}, contacts {}, min clearance {clearance}, max believed collision probability {:.4}, digest {}",
            outcome.path_length,
            outcome.contacts,
            outcome.max_collision_probability,
            outcome.digest
        )?;
        if let Some(path) = &written {
            writeln!(stdout, "  log: {}", path.display())?;
        }
        for failure in &failures {
            writeln!(stdout, "  FAILED {failure}")?;
        }
    }
    Ok(if failures.is_empty() {
        Status::Success
    } else {
        Status::ExpectationFailed
    })
}
