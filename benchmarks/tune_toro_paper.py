"""How ``toro_paper``'s parameters were chosen: a seeded search for the paper's Nelder-Mead run.

Run: OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/tune_toro_paper.py [--stages local]
     [--top 10]    (``--stages all`` repeats the whole search: about 12 minutes on 2 cores)

``toro_paper`` is ``toro_hemisphere`` (the paper's Section VI geometry: feet c1, c2, c4, the
left hand c3 on its support, the hemisphere; friction 0.7) with a tighter robot, chosen so that
Nelder-Mead-200 from the rest VRPs (36) behaves as in the paper: g(V_ini) = 0.50 and 0.42 after
200 iterations, where it stalls.

What decides g(V_ini): only waypoint 6 (the first of stance [c2, c3, c4], the step onto c4) is
infeasible at V_ini, and only by reach. Its Algorithm-1 points split into two clusters by the
weight of v_5 (the rest VRP of [c2, c3]): about 0 or about 0.2. The rest VRP of [c2, c3, c4]
sits on c4's shrunk reach limit (the 2 cm margin of (36)), so the second cluster lies about
1-2 cm beyond the limit whatever the limit is: its share of the points, 0.587-0.62 with the
paper's durations, is structural, and no reach limit, friction or c4 position alone lowers it
(the previous grid of this script: 0.587 at best). The duration bounds change the clusters: a
t_min near 0.6 s with t_max near 2 s brings the share to 0.52-0.54, and tight reach windows
(4-5 cm for the legs, a hand reach of about 0.4 m) make Nelder-Mead stall above 0.

Score: ``|g(V_ini) - 0.50| + |g_NM200 - 0.42|``. A point qualifies when its start is in
[0.45, 0.55], its end in [0.35, 0.45], and Nelder-Mead stopped by its own tolerances before
the 200th iteration (a genuine stall, not a budget cut). The shipped point is the qualifying
point of lowest score (ties: fewer iterations), from the last stage, which keeps c4 where the
paper has it. The stages, each a seeded uniform or normal draw, ran in this order, each
centred on the best points of the ones before:

- ``wide`` (seed 3, 300 scenes): foot reach [lo, lo + w], lo in [0.86, 0.93], w in
  [0.03, 0.08]; t_min in [0.25, 0.7] s; t_max in {2, 3, 5, 10} s; interpolation order in
  {3, 5, 7}; c4 x in [0.58, 0.68] m; hand reach [0.15, h], h in [0.4, 0.7]. Best start 0.543
  (t_max = 2 s), but Nelder-Mead did not move from it.
- ``short`` (seed 4, 300): the same with t_min in [0.45, 0.65], t_max in [1.5, 3.0],
  w in [0.03, 0.06]. Starts 0.52-0.54, ends 0.49-0.54.
- ``narrow`` (seed 5, 300): lo in [0.86, 0.90], w in [0.035, 0.055], t_min in [0.55, 0.66],
  t_max in [1.6, 2.4], c4 x in [0.60, 0.68], h in [0.40, 0.55]. Ends 0.46-0.49.
- ``local`` (seed 7, 200): normal steps around (lo, w, t_min, t_max, h) = (0.867, 0.044,
  0.585, 2.1, 0.458) (the best of a local stage around the ``narrow`` best) with
  c4 at the paper's x = 0.62 and order 5. Gives the shipped point, (0.867, 0.91) /
  (0.15, 0.413) / 0.586-1.97 s: 0.543 -> 0.395 in 56 iterations.

- ``wide_window`` (seed 8, 250), run afterwards: lo in [0.84, 0.88], w in [0.058, 0.075],
  t_min in [0.5, 0.66], t_max in [1.6, 2.6], h in [0.4, 0.6], c4 x = 0.62, order 5. With the
  shipped point's other values, margin descent's waypoints get feasible durations from the
  duration planner once the legs' window reaches 0.867-0.926 m (5.9 cm), so this stage looked
  for a stalling Nelder-Mead among walkable windows: none qualified (Nelder-Mead there either
  reaches 0 or does not move from the start: 0.524-0.587). The thin reach shell that makes
  Nelder-Mead stall is what leaves the swing onto c4 no feasible durations.

Nelder-Mead's end value is not smooth in these parameters (a neighbouring point ends anywhere
from 0 to its start), so the search samples rather than descends, and the shipped values are
the sampled ones, unrounded.
"""

from __future__ import annotations

import argparse
import copy
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

PAPER = (0.50, 0.42)
START_BAND = (0.45, 0.55)
END_BAND = (0.35, 0.45)
ITERATIONS = 200


def scene(point: dict, name: str = "toro_paper-search"):
    """``toro_hemisphere`` with the point's reach limits, duration bounds, order and c4 x."""
    from dcm_gym import scenarios
    from dcm_gym.scenarios.scenario import scenario_from_dict, scenario_to_dict

    data = copy.deepcopy(scenario_to_dict(scenarios.load("toro_hemisphere")))
    data["robot"]["reach"] = {"foot": list(point["foot"]), "hand": list(point["hand"])}
    data["t_min"] = point["t_min"]
    data["t_max"] = point["t_max"]
    data["interpolation"] = point["interpolation"]
    data["contacts"]["c4"]["position"][0] = point["c4x"]
    data["name"] = name
    return scenario_from_dict(data)


def nelder_mead_run(point: dict) -> tuple[float, float, int]:
    """``(g(V_ini), g after Nelder-Mead-200, iterations it ran)`` on the point's scene."""
    from dcm_gym import planning

    found = planning.nelder_mead(scene(point), max_iterations=ITERATIONS)
    return float(found.initial_cost), float(found.cost), int(found.iterations)


def _wide(rng, t_max_draw, t_min_range, width_range):
    lo = rng.uniform(0.86, 0.93)
    w = rng.uniform(*width_range)
    t_min = round(rng.uniform(*t_min_range), 3)
    t_max = t_max_draw(rng)
    return {
        "foot": [round(lo, 3), round(lo + w, 3)],
        "t_min": t_min,
        "t_max": t_max,
        "interpolation": int(rng.choice([3, 5, 7])),
        "c4x": round(rng.uniform(0.58, 0.68), 3),
        "hand": [0.15, round(rng.uniform(0.4, 0.7), 3)],
    }


def _narrow(rng):
    lo = rng.uniform(0.86, 0.90)
    w = rng.uniform(0.035, 0.055)
    return {
        "foot": [round(lo, 3), round(lo + w, 3)],
        "t_min": round(rng.uniform(0.55, 0.66), 3),
        "t_max": round(rng.uniform(1.6, 2.4), 2),
        "interpolation": int(rng.choice([3, 5, 7])),
        "c4x": round(rng.uniform(0.60, 0.68), 3),
        "hand": [0.15, round(rng.uniform(0.4, 0.55), 3)],
    }


def _local(rng):
    lo = 0.867 + rng.normal(0, 0.006)
    w = 0.044 + rng.normal(0, 0.005)
    return {
        "foot": [round(lo, 3), round(lo + w, 3)],
        "t_min": round(0.585 + rng.normal(0, 0.02), 3),
        "t_max": round(2.1 + rng.normal(0, 0.15), 2),
        "interpolation": 5,
        "c4x": 0.62,
        "hand": [0.15, round(0.458 + rng.normal(0, 0.03), 3)],
    }


def _wide_window(rng):
    lo = rng.uniform(0.84, 0.88)
    w = rng.uniform(0.058, 0.075)
    return {
        "foot": [round(lo, 3), round(lo + w, 3)],
        "t_min": round(rng.uniform(0.5, 0.66), 3),
        "t_max": round(rng.uniform(1.6, 2.6), 2),
        "interpolation": 5,
        "c4x": 0.62,
        "hand": [0.15, round(rng.uniform(0.4, 0.6), 3)],
    }


STAGES = {
    "wide": (
        3,
        300,
        lambda rng: _wide(
            rng, lambda r: float(r.choice([2.0, 3.0, 5.0, 10.0])), (0.25, 0.7), (0.03, 0.08)
        ),
    ),
    "short": (
        4,
        300,
        lambda rng: _wide(rng, lambda r: round(r.uniform(1.5, 3.0), 2), (0.45, 0.65), (0.03, 0.06)),
    ),
    "narrow": (5, 300, _narrow),
    "local": (7, 200, _local),
    "wide_window": (8, 250, _wide_window),
}


def qualifies(g0: float, g: float, iterations: int) -> bool:
    """In both bands, above 0, and stopped by Nelder-Mead's tolerances (a stall)."""
    return (
        START_BAND[0] <= g0 <= START_BAND[1]
        and END_BAND[0] <= g <= END_BAND[1]
        and iterations < ITERATIONS
    )


def run_stage(name: str) -> list[tuple]:
    """Score every point of one stage: rows ``(score, qualifies, iterations, point, g0, g)``."""
    seed, count, draw = STAGES[name]
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(count):
        point = draw(rng)
        try:
            g0, g, iterations = nelder_mead_run(point)
        except Exception as error:  # noqa: BLE001 - a point without rest VRPs is skipped
            print(f"skip {point}: {type(error).__name__}: {error}")
            continue
        score = abs(g0 - PAPER[0]) + abs(g - PAPER[1])
        rows.append((score, qualifies(g0, g, iterations), iterations, point, g0, g))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stages", nargs="+", default=["local"], help="stage names or 'all'")
    parser.add_argument("--top", type=int, default=10)
    args = parser.parse_args()
    names = list(STAGES) if args.stages == ["all"] else args.stages
    for name in names:
        if name not in STAGES:
            parser.error(f"--stages: unknown stage {name!r}; choose from {list(STAGES)} or all")
    for name in names:
        started = time.perf_counter()
        rows = sorted(run_stage(name), key=lambda r: (not r[1], r[0], r[2]))
        print(f"\n## stage {name}: {len(rows)} scenes, {time.perf_counter() - started:.0f} s")
        print(
            "| qualifies | foot reach (m) | hand reach (m) | t_min-t_max (s) | order | c4 x (m) "
            "| g(V_ini) | g after NM-200 | iterations |"
        )
        print("|---|---|---|---|---|---|---|---|---|")
        for _, ok, iterations, p, g0, g in rows[: args.top]:
            print(
                f"| {'yes' if ok else 'no'} | {p['foot']} | {p['hand']} "
                f"| {p['t_min']}-{p['t_max']} | {p['interpolation']} | {p['c4x']} "
                f"| {g0:.3f} | {g:.3f} | {iterations} |"
            )


if __name__ == "__main__":
    main()
