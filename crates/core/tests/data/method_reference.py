"""Check values for collision_probability where its methods meet.

Writes `method_reference.csv` (same columns as the 50-digit reference table
`collision_probability_reference.csv`):
F, dF/dg and 1 - F for X ~ N(g, s2 I_n), |X| <= R, at points sampled to cover
the domains of the large-ab expansion (bulk, its boundaries ab = 18 and
sigma = 2, a ~ b, ab up to 2e4), its tails (rho = b/a < 0.2 or > 5) and the
small-ab series, for n in {1, 2, 3, 4, 6}.

Method (independent of the Rust code): the Poisson-mixture series
F = sum_j p_j P(h+j, y), 1 - F = sum_j p_j Q(h+j, y), dF/dg = -(g/s2) sum_j p_j t_j,
summed from j = 0 in mpmath at 420 significant digits with the forward
recurrence Q_{j+1} = Q_j + t_j (so P_j = 1 - Q_j keeps > 100 digits even
where it is 1e-300), until past the Poisson mode the weight is below 1e-360
of the total. Condition numbers cond = (|g dF/dg| + |R dF/dR|)/F (and /(1-F))
use dF/dR from a difference quotient at step 1e-60 relative. Inputs g, R, s2
are the exact doubles written in the file. Spot check: on 150 random rows of
the 50-digit reference table (inputs read as doubles) this agrees to 5e-50.

Usage: python3 method_reference.py > method_reference.csv  (needs mpmath;
about 15 minutes on one core). Deterministic: fixed seeds per sample.
"""
import random
import sys

import mpmath as mp

mp.mp.dps = 420
DIMENSIONS = [1, 2, 3, 4, 6]
ROWS_PER_SAMPLE = 600


def values(n, g, R, s2):
    h = mp.mpf(n) / 2
    mu = g * g / (2 * s2)
    y = R * R / (2 * s2)
    p = mp.exp(-mu)
    t = mp.exp(-y) * y**h / mp.gamma(h + 1)
    Q = mp.gammainc(h, y, mp.inf, regularized=True)
    SF = SQ = SG = 0
    j = 0
    while True:
        SF += p * (1 - Q)
        SQ += p * Q
        SG += p * t
        Q += t
        j += 1
        p *= mu / j
        t *= y / (h + j)
        if j > mu and p < mp.mpf(10) ** -360 * (SF + SQ):
            break
    return SF, SQ, -(g / s2) * SG


def bulk(rng):
    return 10 ** rng.uniform(1.0, 3.0), 10 ** rng.uniform(-0.85, 0.85)


def boundaries(rng):
    kind = rng.random()
    if kind < 0.5:  # around ab = 18
        return 10 ** rng.uniform(1.08, 1.6), 10 ** rng.uniform(-0.85, 0.85)
    if kind < 0.7:  # a ~ b, ab up to 2e4
        return 10 ** rng.uniform(1.0, 4.3), 10 ** rng.uniform(-0.02, 0.02)
    if kind < 0.9:  # around sigma = (rho - 1)^2 / (2 rho) = 2
        t = rng.uniform(1.9, 2.1)
        r = (1 + t) + ((1 + t) ** 2 - 1) ** 0.5
        return 10 ** rng.uniform(1.2, 3.0), (r if rng.random() < 0.5 else 1 / r)
    return 10 ** rng.uniform(3.0, 4.3), 10 ** rng.uniform(-0.85, 0.85)


def small(rng):
    return 10 ** rng.uniform(-3, 1.3), 10 ** rng.uniform(-2.5, 2.5)


def tails(rng):
    xi = 10 ** rng.uniform(1.2, 3.0)
    rho = 10 ** rng.uniform(-1.6, -0.7) if rng.random() < 0.5 else 10 ** rng.uniform(0.7, 1.6)
    return xi, rho


def sample(sampler, seed, rows):
    rng = random.Random(seed)
    out = []
    while len(out) < rows:
        n = rng.choice(DIMENSIONS)
        xi, rho = sampler(rng)
        a = (xi / rho) ** 0.5
        b = (xi * rho) ** 0.5
        if abs(a - b) > n**0.5 + 36:
            continue
        s2 = float(10 ** rng.uniform(-2, 2))
        s = s2**0.5
        g, R = a * s, b * s
        F, Q, dF = values(n, mp.mpf(g), mp.mpf(R), mp.mpf(s2))
        e = mp.mpf(10) ** -60
        F2, _, _ = values(n, mp.mpf(g), mp.mpf(R) * (1 + e), mp.mpf(s2))
        dFR = (F2 - F) / (mp.mpf(R) * e)
        cF = (abs(g * dF) + abs(R * dFR)) / F
        cQ = (abs(g * dF) + abs(R * dFR)) / Q
        out.append(
            f"{n},{g!r},{R!r},{s2!r},{mp.nstr(F, 25)},{mp.nstr(dF, 25)},"
            f"{mp.nstr(Q, 25)},{mp.nstr(cF, 6)},{mp.nstr(cQ, 6)}"
        )
    return out


def main():
    print("n,g,R,s2,F,dF_dg,one_minus_F,cond_F,cond_1mF")
    for sampler, seed in ((bulk, 7), (boundaries, 11), (small, 13), (tails, 17)):
        for line in sample(sampler, seed, ROWS_PER_SAMPLE):
            print(line)
        sys.stdout.flush()


if __name__ == "__main__":
    main()
