//! Foxglove messages built from [`crate::frame`] data: the 3-D scene
//! (`foxglove.SceneUpdate`), frame transforms, observation poses and log
//! lines. Discs (2-D runs) are drawn as flat cylinders in the z = 0 plane,
//! spheres (3-D) as spheres; beliefs are translucent, truth is solid.

use crate::frame::{
    ContactEvent, ContactPhase, Covariance, Observation, Observed, Point, RunInfo, StepFrame,
};
use foxglove::messages::{
    ArrowPrimitive, Color, CylinderPrimitive, FrameTransform, FrameTransforms, KeyValuePair,
    LinePrimitive, Log, Point3, Pose, PoseInFrame, PosesInFrame, Quaternion, SceneEntity,
    SceneEntityDeletion, SceneUpdate, SpherePrimitive, Timestamp, Vector3, line_primitive, log,
    scene_entity_deletion,
};

/// The fixed frame every entity is expressed in.
pub const WORLD_FRAME: &str = "world";
/// Child frame of the true robot pose.
pub const ROBOT_TRUE_FRAME: &str = "robot_true";
/// Child frame of the believed robot pose.
pub const ROBOT_BELIEF_FRAME: &str = "robot_belief";
/// Thickness of a 2-D disc drawn as a cylinder.
const DISC_THICKNESS: f64 = 0.2;

/// Simulation time in seconds → Foxglove timestamp (negative times clamp to 0).
pub fn timestamp(time: f64) -> Timestamp {
    let nanos = nanoseconds(time);
    Timestamp::new(
        (nanos / 1_000_000_000) as u32,
        (nanos % 1_000_000_000) as u32,
    )
}

/// Simulation time in seconds → MCAP log time in nanoseconds.
pub fn nanoseconds(time: f64) -> u64 {
    if time.is_finite() && time > 0.0 {
        (time * 1e9).round() as u64
    } else {
        0
    }
}

fn vector(p: Point) -> Vector3 {
    Vector3 {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

fn pose(p: Point) -> Pose {
    Pose {
        position: Some(vector(p)),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }),
    }
}

const fn color(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}

const TRUE_OBSTACLE: Color = color(0.25, 0.25, 0.28, 1.0);
const BELIEF_OBSTACLE: Color = color(1.0, 0.55, 0.1, 0.35);
const DELTA_REGION: Color = color(0.9, 0.1, 0.1, 0.9);
const DELTA_SHELL: Color = color(0.9, 0.1, 0.1, 0.15);
const ROBOT_TRUE: Color = color(0.1, 0.35, 0.9, 1.0);
const ROBOT_BELIEF: Color = color(0.3, 0.7, 1.0, 0.35);
const TARGET: Color = color(0.1, 0.75, 0.2, 1.0);
const BOUNDARY: Color = color(0.0, 0.0, 0.0, 1.0);
const PATH: Color = color(0.1, 0.35, 0.9, 1.0);

const SIGMA: [Color; 3] = [
    color(0.55, 0.2, 0.75, 0.9),
    color(0.55, 0.2, 0.75, 0.6),
    color(0.55, 0.2, 0.75, 0.35),
];
const SIGMA_SHELL: [Color; 3] = [
    color(0.55, 0.2, 0.75, 0.16),
    color(0.55, 0.2, 0.75, 0.09),
    color(0.55, 0.2, 0.75, 0.05),
];
const CONTACT: Color = color(0.95, 0.05, 0.05, 1.0);
const CONTACT_SHELL: Color = color(0.95, 0.05, 0.05, 0.35);
const VELOCITY: Color = color(0.1, 0.6, 0.1, 1.0);
const DESCENT: Color = color(0.45, 0.45, 0.45, 1.0);

/// `key = value` metadata, shown when an entity is clicked.
fn metadata(pairs: &[(&str, String)]) -> Vec<KeyValuePair> {
    pairs
        .iter()
        .map(|(key, value)| KeyValuePair {
            key: (*key).to_string(),
            value: value.clone(),
        })
        .collect()
}

/// The 1σ, 2σ and 3σ shapes of a centre belief `N(centre, std² I)`:
/// circles of radius kσ just above the discs (2-D) or translucent spheres
/// (3-D), the darkest at 1σ.
fn add_sigma_shapes(target: &mut SceneEntity, dimension: u32, centre: Point, std: f64) {
    if !(std.is_finite() && std > 0.0) {
        return;
    }
    for (k, (stroke, shell)) in SIGMA.iter().zip(SIGMA_SHELL).enumerate() {
        let radius = (k + 1) as f64 * std;
        if dimension >= 3 {
            add_ball(target, 3, centre, radius, shell);
        } else {
            let mut lifted = centre;
            lifted[2] += 3.0 * DISC_THICKNESS;
            target
                .lines
                .push(circle_with(lifted, radius, 0.08, *stroke, SIGMA_SEGMENTS));
        }
    }
}

/// The 1σ, 2σ and 3σ shapes of an anisotropic centre belief
/// `N(centre, Σ)`: the ellipses `{centre + k Σ^{1/2} u : |u| = 1}` just
/// above the discs (2-D), or spheres scaled to the semi-axes `k√λ_j` and
/// rotated onto the eigenvectors of `Σ` (3-D), the darkest at 1σ.
fn add_covariance_shapes(
    target: &mut SceneEntity,
    dimension: u32,
    centre: Point,
    covariance: &Covariance,
) {
    let n = if dimension >= 3 { 3 } else { 2 };
    let (values, vectors) = symmetric_eigen(covariance, n);
    let axes: Vec<f64> = values.iter().map(|l| l.max(0.0).sqrt()).collect();
    if !axes.iter().all(|a| a.is_finite()) || axes.iter().all(|&a| a == 0.0) {
        return;
    }
    for (k, (stroke, shell)) in SIGMA.iter().zip(SIGMA_SHELL).enumerate() {
        let scale = (k + 1) as f64;
        if n == 3 {
            target.spheres.push(SpherePrimitive {
                pose: Some(Pose {
                    position: Some(vector(centre)),
                    orientation: Some(rotation_of(&vectors)),
                }),
                size: Some(Vector3 {
                    x: 2.0 * scale * axes[0],
                    y: 2.0 * scale * axes[1],
                    z: 2.0 * scale * axes[2],
                }),
                color: Some(shell),
            });
        } else {
            let points = (0..SIGMA_SEGMENTS)
                .map(|i| {
                    let angle = std::f64::consts::TAU * i as f64 / SIGMA_SEGMENTS as f64;
                    let (a, b) = (scale * axes[0] * angle.cos(), scale * axes[1] * angle.sin());
                    Point3 {
                        x: centre[0] + a * vectors[0][0] + b * vectors[0][1],
                        y: centre[1] + a * vectors[1][0] + b * vectors[1][1],
                        z: centre[2] + 3.0 * DISC_THICKNESS,
                    }
                })
                .collect();
            target.lines.push(LinePrimitive {
                r#type: line_primitive::Type::LineLoop as i32,
                pose: Some(pose([0.0; 3])),
                thickness: 0.08,
                scale_invariant: false,
                points,
                color: Some(*stroke),
                ..Default::default()
            });
        }
    }
}

/// Eigenvalues and eigenvectors (the columns of the returned matrix, a
/// proper rotation) of the leading `n × n` block of a symmetric matrix,
/// by cyclic Jacobi rotations (exact to rounding for 2 × 2 and 3 × 3).
pub fn symmetric_eigen(matrix: &Covariance, n: usize) -> ([f64; 3], [[f64; 3]; 3]) {
    let mut a = *matrix;
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _sweep in 0..50 {
        let off: f64 = (0..n)
            .flat_map(|p| (p + 1..n).map(move |q| (p, q)))
            .map(|(p, q)| a[p][q] * a[p][q])
            .sum();
        let scale: f64 = (0..n).map(|i| a[i][i] * a[i][i]).sum();
        if off <= 1e-30 * scale || off == 0.0 {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                if a[p][q] == 0.0 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                // The smaller root of t² + 2θt − 1 = 0 (θ = 0: t = 1).
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for row in a.iter_mut().take(n) {
                    let (akp, akq) = (row[p], row[q]);
                    row[p] = c * akp - s * akq;
                    row[q] = s * akp + c * akq;
                }
                let (row_p, row_q) = (a[p], a[q]);
                for k in 0..n {
                    a[p][k] = c * row_p[k] - s * row_q[k];
                    a[q][k] = s * row_p[k] + c * row_q[k];
                }
                for row in v.iter_mut().take(n) {
                    let (vp, vq) = (row[p], row[q]);
                    row[p] = c * vp - s * vq;
                    row[q] = s * vp + c * vq;
                }
            }
        }
    }
    let mut values = [0.0; 3];
    for (i, value) in values.iter_mut().enumerate().take(n) {
        *value = a[i][i];
    }
    // A proper rotation: flip the last column if the determinant is −1.
    let det = if n == 3 {
        v[0][0] * (v[1][1] * v[2][2] - v[1][2] * v[2][1])
            - v[0][1] * (v[1][0] * v[2][2] - v[1][2] * v[2][0])
            + v[0][2] * (v[1][0] * v[2][1] - v[1][1] * v[2][0])
    } else {
        v[0][0] * v[1][1] - v[0][1] * v[1][0]
    };
    if det < 0.0 {
        for row in v.iter_mut() {
            row[n - 1] = -row[n - 1];
        }
    }
    (values, v)
}

/// The quaternion of a proper rotation matrix `r` (columns: the rotated
/// x, y, z axes), Shepperd's method.
fn rotation_of(r: &[[f64; 3]; 3]) -> Quaternion {
    let trace = r[0][0] + r[1][1] + r[2][2];
    let (x, y, z, w) = if trace > 0.0 {
        let s = (trace + 1.0).sqrt() * 2.0;
        (
            (r[2][1] - r[1][2]) / s,
            (r[0][2] - r[2][0]) / s,
            (r[1][0] - r[0][1]) / s,
            0.25 * s,
        )
    } else if r[0][0] > r[1][1] && r[0][0] > r[2][2] {
        let s = (1.0 + r[0][0] - r[1][1] - r[2][2]).sqrt() * 2.0;
        (
            0.25 * s,
            (r[0][1] + r[1][0]) / s,
            (r[0][2] + r[2][0]) / s,
            (r[2][1] - r[1][2]) / s,
        )
    } else if r[1][1] > r[2][2] {
        let s = (1.0 + r[1][1] - r[0][0] - r[2][2]).sqrt() * 2.0;
        (
            (r[0][1] + r[1][0]) / s,
            0.25 * s,
            (r[1][2] + r[2][1]) / s,
            (r[0][2] - r[2][0]) / s,
        )
    } else {
        let s = (1.0 + r[2][2] - r[0][0] - r[1][1]).sqrt() * 2.0;
        (
            (r[0][2] + r[2][0]) / s,
            (r[1][2] + r[2][1]) / s,
            0.25 * s,
            (r[1][0] - r[0][1]) / s,
        )
    };
    Quaternion { x, y, z, w }
}

/// The rotation taking +x to the unit vector `d` (identity for zero `d`).
fn rotation_to(d: Point) -> Quaternion {
    let norm = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    if !(norm.is_finite() && norm > 0.0) {
        return Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        };
    }
    let (x, y, z) = (d[0] / norm, d[1] / norm, d[2] / norm);
    // q = (1 + x·d, x × d) normalised, with x × d = (0, −z, y).
    let (w, axis) = (1.0 + x, [0.0, -z, y]);
    let length = (w * w + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    if length < 1e-12 {
        // d = −x: half a turn about z.
        return Quaternion {
            x: 0.0,
            y: 0.0,
            z: 1.0,
            w: 0.0,
        };
    }
    Quaternion {
        x: 0.0,
        y: axis[1] / length,
        z: axis[2] / length,
        w: w / length,
    }
}

/// An arrow from `tail` along `direction` of `length`.
fn arrow(tail: Point, direction: Point, length: f64, width: f64, fill: Color) -> ArrowPrimitive {
    let head = (0.3 * length).min(3.0 * width);
    ArrowPrimitive {
        pose: Some(Pose {
            position: Some(vector(tail)),
            orientation: Some(rotation_to(direction)),
        }),
        shaft_length: (length - head).max(0.0),
        shaft_diameter: width,
        head_length: head,
        head_diameter: 2.0 * width,
        color: Some(fill),
    }
}

/// An empty entity with the common fields set.
fn entity(time: f64, id: String) -> SceneEntity {
    SceneEntity {
        timestamp: Some(timestamp(time)),
        frame_id: WORLD_FRAME.to_string(),
        id,
        frame_locked: false,
        ..Default::default()
    }
}

/// A ball of `radius` at `centre`: a sphere in 3-D, a flat disc in 2-D.
fn add_ball(target: &mut SceneEntity, dimension: u32, centre: Point, radius: f64, fill: Color) {
    let diameter = 2.0 * radius;
    if dimension >= 3 {
        target.spheres.push(SpherePrimitive {
            pose: Some(pose(centre)),
            size: Some(Vector3 {
                x: diameter,
                y: diameter,
                z: diameter,
            }),
            color: Some(fill),
        });
    } else {
        target.cylinders.push(CylinderPrimitive {
            pose: Some(pose(centre)),
            size: Some(Vector3 {
                x: diameter,
                y: diameter,
                z: DISC_THICKNESS,
            }),
            bottom_scale: 1.0,
            top_scale: 1.0,
            color: Some(fill),
        });
    }
}

/// A circle of `radius` around `centre` in the z = const plane.
fn circle(centre: Point, radius: f64, thickness: f64, stroke: Color) -> LinePrimitive {
    circle_with(centre, radius, thickness, stroke, 64)
}

/// Segments of a σ circle: they are redrawn with the robot every scene
/// interval, so they are coarser than the boundary rings (24 segments
/// deviate from the circle by 0.9 % of its radius).
const SIGMA_SEGMENTS: usize = 24;

/// [`circle`] with `segments` straight pieces.
fn circle_with(
    centre: Point,
    radius: f64,
    thickness: f64,
    stroke: Color,
    segments: usize,
) -> LinePrimitive {
    let points = (0..segments)
        .map(|i| {
            let angle = std::f64::consts::TAU * i as f64 / segments as f64;
            Point3 {
                x: centre[0] + radius * angle.cos(),
                y: centre[1] + radius * angle.sin(),
                z: centre[2],
            }
        })
        .collect();
    LinePrimitive {
        r#type: line_primitive::Type::LineLoop as i32,
        pose: Some(pose([0.0; 3])),
        thickness,
        scale_invariant: false,
        points,
        color: Some(stroke),
        ..Default::default()
    }
}

/// Entities that never change: world boundary, target, true obstacles
/// (written once, at t = 0, on [`crate::topics::SCENE_STATIC`]).
pub fn static_scene(run: &RunInfo) -> SceneUpdate {
    let mut boundary = entity(0.0, "world-boundary".to_string());
    boundary
        .lines
        .push(circle([0.0; 3], run.world_radius, 0.3, BOUNDARY));
    if run.dimension >= 3 {
        add_ball(
            &mut boundary,
            3,
            [0.0; 3],
            run.world_radius,
            color(0.0, 0.0, 0.0, 0.05),
        );
    }
    let mut target = entity(0.0, "target".to_string());
    add_ball(&mut target, run.dimension, run.target, 0.5, TARGET);
    let mut entities = vec![boundary, target];
    for (index, obstacle) in run.obstacles.iter().enumerate() {
        let mut true_obstacle = entity(0.0, format!("obstacle-{index}-true"));
        add_ball(
            &mut true_obstacle,
            run.dimension,
            obstacle.true_position,
            obstacle.radius,
            TRUE_OBSTACLE,
        );
        true_obstacle.metadata = metadata(&[
            ("obstacle", index.to_string()),
            (
                "body",
                "true obstacle (hidden from the controller)".to_string(),
            ),
            ("radius", format!("{}", obstacle.radius)),
        ]);
        entities.push(true_obstacle);
    }
    SceneUpdate {
        deletions: Vec::new(),
        entities,
    }
}

/// The believed obstacles with their Δ-boundaries, all of them: each
/// message on [`crate::topics::SCENE_BELIEFS`] is the whole belief state,
/// so the latest one before any time is complete (a viewer's backfill after
/// a seek delivers only that one).
pub fn belief_scene(run: &RunInfo, frame: &StepFrame) -> SceneUpdate {
    let dimension = run.dimension;
    let mut entities = Vec::with_capacity(frame.obstacles.len());
    for (index, (obstacle, info)) in frame.obstacles.iter().zip(&run.obstacles).enumerate() {
        let mut believed = entity(frame.time, format!("obstacle-{index}-belief"));
        add_ball(
            &mut believed,
            dimension,
            obstacle.belief_mean,
            info.radius,
            BELIEF_OBSTACLE,
        );
        match &obstacle.belief_covariance {
            Some(covariance) => {
                add_covariance_shapes(&mut believed, dimension, obstacle.belief_mean, covariance)
            }
            None => add_sigma_shapes(
                &mut believed,
                dimension,
                obstacle.belief_mean,
                obstacle.belief_std,
            ),
        }
        believed.metadata = metadata(&[
            ("obstacle", index.to_string()),
            ("radius", format!("{}", info.radius)),
            ("belief std", format!("{:.6}", obstacle.belief_std)),
            (
                "belief mean",
                format!(
                    "[{:.4}, {:.4}, {:.4}]",
                    obstacle.belief_mean[0], obstacle.belief_mean[1], obstacle.belief_mean[2]
                ),
            ),
            (
                "level (p on the boundary)",
                obstacle
                    .level
                    .map_or("none".to_string(), |l| format!("{l:.6}")),
            ),
            (
                "boundary radius",
                obstacle
                    .delta_region_radius
                    .map_or("none".to_string(), |r| format!("{r:.4}")),
            ),
            (
                "p at this update",
                format!("{:.6}", obstacle.collision_probability),
            ),
        ]);
        if let Some(radius) = obstacle.delta_region_radius {
            // Drawn just above the discs (2-D), where it is not hidden
            // inside an opaque true obstacle seen from the top.
            let mut ring_centre = obstacle.belief_mean;
            if dimension < 3 {
                ring_centre[2] += 2.0 * DISC_THICKNESS;
            }
            believed
                .lines
                .push(circle(ring_centre, radius, 0.25, DELTA_REGION));
            if dimension >= 3 {
                add_ball(&mut believed, 3, obstacle.belief_mean, radius, DELTA_SHELL);
            }
        }
        entities.push(believed);
    }
    SceneUpdate {
        deletions: Vec::new(),
        entities,
    }
}

/// The robot, true and believed (with its 1σ ring): the whole robot state
/// of [`crate::topics::SCENE_ROBOT`].
pub fn robot_scene(run: &RunInfo, frame: &StepFrame) -> SceneUpdate {
    let dimension = run.dimension;
    let touching: Vec<String> = frame
        .touching
        .iter()
        .enumerate()
        .filter(|(_, t)| **t)
        .map(|(i, _)| i.to_string())
        .collect();
    let mut robot_true = entity(frame.time, "robot-true".to_string());
    add_ball(
        &mut robot_true,
        dimension,
        frame.robot_true,
        run.robot_radius,
        if touching.is_empty() {
            ROBOT_TRUE
        } else {
            CONTACT
        },
    );
    robot_true.metadata = metadata(&[
        ("body", "robot (true)".to_string()),
        (
            "touching obstacles",
            if touching.is_empty() {
                "none".to_string()
            } else {
                touching.join(", ")
            },
        ),
        ("clearance", format!("{:.4}", frame.clearance)),
    ]);
    let mut robot_belief = entity(frame.time, "robot-belief".to_string());
    add_ball(
        &mut robot_belief,
        dimension,
        frame.robot_belief,
        run.robot_radius,
        ROBOT_BELIEF,
    );
    match &frame.robot_covariance {
        Some(covariance) => {
            add_covariance_shapes(&mut robot_belief, dimension, frame.robot_belief, covariance)
        }
        None => add_sigma_shapes(
            &mut robot_belief,
            dimension,
            frame.robot_belief,
            frame.robot_std,
        ),
    }
    let speed =
        (frame.velocity[0].powi(2) + frame.velocity[1].powi(2) + frame.velocity[2].powi(2)).sqrt();
    let mut lifted = frame.robot_belief;
    if dimension < 3 {
        lifted[2] += 4.0 * DISC_THICKNESS;
    }
    if speed > 0.0 {
        // One second of the commanded velocity.
        robot_belief
            .arrows
            .push(arrow(lifted, frame.velocity, speed, 0.15, VELOCITY));
    }
    if frame.descent.iter().any(|x| *x != 0.0) {
        robot_belief.arrows.push(arrow(
            lifted,
            frame.descent,
            2.0 * run.robot_radius,
            0.08,
            DESCENT,
        ));
    }
    robot_belief.metadata = metadata(&[
        ("body", "robot (belief)".to_string()),
        ("belief std", format!("{:.6}", frame.robot_std)),
        ("phi", format!("{:.6}", frame.phi)),
        ("speed", format!("{speed:.4}")),
        (
            "arrows",
            "green: commanded velocity (1 s of it); grey: −∇φ direction".to_string(),
        ),
    ]);
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![robot_true, robot_belief],
    }
}

/// The true obstacles the true robot touches now, highlighted (a red shell
/// around each): the whole contact state of [`crate::topics::SCENE_CONTACTS`]
/// — every message first deletes the topic's entities, so an empty message
/// clears the highlight after a seek too.
pub fn contact_scene(run: &RunInfo, frame: &StepFrame) -> SceneUpdate {
    let mut entities = Vec::new();
    for (index, (touching, info)) in frame.touching.iter().zip(&run.obstacles).enumerate() {
        if !touching {
            continue;
        }
        let mut highlight = entity(frame.time, format!("contact-{index}"));
        let mut centre = info.true_position;
        if run.dimension < 3 {
            centre[2] += DISC_THICKNESS;
            highlight
                .lines
                .push(circle(centre, info.radius + 0.15, 0.35, CONTACT));
        } else {
            add_ball(&mut highlight, 3, centre, info.radius * 1.05, CONTACT_SHELL);
        }
        highlight.metadata = metadata(&[
            ("contact with obstacle", index.to_string()),
            ("clearance", format!("{:.4}", frame.clearance)),
        ]);
        entities.push(highlight);
    }
    SceneUpdate {
        deletions: vec![SceneEntityDeletion {
            timestamp: Some(timestamp(frame.time)),
            r#type: scene_entity_deletion::Type::All as i32,
            id: String::new(),
        }],
        entities,
    }
}

/// The true path so far as one entity `path` (the whole path in every
/// message of [`crate::topics::SCENE_PATH`]; `points` is already thinned
/// to a bounded count by the recorder).
pub fn path_scene(time: f64, points: &[Point]) -> SceneUpdate {
    let mut path = entity(time, "path".to_string());
    path.lines.push(LinePrimitive {
        r#type: line_primitive::Type::LineStrip as i32,
        pose: Some(pose([0.0; 3])),
        thickness: 0.2,
        scale_invariant: false,
        points: points
            .iter()
            .map(|p| Point3 {
                x: p[0],
                y: p[1],
                z: p[2],
            })
            .collect(),
        color: Some(PATH),
        ..Default::default()
    });
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![path],
    }
}

const PLAN: Color = color(0.1, 0.75, 0.2, 0.9);
const OBSERVATION_ROBOT: Color = color(0.3, 0.7, 1.0, 1.0);
const OBSERVATION_OBSTACLE: Color = color(1.0, 0.55, 0.1, 1.0);

/// The planned path as one dashed-looking thin line entity `plan` (the
/// whole plan in every message of [`crate::topics::SCENE_PLAN`]); an empty
/// `points` clears it.
pub fn plan_scene(time: f64, points: &[Point], dimension: u32) -> SceneUpdate {
    let mut plan = entity(time, "plan".to_string());
    let lift = if dimension >= 3 {
        0.0
    } else {
        2.0 * DISC_THICKNESS
    };
    plan.lines.push(LinePrimitive {
        r#type: line_primitive::Type::LineStrip as i32,
        pose: Some(pose([0.0; 3])),
        thickness: 0.12,
        scale_invariant: false,
        points: points
            .iter()
            .map(|p| Point3 {
                x: p[0],
                y: p[1],
                z: p[2] + lift,
            })
            .collect(),
        color: Some(PLAN),
        ..Default::default()
    });
    plan.metadata = metadata(&[
        ("planned path", "planner on the current belief".to_string()),
        ("points", points.len().to_string()),
    ]);
    SceneUpdate {
        deletions: vec![SceneEntityDeletion {
            timestamp: Some(timestamp(time)),
            r#type: scene_entity_deletion::Type::All as i32,
            id: String::new(),
        }],
        entities: vec![plan],
    }
}

/// The latest observation of each body: a small marker at the measured
/// position, labelled by the body, joined by a line to that body's believed
/// centre in `frame` (whole state of [`crate::topics::SCENE_OBSERVATIONS`]).
/// `latest` holds `(body, time observed, position)`.
pub fn observation_scene(
    run: &RunInfo,
    frame: &StepFrame,
    latest: &[(Observed, f64, Point)],
) -> SceneUpdate {
    let mut entities = Vec::with_capacity(latest.len());
    let marker = (run.world_radius / 150.0).max(1e-3);
    for (body, observed_at, position) in latest {
        let (id, label, believed, fill) = match body {
            Observed::Robot => (
                "observation-robot".to_string(),
                "robot".to_string(),
                Some(frame.robot_belief),
                OBSERVATION_ROBOT,
            ),
            Observed::Obstacle(index) => (
                format!("observation-{index}"),
                format!("obstacle {index}"),
                frame.obstacles.get(*index).map(|o| o.belief_mean),
                OBSERVATION_OBSTACLE,
            ),
        };
        let mut entry = entity(frame.time, id);
        let mut at = *position;
        if run.dimension < 3 {
            at[2] += 3.0 * DISC_THICKNESS;
        }
        entry.spheres.push(SpherePrimitive {
            pose: Some(pose(at)),
            size: Some(Vector3 {
                x: 2.0 * marker,
                y: 2.0 * marker,
                z: 2.0 * marker,
            }),
            color: Some(fill),
        });
        if let Some(mut centre) = believed {
            if run.dimension < 3 {
                centre[2] = at[2];
            }
            entry.lines.push(LinePrimitive {
                r#type: line_primitive::Type::LineList as i32,
                pose: Some(pose([0.0; 3])),
                thickness: 0.05,
                scale_invariant: false,
                points: [at, centre]
                    .iter()
                    .map(|p| Point3 {
                        x: p[0],
                        y: p[1],
                        z: p[2],
                    })
                    .collect(),
                color: Some(fill),
                ..Default::default()
            });
        }
        let mut text_at = at;
        text_at[1] += 2.0 * marker;
        entry.texts.push(foxglove::messages::TextPrimitive {
            pose: Some(pose(text_at)),
            billboard: true,
            font_size: 12.0,
            scale_invariant: true,
            color: Some(fill),
            text: format!("obs {label}"),
        });
        entry.metadata = metadata(&[
            ("observation of", label),
            ("observed at t", format!("{observed_at:.3}")),
            (
                "measured position",
                format!(
                    "[{:.3}, {:.3}, {:.3}]",
                    position[0], position[1], position[2]
                ),
            ),
        ]);
        entities.push(entry);
    }
    SceneUpdate {
        deletions: vec![SceneEntityDeletion {
            timestamp: Some(timestamp(frame.time)),
            r#type: scene_entity_deletion::Type::All as i32,
            id: String::new(),
        }],
        entities,
    }
}

/// `world → robot_true` and `world → robot_belief`.
pub fn robot_transforms(frame: &StepFrame) -> FrameTransforms {
    let transform = |child: &str, p: Point| FrameTransform {
        timestamp: Some(timestamp(frame.time)),
        parent_frame_id: WORLD_FRAME.to_string(),
        child_frame_id: child.to_string(),
        translation: Some(vector(p)),
        rotation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }),
    };
    FrameTransforms {
        transforms: vec![
            transform(ROBOT_TRUE_FRAME, frame.robot_true),
            transform(ROBOT_BELIEF_FRAME, frame.robot_belief),
        ],
    }
}

/// The observations of one kind (robot, or all obstacles) as poses.
pub fn observation_poses(
    time: f64,
    observations: &[Observation],
    robot: bool,
) -> Option<PosesInFrame> {
    let poses: Vec<Pose> = observations
        .iter()
        .filter(|o| matches!(o.body, Observed::Robot) == robot)
        .map(|o| pose(o.position))
        .collect();
    (!poses.is_empty()).then(|| PosesInFrame {
        timestamp: Some(timestamp(time)),
        frame_id: WORLD_FRAME.to_string(),
        poses,
    })
}

/// The true robot pose as a single pose (plotted against the observations).
pub fn truth_pose(frame: &StepFrame) -> PoseInFrame {
    PoseInFrame {
        timestamp: Some(timestamp(frame.time)),
        frame_id: WORLD_FRAME.to_string(),
        pose: Some(pose(frame.robot_true)),
    }
}

/// A human-readable log line for a contact event (warning when it begins).
pub fn contact_log(event: &ContactEvent) -> Log {
    let with = match usize::try_from(event.obstacle) {
        Ok(index) => format!("obstacle {index}"),
        Err(_) => "the world boundary".to_string(),
    };
    let (level, message) = match event.phase {
        ContactPhase::Began => (
            log::Level::Warning,
            format!(
                "contact episode {} with {with} began at t = {:.3} s (depth {:.4})",
                event.episode, event.time, event.depth
            ),
        ),
        ContactPhase::Ended => (
            log::Level::Info,
            format!(
                "contact episode {} with {with} {} at t = {:.3} s (began at {:.3} s, largest depth {:.4})",
                event.episode,
                if event.at_finish {
                    "still open when the run ended"
                } else {
                    "ended"
                },
                event.time,
                event.start_time,
                event.depth
            ),
        ),
    };
    Log {
        timestamp: Some(timestamp(event.time)),
        level: level as i32,
        message,
        name: "pnf.contact".to_string(),
        file: String::new(),
        line: 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Guards the eigen-decomposition behind the covariance shapes: A V =
    // V Λ with V a proper rotation, for a tilted 2 × 2 and a full 3 × 3.
    #[test]
    fn symmetric_eigen_diagonalises() {
        for (matrix, n) in [
            ([[4.0, 1.5, 0.0], [1.5, 1.0, 0.0], [0.0, 0.0, 0.0]], 2),
            ([[2.0, 0.3, -0.4], [0.3, 1.0, 0.2], [-0.4, 0.2, 0.5]], 3),
        ] {
            let (values, v) = symmetric_eigen(&matrix, n);
            for j in 0..n {
                for i in 0..n {
                    let av: f64 = (0..n).map(|k| matrix[i][k] * v[k][j]).sum();
                    assert!((av - values[j] * v[i][j]).abs() < 1e-12, "A v = λ v");
                }
            }
            let det = if n == 3 {
                v[0][0] * (v[1][1] * v[2][2] - v[1][2] * v[2][1])
                    - v[0][1] * (v[1][0] * v[2][2] - v[1][2] * v[2][0])
                    + v[0][2] * (v[1][0] * v[2][1] - v[1][1] * v[2][0])
            } else {
                v[0][0] * v[1][1] - v[0][1] * v[1][0]
            };
            assert!((det - 1.0).abs() < 1e-12, "a proper rotation");
        }
    }

    // Guards the shapes: 2-D ellipses whose points satisfy
    // (x − c)ᵀ Σ⁻¹ (x − c) = k² for k = 1, 2, 3; 3-D scaled spheres whose
    // quaternion rotates +x onto the first eigenvector.
    #[test]
    fn covariance_shapes_are_the_k_sigma_ellipses() {
        let sigma = [[4.0, 1.5, 0.0], [1.5, 1.0, 0.0], [0.0, 0.0, 0.0]];
        let mut target = entity(0.0, "e".into());
        add_covariance_shapes(&mut target, 2, [1.0, 2.0, 0.0], &sigma);
        assert_eq!(target.lines.len(), 3);
        let det = 4.0 * 1.0 - 1.5 * 1.5;
        for (k, line) in target.lines.iter().enumerate() {
            for p in &line.points {
                let (x, y) = (p.x - 1.0, p.y - 2.0);
                let q = (1.0 * x * x - 2.0 * 1.5 * x * y + 4.0 * y * y) / det;
                let expected = ((k + 1) * (k + 1)) as f64;
                assert!((q - expected).abs() < 1e-9, "{q} vs {expected}");
            }
        }
        let sigma3 = [[2.0, 0.3, -0.4], [0.3, 1.0, 0.2], [-0.4, 0.2, 0.5]];
        let mut target = entity(0.0, "e".into());
        add_covariance_shapes(&mut target, 3, [0.0; 3], &sigma3);
        assert_eq!(target.spheres.len(), 3);
        let (values, v) = symmetric_eigen(&sigma3, 3);
        let sphere = &target.spheres[0];
        let size = sphere.size.as_ref().expect("size");
        assert!((size.x - 2.0 * values[0].sqrt()).abs() < 1e-12);
        let quaternion = sphere
            .pose
            .as_ref()
            .and_then(|p| p.orientation.as_ref())
            .expect("orientation");
        let (w, x, y, z) = (quaternion.w, quaternion.x, quaternion.y, quaternion.z);
        // The rotated +x axis: the first column of the rotation matrix.
        let axis = [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y + w * z),
            2.0 * (x * z - w * y),
        ];
        for i in 0..3 {
            assert!((axis[i] - v[i][0]).abs() < 1e-12, "{axis:?} vs column 0");
        }
    }
}
