#!/usr/bin/env python3
"""Per-step cost split of `pnf trials` from a `perf record --call-graph dwarf`
profile (BENCHMARKS.md, "Trial throughput and the per-step cost split").

    perf record -g --call-graph dwarf,32768 -F 4000 -o trial.data \
        pnf trials scenarios/paper-table1.toml --trials 1000 --quiet --jobs 1 --controllers pnf
    perf script -i trial.data -F ip,sym > trial.txt
    python3 crates/sim/benches/perf_split.py trial.txt

Every sample is given to the first frame, walking from the leaf towards the
root, that names one of the components below (inlined frames included, so
the estimator and monitor count although they are inlined into the step).
Samples outside `Simulation::run` and the per-trial set-up are "study"
(the per-study preparation, result collection and reporting).
"""

import collections
import sys

# Per-trial set-up (a frame of the trial's constructor on the stack), split
# by what it calls; first match wins.
SETUP = "set-up"
SETUP_FRAMES = [
    "pnf_sim::simulation::Simulation<_>::prepared",
    "pnf_sim::simulation::Simulation<_>::with_threshold",
]
SETUP_MARKERS = [
    ("set-up: physics world", "as pnf_sim::physics::PhysicsAdapter<2_usize>>::new"),
    ("set-up: physics world", "as pnf_sim::physics::PhysicsAdapter<3_usize>>::new"),
    ("set-up: admissibility gate", "pnf_sim::simulation::setup::check_admissible"),
    ("set-up: admissibility gate", "pnf_sim::risk::planning::"),
    ("set-up: prior field", "pnf_sim::controller::Controller<"),
    ("set-up: truth draw", "pnf_sim::simulation::setup::draw_truth"),
]

# The step (and the rest of `Simulation::run`): first match from the leaf
# towards the root wins.
MARKERS = [
    ("physics: rapier step", "PhysicsAdapter<2_usize>>::step"),
    ("physics: rapier step", "PhysicsAdapter<3_usize>>::step"),
    ("physics: parry queries", ">::signed_distances"),
    ("physics: rapier step", "pnf_sim::physics::Actuator"),
    ("physics: rapier step", ">::set_velocity"),
    ("physics: rapier step", ">::set_force"),
    ("physics: rapier step", ">::robot_position"),
    ("physics: rapier step", ">::robot_velocity"),
    ("field", "pnf_sim::controller::Controller<"),
    ("estimator", "pnf_sim::estimator::"),
    ("estimator", "pnf_sim::sensor::"),
    ("bookkeeping", "pnf_sim::simulation::Simulation<_>::run"),
    ("bookkeeping", "pnf_sim::simulation::Simulation<_>::step_observed"),
    ("bookkeeping", "pnf_sim::trials::study::TrialRow::from_outcome"),
]


def classify(frames):
    if any(marker in frame for frame in frames for marker in SETUP_FRAMES):
        for frame in frames:
            for component, marker in SETUP_MARKERS:
                if marker in frame:
                    return component
        return "set-up: other"
    for frame in frames:
        for component, marker in MARKERS:
            if marker in frame:
                return component
    return "study"


def main(path):
    counts = collections.Counter()
    with open(path, encoding="utf-8", errors="replace") as f:
        frames = []
        for line in f:
            line = line.strip()
            if not line:
                if frames:
                    counts[classify(frames)] += 1
                frames = []
                continue
            if " " in line:
                frames.append(line.split(" ", 1)[1])
        if frames:
            counts[classify(frames)] += 1
    total = sum(counts.values())
    for component, n in sorted(counts.items()):
        print(f"{component:28s} {n:7d} {100.0 * n / total:6.2f} %")
    print(f"{'total':28s} {total:7d}")


if __name__ == "__main__":
    main(sys.argv[1])
