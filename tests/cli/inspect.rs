//! `pnf inspect`: the streaming reader against the whole-file reading it
//! replaced, and the text output.

use crate::harness::*;
use mcap::records::Record;
use std::collections::BTreeMap;
use std::path::Path;

/// What the whole-file reading (`pnf inspect` before it streamed: the file
/// read into memory, `mcap::read::ChunkFlattener` ignoring a missing end
/// magic, stop at the first error) counted.
#[derive(Debug, PartialEq)]
struct Counts {
    messages: u64,
    per_topic: BTreeMap<String, u64>,
    first_last: Option<(u64, u64)>,
    metadata: BTreeMap<String, BTreeMap<String, String>>,
    attachments: Vec<String>,
    contacts: usize,
    footer: bool,
}

fn whole_file_counts(bytes: &[u8]) -> Counts {
    let options = enumset::EnumSet::only(mcap::read::Options::IgnoreEndMagic);
    let records = mcap::read::ChunkFlattener::new_with_options(bytes, options).expect("MCAP");
    let mut topics = BTreeMap::new();
    let mut counts = Counts {
        messages: 0,
        per_topic: BTreeMap::new(),
        first_last: None,
        metadata: BTreeMap::new(),
        attachments: Vec::new(),
        contacts: 0,
        footer: false,
    };
    let mut in_data = true;
    for record in records {
        let Ok(record) = record else { break };
        match record {
            Record::Channel(channel) => {
                topics.entry(channel.id).or_insert(channel.topic);
            }
            Record::Message { header, .. } if in_data => {
                counts.messages += 1;
                let topic = topics[&header.channel_id].clone();
                counts.contacts += usize::from(topic == "/contacts");
                *counts.per_topic.entry(topic).or_insert(0) += 1;
                let (first, last) = counts.first_last.unwrap_or((u64::MAX, 0));
                counts.first_last = Some((first.min(header.log_time), last.max(header.log_time)));
            }
            Record::Metadata(metadata) => {
                counts.metadata.insert(metadata.name, metadata.metadata);
            }
            Record::Attachment { header, .. } => counts.attachments.push(header.name),
            Record::DataEnd(_) => in_data = false,
            Record::Footer(_) => counts.footer = true,
            _ => {}
        }
    }
    counts
}

/// The same counts from the streaming `pnf_log::inspect` of `path`.
fn streaming_counts(path: &Path) -> Counts {
    let inspection = pnf_log::inspect(path).expect("inspect");
    let seconds = |t: f64| (t * 1e9).round() as u64;
    Counts {
        messages: inspection.messages,
        per_topic: inspection
            .channels
            .iter()
            .filter(|c| c.messages > 0)
            .map(|c| (c.topic.clone(), c.messages))
            .collect(),
        first_last: (inspection.messages > 0)
            .then(|| (seconds(inspection.start_time), seconds(inspection.end_time))),
        metadata: inspection.metadata,
        attachments: inspection.attachments,
        contacts: inspection.contacts.len(),
        footer: !inspection.truncated,
    }
}

// Guards the streaming `pnf inspect` (bounded memory): on the log of a
// bundled scenario (a contact run, so /contacts is counted too) and on
// copies cut at 25 %, 50 % and 80 % of its bytes (inside chunks, as a
// truncated copy is), it counts exactly what the whole-file reading it
// replaced counted — messages overall and per topic, first and last log
// time (to the nanosecond), metadata, attachments, contact events, footer.
#[test]
fn streaming_counts_equal_the_whole_file_reading() {
    let dir = TempDir::new("inspect-stream");
    let log = dir.join("run.mcap");
    let output = pnf(&["run", &scenario("blind-spot.toml"), "--log", utf8(&log)]);
    assert!(
        output.status.code().is_some_and(|c| c <= 1),
        "{}",
        stderr(&output)
    );
    let bytes = std::fs::read(&log).expect("read log");
    let whole = whole_file_counts(&bytes);
    assert!(whole.footer && whole.messages > 1000, "{whole:?}");
    assert!(whole.contacts > 0, "the run touches an obstacle: {whole:?}");
    assert!(whole.metadata.contains_key("outcome"));
    assert_eq!(streaming_counts(&log), whole);
    for percent in [25, 50, 80] {
        let cut = &bytes[..bytes.len() * percent / 100];
        let path = dir.join(format!("cut-{percent}.mcap"));
        std::fs::write(&path, cut).expect("write cut");
        let whole = whole_file_counts(cut);
        assert!(
            !whole.footer && whole.messages > 0,
            "{percent} %: {whole:?}"
        );
        assert_eq!(streaming_counts(&path), whole, "cut at {percent} %");
    }
}

// Guards the text output's metadata lines: `key: value`, the threshold
// named once (it used to read `threshold = threshold.confidence = 0.1`),
// and a finished log's status.
#[test]
fn text_metadata_lines_read_cleanly() {
    let dir = TempDir::new("inspect-text");
    let log = dir.join("fig3a.mcap");
    let output = pnf(&["run", &scenario("paper-fig3a.toml"), "--log", utf8(&log)]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let output = pnf(&["inspect", utf8(&log)]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let text = stdout(&output);
    assert!(text.contains("status:    complete\n"), "{text}");
    assert!(
        text.contains("\n  threshold: confidence c = 0.1\n"),
        "{text}"
    );
    assert!(text.contains("\n  seed: "), "{text}");
    assert!(!text.contains("threshold."), "{text}");
    assert!(
        !text
            .lines()
            .any(|line| line.starts_with("  ") && line.contains(" = ") && !line.contains(": ")),
        "no `key = value` metadata line left: {text}"
    );
}
