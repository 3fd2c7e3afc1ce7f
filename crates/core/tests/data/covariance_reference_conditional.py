#!/usr/bin/env python3
"""50-digit reference table for `collision_probability_cov2/3` (pnf-core):
conditional integration in the eigenbasis of Sigma, self-checked.

In the eigenbasis of Sigma = V diag(l) V' (mpmath `eigsy` of the double
entries, at the working precision) X = V Y with independent
Y_j ~ N(m_j, l_j), m = V'g, and |X| = |Y|. Condition on the axes one at a
time: with r_0 = R and r_(k+1) = sqrt(r_k^2 - y_k^2),

  p = int_{-r_0}^{r_0} phi_0(y_0) int_{-r_1}^{r_1} phi_1(y_1) ...
        [Phi((r_last - m_last)/s_last) - Phi((-r_last - m_last)/s_last)]

(the innermost axis in closed form). The complement q is its own
positive-terms integral, never 1 - p: at every level

  T_k(r) = M_k(r) + int_{-r}^{r} phi_k(y) T_(k+1)(sqrt(r^2 - y^2)) dy,
  M_k(r) = Q((r - m_k)/s_k) + Phi((-r - m_k)/s_k)   (mass with |y_k| > r),

and the innermost T is the two normal tails. The gradient and the Hessian
(in m) are integrals of the differentiated integrand: a factor
(y_k - m_k)/l_k (and (y_k - m_k)^2/l_k^2 - 1/l_k) for an outer axis,
closed-form derivatives of Phi for the innermost. They are carried in two
forms, differentiating the p-integrand and (with the derivatives of M_k)
the q-integrand; the form of the smaller of p and q is the one without
cancellation and is the one used (grad p = -grad q). grad_g = V grad_m,
H_g = V H_m V'.

Quadrature (vector-valued, all components at once; mpmath arithmetic):
y = r (3t - t^3)/2 on t in [-1, 1] makes the integrand analytic at the
chord ends (r^2 - y^2 = r^2 (1 - t^2)^2 (4 - t^2)/4, dy = 3r(1 - t^2)/2 dt);
breakpoints at the integrand's sharp features (y = m_k + j s_k,
j in {0, +-2, +-8, +-24}, clipped to [-r, r], and the y where
the inner radius sqrt(r^2 - y^2) equals |m_inner| + j s_inner for each inner
axis), then adaptive Gauss-Legendre (NODES points; a panel is accepted when
its value and the sum of its halves agree to TOL of the level's total,
for p and q each, for the gradient and the Hessian norm-wise (max norm), with a floor of 1e-12 of the sum of panel moduli for
components that cancel; both updated as panels are refined). Working precision DPS = 75 digits (mpmath with
the gmpy2 backend); mpmath's exponent range is unbounded, so tails to
1e-300 and below need no extra digits (every difference of normal CDFs is
taken in the erfc form without cancellation).

Self-check (every row): the values are computed twice, with the
conditioning order of the eigen-axes changed ((0, 1) and (1, 0) in 2-D,
(0, 1, 2) and (1, 2, 0) in 3-D, so every axis sits at another level), and a
row is written only if p, q and the gradient (norm-wise) agree to
SELF_CHECK = 1e-45 relative and |p + q - 1| <= 1e-45. Rows that fail are
reported on stderr and not written.

Condition numbers (3 significant digits are enough): a second pass at 20
digits and TOL = 1e-14 with the Hessian H (in g),

  cond = (sum_i |g_i dp/dg_i| + |R dp/dR| + sum_ij |Sigma_ij| |H_ij| / 2) / p

(dp/dSigma_ij = H_ij / 2 by the heat equation, as in the other generators)
and the same over q, where R dp/dR = -g . grad p - tr(Sigma H) exactly
(p is invariant under g -> t g, Sigma -> t^2 Sigma, R -> t R).

Values printed to 50 significant digits. Deterministic (seeded cases).

Cost: 2-D median 2 s per row (both orders and the condition pass, one
core, 75 digits); 3-D about one inner 2-D quadrature per second at every
outer node, i.e. half an hour or more per row (none computed yet).

Usage: python3 covariance_reference_conditional.py [first [last]] > part.csv
       (rows first..last-1 of cases(), header only when first == 0;
       ROW_TIME_LIMIT=seconds skips, and reports on stderr, slower rows).
       The committed table: rows 148..176 (the former polar inputs, lines
       2-30), then 0..147, then the 3-D rows of covariance_reference_imhof.py.
"""
import math
import os
import random
import signal
import sys
import time

import mpmath as mp

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
# The case-drawing helpers (not the integration) are shared with the polar
# generator, so both draw the same kind of rotations and matrices.
import covariance_reference as polar  # noqa: E402
from covariance_reference import covariance, rotation  # noqa: E402

DPS = 75
TOL = mp.mpf(10) ** -62
SELF_CHECK = mp.mpf(10) ** -45
NODES = 24
DIGITS = 50
KS = (0, 2, 8, 24)

_GL_CACHE = {}


def gl_nodes(n):
    key = (n, mp.mp.prec)
    if key not in _GL_CACHE:
        xs, ws = [], []
        for k in range(1, n + 1):
            x = mp.cos(mp.pi * (k - mp.mpf(1) / 4) / (n + mp.mpf(1) / 2))
            for _ in range(100):
                p0, p1 = mp.mpf(1), x
                for j in range(2, n + 1):
                    p0, p1 = p1, ((2 * j - 1) * x * p1 - (j - 1) * p0) / j
                dp = n * (x * p1 - p0) / (x * x - 1)
                dx = p1 / dp
                x -= dx
                if abs(dx) < mp.mpf(2) ** (-mp.mp.prec + 4):
                    break
            xs.append(x)
            ws.append(2 / ((1 - x * x) * dp * dp))
        _GL_CACHE[key] = (xs, ws)
    return _GL_CACHE[key]


class Ctx:
    def __init__(self, hess, tol, use_q=None):
        self.hess = hess
        self.tol = tol
        # None: check every component; True/False: check p, q and only the
        # derivative form that is used (q form if True); "pq": p and q only
        self.use_q = use_q
        self.r2 = 1 / mp.sqrt(2)
        self.rpi = 1 / mp.sqrt(2 * mp.pi)
        self.xs, self.ws = gl_nodes(NODES)


def npdf(ctx, z):
    return ctx.rpi * mp.exp(-z * z / 2)


def erfc(x):
    """erfc(x) to the working precision. mpmath's own is slow (about 1 ms
    at 75 digits) for 3 < x < 20, so: 1 - erf(x) at 1.45 x^2 extra bits for
    0.5 <= x < 3.5, and for 3.5 <= x <= 40 Laplace's continued fraction
    erfc(x) = exp(-x^2)/sqrt(pi) / (x + (1/2)/(x + 1/(x + (3/2)/(x + ...))))
    evaluated backwards in fixed-point integers with 8 ln(2^prec)/x + 20
    terms (measured: 1e-76 at 75 digits for x = 3.5 ... 40 with half that)."""
    if 0.5 <= x < 3.5:
        with mp.extraprec(int(x * x * 1.45) + 10):
            return 1 - mp.erf(x)
    if x < 3.5 or x > 40:
        return mp.erfc(x)
    P = mp.mp.prec + 20
    n = int(P * 0.6931 * 8 / float(x)) + 20
    X = int(mp.ldexp(x, P))
    t = X
    sh = 2 * P - 1
    for k in range(n, 0, -1):
        t = X + (k << sh) // t
    with mp.extraprec(10):
        return mp.exp(-x * x) / (mp.sqrt(mp.pi) * mp.ldexp(mp.mpf(t), -P))


def innermost(ctx, r, m, s, lam):
    """Axis in closed form over [-r, r]: (P, T, [dP], [dT], [[d2P]], [[d2T]]).
    Two erfc calls, each CDF taken on the side where it is below 1/2. P and
    dP are differences that cancel where the chord is short (u - v = 2r/s
    small, and u, v carry the rounding of m): computed with
    log2(s/r) + log2(|m|/r) + 10 extra bits there."""
    extra = 10 + max(0, mp.mag(s) - mp.mag(r)) + max(0, mp.mag(m) - mp.mag(r))
    with mp.extraprec(min(extra, 4000)):
        out = _innermost(ctx, r, m, s)
    return [+out[0], +out[1], [+out[2][0]], [+out[3][0]]] + (
        [[[+out[4][0][0]]], [[+out[5][0][0]]]] if ctx.hess else []
    )


def _innermost(ctx, r, m, s):
    u = (r - m) / s
    v = (-r - m) / s  # v < u
    # the CDF with the larger |argument| is skipped (0) where it is below
    # 2^-(prec + 10) of the other: it cannot change P or T
    negl = mp.mp.prec * 0.6931 + 10
    if v >= 0:
        qu = erfc(u * ctx.r2) / 2 if (u * u - v * v) / 2 < negl else 0  # Q(u)
        qv = erfc(v * ctx.r2) / 2  # Q(v)
        P = qv - qu
        T = qu + (1 - qv)
    elif u <= 0:
        pu = erfc(-u * ctx.r2) / 2  # Phi(u)
        pv = erfc(-v * ctx.r2) / 2 if (v * v - u * u) / 2 < negl else 0  # Phi(v)
        P = pu - pv
        T = (1 - pu) + pv
    else:
        qu = erfc(u * ctx.r2) / 2 if (u * u - v * v) / 2 < negl else 0
        pv = erfc(-v * ctx.r2) / 2 if (v * v - u * u) / 2 < negl else 0
        T = qu + pv
        P = 1 - T
    fu, fv = npdf(ctx, u), npdf(ctx, v)
    d1 = (fv - fu) / s
    out = [P, T, [d1], [-d1]]
    if ctx.hess:
        d2 = (v * fv - u * fu) / (s * s)
        out += [[[d2]], [[-d2]]]
    return out


def flatten(res, k, hess):
    P, T, gP, gT = res[:4]
    v = [P, T] + gP + gT
    if hess:
        for H in res[4:6]:
            v += [H[i][j] for i in range(k) for j in range(i, k)]
    return v


def breakpoints(r, m, s, lam):
    """Sharp features of the level over axes (m[0] outer) in y, inside (-r, r)."""
    pts = set()
    for k in KS:
        for sg in (1, -1):
            y = m[0] + sg * k * s[0]
            if -r < y < r:
                pts.add(y)
    if len(m) > 1:
        dist = mp.sqrt(sum(x * x for x in m[1:]))
        for sj in s[1:]:
            for base in set([dist] + [abs(x) for x in m[1:]]):
                for k in KS:
                    for sg in (1, -1):
                        c = base + sg * k * sj
                        if 0 < c < r:
                            y = mp.sqrt(r * r - c * c)
                            pts.add(y)
                            pts.add(-y)
    return sorted(pts)


def level(ctx, r, m, s, lam):
    """Axes m[0] (outer) ... m[-1] (innermost) over the ball of radius r."""
    k = len(m)
    if k == 1:
        return innermost(ctx, r, m[0], s[0], lam[0])
    hess = ctx.hess
    m0, s0, l0 = m[0], s[0], lam[0]
    rest = (m[1:], s[1:], lam[1:])

    def f(t):
        t2 = t * t
        y = r * t * (3 - t2) / 2
        jac = 3 * r * (1 - t2) / 2
        c = r * (1 - t2) * mp.sqrt(4 - t2) / 2
        inner = level(ctx, c, *rest)
        z = (y - m0) / s0
        w = jac * npdf(ctx, z) / s0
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

    # breakpoints y -> t = 2 sin(asin(y/r)/3)
    ts = [mp.mpf(-1)]
    for y in breakpoints(r, m, s, lam):
        ts.append(2 * mp.sin(mp.asin(y / r) / 3))
    ts.append(mp.mpf(1))
    ng = k
    per = 1 + (k - 1) + (k - 1) * k // 2
    check = [0, 1]
    if ctx.use_q == "pq":
        pass
    elif ctx.use_q is not True:
        check += list(range(2, 2 + ng))
        if hess:
            check += list(range(2 + 2 * ng, 2 + 2 * ng + per))
    if ctx.use_q is not False and ctx.use_q != "pq":
        check += list(range(2 + ng, 2 + 2 * ng))
        if hess:
            check += list(range(2 + 2 * ng + per, 2 + 2 * ng + 2 * per))
    # components judged together (norm-wise, like the self-check): the
    # gradient of each form, the Hessian of each form
    groups = [[0], [1], list(range(2, 2 + ng)), list(range(2 + ng, 2 + 2 * ng))]
    if hess:
        base = 2 + 2 * ng
        groups += [list(range(base, base + per)), list(range(base + per, base + 2 * per))]
    check = [[i for i in grp if i in check] for grp in groups]
    check = [grp for grp in check if grp]
    vals = adaptive(ctx, f, ts, check)
    P, T = vals[0], vals[1]
    gP = vals[2 : 2 + ng]
    gT = vals[2 + ng : 2 + 2 * ng]
    # mass outside |y_0| <= r, and its derivatives (q form only)
    a = (r - m0) / s0
    b = (-r - m0) / s0
    T += erfc(a * ctx.r2) / 2 + erfc(-b * ctx.r2) / 2
    fa, fb = npdf(ctx, a), npdf(ctx, b)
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


def gl(ctx, f, a, b):
    c, h = (a + b) / 2, (b - a) / 2
    acc = None
    for x, w in zip(ctx.xs, ctx.ws):
        v = f(c + h * x)
        wh = w * h
        if acc is None:
            acc = [wh * vi for vi in v]
        else:
            for i, vi in enumerate(v):
                acc[i] += wh * vi
    return acc


def adaptive(ctx, f, edges, check):
    coarse = [gl(ctx, f, edges[i], edges[i + 1]) for i in range(len(edges) - 1)]
    nc = len(coarse[0])
    # running estimates of the total and of the sum of panel moduli (the
    # scale the tolerance is relative to), updated as panels are refined
    total = [sum(c[i] for c in coarse) for i in range(nc)]
    mod = [sum(abs(c[i]) for c in coarse) for i in range(nc)]
    tol = ctx.tol
    floor = mp.mpf("1e-12")
    out = [mp.mpf(0)] * nc
    stack = [(edges[i], edges[i + 1], coarse[i], 0) for i in range(len(coarse))]
    while stack:
        lo, hi, whole, depth = stack.pop()
        mid = (lo + hi) / 2
        left, right = gl(ctx, f, lo, mid), gl(ctx, f, mid, hi)
        fine = [x + y for x, y in zip(left, right)]
        for i in range(nc):
            total[i] += fine[i] - whole[i]
            mod[i] += abs(left[i]) + abs(right[i]) - abs(whole[i])
        if all(
            max(abs(fine[i] - whole[i]) for i in grp)
            <= tol * max(max(abs(total[i]) for i in grp), floor * max(mod[i] for i in grp))
            for grp in check
        ):
            out = [o + fi for o, fi in zip(out, fine)]
        else:
            if depth > 60:
                raise RuntimeError("adaptive quadrature did not converge")
            stack.append((lo, mid, left, depth + 1))
            stack.append((mid, hi, right, depth + 1))
    return out


def solve(g, S, R, order, hess, dps, tol, use_q=None):
    """p, q, grad (input frame), and H (input frame) if hess."""
    with mp.workdps(dps):
        n = len(g)
        A = mp.matrix([[mp.mpf(S[i][j]) for j in range(n)] for i in range(n)])
        if all(S[i][j] == 0 for i in range(n) for j in range(n) if i != j):
            E = [A[i, i] for i in range(n)]
            V = mp.eye(n)
        else:
            E, V = mp.eigsy(A)
            E = [E[i] for i in range(n)]
        gm = [sum(V[i, j] * mp.mpf(g[i]) for i in range(n)) for j in range(n)]
        m = [gm[j] for j in order]
        lam = [E[j] for j in order]
        s = [mp.sqrt(x) for x in lam]
        ctx = Ctx(hess, tol, use_q)
        res = level(ctx, mp.mpf(R), m, s, lam)
        P, T, gP, gT = res[:4]
        if use_q is None or use_q == "pq":
            use_q = T < P
        gm_axes = [-x for x in gT] if use_q else gP
        # back to eigen-axis numbering, then to the input frame
        ge = [None] * n
        for pos, j in enumerate(order):
            ge[j] = gm_axes[pos]
        grad = [sum(V[i, j] * ge[j] for j in range(n)) for i in range(n)]
        H = None
        if hess:
            Hm = res[5] if use_q else res[4]
            sign = -1 if use_q else 1
            He = [[None] * n for _ in range(n)]
            for a, ja in enumerate(order):
                for b, jb in enumerate(order):
                    He[ja][jb] = sign * Hm[a][b]
            H = [
                [sum(V[i, a] * He[a][b] * V[j, b] for a in range(n) for b in range(n)) for j in range(n)]
                for i in range(n)
            ]
        return +P, +T, grad, H


ORDERS = {2: [(0, 1), (1, 0)], 3: [(0, 1, 2), (1, 2, 0)]}


def conds(g, S, R):
    """cond_p, cond_q and whether q < p (at 20 digits: first p and q to
    1e-10, then the derivatives in the form without cancellation)."""
    n = len(g)
    p, q, _, _ = solve(g, S, R, ORDERS[n][0], False, 20, mp.mpf(10) ** -10, "pq")
    use_q = bool(q < p)
    p, q, grad, H = solve(g, S, R, ORDERS[n][0], True, 20, mp.mpf(10) ** -14, use_q)
    with mp.workdps(20):
        gg = [mp.mpf(x) for x in g]
        dot = sum(gg[i] * grad[i] for i in range(n))
        trSH = sum(mp.mpf(S[i][j]) * H[j][i] for i in range(n) for j in range(n))
        rdr = -dot - trSH
        sens = sum(abs(gg[i] * grad[i]) for i in range(n)) + abs(rdr)
        sens += sum(abs(mp.mpf(S[i][j])) * abs(H[i][j]) / 2 for i in range(n) for j in range(n))
        return sens / p, sens / q, use_q


def rel(a, b):
    if a == b:
        return mp.mpf(0)
    return abs(a - b) / max(abs(a), abs(b))


def values(g, S, R, use_q):
    """p, q, grad and the self-check discrepancies (at DPS); the gradient
    from the q form if use_q (q < p), else from the p form."""
    n = len(g)
    o1, o2 = ORDERS[n]
    p1, q1, g1, _ = solve(g, S, R, o1, False, DPS, TOL, use_q)
    p2, q2, g2, _ = solve(g, S, R, o2, False, DPS, TOL, use_q)
    with mp.workdps(DPS):
        gn = mp.sqrt(sum(x * x for x in g1))
        dg = mp.sqrt(sum((a - b) ** 2 for a, b in zip(g1, g2)))
        checks = {
            "p": rel(p1, p2),
            "q": rel(q1, q2),
            "grad": dg / gn if gn > 0 else dg,
            "p+q-1": abs(p1 + q1 - 1),
        }
    return p1, q1, g1, checks


# ---------------------------------------------------------------- cases


RATIOS = [1.0, 1.0 + 1e-8, 10.0, 1e2, 1e4, 1e6]
REGIMES = [
    "deep-inside",
    "inside",
    "near-boundary",
    "at-boundary",
    "outside",
    "far-outside",
    "p-tail",
    "q-tail",
    "degenerate",
]
# exact unit vectors (Pythagorean), for offsets at distance exactly R
UNIT2 = [(0.6, 0.8), (-0.8, 0.6), (5 / 13, -12 / 13), (1.0, 0.0)]
UNIT3 = [(1, 2, 2), (2, 3, 6), (2, -6, 9), (4, 4, 7)]


def spectrum(n, ratio, shape, smin2):
    if n == 2:
        return [smin2, smin2 * ratio]
    if shape == "1big":
        return [smin2, smin2, smin2 * ratio]
    if shape == "2big":
        return [smin2, smin2 * ratio, smin2 * ratio]
    return [smin2, smin2 * math.sqrt(ratio), smin2 * ratio]


def make_case(n, ratio, regime, rng, shape):
    R = float(rng.choice([0.5, 1.0, 1.5, 2.0, 3.0, 5.0]))
    iso = ratio == 1.0
    rot = (
        [[float(i == j) for j in range(n)] for i in range(n)]
        if (iso or rng.random() < 0.15)
        else rotation(n, rng)
    )
    smin = R * 10 ** rng.uniform(-2, 1)
    if regime == "degenerate":
        smin = R * 1e-6
        ratio = 10 ** rng.uniform(8, 12)  # largest std between 0.01 R and 1 R
    lam = spectrum(n, ratio, shape, smin * smin)
    if regime == "degenerate":
        lam = [R * R * 1e-12] + [x for x in lam[1:]]
    smax = math.sqrt(max(lam))
    direction = [rng.gauss(0, 1) for _ in range(n)]
    dn = math.sqrt(sum(x * x for x in direction))
    direction = [x / dn for x in direction]
    d = None
    if regime == "deep-inside":
        d = R * rng.uniform(0.001, 0.2)
    elif regime == "inside":
        d = R * rng.uniform(0.2, 0.9)
    elif regime == "near-boundary":
        d = R * (1 + rng.uniform(-1e-3, 1e-3))
    elif regime == "at-boundary":
        units = UNIT2 if n == 2 else UNIT3
        u = rng.choice(units)
        if n == 3:
            k = math.sqrt(sum(x * x for x in u))
            u = [x / k for x in u]
            # R a multiple of the Pythagorean norm so that g is exact
            R = float(k) * rng.choice([0.25, 0.5, 1.0])
            g = [float(R * x) for x in u]
        else:
            g = [float(R * x) for x in u]
        smin = R * 10 ** rng.uniform(-2, 1)
        lam = spectrum(n, ratio, shape, smin * smin)
    elif regime == "outside":
        d = R * rng.uniform(1.05, 3.0)
    elif regime == "far-outside":
        d = R * rng.uniform(5.0, 20.0)
    elif regime == "p-tail":
        # along the thinnest eigen-axis, z thinnest stds beyond the surface
        smin = R * 10 ** rng.uniform(-2, -0.5)
        lam = spectrum(n, ratio, shape, smin * smin)
        z = rng.uniform(10.0, 37.0)
        d = R + z * smin
        direction = [rot[i][0] for i in range(n)]
    elif regime == "q-tail":
        # the ball covers the mean by z largest stds in every direction
        dfrac = rng.uniform(0.0, 0.5)
        z = rng.uniform(10.0, 37.0)
        smax_t = R * (1 - dfrac) / z
        lam = [x * (smax_t / smax) ** 2 for x in lam]
        d = R * dfrac + R * 1e-3
    elif regime == "degenerate":
        d = R * rng.uniform(0.1, 1.5)
    if d is not None:
        g = [float(d * x) for x in direction]
    return (n, g, covariance(n, lam, rot), float(R), ratio, regime)


def cases():
    """2-D: every regime x ratio three times, the 30-digit polar rows'
    inputs (covariance_reference.cases(), first 29), a deep-inside case with
    a large ball; then 3-D (see THREE_D)."""
    rng = random.Random(20261219)
    out = []
    for rep in range(3):
        for regime in REGIMES:
            for ratio in RATIOS if regime != "degenerate" else [1e10]:
                out.append(make_case(2, ratio, regime, rng, "-"))
    out.append((2, [30.0, 0.0], [[1.0, 0.0], [0.0, 2.0]], 50.0, 2.0, "q-tail"))
    out += [c for c in polar.cases() if c[0] == 2][:29]
    # 3-D
    out.append(
        (3, [30.0, 0.0, 0.0], [[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 3.0]], 50.0, 3.0, "q-tail")
    )
    rng3 = random.Random(20261220)
    for regime in REGIMES:
        for ratio in RATIOS if regime != "degenerate" else [1e10]:
            for shape in ["1big", "2big", "distinct"]:
                if ratio in (1.0, 1.0 + 1e-8) and shape != "distinct":
                    continue
                out.append(make_case(3, ratio, regime, rng3, shape))
    return out


def fmt(x):
    return mp.nstr(x, DIGITS, min_fixed=1, max_fixed=0) if x != 0 else "0.0"


def row(case):
    n, g, S, R, ratio, regime = case
    cp, cq, use_q = conds(g, S, R)
    p, q, grad, checks = values(g, S, R, use_q)
    cells = [
        str(n),
        ";".join(repr(x) for x in g),
        ";".join(repr(S[i][j]) for i in range(n) for j in range(n)),
        repr(R),
        fmt(p),
        fmt(q),
        ";".join(fmt(x) for x in grad),
        mp.nstr(cp, 6),
        mp.nstr(cq, 6),
        f"{ratio:.10g}",
        regime,
    ]
    return ",".join(cells), checks


HEADER = "n,offset,covariance,radius,p,q,gradient,cond_p,cond_q,ratio,regime"


def main(argv):
    todo = cases()
    first = int(argv[1]) if len(argv) > 1 else 0
    last = int(argv[2]) if len(argv) > 2 else len(todo)
    if first == 0:
        print(HEADER, flush=True)
    limit = int(os.environ.get("ROW_TIME_LIMIT", "0"))  # seconds, 0: none

    def alarm(signum, frame):
        raise TimeoutError(f"over {limit} s")

    signal.signal(signal.SIGALRM, alarm)
    for i in range(first, min(last, len(todo))):
        t0 = time.time()
        try:
            signal.alarm(limit)
            line, checks = row(todo[i])
            signal.alarm(0)
        except Exception as e:  # noqa: BLE001
            signal.alarm(0)
            print(f"case {i} {todo[i]}: FAILED {e!r}", file=sys.stderr, flush=True)
            continue
        worst = max(checks.values())
        status = "ok" if worst <= SELF_CHECK else "SELF-CHECK FAILED"
        print(
            f"case {i} n={todo[i][0]} {todo[i][5]} ratio {todo[i][4]:g}: {time.time() - t0:.1f} s, "
            + " ".join(f"{k} {mp.nstr(v, 2)}" for k, v in checks.items())
            + f" {status}",
            file=sys.stderr,
            flush=True,
        )
        if worst <= SELF_CHECK:
            print(line, flush=True)


if __name__ == "__main__":
    main(sys.argv)
