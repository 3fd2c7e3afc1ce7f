//! The 3-D fast path: Laplace inversion of the quadratic form's moment
//! generating function on a Talbot-type contour through the saddle point.
//!
//! In the eigenbasis of `Σ` the coordinates `y_j ~ N(m_j, λ_j)` are
//! independent and `p = P(Q ≤ R²)`, `Q = Σ_j y_j²`, a weighted noncentral χ².
//! In units `R = 1` (`λ_j/R²`, `m_j/R`) its cumulant generating function is
//!
//! `K(s) = Σ_j [−½ ln(1 − 2λ_j s) + m_j² s/(1 − 2λ_j s)]`, `s < s_b =
//! 1/(2λ_max)`,
//!
//! and the Bromwich integral `V = (1/2πi) ∫ e^{φ(s)} ds/s`, `φ = K(s) − s`,
//! on a contour crossing the real axis at `c < s_b`, is `q` for `c > 0` and
//! `q − 1 = −p` for `c < 0` (the pole at 0 has residue `e^{K(0)} = 1`). The
//! gradient has no pole: `∂q/∂m_j = (1/2πi) ∫ e^{φ(s)} 2m_j/(1 − 2λ_j s) ds`
//! on the same contour.
//!
//! **Where the contour crosses.** At the saddle point `ŝ` (`K'(ŝ) = 1`, by
//! Newton's method on `ln K'`, which is increasing and convex), with `w =
//! K''(ŝ)^{−1/2}` its Gaussian width: then `p` (`ŝ < 0`) or `q` (`ŝ > 0`)
//! comes out directly, to full relative accuracy in its tail, the other as
//! its complement. Near the pole — `ŝ` less than [`OFFSET_ABOVE`] widths
//! right of it or [`OFFSET_BELOW`] left of it — the pole's aliasing limits
//! the step (and where the largest eigenvalue's branch point lies within a
//! width as well, the integrand is far from Gaussian): there the contour
//! crosses at `c = min(ŝ, 0) − `[`OFFSET_DEPTH`]`·w` instead, left of the
//! pole by three widths, and gives `p` directly (`q = 1 − p ≳ 0.16` where
//! `ŝ > 0`). Its terms are about `e^{φ(c) − φ(ŝ)} ≈ e^{4.5}` times the
//! result, a digit and a half of rounding, well within the agreement
//! target. On 2000 random inputs of the benchmark range this took the mean
//! node count from 66 to 37 (from 107 to 44 where `min(p, q) > 0.02`) at
//! unchanged accuracy; it replaces an earlier principal value through the
//! pole (absolute error ~1e-15). An offset crossing that is refused is
//! retried on the saddle-point contour (unless `ŝ` lies within a quarter
//! width of 0).
//!
//! **Contour.** In `t = 1 − 2λ_max s` every singularity lies on `(−∞, 0]`
//! (the branch points and essential singularities `t_j = 1 − λ_max/λ_j` of
//! the terms), the pole `s = 0` at `t = 1`, and `e^{−s}` decays as `Re t →
//! −∞`: the setting of Talbot's method. The contour is `t(θ) = σ + μ(θ cot θ +
//! iνθ)`, `θ ∈ (−π, π)`, through `t_c = σ + μ` with
//!
//! * the curvature radius `3μν²/2` of the steepest-descent path through the
//!   saddle point, `λ_max/γ` with `γ = K‴/(6K″)` (at least twice the
//!   Gaussian width `w_t = 2λ_max/√K″`, which keeps the pole at `t = 1` off
//!   the contour's far side);
//! * `σ = t_c − μ ≤ −2λ_max·`[`WRAP_DEPTH`], so that beyond `θ = π/2`
//!   (`Re t ≤ σ`) the factor `e^{t/(2λ_max)}` is below `e^{−WRAP_DEPTH}` of
//!   its value at the crossing;
//! * a height `πμν` at least `A_j/(2·`[`CLEARANCE_BUDGET`]`)` for every term
//!   `j` with `λ_j < λ_max`, `A_j = m_j²λ_max/(2λ_j²)` the strength of its
//!   essential singularity `e^{A_j/(t − t_j)}`, so that passing it the
//!   integrand grows by at most `e^{CLEARANCE_BUDGET}`.
//!
//! **Rule.** The integrands satisfy `f(−θ) = −conj f(θ)`, so `V = −(1/π)
//! ∫₀^π Im f dθ` (the contour runs downwards in `θ`), by the trapezoid rule
//! with step `h` = [`FIRST_STEP`] Gaussian widths (`w_t/(μν)` in `θ`), less
//! where the pole at `s = 0` (residue `e^{−φ(c)}` relative to the scaled
//! integrand, at the θ where the contour's quadratic approximation reaches
//! `s = 0`, about `|c|/w` widths off the real axis) would alias above
//! `e^{−37}` — times [`POLE_STEP_FACTOR`], since that isolated-pole
//! estimate is far too pessimistic where the residue is huge; the sum stops
//! where the node moduli fall below `e^{−`[`TRUNCATION`]`}` of the largest.
//! The result is accepted when, for `p`/`q` and for the gradient (relative to
//! their own sizes), the full and the half level (`2h`, every second node)
//! agree to [`AGREEMENT`] (or to the rounding floor `8·eps·|exponent|` where
//! that is larger). No convergence rate is extrapolated: before the
//! asymptotic regime a finer level can be worse than a coarser one (an
//! earlier version, which estimated the error as `e₁²/e₂` from the quarter
//! level, certified a q off by 7e-12 that way). The terms' moduli must not
//! exceed the result by more than [`MAX_CANCELLATION`] (else refused at once),
//! and the result must obey bounds every correct one does: `p, q ∈ [0, 1]`,
//! the directly computed tail at most its Chernoff bound `e^{φ(c)}`, and
//! `|∂p/∂m_j| ≤ √(min(p, q)/λ_j)` (Cauchy–Schwarz) — against an integrand
//! that blew up alike on every level (seen: p = 0 certified against 0.76).
//! Otherwise `h` halves, reusing the nodes, at most [`HALVINGS`] times; else
//! `None` and the caller falls back. Every factor is scaled by `e^{−φ(c)}`,
//! so tails down to 1e-300 keep their relative accuracy.
//!
//! **Node.** `e^{φ(s) − φ(c)} = e^{Σ_j m_j² s u_j − s − ψ_c} Π_j (z_j(s)/
//! z_j(c))^{−1/2}` with `z_j = 1 − 2λ_j s`, `u_j = 1/z_j` and `ψ_c = φ(c) + ½
//! Σ ln z_j(c)`: square roots instead of logarithms and arguments — for `θ
//! ≥ 0`, `Im z_j ≥ 0`, so each factor's principal root is continuous along
//! the contour, and their product is the principal root of `W = Π_j
//! z_j/z_j(c)`, negated when the arguments sum to π or more (read off the
//! half-planes of the partial products): one square root, one exponential
//! and two sine–cosines per node (the contour's `θ` and the phase). Nodes
//! are computed [`LANES`] at a time, lane by lane with the same operations
//! and the branch-free `exp`/`sin_cos` of `lanes`, which the compiler
//! vectorises (each output component stored as one vector), compiled for
//! AVX2 where the processor has it (run-time dispatch, bit-identical
//! results): a node costs about 30 ns, against 70 ns one at a time with
//! the library's functions, whose calls kept consecutive nodes from
//! overlapping. The first level's nodes past the stopping one are
//! discarded (at most `LANES − 1`). The node at `θ = 0` is taken in
//! closed form (the scaled integrand is 1 there).
//!
//! **Cost** (`BENCHMARKS.md`): about 37 nodes on the benchmark inputs (a
//! first level of 12–25; 70–200 in `q`-tails whose saddle point sits
//! `1/√2` widths from the largest eigenvalue's branch point, as it does
//! wherever that eigenvalue dominates the upper tail), ≈ 1.85 µs a call
//! with the eigen-decomposition (≈ 0.23 µs) and the saddle point (≈ 0.14
//! µs), against 46 µs for the nested Fejér rule it precedes; all 64
//! benchmark inputs certify.

use super::covariance_fast::unscale;
use std::f64::consts::PI;

/// A saddle point less than `OFFSET_ABOVE` Gaussian widths right of the pole
/// at 0 or `OFFSET_BELOW` left of it: the contour crosses at `min(ŝ, 0) −
/// OFFSET_DEPTH·w` instead of `ŝ` (module doc, "Where the contour crosses";
/// the values had the fewest nodes on 2000 random inputs of the benchmark
/// range with no loss of accuracy, among 1–2, 1–1000 and 1.5–3 for the
/// first two, 1.5–6 for the third).
const OFFSET_ABOVE: f64 = 1.0;
/// See [`OFFSET_ABOVE`].
const OFFSET_BELOW: f64 = 3.0;
/// See [`OFFSET_ABOVE`].
const OFFSET_DEPTH: f64 = 3.0;
/// The two finest levels must agree to this (relative to the result, and
/// the gradient to its norm), or to the rounding floor where that is larger.
const AGREEMENT: f64 = 5e-13;
/// The first step, in Gaussian widths.
const FIRST_STEP: f64 = 0.5;
/// The pole-limited first step is this multiple of the one that makes the
/// pole's residue term `e^{−φ(c)}·e^{−2πd/h}` alias below `e^{−37}`. That
/// term treats the pole as isolated; but near its preimage the integrand
/// is itself about as large as the residue, and the trapezoid error is
/// bounded by the integrand on lines short of the pole, far smaller in
/// deep tails (`φ(c)` in the hundreds). The step only decides where the
/// halving starts: aliasing at `h` and `2h` differs by `e^{πd/h}`, so two
/// levels cannot agree on it. 3 had the fewest nodes on the benchmark
/// inputs among 1, 1.5, 2, 3 and 5 (46.4, 41.3, 40.4, 38.4, 38.7), with the
/// same accuracy and fewer fallbacks on wide-range inputs.
const POLE_STEP_FACTOR: f64 = 3.0;
/// Halvings of the step before giving up.
const HALVINGS: usize = 4;
/// Node moduli below `e^{−TRUNCATION}` of the largest end the sum: 37 >
/// 53·ln 2, so the nodes dropped (a fast-decaying tail, about one node's
/// worth) weigh less than the rounding, `eps/2`, of the largest one already
/// in the sum. (41 before; 37 takes 1.4 fewer nodes on the benchmark
/// inputs, with the same worst errors on 4000 random and 2000 wide-range
/// inputs.)
const TRUNCATION: f64 = 37.0;
/// Beyond `θ = π/2` the factor `e^{t/(2λ_max)}` is below `e^{−WRAP_DEPTH}`.
const WRAP_DEPTH: f64 = 5.0;
/// Largest growth exponent allowed from another term's essential
/// singularity where the contour passes it.
const CLEARANCE_BUDGET: f64 = 4.0;
/// Smallest curvature radius of the contour, in Gaussian widths.
const MIN_CURVATURE_RADIUS: f64 = 2.0;
/// Largest ratio of the summed term moduli to the result (rounding).
const MAX_CANCELLATION: f64 = 100.0;
/// The saddle point's Newton iteration stops after a step below this many
/// Gaussian widths: convergence is quadratic by then, so the iterate
/// returned is within about a hundredth of a width, and the crossing need
/// not be closer (it is a choice of contour, not part of the result: the
/// two-level certificate holds for any crossing). 1e-3 before; 0.1 takes
/// 4.4 rather than 5.5 iterations on the benchmark inputs, with the same
/// node count.
const SADDLE_STEP: f64 = 0.1;
/// `|K' − 1|` below which the saddle point's Newton iteration works on `K'
/// − 1` rather than `ln K'`.
const SADDLE_NEAR: f64 = 0.25;
/// Newton iterations for the saddle point.
const MAX_NEWTON: usize = 60;
/// Most nodes on `(0, π)`.
const MAX_NODES: usize = 1024;

/// `p`, `q` and `∂p/∂m` in the eigenbasis (physical units).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Inverted<const N: usize> {
    /// `p`.
    pub p: f64,
    /// `q`.
    pub q: f64,
    /// `∂p/∂m_j`.
    pub d_m: [f64; N],
    /// Nodes evaluated (the tests' statistics).
    #[cfg_attr(not(test), allow(dead_code))]
    pub nodes: usize,
}

/// `K'`, `K''`, `K'''` at a real `s` (units `R = 1`).
#[inline]
fn derivatives<const N: usize>(lambda: &[f64; N], a: &[f64; N], s: f64) -> [f64; 3] {
    let mut d = [0.0; 3];
    for j in 0..N {
        let u = 1.0 / (1.0 - 2.0 * lambda[j] * s);
        let lu = lambda[j] * u;
        let au2 = a[j] * u * u;
        d[0] += lu + au2;
        d[1] += 2.0 * lu * lu + 4.0 * lu * au2;
        d[2] += 8.0 * lu * lu * lu + 24.0 * lu * lu * au2;
    }
    d
}

/// The saddle point `K'(ŝ) = 1` by Newton's method on `ln K'` (increasing
/// and convex: from the right of the root the iterates decrease to it; a
/// step past `s_b` is replaced by the midpoint) — on `K' − 1` itself once
/// `K'` is within [`SADDLE_NEAR`] of 1, where both converge alike and no
/// logarithm is needed — until a step is below [`SADDLE_STEP`] Gaussian
/// widths. `None` if it does not settle.
fn saddle<const N: usize>(lambda: &[f64; N], a: &[f64; N], s_b: f64) -> Option<f64> {
    let mut s = 0.0f64;
    for _ in 0..MAX_NEWTON {
        let d = derivatives(lambda, a, s);
        // The Newton step's numerator: f/(df/dK') for f = ln K' or K' − 1.
        let excess = d[0] - 1.0;
        let (f, numerator) = if excess.abs() < SADDLE_NEAR {
            (excess, excess)
        } else {
            let f = d[0].ln();
            (f, f * d[0])
        };
        let mut next = s - numerator / d[1];
        if next >= s_b {
            next = 0.5 * (s + s_b);
        }
        if !next.is_finite() {
            return None;
        }
        // |next − s|·√K'' < SADDLE_STEP, squared (no square root on the
        // chain).
        if (next - s) * (next - s) * d[1] < SADDLE_STEP * SADDLE_STEP || f.abs() < 1e-13 {
            return Some(next);
        }
        s = next;
    }
    None
}

/// Nodes evaluated in a batch (module doc, "Node"; lanes computed alike).
const LANES: usize = 4;

/// The contour and the terms of one evaluation (units `R = 1`).
struct Contour<const N: usize> {
    /// `λ_j/R²`.
    lam: [f64; N],
    /// `(m_j/R)²`.
    a: [f64; N],
    /// `m_j/R`.
    mr: [f64; N],
    /// `1/z_j(c)`.
    z_c_inverse: [f64; N],
    /// `ψ_c = φ(c) + ½ Σ ln z_j(c)`.
    psi_c: f64,
    /// The crossing.
    c: f64,
    /// Talbot's `μ`.
    mu: f64,
    /// Talbot's `ν`.
    nu: f64,
    /// `1/(2λ_max)`.
    to_s: f64,
}

impl<const N: usize> Contour<N> {
    /// The node at `θ = 0` in closed form: there `s = c`, `ds/dθ =
    /// −iμν/(2λ_max)` and the scaled integrand `e^{φ(c) − φ(c)}` is 1
    /// exactly (what [`nodes`] computes up to the rounding of its exponent).
    fn node_at_crossing(&self) -> [f64; 5] {
        let ds_im = -self.mu * self.nu * self.to_s;
        let mut out = [0.0; 5];
        // Im(i·ds_im/c) and Im(i·ds_im·2m_j/z_j(c)).
        out[0] = ds_im / self.c;
        let mut largest = 0.0f64;
        for j in 0..N {
            out[1 + j] = ds_im * self.z_c_inverse[j] * 2.0 * self.mr[j];
            largest = largest.max(self.z_c_inverse[j].abs() * self.mr[j].abs());
        }
        out[4] = ds_im.abs() * (1.0 / self.c.abs() + 2.0 * largest);
        out
    }
}

/// [`nodes_portable`], compiled for AVX2 where the processor has it (four
/// lanes in one register rather than two: ≈ 11 % of a 3-D call in the
/// benchmark). Both compile the same IEEE operations — AVX2 adds no fused
/// multiply–add, and Rust forms none unasked — so the values are the same
/// bit for bit (test `avx2_nodes_are_the_portable_nodes`).
#[allow(unsafe_code)]
#[inline]
fn nodes<const N: usize, const L: usize>(k: &Contour<N>, theta: [f64; L]) -> [[f64; 5]; L] {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor supports AVX2 (checked just above, by the
        // standard library's cached CPUID query), the one requirement for
        // calling a function compiled for it.
        return unsafe { nodes_avx2(k, theta) };
    }
    nodes_portable(k, theta)
}

/// [`nodes_portable`] compiled with AVX2 enabled.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn nodes_avx2<const N: usize, const L: usize>(k: &Contour<N>, theta: [f64; L]) -> [[f64; 5]; L] {
    nodes_portable(k, theta)
}

/// `[Im f for V, Im of the gradient integrands (N ≤ 3), node modulus
/// bound]` at the nodes `theta` (each in `[0, π)`), lane by lane with the
/// same operations (module doc, "Node"), so that the compiler vectorises
/// them and a node's value does not depend on its lane.
#[inline(always)]
fn nodes_portable<const N: usize, const L: usize>(
    k: &Contour<N>,
    theta: [f64; L],
) -> [[f64; 5]; L] {
    let soa = nodes_by_component(k, theta);
    std::array::from_fn(|l| std::array::from_fn(|t| soa[t][l]))
}

/// [`nodes_portable`]'s values by component (`[component][lane]`), so that
/// each is stored as one vector.
#[inline(always)]
fn nodes_by_component<const N: usize, const L: usize>(
    k: &Contour<N>,
    theta: [f64; L],
) -> [[f64; L]; 5] {
    let (sin, cos) = super::lanes::sin_cos(theta);
    let mut s_re = [0.0; L];
    let mut s_im = [0.0; L];
    let mut ds_re = [0.0; L];
    let ds_im = -k.mu * k.nu * k.to_s;
    let mut e_re = [0.0; L];
    let mut e_im = [0.0; L];
    let mut root_re = [1.0; L];
    let mut root_im = [0.0; L];
    let mut flip = [false; L];
    let mut u_re = [[0.0; L]; 3];
    let mut u_im = [[0.0; L]; 3];
    for l in 0..L {
        let t = theta[l];
        // 1 − θ cot θ and its derivative (θ − sin θ cos θ)/sin²θ, by their
        // Taylor series below θ = 0.1 (both cancel there; truncation below
        // 1e-17 relative).
        let t2 = t * t;
        let series_value = t2
            * (1.0 / 3.0
                + t2 * (1.0 / 45.0
                    + t2 * (2.0 / 945.0 + t2 * (1.0 / 4725.0 + t2 * (2.0 / 93555.0)))));
        let series_slope = t
            * (2.0 / 3.0
                + t2 * (4.0 / 45.0
                    + t2 * (12.0 / 945.0 + t2 * (8.0 / 4725.0 + t2 * (20.0 / 93555.0)))));
        let inverse_sin = 1.0 / sin[l];
        let value = 1.0 - t * cos[l] * inverse_sin;
        let slope = (t - sin[l] * cos[l]) * inverse_sin * inverse_sin;
        let (bend, bend_slope) = if t < 0.1 {
            (series_value, series_slope)
        } else {
            (value, slope)
        };
        // s = c + μ(1 − θ cot θ)/(2λ_max) − iμνθ/(2λ_max), formed without σ
        // so that s(0) = c exactly.
        s_re[l] = k.c + k.mu * bend * k.to_s;
        s_im[l] = -k.mu * k.nu * t * k.to_s;
        ds_re[l] = k.mu * bend_slope * k.to_s;
        e_re[l] = -s_re[l] - k.psi_c;
        e_im[l] = -s_im[l];
    }
    for j in 0..N {
        let (lam, a, zc) = (k.lam[j], k.a[j], k.z_c_inverse[j]);
        for l in 0..L {
            // z_j = 1 − 2λ_j s, u_j = 1/z_j; exponent += a_j s u_j.
            let z_re = 1.0 - 2.0 * lam * s_re[l];
            let z_im = -2.0 * lam * s_im[l];
            let norm = z_re * z_re + z_im * z_im;
            let inverse_norm = 1.0 / norm;
            let (ur, ui) = (z_re * inverse_norm, -z_im * inverse_norm);
            u_re[j][l] = ur;
            u_im[j][l] = ui;
            let (su_re, su_im) = (s_re[l] * ur - s_im[l] * ui, s_re[l] * ui + s_im[l] * ur);
            e_re[l] += su_re * a;
            e_im[l] += su_im * a;
            // W = Π_j z_j·zc_j, and whether Σ arg(z_j zc_j) ≥ π (each arg is
            // in [0, π) for θ ≥ 0): then √W's principal value is the negated
            // product of the principal roots (below).
            let (w_re, w_im) = (z_re * zc, z_im * zc);
            let (p_re, p_im) = (
                root_re[l] * w_re - root_im[l] * w_im,
                root_re[l] * w_im + root_im[l] * w_re,
            );
            root_re[l] = p_re;
            root_im[l] = p_im;
            if j > 0 {
                flip[l] |= p_im < 0.0;
            }
        }
    }
    // Π_j √(z_j zc_j) = ±√W (principal root, without cancellation: t =
    // √((|W| + |Re W|)/2), the other part |Im W|/(2t)); the sign is − when
    // the arguments sum to π or more, i.e. when a partial product (of the
    // first two, or all three) lies in the lower half-plane.
    for l in 0..L {
        let (w_re, w_im) = (root_re[l], root_im[l]);
        let modulus = (w_re * w_re + w_im * w_im).sqrt();
        let big = (0.5 * (modulus + w_re.abs())).sqrt();
        let small = 0.5 * w_im.abs() / big;
        let (r_re, r_abs_im) = if w_re >= 0.0 {
            (big, small)
        } else {
            (small, big)
        };
        let r_im = r_abs_im.copysign(w_im);
        let sign = if flip[l] { -1.0 } else { 1.0 };
        root_re[l] = sign * r_re;
        root_im[l] = sign * r_im;
    }
    let modulus = super::lanes::exp(e_re);
    let (sin_phase, cos_phase) = super::lanes::sin_cos(e_im);
    let mut out = [[0.0; L]; 5];
    for l in 0..L {
        let root_norm = root_re[l] * root_re[l] + root_im[l] * root_im[l];
        let inverse_root_norm = 1.0 / root_norm;
        let (ir_re, ir_im) = (
            root_re[l] * inverse_root_norm,
            -root_im[l] * inverse_root_norm,
        );
        // e^{φ(s) − φ(c)} ds.
        let (x_re, x_im) = (modulus[l] * cos_phase[l], modulus[l] * sin_phase[l]);
        let (y_re, y_im) = (x_re * ir_re - x_im * ir_im, x_re * ir_im + x_im * ir_re);
        let (f_re, f_im) = (
            y_re * ds_re[l] - y_im * ds_im,
            y_re * ds_im + y_im * ds_re[l],
        );
        let node_modulus = modulus[l] * inverse_root_norm.sqrt();
        // f/s.
        let inverse_s_norm = 1.0 / (s_re[l] * s_re[l] + s_im[l] * s_im[l]);
        out[0][l] = (f_im * s_re[l] - f_re * s_im[l]) * inverse_s_norm;
        // The node's modulus bound in L1 norms (no square roots).
        let mut largest = 0.0f64;
        for j in 0..N {
            let (ur, ui) = (u_re[j][l], u_im[j][l]);
            out[1 + j][l] = (f_re * ui + f_im * ur) * 2.0 * k.mr[j];
            largest = largest.max((ur.abs() + ui.abs()) * k.mr[j].abs());
        }
        let inverse_s = 1.0 / (s_re[l].abs().max(s_im[l].abs()));
        out[4][l] = node_modulus * (ds_re[l].abs() + ds_im.abs()) * (inverse_s + 2.0 * largest);
    }
    out
}

/// `P(Σ y_j² ≤ R²)`, `y_j ~ N(m_j, λ_j)`, every `λ_j > 0`, `N ≤ 3`, by the
/// contour rule of the module doc; `None` when it cannot certify its result.
pub(crate) fn invert<const N: usize>(
    m: [f64; N],
    lambda: [f64; N],
    radius: f64,
) -> Option<Inverted<N>> {
    // The node buffer of this thread, taken for the call (a nested call
    // would find it empty and allocate its own) and put back with its
    // capacity, so that a call allocates nothing once the buffer has grown.
    thread_local! {
        static NODE_BUFFER: std::cell::Cell<Vec<[f64; 5]>> = const { std::cell::Cell::new(Vec::new()) };
    }
    let mut values = NODE_BUFFER.take();
    let mut was_offset = false;
    let mut result = invert_at(m, lambda, radius, true, &mut was_offset, &mut values);
    if result.is_none() && was_offset {
        // An offset crossing refused (e.g. its terms cancel where the
        // contour passes an essential singularity): the saddle-point
        // contour instead, with its pole-limited step.
        result = invert_at(m, lambda, radius, false, &mut was_offset, &mut values);
    }
    NODE_BUFFER.set(values);
    result
}

/// [`invert`] with the offset crossing allowed (`allow_offset`) or not;
/// `offset_used` reports whether it was used; `values` is the node buffer
/// (its contents on entry are discarded).
fn invert_at<const N: usize>(
    m: [f64; N],
    lambda: [f64; N],
    radius: f64,
    allow_offset: bool,
    offset_used: &mut bool,
    values: &mut Vec<[f64; 5]>,
) -> Option<Inverted<N>> {
    values.clear();
    if N > 3 {
        return None;
    }
    let x = radius * radius;
    let lam: [f64; N] = std::array::from_fn(|j| lambda[j] / x);
    let mr: [f64; N] = std::array::from_fn(|j| m[j] / radius);
    let a: [f64; N] = std::array::from_fn(|j| mr[j] * mr[j]);
    let lam_max = lam.iter().copied().fold(0.0, f64::max);
    if !(lam_max.is_finite() && lam.iter().all(|&l| l > 0.0) && a.iter().all(|v| v.is_finite())) {
        return None;
    }
    let s_b = 0.5 / lam_max;
    let s_hat = saddle(&lam, &a, s_b)?;
    let d_hat = derivatives(&lam, &a, s_hat);
    let w_hat = 1.0 / d_hat[1].sqrt();
    let offset = allow_offset && s_hat < OFFSET_ABOVE * w_hat && s_hat > -OFFSET_BELOW * w_hat;
    *offset_used = offset;
    if !allow_offset && s_hat.abs() < 0.25 * w_hat {
        // Too near the pole for a saddle-point contour.
        return None;
    }
    let c = if offset {
        s_hat.min(0.0) - OFFSET_DEPTH * w_hat
    } else {
        s_hat
    };
    let d = if offset {
        derivatives(&lam, &a, c)
    } else {
        d_hat
    };
    let w = 1.0 / d[1].sqrt();
    // z_j(c), ψ_c = φ(c) + ½ Σ ln z_j(c) = Σ a_j c/z_j(c) − c, and φ(c) from
    // it with one logarithm.
    let z_c: [f64; N] = std::array::from_fn(|j| 1.0 - 2.0 * lam[j] * c);
    let z_c_inverse: [f64; N] = z_c.map(|z| 1.0 / z);
    let psi_c = (0..N).map(|j| a[j] * c * z_c_inverse[j]).sum::<f64>() - c;
    let phi_c = psi_c - 0.5 * z_c.iter().product::<f64>().ln();
    // The contour (module doc).
    let t_c = 1.0 - 2.0 * lam_max * c;
    let w_t = 2.0 * lam_max * w;
    let curvature_radius = (lam_max * 6.0 * d[1] / d[2]).max(MIN_CURVATURE_RADIUS * w_t);
    let mut height = 0.0f64;
    for j in 0..N {
        if lam[j] < lam_max {
            let strength = a[j] * lam_max / (2.0 * lam[j] * lam[j]);
            height = height.max(strength / (2.0 * CLEARANCE_BUDGET));
        }
    }
    let mu = (t_c + 2.0 * lam_max * WRAP_DEPTH)
        .max(3.0 * height * height / (2.0 * curvature_radius * PI * PI));
    let nu = (2.0 * curvature_radius / (3.0 * mu)).sqrt();
    let to_s = 1.0 / (2.0 * lam_max);
    if !(w.is_finite() && nu.is_finite() && nu > 0.0 && phi_c.is_finite() && t_c > 0.0) {
        return None;
    }
    let contour = Contour {
        lam,
        a,
        mr,
        z_c_inverse,
        psi_c,
        c,
        mu,
        nu,
        to_s,
    };
    let zero = contour.node_at_crossing();
    let width_theta = w_t / (mu * nu);
    // Aliasing of the pole: e^{−φ(c)}·d·e^{−2πd/h} ≤ e^{−37} (relaxed by
    // POLE_STEP_FACTOR: only where to start), d the
    // pole's distance from the real θ axis in widths: the root of
    // s(θ) = 0 nearest to it with 1 − θ cot θ ≈ θ²/3, i.e. of
    // Aθ² − iBθ + c = 0, A = μ/(6λ_max), B = μν/(2λ_max) (for c < 0 the
    // wrap of the contour brings the pole's image no nearer than B/(2A)).
    let (quad_a, quad_b) = (mu * to_s / 3.0, mu * nu * to_s);
    let root = if c < 0.0 {
        let discriminant = quad_b * quad_b - 4.0 * quad_a * c.abs();
        if discriminant >= 0.0 {
            2.0 * c.abs() / (quad_b + discriminant.sqrt())
        } else {
            quad_b / (2.0 * quad_a)
        }
    } else {
        2.0 * c / ((quad_b * quad_b + 4.0 * quad_a * c).sqrt() + quad_b)
    };
    let distance = root / width_theta;
    let step_widths = FIRST_STEP
        .min(POLE_STEP_FACTOR * 2.0 * PI * distance / (37.0 - phi_c + distance.max(1.0).ln()));
    let mut h = (step_widths * width_theta).min(PI / 16.0);
    let negligible = (-TRUNCATION).exp();
    let mut reference = zero[4].max(zero[..4].iter().map(|v| v.abs()).fold(0.0, f64::max));
    // values[i] is the node at θ = (i + 1) h, computed LANES at a time
    // (nodes past the stopping one are discarded).
    'first: loop {
        let base = values.len();
        let thetas: [f64; LANES] = std::array::from_fn(|l| (base + l + 1) as f64 * h);
        let batch = nodes(&contour, thetas);
        for (theta, v) in thetas.into_iter().zip(batch) {
            if theta >= PI {
                break 'first;
            }
            reference = reference.max(v[4]);
            values.push(v);
            if (theta > 3.0 * width_theta && v[4] < negligible * reference)
                || values.len() >= MAX_NODES
            {
                break 'first;
            }
        }
    }
    if values.len() >= MAX_NODES {
        return None;
    }
    let mut nodes_used = values.len() + 1;
    // The rounding floor of the node values: each exponent, of size about
    // |ψ_c| + |c| + Σ m_j²|c u_j(c)|, is rounded to a relative eps, which is
    // an absolute error of the exponential's relative accuracy; levels that
    // agree to 8 times that are as good as the arithmetic allows.
    let exponent_size = 1.0
        + psi_c.abs()
        + c.abs()
        + (0..N)
            .map(|j| a[j] * (c * z_c_inverse[j]).abs())
            .sum::<f64>();
    let tolerance = (8.0 * f64::EPSILON * exponent_size).max(AGREEMENT);
    let reach = values.len() as f64 * h;
    for halving in 0..=HALVINGS {
        // V = −(h/π) [½ Im f(0) + Σ_k Im f(kh)] at steps h and 2h.
        // The full level (step h), the half level (2h: the odd indices, θ =
        // 2kh) and the term moduli, in one pass.
        let mut full: [f64; 4] = std::array::from_fn(|t| 0.5 * zero[t]);
        let mut half = full;
        let mut moduli = [0.5 * zero[0].abs(), 0.0];
        for (i, v) in values.iter().enumerate() {
            for (acc, x) in full.iter_mut().zip(v) {
                *acc += x;
            }
            if i % 2 == 1 {
                for (acc, x) in half.iter_mut().zip(v) {
                    *acc += x;
                }
            }
            moduli[0] += v[0].abs();
            moduli[1] += v[1].abs() + v[2].abs() + v[3].abs();
        }
        let full = full.map(|v| -v * h / PI);
        let half = half.map(|v| -v * h * 2.0 / PI);
        let moduli = moduli.map(|v| v * h / PI);
        let (scale, p, q) = if c > 0.0 {
            let q = unscale(full[0], phi_c);
            (full[0].abs(), 1.0 - q, q)
        } else {
            let p = -unscale(full[0], phi_c);
            (full[0].abs(), p, 1.0 - p)
        };
        let gradient_scale = full[1..].iter().map(|v| v * v).sum::<f64>().sqrt();
        // Accepted when the two finest levels agree to the target (or to the
        // rounding floor): pre-asymptotically the trapezoid errors need not
        // fall monotonically (a finer level can be worse than a coarser
        // one), so no rate is extrapolated from the quarter level.
        let ok = |t: usize, scale: f64| (full[t] - half[t]).abs() <= tolerance * scale;
        // Cancellation does not shrink with the step: refuse at once.
        if !(scale > 0.0 && moduli[0] <= MAX_CANCELLATION * scale)
            || (gradient_scale > 0.0 && moduli[1] > MAX_CANCELLATION * gradient_scale)
        {
            return None;
        }
        let certified =
            ok(0, scale) && (gradient_scale == 0.0 || (1..=N).all(|t| ok(t, gradient_scale)));
        if certified {
            let mut gradient = super::covariance_fast::Unscaler::new(phi_c);
            let d_m: [f64; N] = std::array::from_fn(|j| -gradient.apply(full[1 + j]) / radius);
            // Bounds every correct result obeys, against a consistent but
            // wrong sum (an integrand that blew up on every level alike):
            // p, q in [0, 1]; the tail computed directly below its
            // Chernoff bound e^{φ(c)} (scaled: V ∈ [0, 1] for c > 0, −V for
            // c < 0); and |∂p/∂m_j| ≤ √(min(p, q)/λ_j) (Cauchy–Schwarz on
            // ∂p/∂m = E[1_ball Λ⁻¹(Y − m)], likewise for q).
            let chernoff = (if c > 0.0 { full[0] } else { -full[0] }) <= 1.0 + 1e-9;
            let smaller = p.min(q).max(0.0);
            let gradient_ok = d_m.iter().zip(lambda).all(|(g, l)| {
                g.is_finite() && g.abs() <= (smaller / l).sqrt() * (1.0 + 1e-9) + 1e-300
            });
            let valid = (0.0..=1.0).contains(&p) && (0.0..=1.0).contains(&q);
            if !(chernoff && gradient_ok && valid) {
                return None;
            }
            return Some(Inverted {
                p,
                q,
                d_m,
                nodes: nodes_used,
            });
        }
        if halving == HALVINGS {
            break;
        }
        h /= 2.0;
        let count = ((reach / h).ceil() as usize).max(2 * values.len());
        // In place: the old nodes move to the odd indices (from the back,
        // so that none is overwritten before it moves), the new ones, at
        // the even indices i (θ = (i + 1) h), are computed LANES at a time.
        values.resize(count, [0.0; 5]);
        for i in (1..count).step_by(2).rev() {
            values[i] = values[i / 2];
        }
        let mut first = 0;
        while first < count {
            let thetas: [f64; LANES] =
                std::array::from_fn(|l| (first + 2 * l + 1).min(count) as f64 * h);
            let batch = nodes(&contour, thetas);
            for (l, v) in batch.into_iter().enumerate() {
                if first + 2 * l < count {
                    values[first + 2 * l] = v;
                }
            }
            first += 2 * LANES;
        }
        nodes_used += count.div_ceil(2);
    }
    None
}

#[cfg(test)]
mod tests {
    // Guards the speed premise of the 3-D fast path: on the benchmark's
    // inputs (`benches/support/covariance_inputs.rs`) the contour rule
    // certifies at least 90 % of the inputs (the rest go to the nested
    // Fejér rule) with at most 45 nodes on average (37.1 measured; 38.4
    // before the truncation at e^{−37}, 58 before the offset crossing near
    // the pole, 46 before POLE_STEP_FACTOR), and what it certifies agrees
    // with the adaptive routine to 1e-12 (p, q relative; the gradient
    // relative to its norm). Accuracy over wider ranges is checked through
    // the public function in `tests/covariance_fast.rs` and the reference
    // table in `tests/covariance.rs`.
    #[test]
    fn benchmark_inputs_take_the_contour_rule() {
        let cases = crate::probability::covariance_fast::benchmark_inputs3();
        let count = cases.len();
        let (mut certified, mut nodes, mut worst) = (0usize, 0usize, 0.0f64);
        for case in cases {
            let (g, sigma, vectors) = (case.g, case.sigma, case.vectors);
            let Some(r) = super::invert(case.m, case.lambda, 1.0) else {
                continue;
            };
            certified += 1;
            nodes += r.nodes;
            let reference =
                crate::probability::collision_probability_cov3_adaptive(&g, &sigma, 1.0)
                    .expect("valid input");
            let gradient = vectors[0] * r.d_m[0] + vectors[1] * r.d_m[1] + vectors[2] * r.d_m[2];
            worst = worst
                .max((r.p - reference.probability).abs() / reference.probability)
                .max((r.q - reference.complement).abs() / reference.complement)
                .max((gradient - reference.gradient).norm() / reference.gradient.norm());
        }
        let mean_nodes = nodes as f64 / certified as f64;
        assert!(
            certified * 10 >= count * 9 && mean_nodes <= 45.0 && worst <= 1e-12,
            "certified {certified} of {count}, mean nodes {mean_nodes:.1}, worst error {worst:.1e}"
        );
    }

    /// A contour with random terms (eigenvalues 1e-3…10, offsets −10…10),
    /// crossing either side of the pole, and Talbot parameters 0.1…10.
    fn random_contour(rng: &mut rand::rngs::StdRng) -> super::Contour<3> {
        use rand::RngExt;
        let lam: [f64; 3] = std::array::from_fn(|_| 10f64.powf(rng.random_range(-3.0..1.0)));
        let mr: [f64; 3] = std::array::from_fn(|_| rng.random_range(-10.0..10.0));
        let a = mr.map(|v| v * v);
        let lam_max = lam.iter().copied().fold(0.0, f64::max);
        let s_b = 0.5 / lam_max;
        let c = rng.random_range(-2.0 * s_b..0.9 * s_b);
        let z_c_inverse: [f64; 3] = std::array::from_fn(|j| 1.0 / (1.0 - 2.0 * lam[j] * c));
        let psi_c = (0..3).map(|j| a[j] * c * z_c_inverse[j]).sum::<f64>() - c;
        super::Contour {
            lam,
            a,
            mr,
            z_c_inverse,
            psi_c,
            c,
            mu: 10f64.powf(rng.random_range(-1.0..1.0)),
            nu: 10f64.powf(rng.random_range(-1.0..1.0)),
            to_s: s_b,
        }
    }

    // Guards the closed-form node at θ = 0 (`node_at_crossing`): on 20 000
    // random contours it equals the general node formula at θ = 0 within
    // the rounding of that formula's exponent, 16·eps·(1 + |c| + |ψ_c| +
    // Σ a_j|c/z_j(c)|) relative to the node's modulus bound (the closed
    // form takes the scaled integrand as 1 exactly).
    #[test]
    fn crossing_node_is_the_general_node_at_zero() {
        use rand::SeedableRng;
        let mut rng = rand::rngs::StdRng::seed_from_u64(1812);
        let mut worst = 0.0f64;
        for _ in 0..20_000 {
            let k = random_contour(&mut rng);
            let closed = k.node_at_crossing();
            let [general] = super::nodes(&k, [0.0]);
            let exponent_size = 1.0
                + k.c.abs()
                + k.psi_c.abs()
                + (0..3)
                    .map(|j| k.a[j] * (k.c * k.z_c_inverse[j]).abs())
                    .sum::<f64>();
            let tolerance = 16.0 * f64::EPSILON * exponent_size;
            for (x, y) in closed.iter().zip(general) {
                let error = (x - y).abs() / closed[4];
                worst = worst.max(error / tolerance);
                assert!(error <= tolerance, "c {}: {x:e} against {y:e}", k.c);
            }
        }
        // Not vacuous: the bound is approached within a factor 1000.
        assert!(worst > 1e-3, "largest error/tolerance {worst:e}");
    }

    // Guards the claim that the AVX2 build of the node batches changes
    // speed only, never a bit of a result (determinism across machines:
    // golden digests recorded on a processor without AVX2 must hold on one
    // with it). On 20 000 random contours (eigenvalues 1e-3…10, offsets
    // 0…10, crossings either side of the pole, Talbot parameters 0.1…10)
    // every output of the dispatched batch, four lanes and one, equals the
    // portable code's exactly (`to_bits`; NaN only as NaN). On a processor
    // without AVX2 both sides are the portable code and the test holds
    // trivially (the machines this project is built and checked on have
    // AVX2).
    #[test]
    fn avx2_nodes_are_the_portable_nodes() {
        use rand::{RngExt, SeedableRng, rngs::StdRng};
        let same = |x: f64, y: f64| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan());
        let mut rng = StdRng::seed_from_u64(20_261_218);
        let mut compared = 0usize;
        for _ in 0..20_000 {
            let contour = random_contour(&mut rng);
            let theta: [f64; super::LANES] =
                std::array::from_fn(|_| rng.random_range(0.0..std::f64::consts::PI));
            let (dispatched, portable) = (
                super::nodes(&contour, theta),
                super::nodes_portable(&contour, theta),
            );
            let ([one], [one_portable]) = (
                super::nodes(&contour, [theta[0]]),
                super::nodes_portable(&contour, [theta[0]]),
            );
            for (x, y) in dispatched
                .iter()
                .zip(&portable)
                .chain([(&one, &one_portable)])
            {
                for (u, v) in x.iter().zip(y) {
                    assert!(
                        same(*u, *v),
                        "contour {} θ {theta:?}: {u:e} against {v:e}",
                        contour.c
                    );
                    compared += 1;
                }
            }
        }
        assert_eq!(compared, 20_000 * (super::LANES + 1) * 5);
    }
}
