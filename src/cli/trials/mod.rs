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
//!
//! Files: [`args`] (flags, raw → validated), [`record`] (`--record`
//! re-runs), [`report`] (table, JSON, CSV, figure), [`progress`] (the bar).

mod args;
mod progress;
mod record;
mod report;

pub use args::{RawTrialsAction, RawTrialsArgs, Record, TrialsArgs, TrialsCommand};
use progress::Progress;
use record::{record_trial, trial_log_name};
use report::{plot, report};

use super::Status;
use super::run::scenario_stem;
use anyhow::{Context, Result};
use pnf_sim::Scenario;
use pnf_sim::trials::{Study, StudyHooks, StudyOptions, TrialRow, run_study};
use std::io::IsTerminal;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Runs the command; see the module documentation.
pub fn run(command: &TrialsCommand, interrupted: Arc<AtomicBool>) -> Result<Status> {
    match command {
        TrialsCommand::Run(args) => run_trials(args, interrupted),
        TrialsCommand::Merge {
            files,
            json,
            csv,
            allow_incomplete,
        } => {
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
            if study.complete || *allow_incomplete {
                Ok(Status::Success)
            } else {
                eprintln!(
                    "error: the merged study is incomplete ({} of {} runs): a shard is missing or was interrupted (--allow-incomplete accepts it)",
                    study.rows.len(),
                    study.trials * study.controllers.len() as u64
                );
                Ok(Status::ExpectationFailed)
            }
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
