//! `pnf check SCENARIO [--json]`: the paper's problem statement on the
//! command line — is convergence guaranteed for this scene at its `k`, and
//! if not, why, and which `k` would certify it (`pnf_core::convergence`).
//! The scene is the one a run's controller starts from (prior beliefs,
//! PNF, the scenario's threshold); `k = "auto"` is checked at k = 2 and
//! searched upwards.

use anyhow::{Result, bail};
use pnf_core::convergence::{
    AdmissibilityIssue, CheckOptions, ConvergenceReport, CriticalKind, Verdict, check_convergence,
};
use pnf_sim::scenario::KChoice;
use pnf_sim::{ControllerKind, PhysicsAdapter, Scenario, Simulation};
use serde_json::json;
use std::io::Write;
use std::path::Path;

/// Runs the check and prints the report; `Ok(false)` if not guaranteed.
pub fn run(path: &Path, json: bool, mut out: impl Write) -> Result<bool> {
    let scenario = Scenario::from_file(path)?;
    let k = match scenario.controller.k {
        KChoice::Value(k) => k,
        KChoice::Auto => 2.0,
    };
    let report = match scenario.dimension {
        2 => report::<2, pnf_sim::Planar>(&scenario, k)?,
        3 => report::<3, pnf_sim::Spatial>(&scenario, k)?,
        other => bail!("{}: dimension: must be 2 or 3, got {other}", path.display()),
    };
    let guaranteed = report.0 == Verdict::Guaranteed;
    if json {
        serde_json::to_writer_pretty(&mut out, &report.1)?;
        writeln!(out)?;
    } else {
        for line in report.2 {
            writeln!(out, "{line}")?;
        }
    }
    Ok(guaranteed)
}

fn issue_text(issue: &AdmissibilityIssue) -> String {
    match issue {
        AdmissibilityIssue::EmptyFreeWorld => {
            "the free world is empty (exit probability too high everywhere)".into()
        }
        AdmissibilityIssue::StartInRegion { obstacle } => {
            format!("the start is inside obstacle {obstacle}'s Δ-region")
        }
        AdmissibilityIssue::TargetInRegion { obstacle } => {
            format!("the target is inside obstacle {obstacle}'s Δ-region")
        }
        AdmissibilityIssue::StartOutsideWorld => "the start is outside the free world".into(),
        AdmissibilityIssue::TargetOutsideWorld => "the target is outside the free world".into(),
        AdmissibilityIssue::RegionsOverlap { first, second } => {
            format!("the Δ-regions of obstacles {first} and {second} overlap")
        }
        AdmissibilityIssue::RegionTouchesBoundary { obstacle } => {
            format!("obstacle {obstacle}'s Δ-region reaches the workspace boundary")
        }
    }
}

type Report = (Verdict, serde_json::Value, Vec<String>);

fn report<const N: usize, P: PhysicsAdapter<N>>(scenario: &Scenario, k: f64) -> Result<Report> {
    let probe = Simulation::<N, P>::with_k(scenario, scenario.seed, Some(ControllerKind::Pnf), k)?;
    let belief = probe.belief();
    let scene = probe.controller_config().scene(belief);
    let start = belief.robot.mean;
    let report: ConvergenceReport<N> = check_convergence(&scene, &start, &CheckOptions::default())?;
    let verdict = report.verdict;
    let mut lines = Vec::new();
    let verdict_text = match verdict {
        Verdict::Guaranteed => "GUARANTEED",
        Verdict::NotGuaranteed => "NOT GUARANTEED",
        Verdict::Inadmissible => "INADMISSIBLE",
    };
    lines.push(format!(
        "{}: convergence at k = {k}: {verdict_text}",
        scenario.file
    ));
    let admissibility = &report.admissibility;
    for (index, radius) in admissibility.region_radii.iter().enumerate() {
        lines.push(match radius {
            Some(r) => format!("  obstacle {index}: Δ-region radius {r:.4}"),
            None => format!("  obstacle {index}: never binds (its collision probability stays below the threshold)"),
        });
    }
    for issue in &admissibility.issues {
        lines.push(format!("  inadmissible: {}", issue_text(issue)));
    }
    if let Some(bound) = &report.paper_bound {
        lines.push(format!(
            "  paper bound (sufficient, Eq. N(ε)): k ≥ {:.4e} at ε = {:.4e}",
            bound.n_epsilon, bound.epsilon
        ));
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
    }
    match report.smallest_certified_k {
        Some(k) if verdict != Verdict::Guaranteed => {
            lines.push(format!("  smallest certified k: {k}"))
        }
        None if verdict == Verdict::NotGuaranteed => {
            lines.push("  no k up to the search limit removes the spurious minima".into())
        }
        _ => {}
    }
    let value = json!({
        "scenario": scenario.file,
        "k": k,
        "verdict": verdict_text.to_lowercase().replace(' ', "_"),
        "region_radii": admissibility.region_radii,
        "free_world_radius": admissibility.free_world_radius,
        "issues": admissibility.issues.iter().map(issue_text).collect::<Vec<_>>(),
        "paper_bound": report.paper_bound.as_ref().map(|b| json!({"n_epsilon": b.n_epsilon, "epsilon": b.epsilon})),
        "spurious_minima": minima,
        "smallest_certified_k": report.smallest_certified_k,
    });
    Ok((verdict, value, lines))
}
