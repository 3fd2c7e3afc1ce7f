//! Topic, schema and metadata names of a PNF recording — the contract with
//! viewers, the layout file and the Python interop check.

//! The 3-D scene is split by how often its parts change, and **every
//! message on a scene topic is the whole state of that topic's entities**:
//! a viewer that seeks clears its 3-D panel and re-delivers only the latest
//! message of each topic before the new time (Foxglove's and Lichtblick's
//! backfill), and that message alone restores the topic's part of the
//! scene, so the scene after a seek is the scene of forward playback.

/// The static scene (`foxglove.SceneUpdate`): world boundary, target, true
/// obstacles; one message at t = 0.
pub const SCENE_STATIC: &str = "/scene/static";
/// The believed obstacles and their Δ-boundaries (`foxglove.SceneUpdate`),
/// all of them in every message; written when a belief changes.
pub const SCENE_BELIEFS: &str = "/scene/beliefs";
/// The robot, true and believed (`foxglove.SceneUpdate`), every scene
/// interval.
pub const SCENE_ROBOT: &str = "/scene/robot";
/// The true path so far, one entity re-sent whole (thinned to a bounded
/// number of points) every path interval (`foxglove.SceneUpdate`).
pub const SCENE_PATH: &str = "/scene/path";
/// The true obstacles the true robot touches now, highlighted
/// (`foxglove.SceneUpdate`; each message deletes the topic's entities and
/// adds the current ones); written when the contact set changes.
pub const SCENE_CONTACTS: &str = "/scene/contacts";
/// The planned path: the planner's gradient flow on the current belief from
/// the believed robot position to the target, one line entity
/// (`foxglove.SceneUpdate`); written when the plan is recomputed (at most
/// every 0.5 simulated seconds, when the belief has changed).
pub const SCENE_PLAN: &str = "/scene/plan";
/// The latest observation of every body observed so far, each a small
/// marker labelled with the body it observed and joined by a line to that
/// body's believed centre (`foxglove.SceneUpdate`); written when
/// observations arrive.
pub const SCENE_OBSERVATIONS: &str = "/scene/observations";
/// Every scene topic, in the order channels are created.
pub const SCENES: [&str; 7] = [
    SCENE_STATIC,
    SCENE_BELIEFS,
    SCENE_ROBOT,
    SCENE_PATH,
    SCENE_CONTACTS,
    SCENE_PLAN,
    SCENE_OBSERVATIONS,
];
/// The scene topics a live view latches: whole-state messages not re-sent
/// every step, kept and sent to a viewer when it subscribes
/// ([`crate::live`]). The robot is re-sent every scene interval anyway.
pub const LATCHED: [&str; 6] = [
    SCENE_STATIC,
    SCENE_BELIEFS,
    SCENE_PATH,
    SCENE_CONTACTS,
    SCENE_PLAN,
    SCENE_OBSERVATIONS,
];
/// Robot frames (`foxglove.FrameTransforms`).
pub const TRANSFORMS: &str = "/tf";
/// Per-step numbers for plots (JSON, schema [`METRICS_SCHEMA`]).
pub const METRICS: &str = "/metrics";
/// Contact episode boundaries (JSON, schema [`CONTACTS_SCHEMA`]).
pub const CONTACTS: &str = "/contacts";
/// Log lines, one per contact event (`foxglove.Log`).
pub const LOG: &str = "/log";
/// Noisy robot position measurements (`foxglove.PosesInFrame`).
pub const OBSERVATIONS_ROBOT: &str = "/observations/robot";
/// Noisy obstacle position measurements (`foxglove.PosesInFrame`).
pub const OBSERVATIONS_OBSTACLES: &str = "/observations/obstacles";
/// The true robot pose (`foxglove.PoseInFrame`), to compare with observations.
pub const TRUTH_ROBOT: &str = "/truth/robot";

/// Schema name of [`METRICS`].
pub const METRICS_SCHEMA: &str = "pnf.StepMetrics";
/// Schema name of [`CONTACTS`].
pub const CONTACTS_SCHEMA: &str = "pnf.ContactEvent";
/// Metadata record written at the start of a run.
pub const RUN_METADATA: &str = "run";
/// Metadata record written by a finished run.
pub const OUTCOME_METADATA: &str = "outcome";

/// Every topic with its schema name, in the order channels are created.
pub const ALL: [(&str, &str); 14] = [
    (SCENE_STATIC, "foxglove.SceneUpdate"),
    (SCENE_BELIEFS, "foxglove.SceneUpdate"),
    (SCENE_ROBOT, "foxglove.SceneUpdate"),
    (SCENE_PATH, "foxglove.SceneUpdate"),
    (SCENE_CONTACTS, "foxglove.SceneUpdate"),
    (SCENE_PLAN, "foxglove.SceneUpdate"),
    (SCENE_OBSERVATIONS, "foxglove.SceneUpdate"),
    (TRANSFORMS, "foxglove.FrameTransforms"),
    (METRICS, METRICS_SCHEMA),
    (CONTACTS, CONTACTS_SCHEMA),
    (LOG, "foxglove.Log"),
    (OBSERVATIONS_ROBOT, "foxglove.PosesInFrame"),
    (OBSERVATIONS_OBSTACLES, "foxglove.PosesInFrame"),
    (TRUTH_ROBOT, "foxglove.PoseInFrame"),
];

/// JSON Schema of the [`METRICS`] messages.
pub const METRICS_JSON_SCHEMA: &str = r#"{
  "title": "pnf.StepMetrics",
  "type": "object",
  "properties": {
    "time": {"type": "number", "description": "simulation time, s"},
    "phi": {"type": "number", "description": "navigation function at the believed position"},
    "gradient_norm": {"type": "number", "description": "|grad phi|"},
    "collision_probability": {"type": "array", "items": {"type": "number"}, "description": "believed per-instant collision probability per obstacle"},
    "max_collision_probability": {"type": "number"},
    "threshold": {"type": "number", "description": "the file's threshold value (Δ, or c in confidence mode)"},
    "levels": {"type": "array", "items": {"type": "number"}, "description": "each obstacle's own level: the per-instant collision probability on the controller's boundary around it (PNF: Δ or the p-level of c; NF: at the inflated disc's edge); 1 where there is none. Plot collision_probability[i] against levels[i]"},
    "speed": {"type": "number", "description": "commanded speed"},
    "distance_to_target": {"type": "number", "description": "true distance to target"},
    "clearance": {"type": "number", "description": "true clearance (negative while penetrating)"}
  },
  "required": ["time", "phi", "gradient_norm", "collision_probability", "max_collision_probability", "threshold", "levels", "speed", "distance_to_target", "clearance"]
}"#;

/// JSON Schema of the [`CONTACTS`] messages.
pub const CONTACTS_JSON_SCHEMA: &str = r#"{
  "title": "pnf.ContactEvent",
  "type": "object",
  "properties": {
    "time": {"type": "number"},
    "obstacle": {"type": "integer", "description": "obstacle index; -1 for the world boundary"},
    "phase": {"type": "string", "enum": ["began", "ended"]},
    "depth": {"type": "number", "description": "penetration depth (when ended: the largest over this episode)"},
    "episode": {"type": "integer", "description": "episode number for this obstacle, from 1"},
    "start_time": {"type": "number", "description": "when this episode began, s"},
    "at_finish": {"type": "boolean", "description": "an ended record written because the run finished while the episode was still open"}
  },
  "required": ["time", "obstacle", "phase", "depth", "episode", "start_time", "at_finish"]
}"#;
