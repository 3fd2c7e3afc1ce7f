//! Value checks shared by every section: each names the file, the field
//! path and the value in its error.

use nalgebra::SVector;

use super::super::error::ScenarioError;

/// Largest magnitude of any number in a scenario: rapier computes in `f32`,
/// whose resolution at 1e6 is already 0.06.
pub(crate) const MAX_MAGNITUDE: f64 = 1.0e6;

/// Render a vector as written: `[1, 2.5]`.
pub(crate) fn format_vector(values: &[f64]) -> String {
    let parts: Vec<String> = values.iter().map(|v| v.to_string()).collect();
    format!("[{}]", parts.join(", "))
}

/// Value checks that name the file in their errors.
pub(super) struct Check<'a> {
    pub(super) file: &'a str,
}

impl Check<'_> {
    pub(super) fn finite(&self, path: &str, value: f64) -> Result<f64, ScenarioError> {
        if !value.is_finite() {
            return Err(ScenarioError::NonFinite {
                file: self.file.to_string(),
                path: path.to_string(),
                value,
            });
        }
        if value.abs() > MAX_MAGNITUDE {
            return Err(self.invalid(
                path,
                value,
                "must have magnitude at most 1000000 (the physics engine computes in f32)",
            ));
        }
        Ok(value)
    }

    pub(super) fn positive(&self, path: &str, value: f64) -> Result<f64, ScenarioError> {
        let value = self.finite(path, value)?;
        if value > 0.0 {
            Ok(value)
        } else {
            Err(ScenarioError::NotPositive {
                file: self.file.to_string(),
                path: path.to_string(),
                value,
            })
        }
    }

    pub(super) fn non_negative(&self, path: &str, value: f64) -> Result<f64, ScenarioError> {
        let value = self.finite(path, value)?;
        if value >= 0.0 {
            Ok(value)
        } else {
            Err(ScenarioError::Negative {
                file: self.file.to_string(),
                path: path.to_string(),
                value,
            })
        }
    }

    pub(super) fn open_unit(&self, path: &str, value: f64) -> Result<f64, ScenarioError> {
        let value = self.finite(path, value)?;
        if value > 0.0 && value < 1.0 {
            Ok(value)
        } else {
            Err(ScenarioError::OutsideUnitInterval {
                file: self.file.to_string(),
                path: path.to_string(),
                value,
            })
        }
    }

    /// A position with exactly `N` finite components.
    pub(super) fn vector<const N: usize>(
        &self,
        path: &str,
        values: &[f64],
    ) -> Result<SVector<f64, N>, ScenarioError> {
        if values.len() != N {
            return Err(ScenarioError::VectorLength {
                file: self.file.to_string(),
                path: path.to_string(),
                expected: N,
                found: values.len(),
                value: format_vector(values),
            });
        }
        for (index, &value) in values.iter().enumerate() {
            self.finite(&format!("{path}[{index}]"), value)?;
        }
        Ok(SVector::<f64, N>::from_column_slice(values))
    }

    pub(super) fn choice<T: Copy>(
        &self,
        path: &str,
        word: &str,
        options: &[(&str, T)],
    ) -> Result<T, ScenarioError> {
        options
            .iter()
            .find(|(name, _)| *name == word)
            .map(|(_, value)| *value)
            .ok_or_else(|| {
                let expected: Vec<String> = options
                    .iter()
                    .map(|(name, _)| format!("\"{name}\""))
                    .collect();
                ScenarioError::InvalidChoice {
                    file: self.file.to_string(),
                    path: path.to_string(),
                    value: word.to_string(),
                    expected: expected.join(", "),
                }
            })
    }

    pub(super) fn invalid(&self, path: &str, value: impl ToString, message: &str) -> ScenarioError {
        ScenarioError::Invalid {
            file: self.file.to_string(),
            path: path.to_string(),
            value: value.to_string(),
            message: message.to_string(),
        }
    }

    /// A ball of `radius` centred at `position` must lie strictly inside the
    /// world ball.
    pub(super) fn inside_world(
        &self,
        path: &str,
        position: &[f64],
        radius: f64,
        world_radius: f64,
    ) -> Result<(), ScenarioError> {
        let distance = norm(position);
        if distance + radius < world_radius {
            Ok(())
        } else {
            Err(ScenarioError::OutsideWorld {
                file: self.file.to_string(),
                path: path.to_string(),
                value: format_vector(position),
                radius,
                world_radius,
                distance,
            })
        }
    }
}

pub(super) fn norm(values: &[f64]) -> f64 {
    values.iter().map(|v| v * v).sum::<f64>().sqrt()
}

pub(super) fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}
