//! "Nice" axis ticks: steps of 1, 2 or 5 times a power of ten.

/// Tick positions with the number of decimals their labels need.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Ticks {
    pub values: Vec<f64>,
    pub decimals: usize,
}

impl Ticks {
    /// The label of a tick value.
    pub(crate) fn format(&self, value: f64) -> String {
        let text = format!("{value:.*}", self.decimals);
        // "-0" and "-0.00" read badly.
        if text.starts_with('-') && text[1..].chars().all(|c| c == '0' || c == '.') {
            text[1..].to_owned()
        } else {
            text
        }
    }
}

/// The step `1, 2 or 5 × 10^e` that gives about `target` intervals on `span`.
pub(crate) fn nice_step(span: f64, target: usize) -> f64 {
    let raw = span / target.max(1) as f64;
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let exponent = raw.log10().floor();
    let base = 10f64.powf(exponent);
    let fraction = raw / base;
    let nice = if fraction <= 1.0 {
        1.0
    } else if fraction <= 2.0 {
        2.0
    } else if fraction <= 5.0 {
        5.0
    } else {
        10.0
    };
    nice * base
}

/// Ticks inside `[lo, hi]` at a nice step.
pub(crate) fn nice_ticks(lo: f64, hi: f64, target: usize) -> Ticks {
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    let step = nice_step(hi - lo, target);
    let decimals = if step >= 1.0 {
        0
    } else {
        (-step.log10().floor()) as usize
    };
    let mut values = Vec::new();
    if !(lo.is_finite() && hi.is_finite()) {
        return Ticks { values, decimals };
    }
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    for i in first..=last.min(first + 100) {
        values.push(i as f64 * step);
    }
    Ticks { values, decimals }
}

/// The smallest nice number `≥ value` (`1, 2, 2.5, 5 × 10^e`), for axis maxima.
pub(crate) fn nice_ceiling(value: f64) -> f64 {
    if !(value.is_finite() && value > 0.0) {
        return 1.0;
    }
    let base = 10f64.powf(value.log10().floor());
    for m in [1.0, 2.0, 2.5, 5.0, 10.0] {
        if m * base >= value * (1.0 - 1e-12) {
            return m * base;
        }
    }
    10.0 * base
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_numbers() {
        let t = nice_ticks(-45.0, 45.0, 6);
        assert_eq!(t.values, vec![-40.0, -20.0, 0.0, 20.0, 40.0]);
        assert_eq!(t.decimals, 0);
        let t = nice_ticks(0.0, 0.12, 5);
        assert_eq!(t.decimals, 2);
        assert_eq!(t.format(t.values[1]), "0.05");
        assert_eq!(t.format(-0.0001), "0.00");
    }

    #[test]
    fn ceilings() {
        assert_eq!(nice_ceiling(0.13), 0.2);
        assert_eq!(nice_ceiling(0.21), 0.25);
        assert_eq!(nice_ceiling(1.0), 1.0);
        assert_eq!(nice_ceiling(0.0), 1.0);
    }
}
