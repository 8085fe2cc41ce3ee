"""Duration planner vs brute-force grid searches over the phase durations, in the same run.

For each scenario (V = rest VRPs repeated by the waypoint-to-stance map, eq. (36)), times
``plan_durations`` (default, and fastest with ``shortest_duration = t_min``) against two
brute-force references on a small grid of durations per phase: (a) the combinations in order
of increasing total duration, stopped at the first feasible one (the shortest feasible motion
on the grid), capped at ``--max-evaluations`` (then a lower bound); (b) the exhaustive grid,
extrapolated linearly from the first ``--max-evaluations`` combinations when larger. Every
method uses the same ``evaluate_durations`` (batch polytope path, 10 ms sampling) and the same
minimum swing time.

Run: ``.venv/bin/python benchmarks/bench_planner.py`` (prints a markdown table).
"""

from __future__ import annotations

import argparse
import itertools
import os
import platform
import time

import numpy as np

from dcm_gym.contacts import WrenchFeasibility
from dcm_gym.planning.rest import rest_vrps
from dcm_gym.scenarios import load
from dcm_gym.timing import evaluate_durations, plan_durations, plan_report

GRIDS = {
    "toro_hemisphere": (0.1, 0.2, 0.4, 0.8),
    "flat_walk": (0.1, 0.3, 0.9),
}


def _cpu_name() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def brute_force(V, scenario, grid, min_swing_time, max_evaluations, feasibility):
    """Grid combinations in order of total duration; stop at the first feasible one."""
    n_phases = len(scenario.waypoint_stances) - 1
    combos = np.array(list(itertools.product(grid, repeat=n_phases)))
    order = np.argsort(combos.sum(axis=1), kind="stable")
    started = time.perf_counter()
    evaluations = 0
    for idx in order[:max_evaluations]:
        evaluations += 1
        ev = evaluate_durations(
            V, scenario, combos[idx], min_swing_time=min_swing_time, feasibility=feasibility
        )
        if ev.feasible:
            return time.perf_counter() - started, evaluations, ev, len(combos), False
    return time.perf_counter() - started, evaluations, None, len(combos), True


def exhaustive(V, scenario, grid, min_swing_time, max_evaluations, feasibility):
    """Every grid combination (the shortest feasible kept); extrapolated past the cap."""
    n_phases = len(scenario.waypoint_stances) - 1
    combos = list(itertools.product(grid, repeat=n_phases))
    started = time.perf_counter()
    best = None
    count = min(len(combos), max_evaluations)
    for tau in combos[:count]:
        ev = evaluate_durations(
            V, scenario, tau, min_swing_time=min_swing_time, feasibility=feasibility
        )
        if ev.feasible and (best is None or ev.durations.sum() < best):
            best = float(ev.durations.sum())
    seconds = time.perf_counter() - started
    extrapolated = count < len(combos)
    if extrapolated:
        seconds *= len(combos) / count
    return seconds, len(combos), best, extrapolated


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", nargs="*", default=list(GRIDS))
    parser.add_argument("--min-swing-time", type=float, default=0.4)
    parser.add_argument("--max-evaluations", type=int, default=5000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    print(
        f"Machine: {_cpu_name()}, {os.cpu_count()} CPUs, {platform.system()}, "
        f"python {platform.python_version()}; min_swing_time {args.min_swing_time} s; planner "
        f"times are the median of {args.repeats} runs; every method uses the same "
        "`evaluate_durations` (batch polytope path, 10 ms sampling).\n"
    )
    print("| scenario | method | seconds | evaluations | motion s | time / planner (default) |")
    print("|---|---|---|---|---|---|")
    for name in args.scenarios:
        scenario = load(name)
        V = rest_vrps(scenario)[np.asarray(scenario.waypoint_stances)]
        feasibility = WrenchFeasibility(scenario.robot)
        # warm the per-stance caches so every method times the search, not set-up
        evaluate_durations(V, scenario, np.full(len(V) - 1, 0.5), feasibility=feasibility)
        plans = {}
        for label, kwargs in (
            ("planner, default (shortest_duration 0.3 s)", {}),
            ("planner, fastest (shortest_duration = t_min)", {"shortest_duration": scenario.t_min}),
        ):
            runs = [
                plan_durations(
                    V,
                    scenario,
                    min_swing_time=args.min_swing_time,
                    feasibility=feasibility,
                    **kwargs,
                )
                for _ in range(args.repeats)
            ]
            plans[label] = (float(np.median([p.planner_seconds for p in runs])), runs[0])
        reference = plans["planner, default (shortest_duration 0.3 s)"][0]
        for label, (seconds, plan) in plans.items():
            rep = plan_report(plan)
            print(
                f"| {name} | {label} | {seconds:.3f} | {rep['evaluations']} | "
                f"{rep['motion_duration']:.2f} | {seconds / reference:.2f} |"
            )
        grid = GRIDS.get(name, (0.2, 0.5, 1.0))
        n_phases = len(V) - 1
        grid_text = "{" + ", ".join(f"{g:g}" for g in grid) + "}^" + str(n_phases)
        bf_time, bf_evals, bf_ev, n_combos, capped = brute_force(
            V, scenario, grid, args.min_swing_time, args.max_evaluations, feasibility
        )
        motion = "none found" if bf_ev is None else f"{bf_ev.durations.sum():.2f}"
        note = f" (stopped at {args.max_evaluations}: lower bound)" if capped else ""
        print(
            f"| {name} | grid {grid_text}, by total duration, first feasible | "
            f"{bf_time:.3f}{note} | {bf_evals} | {motion} | {bf_time / reference:.1f} |"
        )
        ex_time, n_combos, ex_best, extrapolated = exhaustive(
            V, scenario, grid, args.min_swing_time, args.max_evaluations, feasibility
        )
        motion = "none found" if ex_best is None else f"{ex_best:.2f}"
        if extrapolated:
            motion = f"{motion} (first {args.max_evaluations})"
        note = f" (extrapolated from {args.max_evaluations})" if extrapolated else ""
        print(
            f"| {name} | grid {grid_text}, exhaustive | {ex_time:.1f}{note} | {n_combos} | "
            f"{motion} | {ex_time / reference:.0f} |"
        )
    print("\nPaper (Section VI, Matlab, toro_hemisphere): planner 1.7 s, motion 3.8 s.")


if __name__ == "__main__":
    main()
