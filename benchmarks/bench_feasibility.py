"""Feasibility checks per second: per-point piqp QP (34) vs the cached wrench-polytope batch.

Run: ``.venv/bin/python benchmarks/bench_feasibility.py [--qp-points N] [--batch-points M]``.
Prints a markdown table (paste into benchmarks/RESULTS.md). Both paths answer the same
FEASIBLE(x, sigma, w) queries (dynamic part, eq. (34)-(35)) on the TORO-like stances of the
paper's Section VI case; the ratio is measured in this run. The polytope build (once per stance)
is reported separately and is not part of the per-check time.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from dcm_gym.contacts import Contact, RobotModel, Stance, WrenchFeasibility, com_wrench

FOOT = (0.11, 0.05)


def toro_stances() -> dict[str, Stance]:
    """Stances of the toro_hemisphere case (SPEC geometry), defined here to stand alone."""
    eye = np.eye(3)
    c1 = Contact([0.0, -0.1, 0.0], eye, FOOT, name="c1")
    c2 = Contact([0.0, 0.1, 0.0], eye, FOOT, name="c2")
    c3 = Contact([0.25, 0.4, 0.9], eye, (0.05, 0.05), kind="hand", name="c3")
    c4 = Contact([0.62, -0.1, 0.0], eye, FOOT, name="c4")
    return {
        "{c1,c2}": Stance([c1, c2]),
        "{c1,c2,c3}": Stance([c1, c2, c3]),
        "{c2,c3}": Stance([c2, c3]),
        "{c2,c3,c4}": Stance([c2, c3, c4]),
    }


def queries(stance: Stance, robot: RobotModel, count: int, rng: np.random.Generator):
    """CoMs around the stance at about CoM height and the wrenches of nearby VRPs (eq. (37))."""
    feet = np.array([c.position for c in stance if c.kind == "foot"])
    center = feet.mean(axis=0)
    x = center + rng.uniform([-0.3, -0.3, 0.7], [0.4, 0.4, 1.0], (count, 3))
    v = x + rng.normal(0.0, 0.05, (count, 3))
    return x, com_wrench(x, v, robot)


def run(qp_points: int, batch_points: int, seed: int = 0) -> str:
    robot = RobotModel()
    rng = np.random.default_rng(seed)
    rows = []
    for name, stance in toro_stances().items():
        wf = WrenchFeasibility(robot)
        t0 = time.perf_counter()
        poly = wf.polytope(stance)
        build = time.perf_counter() - t0
        x, w = queries(stance, robot, batch_points, rng)
        wf.dynamically_feasible_batch(x[:10], stance, w[:10], backend="qp")  # warm the solver
        t0 = time.perf_counter()
        slow = wf.dynamically_feasible_batch(x[:qp_points], stance, w[:qp_points], backend="qp")
        t_qp = (time.perf_counter() - t0) / qp_points
        reps = 5
        t0 = time.perf_counter()
        for _ in range(reps):
            fast = wf.dynamically_feasible_batch(x, stance, w, backend="polytope")
        t_fast = (time.perf_counter() - t0) / (reps * batch_points)
        agree = float(np.mean(fast[:qp_points] == slow))
        rows.append(
            f"| {name} | {poly.n_facets} | {build * 1e3:.0f} | {1 / t_qp:,.0f} | {1 / t_fast:,.0f} "
            f"| {t_qp / t_fast:,.0f}x | {slow.mean():.2f} | {agree * 100:.2f} % |"
        )
    header = [
        f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} logical CPUs, "
        f"Python {platform.python_version()}, numpy {np.__version__}; "
        f"piqp on {qp_points} points per stance, batch on {batch_points} points x 5.",
        "",
        "| stance | facets | build (ms) | piqp checks/s | batch checks/s | ratio "
        "| feasible share | agreement |",
        "|---|---|---|---|---|---|---|---|",
    ]
    return "\n".join(header + rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--qp-points", type=int, default=1000)
    parser.add_argument("--batch-points", type=int, default=20000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print(run(args.qp_points, args.batch_points, args.seed))


if __name__ == "__main__":
    main()
