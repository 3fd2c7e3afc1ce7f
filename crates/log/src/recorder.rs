//! [`Recorder`]: writes one run to an MCAP file as it happens.
//!
//! Log time is simulation time. Chunks are closed at
//! [`RecorderOptions::chunk_size`] bytes, and at least every
//! [`RecorderOptions::flush_interval`] simulated seconds the closed chunks
//! go to the operating system — whole, and followed by a provisional end
//! (see `record_file.rs`): between flushes nothing reaches the file, so a
//! process killed outright leaves a complete MCAP file (without summary)
//! holding everything up to its last flush, which standard readers open.
//! [`Recorder::create`] flushes once, so the run metadata, the scenario and
//! the static scene are on disk from the start. [`Recorder::finish`] writes
//! the outcome and the summary; dropping an unfinished recorder still
//! finalises the file (without an outcome record).

use crate::LogError;
use crate::frame::{ContactEvent, Point, RunInfo, StepFrame};
use crate::record_file::RecordFile;
use crate::scene;
use crate::topics;
use foxglove::Encode;
use mcap::records::MessageHeader;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fs::OpenOptions;
use std::path::{Path, PathBuf};

/// How a recorder writes.
#[derive(Debug, Clone, PartialEq)]
pub struct RecorderOptions {
    /// Replace an existing file (otherwise creating over one is an error).
    pub overwrite: bool,
    /// Simulated seconds between scene updates (the scene is the bulk of
    /// the bytes; metrics are written every step).
    pub scene_interval: f64,
    /// Largest simulated time between chunk flushes.
    pub flush_interval: f64,
    /// Chunk size in bytes at which a chunk is closed regardless.
    pub chunk_size: u64,
}

impl Default for RecorderOptions {
    fn default() -> Self {
        Self {
            overwrite: false,
            scene_interval: 0.05,
            flush_interval: 0.5,
            chunk_size: 512 * 1024,
        }
    }
}

/// Simulated seconds between `/scene/path` messages (each re-sends the
/// whole thinned path).
pub const PATH_INTERVAL: f64 = 0.25;
/// Most points a path message holds: beyond it the kept points are
/// thinned to every other one and the spacing doubles.
pub const PATH_MAX_POINTS: usize = 512;

/// The true path as drawn: points at least `spacing` apart (the first
/// `world_radius / 250`), thinned so that at most [`PATH_MAX_POINTS`] are
/// kept; the latest position is always drawn as the last point.
#[derive(Debug, Clone)]
struct PathTrace {
    kept: Vec<Point>,
    spacing: f64,
    latest: Option<Point>,
}

impl PathTrace {
    fn new(world_radius: f64) -> Self {
        PathTrace {
            kept: Vec::new(),
            spacing: world_radius / 250.0,
            latest: None,
        }
    }

    fn push(&mut self, p: Point) {
        self.latest = Some(p);
        let far = |a: &Point| {
            let d2: f64 = a.iter().zip(&p).map(|(x, y)| (x - y) * (x - y)).sum();
            d2 >= self.spacing * self.spacing
        };
        if self.kept.last().is_none_or(far) {
            self.kept.push(p);
            if self.kept.len() > PATH_MAX_POINTS {
                let mut index = 0;
                self.kept.retain(|_| {
                    index += 1;
                    index % 2 == 1
                });
                self.spacing *= 2.0;
            }
        }
    }

    fn points(&self) -> Vec<Point> {
        let mut points = self.kept.clone();
        if let Some(latest) = self.latest
            && points.last() != Some(&latest)
        {
            points.push(latest);
        }
        points
    }
}

/// Channel ids of one recording.
#[derive(Debug, Clone, Copy)]
struct Channels {
    scene_static: u16,
    scene_beliefs: u16,
    scene_robot: u16,
    scene_path: u16,
    scene_contacts: u16,
    scene_plan: u16,
    scene_observations: u16,
    transforms: u16,
    metrics: u16,
    contacts: u16,
    log: u16,
    observations_robot: u16,
    observations_obstacles: u16,
    truth_robot: u16,
}

/// Per-step metrics, the `/metrics` JSON message (plot-friendly).
#[derive(Debug, Serialize)]
struct StepMetrics<'a> {
    time: f64,
    phi: f64,
    gradient_norm: f64,
    collision_probability: Vec<f64>,
    max_collision_probability: f64,
    threshold: f64,
    levels: Vec<f64>,
    speed: f64,
    distance_to_target: f64,
    clearance: f64,
    #[serde(skip)]
    _frame: std::marker::PhantomData<&'a ()>,
}

/// An MCAP recording in progress.
pub struct Recorder {
    path: PathBuf,
    writer: Option<mcap::Writer<RecordFile>>,
    channels: Channels,
    run: RunInfo,
    options: RecorderOptions,
    sequence: u32,
    last_scene: Option<f64>,
    last_path: Option<f64>,
    last_flush: f64,
    trace: PathTrace,
    /// Believed obstacles as last drawn (redrawn only when they change).
    drawn_beliefs: Option<Vec<crate::frame::ObstacleFrame>>,
    /// The contact set as last drawn.
    drawn_contacts: Option<Vec<bool>>,
    /// The plan as last drawn.
    plan: Vec<Point>,
    /// The latest observation of each body: (body, time, position).
    observed: Vec<(crate::frame::Observed, f64, Point)>,
    buffer: Vec<u8>,
    messages: u64,
    specs: Vec<ChannelSpec>,
    /// Live channels by MCAP channel id (empty without a live view).
    live: Vec<Option<crate::live::LiveChannel>>,
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder")
            .field("path", &self.path)
            .field("messages", &self.messages)
            .finish()
    }
}

/// What a channel is, kept so that a live view can open the same channel.
#[derive(Debug, Clone)]
struct ChannelSpec {
    id: u16,
    topic: String,
    message_encoding: String,
    schema: Option<(String, String, Vec<u8>)>,
}

fn add_foxglove_channel<T: Encode>(
    writer: &mut mcap::Writer<RecordFile>,
    specs: &mut Vec<ChannelSpec>,
    topic: &str,
) -> Result<u16, mcap::McapError> {
    let schema = T::get_schema().map(|s| (s.name, s.encoding, s.data.into_owned()));
    let schema_id = match &schema {
        Some((name, encoding, data)) => writer.add_schema(name, encoding, data)?,
        None => 0,
    };
    let encoding = T::get_message_encoding();
    let id = writer.add_channel(schema_id, topic, &encoding, &BTreeMap::new())?;
    specs.push(ChannelSpec {
        id,
        topic: topic.to_string(),
        message_encoding: encoding,
        schema,
    });
    Ok(id)
}

fn add_json_channel(
    writer: &mut mcap::Writer<RecordFile>,
    specs: &mut Vec<ChannelSpec>,
    topic: &str,
    schema_name: &str,
    schema: &str,
) -> Result<u16, mcap::McapError> {
    let schema_id = writer.add_schema(schema_name, "jsonschema", schema.as_bytes())?;
    let id = writer.add_channel(schema_id, topic, "json", &BTreeMap::new())?;
    specs.push(ChannelSpec {
        id,
        topic: topic.to_string(),
        message_encoding: "json".to_string(),
        schema: Some((
            schema_name.to_string(),
            "jsonschema".to_string(),
            schema.as_bytes().to_vec(),
        )),
    });
    Ok(id)
}

impl Recorder {
    /// Creates `path` (its parent folder too) and writes the run metadata,
    /// the scenario attachment and the static scene.
    ///
    /// Fails if the file exists and `options.overwrite` is false, or on I/O
    /// errors; nothing is left behind when creation itself fails.
    pub fn create(
        path: &Path,
        run: RunInfo,
        options: RecorderOptions,
    ) -> Result<Recorder, LogError> {
        let io = |source| LogError::Io {
            path: path.to_path_buf(),
            source,
        };
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(io)?;
        }
        let mut open = OpenOptions::new();
        open.write(true);
        if options.overwrite {
            open.create(true).truncate(true);
        } else {
            open.create_new(true);
        }
        let file = open.open(path).map_err(|source| {
            if source.kind() == std::io::ErrorKind::AlreadyExists {
                LogError::Exists {
                    path: path.to_path_buf(),
                }
            } else {
                io(source)
            }
        })?;
        let mcap_error = |source| LogError::Mcap {
            path: path.to_path_buf(),
            source,
        };
        let result = (|| -> Result<Recorder, mcap::McapError> {
            let mut writer = mcap::WriteOptions::new()
                .profile("")
                .library(format!("pnf-log {}", env!("CARGO_PKG_VERSION")))
                .chunk_size(Some(options.chunk_size))
                // LZ4: several times cheaper than zstd per byte, single-threaded
                // (trials run many recorders in parallel), and every MCAP
                // reader supports it.
                .compression(Some(mcap::Compression::Lz4))
                .create(RecordFile::new(file))?;
            let mut specs = Vec::new();
            let channels = Channels {
                scene_static: add_foxglove_channel::<foxglove::messages::SceneUpdate>(
                    &mut writer,
                    &mut specs,
                    topics::SCENE_STATIC,
                )?,
                scene_beliefs: add_foxglove_channel::<foxglove::messages::SceneUpdate>(
                    &mut writer,
                    &mut specs,
                    topics::SCENE_BELIEFS,
                )?,
                scene_robot: add_foxglove_channel::<foxglove::messages::SceneUpdate>(
                    &mut writer,
                    &mut specs,
                    topics::SCENE_ROBOT,
                )?,
                scene_path: add_foxglove_channel::<foxglove::messages::SceneUpdate>(
                    &mut writer,
                    &mut specs,
                    topics::SCENE_PATH,
                )?,
                scene_contacts: add_foxglove_channel::<foxglove::messages::SceneUpdate>(
                    &mut writer,
                    &mut specs,
                    topics::SCENE_CONTACTS,
                )?,
                scene_plan: add_foxglove_channel::<foxglove::messages::SceneUpdate>(
                    &mut writer,
                    &mut specs,
                    topics::SCENE_PLAN,
                )?,
                scene_observations: add_foxglove_channel::<foxglove::messages::SceneUpdate>(
                    &mut writer,
                    &mut specs,
                    topics::SCENE_OBSERVATIONS,
                )?,
                transforms: add_foxglove_channel::<foxglove::messages::FrameTransforms>(
                    &mut writer,
                    &mut specs,
                    topics::TRANSFORMS,
                )?,
                metrics: add_json_channel(
                    &mut writer,
                    &mut specs,
                    topics::METRICS,
                    topics::METRICS_SCHEMA,
                    topics::METRICS_JSON_SCHEMA,
                )?,
                contacts: add_json_channel(
                    &mut writer,
                    &mut specs,
                    topics::CONTACTS,
                    topics::CONTACTS_SCHEMA,
                    topics::CONTACTS_JSON_SCHEMA,
                )?,
                log: add_foxglove_channel::<foxglove::messages::Log>(
                    &mut writer,
                    &mut specs,
                    topics::LOG,
                )?,
                observations_robot: add_foxglove_channel::<foxglove::messages::PosesInFrame>(
                    &mut writer,
                    &mut specs,
                    topics::OBSERVATIONS_ROBOT,
                )?,
                observations_obstacles: add_foxglove_channel::<foxglove::messages::PosesInFrame>(
                    &mut writer,
                    &mut specs,
                    topics::OBSERVATIONS_OBSTACLES,
                )?,
                truth_robot: add_foxglove_channel::<foxglove::messages::PoseInFrame>(
                    &mut writer,
                    &mut specs,
                    topics::TRUTH_ROBOT,
                )?,
            };
            let mut metadata = BTreeMap::new();
            metadata.insert("scenario".to_string(), run.scenario.clone());
            metadata.insert("seed".to_string(), run.seed.to_string());
            metadata.insert("controller".to_string(), run.controller.clone());
            metadata.insert("dimension".to_string(), run.dimension.to_string());
            metadata.insert("threshold".to_string(), run.threshold.clone());
            metadata.insert("version".to_string(), run.version.clone());
            writer.write_metadata(&mcap::records::Metadata {
                name: topics::RUN_METADATA.to_string(),
                metadata,
            })?;
            writer.attach(&mcap::Attachment {
                log_time: 0,
                create_time: 0,
                name: format!("{}.toml", run.scenario),
                media_type: "application/toml".to_string(),
                data: std::borrow::Cow::Owned(run.scenario_text.clone().into_bytes()),
            })?;
            let trace = PathTrace::new(run.world_radius);
            Ok(Recorder {
                path: path.to_path_buf(),
                writer: Some(writer),
                channels,
                run,
                options,
                sequence: 0,
                last_scene: None,
                last_path: None,
                trace,
                last_flush: 0.0,
                drawn_beliefs: None,
                drawn_contacts: None,
                plan: Vec::new(),
                observed: Vec::new(),
                buffer: Vec::with_capacity(4096),
                messages: 0,
                specs,
                live: Vec::new(),
            })
        })();
        match result {
            Ok(mut recorder) => {
                let update = scene::static_scene(&recorder.run);
                recorder.write_encoded(recorder.channels.scene_static, 0.0, &update)?;
                recorder.flush()?;
                Ok(recorder)
            }
            Err(source) => {
                let _ = std::fs::remove_file(path);
                Err(mcap_error(source))
            }
        }
    }

    /// Sends every message written from now on also to `server`, on
    /// channels of the same topics, schemas and encodings; the static
    /// scene (written at creation) is sent again so that the live view
    /// starts complete. Call it right after [`Recorder::create`].
    pub fn attach_live(&mut self, server: &crate::live::LiveServer) -> Result<(), LogError> {
        let mut live = Vec::new();
        for spec in &self.specs {
            let schema = spec.schema.as_ref().map(|(name, encoding, data)| {
                foxglove::Schema::new(name.clone(), encoding.clone(), data.clone())
            });
            let channel = server.channel(&spec.topic, &spec.message_encoding, schema)?;
            let slot = usize::from(spec.id);
            if live.len() <= slot {
                live.resize_with(slot + 1, || None);
            }
            live[slot] = Some(channel);
        }
        self.live = live;
        if let Some(Some(channel)) = self.live.get(usize::from(self.channels.scene_static)) {
            let mut buffer = Vec::new();
            scene::static_scene(&self.run)
                .encode(&mut buffer)
                .map_err(|e| LogError::Encode {
                    message: e.to_string(),
                })?;
            channel.log(&buffer, 0);
        }
        Ok(())
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Messages written so far.
    pub fn message_count(&self) -> u64 {
        self.messages
    }

    fn write_raw(&mut self, channel: u16, time: f64, data: &[u8]) -> Result<(), LogError> {
        let header = MessageHeader {
            channel_id: channel,
            sequence: self.sequence,
            log_time: scene::nanoseconds(time),
            publish_time: scene::nanoseconds(time),
        };
        self.sequence = self.sequence.wrapping_add(1);
        self.messages += 1;
        if let Some(Some(live)) = self.live.get(usize::from(channel)) {
            live.log(data, header.log_time);
        }
        // The path is cloned only on the error path, not per message.
        let Some(writer) = self.writer.as_mut() else {
            return Err(LogError::Finished {
                path: self.path.clone(),
            });
        };
        match writer.write_to_known_channel(&header, data) {
            Ok(()) => Ok(()),
            Err(source) => Err(LogError::Mcap {
                path: self.path.clone(),
                source,
            }),
        }
    }

    fn write_encoded<T: Encode>(
        &mut self,
        channel: u16,
        time: f64,
        message: &T,
    ) -> Result<(), LogError>
    where
        T::Error: std::fmt::Display,
    {
        let mut buffer = std::mem::take(&mut self.buffer);
        buffer.clear();
        message.encode(&mut buffer).map_err(|e| LogError::Encode {
            message: e.to_string(),
        })?;
        let result = self.write_raw(channel, time, &buffer);
        self.buffer = buffer;
        result
    }

    fn write_json<T: Serialize>(
        &mut self,
        channel: u16,
        time: f64,
        message: &T,
    ) -> Result<(), LogError> {
        let data = serde_json::to_vec(message).map_err(|e| LogError::Encode {
            message: e.to_string(),
        })?;
        self.write_raw(channel, time, &data)
    }

    /// Records one step: metrics always; transforms, truth pose and
    /// observations every step; the scene at most every
    /// `scene_interval` simulated seconds (and on the first step).
    pub fn record_step(&mut self, frame: &StepFrame) -> Result<(), LogError> {
        let time = frame.time;
        let collision_probability: Vec<f64> = frame
            .obstacles
            .iter()
            .map(|o| o.collision_probability)
            .collect();
        let metrics = StepMetrics {
            time,
            phi: frame.phi,
            gradient_norm: frame.gradient_norm,
            max_collision_probability: collision_probability.iter().copied().fold(0.0, f64::max),
            collision_probability,
            threshold: frame.threshold,
            levels: frame
                .obstacles
                .iter()
                .map(|o| o.level.unwrap_or(1.0))
                .collect(),
            speed: frame.speed,
            distance_to_target: frame.distance_to_target,
            clearance: frame.clearance,
            _frame: std::marker::PhantomData,
        };
        self.write_json(self.channels.metrics, time, &metrics)?;
        self.write_encoded(
            self.channels.transforms,
            time,
            &scene::robot_transforms(frame),
        )?;
        self.write_encoded(self.channels.truth_robot, time, &scene::truth_pose(frame))?;
        if let Some(poses) = scene::observation_poses(time, &frame.observations, true) {
            self.write_encoded(self.channels.observations_robot, time, &poses)?;
        }
        if let Some(poses) = scene::observation_poses(time, &frame.observations, false) {
            self.write_encoded(self.channels.observations_obstacles, time, &poses)?;
        }
        if !frame.observations.is_empty() {
            for observation in &frame.observations {
                let entry = (observation.body, time, observation.position);
                match self.observed.iter_mut().find(|o| o.0 == observation.body) {
                    Some(slot) => *slot = entry,
                    None => self.observed.push(entry),
                }
            }
            let update = scene::observation_scene(&self.run, frame, &self.observed);
            self.write_encoded(self.channels.scene_observations, time, &update)?;
        }
        if let Some(plan) = &frame.plan {
            self.plan.clone_from(plan);
            let update = scene::plan_scene(time, &self.plan, self.run.dimension);
            self.write_encoded(self.channels.scene_plan, time, &update)?;
        }
        self.trace.push(frame.robot_true);
        let scene_due = self
            .last_scene
            .is_none_or(|last| time - last >= self.options.scene_interval);
        if scene_due {
            self.write_scene(frame, false)?;
        }
        // The contact highlight follows every change, not the scene
        // interval (a one-step touch is shown too).
        if self.drawn_contacts.as_ref() != Some(&frame.touching) {
            self.write_contacts(frame)?;
        }
        if time - self.last_flush >= self.options.flush_interval {
            self.flush()?;
            self.last_flush = time;
        }
        Ok(())
    }

    /// The scene topics at `frame`: the robot; the beliefs if they changed
    /// since last drawn (or `force`); the path every [`PATH_INTERVAL`] (or
    /// `force`). Each message is its topic's whole state.
    fn write_scene(&mut self, frame: &StepFrame, force: bool) -> Result<(), LogError> {
        let time = frame.time;
        let update = scene::robot_scene(&self.run, frame);
        self.write_encoded(self.channels.scene_robot, time, &update)?;
        self.last_scene = Some(time);
        let beliefs_changed = self.drawn_beliefs.as_ref().is_none_or(|drawn| {
            drawn.len() != frame.obstacles.len()
                || drawn.iter().zip(&frame.obstacles).any(|(a, b)| {
                    a.belief_mean != b.belief_mean
                        || a.belief_std != b.belief_std
                        || a.belief_covariance != b.belief_covariance
                        || a.delta_region_radius != b.delta_region_radius
                })
        });
        if beliefs_changed || force {
            let update = scene::belief_scene(&self.run, frame);
            self.write_encoded(self.channels.scene_beliefs, time, &update)?;
            self.drawn_beliefs = Some(frame.obstacles.clone());
        }
        let path_due = self
            .last_path
            .is_none_or(|last| time - last >= PATH_INTERVAL);
        if path_due || force {
            let update = scene::path_scene(time, &self.trace.points());
            self.write_encoded(self.channels.scene_path, time, &update)?;
            self.last_path = Some(time);
        }
        if force {
            self.write_contacts(frame)?;
            let update = scene::plan_scene(time, &self.plan, self.run.dimension);
            self.write_encoded(self.channels.scene_plan, time, &update)?;
            if !self.observed.is_empty() {
                let update = scene::observation_scene(&self.run, frame, &self.observed);
                self.write_encoded(self.channels.scene_observations, time, &update)?;
            }
        }
        Ok(())
    }

    /// The contact highlight at `frame` (the whole state of its topic).
    fn write_contacts(&mut self, frame: &StepFrame) -> Result<(), LogError> {
        let update = scene::contact_scene(&self.run, frame);
        self.write_encoded(self.channels.scene_contacts, frame.time, &update)?;
        self.drawn_contacts = Some(frame.touching.clone());
        Ok(())
    }

    /// Records a contact episode boundary, as a `/contacts` record and a
    /// `/log` line.
    pub fn record_contact(&mut self, event: &ContactEvent) -> Result<(), LogError> {
        self.write_json(self.channels.contacts, event.time, event)?;
        self.write_encoded(self.channels.log, event.time, &scene::contact_log(event))
    }

    /// Closes the current chunk and hands everything written since the last
    /// flush to the operating system (whole records, then the provisional
    /// end).
    pub fn flush(&mut self) -> Result<(), LogError> {
        let Some(writer) = self.writer.as_mut() else {
            return Err(LogError::Finished {
                path: self.path.clone(),
            });
        };
        writer.flush().map_err(|source| LogError::Mcap {
            path: self.path.clone(),
            source,
        })
    }

    /// Writes the final scene, the outcome (as metadata record `outcome`:
    /// one key per top-level field of `outcome`, JSON-encoded, plus `json`
    /// with the whole object) and the summary, and closes the file.
    pub fn finish(
        mut self,
        last_frame: Option<&StepFrame>,
        outcome: &serde_json::Value,
    ) -> Result<PathBuf, LogError> {
        if let Some(frame) = last_frame {
            self.write_scene(frame, true)?;
        }
        let mut metadata = BTreeMap::new();
        if let Some(object) = outcome.as_object() {
            for (key, value) in object {
                let text = match value {
                    serde_json::Value::String(s) => s.clone(),
                    other => other.to_string(),
                };
                metadata.insert(key.clone(), text);
            }
        }
        metadata.insert("json".to_string(), outcome.to_string());
        let path = self.path.clone();
        let mut writer = self
            .writer
            .take()
            .ok_or_else(|| LogError::Finished { path: path.clone() })?;
        let mcap_error = |source| LogError::Mcap {
            path: path.clone(),
            source,
        };
        writer
            .write_metadata(&mcap::records::Metadata {
                name: topics::OUTCOME_METADATA.to_string(),
                metadata,
            })
            .map_err(mcap_error)?;
        // The summary, footer and magic reach the file at the writer's
        // final flush, replacing the provisional end; errors surface here.
        writer.finish().map_err(mcap_error)?;
        drop(writer);
        Ok(path)
    }
}
