"""Placement methods on the shipped suites through ``dcm_gym.planning.place`` (issue 19).

Run: OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_placement.py
     [--suites standard hard fresh]
Prints a markdown section for benchmarks/RESULTS.md ("Placement methods on the suites").

Every method starts from the rest VRPs (36) of each scene and moves inside the same box
(V_ini +- 0.3 m for the margin methods and the policy). Scenes are prepared (rest VRPs, cost
model, certificate) before any method is timed, so the times are the methods' own. CMA-ES has
a fixed budget of 440 g(V) evaluations (what ``dcm-gym evaluate`` gives it when it does not
run Nelder-Mead first: 2.2 x the 200 Nelder-Mead iterations), seed 0. The ratios of mean wall
time are against CMA-ES measured in the same run, scene by scene, in the same process.

``fresh`` is a report group of scenes no commit was tuned on: 3 scenes of each family, the
first with g(V_ini) > 0 from family seed :data:`FRESH_SEED` on (margin descent was developed on
the first 12 scenes of ``hard``, which makes ``hard`` partly a development figure).
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from dcm_gym import planning, scenarios
from dcm_gym.planning.certificate import certificate_for

METHODS = {
    "cmaes": {"max_evaluations": 440, "seed": 0},
    "nelder_mead": {"max_iterations": 200},
    "margin_descent": {},
    "policy": {},
    "policy+nm": {},
    "policy+descent": {},
}


#: First family seed of the ``fresh`` group: scenes no commit tuned on (drawn for the report);
#: the report split of :mod:`dcm_gym.scenarios.splits`.
FRESH_SEED = scenarios.REPORT_SEED_START


def fresh_scenes(per_family: int = 3) -> list:
    """Family scenes of seeds never used in development, those with g(V_ini) > 0."""
    out = []
    for family in scenarios.FAMILIES:
        seed = FRESH_SEED
        found = 0
        while found < per_family:
            scene = scenarios.family_scene(family, seed)
            seed += 1
            if planning.prepare(scene).start_cost > 0.0:
                out.append(scene)
                found += 1
    return out


def run(suite: str, methods: list[str]) -> dict[str, dict[str, list[float]]]:
    out = {m: {"g": [], "seconds": [], "certified": [], "gap": []} for m in methods}
    scenes = fresh_scenes() if suite == "fresh" else scenarios.suite(suite)
    known = {} if suite == "fresh" else scenarios.best_known(suite)
    for scenario in scenes:
        scene = planning.prepare(scenario)
        certificate_for(scene.cost_model)
        for method in methods:
            start = time.perf_counter()
            placed = planning.place(scene, method, **METHODS[method])
            wall = time.perf_counter() - start
            out[method]["g"].append(placed.g)
            out[method]["seconds"].append(placed.seconds if method.startswith("policy") else wall)
            out[method]["certified"].append(float(placed.certified))
            if scenario.name in known:
                out[method]["gap"].append(placed.g - known[scenario.name])
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suites", nargs="+", default=["standard", "hard", "fresh"])
    parser.add_argument("--methods", nargs="+", default=list(METHODS))
    args = parser.parse_args()
    planning.place(
        scenarios.load("toro_hemisphere"), "policy"
    )  # load the policy and torch once, untimed
    print("## Placement methods on the suites (`benchmarks/bench_placement.py`)\n")
    print(
        f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python "
        f"{platform.python_version()}, numpy {np.__version__}, "
        f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}; "
        f"{time.strftime('%Y-%m-%d')}\n"
    )
    for suite in args.suites:
        results = run(suite, args.methods)
        reference = np.mean(results["cmaes"]["seconds"]) if "cmaes" in results else np.nan
        count = len(results[args.methods[0]]["g"])
        title = "Fresh family scenes" if suite == "fresh" else f"Suite `{suite}`"
        print(f"### {title} ({count} scenes)\n")
        print(
            "| method | mean g | g = 0 certified | gap to best-known | solved to best-known "
            "| mean s | median s | time / CMA-ES |"
        )
        print("|---|---|---|---|---|---|---|---|")
        for method, values in results.items():
            mean_s = float(np.mean(values["seconds"]))
            gaps = np.array(values["gap"])
            gap = f"{gaps.mean():.3f}" if gaps.size else "-"
            solved = "-"
            if gaps.size:
                solved = f"{int(np.sum(gaps <= scenarios.SOLVED_GAP))}/{gaps.size}"
            print(
                f"| {method} | {np.mean(values['g']):.3f} | "
                f"{int(np.sum(values['certified']))}/{count} | {gap} | {solved} | "
                f"{mean_s:.3f} | {np.median(values['seconds']) * 1e3:.1f} ms | "
                f"{mean_s / reference:.2f} |"
            )
        print()


if __name__ == "__main__":
    main()
