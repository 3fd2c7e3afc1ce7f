#!/usr/bin/env python3
"""50-digit 3-D rows for `collision_probability_cov3` (pnf-core): the
conditional integration of `covariance_reference_conditional.py`, done in
python-flint's arb ball arithmetic instead of mpmath.

Method (the same mathematics as covariance_reference_conditional.py, whose
docstring has the formulas; that generator is too slow for 3-D rows, about
30-60 min per row in mpmath). In the eigenbasis of Sigma = V diag(l) V'
(mpmath `eigsy` of the double entries at 90 digits, converted to arb;
diagonal Sigma taken exactly) condition on the axes one at a time:

  p = int phi_0(y_0) int phi_1(y_1) [Phi((r_2 - m_2)/s_2) - Phi((-r_2 - m_2)/s_2)] dy_1 dy_0,
  r_1 = sqrt(R^2 - y_0^2), r_2 = sqrt(r_1^2 - y_1^2),

the innermost axis in closed form with erfc; q by its own positive-terms
integral (T_k(r) = M_k(r) + int phi_k T_(k+1), M_k the mass beyond
|y_k| = r, the innermost T the two normal tails), never 1 - p; gradient
(and, for the condition numbers, the Hessian) in m by differentiating
under the integral, in a p-form and a q-form, the form of the smaller of p
and q used, rotated back with V. Quadrature: the substitution
y = r (3t - t^3)/2 (analytic at the chord ends); breakpoints as in the
conditional generator (y = m_k + j s_k, and where the inner chord radius
sqrt(r^2 - y^2) equals base + j s_inner for each inner axis,
j in {0, +-2, +-8, +-24}) except that at the outer level of 3-D the only
base is the distance of the inner mean from the inner origin (the mpmath
generator also used every |m_inner|, which gave up to ~100 outer panels);
then on every panel Gauss-Legendre with N_HI = 48 and N_LO = 32 nodes, the
panel accepted (the 48-node value) when the two agree to TOL = 1e-30 of
the level's running total (per component group: p, q, each gradient form,
each Hessian form, norm-wise; floor 1e-12 of the running sum of panel
moduli for components that cancel), else bisected. For an analytic
integrand the 48-node error is about that difference to the power 1.5;
measured on the deep-inside ratio-10 case: TOL 1e-24, 1e-30 and 1e-36 give
p, q, gradient agreeing to 5e-60 in one order, while the other order at
TOL 1e-24 was off by 1e-41 (so 1e-30, where both orders agree to 2e-59).
That power is not guaranteed (a q-tail row at ratio 1e6 disagreed by 2e-43
in p at TOL 1e-30, in a run made before the eigenvector fix below), so a row whose self-check fails at TOL is recomputed,
both orders, at RETRY_TOL = 1e-40 and written only if that passes; a row
whose orders agree but whose arb radius is over the limit (rounding in
the tails of the p-tail rows at ratio 1e4 and 1e6) is recomputed, both
orders, at TOL and RETRY_PREC = 320 bits instead.
This is nested conditional quadrature, not an inversion of
the characteristic function, and shares no code with the Rust crate (which
integrates 2-D slices by a chord rule inside a Fejer rule).

Why arb (python-flint 0.9) rather than mpmath: the cost of a 3-D row is
(outer nodes) x (middle nodes) closed-form evaluations, some 10^5-10^6.
arb's erfc at 220 bits takes 4-9 us against about 1 ms for mpmath's at 75
digits, and its arithmetic is 5-10x cheaper, so a row takes seconds to
minutes instead of an hour (first 41 rows: median 10 s, at most 129 s;
the tail and degenerate rows of the second round 10 s to 800 s, after the
condition-pass fix below). Two further gains: (1) arb tracks the rounding error of
every operation (ball radius), so the working precision need not be
padded blindly: PREC = 224 bits (67 digits), plus, in the closed-form axis,
log2(s/r) + log2(|m|/r) + 10 bits where the CDF difference cancels (as in
the mpmath generator); the final radius bounds the accumulated rounding
error (it does not bound the quadrature truncation, which the self-check
measures); (2) arb's exponent range is unbounded, so tails far below
1e-300 need nothing special. `flint.acb.integral` (rigorous) was not used:
nesting it needs the inner integral evaluated on complex balls covering
whole ellipses, which widens the bounds and costs far more than the
self-checked Gauss-Legendre scheme.

Self-check (every row): computed twice with the conditioning order of the
eigen-axes changed, (0, 1, 2) and (1, 2, 0), so every axis sits at another
level (other nodes, breakpoints and closed-form axis); a row is written
only if p, q and the gradient (norm-wise) agree to SELF_CHECK = 1e-45
relative, |p + q - 1| <= 1e-45, and the arb radius (rounding) of p, q and
the gradient is below 1e-50 relative. Failing rows are reported on stderr
and not written.

Condition numbers (printed to 6 digits; they only set the test tolerance):
as in the conditional generator, from a pass at COND_PREC = 96 bits (29
digits; the first 41 rows at 70, which cannot resolve the acceptance
threshold TOL x floor = 1e-26 and made the condition pass of tail rows
bisect without end), TOL 1e-14, 24/16 Gauss-Legendre nodes, with the Hessian H in g:
cond = (sum_i |g_i dp/dg_i| + |R dp/dR| + sum_ij |Sigma_ij| |H_ij| / 2) / p,
R dp/dR = -g . grad p - tr(Sigma H), and the same over q; the form (p or q)
chosen by a first pass for p and q only at TOL 1e-10.

Cases: the 3-D cases of covariance_reference_conditional.cases() (same
seed, same helpers: its make_case / spectrum and the polar generator's
rotation / covariance), in the order of priority() (one shape per
regime x ratio first, so a partial run covers every ratio and regime);
`p<k>` tasks: the k-th case of the polar generator's cases() (the inputs
of the 30-digit Imhof 3-D rows), compared with the 30-digit row of the
committed table that has the same inputs, if there is one.

Needs python-flint (0.9) and mpmath (for the eigenvectors, the shared
case helpers and the output format), e.g.
  PYTHONPATH=/tmp/venv-ref/lib/python3.11/site-packages /tmp/venv/bin/python ...

Usage: python3 covariance_reference_arb.py list   (the tasks, in order)
       python3 covariance_reference_arb.py run TASK... > part.csv
       (TASK: c<index into the conditional generator's cases()> or p<index
       into the polar generator's cases()>; no
       header; one line per row, flushed; stderr one report line per row;
       ROW_TIME_LIMIT=seconds skips slower rows)
"""
import math
import os
import signal
import sys
import time

import mpmath as mp
from flint import arb, ctx as flint_ctx

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
# case drawing and output format shared with the mpmath conditional generator
import covariance_reference_conditional as condgen  # noqa: E402

PREC = 224
TOL = arb("1e-30")
# a row whose self-check fails at TOL is recomputed (both orders) at this
RETRY_TOL = arb("1e-40")
# a row that passes the self-check but not the rounding-radius check (the
# p-tail row c270: orders agree to 1.5e-57, radius 1e-48 relative) is
# recomputed, both orders, at TOL and this precision
RETRY_PREC = 320
# 96 bits: the adaptive rule's smallest accepted difference is TOL x floor
# = 1e-14 x 1e-12 of the panel moduli (components that cancel, e.g. the
# Hessian's (y^2/l^2 - 1/l) terms), which 70 bits (noise ~1e-21) cannot
# resolve: the condition pass of the p-tail row c262 bisected without end
# at 70 bits (>15 min) and took 1.5 s at 95. The 41 rows of lines 192-232
# were made at 70 bits (env COND_PREC=70 reproduces them).
COND_PREC = int(os.environ.get("COND_PREC", "96"))
SELF_CHECK = arb("1e-45")
RADIUS_CHECK = arb("1e-50")
N_HI = 48
N_LO = 32
# the condition pass (70 bits, TOL 1e-14) needs far fewer nodes
COND_N_HI = 24
COND_N_LO = 16
KS = (0, 2, 8, 24)
ORDERS = [(0, 1, 2), (1, 2, 0)]

_GL = {}


def gl_nodes(n, prec):
    key = (n, prec)
    if key not in _GL:
        old = flint_ctx.prec
        flint_ctx.prec = prec + 20
        xs, ws = [], []
        for k in range(n):
            x, w = arb.legendre_p_root(n, k, weight=True)
            xs.append(x.mid())
            ws.append(w.mid())
        flint_ctx.prec = old
        _GL[key] = (xs, ws)
    return _GL[key]


class Ctx:
    def __init__(self, prec, hess, tol, use_q):
        self.prec = prec
        self.hess = hess
        self.tol = tol
        # None: check every component; True/False: p, q and the derivative
        # form that is used (q form if True); "pq": p and q only
        self.use_q = use_q
        self.r2 = 1 / arb(2).sqrt()
        self.rpi = 1 / (2 * arb.pi()).sqrt()
        nh, nl = (N_HI, N_LO) if prec >= 100 else (COND_N_HI, COND_N_LO)
        self.hi = gl_nodes(nh, prec)
        self.lo = gl_nodes(nl, prec)
        self.negl = prec * 0.6931 + 10
        self.evals = 0


def npdf(c, z):
    return c.rpi * (-z * z / 2).exp()


def log2f(x):
    """log2 |x| as a float for an arb of any magnitude (-inf for 0)."""
    if x.is_zero():
        return -math.inf
    man, exp = x.mid().man_exp()
    return math.log2(abs(int(man))) + int(exp) if abs(int(man)) > 0 else -math.inf


def innermost(c, r, m, s, lam):
    """The innermost axis in closed form over [-r, r]:
    (P, T, [dP], [dT]) and, with the Hessian, ([[d2P]], [[d2T]])."""
    c.evals += 1
    fr = float(r)
    if fr > 0:
        lr = math.log2(fr)
        fs, fm = abs(float(s)), abs(float(m))
        extra = 10 + max(0.0, math.log2(fs) - lr) + (max(0.0, math.log2(fm) - lr) if fm > 0 else 0.0)
    else:
        extra = 10 + max(0.0, log2f(s) - log2f(r)) + max(0.0, log2f(m) - log2f(r))
    old = flint_ctx.prec
    flint_ctx.prec = old + min(int(extra), 4000)
    try:
        u = (r - m) / s
        v = (-r - m) / s  # v < u
        fu_, fv_ = float(u), float(v)
        negl = c.negl
        if fv_ >= 0:
            qu = (u * c.r2).erfc() / 2 if (fu_ * fu_ - fv_ * fv_) / 2 < negl else arb(0)
            qv = (v * c.r2).erfc() / 2
            P = qv - qu
            T = qu + (1 - qv)
        elif fu_ <= 0:
            pu = (-u * c.r2).erfc() / 2
            pv = (-v * c.r2).erfc() / 2 if (fv_ * fv_ - fu_ * fu_) / 2 < negl else arb(0)
            P = pu - pv
            T = (1 - pu) + pv
        else:
            qu = (u * c.r2).erfc() / 2 if (fu_ * fu_ - fv_ * fv_) / 2 < negl else arb(0)
            pv = (-v * c.r2).erfc() / 2 if (fv_ * fv_ - fu_ * fu_) / 2 < negl else arb(0)
            T = qu + pv
            P = 1 - T
        fu, fv = npdf(c, u), npdf(c, v)
        d1 = (fv - fu) / s
        out = [P, T, [d1], [-d1]]
        if c.hess:
            d2 = (v * fv - u * fu) / (s * s)
            out += [[[d2]], [[-d2]]]
    finally:
        flint_ctx.prec = old
    # round back to the working precision
    out[0], out[1] = +out[0], +out[1]
    out[2] = [+out[2][0]]
    out[3] = [+out[3][0]]
    if c.hess:
        out[4] = [[+out[4][0][0]]]
        out[5] = [[+out[5][0][0]]]
    return out


def breakpoints(r, m, s):
    """Sharp features of the level over axes (m[0] outer) in y, inside (-r, r)."""
    pts = []
    fr = float(r)
    for k in KS:
        for sg in (1, -1):
            y = m[0] + sg * k * s[0]
            if -fr < float(y) < fr and -r < y < r:
                pts.append(y)
    if len(m) > 1:
        # where the inner chord radius sqrt(r^2 - y^2) equals the distance
        # of the inner mean from the inner axis origin plus j inner stds
        # (the inner probability's transitions); the conditional generator
        # also used every |m_inner| as a base, which in 3-D multiplies the
        # panels (up to ~100 at the outer level) for little gain
        dist = sum((x * x for x in m[1:]), arb(0)).sqrt()
        bases = [dist] if len(m) > 2 else [abs(m[1])]
        for sj in s[1:]:
            for base in bases:
                for k in KS:
                    for sg in (1, -1):
                        cc = base + sg * k * sj
                        if cc > 0 and cc < r:
                            y = (r * r - cc * cc).sqrt()
                            pts.append(y)
                            pts.append(-y)
    # dedupe (exact midpoints), order by value
    uniq = {}
    for y in pts:
        uniq[y.mid().str(60, radius=False)] = y.mid()
    return sorted(uniq.values(), key=lambda a: float(a))


def level(c, r, m, s, lam):
    """Axes m[0] (outer) ... m[-1] (innermost) over the ball of radius r."""
    k = len(m)
    if k == 1:
        return innermost(c, r, m[0], s[0], lam[0])
    hess = c.hess
    m0, s0, l0 = m[0], s[0], lam[0]
    rest = (m[1:], s[1:], lam[1:])

    def f(t):
        t2 = t * t
        y = r * t * (3 - t2) / 2
        jac = 3 * r * (1 - t2) / 2
        cr = r * (1 - t2) * (4 - t2).sqrt() / 2
        inner = level(c, cr, *rest)
        z = (y - m0) / s0
        w = jac * npdf(c, z) / s0
        fac = (y - m0) / l0
        P, T, gP, gT = inner[:4]
        wP, wT = w * P, w * T
        v = [wP, wT, wP * fac] + [w * x for x in gP] + [wT * fac] + [w * x for x in gT]
        if hess:
            HP, HT = inner[4:6]
            f2 = fac * fac - 1 / l0
            for HH, gg, base in ((HP, gP, wP), (HT, gT, wT)):
                v.append(base * f2)
                for j in range(k - 1):
                    v.append(w * fac * gg[j])
                for i in range(k - 1):
                    for j in range(i, k - 1):
                        v.append(w * HH[i][j])
        return v

    ts = [arb(-1)]
    for y in breakpoints(r, m, s):
        t = 2 * ((y / r).asin() / 3).sin()
        # a chord breakpoint within rounding of +-r (inner mean ~1e-16 off
        # its axis, j = 0: y = sqrt(r^2 - 1e-32)) has y/r overlapping +-1
        # and asin NaN; such a panel would have zero width: dropped
        if t.is_finite() and -1 < t < 1:
            ts.append(t)
    ts.append(arb(1))
    ng = k
    per = 1 + (k - 1) + (k - 1) * k // 2
    check = [0, 1]
    if c.use_q == "pq":
        pass
    elif c.use_q is not True:
        check += list(range(2, 2 + ng))
        if hess:
            check += list(range(2 + 2 * ng, 2 + 2 * ng + per))
    if c.use_q is not False and c.use_q != "pq":
        check += list(range(2 + ng, 2 + 2 * ng))
        if hess:
            check += list(range(2 + 2 * ng + per, 2 + 2 * ng + 2 * per))
    groups = [[0], [1], list(range(2, 2 + ng)), list(range(2 + ng, 2 + 2 * ng))]
    if hess:
        base = 2 + 2 * ng
        groups += [list(range(base, base + per)), list(range(base + per, base + 2 * per))]
    check = [[i for i in grp if i in check] for grp in groups]
    check = [grp for grp in check if grp]
    vals = adaptive(c, f, ts, check)
    P, T = vals[0], vals[1]
    gP = vals[2 : 2 + ng]
    gT = vals[2 + ng : 2 + 2 * ng]
    a = (r - m0) / s0
    b = (-r - m0) / s0
    T += (a * c.r2).erfc() / 2 + (-b * c.r2).erfc() / 2
    fa, fb = npdf(c, a), npdf(c, b)
    gT[0] += (fa - fb) / s0
    out = [P, T, gP, gT]
    if hess:
        pos = 2 + 2 * ng
        mats = []
        for form in range(2):
            seg = vals[pos + form * per : pos + (form + 1) * per]
            H = [[None] * k for _ in range(k)]
            H[0][0] = seg[0]
            for j in range(k - 1):
                H[0][j + 1] = H[j + 1][0] = seg[1 + j]
            idx = k
            for i in range(k - 1):
                for j in range(i, k - 1):
                    H[i + 1][j + 1] = H[j + 1][i + 1] = seg[idx]
                    idx += 1
            mats.append(H)
        mats[1][0][0] += (a * fa - b * fb) / (s0 * s0)
        out += mats
    return out


def gl2(c, f, a, b):
    """Gauss-Legendre with N_HI and N_LO nodes on [a, b] (the integrand
    evaluated N_HI + N_LO times; the two node sets are disjoint)."""
    mid, h = (a + b) / 2, (b - a) / 2
    out = []
    for xs, ws in (c.hi, c.lo):
        acc = None
        for x, w in zip(xs, ws):
            v = f(mid + h * x)
            wh = w * h
            if acc is None:
                acc = [wh * vi for vi in v]
            else:
                for i, vi in enumerate(v):
                    acc[i] += wh * vi
        out.append(acc)
    return out


def amid(x):
    return abs(x.mid())


def adaptive(c, f, edges, check):
    """Sum over the panels [edges[i], edges[i+1]] of the N_HI-node rule,
    each panel accepted when the N_HI- and N_LO-node rules agree to TOL of
    the level's running total (per component group, norm-wise; floor 1e-12
    of the running sum of panel moduli), else bisected. For an analytic
    integrand the error of the N_HI rule is about that difference to the
    power N_HI/N_LO = 1.5, i.e. ~1e-54 at TOL = 1e-36."""
    tol = c.tol
    floor = arb("1e-12")
    todo = [(edges[i], edges[i + 1], 0) for i in range(len(edges) - 1)]
    evald = [(lo, hi, d, gl2(c, f, lo, hi)) for lo, hi, d in todo]
    nc = len(evald[0][3][0])
    total = [sum((e[3][0][i] for e in evald), arb(0)) for i in range(nc)]
    mod = [sum((abs(e[3][0][i]) for e in evald), arb(0)) for i in range(nc)]
    out = [arb(0)] * nc
    stack = evald
    while stack:
        lo, hi, depth, (G, L) = stack.pop()
        ok = True
        for grp in check:
            err = max(amid(G[i] - L[i]) for i in grp)
            scale = max(max(amid(total[i]) for i in grp), floor * max(amid(mod[i]) for i in grp))
            if not (err <= tol * scale):
                ok = False
                break
        if ok:
            out = [o + x for o, x in zip(out, G)]
            continue
        if depth > 60:
            raise RuntimeError("adaptive quadrature did not converge")
        mid = (lo + hi) / 2
        left, right = gl2(c, f, lo, mid), gl2(c, f, mid, hi)
        for i in range(nc):
            total[i] += left[0][i] + right[0][i] - G[i]
            mod[i] += abs(left[0][i]) + abs(right[0][i]) - abs(G[i])
        stack.append((lo, mid, depth + 1, left))
        stack.append((mid, hi, depth + 1, right))
    return out


def to_arb(x):
    """mpmath mpf -> arb, exactly (binary), sign included."""
    sign, man, exp, _ = mp.mpf(x)._mpf_
    if man == 0:
        return arb(0)
    v = arb(int(man)) * arb(2) ** int(exp)
    return -v if sign else v


def eigen(S):
    """Eigenvalues E and eigenvectors (columns of V) of the double matrix S
    (the eigenvector fix: an earlier to_arb dropped the sign of negative
    entries, which both orders shared, so the self-check passed on wrong
    rows; the Rust test caught it);
    checked: |V diag(E) V' - S| and |V'V - I| below 2^-(prec - 12) (1e-60
    at the working precision; relative to max |S_ij|), else an error (the swapped-order self-check shares this
    decomposition, so it cannot catch an error here)."""
    n = len(S)
    if all(S[i][j] == 0 for i in range(n) for j in range(n) if i != j):
        E = [arb(S[i][i]) for i in range(n)]
        V = [[arb(float(i == j)) for j in range(n)] for i in range(n)]
        return E, V
    with mp.workdps(90):
        A = mp.matrix([[mp.mpf(S[i][j]) for j in range(n)] for i in range(n)])
        Em, Vm = mp.eigsy(A)
        E = [to_arb(Em[i]) for i in range(n)]
        V = [[to_arb(Vm[i, j]) for j in range(n)] for i in range(n)]
    smax = max(abs(arb(S[i][j])) for i in range(n) for j in range(n))
    eps = arb(2) ** -(min(flint_ctx.prec, 212) - 12)
    for i in range(n):
        for j in range(n):
            back = sum((V[i][k] * E[k] * V[j][k] for k in range(n)), arb(0))
            ortho = sum((V[k][i] * V[k][j] for k in range(n)), arb(0))
            if not (abs(back - arb(S[i][j])) < eps * smax and abs(ortho - (i == j)) < eps):
                raise RuntimeError(f"eigendecomposition check failed at {i},{j}")
    return E, V


def solve(g, S, R, order, hess, prec, tol, use_q):
    """p, q, grad (input frame), H (input frame) if hess, evaluations."""
    old = flint_ctx.prec
    flint_ctx.prec = prec
    try:
        n = len(g)
        E, V = eigen(S)
        gm = [sum((V[i][j] * arb(g[i]) for i in range(n)), arb(0)) for j in range(n)]
        m = [gm[j] for j in order]
        lam = [E[j] for j in order]
        s = [x.sqrt() for x in lam]
        c = Ctx(prec, hess, tol, use_q)
        res = level(c, arb(R), m, s, lam)
        P, T, gP, gT = res[:4]
        if use_q is None or use_q == "pq":
            use_q = bool(T.mid() < P.mid())
        gm_axes = [-x for x in gT] if use_q else gP
        ge = [None] * n
        for pos, j in enumerate(order):
            ge[j] = gm_axes[pos]
        grad = [sum((V[i][j] * ge[j] for j in range(n)), arb(0)) for i in range(n)]
        H = None
        if hess:
            Hm = res[5] if use_q else res[4]
            sign = -1 if use_q else 1
            He = [[None] * n for _ in range(n)]
            for a, ja in enumerate(order):
                for b, jb in enumerate(order):
                    He[ja][jb] = sign * Hm[a][b]
            H = [
                [sum((V[i][a] * He[a][b] * V[j][b] for a in range(n) for b in range(n)), arb(0)) for j in range(n)]
                for i in range(n)
            ]
        return P, T, grad, H, c.evals
    finally:
        flint_ctx.prec = old


def conds(g, S, R):
    n = len(g)
    p, q, _, _, _ = solve(g, S, R, ORDERS[0], False, COND_PREC, arb("1e-10"), "pq")
    use_q = bool(q.mid() < p.mid())
    p, q, grad, H, _ = solve(g, S, R, ORDERS[0], True, COND_PREC, arb("1e-14"), use_q)
    old = flint_ctx.prec
    flint_ctx.prec = COND_PREC
    try:
        gg = [arb(x) for x in g]
        dot = sum((gg[i] * grad[i] for i in range(n)), arb(0))
        trSH = sum((arb(S[i][j]) * H[j][i] for i in range(n) for j in range(n)), arb(0))
        rdr = -dot - trSH
        sens = sum((abs(gg[i] * grad[i]) for i in range(n)), arb(0)) + abs(rdr)
        sens += sum((abs(arb(S[i][j])) * abs(H[i][j]) / 2 for i in range(n) for j in range(n)), arb(0))
        return (sens / p).mid(), (sens / q).mid(), use_q
    finally:
        flint_ctx.prec = old


def rel(a, b):
    a, b = a.mid(), b.mid()
    if a == b:
        return arb(0)
    return abs(a - b) / max(abs(a), abs(b))


def relrad(x):
    if x.is_zero() and x.rad() == 0:
        return arb(0)
    return x.rad() / abs(x.mid()) if not x.mid().is_zero() else arb("inf")


def values(g, S, R, use_q, tol):
    o1, o2 = ORDERS
    p1, q1, g1, _, e1 = solve(g, S, R, o1, False, PREC, tol, use_q)
    p2, q2, g2, _, e2 = solve(g, S, R, o2, False, PREC, tol, use_q)
    old = flint_ctx.prec
    flint_ctx.prec = PREC
    try:
        gn = sum((x.mid() ** 2 for x in g1), arb(0)).sqrt()
        dg = sum(((a.mid() - b.mid()) ** 2 for a, b in zip(g1, g2)), arb(0)).sqrt()
        grad_rad = sum((x.rad() ** 2 for x in g1), arb(0)).sqrt()
        checks = {
            "p": rel(p1, p2),
            "q": rel(q1, q2),
            "grad": dg / gn if not gn.is_zero() else dg,
            "p+q-1": abs((p1 + q1 - 1).mid()),
        }
        radii = {
            "p": relrad(p1),
            "q": relrad(q1),
            "grad": grad_rad / gn if not gn.is_zero() else grad_rad,
        }
    finally:
        flint_ctx.prec = old
    return p1, q1, g1, checks, radii, (e1, e2)


def to_mpf(x):
    man, exp = x.mid().man_exp()
    return mp.ldexp(mp.mpf(int(man)), int(exp))


def fmt(x):
    with mp.workprec(PREC + 40):
        v = to_mpf(x)
        return condgen.fmt(v)


def row(case):
    n, g, S, R, ratio, regime = case
    global PREC
    cp, cq, use_q = conds(g, S, R)
    base = PREC
    tol = TOL
    try:
        p, q, grad, checks, radii, evals = values(g, S, R, use_q, tol)
        if not passed(checks, radii):
            if all(bool(v <= SELF_CHECK) for v in checks.values()):
                # only arb's rounding radius is over RADIUS_CHECK (both
                # orders agree): recompute both orders at RETRY_PREC bits
                PREC = RETRY_PREC
            else:
                tol = RETRY_TOL
            p, q, grad, checks, radii, evals = values(g, S, R, use_q, tol)
        prec = PREC
    finally:
        PREC = base
    evals = (evals, prec)
    with mp.workprec(200):
        cpm, cqm = to_mpf(cp), to_mpf(cq)
        cells = [
            str(n),
            ";".join(repr(x) for x in g),
            ";".join(repr(S[i][j]) for i in range(n) for j in range(n)),
            repr(R),
            fmt(p),
            fmt(q),
            ";".join(fmt(x) for x in grad),
            mp.nstr(cpm, 6),
            mp.nstr(cqm, 6),
            f"{ratio:.10g}" if isinstance(ratio, float) else str(ratio),
            regime,
        ]
    return ",".join(cells), checks, radii, (tol, evals), (p, q, grad)


def passed(checks, radii):
    return all(bool(v <= SELF_CHECK) for v in checks.values()) and all(
        bool(v <= RADIUS_CHECK) for v in radii.values()
    )


# ---------------------------------------------------------------- tasks

RATIO_ORDER = [1.0, 1.0 + 1e-8, 10.0, 1e2, 1e4, 1e6]


def conditional_3d():
    """(index, case) of the 3-D cases of the conditional generator."""
    return [(i, c) for i, c in enumerate(condgen.cases()) if c[0] == 3]


def thirty_digit_rows():
    """The 30-digit 3-D rows of the committed table, by their input cells."""
    out = {}
    with open(os.path.join(HERE, "covariance_reference.csv")) as fh:
        for line in fh.read().splitlines()[1:]:
            cells = line.split(",")
            if cells[0] == "3" and len(cells[4].split("e")[0].lstrip("-")) <= 40:
                out[tuple(cells[1:4])] = cells
    return out


def polar_case(k):
    """The k-th case of the polar generator (`covariance_reference.cases()`),
    whose 3-D inputs the 30-digit Imhof rows use."""
    return condgen.polar.cases()[k]


def input_cells(case):
    n, g, S, R = case[:4]
    return (
        ";".join(repr(x) for x in g),
        ";".join(repr(S[i][j]) for i in range(n) for j in range(n)),
        repr(R),
    )


def priority():
    """Task names in the order run: round k = 0, 1, ... takes, for every
    regime, the ratio (k + regime index)-th of RATIO_PRIORITY (the shape
    1big / 2big / distinct cycling with k), so a partial run covers every
    regime and every ratio; the degenerate cases in rounds 0, 2, 4; then
    c177 and the rest."""
    ratio_priority = [1e4, 1e6, 1.0, 10.0, 1e2, 1.0 + 1e-8]
    by = {}
    for i, c in conditional_3d():
        by.setdefault((c[5], c[4] if c[5] != "degenerate" else None), []).append(i)
    regimes = condgen.REGIMES
    out = []
    for k in range(6):
        for ri, regime in enumerate(regimes):
            if regime == "degenerate":
                if k % 2 == 0:
                    out.append(by[(regime, None)][k // 2])
                continue
            ratio = ratio_priority[(k + ri) % 6]
            idx = by[(regime, ratio)]
            out.append(idx[(k // 3 + ri) % len(idx)])
    rest = [i for i, _ in conditional_3d() if i not in out]
    return [f"c{i}" for i in out + rest]


def task_case(name):
    if name.startswith("c"):
        return condgen.cases()[int(name[1:])], None
    case = polar_case(int(name[1:]))
    return case, thirty_digit_rows().get(input_cells(case))


def main(argv):
    if argv[1] == "list":
        cs = condgen.cases()
        for name in priority():
            c = cs[int(name[1:])]
            print(name, c[4], c[5], c[3])
        return
    assert argv[1] == "run"
    limit = int(os.environ.get("ROW_TIME_LIMIT", "0"))

    def alarm(signum, frame):
        raise TimeoutError(f"over {limit} s")

    signal.signal(signal.SIGALRM, alarm)
    for name in argv[2:]:
        case, imhof = task_case(name)
        t0 = time.time()
        try:
            signal.alarm(limit)
            line, checks, radii, evals, vals = row(case)
            signal.alarm(0)
        except Exception as e:  # noqa: BLE001
            signal.alarm(0)
            print(f"{name} {case}: FAILED {e!r}", file=sys.stderr, flush=True)
            continue
        ok = passed(checks, radii)
        tol, (evals, prec) = evals
        extra = ""
        if imhof is not None:
            with mp.workprec(PREC):
                d = []
                for col, val in ((4, vals[0]), (5, vals[1])):
                    ref = mp.mpf(imhof[col])
                    d.append(abs(to_mpf(val) - ref) / abs(ref) if ref != 0 else abs(to_mpf(val)))
                gref = [mp.mpf(x) for x in imhof[6].split(";")]
                gv = [to_mpf(x) for x in vals[2]]
                d.append(mp.sqrt(sum((a - b) ** 2 for a, b in zip(gv, gref))) / mp.sqrt(sum(b * b for b in gref)))
                extra = " imhof p {} q {} grad {} cond {} {}".format(
                    *(mp.nstr(x, 2) for x in d), imhof[7], imhof[8]
                )
        print(
            f"{name} n=3 {case[5]} ratio {case[4]:g}: {time.time() - t0:.1f} s, TOL {float(tol):.0e}, {prec} bits, evals {evals[0]}+{evals[1]}, "
            + " ".join(f"{k} {float(v):.1e}" for k, v in checks.items())
            + " radius "
            + " ".join(f"{k} {float(v):.1e}" for k, v in radii.items())
            + extra
            + (" ok" if ok else " SELF-CHECK FAILED"),
            file=sys.stderr,
            flush=True,
        )
        if ok:
            print(line, flush=True)


if __name__ == "__main__":
    main(sys.argv)
