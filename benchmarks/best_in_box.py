"""How much of the gap to the best-known g is the box: a best-known g inside V_ini +- 0.3 m.

Run: OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/best_in_box.py [--suites hard]
     [--workers 2] [--restarts 3] [--evaluations 3000]

The shipped best-known g of a suite scene (``dcm_gym.scenarios.best_known``, from
``benchmarks/best_known.py``) is the lowest over every method, and CMA-ES and Nelder-Mead
search all of R^{3n}: on most ``hard`` scenes with best-known g > 0 its waypoints lie outside
the box V_ini +- 0.3 m, where the box methods (margin descent, the policy and policy + descent)
cannot go. For each scene with shipped g > 0 this script searches the box alone: CMA-ES on
``g(clip(V)) + |V - clip(V)|_1`` (``clip`` the projection on the box; the best V kept is the
projection of the best candidate, so its g is at most the value seen) for ``--restarts`` seeds
with ``--evaluations`` each, and takes the lowest of those and of the box methods' long-budget
results recorded in the shipped file (margin descent from V_ini and from seeded random points
of the box). It then runs ``policy + descent`` (the shipped configuration) and reports its g,
its gap to the in-box reference and whether it solves the scene to it (within 1e-3, the
solved-to-best-known tolerance of the placement tables). Scenes with best-known g = 0 count as
solved when policy + descent reaches 0.

Prints a markdown table for benchmarks/RESULTS.md. With ``--update``, a scene whose in-box
search found a strictly lower g than its shipped best-known g gets that g and its waypoints in
``dcm_gym/scenarios/data/best_known/<suite>.json`` (method ``cmaes-in-box@<seed>``, the status
and box bound re-derived as ``benchmarks/best_known.py`` does); the file never gets worse.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

import numpy as np
from best_known import BOX_REGION, DATA, _write, box_status  # the sibling script's box and file

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

#: The methods of the shipped best-known files that stay inside the box.
BOX_METHODS = ("margin_descent", "margin_descent@random", "policy", "policy+descent")


class BoxCost:
    """``g(clip(V)) + |V - clip(V)|_1``: g inside the box, growing with the distance outside."""

    def __init__(self, cost_model, centre: np.ndarray, region: float) -> None:
        self.model = cost_model
        self.low, self.high = centre - region, centre + region

    def clip(self, V) -> np.ndarray:
        return np.clip(np.asarray(V, dtype=float), self.low, self.high)

    def cost(self, V) -> float:
        inside = self.clip(V)
        return float(self.model.cost(inside)) + float(np.abs(np.asarray(V) - inside).sum())


def _in_box_methods(entry: dict) -> dict[str, float]:
    methods = entry.get("methods", {})
    return {k: float(v) for k, v in methods.items() if k.startswith(BOX_METHODS)}


def scene_job(job: tuple) -> dict:
    """The in-box search and policy + descent on one scene (module level: worker processes)."""
    from dcm_gym import planning
    from dcm_gym.planning.optimize import cmaes
    from dcm_gym.scenarios import best_known_entries
    from dcm_gym.scenarios.suites import suite

    suite_name, index, restarts, evaluations = job
    scenario = suite(suite_name)[index]
    entry = best_known_entries(suite_name)[scenario.name]
    scene = planning.prepare(scenario)
    started = time.perf_counter()
    placed = planning.place(scene, "policy+descent")
    descent_g, descent_s = float(placed.g), time.perf_counter() - started
    row = {
        "name": scenario.name,
        "best_known": float(entry["g"]),
        "best_known_method": entry["method"],
        "outside": float(np.abs(np.asarray(entry["V"]) - scene.rest).max()),
        "policy+descent": descent_g,
        "policy+descent_s": descent_s,
    }
    if entry["g"] == 0.0:
        row.update(in_box=0.0, in_box_method="best-known", status=entry.get("status", "solved"))
        return row
    candidates = _in_box_methods(entry)
    candidates["policy+descent (this run)"] = descent_g
    box = BoxCost(scene.cost_model, scene.rest, BOX_REGION)
    if row["outside"] <= BOX_REGION + 1e-12:
        candidates["best-known (in the box)"] = float(entry["g"])
    searched = {}
    for seed in range(restarts):
        found = cmaes(scenario, scene.rest, cost_model=box, max_evaluations=evaluations, seed=seed)
        inside = box.clip(found.V)
        candidates[f"cmaes-in-box@{seed}"] = float(scene.cost_model.cost(inside))
        searched[f"cmaes-in-box@{seed}"] = inside
    method = min(candidates, key=candidates.get)
    row.update(in_box=candidates[method], in_box_method=method, status=entry.get("status", ""))
    row["searched"] = {k: float(candidates[k]) for k in searched}
    if method in searched and candidates[method] < entry["g"]:
        row["update"] = {
            "g": candidates[method],
            "V": searched[method].tolist(),
            "method": method,
            **box_status(scene, candidates[method]),
        }
    return row


def update_file(name: str, rows: list[dict]) -> list[str]:
    """Write the strictly better in-box entries into the shipped file; the scenes updated."""
    path = DATA / f"{name}.json"
    scenes = json.loads(path.read_text())["scenes"]
    updated = []
    for row in rows:
        entry = scenes[row["name"]]
        methods = entry.setdefault("methods", {})
        for label, g in row.get("searched", {}).items():
            methods[label] = min(g, methods.get(label, np.inf))
        better = row.get("update")
        if better is not None and better["g"] < entry["g"]:
            entry.pop("box_bound", None)
            entry.update(better)
            entry["certified"] = False
            updated.append(row["name"])
    _write(path, name, scenes)
    return updated


def main() -> None:
    from dcm_gym.parallel import map_ordered
    from dcm_gym.scenarios import SOLVED_GAP, best_known_entries
    from dcm_gym.scenarios.suites import suite

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suites", nargs="+", default=["hard"])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--restarts", type=int, default=3)
    parser.add_argument("--evaluations", type=int, default=3000)
    parser.add_argument(
        "--update",
        action="store_true",
        help="write strictly lower in-box g (and waypoints) into the shipped best-known files",
    )
    args = parser.parse_args()
    if args.workers < 1 or args.restarts < 1 or args.evaluations < 10:
        parser.error("--workers and --restarts must be >= 1, --evaluations >= 10")
    for name in args.suites:  # unknown suites or missing files fail here, before any worker
        suite(name)
        best_known_entries(name)
    print("## The best-known g inside the box (`benchmarks/best_in_box.py`)\n")
    print(
        f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python "
        f"{platform.python_version()}; {time.strftime('%Y-%m-%d %H:%M')}; {args.workers} "
        f"workers, CMA-ES in the box {args.restarts} x {args.evaluations} evaluations\n"
    )
    for name in args.suites:
        started = time.perf_counter()
        jobs = [(name, k, args.restarts, args.evaluations) for k in range(len(suite(name)))]
        rows = list(map_ordered(scene_job, jobs, workers=args.workers))
        print(f"### Suite `{name}` ({len(rows)} scenes)\n")
        print(
            "| scene | best-known g (method, max abs(V - V_ini)) | status | in-box best g (method) "
            "| policy + descent g | gap to in-box best | solved to it |"
        )
        print("|---|---|---|---|---|---|---|")
        solved_box = solved_known = 0
        for row in rows:
            gap = row["policy+descent"] - row["in_box"]
            ok = gap <= SOLVED_GAP
            solved_box += ok
            solved_known += row["policy+descent"] - row["best_known"] <= SOLVED_GAP
            if row["best_known"] == 0.0:
                continue
            print(
                f"| {row['name']} | {row['best_known']:.3f} ({row['best_known_method']}, "
                f"{row['outside']:.2f} m) | {row['status']} | {row['in_box']:.3f} "
                f"({row['in_box_method']}) | {row['policy+descent']:.3f} | {gap:.3f} | "
                f"{'yes' if ok else 'no'} |"
            )
        print(
            f"\n`{name}`: policy + descent solves {solved_known}/{len(rows)} scenes to the shipped "
            f"best-known g and {solved_box}/{len(rows)} to the in-box best "
            f"({time.perf_counter() - started:.0f} s).\n"
        )
        if args.update:
            updated = update_file(name, rows)
            lowered = ", ".join(updated) or "none"
            print(f"Best-known entries lowered by the in-box search: {lowered}.\n")


if __name__ == "__main__":
    main()
