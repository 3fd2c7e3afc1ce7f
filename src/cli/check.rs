//! `pnf check SCENARIO [--json]`: the paper's problem statement on the
//! command line — is convergence guaranteed for this scene at its `k`, and
//! if not, why, and which `k` would certify it (`pnf_core::convergence`).
//! The scene is the one a run's admissibility gate judges: the PNF at the
//! run's resolved levels (for `path_risk = ε` the levels the budget search
//! finds, not ε itself) on the planning belief (prior obstacles, the
//! robot's mid-run estimator variance; docs/risk.md §2). `k = "auto"` is
//! resolved by the same search a run uses and reported at the k it
//! certified. An inadmissible scene is a verdict (INADMISSIBLE, exit 1),
//! not an input error. After the verdict come the figures of `pnf risk`
//! for the file's controller (the plan's predicted path risk).

use anyhow::Result;
use pnf_core::convergence::{
    CheckOptions, ConvergenceReport, CriticalKind, Verdict, check_convergence,
};
use pnf_sim::controller::ControllerLevels;
use pnf_sim::scenario::KChoice;
use pnf_sim::{ControllerKind, Scenario, ScenarioVisitor, TypedScenario};
use serde_json::json;
use std::io::Write;
use std::path::Path;

/// Runs the check and prints the report; `Ok(false)` if not guaranteed
/// (or inadmissible).
pub fn run(path: &Path, json: bool, mut out: impl Write) -> Result<bool> {
    let scenario = Scenario::from_file(path)?;
    let (mut report, risk) = scenario.visit(Check)?;
    let guaranteed = report.verdict == Verdict::Guaranteed;
    let kind = scenario.controller().kind;
    match &risk {
        Ok(prediction) => {
            report
                .lines
                .extend(super::risk::describe(&scenario, kind, prediction));
            report.json["risk"] = super::risk::prediction_json(&scenario, kind, prediction);
        }
        Err(reason) => {
            report
                .lines
                .push(format!("  path risk: not predicted ({reason})"));
            report.json["risk"] = serde_json::Value::Null;
        }
    }
    if json {
        serde_json::to_writer_pretty(&mut out, &report.json)?;
        writeln!(out)?;
    } else {
        for line in report.lines {
            writeln!(out, "{line}")?;
        }
    }
    Ok(guaranteed)
}

/// The check's verdict, its JSON form and its text lines.
struct Report {
    verdict: Verdict,
    json: serde_json::Value,
    lines: Vec<String>,
}

/// The path-risk prediction for the file's controller, or why there is
/// none.
type RiskFigures = std::result::Result<pnf_sim::risk::RiskPrediction, String>;

/// The check at the scenario's dimension.
struct Check;

impl ScenarioVisitor for Check {
    type Output = Result<(Report, RiskFigures)>;
    fn visit<const N: usize>(self, scenario: TypedScenario<'_, N>) -> Self::Output {
        let (report, k, pnf_levels) = self.verdict(&scenario)?;
        let kind = scenario.controller().kind;
        // The k and, for the PNF, the levels the verdict already resolved
        // (a k search or a path-risk budget search is not run twice).
        let prediction = match (k, kind, pnf_levels) {
            (Some(k), ControllerKind::Pnf, Some(levels)) => {
                pnf_sim::risk::predict(&scenario, kind, k, &levels).map(Some)
            }
            (Some(k), _, _) => {
                pnf_sim::risk::levels_and_prediction(&scenario, kind, k).map(|(_, p)| p)
            }
            // No certified k: the run's own error says why.
            (None, _, _) => pnf_sim::simulation::resolve_k_typed(&scenario).map(|_| None),
        };
        let risk = match prediction {
            Ok(Some(prediction)) => Ok(prediction),
            Ok(None) => Err("no plan could be made at the file's threshold".to_string()),
            Err(error) => Err(error.to_string()),
        };
        Ok((report, risk))
    }
}

impl Check {
    /// The report, the k a run uses (`None` if `k = "auto"` certifies
    /// none) and, for a numeric k, the PNF levels it judged.
    fn verdict<const N: usize>(
        &self,
        scenario: &TypedScenario<'_, N>,
    ) -> Result<(Report, Option<f64>, Option<ControllerLevels>)> {
        let start = scenario.robot_mean();
        match scenario.controller().k {
            KChoice::Value(k) => {
                let levels = scenario.resolve_levels(ControllerKind::Pnf, k)?;
                let belief = pnf_sim::risk::planning::planning_belief(scenario);
                let scene = scenario
                    .controller_config(ControllerKind::Pnf, k)
                    .with_levels(&levels)
                    .scene(&belief);
                let report = check_convergence(&scene, &start, &CheckOptions::default())?;
                Ok((describe(scenario, k, None, &report)?, Some(k), Some(levels)))
            }
            // `k = "auto"`: the search a run uses; the report at the k it
            // certified (at k = 1, where it starts, when none is certified).
            KChoice::Auto => {
                let search = pnf_sim::simulation::search_k_typed(scenario)?;
                let k = search.k.unwrap_or(pnf_core::convergence::K_SEARCH_START);
                let tried: Vec<f64> = search.trials.iter().map(|t| t.k).collect();
                let report = describe(scenario, k, Some(&tried), &search.report)?;
                Ok((report, search.k, None))
            }
        }
    }
}

/// The report's text and JSON; `auto` holds the k values the search tried.
fn describe<const N: usize>(
    scenario: &TypedScenario<'_, N>,
    k: f64,
    auto: Option<&[f64]>,
    report: &ConvergenceReport<N>,
) -> Result<Report> {
    let verdict = report.verdict;
    let mut lines = Vec::new();
    let verdict_text = match verdict {
        Verdict::Guaranteed => "GUARANTEED",
        Verdict::NotGuaranteed => "NOT GUARANTEED",
        Verdict::Inadmissible => "INADMISSIBLE",
    };
    lines.push(format!(
        "{}: convergence at k = {k}{}: {verdict_text}",
        scenario.file(),
        if auto.is_some() {
            " (k = \"auto\")"
        } else {
            ""
        }
    ));
    if let Some(tried) = auto {
        let list: Vec<String> = tried.iter().map(|k| k.to_string()).collect();
        lines.push(format!("  k search tried: {}", list.join(", ")));
    }
    let admissibility = &report.admissibility;
    for (index, extent) in admissibility.region_extents.iter().enumerate() {
        lines.push(match extent {
            Some((lo, hi)) if lo == hi => format!("  obstacle {index}: Δ-region radius {hi:.4}"),
            Some((lo, hi)) => format!(
                "  obstacle {index}: Δ-region (not a ball: anisotropic belief) extends {lo:.4} to {hi:.4} from the mean"
            ),
            None => format!("  obstacle {index}: never binds (its collision probability stays below the threshold)"),
        });
    }
    if !admissibility.issues.is_empty() {
        lines.push(format!("  inadmissible: {admissibility}"));
    }
    if report.paper_bound.is_none()
        && admissibility.is_admissible()
        && scenario.scenario().is_anisotropic()
    {
        lines.push(
            "  paper bound (Eq. N(ε)): does not apply (its gradient lemma assumes isotropic beliefs; the certificate decides)"
                .to_string(),
        );
    }
    if let Some(bound) = &report.paper_bound {
        lines.push(format!(
            "  paper bound (sufficient, Eq. N(ε)): k ≥ {:.4e} at ε = {:.4e}: {}",
            bound.n_epsilon,
            bound.epsilon,
            if report.paper_bound_holds {
                format!("holds at k = {k}")
            } else {
                format!("not met at k = {k}")
            }
        ));
        let thin: Vec<String> = bound
            .floored
            .iter()
            .enumerate()
            .filter(|(_, floored)| **floored)
            .map(|(i, _)| match i {
                0 => "the world boundary".to_string(),
                i => format!("obstacle {}", i - 1),
            })
            .collect();
        if !thin.is_empty() {
            lines.push(format!(
                "    thin beliefs ({}): the lemma's 1/s² is taken at the floored barrier width w = {} × the contact radius (R_i; r_r for the world), not at s (docs/math.md §4.1; at s = 0 it would be infinite)",
                thin.join(", "),
                pnf_core::threshold::BARRIER_WIDTH_RATIO
            ));
        }
    }
    let mut minima = Vec::new();
    if let Some(certificate) = &report.certificate {
        lines.push(format!(
            "  certificate at k = {}: {} critical points from {} seeds ({} seeds reach the target)",
            certificate.k,
            certificate.critical_points.len(),
            certificate.seeds,
            certificate.seeds_reaching_target
        ));
        for point in &certificate.critical_points {
            let kind = match point.kind {
                CriticalKind::Minimum => "spurious minimum".to_string(),
                CriticalKind::Saddle { index } => format!("saddle (index {index})"),
                CriticalKind::Maximum => "maximum".to_string(),
                CriticalKind::Degenerate => "degenerate".to_string(),
            };
            let position: Vec<f64> = point.position.iter().copied().collect();
            lines.push(format!("    {kind} at {position:.3?}"));
            if point.kind == CriticalKind::Minimum {
                minima.push(position);
            }
        }
        if !certificate.passes() && verdict == Verdict::Guaranteed {
            lines.push(format!(
                "    the certificate does not pass at this k ({}; Morse sum {} ≠ {}): at large k the critical points lie within about 1/k of the Δ-boundaries, below its resolution; the verdict rests on the paper bound",
                if certificate.spurious_minima().count() > 0 {
                    "spurious minima found"
                } else {
                    "incomplete"
                },
                certificate.morse_sum,
                certificate.expected_morse_sum
            ));
        }
    }
    match report.smallest_certified_k {
        Some(k) if verdict != Verdict::Guaranteed => {
            lines.push(format!("  smallest certified k: {k}"))
        }
        None if verdict == Verdict::NotGuaranteed => lines.push(
            if report
                .certificate
                .as_ref()
                .is_some_and(|c| c.spurious_minima().count() == 0)
            {
                "  no k up to the search limit completes the certificate (critical points missed: Morse sum mismatch)".into()
            } else {
                "  no k up to the search limit removes the spurious minima".into()
            },
        ),
        _ => {}
    }
    let value = json!({
        "scenario": scenario.file(),
        "k": k,
        "k_auto": auto.is_some(),
        "k_tried": auto,
        "verdict": verdict_text.to_lowercase().replace(' ', "_"),
        "region_radii": admissibility.region_radii,
        "region_extents": admissibility.region_extents,
        "free_world_radius": admissibility.free_world_radius,
        "free_world_extent": admissibility.free_world_extent,
        "issues": admissibility.issues.iter().map(|issue| issue.to_string()).collect::<Vec<_>>(),
        "paper_bound": report.paper_bound.as_ref().map(|b| json!({"n_epsilon": b.n_epsilon, "epsilon": b.epsilon, "holds": report.paper_bound_holds, "floored": b.floored})),
        "spurious_minima": minima,
        "smallest_certified_k": report.smallest_certified_k,
    });
    Ok(Report {
        verdict,
        json: value,
        lines,
    })
}
