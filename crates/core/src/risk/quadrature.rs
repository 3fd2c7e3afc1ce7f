//! Globally adaptive Gauss–Kronrod (7, 15) quadrature of a pair of
//! integrands `(f_in, f_out)` whose sum is known in closed form, over panels
//! whose ends may carry square-root singularities.
//!
//! * A panel `[a, b]` is mapped from `t ∈ [0, 1]` by `x = a + h t²` (singular
//!   left end), `x = b − h (1−t)²` (right end), `x = a + h(3t² − 2t³)`
//!   (both) or `x = a + h t`: a term `√(x − a)·analytic` becomes analytic in
//!   `t`, so the rule converges geometrically on panels whose only
//!   non-smoothness is at their ends.
//! * The error estimate of a panel is `|K15 − G7|` of the smaller of the two
//!   integrands (in exact arithmetic both differences are equal, since
//!   `f_in + f_out` is integrated exactly; the smaller one carries less
//!   rounding), plus the errors reported by the samples themselves (inner
//!   integrals). It is the error of the 7-point rule, which on analytic
//!   panels exceeds the 15-point error by orders of magnitude.
//! * The panel with the largest estimate is bisected until the sum of the
//!   estimates is at most `max(floor, relative · min(I_in, I_out))` of the
//!   current totals, or the panel budget is spent.
//! * Each panel carries a context (the primitives its rays can hit),
//!   narrowed on bisection; a panel whose context proves the integrand
//!   constant is integrated exactly without samples.

use super::RiskError;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Kronrod abscissae on `[−1, 1]` (non-negative half, QUADPACK `qk15`).
#[allow(clippy::excessive_precision)]
pub(crate) const XGK: [f64; 8] = [
    0.991455371120812639206854697526329,
    0.949107912342758524526189684047851,
    0.864864423359769072789712788640926,
    0.741531185599394439863864773280788,
    0.586087235467691130294144845693013,
    0.405845151377397166906606412076961,
    0.207784955007898467600689403773245,
    0.000000000000000000000000000000000,
];
/// Kronrod weights.
#[allow(clippy::excessive_precision)]
pub(crate) const WGK: [f64; 8] = [
    0.022935322010529224963732008058970,
    0.063092092629978553290700663189204,
    0.104790010322250183839876322541518,
    0.140653259715525918745189590510238,
    0.169004726639267902826583426598550,
    0.190350578064785409913256402421014,
    0.204432940075298892414161999234649,
    0.209482141084727828012999174891714,
];
/// Gauss weights of the embedded 7-point rule (at `XGK[1], XGK[3], …`).
#[allow(clippy::excessive_precision)]
pub(crate) const WG: [f64; 4] = [
    0.129484966168869693270611432679082,
    0.279705391489276667901467771423780,
    0.381830050505118944950369775488975,
    0.417959183673469387755102040816327,
];

/// One sample: the two integrands and the error already in them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Sample {
    /// `f_in(x)`.
    pub inside: f64,
    /// `f_out(x)`.
    pub outside: f64,
    /// Absolute error of the two values (e.g. of an inner integral).
    pub error: f64,
}

/// What the driver integrates.
pub(crate) trait Integrand {
    /// Per-panel context (e.g. the candidate primitives).
    type Context;
    /// The context of the sub-panel `[a, b]` of a panel with `parent`.
    fn restrict(&self, parent: &Self::Context, a: f64, b: f64) -> Self::Context;
    /// The exact integrals over `[a, b]` when `context` shows the integrand
    /// is trivial there, else `None`.
    fn exact(&self, context: &Self::Context, a: f64, b: f64) -> Option<(f64, f64)>;
    /// The integrands at `x`.
    fn sample(&mut self, x: f64, context: &Self::Context) -> Result<Sample, RiskError>;
    /// Whether the work budget is spent (no more bisections).
    fn exhausted(&self) -> bool {
        false
    }
}

/// A panel to start from.
pub(crate) struct StartPanel<C> {
    /// Left end.
    pub a: f64,
    /// Right end.
    pub b: f64,
    /// Square-root singularity possible at `a`.
    pub singular_a: bool,
    /// Square-root singularity possible at `b`.
    pub singular_b: bool,
    /// Context.
    pub context: C,
}

/// When to stop.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Target {
    /// Relative tolerance on `min(I_in, I_out)`.
    pub relative: f64,
    /// Absolute tolerance that is always enough.
    pub floor: f64,
    /// Panel budget.
    pub max_panels: usize,
}

/// The integrals and their error estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Estimate {
    /// `∫ f_in`.
    pub inside: f64,
    /// `∫ f_out`.
    pub outside: f64,
    /// Sum of the panel error estimates.
    pub error: f64,
    /// Whether the target was met.
    pub converged: bool,
    /// Panels used.
    pub panels: usize,
}

struct Panel<C> {
    a: f64,
    b: f64,
    singular_a: bool,
    singular_b: bool,
    context: C,
    inside: f64,
    outside: f64,
    error: f64,
}

impl<C> PartialEq for Panel<C> {
    fn eq(&self, other: &Self) -> bool {
        self.error.total_cmp(&other.error) == Ordering::Equal
    }
}
impl<C> Eq for Panel<C> {}
impl<C> PartialOrd for Panel<C> {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl<C> Ord for Panel<C> {
    fn cmp(&self, other: &Self) -> Ordering {
        self.error.total_cmp(&other.error)
    }
}

/// `(x(t), dx/dt)` for the panel map.
#[inline]
fn map(a: f64, b: f64, singular_a: bool, singular_b: bool, t: f64) -> (f64, f64) {
    let h = b - a;
    match (singular_a, singular_b) {
        (false, false) => (a + h * t, h),
        (true, false) => (a + h * t * t, 2.0 * h * t),
        (false, true) => {
            let s = 1.0 - t;
            (b - h * s * s, 2.0 * h * s)
        }
        (true, true) => {
            let s = 1.0 - t;
            if t <= 0.5 {
                (a + h * t * t * (3.0 - 2.0 * t), 6.0 * h * t * s)
            } else {
                (b - h * s * s * (3.0 - 2.0 * s), 6.0 * h * t * s)
            }
        }
    }
}

fn evaluate<I: Integrand>(
    f: &mut I,
    a: f64,
    b: f64,
    singular_a: bool,
    singular_b: bool,
    context: I::Context,
    both: bool,
) -> Result<Panel<I::Context>, RiskError> {
    if let Some((inside, outside)) = f.exact(&context, a, b) {
        return Ok(Panel {
            a,
            b,
            singular_a,
            singular_b,
            context,
            inside,
            outside,
            error: 0.0,
        });
    }
    let mut k_in = 0.0;
    let mut k_out = 0.0;
    let mut g_in = 0.0;
    let mut g_out = 0.0;
    let mut inner_error = 0.0;
    for j in 0..15 {
        // Node j ↔ abscissa ±XGK[i].
        let (i, sign) = if j < 7 {
            (j, -1.0)
        } else if j == 7 {
            (7, 0.0)
        } else {
            (14 - j, 1.0)
        };
        let t = 0.5 * (1.0 + sign * XGK[i]);
        let (x, jacobian) = map(a, b, singular_a, singular_b, t);
        let s = f.sample(x, &context)?;
        let scale = 0.5 * jacobian;
        k_in += WGK[i] * scale * s.inside;
        k_out += WGK[i] * scale * s.outside;
        inner_error += WGK[i] * scale * s.error;
        if i % 2 == 1 {
            g_in += WG[i / 2] * scale * s.inside;
            g_out += WG[i / 2] * scale * s.outside;
        }
    }
    let rule_error = if both {
        (k_in - g_in).abs().max((k_out - g_out).abs())
    } else if k_in.abs() <= k_out.abs() {
        (k_in - g_in).abs()
    } else {
        (k_out - g_out).abs()
    };
    Ok(Panel {
        a,
        b,
        singular_a,
        singular_b,
        context,
        inside: k_in,
        outside: k_out,
        error: rule_error + inner_error,
    })
}

/// Integrates `f` over the union of `start` panels (non-overlapping).
/// A panel's rule error is that of the smaller of the two integrals: the
/// ray integrands sum to a constant (each ray's inside and outside shares
/// sum to 1), so both have the same error.
pub(crate) fn integrate<I: Integrand>(
    f: &mut I,
    start: Vec<StartPanel<I::Context>>,
    target: Target,
) -> Result<Estimate, RiskError> {
    integrate_tracking(f, start, target, false)
}

/// [`integrate`] for integrands whose two parts do not sum to a constant
/// (e.g. weighted by a density): a panel's rule error is the larger of
/// the two.
pub(crate) fn integrate_both<I: Integrand>(
    f: &mut I,
    start: Vec<StartPanel<I::Context>>,
    target: Target,
) -> Result<Estimate, RiskError> {
    integrate_tracking(f, start, target, true)
}

fn integrate_tracking<I: Integrand>(
    f: &mut I,
    start: Vec<StartPanel<I::Context>>,
    target: Target,
    both: bool,
) -> Result<Estimate, RiskError> {
    let mut heap = BinaryHeap::with_capacity(2 * start.len() + 16);
    let mut done: Vec<Panel<I::Context>> = Vec::new();
    let mut inside = 0.0;
    let mut outside = 0.0;
    let mut error = 0.0;
    for p in start {
        let panel = evaluate(f, p.a, p.b, p.singular_a, p.singular_b, p.context, both)?;
        inside += panel.inside;
        outside += panel.outside;
        error += panel.error;
        heap.push(panel);
    }
    let goal = |inside: f64, outside: f64| {
        target
            .floor
            .max(target.relative * inside.min(outside).max(0.0))
    };
    let mut converged = false;
    loop {
        if error <= goal(inside, outside) {
            // Re-add exactly (the running sums drift by rounding).
            let (i, o, e) = totals(&heap, &done);
            inside = i;
            outside = o;
            error = e;
            if error <= goal(inside, outside) {
                converged = true;
                break;
            }
        }
        if heap.len() + done.len() >= target.max_panels || f.exhausted() {
            break;
        }
        let Some(worst) = heap.pop() else {
            break;
        };
        if worst.error == 0.0 {
            heap.push(worst);
            let (i, o, e) = totals(&heap, &done);
            inside = i;
            outside = o;
            error = e;
            converged = error <= goal(inside, outside);
            break;
        }
        let mid = 0.5 * (worst.a + worst.b);
        if !(mid > worst.a && mid < worst.b) {
            done.push(worst);
            continue;
        }
        let left_context = f.restrict(&worst.context, worst.a, mid);
        let right_context = f.restrict(&worst.context, mid, worst.b);
        let left = evaluate(f, worst.a, mid, worst.singular_a, false, left_context, both)?;
        let right = evaluate(
            f,
            mid,
            worst.b,
            false,
            worst.singular_b,
            right_context,
            both,
        )?;
        inside += left.inside + right.inside - worst.inside;
        outside += left.outside + right.outside - worst.outside;
        error += left.error + right.error - worst.error;
        heap.push(left);
        heap.push(right);
    }
    let (inside, outside, error) = totals(&heap, &done);
    Ok(Estimate {
        inside,
        outside,
        error,
        converged,
        panels: heap.len() + done.len(),
    })
}

fn totals<C>(heap: &BinaryHeap<Panel<C>>, done: &[Panel<C>]) -> (f64, f64, f64) {
    let mut inside = 0.0;
    let mut outside = 0.0;
    let mut error = 0.0;
    for p in heap.iter().chain(done.iter()) {
        inside += p.inside;
        outside += p.outside;
        error += p.error;
    }
    (inside, outside, error)
}

/// Start panels covering `[lo, hi]` cut at the sorted `breaks` (inside
/// `[lo, hi]`; the ends are singular where they are breaks), each piece
/// split into equal parts no wider than `max_width` (the cuts inside a
/// piece are regular points). `context(a, b)` gives each panel's context.
pub(crate) fn start_panels<C>(
    lo: f64,
    hi: f64,
    breaks: &[f64],
    lo_singular: bool,
    hi_singular: bool,
    max_width: f64,
    mut context: impl FnMut(f64, f64) -> C,
) -> Vec<StartPanel<C>> {
    let mut cuts = Vec::with_capacity(breaks.len() + 2);
    cuts.push((lo, lo_singular));
    for &x in breaks {
        if x > lo && x < hi {
            cuts.push((x, true));
        }
    }
    cuts.push((hi, hi_singular));
    let mut panels = Vec::new();
    for pair in cuts.windows(2) {
        let ((a, sa), (b, sb)) = (pair[0], pair[1]);
        if b <= a {
            continue;
        }
        let pieces = ((b - a) / max_width).ceil().max(1.0) as usize;
        let h = (b - a) / pieces as f64;
        for k in 0..pieces {
            let pa = if k == 0 { a } else { a + h * k as f64 };
            let pb = if k + 1 == pieces {
                b
            } else {
                a + h * (k + 1) as f64
            };
            panels.push(StartPanel {
                a: pa,
                b: pb,
                singular_a: k == 0 && sa,
                singular_b: k + 1 == pieces && sb,
                context: context(pa, pb),
            });
        }
    }
    panels
}

/// Sorts `values` and removes near-duplicates (closer than `gap`).
pub(crate) fn sort_dedup(values: &mut Vec<f64>, gap: f64) {
    values.sort_by(f64::total_cmp);
    values.dedup_by(|later, earlier| *later - *earlier <= gap);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `√|x − 0.3|` on [0, 1] with the singular point as a break, and its
    /// complement `2 − √|x − 0.3|`.
    struct Root;
    impl Integrand for Root {
        type Context = ();
        fn restrict(&self, _: &(), _: f64, _: f64) {}
        fn exact(&self, _: &(), _: f64, _: f64) -> Option<(f64, f64)> {
            None
        }
        fn sample(&mut self, x: f64, _: &()) -> Result<Sample, RiskError> {
            let v = (x - 0.3).abs().sqrt();
            Ok(Sample {
                inside: v,
                outside: 2.0 - v,
                error: 0.0,
            })
        }
    }

    #[test]
    fn square_root_at_a_break_converges() {
        let start = start_panels(0.0, 1.0, &[0.3], false, false, 1.0, |_, _| ());
        let target = Target {
            relative: 1e-13,
            floor: 0.0,
            max_panels: 100,
        };
        let estimate = integrate(&mut Root, start, target).expect("no sample errors");
        let exact = (2.0 / 3.0) * (0.3f64.powf(1.5) + 0.7f64.powf(1.5));
        assert!(estimate.converged);
        assert!((estimate.inside - exact).abs() < 1e-14);
        assert!((estimate.outside - (2.0 - exact)).abs() < 1e-14);
        assert!(estimate.panels <= 4, "{} panels", estimate.panels);
    }
}
