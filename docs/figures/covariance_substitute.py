#!/usr/bin/env python3
"""Figure: the exact anisotropic PNF against the paper's lambda_max I
substitute on scenarios/anisotropic-corridor.toml (docs/covariance.md).

Runs the scene three times with the trace example (exact PNF, PNF with
`covariance_model = "largest_eigenvalue"`, NF) on the scenario's own seed
and draws the believed obstacles (1, 2, 3 sigma ellipses of the centre,
and the disc of radius r_i at the mean), the robot's true paths, start
and target.

  cargo build --release -p pnf-sim --example trace
  python3 docs/figures/covariance_substitute.py target/release/examples/trace
"""
import math
import os
import subprocess
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle, Ellipse  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SCENE = os.path.join(ROOT, "scenarios", "anisotropic-corridor.toml")

OBSTACLES = [  # mean, covariance, radius: scenarios/anisotropic-corridor.toml
    ((0.0, 5.5), ((9.0, 0.0), (0.0, 0.25)), 2.0),
    ((0.0, -5.5), ((6.0, 0.0), (0.0, 0.36)), 2.0),
    ((11.0, 4.0), ((2.0, 1.2), (1.2, 1.0)), 1.5),
]


def trace(binary, scene, controller):
    out = subprocess.run(
        [binary, scene, "3", controller], capture_output=True, text=True, check=True
    ).stdout
    xs, ys = [], []
    for line in out.splitlines():
        cells = line.split(",")
        xs.append(float(cells[2]))
        ys.append(float(cells[3]))
    return xs, ys


def substitute_copy(scene=SCENE):
    """A temporary copy of `scene` (its [expect] dropped) that steers by the
    lambda_max I substitute; the caller deletes it."""
    text = open(scene).read()
    text = text.split("[expect]")[0]
    text = text.replace(
        "[controller]\n",
        '[controller]\ncovariance_model = "largest_eigenvalue"\n',
        1,
    )
    handle = tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False)
    handle.write(text)
    handle.close()
    return handle.name


def ellipse(ax, mean, cov, k, **style):
    a, b, c = cov[0][0], cov[0][1], cov[1][1]
    mid, half = (a + c) / 2, math.sqrt(((a - c) / 2) ** 2 + b * b)
    l1, l2 = mid + half, mid - half
    angle = math.degrees(0.5 * math.atan2(2 * b, a - c))
    ax.add_patch(
        Ellipse(mean, 2 * k * math.sqrt(l1), 2 * k * math.sqrt(l2), angle=angle, **style)
    )


def main():
    binary = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        ROOT, "target", "release", "examples", "trace"
    )
    substitute = substitute_copy()
    exact = trace(binary, SCENE, "pnf")
    lmax = trace(binary, substitute, "pnf")
    nf = trace(binary, SCENE, "nf")
    os.unlink(substitute)

    fig, ax = plt.subplots(figsize=(9, 5.4))
    for mean, cov, radius in OBSTACLES:
        for k in (1, 2, 3):
            ellipse(ax, mean, cov, k, fill=False, lw=0.8, ls="--", color="0.45")
        ax.add_patch(Circle(mean, radius, color="0.75", alpha=0.6))
        lam = max(
            (cov[0][0] + cov[1][1]) / 2
            + math.sqrt(((cov[0][0] - cov[1][1]) / 2) ** 2 + cov[0][1] ** 2),
            0.0,
        )
        ax.add_patch(
            Circle(mean, 2 * math.sqrt(lam), fill=False, lw=0.8, ls=":", color="#b5651d")
        )
    ax.plot(*exact, color="#0072b2", lw=2, label="PNF, exact covariance")
    ax.plot(*lmax, color="#d55e00", lw=2, label="PNF, λ_max·I substitute (stalls)")
    ax.plot(*nf, color="#009e73", lw=1.5, label="NF, z·√λ_max inflation")
    ax.plot([-20], [0], "ko")
    ax.plot([20], [0], "k*", ms=12)
    ax.plot([], [], ls="--", color="0.45", lw=0.8, label="belief 1σ/2σ/3σ (centre)")
    ax.plot([], [], ls=":", color="#b5651d", lw=0.8, label="2√λ_max circle (substitute)")
    ax.set_aspect("equal")
    low = min(min(exact[1]), min(lmax[1]), min(nf[1]), -13.0)
    high = max(max(exact[1]), max(lmax[1]), max(nf[1]), 13.0)
    ax.set_xlim(-23, 23)
    ax.set_ylim(low - 1.0, high + 1.0)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower center", fontsize=8)
    ax.set_title("anisotropic-corridor: true robot paths, seed 3")
    out = os.path.join(HERE, "covariance-substitute.png")
    fig.savefig(out, dpi=110, bbox_inches="tight")
    print("wrote", out)


if __name__ == "__main__":
    main()
