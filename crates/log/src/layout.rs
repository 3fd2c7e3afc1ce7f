//! A Foxglove/Lichtblick layout for a recording: generated for the run's
//! obstacle count and world size, so that every plot series exists and
//! the 3-D panel is framed on the world.
//!
//! Panels: the 3-D panel on every scene topic (camera from the top at a
//! distance of 2.6 world radii; the planned path and the labelled latest
//! observations are scene topics too; the raw observation pose arrays are
//! listed but hidden — a pose has no body label and its arrow only points
//! along +x — coloured through the `gradient` key the pose-array layer
//! reads; the true pose as axes);
//! a plot of φ and |∇φ|; one plot per obstacle of its believed per-instant
//! collision probability against its own level (`/metrics.levels[i]`); a
//! plot of clearance, distance to target and speed; a State Transitions
//! panel of the contact phases; the log panel. Titles use
//! `foxglovePanelTitle`, the key both apps read. `docs/foxglove-layout.json`
//! is this layout for the bundled Fig. 3 scenes (three obstacles, world
//! radius 45); a test keeps it generated.

use crate::topics;
use serde_json::{Value, json};

/// Observation arrow colours (robot, obstacles).
const ROBOT_OBSERVATION: &str = "#1f77b4";
const OBSTACLE_OBSERVATION: &str = "#ff7f0e";

fn series(value: &str, label: &str) -> Value {
    json!({ "value": value, "enabled": true, "timestampMethod": "receiveTime", "label": label })
}

fn plot(title: &str, paths: Vec<Value>) -> Value {
    json!({
        "foxglovePanelTitle": title,
        "paths": paths,
        "showXAxisLabels": true,
        "showYAxisLabels": true,
        "showLegend": true,
        "legendDisplay": "floating",
        "isSynced": true,
        "xAxisVal": "timestamp"
    })
}

/// Splits `items` (panel ids) into a balanced tree of `direction` splits.
fn split(items: &[String], direction: &str) -> Value {
    match items {
        [] => Value::Null,
        [one] => Value::String(one.clone()),
        _ => {
            let middle = items.len() / 2;
            json!({
                "first": split(&items[..middle], direction),
                "second": split(&items[middle..], direction),
                "direction": direction,
                "splitPercentage": 100.0 * middle as f64 / items.len() as f64
            })
        }
    }
}

/// The layout for a run with `obstacles` obstacles in a world of
/// `world_radius`.
pub fn foxglove_layout(obstacles: usize, world_radius: f64) -> Value {
    let mut scene_topics = serde_json::Map::new();
    for topic in topics::SCENES {
        scene_topics.insert(topic.to_string(), json!({ "visible": true }));
    }
    for (topic, colour) in [
        (topics::OBSERVATIONS_ROBOT, ROBOT_OBSERVATION),
        (topics::OBSERVATIONS_OBSTACLES, OBSTACLE_OBSERVATION),
    ] {
        scene_topics.insert(
            topic.to_string(),
            json!({ "visible": false, "type": "arrow", "gradient": [colour, colour] }),
        );
    }
    scene_topics.insert(
        topics::TRUTH_ROBOT.to_string(),
        json!({ "visible": true, "type": "axis" }),
    );
    let grid = (2.0 * world_radius).ceil();
    let three_d = json!({
        "foxglovePanelTitle": "Scene (truth solid, beliefs translucent with 1-3 sigma and their boundary)",
        "cameraState": {
            "distance": 2.6 * world_radius,
            "perspective": false,
            "phi": 0,
            "thetaOffset": 0,
            "target": [0, 0, 0],
            "targetOffset": [0, 0, 0],
            "targetOrientation": [0, 0, 0, 1],
            "fovy": 45,
            "near": 0.5,
            "far": 100.0 * world_radius
        },
        "followMode": "follow-none",
        "followTf": "world",
        "scene": { "enableStats": false, "backgroundColor": "#ffffff" },
        "transforms": {},
        "topics": scene_topics,
        "layers": {
            "grid": {
                "visible": true,
                "frameLocked": true,
                "label": "Grid",
                "instanceId": "grid",
                "layerId": "foxglove.Grid",
                "size": grid,
                "divisions": 20,
                "lineWidth": 1,
                "color": "#cccccc",
                "position": [0, 0, -0.2],
                "rotation": [0, 0, 0],
                "order": 1
            }
        }
    });
    let metrics = topics::METRICS;
    let mut config = serde_json::Map::new();
    config.insert("3D!pnfscene".into(), three_d);
    config.insert(
        "Plot!pnfphi".into(),
        plot(
            "Navigation function",
            vec![
                series(&format!("{metrics}.phi"), "phi"),
                series(&format!("{metrics}.gradient_norm"), "|grad phi|"),
            ],
        ),
    );
    let mut plots = vec!["Plot!pnfphi".to_string()];
    for index in 0..obstacles {
        let id = format!("Plot!pnfprob{index}");
        config.insert(
            id.clone(),
            plot(
                &format!("Obstacle {index}: believed collision probability vs its own level"),
                vec![
                    series(
                        &format!("{metrics}.collision_probability[{index}]"),
                        &format!("p_{index}"),
                    ),
                    series(
                        &format!("{metrics}.levels[{index}]"),
                        &format!("level_{index}"),
                    ),
                ],
            ),
        );
        plots.push(id);
    }
    config.insert(
        "Plot!pnfclear".into(),
        plot(
            "True clearance, distance to target, speed",
            vec![
                series(&format!("{metrics}.clearance"), "clearance"),
                series(
                    &format!("{metrics}.distance_to_target"),
                    "distance to target",
                ),
                series(&format!("{metrics}.speed"), "speed"),
            ],
        ),
    );
    plots.push("Plot!pnfclear".to_string());
    config.insert(
        "StateTransitions!pnfcontacts".into(),
        json!({
            "foxglovePanelTitle": "Contact episodes (phase per record)",
            "paths": [{
                "value": format!("{}.phase", topics::CONTACTS),
                "timestampMethod": "receiveTime",
                "label": "contact phase"
            }],
            "isSynced": true
        }),
    );
    config.insert(
        "RosOut!pnflog".into(),
        json!({
            "foxglovePanelTitle": "Contact log",
            "searchTerms": [],
            "minLogLevel": 1,
            "topicToRender": topics::LOG
        }),
    );
    let right = json!({
        "first": split(&plots, "column"),
        "second": {
            "first": "StateTransitions!pnfcontacts",
            "second": "RosOut!pnflog",
            "direction": "column",
            "splitPercentage": 40
        },
        "direction": "column",
        "splitPercentage": 75
    });
    json!({
        "configById": config,
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": { "speed": 1 },
        "layout": {
            "first": "3D!pnfscene",
            "second": right,
            "direction": "row",
            "splitPercentage": 55
        }
    })
}

/// The scenario file a log carries as an attachment: its name and text.
/// Fails if the file cannot be read, is not a finished MCAP file, or has
/// no `.toml` attachment.
pub fn attached_scenario(path: &std::path::Path) -> Result<(String, String), crate::LogError> {
    let io = |source| crate::LogError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mcap_error = |source| crate::LogError::Mcap {
        path: path.to_path_buf(),
        source,
    };
    let bytes = std::fs::read(path).map_err(io)?;
    let summary = mcap::Summary::read(&bytes)
        .map_err(mcap_error)?
        .ok_or_else(|| crate::LogError::NoScenario {
            path: path.to_path_buf(),
            reason: "the log has no summary (an unfinished recording)".to_string(),
        })?;
    for index in &summary.attachment_indexes {
        if !index.name.ends_with(".toml") {
            continue;
        }
        let attachment = mcap::read::attachment(&bytes, index).map_err(mcap_error)?;
        let text = String::from_utf8(attachment.data.into_owned()).map_err(|_| {
            crate::LogError::NoScenario {
                path: path.to_path_buf(),
                reason: format!("attachment {} is not UTF-8", index.name),
            }
        })?;
        return Ok((index.name.clone(), text));
    }
    Err(crate::LogError::NoScenario {
        path: path.to_path_buf(),
        reason: "no .toml attachment".to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    // Guards the adaptive part: one probability plot per obstacle, each
    // plotting p_i against levels[i], every panel titled with the key the
    // apps read, and every panel id of configById placed in the layout tree.
    #[test]
    fn one_plot_per_obstacle_and_every_panel_placed() {
        for obstacles in [0usize, 1, 6] {
            let layout = foxglove_layout(obstacles, 30.0);
            let config = layout["configById"].as_object().expect("config");
            let probability_plots: Vec<_> = config
                .keys()
                .filter(|k| k.starts_with("Plot!pnfprob"))
                .collect();
            assert_eq!(probability_plots.len(), obstacles);
            for index in 0..obstacles {
                let paths = config[&format!("Plot!pnfprob{index}")]["paths"].to_string();
                assert!(paths.contains(&format!("collision_probability[{index}]")));
                assert!(paths.contains(&format!("levels[{index}]")));
            }
            for (id, panel) in config {
                assert!(panel["foxglovePanelTitle"].is_string(), "{id} untitled");
                assert!(
                    layout["layout"].to_string().contains(&format!("\"{id}\"")),
                    "{id} not placed"
                );
            }
        }
    }
}
