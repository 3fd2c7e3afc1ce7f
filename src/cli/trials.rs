//! `pnf trials SCENARIO --trials N …`: a Monte-Carlo study of one scenario
//! (both controllers on the same seeds), summarised in the layout of the
//! paper's Table 1; and `pnf trials merge FILES…`, which joins the `--json`
//! outputs of `--shard` runs.
//!
//! Trial `i` runs with seed `SplitMix64(S ⊕ i·0x9E3779B97F4A7C15)` (see
//! `pnf_sim::trials`), for every controller, so `pnf run SCENARIO --seed
//! <seed> --controller <c>` reproduces it. `--record failures` re-runs each
//! failed trial (≥ 1 real contact) with the MCAP recorder of `pnf run` and
//! writes `<scenario>-<controller>-trial<index>-seed<seed>.mcap`.
//!
//! SIGINT stops starting new runs; the runs finished so far are summarised
//! (marked incomplete) and the command exits 130.

use super::Status;
use super::observer::LogObserver;
use super::run::scenario_stem;
use anyhow::{Context, Result, bail};
use pnf_log::{Recorder, RecorderOptions};
use pnf_sim::trials::{
    ControllerSummary, Shard, Stats, Study, StudyHooks, StudyOptions, TrialRow, run_study,
};
use pnf_sim::{
    ControllerKind, Scenario, ScenarioVisitor, Simulation, TrajectoryDigest, TypedScenario,
};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// `pnf trials merge`.
#[derive(Debug, clap::Subcommand)]
pub enum RawTrialsAction {
    /// Join the `--json` outputs of `--shard` runs of one study (same
    /// scenario, seed, trial count and controllers) and summarise them.
    Merge {
        /// The shard JSON files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Print the merged study (summary and per-trial rows) as JSON.
        #[arg(long)]
        json: bool,
        /// Write one CSV row per trial to FILE.
        #[arg(long, value_name = "FILE")]
        csv: Option<PathBuf>,
    },
}

/// The flags of `pnf trials SCENARIO`.
#[derive(Debug, clap::Args)]
pub struct RawTrialsArgs {
    /// The scenario file (TOML).
    #[arg(required = true)]
    scenario: Option<PathBuf>,
    /// Number of trials N.
    #[arg(long, required = true)]
    trials: Option<u64>,
    /// Study seed S (default: the scenario's `seed`).
    #[arg(long)]
    seed: Option<u64>,
    /// Controllers compared on every trial, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "pnf,nf", value_parser = ["pnf", "nf"])]
    controllers: Vec<String>,
    /// Worker threads (default: the available cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Print the full summary and per-trial rows as JSON.
    #[arg(long)]
    json: bool,
    /// Write one CSV row per trial to FILE.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Which trials to record as MCAP logs.
    #[arg(long, default_value = "none", value_parser = ["none", "failures", "all"])]
    record: String,
    /// Directory of the recorded logs.
    #[arg(long, value_name = "DIR", default_value = "logs")]
    record_dir: PathBuf,
    /// Run only the trial indices ≡ I (mod COUNT).
    #[arg(long, value_name = "I/COUNT")]
    shard: Option<String>,
    /// Draw failure rates and path lengths to FILE (.svg or .png).
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Build every field afresh (for benchmarking the field cache; the
    /// results are identical).
    #[arg(long, hide = true)]
    no_field_cache: bool,
}

/// Which trials get an MCAP log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Record {
    /// None.
    None,
    /// Trials with at least one real contact.
    Failures,
    /// Every run.
    All,
}

/// Validated `pnf trials SCENARIO` arguments.
#[derive(Debug, Clone)]
pub struct TrialsArgs {
    scenario: PathBuf,
    trials: u64,
    seed: Option<u64>,
    controllers: Vec<ControllerKind>,
    jobs: usize,
    json: bool,
    csv: Option<PathBuf>,
    record: Record,
    record_dir: PathBuf,
    shard: Option<Shard>,
    plot: Option<PathBuf>,
    quiet: bool,
    field_cache: bool,
}

/// A validated `pnf trials` command.
#[derive(Debug, Clone)]
pub enum TrialsCommand {
    /// Run a study.
    Run(TrialsArgs),
    /// Merge shard outputs.
    Merge {
        /// Shard JSON files.
        files: Vec<PathBuf>,
        /// `--json`.
        json: bool,
        /// `--csv`.
        csv: Option<PathBuf>,
    },
}

impl TrialsCommand {
    /// Validates the raw clap values.
    pub fn from_raw(action: Option<RawTrialsAction>, raw: RawTrialsArgs) -> Result<Self> {
        if let Some(RawTrialsAction::Merge { files, json, csv }) = action {
            return Ok(TrialsCommand::Merge { files, json, csv });
        }
        let scenario = raw
            .scenario
            .context("trials: the SCENARIO argument is required")?;
        let trials = raw.trials.context("trials: --trials N is required")?;
        if trials == 0 {
            bail!("--trials: must be at least 1, got 0");
        }
        let mut controllers = Vec::new();
        for name in &raw.controllers {
            let kind = match name.as_str() {
                "pnf" => ControllerKind::Pnf,
                "nf" => ControllerKind::Nf,
                other => bail!("--controllers: expected pnf or nf, got `{other}`"),
            };
            if controllers.contains(&kind) {
                bail!("--controllers: `{name}` is listed twice");
            }
            controllers.push(kind);
        }
        let jobs = match raw.jobs {
            Some(0) => bail!("--jobs: must be at least 1, got 0"),
            Some(j) => j,
            None => 0,
        };
        let record = match raw.record.as_str() {
            "none" => Record::None,
            "failures" => Record::Failures,
            "all" => Record::All,
            other => bail!("--record: expected none, failures or all, got `{other}`"),
        };
        let shard = raw.shard.as_deref().map(Shard::parse).transpose()?;
        Ok(TrialsCommand::Run(TrialsArgs {
            scenario,
            trials,
            seed: raw.seed,
            controllers,
            jobs,
            json: raw.json,
            csv: raw.csv,
            record,
            record_dir: raw.record_dir,
            shard,
            plot: raw.plot,
            quiet: raw.quiet,
            field_cache: !raw.no_field_cache,
        }))
    }
}

/// Runs the command; see the module documentation.
pub fn run(command: &TrialsCommand, interrupted: Arc<AtomicBool>) -> Result<Status> {
    match command {
        TrialsCommand::Run(args) => run_trials(args, interrupted),
        TrialsCommand::Merge { files, json, csv } => {
            let mut parts = Vec::with_capacity(files.len());
            for file in files {
                let text = std::fs::read_to_string(file)
                    .with_context(|| format!("{}: cannot read", file.display()))?;
                let study: Study = serde_json::from_str(&text).with_context(|| {
                    format!("{}: not the --json output of pnf trials", file.display())
                })?;
                parts.push(study);
            }
            let study = Study::merge(parts)?;
            report(&study, *json, csv.as_deref(), None)?;
            Ok(Status::Success)
        }
    }
}

fn run_trials(args: &TrialsArgs, interrupted: Arc<AtomicBool>) -> Result<Status> {
    // Read once: the same text is parsed and attached to recorded logs.
    let text = pnf_sim::scenario::read_scenario_text(&args.scenario)?;
    let scenario = Scenario::from_toml_str(&text, &args.scenario.display().to_string())?;
    let options = StudyOptions {
        trials: args.trials,
        seed: args.seed.unwrap_or(scenario.seed()),
        controllers: args.controllers.clone(),
        jobs: args.jobs,
        shard: args.shard,
        field_cache: args.field_cache,
    };
    let runs = (0..args.trials)
        .filter(|i| args.shard.is_none_or(|s| s.contains(*i)))
        .count() as u64
        * args.controllers.len() as u64;
    let show = !args.quiet && std::io::stderr().is_terminal();
    let bar = Progress::new(runs, show);
    let progress = |row: &TrialRow| bar.update(row);
    let hooks = StudyHooks {
        progress: Some(&progress),
        interrupted: Some(&interrupted),
    };
    let started = Instant::now();
    let study = run_study(&scenario, &options, &hooks)?;
    bar.finish();
    let elapsed = started.elapsed();

    let mut recorded = Vec::new();
    if args.record != Record::None {
        for row in &study.rows {
            if interrupted.load(Ordering::SeqCst) {
                break;
            }
            if args.record == Record::All || row.failed() {
                let path = args.record_dir.join(trial_log_name(&args.scenario, row));
                record_trial(&scenario, &args.scenario, &text, row, study.k, &path)?;
                recorded.push(path);
            }
        }
    }
    report(
        &study,
        args.json,
        args.csv.as_deref(),
        Some((elapsed, &recorded)),
    )?;
    if let Some(path) = &args.plot {
        plot(&study, &scenario_stem(&args.scenario), path)?;
    }
    Ok(if study.complete {
        Status::Success
    } else {
        Status::Interrupted
    })
}

/// `<scenario>-<controller>-trial<index>-seed<seed>.mcap`.
pub fn trial_log_name(scenario: &Path, row: &TrialRow) -> String {
    format!(
        "{}-{}-trial{}-seed{}.mcap",
        scenario_stem(scenario),
        row.controller.as_str(),
        row.index,
        row.seed
    )
}

/// Re-runs one trial with the recorder of `pnf run` (overwriting `path`),
/// with the study's resolved `k` (no second `k = "auto"` search).
fn record_trial(
    scenario: &Scenario,
    scenario_path: &Path,
    text: &str,
    row: &TrialRow,
    k: f64,
    path: &Path,
) -> Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create directory", dir.display()))?;
    }
    let digest = scenario.visit(RecordTrial {
        scenario,
        scenario_path,
        text,
        row,
        k,
        path,
    })?;
    if digest != row.digest {
        bail!(
            "{}: the recorded re-run of trial {} has digest {digest}, the study run {}",
            path.display(),
            row.index,
            row.digest
        );
    }
    Ok(())
}

/// One recorded re-run at the scenario's dimension.
struct RecordTrial<'a> {
    scenario: &'a Scenario,
    scenario_path: &'a Path,
    text: &'a str,
    row: &'a TrialRow,
    k: f64,
    path: &'a Path,
}

impl ScenarioVisitor for RecordTrial<'_> {
    type Output = Result<TrajectoryDigest>;
    fn visit<const N: usize>(self, typed: TypedScenario<'_, N>) -> Self::Output {
        let RecordTrial {
            scenario,
            scenario_path,
            text,
            row,
            k,
            path,
        } = self;
        let mut simulation = Simulation::with_k(&typed, row.seed, Some(row.controller), k)?;
        let info = super::observer::run_info(scenario, scenario_path, text, row.seed, &simulation);
        let options = RecorderOptions {
            overwrite: true,
            ..RecorderOptions::default()
        };
        let recorder = Recorder::create(path, info, options)?;
        let mut observer = LogObserver::new(Some(recorder), &simulation);
        let result = simulation.run(&mut observer);
        observer.close_episodes(&simulation.contacts().close_open_episodes(simulation.time()));
        let outcome_json = match &result {
            Ok(outcome) => serde_json::to_value(outcome)?,
            Err(error) => serde_json::json!({ "error": error.to_string() }),
        };
        if let Some(error) = observer.take_error() {
            let _ = observer.finish(&outcome_json);
            return Err(error).context("recording the log failed");
        }
        observer.finish(&outcome_json)?;
        Ok(result?.digest)
    }
}

/// Prints the summary (table or JSON) and writes the CSV.
fn report(
    study: &Study,
    json: bool,
    csv: Option<&Path>,
    run: Option<(Duration, &[PathBuf])>,
) -> Result<()> {
    let summaries = study.summaries()?;
    if let Some(path) = csv {
        write_csv(study, path)?;
    }
    let mut out = std::io::stdout().lock();
    if json {
        let mut value = serde_json::to_value(study)?;
        if let Some(object) = value.as_object_mut() {
            object.insert("summary".into(), serde_json::to_value(&summaries)?);
            if let Some((elapsed, recorded)) = run {
                object.insert("wall_seconds".into(), elapsed.as_secs_f64().into());
                object.insert(
                    "recorded".into(),
                    serde_json::json!(
                        recorded
                            .iter()
                            .map(|p| p.display().to_string())
                            .collect::<Vec<_>>()
                    ),
                );
            }
        }
        serde_json::to_writer_pretty(&mut out, &value)?;
        writeln!(out)?;
        return Ok(());
    }
    let runs = study.rows.len();
    write!(
        out,
        "{}: {} trials, seed {}, k = {}",
        study.scenario, study.trials, study.seed, study.k
    )?;
    if let Some(shard) = study.shard {
        write!(out, ", shard {shard}")?;
    }
    if !study.complete {
        write!(out, " (INCOMPLETE: {runs} runs finished)")?;
    }
    if let Some((elapsed, _)) = run {
        write!(out, ", {:.2} s wall", elapsed.as_secs_f64())?;
    }
    writeln!(out)?;
    write_table(&mut out, &study.threshold, &summaries)?;
    if let Some((_, recorded)) = run {
        for path in recorded {
            writeln!(out, "log: {}", path.display())?;
        }
    }
    Ok(())
}

fn fmt_stats(stats: &Option<Stats>, f: impl Fn(&Stats) -> String) -> String {
    stats.as_ref().map_or("n/a".to_string(), f)
}

/// The paper's Table 1 columns (method, path length, STD, failure %) and
/// the extra ones.
fn write_table(
    out: &mut impl Write,
    threshold: &str,
    summaries: &[ControllerSummary],
) -> Result<()> {
    let header = [
        "threshold",
        "method",
        "path length",
        "STD",
        "failure %",
        "95% CI",
        "reached %",
        "contacts/trial",
        "time to goal",
        "clearance mean",
        "clearance min",
        "max P",
        "terminations",
    ];
    let mut rows: Vec<Vec<String>> = vec![header.iter().map(|s| s.to_string()).collect()];
    for s in summaries {
        let terminations = s
            .terminations
            .iter()
            .map(|(k, v)| format!("{k} {v}"))
            .collect::<Vec<_>>()
            .join(", ");
        rows.push(vec![
            threshold.to_string(),
            s.controller.as_str().to_uppercase(),
            fmt_stats(&s.path_length, |p| format!("{:.2}", p.mean)),
            fmt_stats(&s.path_length, |p| {
                p.std.map_or("n/a".to_string(), |x| format!("{x:.2}"))
            }),
            format!("{:.2}", 100.0 * s.failure_rate),
            format!(
                "[{:.2}, {:.2}]",
                100.0 * s.failure_ci_lower,
                100.0 * s.failure_ci_upper
            ),
            format!("{:.1}", 100.0 * s.reached_rate),
            format!("{:.3}", s.contacts_per_trial),
            fmt_stats(&s.time_to_goal, |t| format!("{:.2} s", t.mean)),
            fmt_stats(&s.min_clearance, |c| format!("{:.3}", c.mean)),
            fmt_stats(&s.min_clearance, |c| format!("{:.3}", c.min)),
            fmt_stats(&s.max_collision_probability, |p| format!("{:.4}", p.max)),
            terminations,
        ]);
    }
    let widths: Vec<usize> = (0..header.len())
        .map(|c| rows.iter().map(|r| r[c].chars().count()).max().unwrap_or(0))
        .collect();
    for row in &rows {
        let line = row
            .iter()
            .zip(&widths)
            .map(|(cell, w)| format!("{cell:<w$}"))
            .collect::<Vec<_>>()
            .join("  ");
        writeln!(out, "{}", line.trim_end())?;
    }
    Ok(())
}

/// The CSV columns, one row per run.
pub const CSV_HEADER: &str = "index,seed,controller,reached,termination,time,steps,path_length,min_clearance,contacts,contact_time,max_penetration,max_collision_probability,digest";

fn write_csv(study: &Study, path: &Path) -> Result<()> {
    let mut text = String::from(CSV_HEADER);
    text.push('\n');
    for r in &study.rows {
        text.push_str(&format!(
            "{},{},{},{},{},{:?},{},{:?},{},{},{:?},{:?},{:?},{}\n",
            r.index,
            r.seed,
            r.controller.as_str(),
            r.reached,
            r.termination.as_str(),
            r.time,
            r.steps,
            r.path_length,
            r.min_clearance.map_or(String::new(), |c| format!("{c:?}")),
            r.contacts,
            r.contact_time,
            r.max_penetration,
            r.max_collision_probability,
            r.digest
        ));
    }
    std::fs::write(path, text).with_context(|| format!("{}: cannot write", path.display()))
}

fn plot(study: &Study, title: &str, path: &Path) -> Result<()> {
    let summaries = study.summaries()?;
    let mut figure = pnf_plot::TrialsFigure::new(format!("{title}: {} trials", study.trials));
    figure.failure_label = "failure rate (≥ 1 contact)".to_string();
    for s in &summaries {
        let color = match s.controller {
            ControllerKind::Pnf => pnf_plot::Rgb(31, 119, 180),
            ControllerKind::Nf => pnf_plot::Rgb(214, 39, 40),
        };
        let lengths = study
            .rows
            .iter()
            .filter(|r| r.controller == s.controller)
            .map(|r| r.path_length)
            .collect();
        figure.controllers.push(pnf_plot::ControllerTrials::new(
            s.controller.as_str().to_uppercase(),
            color,
            s.trials,
            s.failures,
            lengths,
        ));
    }
    let svg = pnf_plot::trials_figure(&figure)?;
    pnf_plot::save(&svg, path)?;
    Ok(())
}

/// A one-line progress bar on stderr: done, rate, ETA, contacts so far.
struct Progress {
    total: u64,
    show: bool,
    done: AtomicU64,
    contacts: AtomicU64,
    started: Instant,
    last_draw: Mutex<Option<Instant>>,
}

impl Progress {
    fn new(total: u64, show: bool) -> Self {
        Progress {
            total,
            show,
            done: AtomicU64::new(0),
            contacts: AtomicU64::new(0),
            started: Instant::now(),
            last_draw: Mutex::new(None),
        }
    }

    fn update(&self, row: &TrialRow) {
        let done = self.done.fetch_add(1, Ordering::SeqCst) + 1;
        let contacts = self.contacts.fetch_add(row.contacts, Ordering::SeqCst) + row.contacts;
        if !self.show {
            return;
        }
        let Ok(mut last) = self.last_draw.lock() else {
            return;
        };
        let now = Instant::now();
        if done < self.total && last.is_some_and(|t| now - t < Duration::from_millis(100)) {
            return;
        }
        *last = Some(now);
        self.draw(done, contacts);
    }

    fn draw(&self, done: u64, contacts: u64) {
        let elapsed = self.started.elapsed().as_secs_f64();
        let rate = done as f64 / elapsed.max(1e-9);
        let eta = (self.total - done.min(self.total)) as f64 / rate.max(1e-9);
        let width = 30usize;
        let filled = (width as u64 * done / self.total.max(1)) as usize;
        eprint!(
            "\r[{}{}] {done}/{} runs  {rate:.1} runs/s  ETA {eta:.0} s  contacts {contacts}  ",
            "#".repeat(filled),
            ".".repeat(width - filled),
            self.total
        );
    }

    fn finish(&self) {
        if self.show {
            eprint!("\r{}\r", " ".repeat(90));
        }
    }
}
