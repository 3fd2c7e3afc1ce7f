//! `pnf trials merge FILES…` in bounded memory: each shard file is read
//! twice, first for its parameters (rows skipped, not kept), then, on one
//! thread per file, for its rows, which reach the k-way merge of
//! [`pnf_sim::trials::merge_streams`] through a bounded channel. Memory:
//! a few rows per file, whatever the study's size.

use anyhow::{Context, Result, anyhow};
use pnf_sim::ControllerKind;
use pnf_sim::trials::{
    ControllerLevel, MergeSource, Shard, StudyEnd, StudyInfo, StudySink, TrialRow,
};
use serde::Deserialize;
use serde::de::{DeserializeSeed, Error as _, IgnoredAny, MapAccess, SeqAccess, Visitor};
use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};

/// Rows in flight per shard file.
const ROWS_PER_FILE: usize = 64;

/// A shard file's parameters; its rows are skipped while reading it.
#[derive(Deserialize)]
struct Header {
    scenario: String,
    fingerprint: String,
    seed: u64,
    trials: u64,
    controllers: Vec<ControllerKind>,
    shard: Option<Shard>,
    k: f64,
    #[serde(default)]
    threshold: String,
    #[serde(default)]
    levels: Vec<ControllerLevel>,
    complete: bool,
    #[serde(default)]
    recorded: Vec<String>,
    // Not kept: only checked to be an array of anything.
    #[allow(dead_code)]
    rows: IgnoredAny,
}

fn open(path: &Path) -> Result<BufReader<File>> {
    let file = File::open(path).with_context(|| format!("{}: cannot read", path.display()))?;
    Ok(BufReader::with_capacity(1 << 16, file))
}

fn not_trials(path: &Path) -> String {
    format!("{}: not the --json output of pnf trials", path.display())
}

/// Reads the parameters of every shard file.
fn headers(files: &[PathBuf]) -> Result<Vec<Header>> {
    files
        .iter()
        .map(|path| {
            let mut reader = serde_json::Deserializer::from_reader(open(path)?);
            Header::deserialize(&mut reader).with_context(|| not_trials(path))
        })
        .collect()
}

/// Sends the rows of one document's `rows` array, ignoring other keys.
struct RowsOf<'a>(&'a SyncSender<Result<TrialRow, String>>);

impl<'de> DeserializeSeed<'de> for RowsOf<'_> {
    type Value = ();
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_map(self)
    }
}

impl<'de> Visitor<'de> for RowsOf<'_> {
    type Value = ();
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a study object")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        while let Some(key) = map.next_key::<String>()? {
            if key == "rows" {
                map.next_value_seed(RowSeq(self.0))?;
            } else {
                map.next_value::<IgnoredAny>()?;
            }
        }
        Ok(())
    }
}

struct RowSeq<'a>(&'a SyncSender<Result<TrialRow, String>>);

impl<'de> DeserializeSeed<'de> for RowSeq<'_> {
    type Value = ();
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_seq(self)
    }
}

impl<'de> Visitor<'de> for RowSeq<'_> {
    type Value = ();
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("an array of rows")
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        while let Some(row) = seq.next_element::<TrialRow>()? {
            if self.0.send(Ok(row)).is_err() {
                return Err(A::Error::custom("the merge stopped reading"));
            }
        }
        Ok(())
    }
}

/// Streams the rows of `path` into `tx` (an error as the last message).
fn send_rows(path: &Path, tx: SyncSender<Result<TrialRow, String>>) {
    let result = open(path).map_err(|e| format!("{e:#}")).and_then(|reader| {
        let mut de = serde_json::Deserializer::from_reader(reader);
        RowsOf(&tx)
            .deserialize(&mut de)
            .map_err(|e| format!("{}: {e}", not_trials(path)))
    });
    if let Err(message) = result
        && !message.contains("the merge stopped reading")
    {
        let _ = tx.send(Err(message));
    }
}

/// Merges `files` into `sink`; returns how the merge ended and the shards'
/// `recorded` logs (in shard order).
pub(super) fn merge_files<S>(files: &[PathBuf], sink: &mut S) -> Result<(StudyEnd, Vec<String>)>
where
    S: StudySink<Error = anyhow::Error>,
{
    let headers = headers(files)?;
    let mut recorded: Vec<(u64, usize, Vec<String>)> = Vec::new();
    let mut infos = Vec::with_capacity(headers.len());
    for (position, h) in headers.into_iter().enumerate() {
        recorded.push((h.shard.map_or(0, |s| s.index), position, h.recorded));
        infos.push((
            StudyInfo {
                scenario: h.scenario,
                fingerprint: h.fingerprint,
                seed: h.seed,
                trials: h.trials,
                controllers: h.controllers,
                shard: h.shard,
                k: h.k,
                threshold: h.threshold,
                levels: h.levels,
            },
            h.complete,
        ));
    }
    recorded.sort_by_key(|(shard, position, _)| (*shard, *position));
    let recorded = recorded.into_iter().flat_map(|(_, _, r)| r).collect();
    let end = std::thread::scope(|scope| -> Result<StudyEnd> {
        let mut sources = Vec::with_capacity(files.len());
        for ((info, complete), path) in infos.into_iter().zip(files) {
            let (tx, rx): (_, Receiver<Result<TrialRow, String>>) = sync_channel(ROWS_PER_FILE);
            std::thread::Builder::new()
                .name("pnf-merge-read".to_string())
                .spawn_scoped(scope, move || send_rows(path, tx))
                .context("merge: cannot start a reader thread")?;
            sources.push(MergeSource {
                info,
                complete,
                rows: rx.into_iter().map(|r| r.map_err(|e| anyhow!(e))),
            });
        }
        // Dropping the receivers (on return) stops the readers.
        pnf_sim::trials::merge_streams(sources, sink)
    })?;
    Ok((end, recorded))
}
