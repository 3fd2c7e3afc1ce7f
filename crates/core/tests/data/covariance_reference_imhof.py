#!/usr/bin/env python3
"""Second, independent reference for `collision_probability_cov2/3`: Imhof's
inversion formula in mpmath, for the rows the polar generator is too slow
to give (every 3-D row) and as a cross-check of that generator on its 2-D
rows.

In the eigenbasis of Sigma = V diag(l) V' the offset is m = V'g and
|X|^2 = sum_j (sqrt(l_j) Z_j + m_j)^2, a weighted sum of noncentral chi^2
variables. Imhof (1961, Biometrika 48, eq. 3.2) gives, with x = R^2,

  p = P(|X|^2 <= x) = 1/2 - (1/pi) int_0^inf sin(theta(u)) / (u rho(u)) du
  theta(u) = (1/2) sum_j [atan(l_j u) + m_j^2 u / (1 + l_j^2 u^2)] - x u / 2
  rho(u)   = prod_j (1 + l_j^2 u^2)^(1/4)
             * exp((1/2) sum_j m_j^2 l_j u^2 / (1 + l_j^2 u^2))

and q = 1/2 + (1/pi) int (...). Derivatives are integrals of the derivative
of the integrand F = sin(theta) / (u rho): with a_j = 1 + l_j^2 u^2,
theta_j = m_j u / a_j and L_j = m_j l_j u^2 / a_j (d ln rho / d m_j),

  dF/dm_j           = (cos th theta_j - sin th L_j) / (u rho)
  d^2F/dm_i dm_j    = (-sin th theta_i theta_j - cos th (theta_j L_i + theta_i L_j)
                       + sin th L_i L_j
                       + delta_ij (cos th u / a_j - sin th l_j u^2 / a_j)) / (u rho)
  dF/dx             = -cos th / (2 rho)

so dp/dm = -(1/pi) int dF/dm, the Hessian H_m likewise, dp/dR = 2R dp/dx,
and in the original axes grad = V dp/dm, H = V H_m V'. The condition
numbers are the polar generator's: cond = (sum_i |g_i dp/dg_i| + |R dp/dR|
+ sum_ij |Sigma_ij| |H_ij| / 2) / p (dp/dSigma_ij = H_ij / 2 by the heat
equation), the same over q.

Every integral is mpmath's `quadosc` over [0, inf) with the integrand's
asymptotic angular frequency x/2. The formula takes p and q as 1/2 -+ I/pi,
so a tail value v needs about -log10(v) more digits: each row is computed
at 40 digits, then again at 45 + ceil(-log10 min(p, q)) digits when the
tail is below 1e-10 (120 digits more first if the tail came out <= 0). Values printed to 30 significant digits. The cases are
the polar generator's own (`covariance_reference.cases()`, same seed), so
2-D rows can be compared line by line.

Limit: the quadrature is reliable where the eigenvalues span at most a
factor 100. Between u = 1/l_max and 1/l_min the integrand oscillates at a
frequency other than its asymptotic x/2 over many periods, and `quadosc`
(which extrapolates over periods of the asymptotic frequency) then misses
it: against the polar rows it agrees to <= 3e-30 for every ratio <= 100
but is off by 3e-4 at ratio 1e4 and by O(1) at 1e6. Rows with a larger
ratio are not generated (`MAX_RATIO`); the 3-D table holds ratios 1..100.

Usage: python3 covariance_reference_imhof.py 3 >> covariance_reference.csv
       python3 covariance_reference_imhof.py 2 check   (compare with the
       polar rows already in covariance_reference.csv)
"""
import math
import os
import sys
from multiprocessing import Pool

import mpmath as mp

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import covariance_reference as polar  # noqa: E402

MAX_RATIO = 100.0


def imhof(lams, ms, x, dps):
    """p, q, dp/dm (eigenbasis), Hessian in m, dp/dx by Imhof's formula."""
    with mp.workdps(dps):
        n = len(lams)
        lams = [mp.mpf(v) for v in lams]
        ms = [mp.mpf(v) for v in ms]
        x = mp.mpf(x)

        def parts(u):
            th = -x * u / 2
            lr = mp.mpf(0)
            a = []
            for l, m in zip(lams, ms):
                aj = 1 + (l * u) ** 2
                a.append(aj)
                th += (mp.atan(l * u) + m * m * u / aj) / 2
                lr += mp.log(aj) / 4 + m * m * l * u * u / (2 * aj)
            return th, mp.exp(-lr), a

        # Values at u = 0 are the limits of each integrand.
        def f0(u):
            if u == 0:
                return (sum(l + m * m for l, m in zip(lams, ms)) - x) / 2
            th, ir, _ = parts(u)
            return mp.sin(th) * ir / u

        def f1(j):
            def f(u):
                if u == 0:
                    return ms[j]
                th, ir, a = parts(u)
                tj = ms[j] * u / a[j]
                lj = ms[j] * lams[j] * u * u / a[j]
                return (mp.cos(th) * tj - mp.sin(th) * lj) * ir / u

            return f

        def f2(i, j):
            def f(u):
                if u == 0:
                    return mp.mpf(1) if i == j else mp.mpf(0)
                th, ir, a = parts(u)
                s, c = mp.sin(th), mp.cos(th)
                ti, tj = ms[i] * u / a[i], ms[j] * u / a[j]
                li = ms[i] * lams[i] * u * u / a[i]
                lj = ms[j] * lams[j] * u * u / a[j]
                v = -s * ti * tj - c * (tj * li + ti * lj) + s * li * lj
                if i == j:
                    v += c * u / a[j] - s * lams[j] * u * u / a[j]
                return v * ir / u

            return f

        def fx(u):
            th, ir, _ = parts(u)
            return -mp.cos(th) * ir / 2

        om = x / 2

        def integral(f):
            return mp.quadosc(f, [0, mp.inf], omega=om)

        i0 = integral(f0)
        p = mp.mpf(1) / 2 - i0 / mp.pi
        q = mp.mpf(1) / 2 + i0 / mp.pi
        grad = [-integral(f1(j)) / mp.pi for j in range(n)]
        hess = mp.matrix(n, n)
        for i in range(n):
            for j in range(i, n):
                hess[i, j] = hess[j, i] = -integral(f2(i, j)) / mp.pi
        dx = -integral(fx) / mp.pi
        return p, q, grad, hess, dx


def quantities(n, g, S, R):
    """p, q, grad (original axes), cond_p, cond_q."""
    dps = 40
    for _ in range(6):
        with mp.workdps(dps):
            Sm = mp.matrix(S)
            lams, V = mp.eigsy(Sm)
            gm = mp.matrix(g)
            m = V.T * gm
            p, q, gm_grad, hm, dx = imhof(
                [lams[j] for j in range(n)], [m[j] for j in range(n)], mp.mpf(R) ** 2, dps
            )
            tail = min(p, q)
            if tail <= 0:
                # lost entirely in the cancellation: more digits and again
                dps += 120
                continue
            need = 45 + int(math.ceil(-mp.log10(tail))) if tail < mp.mpf("1e-10") else 40
            if need <= dps:
                grad = V * mp.matrix(gm_grad)
                H = V * hm * V.T
                dpdR = 2 * mp.mpf(R) * dx
                sens = sum(abs(gm[i] * grad[i]) for i in range(n)) + abs(R * dpdR)
                sens += sum(abs(Sm[i, j]) * abs(H[i, j]) / 2 for i in range(n) for j in range(n))
                return p, q, [grad[i] for i in range(n)], sens / p, sens / q
            dps = need
    raise RuntimeError("precision did not settle")


def row(case):
    """One CSV line, in the polar generator's format."""
    return polar.row(case, quantities)


def check():
    """Imhof against the polar rows of covariance_reference.csv."""
    here = os.path.dirname(os.path.abspath(__file__))
    worst = mp.mpf(0)
    with open(os.path.join(here, "covariance_reference.csv")) as f:
        lines = f.read().splitlines()[1:]
    skip = int(sys.argv[3][5:]) if len(sys.argv) > 3 and sys.argv[3].startswith("skip=") else 0
    for line in lines[skip:]:
        c = line.split(",")
        if c[0] != "2":
            continue
        g = [float(v) for v in c[1].split(";")]
        s = [float(v) for v in c[2].split(";")]
        S = [s[0:2], s[2:4]]
        p, q, grad, _, _ = quantities(2, g, S, float(c[3]))
        want = [mp.mpf(c[4]), mp.mpf(c[5])] + [mp.mpf(v) for v in c[6].split(";")]
        got = [p, q] + grad
        gn = max(abs(v) for v in want[2:])
        errs = [abs(a - b) / abs(b) for a, b in zip(got[:2], want[:2])]
        errs += [abs(a - b) / gn for a, b in zip(got[2:], want[2:])] if gn > 0 else []
        e = max(errs)
        worst = max(worst, e)
        print(c[9], c[10], mp.nstr(e, 3), flush=True)
    print("largest relative difference", mp.nstr(worst, 3))


if __name__ == "__main__":
    dim = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    if len(sys.argv) > 2 and sys.argv[2] == "check":
        check()
        sys.exit(0)
    todo = [c for c in polar.cases() if c[0] == dim and c[4] <= MAX_RATIO]
    if len(sys.argv) > 2 and sys.argv[2].startswith("skip="):
        todo = todo[int(sys.argv[2][5:]) :]
    with Pool(2) as pool:
        for line in pool.imap(row, todo, chunksize=1):
            print(line, flush=True)
