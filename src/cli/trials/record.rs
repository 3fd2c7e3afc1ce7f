//! `--record`: re-running chosen trials with the recorder of `pnf run`.

use super::super::observer::LogObserver;
use super::super::run::scenario_stem;
use anyhow::{Context, Result, bail};
use pnf_log::{Recorder, RecorderOptions};
use pnf_sim::trials::TrialRow;
use pnf_sim::{Scenario, ScenarioVisitor, Simulation, TrajectoryDigest, TypedScenario};
use std::path::Path;

/// `<scenario>-<controller>-trial<index>-seed<seed>.mcap`.
pub(super) fn trial_log_name(scenario: &Path, row: &TrialRow) -> String {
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
pub(super) fn record_trial(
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
        let info =
            super::super::observer::run_info(scenario, scenario_path, text, row.seed, &simulation);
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
