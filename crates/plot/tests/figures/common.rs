//! Fixtures shared by the figure tests (a planar scene with three
//! obstacles and its figure, a sliced 3-D scene, a trials spec, a temporary
//! directory) and helpers that look inside the SVG (usvg ids, attributes).

use nalgebra::{Vector2, Vector3};
use pnf_core::field::{ObstacleBelief, PnfField, Robot, Scene};
use pnf_core::planner::{PlannerOptions, plan};
use pnf_core::threshold::Threshold;
use pnf_plot::resvg::usvg;
use pnf_plot::{ContourOptions, ControllerTrials, Disc, FieldFigure, LabelledPath, TrialsFigure};
use pnf_plot::{PALETTE, colour};
use std::path::PathBuf;

/// The robot of every scene: radius 1, position std 0.5.
pub const ROBOT: Robot = Robot {
    radius: 1.0,
    std: 0.5,
};

/// The start of the planar figure.
pub const START: [f64; 2] = [-13.0, 0.5];

fn obstacle(x: f64, y: f64, radius: f64, std: f64) -> ObstacleBelief<2> {
    ObstacleBelief {
        mean: Vector2::new(x, y),
        radius,
        std,
    }
}

/// Three obstacles between start and target in a world of radius 20
/// (level 0.1, k = 4).
pub fn scene() -> Scene<2> {
    Scene {
        world_radius: 20.0,
        robot: ROBOT,
        obstacles: vec![
            obstacle(0.0, 1.5, 2.0, 1.5),
            obstacle(-6.0, -6.0, 1.5, 0.8),
            obstacle(6.0, 7.0, 1.0, 1.0),
        ],
        target: Vector2::new(13.0, 0.0),
        threshold: Threshold::MaxCollisionProbability(0.1),
        obstacle_thresholds: None,
        covariances: None,
        k: 4.0,
    }
}

/// [`scene`] with a title that needs escaping, the start, the PNF plan
/// (`colour::PNF`), a dashed straight line, three true obstacles and a
/// 48-cell grid with 10 filled levels.
pub fn figure() -> FieldFigure {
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
        .push(LabelledPath::from_points("PNF", colour::PNF, &path.points));
    figure.paths.push(
        LabelledPath::new(
            "straight line",
            PALETTE[3],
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

/// A 3-D scene whose target lies in the plane z = 1: one sphere cut by
/// that plane (centre z = 2, radius 3), one missed by it.
pub fn spatial_scene() -> Scene<3> {
    Scene {
        world_radius: 20.0,
        robot: ROBOT,
        obstacles: vec![
            ObstacleBelief {
                mean: Vector3::new(0.0, 0.0, 2.0),
                radius: 3.0,
                std: 1.0,
            },
            ObstacleBelief {
                mean: Vector3::new(-8.0, 5.0, 8.0),
                radius: 2.0,
                std: 0.5,
            },
        ],
        target: Vector3::new(12.0, 0.0, 1.0),
        threshold: Threshold::MaxCollisionProbability(0.1),
        obstacle_thresholds: None,
        covariances: None,
        k: 4.0,
    }
}

/// PNF 3/200 and NF 21/200 failures with path lengths (one NF outlier),
/// and a third category without lengths.
pub fn trials_spec() -> TrialsFigure {
    let mut spec = TrialsFigure::new("Trials: PNF vs NF");
    spec.controllers.push(ControllerTrials::new(
        "PNF",
        colour::PNF,
        200,
        3,
        (0..197).map(|i| 70.0 + (i % 17) as f64 * 0.7).collect(),
    ));
    spec.controllers.push(ControllerTrials::new(
        "NF",
        colour::NF,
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

/// `name` in this test process's temporary directory.
pub fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pnf-plot-tests-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("valid input");
    dir.join(name)
}

/// The SVG parsed by usvg (fails the test if it does not parse).
pub fn parse(svg: &str) -> usvg::Tree {
    usvg::Tree::from_str(svg, &usvg::Options::default()).expect("valid input")
}

/// Every node id in the parsed SVG (usvg keeps the `id` attributes).
pub fn ids(svg: &str) -> Vec<String> {
    fn walk(group: &usvg::Group, out: &mut Vec<String>) {
        if !group.id().is_empty() {
            out.push(group.id().to_owned());
        }
        for node in group.children() {
            match node {
                usvg::Node::Group(g) => walk(g, out),
                other => {
                    if !other.id().is_empty() {
                        out.push(other.id().to_owned());
                    }
                }
            }
        }
    }
    let mut out = Vec::new();
    walk(parse(svg).root(), &mut out);
    out
}

/// How many of `ids` start with `prefix`.
pub fn count_prefix(ids: &[String], prefix: &str) -> usize {
    ids.iter().filter(|id| id.starts_with(prefix)).count()
}

/// The numeric attribute `name` of the element with `id`.
pub fn attribute(svg: &str, id: &str, name: &str) -> f64 {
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
