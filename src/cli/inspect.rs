//! `pnf inspect FILE.mcap [--json]`: what is inside a log, without a viewer.

use anyhow::Result;
use pnf_log::{Inspection, inspect};
use std::io::Write;
use std::path::Path;

/// Prints the inspection of `path` to `output`, as text or JSON.
pub fn run(path: &Path, json: bool, mut output: impl Write) -> Result<()> {
    let inspection = inspect(path)?;
    if json {
        serde_json::to_writer_pretty(&mut output, &inspection)?;
        writeln!(output)?;
    } else {
        write_text(path, &inspection, &mut output)?;
    }
    Ok(())
}

fn write_text(path: &Path, inspection: &Inspection, output: &mut impl Write) -> Result<()> {
    writeln!(output, "file:      {}", path.display())?;
    if inspection.truncated {
        let why = inspection.read_error.as_deref().unwrap_or("no footer");
        writeln!(
            output,
            "status:    TRUNCATED ({why}); showing what could be read"
        )?;
    } else if inspection.has_outcome() {
        writeln!(output, "status:    complete")?;
    } else {
        writeln!(
            output,
            "status:    complete file, but the run wrote no outcome"
        )?;
    }
    writeln!(
        output,
        "time:      {:.3} s .. {:.3} s (duration {:.3} s, simulation time)",
        inspection.start_time,
        inspection.end_time,
        inspection.duration()
    )?;
    writeln!(output, "messages:  {}", inspection.messages)?;
    writeln!(output, "channels:")?;
    for channel in &inspection.channels {
        writeln!(
            output,
            "  {:<26} {:<26} {:<9} {:>8}",
            channel.topic, channel.schema, channel.encoding, channel.messages
        )?;
    }
    for (name, record) in &inspection.metadata {
        writeln!(output, "metadata {name}:")?;
        for (key, value) in record {
            if key != "json" {
                writeln!(output, "  {key} = {value}")?;
            }
        }
    }
    if !inspection.attachments.is_empty() {
        writeln!(output, "attachments: {}", inspection.attachments.join(", "))?;
    }
    writeln!(output, "contact events: {}", inspection.contacts.len())?;
    for event in &inspection.contacts {
        writeln!(output, "  {event}")?;
    }
    Ok(())
}
