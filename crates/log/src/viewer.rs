//! A model of what a viewer's 3-D panel holds: forward playback against a
//! seek, so tests can check that a log's scene survives a seek.
//!
//! The rules modelled (Foxglove's and Lichtblick's 3-D panel with
//! `foxglove.SceneUpdate` topics): entities are keyed by topic and id; a
//! message replaces the entities it carries (same topic and id) and
//! applies its deletions (all of the topic's entities, or one id) first;
//! an entity with lifetime 0 stays until replaced or deleted. **Forward
//! playback** to time `t` applies every scene message with log time `≤ t`
//! in log-time order. **A seek** to `t` clears the panel and re-delivers
//! only the *latest* message of each topic with log time `≤ t` (the
//! players' backfill), applied in log-time order. A log is seek-proof when
//! both give the same entities at every `t`.
//!
//! Lifetimes other than 0 are not modelled (the recorder writes none).

use crate::LogError;
use foxglove::Decode;
use foxglove::messages::{SceneEntity, SceneUpdate, scene_entity_deletion};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// The entities a 3-D panel holds, by `(topic, id)`.
pub type PanelScene = BTreeMap<(String, String), SceneEntity>;

/// The scene messages of a log, in log-time order.
#[derive(Debug, Clone, Default)]
pub struct SceneTimeline {
    messages: Vec<(u64, String, SceneUpdate)>,
}

impl SceneTimeline {
    /// The `foxglove.SceneUpdate` messages of an MCAP file held in
    /// `bytes` (`path` names it in errors). Fails if the file is not MCAP
    /// or a scene message does not decode.
    pub fn from_mcap(path: &std::path::Path, bytes: &[u8]) -> Result<Self, LogError> {
        let mcap_error = |source| LogError::Mcap {
            path: PathBuf::from(path),
            source,
        };
        let mut messages = Vec::new();
        for message in mcap::MessageStream::new(bytes).map_err(mcap_error)? {
            let message = message.map_err(mcap_error)?;
            let is_scene = message
                .channel
                .schema
                .as_ref()
                .is_some_and(|schema| schema.name == "foxglove.SceneUpdate");
            if !is_scene {
                continue;
            }
            let update =
                SceneUpdate::decode(message.data.as_ref()).map_err(|e| LogError::Encode {
                    message: format!(
                        "{}: {} at {} ns does not decode: {e}",
                        path.display(),
                        message.channel.topic,
                        message.log_time
                    ),
                })?;
            messages.push((message.log_time, message.channel.topic.clone(), update));
        }
        messages.sort_by_key(|(time, _, _)| *time);
        Ok(SceneTimeline { messages })
    }

    /// The log time of the last scene message (0 without any).
    pub fn end_time(&self) -> u64 {
        self.messages.last().map_or(0, |(time, _, _)| *time)
    }

    /// The log times of the messages on `topic`, in order.
    pub fn times_of(&self, topic: &str) -> Vec<u64> {
        self.messages
            .iter()
            .filter(|(_, t, _)| t == topic)
            .map(|(time, _, _)| *time)
            .collect()
    }

    /// Scene messages in the log.
    pub fn len(&self) -> usize {
        self.messages.len()
    }

    /// Whether the log has no scene message.
    pub fn is_empty(&self) -> bool {
        self.messages.is_empty()
    }

    /// The panel after forward playback to `time` (nanoseconds).
    pub fn forward(&self, time: u64) -> PanelScene {
        let mut scene = PanelScene::new();
        for (_, topic, update) in self.messages.iter().take_while(|(t, _, _)| *t <= time) {
            apply(&mut scene, topic, update);
        }
        scene
    }

    /// The panel after a seek to `time`: the latest message of each topic
    /// at or before it, applied in log-time order to an empty panel.
    pub fn after_seek(&self, time: u64) -> PanelScene {
        let mut latest: BTreeMap<&str, usize> = BTreeMap::new();
        for (index, (_, topic, _)) in self
            .messages
            .iter()
            .enumerate()
            .take_while(|(_, (t, _, _))| *t <= time)
        {
            latest.insert(topic.as_str(), index);
        }
        let mut order: Vec<usize> = latest.into_values().collect();
        order.sort_unstable();
        let mut scene = PanelScene::new();
        for index in order {
            let (_, topic, update) = &self.messages[index];
            apply(&mut scene, topic, update);
        }
        scene
    }
}

fn apply(scene: &mut PanelScene, topic: &str, update: &SceneUpdate) {
    for deletion in &update.deletions {
        if deletion.r#type == scene_entity_deletion::Type::All as i32 {
            scene.retain(|(t, _), _| t != topic);
        } else {
            scene.remove(&(topic.to_string(), deletion.id.clone()));
        }
    }
    for entity in &update.entities {
        scene.insert((topic.to_string(), entity.id.clone()), entity.clone());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn update(ids: &[&str]) -> SceneUpdate {
        SceneUpdate {
            deletions: Vec::new(),
            entities: ids
                .iter()
                .map(|id| SceneEntity {
                    id: (*id).to_string(),
                    ..Default::default()
                })
                .collect(),
        }
    }

    // Guards the model itself: a log that sends a static entity once on the
    // topic that later carries only moving ones (the old single `/scene`)
    // loses it after a seek, and the model says so; on a topic of its own
    // it survives.
    #[test]
    fn the_model_detects_a_scene_lost_on_seek() {
        let shared = SceneTimeline {
            messages: vec![
                (0, "/scene".into(), update(&["target"])),
                (10, "/scene".into(), update(&["robot"])),
            ],
        };
        assert_eq!(shared.forward(10).len(), 2);
        assert_eq!(shared.after_seek(10).len(), 1);
        let split = SceneTimeline {
            messages: vec![
                (0, "/scene/static".into(), update(&["target"])),
                (10, "/scene/robot".into(), update(&["robot"])),
            ],
        };
        assert_eq!(split.forward(10), split.after_seek(10));
        assert_eq!(split.after_seek(5).len(), 1);
    }
}
