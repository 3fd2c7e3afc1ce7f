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
//! Rows stream to `--csv` and `--json` in study order as runs finish (a
//! bounded reorder window, `pnf_sim::trials::stream_study`); summaries are
//! accumulated in O(1) memory; `--record` re-runs a trial when its row is
//! handed on. `merge` reads shard files in bounded memory too.
//!
//! SIGINT stops starting new runs and new recordings (a log being written
//! is finished; logs written so far stay complete); the runs finished so
//! far are summarised (marked incomplete) and the command exits 130.
//!
//! Files: [`args`] (flags, raw → validated), [`output`] (the streamed CSV
//! and JSON, `--record`), [`merge`] (reading shard files), [`record`]
//! (`--record` re-runs), [`report`] (table, figure), [`progress`] (the bar).

mod args;
mod merge;
mod output;
mod progress;
mod record;
mod report;

pub use args::{RawTrialsAction, RawTrialsArgs, Record, TrialsArgs, TrialsCommand};
use output::{Output, Recording};
use progress::Progress;
use report::{plot, print_table};

use super::Status;
use super::run::scenario_stem;
use anyhow::Result;
use pnf_sim::Scenario;
use pnf_sim::trials::{StudyEnd, StudyHooks, StudyOptions, TrialRow, stream_study};
use std::io::IsTerminal;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

/// Runs the command; see the module documentation.
pub fn run(command: &TrialsCommand, interrupted: Arc<AtomicBool>) -> Result<Status> {
    match command {
        TrialsCommand::Run(args) => run_trials(args, interrupted),
        TrialsCommand::Merge {
            files,
            json,
            csv,
            allow_incomplete,
            timings,
        } => {
            let started = Instant::now();
            let mut output = Output::open(*json, csv.as_deref(), false, None)?;
            // As for a study (`run_trials`): close what was begun.
            let (end, recorded) =
                merge::merge_files(files, &mut output).map_err(|error| output.abort(error))?;
            output.recorded = recorded;
            finish(&mut output, &end, *json, *timings, started.elapsed(), false)?;
            if end.complete || *allow_incomplete {
                Ok(Status::Success)
            } else {
                eprintln!(
                    "error: the merged study is incomplete ({} of {} runs): a shard is missing or was interrupted (--allow-incomplete accepts it)",
                    end.runs,
                    end.info.runs()
                );
                Ok(Status::ExpectationFailed)
            }
        }
    }
}

/// Ends the streamed outputs: the JSON trailer or the text table.
fn finish(
    output: &mut Output<'_>,
    end: &StudyEnd,
    json: bool,
    timings: bool,
    elapsed: Duration,
    wall_in_text: bool,
) -> Result<()> {
    let timings = timings.then(|| serde_json::json!({ "wall_seconds": elapsed.as_secs_f64() }));
    output.finish(end, timings)?;
    if !json {
        print_table(end, wall_in_text.then_some(elapsed), &output.recorded)?;
    }
    Ok(())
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
        window: 0,
    };
    let runs = args
        .shard
        .map_or(args.trials, |s| s.trials_in(args.trials))
        .saturating_mul(args.controllers.len() as u64);
    let show = !args.quiet && std::io::stderr().is_terminal();
    let bar = Progress::new(runs, show);
    let progress = |row: &TrialRow| bar.update(row);
    let hooks = StudyHooks {
        progress: Some(&progress),
        interrupted: Some(&interrupted),
    };
    let recording = (args.record != Record::None).then_some(Recording {
        scenario: &scenario,
        args,
        text: &text,
        interrupted: &interrupted,
    });
    let mut output = Output::open(
        args.json,
        args.csv.as_deref(),
        args.plot.is_some(),
        recording,
    )?;
    let started = Instant::now();
    let end = stream_study(&scenario, &options, &hooks, &mut output);
    bar.finish();
    // On failure the rows so far stay readable (a closed JSON document);
    // the error is reported once, by the caller.
    let end = end.map_err(|error| output.abort(error))?;
    let elapsed = started.elapsed();
    finish(&mut output, &end, args.json, args.timings, elapsed, true)?;
    if let Some(path) = &args.plot {
        let lengths = output.lengths.take().unwrap_or_default();
        plot(&end, lengths, &scenario_stem(&args.scenario), path)?;
    }
    Ok(if end.complete {
        Status::Success
    } else {
        Status::Interrupted
    })
}
