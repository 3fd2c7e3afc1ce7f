#!/usr/bin/env python3
"""Figure: the exact anisotropic PNF against the paper's lambda_max I
substitute on scenarios/anisotropic-head-on.toml (docs/covariance.md),
where the substitute is the riskier of the two.

Runs the scene with the trace example (exact PNF and the PNF with
`covariance_model = "largest_eigenvalue"`) on the scenario's own seed and
draws the belief (1, 2, 3 sigma ellipses of the centre, the disc of
radius r at the mean, the substitute's 2 sqrt(lambda_max) circle) and the
robot's true paths.

  cargo build --release -p pnf-sim --example trace
  python3 docs/figures/covariance_head_on.py target/release/examples/trace
"""
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

from covariance_substitute import ROOT, ellipse, substitute_copy, trace  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
SCENE = os.path.join(ROOT, "scenarios", "anisotropic-head-on.toml")
MEAN, COV, RADIUS = (0.0, 0.0), ((4.0, 0.0), (0.0, 0.04)), 1.0


def main():
    binary = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        ROOT, "target", "release", "examples", "trace"
    )
    substitute = substitute_copy(SCENE)
    exact = trace(binary, SCENE, "pnf")
    lmax = trace(binary, substitute, "pnf")
    os.unlink(substitute)
    fig, ax = plt.subplots(figsize=(9, 4.2))
    for k in (1, 2, 3):
        ellipse(ax, MEAN, COV, k, fill=False, lw=0.8, ls="--", color="0.45")
    ax.add_patch(Circle(MEAN, RADIUS, color="0.75", alpha=0.6))
    ax.add_patch(Circle(MEAN, 2 * math.sqrt(4.0), fill=False, lw=0.8, ls=":", color="#b5651d"))
    ax.plot(*exact, color="#0072b2", lw=2,
            label="PNF, exact covariance: 1.15 % fail [0.73, 1.72], path 30.1")
    ax.plot(*lmax, color="#d55e00", lw=2,
            label="PNF, λ_max·I substitute: 2.80 % fail [2.12, 3.62], path 33.1")
    ax.plot([-15], [0.5], "ko")
    ax.plot([15], [0.5], "k*", ms=12)
    ax.plot([], [], ls="--", color="0.45", lw=0.8, label="belief 1σ/2σ/3σ (centre)")
    ax.plot([], [], ls=":", color="#b5651d", lw=0.8, label="2√λ_max circle (substitute)")
    ax.set_aspect("equal")
    ax.set_xlim(-16, 16)
    ax.set_ylim(-7, 7)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower center", fontsize=8)
    ax.set_title("anisotropic-head-on: true robot paths, seed 11 (rates: 2000 trials)")
    out = os.path.join(HERE, "covariance-head-on.png")
    fig.savefig(out, dpi=110, bbox_inches="tight")
    print("wrote", out)


if __name__ == "__main__":
    main()
