//! Stage one of scenario parsing: the TOML document as written, with serde
//! checking key names (`deny_unknown_fields`) and types only. Every value
//! check happens in stage two ([`super::validate`]).

use serde::Deserialize;
use serde::de::{self, Deserializer, Visitor};

/// The whole file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawScenario {
    pub description: Option<String>,
    pub dimension: i64,
    pub world_radius: f64,
    pub target: Vec<f64>,
    pub target_tolerance: Option<f64>,
    pub seed: Option<u64>,
    pub robot: RawRobot,
    #[serde(default)]
    pub obstacles: Vec<RawObstacle>,
    pub controller: RawController,
    pub sensors: Option<RawSensors>,
    pub simulation: Option<RawSimulation>,
    pub truth: Option<RawTruth>,
    pub expect: Option<RawExpect>,
}

/// `[robot]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRobot {
    pub radius: f64,
    pub mean: Vec<f64>,
    pub std: Option<RawStd>,
    pub speed_limit: f64,
    pub cov: Option<Vec<Vec<f64>>>,
}

/// One `[[obstacles]]` entry.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawObstacle {
    pub radius: f64,
    pub mean: Vec<f64>,
    pub std: Option<RawStd>,
    pub cov: Option<Vec<Vec<f64>>>,
}

/// `std = 1.5` (isotropic) or `std = [σx, σy(, σz)]` (per axis),
/// type-checked here, range- and length-checked in stage two.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum RawStd {
    Scalar(f64),
    Axes(Vec<f64>),
}

impl<'de> Deserialize<'de> for RawStd {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct StdVisitor;
        impl<'de> Visitor<'de> for StdVisitor {
            type Value = RawStd;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                // As for a plain `f64` key (the per-axis list is the other
                // accepted form, documented in scenarios/README.md).
                f.write_str("f64")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<RawStd, E> {
                Ok(RawStd::Scalar(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<RawStd, E> {
                Ok(RawStd::Scalar(v as f64))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<RawStd, E> {
                Ok(RawStd::Scalar(v))
            }
            fn visit_seq<A: de::SeqAccess<'de>>(self, mut seq: A) -> Result<RawStd, A::Error> {
                let mut values = Vec::new();
                while let Some(value) = seq.next_element::<f64>()? {
                    values.push(value);
                }
                Ok(RawStd::Axes(values))
            }
        }
        deserializer.deserialize_any(StdVisitor)
    }
}

/// `[controller]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawController {
    pub kind: Option<String>,
    pub k: RawK,
    pub max_collision_probability: Option<f64>,
    pub confidence: Option<f64>,
    pub path_risk: Option<f64>,
    pub risk_allocation: Option<String>,
    pub slow_radius: Option<f64>,
    pub admissibility: Option<String>,
    pub nf_inflation: Option<String>,
    pub covariance_model: Option<String>,
}

/// `k = 5` or `k = "auto"`, type-checked here, range-checked in stage two.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum RawK {
    Number(f64),
    Word(String),
}

impl<'de> Deserialize<'de> for RawK {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct KVisitor;
        impl Visitor<'_> for KVisitor {
            type Value = RawK;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a number or the string \"auto\"")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<RawK, E> {
                Ok(RawK::Number(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<RawK, E> {
                Ok(RawK::Number(v as f64))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<RawK, E> {
                Ok(RawK::Number(v))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<RawK, E> {
                Ok(RawK::Word(v.to_string()))
            }
        }
        deserializer.deserialize_any(KVisitor)
    }
}

/// `[sensors]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSensors {
    pub robot: Option<RawSensor>,
    pub obstacles: Option<RawSensor>,
}

/// `{ std = …, rate = … }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSensor {
    pub std: Option<RawStd>,
    pub rate: f64,
    pub range_std: Option<f64>,
    pub bearing_std: Option<f64>,
}

/// `[simulation]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSimulation {
    pub estimator: Option<String>,
    pub process_noise: Option<f64>,
    pub physics: Option<String>,
    pub time_step: Option<f64>,
    pub time_limit: Option<f64>,
}

/// `[truth]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawTruth {
    pub mode: Option<String>,
    pub robot: Option<Vec<f64>>,
    pub obstacles: Option<Vec<Vec<f64>>>,
    pub reject_start_overlap: Option<bool>,
}

/// `[expect]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawExpect {
    pub reached: Option<bool>,
    pub termination: Option<String>,
    pub max_contacts: Option<u64>,
    pub path_length: Option<Vec<f64>>,
    pub min_clearance: Option<f64>,
    pub max_collision_probability: Option<f64>,
    pub digest: Option<String>,
    pub trials: Option<RawExpectTrials>,
}

/// `[expect.trials]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawExpectTrials {
    pub trials: i64,
    pub seed: Option<u64>,
    pub controller: Option<String>,
    pub controllers: Option<Vec<String>>,
    pub failure_rate_max: Option<f64>,
    pub reached_rate_min: Option<f64>,
    pub path_length_mean: Option<Vec<f64>>,
}
