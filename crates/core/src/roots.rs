//! Brent's bracketed root finder, shared by the threshold solvers, the
//! convergence check and the statistics (one implementation, tested once).

/// Why a root search failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum RootFailure {
    /// `f(a)` and `f(b)` have the same sign (or one is not finite).
    NoSignChange,
    /// The iteration limit was reached.
    NoConvergence,
}

/// Brent's method on a sign-changing bracket `[a, b]` (Numerical Recipes'
/// `zbrent`), until the root is known to within `2 ε |x|` plus half the
/// smallest normal number. `f`'s own errors pass through; the search's own
/// failures are turned into `E` by `failure`.
pub(crate) fn brent<E>(
    f: impl Fn(f64) -> Result<f64, E>,
    mut a: f64,
    mut b: f64,
    mut fa: f64,
    mut fb: f64,
    failure: impl Fn(RootFailure) -> E,
) -> Result<f64, E> {
    if fa == 0.0 {
        return Ok(a);
    }
    if fb == 0.0 {
        return Ok(b);
    }
    if !(fa.is_finite() && fb.is_finite()) || fa.signum() == fb.signum() {
        return Err(failure(RootFailure::NoSignChange));
    }
    let mut c = b;
    let mut fc = fb;
    let mut d = b - a;
    let mut e = d;
    // Bisection alone needs about 1 100 steps to reach the smallest normal
    // number from 1; Brent never takes more than that plus a little.
    for _ in 0..2_000 {
        if (fb > 0.0 && fc > 0.0) || (fb < 0.0 && fc < 0.0) {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol = 2.0 * f64::EPSILON * b.abs() + 0.5 * f64::MIN_POSITIVE;
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol || fb == 0.0 {
            return Ok(b);
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * xm * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            }
            p = p.abs();
            let min1 = 3.0 * xm * q - (tol * q).abs();
            let min2 = (e * q).abs();
            if 2.0 * p < min1.min(min2) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol { d } else { tol.copysign(xm) };
        fb = f(b)?;
    }
    Err(failure(RootFailure::NoConvergence))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Guards the tolerance floor: a root at 1e-200 is found to 2 ε
    /// relative, and a bracket without a sign change is reported.
    #[test]
    fn finds_a_tiny_root_and_rejects_a_bad_bracket() {
        let root = brent(
            |x| Ok::<f64, ()>(x - 1e-200),
            0.0,
            1.0,
            -1e-200,
            1.0 - 1e-200,
            |_| (),
        )
        .expect("root");
        assert!((root - 1e-200).abs() <= 4.0 * f64::EPSILON * 1e-200);
        let failure = brent(|x| Ok(x + 1.0), 0.0, 1.0, 1.0, 2.0, |f| f);
        assert_eq!(failure, Err(RootFailure::NoSignChange));
    }
}
