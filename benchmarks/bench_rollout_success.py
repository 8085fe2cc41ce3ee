"""Rollout success of each method's final waypoints: do g(V) = 0 plans walk in PyBullet?

Run: .venv/bin/python benchmarks/bench_rollout_success.py [--held-out 50] [--workers 2]
Prints a markdown section for benchmarks/RESULTS.md and writes every row to --out (JSON).

Scenes: the 4 shipped scenarios plus the first ``--held-out`` held-out generated scenes.
Methods: the rest VRPs V_ini (36), Nelder-Mead (200 iterations) on g(V) from V_ini, and the
shipped policy. Each final V goes through ``dcm_gym.sim.rollout_waypoints`` (the duration
planner, then the whole-body controller in PyBullet, scenario friction, every link colliding),
the same path as ``dcm-gym rollout`` and ``dcm-gym evaluate --rollouts``. Success criteria are
the fixed constants of ``dcm_gym.sim.monitor``. Rollout cost is reported as wall seconds per
simulated second, measured per rollout in this run (worker processes, one BLAS thread each).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from collections import Counter
from multiprocessing import get_context
from pathlib import Path

SHIPPED = ("toro_hemisphere", "wall_support", "flat_walk", "stairs_up")
METHODS = ("rest", "nelder_mead", "policy")
_policy = None


def _init_worker() -> None:
    os.environ["OPENBLAS_NUM_THREADS"] = "1"
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except ImportError:  # pragma: no cover - threadpoolctl is optional
        pass


def _waypoints(scenario, method: str):
    global _policy
    from dcm_gym import planning

    if method == "rest":
        return planning.initial_waypoints(scenario)
    if method == "nelder_mead":
        return planning.nelder_mead(scenario, max_iterations=200).V
    if _policy is None:
        from dcm_gym.training.policy import load_shipped_policy

        _policy = load_shipped_policy()
    return _policy.place(scenario).V


def _run(job: tuple[str, str, str]) -> dict:
    group, name, method = job
    from dcm_gym import planning, scenarios
    from dcm_gym.sim import rollout_waypoints

    scenario = scenarios.load(name)
    V = _waypoints(scenario, method)
    started = time.perf_counter()
    verdict = rollout_waypoints(scenario, V, seed=0)
    row = verdict.to_dict()
    row.update(
        group=group,
        scenario=name,
        method=method,
        g=float(planning.cost(V, scenario)),
        seconds=time.perf_counter() - started,
    )
    return row


def _rate(rows) -> str:
    ok = sum(r["success"] for r in rows)
    return f"{ok}/{len(rows)} ({100.0 * ok / max(len(rows), 1):.0f} %)" if rows else "-"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--held-out", type=int, default=50)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--methods", default=",".join(METHODS))
    parser.add_argument("--out", default="runs/bench_rollout_success.json")
    args = parser.parse_args()

    from dcm_gym.scenarios import held_out_seeds

    methods = [m for m in args.methods.split(",") if m]
    names = [("shipped", n) for n in SHIPPED]
    if args.held_out > 0:
        names += [("held_out", f"random-{s}") for s in held_out_seeds(args.held_out)]
    jobs = [(group, name, method) for group, name in names for method in methods]
    started = time.perf_counter()
    rows = []
    with get_context("spawn").Pool(args.workers, initializer=_init_worker) as pool:
        for k, row in enumerate(pool.imap_unordered(_run, jobs), 1):
            rows.append(row)
            print(
                f"[{k}/{len(jobs)}] {row['scenario']} {row['method']}: "
                f"{'ok' if row['success'] else row['cause']}",
                flush=True,
            )
    total = time.perf_counter() - started
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(rows, indent=1, default=str))

    print()
    print("## Rollout success of the methods' waypoints (`benchmarks/bench_rollout_success.py`)")
    print()
    print(
        f"Machine: {platform.machine()}, {os.cpu_count()} CPUs (shared), Python "
        f"{platform.python_version()}; {args.workers} worker processes; {len(SHIPPED)} shipped "
        f"scenes + {args.held_out} held-out generated scenes; PyBullet DIRECT, 1 ms step, "
        f"scenario friction, every link colliding; {total / 60:.1f} min in all."
    )
    print()
    print(
        "| method | success (all) | shipped | held-out | falls | failure causes "
        "| durations feasible | mean g | wall s / simulated s |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for method in methods:
        mine = [r for r in rows if r["method"] == method]
        causes = Counter(r["cause"] for r in mine if not r["success"])
        sim_s = sum(r["simulated_seconds"] for r in mine)
        wall_s = sum(r["wall_seconds"] for r in mine)
        print(
            f"| {method} | {_rate(mine)} "
            f"| {_rate([r for r in mine if r['group'] == 'shipped'])} "
            f"| {_rate([r for r in mine if r['group'] == 'held_out'])} "
            f"| {sum(r['fell'] for r in mine)} "
            f"| {', '.join(f'{c} {n}' for c, n in causes.most_common()) or '-'} "
            f"| {sum(r['durations_feasible'] for r in mine)}/{len(mine)} "
            f"| {sum(r['g'] for r in mine) / max(len(mine), 1):.4f} "
            f"| {wall_s / max(sim_s, 1e-9):.2f} |"
        )
    print()
    print("Failed rollouts (the first event of the primary cause):")
    print()
    for row in sorted(rows, key=lambda r: (r["method"], r["scenario"])):
        if not row["success"]:
            primary = [e for e in row["events"] if e["cause"] == row["cause"]]
            event = primary[0] if primary else {}
            print(
                f"- {row['method']} / {row['scenario']}: {row['cause']}"
                + (
                    f" ({event.get('detail', '')}, {event.get('time', 0.0):.2f} s)"
                    if event
                    else f" ({row['detail']})"
                )
            )


if __name__ == "__main__":
    main()
