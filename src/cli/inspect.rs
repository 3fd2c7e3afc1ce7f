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
    } else if !inspection.summary {
        writeln!(
            output,
            "status:    UNFINISHED (the recorder was stopped without finishing, e.g. killed: \
             the file ends at its last flush, with no summary)"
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
                writeln!(output, "  {key}: {}", metadata_value(key, value))?;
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

/// A metadata value as shown: the run's `threshold` (recorded as the
/// scenario field that set it, `threshold.confidence = 0.1`) by its name
/// and symbol (`confidence c = 0.1`); anything else as recorded.
fn metadata_value(key: &str, value: &str) -> String {
    if key == "threshold"
        && let Some((field, number)) = value.split_once(" = ")
    {
        let name = match field.trim_start_matches("threshold.") {
            "confidence" => "confidence c",
            "max_collision_probability" => "max collision probability Δ",
            _ => return value.to_string(),
        };
        return format!("{name} = {number}");
    }
    value.to_string()
}

#[cfg(test)]
mod tests {
    use super::metadata_value;

    // Guards the metadata lines: the threshold key is not repeated in its
    // value (it used to print `threshold = threshold.confidence = 0.1`),
    // both threshold modes are named, the number is kept digit for digit,
    // and other values (and unknown threshold forms) are shown as recorded.
    #[test]
    fn threshold_metadata_reads_cleanly() {
        assert_eq!(
            metadata_value("threshold", "threshold.confidence = 0.1"),
            "confidence c = 0.1"
        );
        assert_eq!(
            metadata_value("threshold", "threshold.max_collision_probability = 0.005"),
            "max collision probability Δ = 0.005"
        );
        assert_eq!(
            metadata_value("threshold", "something else"),
            "something else"
        );
        assert_eq!(metadata_value("seed", "7"), "7");
        assert_eq!(metadata_value("termination", "\"reached\""), "\"reached\"");
    }
}
