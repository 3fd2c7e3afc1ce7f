//! Reading a recording back without a viewer: channels, counts, duration,
//! metadata, attachments and contact events — also from a truncated file
//! (a run that was killed), reporting how far it could be read.

use crate::LogError;
use crate::topics;
use mcap::records::Record;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// One channel of a recording.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ChannelSummary {
    /// Topic name.
    pub topic: String,
    /// Schema name (`foxglove.SceneUpdate`, `pnf.StepMetrics`, …).
    pub schema: String,
    /// Message encoding (`protobuf`, `json`).
    pub encoding: String,
    /// Messages read on this channel.
    pub messages: u64,
}

/// What [`inspect`] found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Inspection {
    /// Channels in creation order.
    pub channels: Vec<ChannelSummary>,
    /// Messages read in all.
    pub messages: u64,
    /// First and last log time, seconds (simulation time).
    pub start_time: f64,
    /// See `start_time`.
    pub end_time: f64,
    /// Metadata records by name (`run`, `outcome`), each a key → value map.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Attachment names.
    pub attachments: Vec<String>,
    /// Contact events (`/contacts` messages), as JSON values.
    pub contacts: Vec<serde_json::Value>,
    /// Whether the file ended before its footer (a killed or interrupted run).
    pub truncated: bool,
    /// Why reading stopped early, if it did.
    pub read_error: Option<String>,
}

impl Inspection {
    /// Duration covered by the messages read, seconds.
    pub fn duration(&self) -> f64 {
        self.end_time - self.start_time
    }

    /// Whether the run wrote its outcome (it finished normally).
    pub fn has_outcome(&self) -> bool {
        self.metadata.contains_key(topics::OUTCOME_METADATA)
    }
}

/// Reads `path` record by record (chunks decompressed), tolerating a
/// missing end: everything before the first unreadable byte is reported and
/// `truncated` is set. Fails only if the file cannot be read at all or is
/// not MCAP.
pub fn inspect(path: &Path) -> Result<Inspection, LogError> {
    let bytes = std::fs::read(path).map_err(|source| LogError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    inspect_bytes(path, &bytes)
}

/// [`inspect`] on bytes already in memory (`path` names them in errors).
pub fn inspect_bytes(path: &Path, bytes: &[u8]) -> Result<Inspection, LogError> {
    if bytes.len() < 8 || &bytes[..8] != mcap::MAGIC {
        return Err(LogError::NotMcap {
            path: path.to_path_buf(),
        });
    }
    let options = enumset::EnumSet::only(mcap::read::Options::IgnoreEndMagic);
    let records =
        mcap::read::ChunkFlattener::new_with_options(bytes, options).map_err(|source| {
            LogError::Mcap {
                path: path.to_path_buf(),
                source,
            }
        })?;
    let mut schemas: BTreeMap<u16, String> = BTreeMap::new();
    let mut channel_order: Vec<u16> = Vec::new();
    let mut channels: BTreeMap<u16, ChannelSummary> = BTreeMap::new();
    let mut inspection = Inspection {
        channels: Vec::new(),
        messages: 0,
        start_time: 0.0,
        end_time: 0.0,
        metadata: BTreeMap::new(),
        attachments: Vec::new(),
        contacts: Vec::new(),
        truncated: true,
        read_error: None,
    };
    let (mut first, mut last) = (u64::MAX, 0u64);
    let mut in_data = true;
    for record in records {
        let record = match record {
            Ok(record) => record,
            Err(error) => {
                inspection.read_error = Some(error.to_string());
                break;
            }
        };
        match record {
            Record::Schema { header, .. } => {
                schemas.entry(header.id).or_insert(header.name);
            }
            Record::Channel(channel) => {
                if let std::collections::btree_map::Entry::Vacant(entry) =
                    channels.entry(channel.id)
                {
                    channel_order.push(channel.id);
                    entry.insert(ChannelSummary {
                        topic: channel.topic,
                        schema: schemas.get(&channel.schema_id).cloned().unwrap_or_default(),
                        encoding: channel.message_encoding,
                        messages: 0,
                    });
                }
            }
            Record::Message { header, data } if in_data => {
                inspection.messages += 1;
                first = first.min(header.log_time);
                last = last.max(header.log_time);
                if let Some(channel) = channels.get_mut(&header.channel_id) {
                    channel.messages += 1;
                    if channel.topic == topics::CONTACTS
                        && let Ok(value) = serde_json::from_slice::<serde_json::Value>(&data)
                    {
                        inspection.contacts.push(value);
                    }
                }
            }
            Record::Metadata(metadata) => {
                inspection.metadata.insert(metadata.name, metadata.metadata);
            }
            Record::Attachment { header, .. } => inspection.attachments.push(header.name),
            Record::DataEnd(_) => in_data = false,
            Record::Footer(_) => inspection.truncated = false,
            _ => {}
        }
    }
    if first != u64::MAX {
        inspection.start_time = first as f64 * 1e-9;
        inspection.end_time = last as f64 * 1e-9;
    }
    inspection.channels = channel_order
        .into_iter()
        .filter_map(|id| channels.remove(&id))
        .collect();
    Ok(inspection)
}
