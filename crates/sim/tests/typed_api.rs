//! Guards the dimension-erased API of the redesign: `Scenario::visit` is the
//! one place the dimension is chosen, the prior scene needs no physics
//! world, `k = "auto"` is the one core k search, inadmissibility is a
//! structured error, and shard fingerprints hash a canonical text.

use pnf_core::convergence::{AdmissibilityIssue, CheckOptions, search_k};
use pnf_sim::scenario::KChoice;
use pnf_sim::trials::scenario_fingerprint;
use pnf_sim::{
    ControllerKind, PriorScene, Scenario, ScenarioVisitor, SimError, Simulation, TypedScenario,
    prior_scene, resolve_k,
};

fn scenario_file(name: &str) -> Scenario {
    let path = format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"));
    Scenario::from_file(&path).unwrap_or_else(|e| panic!("{e}"))
}

const PLANAR: &str = r#"
dimension = 2
world_radius = 45.0
target = [20.0, 0.0]
[robot]
radius = 3.0
mean = [-20.0, 0.0]
std = 1.0
speed_limit = 8.0
[[obstacles]]
radius = 4.0
mean = [0.0, 3.0]
std = 1.0
[controller]
k = 4
max_collision_probability = 0.1
"#;

/// Returns the `N` a visitor was instantiated with.
struct WhichDimension;

impl ScenarioVisitor for WhichDimension {
    type Output = usize;
    fn visit<const N: usize>(self, scenario: TypedScenario<'_, N>) -> usize {
        assert_eq!(scenario.target().len(), N);
        assert_eq!(scenario.robot_mean().len(), N);
        N
    }
}

// Guards the dispatch: a visitor runs at the scenario's own dimension, with
// positions of that length (2-D and 3-D bundled files).
#[test]
fn visit_runs_at_the_scenario_dimension() {
    assert_eq!(scenario_file("paper-fig3a.toml").visit(WhichDimension), 2);
    assert_eq!(scenario_file("sphere-pair.toml").visit(WhichDimension), 3);
}

// Guards `prior_scene`: it is exactly the scene the controller of a fresh
// run builds on its prior belief (same radii, deviations, threshold, k),
// without building a physics world first.
#[test]
fn prior_scene_is_the_controllers_first_scene() {
    let scenario = scenario_file("paper-fig3a.toml");
    let k = resolve_k(&scenario).expect("k");
    let simulation =
        Simulation::<2>::from_scenario(&scenario, 3, Some(ControllerKind::Pnf)).expect("builds");
    let expected = simulation.controller_config().scene(simulation.belief());
    match prior_scene(&scenario, ControllerKind::Pnf, k) {
        PriorScene::Two(scene, start) => {
            assert_eq!(scene, expected);
            assert_eq!(start, simulation.belief().robot.mean);
        }
        PriorScene::Three(..) => panic!("paper-fig3a is 2-D"),
    }
    let spatial = scenario_file("sphere-pair.toml");
    let k = resolve_k(&spatial).expect("k");
    assert!(matches!(
        prior_scene(&spatial, ControllerKind::Nf, k),
        PriorScene::Three(..)
    ));
}

// Guards the one k search: `k = "auto"` resolves to what
// `pnf_core::convergence::search_k` certifies on the prior PNF scene (9 for
// the Fig. 3f gap, found by the doubling-then-bisection rule from k = 1).
#[test]
fn auto_k_is_the_core_search() {
    let scenario = scenario_file("paper-fig3f-auto.toml");
    assert_eq!(scenario.controller().k, KChoice::Auto);
    let k = resolve_k(&scenario).expect("certified");
    let PriorScene::Two(scene, start) = prior_scene(&scenario, ControllerKind::Pnf, 1.0) else {
        panic!("2-D");
    };
    let search = search_k(&scene, &start, &CheckOptions::default()).expect("search runs");
    assert_eq!(search.k, Some(k));
    assert_eq!(k, 9.0);
}

// Guards the structured admissibility error: the core report travels in the
// error (issues and Δ-region radii), rendered once by its `Display`.
#[test]
fn inadmissible_scene_is_a_structured_error() {
    let text = PLANAR.replace("mean = [0.0, 3.0]", "mean = [-17.0, 3.0]");
    let scenario = Scenario::from_toml_str(&text, "close.toml").expect("valid");
    let error = Simulation::<2>::from_scenario(&scenario, 0, None).expect_err("inadmissible");
    let SimError::Inadmissible {
        file,
        admissibility,
    } = &error
    else {
        panic!("{error}");
    };
    assert_eq!(file, "close.toml");
    assert!(
        admissibility
            .issues
            .contains(&AdmissibilityIssue::StartInRegion { obstacle: 0 }),
        "{admissibility:?}"
    );
    let radius = admissibility.region_radii[0].expect("binding obstacle");
    assert!(radius > 0.0);
    let message = error.to_string();
    assert!(
        message.contains("the start is inside obstacles[0]'s Δ-region")
            && message.contains(&format!("Δ-region radius {radius:.3}")),
        "{message}"
    );
}

// Guards the canonical fingerprint: independent of the file label, of
// comments, key order and number spelling (`4` vs `4.0`), and changed by
// any value (one obstacle deviation 1.0 → 1.5).
#[test]
fn fingerprint_hashes_content_not_formatting() {
    let a = Scenario::from_toml_str(PLANAR, "a.toml").expect("valid");
    let relabelled = Scenario::from_toml_str(PLANAR, "elsewhere/b.toml").expect("valid");
    let reformatted_text = PLANAR
        .replace("world_radius = 45.0", "# a comment\nworld_radius = 45")
        .replace(
            "radius = 4.0\nmean = [0.0, 3.0]",
            "mean = [0, 3]\nradius = 4",
        );
    let reformatted = Scenario::from_toml_str(&reformatted_text, "c.toml").expect("valid");
    let changed = Scenario::from_toml_str(
        &PLANAR.replace(
            "mean = [0.0, 3.0]\nstd = 1.0",
            "mean = [0.0, 3.0]\nstd = 1.5",
        ),
        "a.toml",
    )
    .expect("valid");
    assert_eq!(scenario_fingerprint(&a), scenario_fingerprint(&relabelled));
    assert_eq!(scenario_fingerprint(&a), scenario_fingerprint(&reformatted));
    assert_ne!(scenario_fingerprint(&a), scenario_fingerprint(&changed));
    assert!(
        a.canonical_text()
            .contains("obstacles[0].std = 3ff0000000000000")
    );
}

// Guards the checked edits: `with_k` and `with_threshold` refuse what the
// file format refuses, with the same messages.
#[test]
fn checked_edits_keep_the_scenario_valid() {
    let a = Scenario::from_toml_str(PLANAR, "a.toml").expect("valid");
    let error = a.clone().with_k(KChoice::Value(0.5)).expect_err("k < 1");
    assert_eq!(
        error.to_string(),
        "a.toml: controller.k: must be a number >= 1 or \"auto\", got 0.5"
    );
    let error = a
        .clone()
        .with_threshold(pnf_sim::scenario::ThresholdSpec::Confidence(1.0))
        .expect_err("c = 1");
    assert!(
        error
            .to_string()
            .starts_with("a.toml: controller.confidence"),
        "{error}"
    );
    let edited = a.with_k(KChoice::Value(6.0)).expect("k = 6").with_seed(9);
    assert_eq!(edited.controller().k, KChoice::Value(6.0));
    assert_eq!(edited.seed(), 9);
}
