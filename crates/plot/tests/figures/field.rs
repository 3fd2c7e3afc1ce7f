//! Field figures: one SVG element per plotted path and obstacle, the
//! Δ-boundary drawn where the free set ends, circular contours around the
//! target without obstacles, NF contours with the inflation, 3-D scenes
//! sliced through the target, deterministic text, and spec errors that
//! name the field.

use crate::common::{attribute, count_prefix, figure, ids, parse, scene, spatial_scene};
use nalgebra::{Vector2, Vector3};
use pnf_core::field::{NavigationField, PnfField, Robot, Scene};
use pnf_core::threshold::Threshold;
use pnf_plot::{
    ContourOptions, FieldFigure, FieldKind, LabelledPath, PlotError, PlotScene, colour,
    field_contours, field_figure,
};

#[test]
fn svg_parses_and_has_one_element_per_path_and_obstacle() {
    let svg = field_figure(&figure()).expect("valid input");
    assert_eq!(parse(&svg).size().width(), 890.0);
    let found = ids(&svg);
    assert_eq!(count_prefix(&found, "trajectory-"), 2, "{found:?}");
    assert_eq!(count_prefix(&found, "obstacle-belief-"), 3);
    assert_eq!(count_prefix(&found, "delta-boundary-"), 3);
    assert_eq!(count_prefix(&found, "obstacle-true-"), 3);
    assert_eq!(count_prefix(&found, "nf-inflated-"), 0);
    for id in [
        "world-boundary",
        "world-free-boundary",
        "start",
        "target",
        "robot",
    ] {
        assert!(found.iter().any(|f| f == id), "{id} missing");
    }
    // The same counts in the text: one <path> per trajectory.
    assert_eq!(
        svg.matches("<path d=").count() - svg.matches("class=\"contour\"").count(),
        2
    );
    assert_eq!(svg.matches("class=\"trajectory\"").count(), 2);
    assert_eq!(svg.matches("class=\"obstacle-belief\"").count(), 3);
    assert_eq!(svg.matches("class=\"obstacle-true\"").count(), 3);
    assert!(svg.matches("class=\"contour\"").count() >= 10);
    // Title and legend text are escaped.
    assert!(svg.contains("PNF &lt;test&gt; &amp; paths"));
    assert!(svg.contains(">straight line</text>"));
    assert!(svg.contains("contours of L = ln(β/γ"));
    // The colours are the colour module's.
    assert!(svg.contains(&format!("stroke=\"{}\"", colour::PNF)));
    assert!(svg.contains(&format!("stroke=\"{}\"", colour::DELTA_BOUNDARY)));
    assert!(svg.contains(&format!("fill=\"{}\"", colour::TRUTH)));
}

#[test]
fn delta_boundaries_are_drawn_where_the_free_set_ends() {
    // The Δ-boundary is where p = Δ: points just inside it are blocked,
    // just outside free, and the circle is drawn at that radius.
    let scene = scene();
    let field = PnfField::new(&scene).expect("valid input");
    let svg = field_figure(&figure()).expect("valid input");
    for i in 0..3 {
        let marker = format!("id=\"delta-boundary-{i}\"");
        assert!(svg.contains(&marker));
    }
    let o = &scene.obstacles[0];
    let radius = pnf_core::threshold::level_radius(
        2,
        scene.robot.radius + o.radius,
        scene.robot.std.powi(2) + o.std.powi(2),
        0.1,
    )
    .expect("valid input")
    .expect("valid input");
    let inside = field
        .sample(&(o.mean + Vector2::new(0.0, -(radius - 1e-3))))
        .expect("valid input");
    let outside = field
        .sample(&(o.mean + Vector2::new(0.0, -(radius + 1e-3))))
        .expect("valid input");
    assert!(!inside.free && outside.free);
    // Drawn at that radius: everything fits in the world (radius 20), so
    // the plot spans 40 · 1.04 units over 560 px.
    let drawn = attribute(&svg, "delta-boundary-0", "r");
    assert!((drawn - radius * 560.0 / 41.6).abs() < 0.01, "{drawn}");
}

#[test]
fn contours_without_obstacles_are_circles_around_the_target() {
    let scene = Scene {
        world_radius: 20.0,
        robot: Robot {
            radius: 1.0,
            std: 0.3,
        },
        obstacles: Vec::new(),
        target: Vector2::new(2.0, -1.0),
        threshold: Threshold::MaxCollisionProbability(0.1),
        obstacle_thresholds: None,
        covariances: None,
        k: 3.0,
    };
    let mut spec = FieldFigure::new(scene);
    spec.contours = ContourOptions {
        resolution: 80,
        levels: 12,
        filled: false,
    };
    let cell = 40.0 / 80.0;
    let lines = field_contours(&spec).expect("valid input");
    // Away from the world boundary β_0 is constant, so L = ln β_0 − k ln γ
    // is a function of |q − q_d| alone.
    let mut circles = 0;
    for line in &lines {
        if line.points.iter().any(|p| p[0].hypot(p[1]) > 15.0) {
            continue;
        }
        let distances: Vec<f64> = line
            .points
            .iter()
            .map(|p| (p[0] - 2.0).hypot(p[1] + 1.0))
            .collect();
        let min = distances.iter().copied().fold(f64::INFINITY, f64::min);
        let max = distances.iter().copied().fold(0.0, f64::max);
        assert!(
            max - min < cell,
            "level {}: distances {min}..{max}",
            line.level
        );
        assert_eq!(line.points.first(), line.points.last(), "closed");
        // φ at the level is the field's value at a contour point.
        assert!(line.phi > 0.0 && line.phi < 1.0);
        circles += 1;
    }
    assert!(circles >= 4, "only {circles} circles");
    // Levels increase and the lines come ordered by level.
    assert!(lines.windows(2).all(|w| w[0].level <= w[1].level));
}

#[test]
fn nf_contours_and_inflation_circles() {
    let mut spec = figure();
    spec.field = FieldKind::Nf;
    spec.show_nf_inflation = true;
    spec.show_delta_boundaries = false;
    let svg = field_figure(&spec).expect("valid input");
    let found = ids(&svg);
    assert_eq!(count_prefix(&found, "nf-inflated-"), 3);
    assert_eq!(count_prefix(&found, "delta-boundary-"), 0);
    assert!(svg.contains("NF contours of L"));
}

#[test]
fn spatial_scenes_are_sliced_through_the_target() {
    let mut spec = FieldFigure::new(spatial_scene());
    spec.contours.resolution = 32;
    spec.paths.push(LabelledPath::from_points(
        "3-D path",
        colour::PNF,
        &[Vector3::new(-12.0, 0.0, 1.0), Vector3::new(12.0, 0.0, 1.0)],
    ));
    let svg = field_figure(&spec).expect("valid input");
    let found = ids(&svg);
    assert_eq!(count_prefix(&found, "obstacle-belief-"), 2);
    assert_eq!(
        svg.matches("class=\"obstacle-belief off-slice\"").count(),
        1
    );
    // Only the cut obstacle's Δ-region reaches the plane.
    assert_eq!(count_prefix(&found, "delta-boundary-"), 1);
    assert!(svg.contains("slice z = 1"));
    // Its cross-section radius is √(3² − 1²) in pixels: the world slice
    // √(20² − 1²) spans 560 px / 1.04 across its diameter.
    let world = (20.0f64 * 20.0 - 1.0).sqrt();
    let scale = 560.0 / (2.0 * world * 1.04);
    let r = attribute(&svg, "obstacle-belief-0", "r");
    assert!((r - 8.0f64.sqrt() * scale).abs() < 0.01, "r = {r}");
}

#[test]
fn svg_text_is_deterministic() {
    let spec = figure();
    let first = field_figure(&spec).expect("valid input");
    let second = field_figure(&spec.clone()).expect("valid input");
    assert_eq!(first.as_bytes(), second.as_bytes());
}

#[test]
fn bad_specs_are_errors_naming_the_field() {
    let mut spec = figure();
    spec.paths[1].points[1][0] = f64::NAN;
    let error = field_figure(&spec).expect_err("must fail");
    assert_eq!(
        error.to_string(),
        "paths[1].points[1][0]: must be finite, got NaN"
    );
    let mut spec = figure();
    spec.contours.resolution = 2;
    assert!(
        field_figure(&spec)
            .expect_err("must fail")
            .to_string()
            .starts_with("contours.resolution")
    );
    let mut spec = figure();
    spec.paths[0].points.clear();
    assert!(field_figure(&spec).is_err());
    let mut spec = figure();
    if let PlotScene::Planar(scene) = &mut spec.scene {
        scene.obstacles[2].std = -1.0;
    }
    let error = field_figure(&spec).expect_err("must fail");
    assert!(matches!(error, PlotError::Field(_)));
    assert!(error.to_string().contains("obstacles[2].std"), "{error}");
}

// Guards the traced Δ-boundaries of anisotropic beliefs: every obstacle
// gets Σ = diag(s², s²/4) (wider along x). Each traced boundary is closed,
// the PNF's own p_i at each of its points is its level ℓ_i to within 10 %
// (the outline interpolates linearly between grid nodes of a 200-cell grid
// across a p that varies over a few orders of magnitude near it; measured
// 2.2 % over 433 points when the test was written), it is wider along x
// than along y, and
// the SVG draws it as a path (class "traced"), not as a circle.
#[test]
fn anisotropic_delta_boundaries_are_traced() {
    use pnf_core::field::{NavigationField, PnfField};
    let mut scene = crate::common::scene();
    scene.covariances = Some(pnf_core::field::SceneCovariances {
        robot: None,
        obstacles: scene
            .obstacles
            .iter()
            .map(|o| {
                Some(nalgebra::Matrix2::new(
                    o.std * o.std,
                    0.0,
                    0.0,
                    0.25 * o.std * o.std,
                ))
            })
            .collect(),
    });
    let spec = pnf_plot::FieldFigure::new(scene.clone());
    let traced = pnf_plot::traced_delta_boundaries(&spec).unwrap_or_else(|e| panic!("{e}"));
    let field = PnfField::new(&scene).unwrap_or_else(|e| panic!("{e}"));
    let levels = field.obstacle_levels();
    assert_eq!(traced.len(), scene.obstacles.len());
    let mut checked = 0;
    for (i, lines) in traced.iter().enumerate() {
        assert!(!lines.is_empty(), "obstacle {i}: no traced boundary");
        let line = lines.iter().max_by_key(|l| l.len()).expect("a line");
        assert_eq!(line.first(), line.last(), "obstacle {i}: not closed");
        let (mut xmin, mut xmax, mut ymin, mut ymax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for p in line {
            let sample = field
                .sample(&nalgebra::Vector2::new(p[0], p[1]))
                .unwrap_or_else(|e| panic!("{e}"));
            let relative = (sample.collision_probabilities[i] / levels[i] - 1.0).abs();
            assert!(
                relative < 0.1,
                "obstacle {i} at {p:?}: p/ℓ − 1 = {relative}"
            );
            xmin = xmin.min(p[0]);
            xmax = xmax.max(p[0]);
            ymin = ymin.min(p[1]);
            ymax = ymax.max(p[1]);
            checked += 1;
        }
        assert!(xmax - xmin > ymax - ymin, "obstacle {i}: not wider along x");
    }
    assert!(checked > 30, "{checked} points");
    let svg = pnf_plot::field_figure(&spec).unwrap_or_else(|e| panic!("{e}"));
    assert!(svg.contains("class=\"delta-boundary traced\""));
    assert!(
        !svg.contains("id=\"delta-boundary-0\""),
        "drawn as a circle"
    );
}
