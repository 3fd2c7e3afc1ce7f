//! The study's report: the Table-1 layout, JSON, CSV and the figure.

use anyhow::{Context, Result};
use pnf_sim::ControllerKind;
use pnf_sim::trials::{ControllerSummary, Stats, Study};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Prints the summary (table or JSON) and writes the CSV.
pub(super) fn report(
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
        "predicted %",
        "start overlap %",
        "left world",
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
            s.predicted_path_risk
                .map_or("n/a".to_string(), |p| format!("{:.2}", 100.0 * p)),
            format!(
                "{:.2}",
                100.0 * s.start_overlaps as f64 / s.trials.max(1) as f64
            ),
            s.left_world.to_string(),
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

pub(super) fn plot(study: &Study, title: &str, path: &Path) -> Result<()> {
    let summaries = study.summaries()?;
    let mut figure = pnf_plot::TrialsFigure::new(format!("{title}: {} trials", study.trials));
    figure.failure_label = "failure rate (≥ 1 contact)".to_string();
    for s in &summaries {
        let color = match s.controller {
            ControllerKind::Pnf => pnf_plot::colour::PNF,
            ControllerKind::Nf => pnf_plot::colour::NF,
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
