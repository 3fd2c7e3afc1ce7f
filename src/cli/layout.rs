//! `pnf layout SCENARIO|LOG -o FILE.json`: a Foxglove/Lichtblick layout for
//! that scene (`pnf_log::layout`): one probability plot per obstacle
//! against its own level, the 3-D panel framed on the world. A log is read
//! through the scenario file it carries as an attachment.

use anyhow::{Context, Result};
use pnf_sim::Scenario;
use std::path::Path;

/// Writes the layout for `input` (a scenario `.toml` or a log `.mcap`) to
/// `output`.
pub fn run(input: &Path, output: &Path) -> Result<()> {
    let scenario = if input.extension().is_some_and(|e| e == "mcap") {
        scenario_of_log(input)?
    } else {
        Scenario::from_file(input)?
    };
    let layout =
        pnf_log::layout::foxglove_layout(scenario.obstacles().len(), scenario.world_radius());
    let mut text = serde_json::to_string_pretty(&layout)?;
    text.push('\n');
    std::fs::write(output, text)
        .with_context(|| format!("{}: cannot write the layout", output.display()))?;
    Ok(())
}

/// The scenario a log was recorded from (its `.toml` attachment).
fn scenario_of_log(path: &Path) -> Result<Scenario> {
    let (name, text) = pnf_log::layout::attached_scenario(path)?;
    let label = format!("{name} (attached to {})", path.display());
    Ok(Scenario::from_toml_str(&text, &label)?)
}
