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
use pnf_log::{LiveServer, Recorder, RecorderOptions};
use pnf_sim::{ControllerKind, Observer, Scenario, ScenarioVisitor, Simulation, TypedScenario};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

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
    /// `--live [--live-port P] [--rate X]`: serve the run to a viewer.
    pub live: Option<pnf_log::LiveOptions>,
    /// `--max-log-size`: the largest estimated log a run may start with.
    pub max_log_size: u64,
}

/// The default `--max-log-size`: 4 GiB.
pub const DEFAULT_MAX_LOG_SIZE: u64 = 4 << 30;

/// Parses a byte count: digits with an optional `K`, `M`, `G` or `T`
/// suffix (binary multiples; `B`, `iB` and lower case accepted).
pub fn parse_size(text: &str) -> Result<u64> {
    let trimmed = text.trim();
    let upper = trimmed.to_ascii_uppercase();
    let body = upper
        .strip_suffix("IB")
        .or_else(|| upper.strip_suffix('B'))
        .unwrap_or(&upper);
    let (digits, shift) = match body.chars().last() {
        Some('K') => (&body[..body.len() - 1], 10),
        Some('M') => (&body[..body.len() - 1], 20),
        Some('G') => (&body[..body.len() - 1], 30),
        Some('T') => (&body[..body.len() - 1], 40),
        _ => (body, 0),
    };
    let value: u64 = digits.trim().parse().map_err(|_| {
        anyhow::anyhow!("expected a byte count such as 500M, 4G or 1048576, got {trimmed:?}")
    })?;
    value
        .checked_mul(1u64 << shift)
        .ok_or_else(|| anyhow::anyhow!("{trimmed:?} is more bytes than fit in 64 bits"))
}

/// An upper estimate of a run's log size if it runs to its time limit:
/// per step the metrics, transforms, truth pose and observations
/// (≈ 160 B + 40 B per obstacle after LZ4), plus the scene (≈ 30 kB per
/// simulated second: robot every 0.05 s, beliefs when they change, the
/// path every 0.25 s). Calibrated on the bundled scenes (27–64 kB per
/// simulated second measured, BENCHMARKS.md); deliberately high.
pub fn estimated_log_bytes(time_limit: f64, time_step: f64, obstacles: usize) -> f64 {
    let steps = (time_limit / time_step).ceil();
    steps * (160.0 + 40.0 * obstacles as f64) + time_limit * 30_000.0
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
        let simulation = scenario.simulation();
        let estimate = estimated_log_bytes(
            simulation.time_limit,
            simulation.time_step,
            scenario.obstacles().len(),
        );
        if estimate > args.max_log_size as f64 {
            bail!(
                "{}: the log of a run to its time limit ({} s at time step {} s) is estimated at {}, more than --max-log-size {}; raise --max-log-size, shorten [simulation] time_limit, or run with --no-log",
                args.scenario.display(),
                super::numbers::readable(simulation.time_limit),
                super::numbers::readable(simulation.time_step),
                super::numbers::bytes(estimate.min(u64::MAX as f64) as u64),
                super::numbers::bytes(args.max_log_size),
            );
        }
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

/// A one-line progress report on stderr for runs longer than
/// [`Progress::DELAY`], when stderr is a terminal: simulated time against
/// the time limit, steps per second, log size.
struct Progress {
    enabled: bool,
    start: Instant,
    last: Option<Instant>,
    time_limit: f64,
    shown: bool,
}

impl Progress {
    /// Wall time before the first report.
    const DELAY: Duration = Duration::from_secs(2);
    /// Wall time between reports.
    const INTERVAL: Duration = Duration::from_millis(500);

    fn new(time_limit: f64) -> Self {
        Self {
            enabled: std::io::stderr().is_terminal(),
            start: Instant::now(),
            last: None,
            time_limit,
            shown: false,
        }
    }

    fn update(&mut self, time: f64, steps: u64, log: Option<&Path>) {
        // Cheap when off or not due: one branch, then one clock read.
        if !self.enabled {
            return;
        }
        let now = Instant::now();
        let due = match self.last {
            None => now.duration_since(self.start) >= Self::DELAY,
            Some(last) => now.duration_since(last) >= Self::INTERVAL,
        };
        if !due {
            return;
        }
        self.last = Some(now);
        let elapsed = now.duration_since(self.start).as_secs_f64();
        let log_size = log
            .and_then(|path| std::fs::metadata(path).ok())
            .map_or(String::new(), |m| {
                format!(", log {}", super::numbers::bytes(m.len()))
            });
        eprint!(
            "\r  t = {:.2} s of {} s, {} steps ({:.0} steps/s){log_size}   ",
            time,
            super::numbers::readable(self.time_limit),
            steps,
            steps as f64 / elapsed.max(1e-9)
        );
        self.shown = true;
    }

    /// Erases the line (before the outcome is printed).
    fn clear(&mut self) {
        if self.shown {
            eprint!("\r{:80}\r", "");
            self.shown = false;
        }
    }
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
    let (recorder, mut live) = match (&args.live, recorder) {
        (Some(options), Some(mut recorder)) => {
            // The log exists now: a failure to serve finishes it first.
            let server = match LiveServer::start(options.clone()) {
                Ok(server) => server,
                Err(error) => {
                    let _ =
                        recorder.finish(None, &serde_json::json!({ "error": error.to_string() }));
                    return Err(error.into());
                }
            };
            recorder.attach_live(&server)?;
            (Some(recorder), Some(server))
        }
        (_, recorder) => (recorder, None),
    };
    if let Some(server) = &live {
        eprintln!(
            "live view: {} (in Foxglove: Open connection → Foxglove WebSocket); waiting for a viewer to subscribe (Ctrl-C to stop)",
            server.url()
        );
        if server.wait_for_viewer(Duration::from_millis(500), &interrupted) {
            eprintln!(
                "live view: viewer connected, playing at {}× real time",
                args.live.as_ref().map_or(1.0, |o| o.rate)
            );
        }
    }
    let mut observer = LogObserver::new(recorder, &simulation);
    let mut progress = Progress::new(scenario.simulation().time_limit);
    let step_result = loop {
        if interrupted.load(Ordering::SeqCst) {
            break Ok(None);
        }
        match simulation.step_observed(&mut observer) {
            Ok(Some(termination)) => break Ok(Some(termination)),
            Ok(None) => {}
            Err(error) => break Err(error),
        }
        if let Some(server) = live.as_mut() {
            server.pace(simulation.time());
        }
        progress.update(simulation.time(), simulation.steps(), log_path.as_deref());
    };
    progress.clear();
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
    if let Some(server) = live.take() {
        // The last scene was just sent: give the viewer a moment to receive
        // it before the server closes the connection.
        std::thread::sleep(Duration::from_millis(500));
        drop(server);
    }
    if let Some(error) = log_error {
        return Err(error).context("recording the log failed (the file was finalised)");
    }
    let termination = step_result?;
    let mut stdout = std::io::stdout().lock();
    let Some(outcome) = outcome.filter(|_| termination.is_some()) else {
        if args.json {
            let value = serde_json::json!({
                "interrupted": true,
                "time": simulation.time(),
                "steps": simulation.steps(),
                "seed": seed,
                "seed_hex": format!("{seed:#018x}"),
                "log": written.as_ref().map(|p| p.display().to_string()),
            });
            serde_json::to_writer_pretty(&mut stdout, &value)?;
            writeln!(stdout)?;
            return Ok(Status::Interrupted);
        }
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
