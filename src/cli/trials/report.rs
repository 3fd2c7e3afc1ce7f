//! The study's report: the Table-1 layout and the figure (the CSV and
//! JSON are streamed by [`super::output`]).

use anyhow::Result;
use pnf_sim::ControllerKind;
use pnf_sim::trials::{ControllerSummary, Stats, StudyEnd};
use std::io::Write;
use std::path::Path;
use std::time::Duration;

/// Prints the text summary: the study line and the Table-1 table, then the
/// recorded logs.
pub(super) fn print_table(
    end: &StudyEnd,
    elapsed: Option<Duration>,
    recorded: &[String],
) -> Result<()> {
    let info = &end.info;
    let mut out = std::io::stdout().lock();
    write!(
        out,
        "{}: {} trials, seed {}, k = {}",
        info.scenario,
        info.trials,
        info.seed,
        super::super::numbers::readable(info.k)
    )?;
    if let Some(shard) = info.shard {
        write!(out, ", shard {shard}")?;
    }
    if !end.complete {
        write!(out, " (INCOMPLETE: {} runs finished)", end.runs)?;
    }
    if let Some(elapsed) = elapsed {
        write!(out, ", {:.2} s wall", elapsed.as_secs_f64())?;
    }
    writeln!(out)?;
    write_table(&mut out, &info.threshold, &end.summaries)?;
    for path in recorded {
        writeln!(out, "log: {path}")?;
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

pub(super) fn plot(
    end: &StudyEnd,
    lengths: Vec<(ControllerKind, Vec<f64>)>,
    title: &str,
    path: &Path,
) -> Result<()> {
    let mut figure = pnf_plot::TrialsFigure::new(format!("{title}: {} trials", end.info.trials));
    figure.failure_label = "failure rate (≥ 1 contact)".to_string();
    let mut lengths = lengths;
    for s in &end.summaries {
        let color = match s.controller {
            ControllerKind::Pnf => pnf_plot::colour::PNF,
            ControllerKind::Nf => pnf_plot::colour::NF,
        };
        let values = lengths
            .iter_mut()
            .find(|(c, _)| *c == s.controller)
            .map(|(_, v)| std::mem::take(v))
            .unwrap_or_default();
        figure.controllers.push(pnf_plot::ControllerTrials::new(
            s.controller.as_str().to_uppercase(),
            color,
            s.trials,
            s.failures,
            values,
        ));
    }
    let svg = pnf_plot::trials_figure(&figure)?;
    pnf_plot::save(&svg, path)?;
    Ok(())
}
