//! What a run is set up from: the exponent `k` (one search, shared by runs
//! and `pnf check`), the admissibility gate, the prior scene and the
//! hidden truth.

use nalgebra::SVector;
use pnf_core::convergence::{CheckOptions, K_SEARCH_START, KSearch, Verdict, search_k};
use pnf_core::field::Scene;
use rand_distr::{Distribution, Normal};

use crate::belief::{Belief, BodyBelief};
use crate::controller::ControllerConfig;
use crate::error::{NoCertifiedK, SimError};
use crate::rng::{Stream, stream};
use crate::scenario::{
    AdmissibilityPolicy, AnyTyped, ControllerKind, KChoice, Scenario, ScenarioVisitor,
    TypedScenario,
};

/// The exponent for `scenario`: its `k`, or for `k = "auto"` the smallest
/// integer `k` the convergence check certifies on the prior PNF scene
/// (the search of [`pnf_core::convergence`], starting at k = 1).
pub fn resolve_k(scenario: &Scenario) -> Result<f64, SimError> {
    struct Resolve;
    impl ScenarioVisitor for Resolve {
        type Output = Result<f64, SimError>;
        fn visit<const N: usize>(self, scenario: TypedScenario<'_, N>) -> Self::Output {
            resolve_k_typed(&scenario)
        }
    }
    scenario.visit(Resolve)
}

/// [`resolve_k`] on a typed scenario.
pub fn resolve_k_typed<const N: usize>(scenario: &TypedScenario<'_, N>) -> Result<f64, SimError> {
    match scenario.controller().k {
        KChoice::Value(k) => Ok(k),
        KChoice::Auto => {
            let search = search_k_typed(scenario)?;
            let file = scenario.file().to_string();
            match search.k {
                Some(k) => Ok(k),
                None if search.report.verdict == Verdict::Inadmissible => {
                    Err(SimError::NoCertifiedK {
                        file,
                        reason: NoCertifiedK::Inadmissible(Box::new(search.report.admissibility)),
                    })
                }
                None => Err(SimError::NoCertifiedK {
                    file,
                    reason: NoCertifiedK::NoneUpTo {
                        max_k: CheckOptions::default().max_k,
                    },
                }),
            }
        }
    }
}

/// The k search behind `k = "auto"` ([`pnf_core::convergence::search_k`]
/// with the default options) on the prior PNF scene, whatever the file's
/// `k`: what `pnf check` reports for an `auto` scenario.
pub fn search_k_typed<const N: usize>(
    scenario: &TypedScenario<'_, N>,
) -> Result<KSearch<N>, SimError> {
    let scene = scenario.prior_scene(ControllerKind::Pnf, K_SEARCH_START);
    Ok(search_k(
        &scene,
        &scenario.robot_mean(),
        &CheckOptions::default(),
    )?)
}

/// The `pnf-core` scene a run's controller starts from, at the scenario's
/// own dimension.
#[derive(Debug, Clone, PartialEq)]
pub enum PriorScene {
    /// A 2-D scene and the believed start.
    Two(Scene<2>, SVector<f64, 2>),
    /// A 3-D scene and the believed start.
    Three(Scene<3>, SVector<f64, 3>),
}

/// The prior scene of `scenario` for field `kind` with exponent `k` (the
/// belief of the file, the scenario's threshold): what `pnf check`, `pnf
/// plot` and a run's first step see. No physics world is built.
pub fn prior_scene(scenario: &Scenario, kind: ControllerKind, k: f64) -> PriorScene {
    match scenario.typed() {
        AnyTyped::Two(typed) => PriorScene::Two(typed.prior_scene(kind, k), typed.robot_mean()),
        AnyTyped::Three(typed) => PriorScene::Three(typed.prior_scene(kind, k), typed.robot_mean()),
    }
}

/// Rejects a scene whose prior belief violates the paper's admissibility
/// conditions (`pnf_core::convergence::admissibility` on the PNF of the
/// prior) unless the scenario says `controller.admissibility = "ignore"`.
pub(crate) fn check_admissible<const N: usize>(
    scenario: &TypedScenario<'_, N>,
    config: &ControllerConfig<N>,
    belief: &Belief<N>,
) -> Result<(), SimError> {
    if scenario.controller().admissibility == AdmissibilityPolicy::Ignore {
        return Ok(());
    }
    let field = pnf_core::field::PnfField::new(&config.scene(belief))?;
    let report = pnf_core::convergence::admissibility(&field, &belief.robot.mean)?;
    if report.issues.is_empty() {
        return Ok(());
    }
    Err(SimError::Inadmissible {
        file: scenario.file().to_string(),
        admissibility: Box::new(report),
    })
}

/// The true start and obstacle centres for `seed`: the given ones, or one
/// draw from the prior belief per body (stream [`Stream::Truth`]).
pub(crate) fn draw_truth<const N: usize>(
    scenario: &TypedScenario<'_, N>,
    belief: &Belief<N>,
    seed: u64,
) -> (SVector<f64, N>, Vec<SVector<f64, N>>) {
    if let Some(given) = scenario.given_truth() {
        return (given.robot, given.obstacles.clone());
    }
    let mut rng = stream(seed, Stream::Truth);
    let mut draw = |b: &BodyBelief<N>| match &b.covariance {
        // A full covariance: mean + V Λ^{1/2} z, z ~ N(0, I) (N draws, as
        // for an isotropic belief).
        Some(covariance) => match Normal::new(0.0, 1.0) {
            Ok(normal) => {
                let z = SVector::<f64, N>::from_fn(|_, _| normal.sample(&mut rng));
                b.mean + square_root(covariance) * z
            }
            Err(_) => b.mean,
        },
        None => match Normal::new(0.0, b.std()) {
            Ok(normal) => b.mean + SVector::<f64, N>::from_fn(|_, _| normal.sample(&mut rng)),
            Err(_) => b.mean,
        },
    };
    let robot_radius = scenario.robot().radius;
    let overlaps = |robot: &SVector<f64, N>, obstacles: &[SVector<f64, N>]| {
        obstacles
            .iter()
            .zip(scenario.obstacles())
            .any(|(centre, spec)| (robot - centre).norm() < robot_radius + spec.radius)
    };
    let mut attempt = 0;
    loop {
        let robot = draw(&belief.robot);
        let obstacles: Vec<_> = belief.obstacles.iter().map(&mut draw).collect();
        attempt += 1;
        // Bounded: after MAX_TRUTH_DRAWS overlapping draws the last is used
        // (the outcome then reports the overlap).
        if !scenario.reject_start_overlap()
            || !overlaps(&robot, &obstacles)
            || attempt >= MAX_TRUTH_DRAWS
        {
            return (robot, obstacles);
        }
    }
}

/// `V Λ^{1/2}` of a symmetric positive semi-definite `Σ = V Λ Vᵀ`
/// (negative rounding eigenvalues as 0): `Σ = A Aᵀ`.
fn square_root<const N: usize>(
    covariance: &nalgebra::SMatrix<f64, N, N>,
) -> nalgebra::SMatrix<f64, N, N> {
    let dynamic = nalgebra::DMatrix::from_column_slice(N, N, covariance.as_slice());
    let eigen = nalgebra::SymmetricEigen::new(dynamic);
    let roots = eigen.eigenvalues.map(|l| l.max(0.0).sqrt());
    let factor = &eigen.eigenvectors * nalgebra::DMatrix::from_diagonal(&roots);
    nalgebra::SMatrix::<f64, N, N>::from_column_slice(factor.as_slice())
}

/// Most draws of the truth under `reject_start_overlap`.
pub const MAX_TRUTH_DRAWS: u32 = 10_000;
