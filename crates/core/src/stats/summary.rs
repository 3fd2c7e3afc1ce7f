//! Sample summaries of trial outcomes such as path lengths: [`Summary`]
//! (count, mean, sample standard deviation, min, max) and its parts.
//!
//! The rule: the mean by Neumaier's compensated sum; the standard deviation
//! two-pass with the rounding-error correction of the mean,
//! `√((Σ (x − x̄)² − (Σ (x − x̄))²/n)/(n − 1))` (clamped at 0); min and max
//! propagate NaN.

/// Mean, sample standard deviation, minimum and maximum of a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// Number of values, `≥ 1`.
    pub count: usize,
    /// Arithmetic mean.
    pub mean: f64,
    /// Sample standard deviation (divisor `n − 1`); `None` for one value.
    pub std: Option<f64>,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

impl Summary {
    /// Summarises `values`; `None` if it is empty. Non-finite values
    /// propagate: a NaN anywhere makes every statistic NaN, an infinity
    /// makes the mean infinite and the deviation NaN.
    ///
    /// ```
    /// use pnf_core::stats::Summary;
    /// let s = Summary::of(&[1.0, 2.0, 3.0, 4.0]).unwrap();
    /// assert_eq!((s.count, s.mean, s.min, s.max), (4, 2.5, 1.0, 4.0));
    /// assert!((s.std.unwrap() - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
    /// assert!(Summary::of(&[]).is_none());
    /// ```
    pub fn of(values: &[f64]) -> Option<Summary> {
        Some(Summary {
            count: values.len(),
            mean: mean(values)?,
            std: sample_std(values),
            min: minimum(values)?,
            max: maximum(values)?,
        })
    }
}

/// The arithmetic mean (compensated summation); `None` if empty.
pub fn mean(values: &[f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    Some(compensated_sum(values.iter().copied()) / values.len() as f64)
}

/// The sample standard deviation `√(Σ (x − x̄)² / (n − 1))`, two-pass with
/// the rounding-error correction of the mean; `None` for fewer than two
/// values.
pub fn sample_std(values: &[f64]) -> Option<f64> {
    if values.len() < 2 {
        return None;
    }
    let m = mean(values)?;
    let n = values.len() as f64;
    let squares = compensated_sum(values.iter().map(|x| (x - m) * (x - m)));
    let residual = compensated_sum(values.iter().map(|x| x - m));
    let variance = (squares - residual * residual / n) / (n - 1.0);
    // Clamp rounding below zero; NaN stays NaN.
    Some(if variance < 0.0 { 0.0 } else { variance }.sqrt())
}

/// The smallest value (NaN if any value is NaN); `None` if empty.
pub fn minimum(values: &[f64]) -> Option<f64> {
    extreme(values, |x, best| x < best)
}

/// The largest value (NaN if any value is NaN); `None` if empty.
pub fn maximum(values: &[f64]) -> Option<f64> {
    extreme(values, |x, best| x > best)
}

/// Neumaier's compensated sum.
fn compensated_sum(values: impl Iterator<Item = f64>) -> f64 {
    let mut sum = 0.0f64;
    let mut compensation = 0.0f64;
    for v in values {
        let t = sum + v;
        if sum.abs() >= v.abs() {
            compensation += (sum - t) + v;
        } else {
            compensation += (v - t) + sum;
        }
        sum = t;
    }
    sum + compensation
}

/// The value preferred by `better`, NaN-propagating; `None` if empty.
fn extreme(values: &[f64], better: impl Fn(f64, f64) -> bool) -> Option<f64> {
    let mut iter = values.iter().copied();
    let mut best = iter.next()?;
    for x in iter {
        if x.is_nan() || (!best.is_nan() && better(x, best)) {
            best = x;
        }
    }
    Some(best)
}
