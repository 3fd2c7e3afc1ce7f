//! Globally adaptive Gauss–Kronrod quadrature of one smooth integrand (the
//! piece masses of [`super::pieces`]): `G3/K7` or `G7/K15`, error estimate
//! `|K − G|` plus the errors the samples report (inner integrals), bisecting
//! the worst panel until the total is at most `max(floor, relative·|I|)`.

/// Kronrod (7) abscissae, non-negative half.
#[allow(clippy::excessive_precision)]
const X7: [f64; 4] = [
    0.960491268708020283423507092629080,
    0.774596669241483377035853079956480,
    0.434243749346802558002071502844628,
    0.0,
];
/// Kronrod (7) weights.
#[allow(clippy::excessive_precision)]
const W7: [f64; 4] = [
    0.104656226026467265193823857192073,
    0.268488089868333440728569280666710,
    0.401397414775962222905051818618432,
    0.450916538658474142345110087045571,
];
/// Gauss (3) weights at `X7[1]` and `X7[3]`.
const G3: [f64; 2] = [5.0 / 9.0, 8.0 / 9.0];

// The 15-point rule is the one of the adaptive integrator (one table).
use super::quadrature::{WG as G7, WGK as W15, XGK as X15};

/// The rule pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Rule {
    /// Gauss 3 / Kronrod 7.
    Seven,
    /// Gauss 7 / Kronrod 15.
    Fifteen,
}

/// When to stop.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Goal {
    /// Relative tolerance on `|I|`.
    pub relative: f64,
    /// Absolute tolerance that is always enough.
    pub floor: f64,
    /// Panel budget.
    pub max_panels: usize,
    /// Panels narrower than this use [`Rule::Seven`] whatever the rule.
    pub narrow: f64,
}

/// Integral, error estimate and whether the goal was met.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Value {
    /// The integral.
    pub value: f64,
    /// Its estimated absolute error.
    pub error: f64,
    /// Whether the goal was met.
    pub converged: bool,
}

#[derive(Clone, Copy)]
struct Panel {
    a: f64,
    b: f64,
    value: f64,
    error: f64,
}

fn panel(f: &mut impl FnMut(f64) -> (f64, f64), a: f64, b: f64, rule: Rule, narrow: f64) -> Panel {
    let rule = if b - a < narrow { Rule::Seven } else { rule };
    let centre = 0.5 * (a + b);
    let half = 0.5 * (b - a);
    let (x, wk, wg): (&[f64], &[f64], &[f64]) = match rule {
        Rule::Seven => (&X7, &W7, &G3),
        Rule::Fifteen => (&X15, &W15, &G7),
    };
    let last = x.len() - 1;
    let mut kronrod = 0.0;
    let mut gauss = 0.0;
    let mut inner = 0.0;
    for i in 0..=last {
        let mut add = |value: f64, error: f64| {
            kronrod += wk[i] * value;
            inner += wk[i] * error;
            if i % 2 == 1 {
                gauss += wg[i / 2] * value;
            }
        };
        if i == last {
            let (v, e) = f(centre);
            add(v, e);
        } else {
            let (v, e) = f(centre - half * x[i]);
            add(v, e);
            let (v, e) = f(centre + half * x[i]);
            add(v, e);
        }
    }
    Panel {
        a,
        b,
        value: half * kronrod,
        error: half * ((kronrod - gauss).abs() + inner),
    }
}

/// `∫ f` over `[cuts[0], cuts[last]]`, starting from the panels between
/// consecutive `cuts` (sorted). `f(x)` returns the integrand and its own
/// absolute error.
pub(crate) fn integrate(
    f: &mut impl FnMut(f64) -> (f64, f64),
    cuts: &[f64],
    rule: Rule,
    goal: Goal,
) -> Value {
    let mut panels: Vec<Panel> = cuts
        .windows(2)
        .filter(|w| w[1] > w[0])
        .map(|w| panel(f, w[0], w[1], rule, goal.narrow))
        .collect();
    loop {
        let value: f64 = panels.iter().map(|p| p.value).sum();
        let error: f64 = panels.iter().map(|p| p.error).sum();
        if error <= goal.floor.max(goal.relative * value.abs()) {
            return Value {
                value,
                error,
                converged: true,
            };
        }
        let worst = panels
            .iter()
            .enumerate()
            .max_by(|x, y| x.1.error.total_cmp(&y.1.error))
            .map(|(i, _)| i);
        let Some(worst) = worst else {
            return Value {
                value,
                error,
                converged: true,
            };
        };
        let p = panels[worst];
        let mid = 0.5 * (p.a + p.b);
        if panels.len() >= goal.max_panels || !(mid > p.a && mid < p.b) {
            return Value {
                value,
                error,
                converged: false,
            };
        }
        panels[worst] = panel(f, p.a, mid, rule, goal.narrow);
        panels.push(panel(f, mid, p.b, rule, goal.narrow));
    }
}

/// Sorted cuts of `[lo, hi]` at `breaks` (those strictly inside), each piece
/// split into equal parts no wider than `max_width`.
pub(crate) fn cuts(lo: f64, hi: f64, breaks: &[f64], max_width: f64) -> Vec<f64> {
    let mut fixed = vec![lo];
    let mut inner: Vec<f64> = breaks
        .iter()
        .copied()
        .filter(|&x| x > lo && x < hi)
        .collect();
    inner.sort_by(f64::total_cmp);
    fixed.extend(inner);
    fixed.push(hi);
    let mut out = Vec::with_capacity(fixed.len() + 4);
    for w in fixed.windows(2) {
        let (a, b) = (w[0], w[1]);
        let pieces = ((b - a) / max_width).ceil().clamp(1.0, 64.0) as usize;
        for k in 0..pieces {
            out.push(a + (b - a) * k as f64 / pieces as f64);
        }
    }
    out.push(hi);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_integral() {
        // The estimate is the lower-order rule's error, so the 15-point
        // value is far better than asked; the 3/7 pair needs a looser ask.
        for (rule, relative, expect) in [(Rule::Seven, 1e-9, 1e-11), (Rule::Fifteen, 1e-13, 1e-13)]
        {
            let goal = Goal {
                relative,
                floor: 0.0,
                max_panels: 400,
                narrow: 0.0,
            };
            let v = integrate(
                &mut |x: f64| ((-0.5 * x * x).exp(), 0.0),
                &cuts(-10.0, 10.0, &[], 4.0),
                rule,
                goal,
            );
            let exact = (2.0 * std::f64::consts::PI).sqrt() * libm::erf(10.0 / 2f64.sqrt());
            assert!(v.converged, "{rule:?}");
            assert!(
                v.error <= relative * exact,
                "{rule:?}: estimate {}",
                v.error
            );
            assert!(
                (v.value - exact).abs() < expect,
                "{rule:?}: {}",
                v.value - exact
            );
        }
    }
}
