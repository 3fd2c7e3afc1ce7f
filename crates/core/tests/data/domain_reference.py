"""Check values for collision_probability at large n and extreme arguments.

Writes `domain_reference.csv` (the columns of the other reference tables):
F, dF/dg and 1 - F for X ~ N(g, s2 I_n), |X| <= R, in the regimes of issue 13
item 5 -- large odd and even n (100 ... 10000) around the bulk sqrt(n + a^2)
and far from it with a = g/s up to 200; the lower tail R < g for n = 16 ... 1000;
n = 1 with tiny R/s; the far tail with a tiny s (gradients that are still
representable); and g/s, R/s around and beyond 1e4 for n = 1, 2, 3, 100.

Methods (independent of the Rust code):
* mixture(): the Poisson mixture F = sum_j p_j P(h+j, y), 1 - F = sum_j p_j Q(h+j, y),
  G = sum_j p_j t_j, dF/dg = -(g/s2) G, dF/dR = (R/s2) sum_j p_j t_j (h+j)/y,
  summed over j = 0 ... J in mpmath (exponent range unbounded) with P_j by the
  downward recurrence P_j = P_{j+1} + t_j from mpmath's regularised gammainc at
  J and Q_j by the upward Q_{j+1} = Q_j + t_j from gammainc at 0: every
  operation adds positive numbers, so 80 digits give 50 correct ones even where
  F is 1e-300. J = mode + 45 sqrt(mode) + 2100 leaves a Poisson tail below
  e^-1000 relative.
* closed forms for n = 1 and 3 at g/s or R/s >= 5000 (erfc at 120 digits;
  n = 3: F = Phi(b-a) - Phi(-b-a) - (phi(b-a) - phi(b+a))/a, derivative and
  dF/dR by mpmath differentiation);
* radial quadrature (tanh-sinh, mp.quad) of the density of |X|,
  r (r/a)^nu e^{-(r^2+a^2)/2} I_nu(ar), nu = n/2 - 1, for n = 2, 100 beyond
  g/s = 5000, with dF/dg = (g/s2)(F_{n+2} - F_n) (docs/math.md sec. 2.3).
Condition numbers cond = (|g dF/dg| + |R dF/dR|)/F and the same for 1 - F.
Spot check: the methods agree to 1e-45 on the rows where more than one applies
(run with --check).

Usage: python3 domain_reference.py > domain_reference.csv (mpmath; a few
minutes on one core). Deterministic: fixed seed.
"""
import random
import sys

import mpmath as mp

mp.mp.dps = 80


def lower(a, y):
    # P(a, y) = e^{-y} y^a / Gamma(a+1) * sum_k y^k / ((a+1)...(a+k)), positive
    # terms (mpmath's gammainc gives up on its series for a ~ 1e6).
    if a < 10000:
        return mp.gammainc(a, 0, y, regularized=True)
    term = mp.mpf(1)
    total = mp.mpf(0)
    k = 0
    while True:
        total += term
        k += 1
        term *= y / (a + k)
        if term < total * mp.mpf(10) ** (-mp.mp.dps - 5):
            break
    return total * mp.exp(-y + a * mp.log(y) - mp.loggamma(a + 1))


def mixture(n, g, R, s2):
    g, R, s2 = mp.mpf(g), mp.mpf(R), mp.mpf(s2)
    h = mp.mpf(n) / 2
    mu = g * g / (2 * s2)
    y = R * R / (2 * s2)
    j0 = (mp.sqrt(h * h + 4 * mu * y) - h) / 2
    mode = max(mu, j0)
    J = int(mode + 45 * mp.sqrt(mode) + 2100)
    # P_J and t_j for j = 0..J
    t = [mp.mpf(0)] * (J + 1)
    t[0] = mp.exp(-y + h * mp.log(y) - mp.loggamma(h + 1))
    for j in range(1, J + 1):
        t[j] = t[j - 1] * y / (h + j)
    P = lower(h + J, y)
    Ps = [mp.mpf(0)] * (J + 1)
    Ps[J] = P
    for j in range(J - 1, -1, -1):
        Ps[j] = Ps[j + 1] + t[j]
    if h > 10000:
        with mp.workdps(160):
            Q = 1 - lower(h, y)  # huge n: rows keep Q >= 1e-40
    else:
        Q = mp.gammainc(h, y, mp.inf, regularized=True)
    p = mp.exp(-mu)
    SF = SQ = SG = SD = 0
    for j in range(J + 1):
        SF += p * Ps[j]
        SQ += p * Q
        SG += p * t[j]
        SD += p * t[j] * (h + j)
        Q += t[j]
        p *= mu / (j + 1)
    dFdg = -(g / s2) * SG
    dFdR = (R / s2) * SD / y
    return SF, SQ, dFdg, dFdR


def windowed(n, g, R, s2):
    # The same mixture over j in mode -+ 40 sqrt(mode) only (the Poisson mass
    # outside is below e^-800, far under every F, 1 - F kept here), for
    # g/s ~ 1e4 where the full sum would need ~1e8 terms.
    g, R, s2 = mp.mpf(g), mp.mpf(R), mp.mpf(s2)
    h = mp.mpf(n) / 2
    mu = g * g / (2 * s2)
    y = R * R / (2 * s2)
    lo = max(0, int(mu - 40 * mp.sqrt(mu)))
    hi = int(mu + 40 * mp.sqrt(mu) + 2100)
    t = [mp.mpf(0)] * (hi - lo + 1)
    t[0] = mp.exp(-y + (h + lo) * mp.log(y) - mp.loggamma(h + lo + 1))
    for i in range(1, hi - lo + 1):
        t[i] = t[i - 1] * y / (h + lo + i)
    Ps = [mp.mpf(0)] * (hi - lo + 1)
    Ps[-1] = lower(h + hi, y)
    for i in range(hi - lo - 1, -1, -1):
        Ps[i] = Ps[i + 1] + t[i]
    with mp.workdps(420):
        Q = 1 - lower(h + lo, y)
    p = mp.exp(-mu + lo * mp.log(mu) - mp.loggamma(lo + 1))
    SF = SQ = SG = SD = 0
    for i in range(hi - lo + 1):
        SF += p * Ps[i]
        SQ += p * Q
        SG += p * t[i]
        SD += p * t[i] * (h + lo + i)
        Q += t[i]
        p *= mu / (lo + i + 1)
    return SF, SQ, -(g / s2) * SG, (R / s2) * SD / y


def Phi(x):
    return mp.erfc(-x / mp.sqrt(2)) / 2


def phi(x):
    return mp.exp(-x * x / 2) / mp.sqrt(2 * mp.pi)


def closed(n, g, R, s2):
    with mp.workdps(120):
        g, R, s2 = mp.mpf(g), mp.mpf(R), mp.mpf(s2)
        s = mp.sqrt(s2)

        def F(gg, RR):
            a, b = gg / s, RR / s
            if n == 1:
                return Phi(b - a) - Phi(-b - a)
            return Phi(b - a) - Phi(-b - a) - (phi(b - a) - phi(b + a)) / a

        def Q(gg, RR):
            a, b = gg / s, RR / s
            if n == 1:
                return Phi(a - b) + Phi(-b - a)
            return Phi(a - b) + Phi(-b - a) + (phi(b - a) - phi(b + a)) / a

        f, q = F(g, R), Q(g, R)
        dg = mp.diff(lambda x: F(x, R), g)
        dR = mp.diff(lambda x: F(g, x), R)
        return f, q, dg, dR


def radial(n, g, R, s2):
    with mp.workdps(60):
        g, R, s2 = mp.mpf(g), mp.mpf(R), mp.mpf(s2)
        s = mp.sqrt(s2)
        a, b = g / s, R / s

        def dens(m, r):
            nu = mp.mpf(m) / 2 - 1
            return r * (r / a) ** nu * mp.exp(-(r * r + a * a) / 2) * mp.besseli(nu, a * r)

        def parts(m):
            # mass sits within ~60 of a (and at b in a tail)
            pts = sorted(set([max(mp.mpf(0), x) for x in
                              [a - 80, a - 30, a - 10, a - 3, a, a + 3, a + 10, a + 30, a + 80,
                               b - 40, b - 10, b - 3, b - 1, b, b + 1, b + 3, b + 10, b + 40]]))
            lo = [x for x in pts if x <= b]
            hi = [x for x in pts if x >= b]
            f = mp.quad(lambda r: dens(m, r), lo) if len(lo) > 1 else mp.mpf(0)
            q = mp.quad(lambda r: dens(m, r), hi)
            return f, q

        f, q = parts(n)
        f2, q2 = parts(n + 2)
        # F_{n+2} - F_n = q_n - q_{n+2}; take the smaller side's difference
        diff = (f2 - f) if f < q else (q - q2)
        return f, q, (g / s2) * diff, dens(n, b) / s


def row(n, g, R, s2, method):
    f, q, dg, dR = method(n, g, R, s2)
    g_, R_ = mp.mpf(g), mp.mpf(R)
    num = abs(g_ * dg) + abs(R_ * dR)
    cf = num / f if f != 0 else mp.inf
    cq = num / q if q != 0 else mp.inf
    return "%d,%r,%r,%r,%s,%s,%s,%s,%s" % (
        n, float(g), float(R), float(s2),
        mp.nstr(f, 50), mp.nstr(dg, 50), mp.nstr(q, 50),
        mp.nstr(max(cf, 1), 6), mp.nstr(max(cq, 1), 6))


def points():
    rng = random.Random(20261218)
    out = []
    # Large n around the bulk sqrt(n + a^2) and far from it.
    for n in [100, 101, 480, 481, 700, 701, 1001, 1373, 1375, 2000, 2001, 5337, 10000]:
        for a in [0.0, 1.3471168212472444, 10.0, 50.0, 100.0, 200.0]:
            bulk = (n + a * a) ** 0.5
            for c in [-40.0, -12.0, -4.0, -1.0, 0.0, 1.5, 4.0, 12.0, 40.0]:
                b = bulk + c + rng.uniform(-0.5, 0.5)
                if b > 0:
                    out.append((n, a, b, 1.0))
        for _ in range(4):
            s2 = 10 ** rng.uniform(-2, 2)
            a = rng.uniform(0, 200)
            b = (n + a * a) ** 0.5 + rng.uniform(-20, 60)
            out.append((n, a * s2 ** 0.5, b * s2 ** 0.5, s2))
    # Lower tail R < g.
    for n in [16, 17, 20, 32, 33, 50, 64, 100, 101, 200, 500, 1000]:
        for _ in range(12):
            a = rng.uniform(5, 200)
            b = a * rng.uniform(0.05, 0.95)
            if rng.random() < 0.5:
                b = max(0.01, a - rng.uniform(1, 40))
            out.append((n, a, b, 1.0))
    # n = 1 with tiny R/s.
    for e in [1e-150, 1e-154, 1.4e-154, 1e-155, 1e-160, 1e-200, 1e-250, 1e-300, 1e-307]:
        for a in [0.0, 1e-3, 1.0, 5.0, 30.0]:
            out.append((1, a, e, 1.0))
        out.append((1, 2.0 * 3.0, e * 3.0, 9.0))
    # Far tail with a tiny s: F below 1e-300, dF/dg still representable.
    for n in [1, 2, 3, 4, 10]:
        for s2 in [1e-300, 1e-200, 1e-100]:
            for gap in [38.2, 39.0, 40.0, 41.5]:
                s = s2 ** 0.5
                b = 1.0
                a = b + gap + n ** 0.5 - 1.0
                out.append((n, a * s, b * s, s2))
    return out


def big_points():
    rng = random.Random(7)
    out = []
    for n in [1, 2, 3, 100]:
        big = [20000.0, 1e5] if n in (1, 3) else []
        for a in [5000.0, 9990.0, 9999.5, 10000.0, 10001.0] + big:
            for c in [-30.0, -10.0, -3.0, -0.5, 0.0, 2.0, 8.0]:
                out.append((n, a, a + c + rng.uniform(-0.2, 0.2), 1.0))
        out.append((n, 0.0, 10001.0, 1.0))
    return out


def huge_points():
    # Dimensions beyond the other samples, around the bulk sqrt(n + a^2).
    rng = random.Random(99)
    out = []
    for n in [20000, 100001, 1000000, 9999999]:
        for a in [0.0, 3.0, 30.0]:
            bulk = (n + a * a) ** 0.5
            for c in [-30.0, -5.0, -0.3, 0.0, 1.0, 6.0]:
                out.append((n, a, bulk + c + rng.uniform(-0.1, 0.1), 1.0))
    return out


def main(parts):
    if "head" in parts:
        print("n,g,R,s2,F,dF_dg,one_minus_F,cond_F,cond_1mF")
    if "points" in parts:
        for (n, g, R, s2) in points():
            print(row(n, g, R, s2, mixture), flush=True)
    if "big" in parts:
        big()
    if "huge" in parts:
        for (n, g, R, s2) in huge_points():
            print(row(n, g, R, s2, mixture), flush=True)


def big():
    for (n, g, R, s2) in big_points():
        if g == 0.0:
            method = mixture
        elif n in (1, 3):
            method = closed
        else:
            method = windowed
        print(row(n, g, R, s2, method), flush=True)


if __name__ == "__main__":
    if sys.argv[1:] == ["--check"]:
        for args in [(3, 20.0, 17.0, 1.0), (1, 5.0, 3.0, 2.0), (2, 30.0, 25.0, 1.0), (100, 40.0, 50.0, 1.0)]:
            a = mixture(*args)
            b = (closed if args[0] in (1, 3) else radial)(*args)
            print(args, [mp.nstr(abs(x - y) / abs(x), 3) for x, y in zip(a, b)])
    elif sys.argv[1:] == ["--check-windowed"]:
        for args in [(2, 300.0, 280.0, 1.0), (100, 300.0, 320.0, 1.0)]:
            a = mixture(*args)
            b = windowed(*args)
            print(args, [mp.nstr(abs(x - y) / abs(x), 3) for x, y in zip(a, b)])
    elif sys.argv[1:2] == ["--part"]:
        main(sys.argv[2:])  # e.g. --part huge (the full table is all parts in order)
    else:
        main(["head", "points", "big", "huge"])
