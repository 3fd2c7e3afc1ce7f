//! `[truth]`: sampled from the beliefs (default) or given per body.

use super::super::GivenTruth;
use super::super::error::ScenarioError;
use super::super::raw::RawTruth;
use super::check::Check;

/// The given true positions, or `None` for `mode = "sampled"`.
pub(super) fn truth<const N: usize>(
    check: &Check<'_>,
    raw: Option<&RawTruth>,
    obstacle_count: usize,
) -> Result<Option<GivenTruth<N>>, ScenarioError> {
    let Some(raw) = raw else {
        return Ok(None);
    };
    let mode = check.choice(
        "truth.mode",
        raw.mode.as_deref().unwrap_or("sampled"),
        &[("sampled", false), ("given", true)],
    )?;
    if !mode {
        if raw.robot.is_some() || raw.obstacles.is_some() {
            return Err(check.invalid(
                "truth.mode",
                "\"sampled\"",
                "positions under [truth] need mode = \"given\"",
            ));
        }
        return Ok(None);
    }
    let robot = match &raw.robot {
        Some(values) => check.vector::<N>("truth.robot", values)?,
        None => {
            return Err(ScenarioError::MissingKey {
                file: check.file.to_string(),
                path: "truth.robot".to_string(),
            });
        }
    };
    let given = match &raw.obstacles {
        Some(list) => list.as_slice(),
        None if obstacle_count == 0 => &[],
        None => {
            return Err(ScenarioError::MissingKey {
                file: check.file.to_string(),
                path: "truth.obstacles".to_string(),
            });
        }
    };
    if given.len() != obstacle_count {
        return Err(check.invalid(
            "truth.obstacles",
            format!("{} positions", given.len()),
            &format!("must give one position per obstacle ({obstacle_count})"),
        ));
    }
    let mut obstacles = Vec::with_capacity(given.len());
    for (index, values) in given.iter().enumerate() {
        obstacles.push(check.vector::<N>(&format!("truth.obstacles[{index}]"), values)?);
    }
    Ok(Some(GivenTruth { robot, obstacles }))
}

/// `truth.reject_start_overlap` (default false): only with sampled truth.
pub(super) fn reject_start_overlap(
    check: &Check<'_>,
    raw: Option<&RawTruth>,
) -> Result<bool, ScenarioError> {
    let Some(raw) = raw else {
        return Ok(false);
    };
    let reject = raw.reject_start_overlap.unwrap_or(false);
    if reject && raw.mode.as_deref() == Some("given") {
        return Err(check.invalid(
            "truth.reject_start_overlap",
            "true",
            "needs mode = \"sampled\" (given positions are used as they are)",
        ));
    }
    Ok(reject)
}
