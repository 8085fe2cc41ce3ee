"""Duration planner time over every suite scene and placement method (issue 20, item 5).

For every scene of the ``standard`` and ``hard`` suites and each method (the rest VRPs,
Nelder-Mead 200 iterations, the shipped policy, and the shipped best-known waypoints), the
waypoints go through ``dcm_gym.sim.plan_for_rollout``, the planner of every rollout path (torso
clearance margins tried in turn, one budget for all of them, default
``dcm_gym.timing.DEFAULT_TIME_BUDGET`` = 30 s per placement). Reported per method and over
all: median, p95 and max planner wall time, and how many placements got durations, were
proven to have none within the search, or ran out of the budget. Placement time is not
counted. Worker processes run one BLAS thread each; times are per placement, measured in
the worker: wall seconds (what the budget bounds) and the worker's CPU seconds (which load
from other jobs on a shared machine does not inflate); the load average is printed with them.

Run: ``OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_planner_suites.py
[--workers 2] [--suites standard hard] [--subset K] [--out rows.json]`` (prints a markdown
section for ``benchmarks/RESULTS.md``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import time

import numpy as np

from dcm_gym._atomic import write_text

try:  # run as a script (benchmarks/ on sys.path) or imported as benchmarks.<module>
    from _cli import writable_file
except ImportError:  # pragma: no cover
    from benchmarks._cli import writable_file

METHODS = ("rest", "nelder_mead", "policy", "best_known")
_policy = None


def _waypoints(scene, suite: str, method: str) -> tuple[np.ndarray, float]:
    """The method's waypoints for a scene and their g."""
    global _policy
    from dcm_gym import planning
    from dcm_gym.scenarios.best_known import best_known_entries

    if method == "best_known":
        entry = best_known_entries(suite)[scene.name]
        return np.asarray(entry["V"], dtype=float), float(entry["g"])
    if method == "policy":
        if _policy is None:
            from dcm_gym.training.policy import load_shipped_policy

            _policy = load_shipped_policy()
        placed = _policy.place(scene)
        return placed.V, float(placed.cost)
    if method == "nelder_mead":
        placed = planning.place(scene, "nelder_mead", max_iterations=200)
    else:
        placed = planning.place(scene, "rest")
    return placed.V, float(placed.g)


def _run(job: tuple[str, str, str]) -> dict:
    suite, name, method = job
    from dcm_gym.errors import BudgetExhaustedError, InfeasibleError
    from dcm_gym.scenarios import suite as load_suite
    from dcm_gym.sim import plan_for_rollout

    scene = next(s for s in load_suite(suite) if s.name == name)
    V, g = _waypoints(scene, suite, method)
    start, cpu_start = time.perf_counter(), time.process_time()
    torso_only = False
    try:
        plan = plan_for_rollout(V, scene)
        outcome, detail = "durations", f"torso margin {plan.torso_margin}"
    except BudgetExhaustedError as error:
        outcome, detail = "budget", str(error).splitlines()[0][:200]
    except InfeasibleError as error:
        outcome, detail = "infeasible", str(error).splitlines()[0][:200]
        torso_only = bool(getattr(error, "torso_clear_only", False))
    seconds = time.perf_counter() - start
    cpu_seconds = time.process_time() - cpu_start
    return {
        "suite": suite,
        "scene": name,
        "method": method,
        "g": g,
        "outcome": outcome,
        "torso_clear_only": torso_only,
        "seconds": seconds,
        "cpu_seconds": cpu_seconds,
        "detail": detail,
    }


def _stats(seconds: list[float]) -> str:
    values = np.asarray(seconds)
    return (
        f"{np.median(values):.2f} | {np.percentile(values, 95):.2f} | {values.max():.2f}"
        if values.size
        else "- | - | -"
    )


def _load(values) -> str:
    return ", ".join(f"{v:.2f}" for v in values)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suites", nargs="+", default=["standard", "hard"])
    parser.add_argument("--methods", nargs="+", default=list(METHODS), choices=METHODS)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--limit", type=int, default=None, help="first K scenes per suite")
    parser.add_argument(
        "--subset",
        type=int,
        default=None,
        help="every K-th placement only (development runs; the RESULTS figure is the full run)",
    )
    parser.add_argument("--out", default=None, help="JSON file for every row")
    args = parser.parse_args()
    out = writable_file(parser, args.out) if args.out else None

    from dcm_gym.parallel import map_ordered
    from dcm_gym.scenarios import suite as load_suite
    from dcm_gym.timing import DEFAULT_TIME_BUDGET

    jobs = []
    for suite in args.suites:
        names = [s.name for s in load_suite(suite)][: args.limit]
        jobs += [(suite, name, method) for name in names for method in args.methods]
    if args.subset:
        jobs = jobs[:: args.subset]
    load_before = os.getloadavg()
    started = time.perf_counter()
    rows = []
    for k, row in enumerate(map_ordered(_run, jobs, workers=args.workers), start=1):
        rows.append(row)
        print(
            f"[{k}/{len(jobs)}] {row['suite']} {row['scene']} {row['method']}: "
            f"{row['outcome']} in {row['seconds']:.2f} s",
            flush=True,
        )
    wall = time.perf_counter() - started
    load_after = os.getloadavg()
    if out is not None:
        write_text(out, json.dumps(rows, indent=1))

    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=False
    ).stdout.strip()
    print(
        f"\nMachine: {platform.machine()}, {os.cpu_count()} CPUs (shared), Python "
        f"{platform.python_version()}, commit {commit}, {args.workers} workers, "
        f"{len(rows)} placements in {wall:.0f} s wall; budget {DEFAULT_TIME_BUDGET:g} s per "
        f"placement; load average (1, 5, 15 min) {_load(load_before)} at the start, "
        f"{_load(load_after)} at the end.\n"
    )
    print(
        "| method | placements | durations | no durations | budget ran out | "
        "median s | p95 s | max s |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for method in [*args.methods, "all"]:
        sel = [r for r in rows if method in ("all", r["method"])]
        counts = {
            o: sum(r["outcome"] == o for r in sel) for o in ("durations", "infeasible", "budget")
        }
        print(
            f"| {method} | {len(sel)} | {counts['durations']} | {counts['infeasible']} | "
            f"{counts['budget']} | {_stats([r['seconds'] for r in sel])} |"
        )
    print("\nCPU seconds of the worker process (what load from other jobs does not inflate):\n")
    print("| method | median CPU s | p95 CPU s | max CPU s |")
    print("|---|---|---|---|")
    for method in [*args.methods, "all"]:
        sel = [r for r in rows if method in ("all", r["method"])]
        print(f"| {method} | {_stats([r['cpu_seconds'] for r in sel])} |")
    for outcome in ("durations", "infeasible", "budget"):
        sel = [r for r in rows if r["outcome"] == outcome]
        print(
            f"\n{outcome}: {len(sel)} placements, wall median | p95 | max "
            f"{_stats([r['seconds'] for r in sel])} s, "
            f"CPU {_stats([r['cpu_seconds'] for r in sel])} s"
        )
    slow = sorted(rows, key=lambda r: -r["seconds"])[:5]
    print(
        "\nSlowest: "
        + "; ".join(
            f"{r['scene']} ({r['method']}, {r['outcome']}) {r['seconds']:.1f} s" for r in slow
        )
    )


if __name__ == "__main__":
    main()
