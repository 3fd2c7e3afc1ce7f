//! Guards pnf-plot: the SVG parses (usvg) and holds one element per plotted
//! path and obstacle, PNG output decodes at the SVG's size and is not
//! blank, the contours of an obstacle-free scene are circles around the
//! target, output is byte-for-byte deterministic, and bad specs or paths
//! are errors that name what is wrong.

use nalgebra::{Vector2, Vector3};
use pnf_core::field::{ObstacleBelief, PnfField, Robot, Scene};
use pnf_core::planner::{PlannerOptions, plan};
use pnf_core::stats::clopper_pearson;
use pnf_core::threshold::Threshold;
use pnf_plot::resvg::{tiny_skia, usvg};
use pnf_plot::{
    ContourOptions, ControllerTrials, Disc, FieldFigure, FieldKind, LabelledPath, PALETTE,
    PlotError, TrialsFigure, field_contours, field_figure, render_png, save, save_scaled,
    trials_figure,
};
use std::path::PathBuf;

fn obstacle(x: f64, y: f64, radius: f64, std: f64) -> ObstacleBelief<2> {
    ObstacleBelief {
        mean: Vector2::new(x, y),
        radius,
        std,
    }
}

/// Three obstacles between start and target in a world of radius 20.
fn scene() -> Scene<2> {
    Scene {
        world_radius: 20.0,
        robot: Robot {
            radius: 1.0,
            std: 0.5,
        },
        obstacles: vec![
            obstacle(0.0, 1.5, 2.0, 1.5),
            obstacle(-6.0, -6.0, 1.5, 0.8),
            obstacle(6.0, 7.0, 1.0, 1.0),
        ],
        target: Vector2::new(13.0, 0.0),
        threshold: Threshold::MaxCollisionProbability(0.1),
        k: 4.0,
    }
}

const START: [f64; 2] = [-13.0, 0.5];

fn figure() -> FieldFigure {
    let scene = scene();
    let field = PnfField::new(&scene).expect("valid input");
    let options = PlannerOptions {
        step: 0.5,
        ..PlannerOptions::default()
    };
    let path = plan(&field, &Vector2::from(START), &options).expect("valid input");
    let mut figure = FieldFigure::new(scene);
    figure.title = "PNF <test> & paths".to_owned();
    figure.start = Some(START);
    figure
        .paths
        .push(LabelledPath::from_points("PNF", PALETTE[0], &path.points));
    figure.paths.push(
        LabelledPath::new(
            "straight line",
            PALETTE[1],
            vec![START, [0.0, -4.0], [13.0, 0.0]],
        )
        .dashed(),
    );
    figure.true_obstacles = vec![
        Disc {
            center: [0.5, 1.0],
            radius: 2.0,
        },
        Disc {
            center: [-6.5, -5.0],
            radius: 1.5,
        },
        Disc {
            center: [6.0, 8.0],
            radius: 1.0,
        },
    ];
    figure.contours = ContourOptions {
        resolution: 48,
        levels: 10,
        filled: true,
    };
    figure
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pnf-plot-tests-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("valid input");
    dir.join(name)
}

/// Every node id in the usvg tree (usvg keeps the `id` attributes).
fn ids(group: &usvg::Group, out: &mut Vec<String>) {
    if !group.id().is_empty() {
        out.push(group.id().to_owned());
    }
    for node in group.children() {
        match node {
            usvg::Node::Group(g) => ids(g, out),
            other => {
                if !other.id().is_empty() {
                    out.push(other.id().to_owned());
                }
            }
        }
    }
}

fn parse(svg: &str) -> usvg::Tree {
    usvg::Tree::from_str(svg, &usvg::Options::default()).expect("valid input")
}

fn count_prefix(ids: &[String], prefix: &str) -> usize {
    ids.iter().filter(|id| id.starts_with(prefix)).count()
}

#[test]
fn field_svg_parses_and_has_one_element_per_path_and_obstacle() {
    let svg = field_figure(&figure()).expect("valid input");
    let tree = parse(&svg);
    assert_eq!(tree.size().width(), 890.0);
    let mut found = Vec::new();
    ids(tree.root(), &mut found);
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
    use pnf_core::field::NavigationField;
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
fn png_output_decodes_at_the_svg_size_and_is_not_blank() {
    let svg = field_figure(&figure()).expect("valid input");
    let tree = parse(&svg);
    let (width, height) = (tree.size().width() as u32, tree.size().height() as u32);
    let path = tmp("field.png");
    save(&svg, &path).expect("valid input");
    let bytes = std::fs::read(&path).expect("valid input");
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let pixmap = tiny_skia::Pixmap::decode_png(&bytes).expect("valid input");
    assert_eq!((pixmap.width(), pixmap.height()), (width, height));
    let background = pixmap.pixels()[0];
    assert_eq!(
        (
            background.red(),
            background.green(),
            background.blue(),
            background.alpha()
        ),
        (255, 255, 255, 255)
    );
    let differing = pixmap.pixels().iter().filter(|p| **p != background).count();
    assert!(
        differing > pixmap.pixels().len() / 10,
        "only {differing} non-background pixels"
    );
    // A trajectory pixel: the PNF path colour appears in the raster.
    let [r, g, b] = [PALETTE[0].0, PALETTE[0].1, PALETTE[0].2];
    assert!(
        pixmap
            .pixels()
            .iter()
            .any(|p| p.red() == r && p.green() == g && p.blue() == b)
    );

    // Scaled output and in-memory rendering.
    let scaled = tmp("field-2x.PNG");
    save_scaled(&svg, &scaled, 2.0).expect("valid input");
    let big = tiny_skia::Pixmap::decode_png(&std::fs::read(&scaled).expect("valid input"))
        .expect("valid input");
    assert_eq!((big.width(), big.height()), (2 * width, 2 * height));
    assert_eq!(render_png(&svg, 1.0).expect("valid input"), bytes);
}

#[test]
fn svg_output_is_the_text_itself() {
    let svg = field_figure(&figure()).expect("valid input");
    let path = tmp("field.svg");
    save(&svg, &path).expect("valid input");
    assert_eq!(std::fs::read_to_string(&path).expect("valid input"), svg);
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
fn output_is_deterministic() {
    let spec = figure();
    let first = field_figure(&spec).expect("valid input");
    let second = field_figure(&spec.clone()).expect("valid input");
    assert_eq!(first.as_bytes(), second.as_bytes());
    let trials = trials_spec();
    assert_eq!(
        trials_figure(&trials).expect("valid input").as_bytes(),
        trials_figure(&trials).expect("valid input").as_bytes()
    );
    assert_eq!(
        render_png(&first, 0.5).expect("valid input"),
        render_png(&second, 0.5).expect("valid input")
    );
}

#[test]
fn nf_contours_and_inflation_circles() {
    let mut spec = figure();
    spec.field = FieldKind::Nf;
    spec.show_nf_inflation = true;
    spec.show_delta_boundaries = false;
    let svg = field_figure(&spec).expect("valid input");
    let mut found = Vec::new();
    ids(parse(&svg).root(), &mut found);
    assert_eq!(count_prefix(&found, "nf-inflated-"), 3);
    assert_eq!(count_prefix(&found, "delta-boundary-"), 0);
    assert!(svg.contains("NF contours of L"));
}

#[test]
fn spatial_scenes_are_sliced_through_the_target() {
    let scene = Scene {
        world_radius: 20.0,
        robot: Robot {
            radius: 1.0,
            std: 0.5,
        },
        obstacles: vec![
            // Cut by the plane z = 1 (the target's).
            ObstacleBelief {
                mean: Vector3::new(0.0, 0.0, 2.0),
                radius: 3.0,
                std: 1.0,
            },
            // Missed by it.
            ObstacleBelief {
                mean: Vector3::new(-8.0, 5.0, 8.0),
                radius: 2.0,
                std: 0.5,
            },
        ],
        target: Vector3::new(12.0, 0.0, 1.0),
        threshold: Threshold::MaxCollisionProbability(0.1),
        k: 4.0,
    };
    let mut spec = FieldFigure::new(scene);
    spec.contours.resolution = 32;
    spec.paths.push(LabelledPath::from_points(
        "3-D path",
        PALETTE[2],
        &[Vector3::new(-12.0, 0.0, 1.0), Vector3::new(12.0, 0.0, 1.0)],
    ));
    let svg = field_figure(&spec).expect("valid input");
    let mut found = Vec::new();
    ids(parse(&svg).root(), &mut found);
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

/// The numeric attribute `name` of the element with `id`.
fn attribute(svg: &str, id: &str, name: &str) -> f64 {
    let marker = format!("id=\"{id}\"");
    let at = svg.find(&marker).expect("valid input");
    let start = svg[..at].rfind('<').expect("valid input");
    let end = at + svg[at..].find('>').expect("valid input");
    let element = &svg[start..end];
    let key = format!(" {name}=\"");
    let from = element.find(&key).expect("valid input") + key.len();
    let to = from + element[from..].find('"').expect("valid input");
    element[from..to].parse().expect("valid input")
}

fn trials_spec() -> TrialsFigure {
    let mut spec = TrialsFigure::new("Trials: PNF vs NF");
    spec.controllers.push(ControllerTrials::new(
        "PNF",
        PALETTE[0],
        200,
        3,
        (0..197).map(|i| 70.0 + (i % 17) as f64 * 0.7).collect(),
    ));
    spec.controllers.push(ControllerTrials::new(
        "NF",
        PALETTE[1],
        200,
        21,
        (0..179)
            .map(|i| 80.0 + (i % 13) as f64 + if i == 5 { 40.0 } else { 0.0 })
            .collect(),
    ));
    spec.controllers
        .push(ControllerTrials::new("none", PALETTE[2], 10, 0, Vec::new()));
    spec
}

#[test]
fn trials_svg_parses_and_draws_every_controller() {
    let spec = trials_spec();
    let svg = trials_figure(&spec).expect("valid input");
    let mut found = Vec::new();
    ids(parse(&svg).root(), &mut found);
    assert_eq!(count_prefix(&found, "failure-ci-"), 3);
    assert_eq!(count_prefix(&found, "failure-rate-"), 3);
    assert_eq!(
        count_prefix(&found, "length-box-"),
        2,
        "no box without data"
    );
    assert!(svg.contains(">3/200</text>") && svg.contains(">21/200</text>"));
    assert!(svg.contains("no data"));
    assert!(svg.contains("95 % Clopper–Pearson"));
    assert_eq!(svg.matches("class=\"length-outlier\"").count(), 1);

    // The error bar spans the Clopper–Pearson interval: its pixel length
    // is proportional to the interval width (same axis for all).
    let bar = |i: usize| -> f64 {
        let id = format!("failure-ci-{i}");
        attribute(&svg, &id, "y1") - attribute(&svg, &id, "y2")
    };
    let width = |k: u64, n: u64| clopper_pearson(k, n, 0.95).expect("valid input").width();
    let ratio_px = bar(0) / bar(1);
    let ratio = width(3, 200) / width(21, 200);
    assert!((ratio_px - ratio).abs() < 0.01, "{ratio_px} vs {ratio}");

    let png = render_png(&svg, 1.0).expect("valid input");
    let pixmap = tiny_skia::Pixmap::decode_png(&png).expect("valid input");
    assert_eq!((pixmap.width(), pixmap.height()), (920, 470));
}

#[test]
fn bad_inputs_are_errors_naming_the_problem() {
    let svg = field_figure(&figure()).expect("valid input");
    let pdf = tmp("field.pdf");
    let error = save(&svg, &pdf).expect_err("must fail");
    assert!(matches!(error, PlotError::UnsupportedExtension { .. }));
    assert!(error.to_string().contains("field.pdf"), "{error}");
    assert!(!pdf.exists());
    assert!(save(&svg, &tmp("no-extension")).is_err());

    let missing_dir = tmp("missing").join("deeper").join("x.svg");
    let error = save(&svg, &missing_dir).expect_err("must fail");
    assert!(matches!(error, PlotError::Io { .. }));
    assert!(error.to_string().contains("x.svg"));

    assert!(matches!(
        render_png("<svg", 1.0).expect_err("must fail"),
        PlotError::Svg(_)
    ));
    assert!(render_png(&svg, 0.0).is_err());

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
    if let pnf_plot::PlotScene::Planar(scene) = &mut spec.scene {
        scene.obstacles[2].std = -1.0;
    }
    let error = field_figure(&spec).expect_err("must fail");
    assert!(matches!(error, PlotError::Field(_)));
    assert!(error.to_string().contains("obstacles[2].std"), "{error}");

    let mut trials = trials_spec();
    trials.controllers[1].failures = 500;
    assert_eq!(
        trials_figure(&trials).expect_err("must fail").to_string(),
        "controllers[1].failures: must be <= trials (200), got 500"
    );
    let mut trials = trials_spec();
    trials.controllers[0].path_lengths[4] = f64::INFINITY;
    assert!(trials_figure(&trials).is_err());
    let mut trials = trials_spec();
    trials.confidence = 1.0;
    assert!(trials_figure(&trials).is_err());
    assert!(trials_figure(&TrialsFigure::new("empty")).is_err());
}
