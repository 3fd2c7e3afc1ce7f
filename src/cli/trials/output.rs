//! Where a study's rows go as they finish, in study order: the `--csv`
//! file, the `--json` document on stdout (rows streamed inside it), the
//! `--record` re-runs and the path lengths of `--plot`. The same sink
//! serves `pnf trials` and `pnf trials merge`, so both print the same
//! top-level keys.
//!
//! **JSON.** One document (pretty-printed, 2-space indent). First the keys
//! known before any run, in alphabetical order (`controllers`,
//! `fingerprint`, `k`, `levels`, `scenario`, `seed`, `seed_hex`, `shard`,
//! `threshold`, `trials`), then `rows` — written row by row as runs
//! finish — then `complete`, `recorded`, `summary` and, with `--timings`
//! only, `timings` (`wall_seconds`): everything but `timings` is
//! deterministic. Every numeric seed has a `seed_hex` string beside it
//! (`0x` and 16 hex digits), exact in JavaScript and jq. If the study fails
//! part-way (exit 2: a run or a recorded log could not be written, …) the
//! document is still closed, so that the rows handed on so far stay
//! readable: after `rows` come `complete` (false), `error` (the message
//! and its causes as printed on stderr, joined by `: `) and `recorded`, and
//! no `summary` — a summary of
//! part of a study would read like a result.

use super::record::{record_trial, trial_log_name};
use super::{Record, TrialsArgs};
use anyhow::{Context, Result};
use pnf_sim::trials::{StudyEnd, StudyInfo, StudySink, TrialRow};
use pnf_sim::{ControllerKind, Scenario};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// `0x` and 16 hex digits.
pub(super) fn seed_hex(seed: u64) -> String {
    format!("0x{seed:016x}")
}

/// What `--record` needs to re-run a trial.
pub(super) struct Recording<'a> {
    pub scenario: &'a Scenario,
    pub args: &'a TrialsArgs,
    pub text: &'a str,
    pub interrupted: &'a AtomicBool,
}

/// The streaming outputs of one study or merge.
pub(super) struct Output<'a> {
    csv: Option<(PathBuf, BufWriter<File>)>,
    json: Option<BufWriter<std::io::StdoutLock<'static>>>,
    rows_written: u64,
    /// Whether the JSON header (up to `"rows": [`) has been written.
    begun: bool,
    recording: Option<Recording<'a>>,
    k: f64,
    /// Logs written so far (one path per recorded run).
    pub recorded: Vec<String>,
    /// Per controller, the path lengths of its runs (only for `--plot`:
    /// 8 bytes per run, the one output that keeps every run).
    pub lengths: Option<Vec<(ControllerKind, Vec<f64>)>>,
}

impl<'a> Output<'a> {
    /// Opens the CSV file (before any run, so that an unwritable path is
    /// refused at once) and, with `json`, the document on stdout.
    pub(super) fn open(
        json: bool,
        csv: Option<&Path>,
        plot: bool,
        recording: Option<Recording<'a>>,
    ) -> Result<Self> {
        let csv = match csv {
            Some(path) => {
                let file = File::create(path)
                    .with_context(|| format!("{}: cannot write", path.display()))?;
                let mut writer = BufWriter::new(file);
                writeln!(writer, "{CSV_HEADER}")
                    .with_context(|| format!("{}: cannot write", path.display()))?;
                Some((path.to_path_buf(), writer))
            }
            None => None,
        };
        Ok(Output {
            csv,
            json: json.then(|| BufWriter::new(std::io::stdout().lock())),
            rows_written: 0,
            begun: false,
            recording,
            k: f64::NAN,
            recorded: Vec::new(),
            lengths: plot.then(Vec::new),
        })
    }

    /// Ends the CSV and the JSON document (`complete`, `recorded`,
    /// `summary`, optional `timings`).
    pub(super) fn finish(
        &mut self,
        end: &StudyEnd,
        timings: Option<serde_json::Value>,
    ) -> Result<()> {
        let mut entries = vec![
            ("complete", serde_json::json!(end.complete)),
            ("recorded", serde_json::json!(self.recorded)),
            ("summary", serde_json::to_value(&end.summaries)?),
        ];
        entries.extend(timings.map(|t| ("timings", t)));
        self.close(&entries)
    }

    /// Ends the outputs of a study that failed part-way and hands `error`
    /// back for the caller to report: flushes the CSV and closes the JSON
    /// document with `complete: false`, `error` and `recorded` (module
    /// doc); a study that failed before its first line of JSON (bad
    /// options, an unreadable shard) writes none. A failure to close (stdout
    /// gone) is ignored: it would only hide `error`.
    pub(super) fn abort(&mut self, error: anyhow::Error) -> anyhow::Error {
        let message = crate::cli::error_lines(&error).join(": ");
        let _ = self.close(&[
            ("complete", serde_json::json!(false)),
            ("error", serde_json::json!(message)),
            ("recorded", serde_json::json!(self.recorded)),
        ]);
        error
    }

    /// Flushes the CSV and, if its header was written, closes the JSON
    /// document: the `rows` array, then `entries` in order.
    fn close(&mut self, entries: &[(&str, serde_json::Value)]) -> Result<()> {
        if let Some((path, writer)) = &mut self.csv {
            writer
                .flush()
                .with_context(|| format!("{}: cannot write", path.display()))?;
        }
        if let Some(out) = &mut self.json
            && self.begun
        {
            if self.rows_written == 0 {
                write!(out, "]")?;
            } else {
                write!(out, "\n  ]")?;
            }
            for (key, value) in entries {
                write_entry(out, key, value)?;
            }
            writeln!(out, "\n}}")?;
            out.flush()?;
        }
        Ok(())
    }
}

/// `,\n  "key": value` with the value pretty-printed at depth 1.
fn write_entry(out: &mut impl Write, key: &str, value: &serde_json::Value) -> Result<()> {
    let text = serde_json::to_string_pretty(value)?.replace('\n', "\n  ");
    write!(out, ",\n  {}: {text}", serde_json::to_string(key)?)?;
    Ok(())
}

/// A row as JSON: its fields (alphabetical) with `seed_hex` beside `seed`.
pub(super) fn row_json(row: &TrialRow) -> Result<serde_json::Value> {
    let mut value = serde_json::to_value(row)?;
    if let Some(object) = value.as_object_mut() {
        object.insert("seed_hex".into(), seed_hex(row.seed).into());
    }
    Ok(value)
}

impl StudySink for Output<'_> {
    type Error = anyhow::Error;

    fn begin(&mut self, info: &StudyInfo) -> Result<()> {
        self.k = info.k;
        if let Some(out) = &mut self.json {
            let mut header = serde_json::to_value(info)?;
            if let Some(object) = header.as_object_mut() {
                object.insert("seed_hex".into(), seed_hex(info.seed).into());
            }
            let text = serde_json::to_string_pretty(&header)?;
            // The header object without its closing brace, then the rows.
            let open = text
                .trim_end()
                .strip_suffix('}')
                .unwrap_or(&text)
                .trim_end();
            write!(out, "{open},\n  \"rows\": [")?;
            self.begun = true;
        }
        if let Some(lengths) = &mut self.lengths {
            *lengths = info.controllers.iter().map(|c| (*c, Vec::new())).collect();
        }
        Ok(())
    }

    fn row(&mut self, r: &TrialRow) -> Result<()> {
        if let Some((path, writer)) = &mut self.csv {
            writeln!(
                writer,
                "{},{},{},{},{},{:?},{},{:?},{},{},{:?},{:?},{:?},{}",
                r.index,
                r.seed,
                r.controller.as_str(),
                r.reached,
                r.termination.as_str(),
                r.time,
                r.steps,
                r.path_length,
                r.min_clearance.map_or(String::new(), |c| format!("{c:?}")),
                r.contacts,
                r.contact_time,
                r.max_penetration,
                r.max_collision_probability,
                r.digest
            )
            .with_context(|| format!("{}: cannot write", path.display()))?;
        }
        if let Some(out) = &mut self.json {
            let text = serde_json::to_string_pretty(&row_json(r)?)?.replace('\n', "\n    ");
            let separator = if self.rows_written == 0 { "" } else { "," };
            write!(out, "{separator}\n    {text}")?;
        }
        self.rows_written += 1;
        if let Some(lengths) = &mut self.lengths
            && let Some((_, values)) = lengths.iter_mut().find(|(c, _)| *c == r.controller)
        {
            values.push(r.path_length);
        }
        if let Some(rec) = &self.recording
            && (rec.args.record == Record::All || (rec.args.record == Record::Failures && r.failed()))
            // After Ctrl-C no new log is started (the one being written is
            // finished before this row's turn comes).
            && !rec.interrupted.load(Ordering::SeqCst)
        {
            let path = rec
                .args
                .record_dir
                .join(trial_log_name(&rec.args.scenario, r));
            record_trial(rec.scenario, &rec.args.scenario, rec.text, r, self.k, &path)?;
            self.recorded.push(path.display().to_string());
        }
        Ok(())
    }
}

/// The CSV columns, one row per run.
pub const CSV_HEADER: &str = "index,seed,controller,reached,termination,time,steps,path_length,min_clearance,contacts,contact_time,max_penetration,max_collision_probability,digest";
