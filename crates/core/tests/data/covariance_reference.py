#!/usr/bin/env python3
"""Reference table for `collision_probability_cov2/3` (pnf-core).

P(|X| <= R) for X ~ N(g, Sigma) in 2-D and 3-D, by a method independent of
the crate's (which conditions on an eigen-axis and integrates chords): polar
coordinates about the *disc/ball centre*. Along each direction u the radial
integral of r^(n-1) times the Gaussian density is closed form (complete the
square in r; moments of a truncated normal by the recursion
J_j = [-t^(j-1) e^(-t^2/2)] + (j-1) J_(j-2), J_0 from erf/erfc), and the
direction integral (circle, or sphere in (theta, psi)) is an adaptive
Gauss-Legendre quadrature in mpmath (bisect a panel until 20 nodes and the
two halves' 20 nodes agree to 1e-32 of the whole).

  p        = int_dir int_0^R   r^(n-1) f(r u) dr
  q        = int_dir int_R^inf r^(n-1) f(r u) dr      (not 1 - p: tails)
  grad     = P int_dir (u I_n - g I_(n-1))            (P = Sigma^-1)
  dp/dR    = R^(n-1) int_dir f(R u)
  Hessian  = P [int_dir uu' I_(n+1) - (ug'+gu') I_n + gg' I_(n-1)] P - P p

cond = (sum_i |g_i dp/dg_i| + |R dp/dR| + sum_ij |Sigma_ij| |H_ij|/2) / p
(the last term is the sensitivity to the entries of Sigma: dp/dSigma_ij =
H_ij/2 by the heat equation), the same for q. Deterministic (seeded);
mp.dps = 40; values printed to 30 significant digits.

Usage: python3 covariance_reference.py 2 > covariance_reference.csv
       python3 covariance_reference.py 3 noheader >> covariance_reference.csv
"""
import math
import random
import sys
from multiprocessing import Pool

import mpmath as mp

mp.mp.dps = 40
DIGITS = 30
NODES = 20


def gl_nodes(n):
    xs, ws = [], []
    # Legendre nodes via mpmath's polynomial roots (cached).
    for k in range(1, n + 1):
        x = mp.cos(mp.pi * (k - mp.mpf(1) / 4) / (n + mp.mpf(1) / 2))
        for _ in range(100):
            p0, p1 = mp.mpf(1), x
            for j in range(2, n + 1):
                p0, p1 = p1, ((2 * j - 1) * x * p1 - (j - 1) * p0) / j
            dp = n * (x * p1 - p0) / (x * x - 1)
            dx = p1 / dp
            x -= dx
            if abs(dx) < mp.mpf(10) ** (-mp.mp.dps + 2):
                break
        xs.append(x)
        ws.append(2 / ((1 - x * x) * dp * dp))
    return xs, ws


XS, WS = gl_nodes(NODES)


def gl(f, a, b):
    c, h = (a + b) / 2, (b - a) / 2
    acc = None
    for x, w in zip(XS, WS):
        v = f(c + h * x)
        if acc is None:
            acc = [w * h * vi for vi in v]
        else:
            for i, vi in enumerate(v):
                acc[i] += w * h * vi
    return acc


def vquad(f, a, b, panels, tol=mp.mpf("1e-32")):
    """Adaptive GL of a vector integrand over [a, b], `panels` start panels."""
    edges = [a + (b - a) * k / panels for k in range(panels + 1)]
    coarse = [gl(f, edges[k], edges[k + 1]) for k in range(panels)]
    total = [sum(c[i] for c in coarse) for i in range(len(coarse[0]))]
    scale = [abs(t) for t in total]
    # Components that cancel (gradients): judge against the largest scale of
    # the same size class, at least the panel moduli.
    mod = [sum(abs(c[i]) for c in coarse) for i in range(len(total))]
    scale = [max(s, m * mp.mpf("1e-6")) for s, m in zip(scale, mod)]
    out = [mp.mpf(0)] * len(total)
    stack = [(edges[k], edges[k + 1], coarse[k], 0) for k in range(panels)]
    while stack:
        lo, hi, whole, depth = stack.pop()
        mid = (lo + hi) / 2
        left, right = gl(f, lo, mid), gl(f, mid, hi)
        fine = [x + y for x, y in zip(left, right)]
        ok = all(abs(fi - wi) <= tol * s for fi, wi, s in zip(fine, whole, scale))
        if ok or depth > 40:
            if depth > 40:
                raise RuntimeError("vquad did not converge")
            out = [o + fi for o, fi in zip(out, fine)]
        else:
            stack.append((lo, mid, left, depth + 1))
            stack.append((mid, hi, right, depth + 1))
    return out


def truncated_moments(ta, tb, kmax):
    """J_j = int_ta^tb t^j e^(-t^2/2) dt, j = 0..kmax (tb may be +inf)."""
    r = 1 / mp.sqrt(2)
    if ta >= 0:
        j0 = mp.sqrt(mp.pi / 2) * (mp.erfc(ta * r) - mp.erfc(tb * r))
    elif tb <= 0:
        j0 = mp.sqrt(mp.pi / 2) * (mp.erfc(-tb * r) - mp.erfc(-ta * r))
    else:
        j0 = mp.sqrt(mp.pi / 2) * (mp.erf(tb * r) - mp.erf(ta * r))
    ea = mp.exp(-ta * ta / 2)
    eb = mp.mpf(0) if tb == mp.inf else mp.exp(-tb * tb / 2)
    J = [j0, ea - eb]
    for j in range(2, kmax + 1):
        ta_term = ta ** (j - 1) * ea
        tb_term = mp.mpf(0) if tb == mp.inf else tb ** (j - 1) * eb
        J.append(ta_term - tb_term + (j - 1) * J[j - 2])
    return J


def radial(alpha, beta, gamma, lo, hi, kmax):
    """I_k = int_lo^hi r^k exp(-(alpha r^2 - 2 beta r + gamma)/2) dr."""
    c = beta / alpha
    s = 1 / mp.sqrt(alpha)
    pref = mp.exp(-(gamma - beta * c) / 2) * s
    ta = (lo - c) / s
    tb = mp.inf if hi == mp.inf else (hi - c) / s
    J = truncated_moments(ta, tb, kmax)
    out = []
    for k in range(kmax + 1):
        acc = mp.mpf(0)
        for i in range(k + 1):
            acc += mp.binomial(k, i) * c ** (k - i) * s ** i * J[i]
        out.append(pref * acc)
    return out


def quantities(n, g, S, R):
    g = mp.matrix(g)
    S = mp.matrix(S)
    P = mp.inverse(S)
    norm = 1 / (mp.sqrt(mp.det(S)) * (2 * mp.pi) ** (mp.mpf(n) / 2))
    gamma = (g.T * P * g)[0]
    Pg = P * g
    R = mp.mpf(R)

    def along(u, jac):
        u = mp.matrix(u)
        alpha = (u.T * P * u)[0]
        beta = (u.T * Pg)[0]
        Ii = radial(alpha, beta, gamma, 0, R, n + 1)
        Io = radial(alpha, beta, gamma, R, mp.inf, 0 + n - 1)
        w = norm * jac
        v = [w * Ii[n - 1], w * Io[n - 1]]
        # gradient integrand: u I_n - g I_(n-1)
        for i in range(n):
            v.append(w * (u[i] * Ii[n] - g[i] * Ii[n - 1]))
        # flux: R^(n-1) f(R u)
        x = R * u - g
        v.append(w * R ** (n - 1) * mp.exp(-(x.T * P * x)[0] / 2))
        # Hessian inner matrix
        for i in range(n):
            for j in range(i, n):
                v.append(
                    w
                    * (
                        u[i] * u[j] * Ii[n + 1]
                        - (u[i] * g[j] + g[i] * u[j]) * Ii[n]
                        + g[i] * g[j] * Ii[n - 1]
                    )
                )
        return v

    if n == 2:
        vals = vquad(lambda t: along([mp.cos(t), mp.sin(t)], 1), 0, 2 * mp.pi, 96)
    else:

        def ring(th):
            st, ct = mp.sin(th), mp.cos(th)
            return vquad(
                lambda ps: along([st * mp.cos(ps), st * mp.sin(ps), ct], st),
                0,
                2 * mp.pi,
                24,
                tol=mp.mpf("1e-34"),
            )

        vals = vquad(ring, 0, mp.pi, 24)
    p, q = vals[0], vals[1]
    grad = P * mp.matrix(vals[2 : 2 + n])
    flux = vals[2 + n]
    inner = mp.matrix(n, n)
    k = 3 + n
    for i in range(n):
        for j in range(i, n):
            inner[i, j] = inner[j, i] = vals[k]
            k += 1
    H = P * inner * P - P * p
    sens = sum(abs(g[i] * grad[i]) for i in range(n)) + abs(R * flux)
    sens += sum(abs(S[i, j]) * abs(H[i, j]) / 2 for i in range(n) for j in range(n))
    return p, q, [grad[i] for i in range(n)], sens / p, sens / q


def rotation(n, rng):
    if n == 2:
        t = rng.uniform(0, 2 * math.pi)
        return [[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]]
    # random rotation from a random unit quaternion
    a, b, c, d = (rng.gauss(0, 1) for _ in range(4))
    s = math.sqrt(a * a + b * b + c * c + d * d)
    a, b, c, d = a / s, b / s, c / s, d / s
    return [
        [a * a + b * b - c * c - d * d, 2 * (b * c - a * d), 2 * (b * d + a * c)],
        [2 * (b * c + a * d), a * a - b * b + c * c - d * d, 2 * (c * d - a * b)],
        [2 * (b * d - a * c), 2 * (c * d + a * b), a * a - b * b - c * c + d * d],
    ]


def covariance(n, lambdas, rot):
    # Sigma = V diag V^T rounded to doubles, symmetric by construction.
    S = [[0.0] * n for _ in range(n)]
    for i in range(n):
        for j in range(i, n):
            v = sum(rot[i][k] * lambdas[k] * rot[j][k] for k in range(n))
            S[i][j] = S[j][i] = float(v)
    return S


def cases():
    rng = random.Random(20261218)
    out = []
    for n, count in ((2, 150), (3, 36)):
        for k in range(count):
            ratio = [1.0, 2.0, 10.0, 100.0, 1e4, 1e6][k % 6]
            regime = ["inside", "boundary", "outside", "p-tail", "q-tail", "random"][(k // 6) % 6]
            rot = rotation(n, rng) if k % 12 != 11 else [[float(i == j) for j in range(n)] for i in range(n)]
            R = rng.uniform(0.5, 3.0)
            # smallest std relative to R, not below 0.02 R (the direction
            # quadrature resolves peaks down to that width)
            smin = R * rng.uniform(0.02, 0.5) if ratio > 1 else R * rng.uniform(0.1, 1.0)
            lam = [smin * smin]
            if n == 3:
                lam.append(smin * smin * math.sqrt(ratio) * rng.uniform(0.5, 1.0))
            lam.append(smin * smin * ratio)
            lam = sorted(lam)
            smax = math.sqrt(lam[-1])
            direction = [rng.gauss(0, 1) for _ in range(n)]
            dn = math.sqrt(sum(x * x for x in direction))
            direction = [x / dn for x in direction]
            if regime == "inside":
                d = R * rng.uniform(0.0, 0.8)
            elif regime == "boundary":
                d = R * rng.uniform(0.95, 1.05)
            elif regime == "outside":
                d = R * rng.uniform(1.2, 3.0) + rng.uniform(0, 2) * math.sqrt(lam[0])
            elif regime == "p-tail":
                # far along the mean direction in units of the std there
                d = R + rng.uniform(8.0, 30.0) * math.sqrt(lam[0])
                direction = [rot[i][0] for i in range(n)]
                if ratio > 100:
                    d = R + rng.uniform(8.0, 25.0) * math.sqrt(lam[0])
            elif regime == "q-tail":
                # the disc covers the mean by many stds in every direction
                scale = rng.uniform(6.0, 12.0)
                lam = [x * (R / (scale * smax)) ** 2 for x in lam]
                d = R * rng.uniform(0.0, 0.3)
            else:
                d = R * rng.uniform(0.0, 4.0)
            g = [float(d * x) for x in direction]
            out.append((n, g, covariance(n, lam, rot), float(R), ratio, regime))
        # exactly isotropic rows
    return out


def fmt(x):
    return mp.nstr(x, DIGITS, min_fixed=1, max_fixed=0) if x != 0 else "0.0"


def row(case, method=None):
    """One CSV line for `case`; `method` (default `quantities`) returns
    p, q, gradient, cond_p, cond_q (the Imhof generator passes its own)."""
    n, g, S, R, ratio, regime = case
    p, q, grad, cp, cq = (method or quantities)(n, g, S, R)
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
        f"{ratio:g}",
        regime,
    ]
    return ",".join(cells)


if __name__ == "__main__":
    todo = cases()
    if len(sys.argv) > 1:
        todo = [c for c in todo if c[0] == int(sys.argv[1])]
    if len(sys.argv) <= 2 or sys.argv[2] != "noheader":
        print("n,offset,covariance,radius,p,q,gradient,cond_p,cond_q,ratio,regime")
    with Pool(2) as pool:
        for line in pool.imap(row, todo, chunksize=1):
            print(line, flush=True)
