//! The **`k` search** (docs/math.md §6.4): the one rule by which the
//! workspace picks the PNF exponent when a scene says `k = "auto"`, and by
//! which [`check_convergence`](super::check_convergence) proposes a `k` when the given one fails.
//!
//! The rule. Certificates ([`certify`]) are tried at increasing `k` on the
//! same field (levels reused, only `k` changes), every trial logged as a
//! [`KTrial`]:
//! 1. [`search_k`] starts at [`K_SEARCH_START`]` = 1`, whatever the scene's
//!    own `k`; if that certificate passes, `k = 1`.
//! 2. Otherwise, from a failing `k₀`, `k = max(2⌈k₀⌉, 2)` and doubling
//!    (2, 4, 8, … for `k₀ = 1`) while `k ≤` [`CheckOptions::max_k`], until a
//!    certificate passes.
//! 3. Then the integers strictly between the last failure `lo` and that
//!    success `hi` are bisected (`mid = ⌊(lo + hi)/2⌋`; a pass lowers `hi`, a
//!    failure raises `lo`) until none is left. The answer is `hi`: the
//!    smallest integer `k` that passes *assuming* passing is monotone in `k`
//!    (the paper's Prop. c: a larger `k` removes critical points away from
//!    the obstacles). Integers below a passing `k` that the bisection skips
//!    are not tried.
//! 4. No pass up to `max_k`, or an inadmissible scene: no `k`.
//!
//! Every step is deterministic, so the same scene, start and options give
//! the same `k` everywhere (simulation, command line, tests).

use super::{
    Certificate, CheckError, CheckOptions, ConvergenceReport, KTrial, Verdict, certify, run_check,
};
use crate::field::{PnfField, Scene};
use nalgebra::SVector;

/// The exponent at which [`search_k`] starts (the smallest `k` a scene
/// admits).
pub const K_SEARCH_START: f64 = 1.0;

/// The outcome of [`search_k`].
#[derive(Debug, Clone, PartialEq)]
pub struct KSearch<const N: usize> {
    /// The smallest certified integer `k` (module rule), or `None` if the
    /// scene is inadmissible or no `k` up to [`CheckOptions::max_k`] passes.
    pub k: Option<f64>,
    /// The report at the answer: exactly what [`check_convergence`](super::check_convergence) returns
    /// for the scene with exponent `k` ([`Verdict::Guaranteed`], the
    /// certificate at `k`, empty `k_search`), or, with no `k`, for the scene
    /// with exponent [`K_SEARCH_START`] ([`Verdict::Inadmissible`], or
    /// [`Verdict::NotGuaranteed`] with its search log).
    pub report: ConvergenceReport<N>,
    /// Every `k` tried, in order, starting with [`K_SEARCH_START`] (empty if
    /// the scene is inadmissible).
    pub trials: Vec<KTrial>,
}

/// The smallest certified `k` for `scene` starting at `start` (the rule in
/// the module docs); the scene's own `k` is ignored. Fails like
/// [`check_convergence`](super::check_convergence) (invalid scene or options, non-finite `start`).
///
/// ```
/// use nalgebra::Vector2;
/// use pnf_core::convergence::{CheckOptions, Verdict, search_k};
/// use pnf_core::field::{Robot, Scene};
/// use pnf_core::threshold::Threshold;
/// let scene = Scene {
///     world_radius: 20.0,
///     robot: Robot { radius: 1.0, std: 1.0 },
///     obstacles: vec![],
///     target: Vector2::new(5.0, 0.0),
///     threshold: Threshold::MaxCollisionProbability(0.1),
///     obstacle_thresholds: None,
///     covariances: None,
///     k: 4.0, // ignored by the search
/// };
/// let options = CheckOptions { seeds_per_axis: 6, ..CheckOptions::default() };
/// let search = search_k(&scene, &Vector2::new(-5.0, 0.0), &options).unwrap();
/// assert_eq!(search.k, Some(1.0));
/// assert_eq!(search.report.verdict, Verdict::Guaranteed);
/// ```
pub fn search_k<const N: usize>(
    scene: &Scene<N>,
    start: &SVector<f64, N>,
    options: &CheckOptions,
) -> Result<KSearch<N>, CheckError> {
    let (report, certified) = run_check(&scene.with_k(K_SEARCH_START), start, options, false)?;
    let Some(first) = report.certificate.as_ref() else {
        return Ok(KSearch {
            k: None,
            report,
            trials: Vec::new(),
        });
    };
    let mut trials = vec![KTrial::of(first)];
    trials.extend_from_slice(&report.k_search);
    if report.verdict == Verdict::Guaranteed {
        return Ok(KSearch {
            k: Some(K_SEARCH_START),
            report,
            trials,
        });
    }
    match (report.smallest_certified_k, certified) {
        (Some(k), Some(certificate)) => Ok(KSearch {
            k: Some(k),
            // What `check_convergence` gives at `k`: admissibility and the
            // paper bound do not depend on `k`, and the certificate at `k`
            // was computed by the search on the same levels.
            report: ConvergenceReport {
                verdict: Verdict::Guaranteed,
                admissibility: report.admissibility,
                paper_bound_holds: report
                    .paper_bound
                    .as_ref()
                    .is_some_and(|bound| k >= bound.n_epsilon),
                paper_bound: report.paper_bound,
                certificate: Some(certificate),
                k_search: Vec::new(),
                smallest_certified_k: None,
            },
            trials,
        }),
        _ => Ok(KSearch {
            k: None,
            report,
            trials,
        }),
    }
}

/// Steps 2–3 of the rule from a failing `failed_k`: the smallest certified
/// integer `k` with its certificate, or `None` up to `options.max_k`. Every
/// trial is appended to `log`.
pub(super) fn search_upward<const N: usize>(
    field: &PnfField<N>,
    domain: f64,
    options: &CheckOptions,
    failed_k: f64,
    log: &mut Vec<KTrial>,
) -> Result<Option<(f64, Certificate<N>)>, CheckError> {
    let mut trial = |k: f64| -> Result<Option<Certificate<N>>, CheckError> {
        let certificate = certify(&field.with_k(k)?, domain, options)?;
        log.push(KTrial::of(&certificate));
        Ok(certificate.passes().then_some(certificate))
    };
    let mut lo = failed_k;
    let mut hi = (2.0 * failed_k.ceil()).max(2.0);
    let mut best = None;
    while hi <= options.max_k {
        if let Some(certificate) = trial(hi)? {
            best = Some(certificate);
            break;
        }
        lo = hi;
        hi *= 2.0;
    }
    let Some(mut best) = best else {
        return Ok(None);
    };
    loop {
        let mid = ((lo + hi) / 2.0).floor();
        if mid <= lo || mid >= hi {
            break;
        }
        match trial(mid)? {
            Some(certificate) => {
                hi = mid;
                best = certificate;
            }
            None => lo = mid,
        }
    }
    Ok(Some((hi, best)))
}
