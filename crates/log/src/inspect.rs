//! Reading a recording back without a viewer: channels, counts, duration,
//! metadata, attachments and contact events — streaming, record by record
//! (memory independent of the file's size), also from a killed run's file
//! (no summary) or a truncated one, reporting how far it could be read.

use crate::LogError;
use crate::topics;
use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::Read;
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
    /// Whether the file ended before its footer (cut short, or written by
    /// a recorder older than the provisional end).
    pub truncated: bool,
    /// Whether the footer points to a summary section: the recorder
    /// finished (or was dropped). A run killed outright leaves a file that
    /// ends at its last flush with a footer but no summary.
    pub summary: bool,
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

/// Largest record (other than a chunk, which is read piecewise) the reader
/// accepts: far above anything a recorder writes, low enough that a corrupt
/// length cannot make it allocate without bound.
const RECORD_LENGTH_LIMIT: usize = 64 << 20;
/// Most bytes read from the file at a time.
const READ_SIZE: usize = 64 << 10;

/// Reads `path` record by record, streaming (chunks decompressed one at a
/// time; memory bounded by the largest chunk, whatever the file's size),
/// tolerating a missing end: everything before the first unreadable byte is
/// reported and `truncated` is set. Fails only if the file cannot be read
/// at all or is not MCAP.
pub fn inspect(path: &Path) -> Result<Inspection, LogError> {
    let file = std::fs::File::open(path).map_err(|source| LogError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    inspect_reader(path, file)
}

/// [`inspect`] on bytes already in memory (`path` names them in errors).
pub fn inspect_bytes(path: &Path, bytes: &[u8]) -> Result<Inspection, LogError> {
    inspect_reader(path, bytes)
}

/// [`inspect`] on any byte stream, read front to back once (`path` names it
/// in errors).
pub fn inspect_reader(path: &Path, mut source: impl Read) -> Result<Inspection, LogError> {
    let io = |source| LogError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut magic = [0u8; 8];
    let mut start = 0;
    while start < magic.len() {
        match source.read(&mut magic[start..]) {
            Ok(0) => break,
            Ok(n) => start += n,
            Err(error) if error.kind() == std::io::ErrorKind::Interrupted => {}
            Err(error) => return Err(io(error)),
        }
    }
    if start < magic.len() || magic != *mcap::MAGIC {
        return Err(LogError::NotMcap {
            path: path.to_path_buf(),
        });
    }
    let options = LinearReaderOptions::default()
        .with_skip_start_magic(true)
        // A cut at a record boundary is a truncation, not an error.
        .with_skip_end_magic(true)
        .with_record_length_limit(RECORD_LENGTH_LIMIT);
    let mut reader = LinearReader::new_with_options(options);
    let mut state = State::default();
    while let Some(event) = reader.next_event() {
        match event {
            Ok(LinearReadEvent::ReadRequest(wanted)) => {
                let buffer = reader.insert(wanted.clamp(1, READ_SIZE));
                let read = loop {
                    match source.read(buffer) {
                        Ok(n) => break n,
                        Err(error) if error.kind() == std::io::ErrorKind::Interrupted => {}
                        Err(error) => return Err(io(error)),
                    }
                };
                reader.notify_read(read);
            }
            Ok(LinearReadEvent::Record { opcode, data }) => {
                match mcap::parse_record(opcode, data) {
                    Ok(record) => state.record(record),
                    Err(error) => {
                        state.inspection.read_error = Some(error.to_string());
                        break;
                    }
                }
            }
            Err(error) => {
                state.inspection.read_error = Some(error.to_string());
                break;
            }
        }
    }
    Ok(state.finish())
}

/// What has been read so far.
struct State {
    schemas: BTreeMap<u16, String>,
    channel_order: Vec<u16>,
    channels: BTreeMap<u16, ChannelSummary>,
    inspection: Inspection,
    first: u64,
    last: u64,
    in_data: bool,
}

impl Default for State {
    fn default() -> Self {
        State {
            schemas: BTreeMap::new(),
            channel_order: Vec::new(),
            channels: BTreeMap::new(),
            inspection: Inspection {
                channels: Vec::new(),
                messages: 0,
                start_time: 0.0,
                end_time: 0.0,
                metadata: BTreeMap::new(),
                attachments: Vec::new(),
                contacts: Vec::new(),
                truncated: true,
                summary: false,
                read_error: None,
            },
            first: u64::MAX,
            last: 0,
            in_data: true,
        }
    }
}

impl State {
    fn record(&mut self, record: Record<'_>) {
        let inspection = &mut self.inspection;
        match record {
            Record::Schema { header, .. } => {
                self.schemas.entry(header.id).or_insert(header.name);
            }
            Record::Channel(channel) => {
                if let std::collections::btree_map::Entry::Vacant(entry) =
                    self.channels.entry(channel.id)
                {
                    self.channel_order.push(channel.id);
                    entry.insert(ChannelSummary {
                        topic: channel.topic,
                        schema: self
                            .schemas
                            .get(&channel.schema_id)
                            .cloned()
                            .unwrap_or_default(),
                        encoding: channel.message_encoding,
                        messages: 0,
                    });
                }
            }
            Record::Message { header, data } if self.in_data => {
                inspection.messages += 1;
                self.first = self.first.min(header.log_time);
                self.last = self.last.max(header.log_time);
                if let Some(channel) = self.channels.get_mut(&header.channel_id) {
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
            Record::DataEnd(_) => self.in_data = false,
            Record::Footer(footer) => {
                inspection.truncated = false;
                inspection.summary = footer.summary_start != 0;
            }
            _ => {}
        }
    }

    fn finish(mut self) -> Inspection {
        if self.first != u64::MAX {
            self.inspection.start_time = self.first as f64 * 1e-9;
            self.inspection.end_time = self.last as f64 * 1e-9;
        }
        self.inspection.channels = self
            .channel_order
            .into_iter()
            .filter_map(|id| self.channels.remove(&id))
            .collect();
        self.inspection
    }
}
