//! `pnf frontier SCENARIO --levels L1,L2,… --trials N [--controllers …]
//! [--seed S] [--jobs J] [--json] [--csv FILE] [--plot FILE]`: methods
//! compared at equal *realised* risk.
//!
//! For each per-instant level Δ (the PNF's `max_collision_probability`,
//! the NF's inflation `z = Φ⁻¹(1 − Δ/2)`) and each controller, a study of
//! `N` trials on the same seeds (`pnf trials` with the scenario's threshold
//! replaced by Δ): realised failure rate with its Clopper–Pearson interval,
//! mean path length, and the predicted path risk. `--plot` draws each
//! method's risk–length frontier (failure rate against mean path length);
//! comparing the curves at the same failure rate says which method is
//! shorter at equal realised risk.

use super::Status;
use anyhow::{Result, bail};
use pnf_core::field::NfInflation;
use pnf_sim::scenario::ThresholdSpec;
use pnf_sim::trials::{StudyHooks, StudyOptions, SummariesOnly, stream_study};
use pnf_sim::{ControllerKind, Scenario};
use serde::Serialize;
use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Validated arguments of `pnf frontier`.
#[derive(Debug, Clone)]
pub struct FrontierArgs {
    /// The scenario file.
    pub scenario: PathBuf,
    /// The per-instant levels Δ, each in (0, 1).
    pub levels: Vec<f64>,
    /// Trials per level and controller.
    pub trials: u64,
    /// Controllers.
    pub controllers: Vec<ControllerKind>,
    /// Study seed (default: the scenario's).
    pub seed: Option<u64>,
    /// Worker threads (0: all cores).
    pub jobs: usize,
    /// Print JSON.
    pub json: bool,
    /// Write the rows as CSV.
    pub csv: Option<PathBuf>,
    /// Draw the frontier (`.svg` or `.png`).
    pub plot: Option<PathBuf>,
    /// NF inflation rules to compare (each an NF series; `combined` is the
    /// scenario default).
    pub nf_inflations: Vec<NfInflation>,
}

/// Parses `--nf-inflation combined,obstacle,uniform`.
pub fn parse_inflations(words: &[String]) -> Result<Vec<NfInflation>> {
    let mut list = Vec::new();
    for word in words {
        let inflation = match word.as_str() {
            "combined" => NfInflation::Combined,
            "obstacle" => NfInflation::Obstacle,
            "uniform" => NfInflation::Uniform,
            other => bail!("--nf-inflation: expected combined, obstacle or uniform, got `{other}`"),
        };
        if list.contains(&inflation) {
            bail!("--nf-inflation: `{word}` is listed twice");
        }
        list.push(inflation);
    }
    Ok(list)
}

/// Parses `--levels 0.01,0.05,…`.
pub fn parse_levels(text: &str) -> Result<Vec<f64>> {
    let mut levels = Vec::new();
    for part in text.split(',') {
        let level: f64 = part
            .trim()
            .parse()
            .map_err(|_| anyhow::anyhow!("--levels: `{part}` is not a number"))?;
        if !(level > 0.0 && level < 1.0) {
            bail!(
                "--levels: every level must lie strictly between 0 and 1, got {}",
                super::numbers::readable(level)
            );
        }
        levels.push(level);
    }
    if levels.is_empty() {
        bail!("--levels: give at least one level");
    }
    Ok(levels)
}

/// One operating point.
#[derive(Debug, Clone, Serialize)]
pub struct FrontierRow {
    /// The per-instant level Δ.
    pub level: f64,
    /// The controller.
    pub controller: ControllerKind,
    /// The NF's inflation rule (`combined` for the PNF rows).
    pub nf_inflation: &'static str,
    /// The series it belongs to (`PNF`, `NF`, `NF (obstacle STD)`, …).
    pub method: String,
    /// Trials run.
    pub trials: u64,
    /// Trials with a real contact.
    pub failures: u64,
    /// `failures / trials`.
    pub failure_rate: f64,
    /// 95 % Clopper–Pearson interval, lower end.
    pub failure_ci_lower: f64,
    /// Upper end.
    pub failure_ci_upper: f64,
    /// Mean true path length.
    pub mean_path_length: f64,
    /// Fraction of trials that reached the target.
    pub reached_rate: f64,
    /// The predicted path risk of the plan at this level.
    pub predicted_path_risk: Option<f64>,
}

/// The series name of a controller under an NF inflation rule.
fn method_label(controller: ControllerKind, inflation: NfInflation, own: NfInflation) -> String {
    match (controller, inflation) {
        (ControllerKind::Pnf, _) => "PNF".to_string(),
        (ControllerKind::Nf, i) if i == own => "NF".to_string(),
        (ControllerKind::Nf, NfInflation::Combined) => "NF (combined STD)".to_string(),
        (ControllerKind::Nf, NfInflation::Obstacle) => "NF (obstacle STD)".to_string(),
        (ControllerKind::Nf, NfInflation::Uniform) => "NF (uniform margin)".to_string(),
    }
}

/// Runs the command.
pub fn run(args: &FrontierArgs, interrupted: Arc<AtomicBool>) -> Result<Status> {
    if let Some(plot) = &args.plot {
        super::plot::check_extension(plot)?;
    }
    if let Some(csv) = &args.csv {
        super::plot::check_output_path(csv)?;
    }
    let scenario = Scenario::from_file(&args.scenario)?;
    let seed = args.seed.unwrap_or(scenario.seed());
    let mut rows: Vec<FrontierRow> = Vec::new();
    let mut skipped: Vec<(f64, String)> = Vec::new();
    // The methods: every controller with the scenario's own NF rule, then
    // each further NF inflation rule asked for.
    let own = scenario.controller().nf_inflation;
    let mut methods: Vec<(Vec<ControllerKind>, NfInflation)> =
        vec![(args.controllers.clone(), own)];
    if args.controllers.contains(&ControllerKind::Nf) {
        for &inflation in &args.nf_inflations {
            if inflation != own {
                methods.push((vec![ControllerKind::Nf], inflation));
            }
        }
    }
    for &level in &args.levels {
        for (controllers, inflation) in &methods {
            if interrupted.load(Ordering::SeqCst) {
                break;
            }
            let at_level = scenario
                .clone()
                .with_nf_inflation(*inflation)
                .with_threshold(ThresholdSpec::MaxCollisionProbability(level))?;
            let mut options = StudyOptions::new(args.trials, seed, controllers.clone());
            options.jobs = args.jobs;
            let hooks = StudyHooks {
                progress: None,
                interrupted: Some(&interrupted),
            };
            let study = match stream_study(&at_level, &options, &hooks, &mut SummariesOnly) {
                Ok(study) => study,
                // A level whose scene is inadmissible has no convergence
                // guarantee: it is reported and skipped, not run.
                Err(pnf_sim::trials::TrialsError::Trial { source, .. })
                    if matches!(*source, pnf_sim::SimError::Inadmissible { .. }) =>
                {
                    skipped.push((level, source.to_string()));
                    continue;
                }
                Err(other) => return Err(other.into()),
            };
            for s in study.summaries {
                let method = method_label(s.controller, *inflation, own);
                rows.push(FrontierRow {
                    level,
                    controller: s.controller,
                    nf_inflation: inflation.as_str(),
                    method,
                    trials: s.trials,
                    failures: s.failures,
                    failure_rate: s.failure_rate,
                    failure_ci_lower: s.failure_ci_lower,
                    failure_ci_upper: s.failure_ci_upper,
                    mean_path_length: s.path_length.map_or(f64::NAN, |p| p.mean),
                    reached_rate: s.reached_rate,
                    predicted_path_risk: s.predicted_path_risk,
                });
            }
        }
    }
    if let Some(path) = &args.csv {
        let mut text = String::from(
            "level,method,controller,nf_inflation,trials,failures,failure_rate,failure_ci_lower,failure_ci_upper,mean_path_length,reached_rate,predicted_path_risk\n",
        );
        for r in &rows {
            text.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{},{},{}\n",
                r.level,
                r.method,
                r.controller.as_str(),
                r.nf_inflation,
                r.trials,
                r.failures,
                r.failure_rate,
                r.failure_ci_lower,
                r.failure_ci_upper,
                r.mean_path_length,
                r.reached_rate,
                r.predicted_path_risk
                    .map_or(String::new(), |p| p.to_string())
            ));
        }
        std::fs::write(path, text)
            .map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", path.display()))?;
    }
    if let Some(path) = &args.plot {
        let mut names: Vec<String> = Vec::new();
        for r in &rows {
            if !names.contains(&r.method) {
                names.push(r.method.clone());
            }
        }
        let series = names
            .iter()
            .map(|name| pnf_plot::FrontierSeries {
                label: name.clone(),
                color: match name.as_str() {
                    "PNF" => pnf_plot::colour::PNF,
                    "NF" => pnf_plot::colour::NF,
                    "NF (obstacle STD)" => pnf_plot::PALETTE[4],
                    "NF (uniform margin)" => pnf_plot::PALETTE[2],
                    _ => pnf_plot::PALETTE[3],
                },
                points: rows
                    .iter()
                    .filter(|r| &r.method == name)
                    .map(|r| pnf_plot::FrontierPoint {
                        level: r.level,
                        failure_rate: r.failure_rate,
                        failure_lower: r.failure_ci_lower,
                        failure_upper: r.failure_ci_upper,
                        mean_length: r.mean_path_length,
                    })
                    .collect(),
            })
            .collect();
        let figure = pnf_plot::FrontierFigure {
            title: format!(
                "{}: risk–length frontier, {} trials per point",
                super::run::scenario_stem(&args.scenario),
                args.trials
            ),
            series,
        };
        let svg = pnf_plot::frontier_figure(&figure)?;
        pnf_plot::save(&svg, path)?;
    }
    let mut out = std::io::stdout().lock();
    if args.json {
        serde_json::to_writer_pretty(
            &mut out,
            &serde_json::json!({
                "scenario": scenario.file(),
                "seed": seed,
                "trials": args.trials,
                "rows": rows,
                "skipped": skipped.iter().map(|(level, why)| serde_json::json!({"level": level, "reason": why})).collect::<Vec<_>>(),
            }),
        )?;
        writeln!(out)?;
    } else {
        writeln!(
            out,
            "{}: {} trials per level and controller, seed {seed}",
            scenario.file(),
            args.trials
        )?;
        writeln!(
            out,
            "level      method               failure %  95% CI           predicted %  mean length  reached %"
        )?;
        for r in &rows {
            writeln!(
                out,
                "{:<10} {:<20} {:<10.2} [{:>6.2}, {:>6.2}]  {:<12} {:<12.2} {:.1}",
                super::numbers::readable(r.level),
                r.method,
                100.0 * r.failure_rate,
                100.0 * r.failure_ci_lower,
                100.0 * r.failure_ci_upper,
                r.predicted_path_risk
                    .map_or("n/a".to_string(), |p| format!("{:.2}", 100.0 * p)),
                r.mean_path_length,
                100.0 * r.reached_rate
            )?;
        }
        for (level, why) in &skipped {
            writeln!(
                out,
                "skipped level {}: {why}",
                super::numbers::readable(*level)
            )?;
        }
        if let Some(path) = &args.plot {
            writeln!(out, "wrote {}", path.display())?;
        }
    }
    Ok(if interrupted.load(Ordering::SeqCst) {
        Status::Interrupted
    } else {
        Status::Success
    })
}
