//! `[robot]`, `target` and `[[obstacles]]`: radii, deviations, covariances
//! and positions.

use nalgebra::{SMatrix, SVector};

use super::super::error::ScenarioError;
use super::super::raw::{RawObstacle, RawRobot, RawStd};
use super::super::{ObstacleSpec, RobotSpec};
use super::check::{Check, format_vector};

/// A body's belief shape: the isotropic (or envelope) STD and, for an
/// anisotropic belief, its full covariance.
pub(super) type Shape<const N: usize> = (f64, Option<SMatrix<f64, N, N>>);

/// A body's validated spec, belief mean and full covariance.
pub(super) type Body<S, const N: usize> = (S, SVector<f64, N>, Option<SMatrix<f64, N, N>>);

/// The robot's spec, start-belief mean and covariance.
pub(super) fn robot<const N: usize>(
    check: &Check<'_>,
    raw: &RawRobot,
) -> Result<Body<RobotSpec, N>, ScenarioError> {
    let radius = check.positive("robot.radius", raw.radius)?;
    let mean = check.vector::<N>("robot.mean", &raw.mean)?;
    let (std, covariance) = shape::<N>(check, "robot", raw.std.as_ref(), raw.cov.as_deref())?;
    let spec = RobotSpec {
        radius,
        std,
        speed_limit: check.positive("robot.speed_limit", raw.speed_limit)?,
    };
    Ok((spec, mean, covariance))
}

/// Every obstacle's spec, belief mean and covariance, in file order.
#[allow(clippy::type_complexity)]
pub(super) fn obstacles<const N: usize>(
    check: &Check<'_>,
    raw: &[RawObstacle],
) -> Result<
    (
        Vec<ObstacleSpec>,
        Vec<SVector<f64, N>>,
        Vec<Option<SMatrix<f64, N, N>>>,
    ),
    ScenarioError,
> {
    let mut specs = Vec::with_capacity(raw.len());
    let mut means = Vec::with_capacity(raw.len());
    let mut covariances = Vec::with_capacity(raw.len());
    for (index, obstacle) in raw.iter().enumerate() {
        let path = format!("obstacles[{index}]");
        let radius = check.positive(&format!("{path}.radius"), obstacle.radius)?;
        means.push(check.vector::<N>(&format!("{path}.mean"), &obstacle.mean)?);
        let (std, covariance) =
            shape::<N>(check, &path, obstacle.std.as_ref(), obstacle.cov.as_deref())?;
        specs.push(ObstacleSpec { radius, std });
        covariances.push(covariance);
    }
    Ok((specs, means, covariances))
}

/// `std` (a number, or one per axis) or `cov` (an `N × N` symmetric
/// positive semi-definite matrix), exactly one of them. A per-axis `std`
/// with equal entries is the isotropic belief of that STD; otherwise the
/// belief is anisotropic and the returned STD is its envelope
/// `√λ_max(Σ)`.
pub(super) fn shape<const N: usize>(
    check: &Check<'_>,
    path: &str,
    std: Option<&RawStd>,
    cov: Option<&[Vec<f64>]>,
) -> Result<Shape<N>, ScenarioError> {
    match (std, cov) {
        (Some(_), Some(cov)) => Err(check.invalid(
            &format!("{path}.cov"),
            format_matrix(cov),
            "give either std or cov, not both",
        )),
        (None, None) => Err(ScenarioError::MissingKey {
            file: check.file.to_string(),
            path: format!("{path}.std"),
        }),
        (Some(std), None) => axes::<N>(check, &format!("{path}.std"), std),
        (None, Some(cov)) => covariance::<N>(check, &format!("{path}.cov"), cov),
    }
}

/// A scalar or per-axis STD at `path`.
pub(super) fn axes<const N: usize>(
    check: &Check<'_>,
    path: &str,
    std: &RawStd,
) -> Result<Shape<N>, ScenarioError> {
    match std {
        RawStd::Scalar(value) => Ok((check.non_negative(path, *value)?, None)),
        RawStd::Axes(values) => {
            let vector = check.vector::<N>(path, values)?;
            for (index, value) in vector.iter().enumerate() {
                check.non_negative(&format!("{path}[{index}]"), *value)?;
            }
            let first = vector[0];
            if vector.iter().all(|v| v.to_bits() == first.to_bits()) {
                return Ok((first, None));
            }
            let matrix = SMatrix::<f64, N, N>::from_diagonal(&vector.component_mul(&vector));
            Ok((vector.max(), Some(matrix)))
        }
    }
}

/// An `N × N` covariance at `path`: rows of `N` finite numbers, symmetric
/// within `1e-12·max|Σ_ij|`, eigenvalues `>= −1e-12·λ_max`.
fn covariance<const N: usize>(
    check: &Check<'_>,
    path: &str,
    rows: &[Vec<f64>],
) -> Result<Shape<N>, ScenarioError> {
    if rows.len() != N {
        return Err(ScenarioError::VectorLength {
            file: check.file.to_string(),
            path: path.to_string(),
            expected: N,
            found: rows.len(),
            value: format_matrix(rows),
        });
    }
    let mut matrix = SMatrix::<f64, N, N>::zeros();
    for (row, values) in rows.iter().enumerate() {
        let vector = check.vector::<N>(&format!("{path}[{row}]"), values)?;
        matrix.set_row(row, &vector.transpose());
    }
    let scale = matrix.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    for row in 0..N {
        for column in row + 1..N {
            let (upper, lower) = (matrix[(row, column)], matrix[(column, row)]);
            if (upper - lower).abs() > 1e-12 * scale {
                return Err(check.invalid(
                    &format!("{path}[{column}][{row}]"),
                    lower,
                    &format!(
                        "the covariance must be symmetric, but {path}[{row}][{column}] = {upper}"
                    ),
                ));
            }
        }
    }
    let matrix = (matrix + matrix.transpose()) * 0.5;
    let eigenvalues =
        nalgebra::DMatrix::from_column_slice(N, N, matrix.as_slice()).symmetric_eigenvalues();
    let largest = eigenvalues.max();
    let smallest = eigenvalues.min();
    if smallest < -1e-12 * largest.max(0.0) || largest < 0.0 {
        return Err(check.invalid(
            path,
            format_matrix(rows),
            &format!(
                "the covariance must be positive semi-definite, but it has the eigenvalue {smallest}"
            ),
        ));
    }
    Ok((largest.max(0.0).sqrt(), Some(matrix)))
}

/// A matrix as written: `[[1, 0], [0, 4]]`.
pub(super) fn format_matrix(rows: &[Vec<f64>]) -> String {
    let parts: Vec<String> = rows.iter().map(|r| format_vector(r)).collect();
    format!("[{}]", parts.join(", "))
}
