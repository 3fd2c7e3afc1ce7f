//! Foxglove messages built from [`crate::frame`] data: the 3-D scene
//! (`foxglove.SceneUpdate`), frame transforms, observation poses and log
//! lines. Discs (2-D runs) are drawn as flat cylinders in the z = 0 plane,
//! spheres (3-D) as spheres; beliefs are translucent, truth is solid.

use crate::frame::{ContactEvent, ContactPhase, Observation, Observed, Point, RunInfo, StepFrame};
use foxglove::messages::{
    Color, CylinderPrimitive, FrameTransform, FrameTransforms, LinePrimitive, Log, Point3, Pose,
    PoseInFrame, PosesInFrame, Quaternion, SceneEntity, SceneUpdate, SpherePrimitive, Timestamp,
    Vector3, line_primitive, log,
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
    const SEGMENTS: usize = 64;
    let points = (0..SEGMENTS)
        .map(|i| {
            let angle = std::f64::consts::TAU * i as f64 / SEGMENTS as f64;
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
    let mut robot_true = entity(frame.time, "robot-true".to_string());
    add_ball(
        &mut robot_true,
        dimension,
        frame.robot_true,
        run.robot_radius,
        ROBOT_TRUE,
    );
    let mut robot_belief = entity(frame.time, "robot-belief".to_string());
    add_ball(
        &mut robot_belief,
        dimension,
        frame.robot_belief,
        run.robot_radius,
        ROBOT_BELIEF,
    );
    robot_belief.lines.push(circle(
        frame.robot_belief,
        run.robot_radius + frame.robot_std,
        0.1,
        ROBOT_BELIEF,
    ));
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![robot_true, robot_belief],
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
