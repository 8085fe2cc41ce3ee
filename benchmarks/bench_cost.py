"""g(V) speed on scenes of 7-12 waypoints, Nelder-Mead on flat_walk, and growth with n.

Run: OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_cost.py [--repeat R] [--quick]
Prints a markdown section for benchmarks/RESULTS.md ("## g(V) speed and growth with n").

- one g(V) (Algorithm-1 points, default CostModel: exact pruning, then the per-point test of
  the rows left open) on toro_hemisphere, flat_walk, stairs_up and a generated n = 12 scene,
  against the pre-change fused path (kept below as ``unpruned_g``: every point, one
  ``O @ P`` product, wrenches about the origin, every polytope row), both in this run, with
  the ratio of each scene's time to toro_hemisphere's; the values of both are compared;
- Nelder-Mead, 200 iterations (no early stop, ``xatol = fatol = 0``) on flat_walk:
  ``planning.nelder_mead`` (batched initial simplex and shrinks, pruned g) against
  ``scipy.optimize.minimize`` on ``unpruned_g`` (the pre-change implementation), same path;
- n = 5..25: Algorithm-1 points per scene (counted from the bounds), ms per g with
  Algorithm 1 where the scene is under the point budget (``DEFAULT_MAX_POINTS``), and with
  ``points="vertices"`` for every n. Scenes: generated ones (n = 9, 12, ..., 24) and
  toro_hemisphere, with extra waypoints on their last stance for the n in between.

Timings are medians over ``--repeat`` runs, over several V (V_ini plus 3 cm noise); the
machine is shared with other jobs, so the medians matter more than any one run.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from scipy.optimize import minimize  # noqa: E402

from dcm_gym import planning, scenarios  # noqa: E402
from dcm_gym.hulls import com_coefficient_bounds  # noqa: E402
from dcm_gym.planning.costmodel import (  # noqa: E402
    DEFAULT_MAX_POINTS,
    PointBudgetError,
    algorithm1_point_count,
)
from dcm_gym.planning.costmodel.points import _VERTEX_CACHE  # noqa: E402
from dcm_gym.scenarios import generator  # noqa: E402


def unpruned_g(model, V) -> float:
    """The pre-change fused g(V): every Algorithm-1 point through every polytope row."""
    P = model.stacked_points(V)
    q = model._all_points @ P
    q_minus_v = model._all_relative @ P
    w = model._origin_wrenches(q, q_minus_v)
    q_sq = np.einsum("kd,kd->k", q, q)
    ok = np.empty(q.shape[0])
    for data, rows in zip(model._fused, model._slices, strict=True):
        ok[rows] = model._fused_rows(q[rows], q_sq[rows], w[rows], data)
    feasible = np.bincount(model._all_owner, weights=ok, minlength=model.n)
    return float(np.sum(1.0 - np.clip(feasible / model._n_points, 0.0, 1.0)))


def median_seconds(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def waypoint_sets(scenario, count: int = 4) -> list[np.ndarray]:
    V0 = planning.initial_waypoints(scenario)
    rng = np.random.default_rng(0)
    return [V0] + [V0 + rng.normal(0.0, 0.03, V0.shape) for _ in range(count - 1)]


def per_call(fn, Vs, repeat: int) -> float:
    """Median over repeats of the mean seconds per call over the V set."""
    return median_seconds(lambda: [fn(V) for V in Vs], repeat) / len(Vs)


def scene_with(n: int):
    """A scene of n waypoints: a generated one (or toro) with extra waypoints on its last stance."""
    bases = {9: (0, 1), 12: (2, 2), 15: (0, 2), 18: (0, 3), 21: (5, 3), 24: (5, 4)}
    if n < 9:
        base = scenarios.load("toro_hemisphere")
        if n < 7:
            data = scenarios.scenario_to_dict(base)
            data["waypoint_stances"] = [0, 1, 2, 3, 3] if n == 5 else [0, 0, 1, 2, 3, 3]
            data["name"] = f"toro_hemisphere, map {data['waypoint_stances']}"
            return scenarios.scenario_from_dict(data)
    else:
        m = max(k for k in bases if k <= n)
        seed, steps = bases[m]
        base = generator.generate(seed, n_steps=steps, max_waypoints=m)
        assert base.n_waypoints == m
    if base.n_waypoints == n:
        return base
    data = scenarios.scenario_to_dict(base)
    stances = list(data["waypoint_stances"])
    data["waypoint_stances"] = stances + [stances[-1]] * (n - len(stances))
    data["name"] = f"{base.name} + {n - len(stances)} on its last stance"
    return scenarios.scenario_from_dict(data)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15)
    parser.add_argument("--quick", action="store_true", help="fewer repeats, n <= 16")
    args = parser.parse_args()
    repeat = 3 if args.quick else args.repeat

    print("## g(V) speed and growth with n (`benchmarks/bench_cost.py`)")
    print()
    cpu = platform.processor() or platform.machine()
    print(
        f"`OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']} .venv/bin/python "
        f"benchmarks/bench_cost.py`. Machine: {cpu}, {os.cpu_count()} cores shared with other "
        f"jobs, Python {platform.python_version()}, numpy {np.__version__}; medians of "
        f"{repeat} repeats, each over V_ini and 3 V_ini + N(0, 3 cm) waypoint sets."
    )
    print()

    # ---------------------------------------------------------------- g(V) per scene
    scenes = [
        scenarios.load("toro_hemisphere"),
        scenarios.load("flat_walk"),
        scenarios.load("stairs_up"),
        generator.generate(2, n_steps=2, max_waypoints=12),
    ]
    models = [planning.CostModel(scenario) for scenario in scenes]
    sets = [waypoint_sets(scenario) for scenario in scenes]
    same = [
        all(model.cost(V) == unpruned_g(model, V) for V in Vs)
        for model, Vs in zip(models, sets, strict=True)
    ]
    # round robin over the scenes in every repeat: a load spike of the shared machine hits
    # every scene alike, and the ratios compare numbers from the same moments
    times = np.zeros((repeat, len(scenes), 3))
    for r in range(repeat):
        for s, (model, Vs) in enumerate(zip(models, sets, strict=True)):
            stacked = np.array(Vs)
            times[r, s, 0] = per_call(model.cost, Vs, 1)
            times[r, s, 1] = per_call(lambda V, m=model: unpruned_g(m, V), Vs, 1)
            times[r, s, 2] = median_seconds(lambda m=model, X=stacked: m.cost_many(X), 1) / len(Vs)
    medians = np.median(times, axis=0)
    rows = [
        (scenario, int(model._n_points.sum()), *medians[s], same[s])
        for s, (scenario, model) in enumerate(zip(scenes, models, strict=True))
    ]
    toro_new, toro_old = rows[0][2], rows[0][3]
    print("### One g(V)")
    print()
    print(
        "| scene | n | points | g(V), pruned | ratio to toro | g(V), pre-change | ratio to "
        "toro | speed-up | `cost_many`, per V | same values |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for scenario, points, new, old, batch, same in rows:
        print(
            f"| {scenario.name} | {scenario.n_waypoints} | {points:,} | {new * 1e3:.2f} ms | "
            f"{new / toro_new:.1f}x | {old * 1e3:.2f} ms | {old / toro_old:.1f}x | "
            f"{old / new:.1f}x | {batch * 1e3:.2f} ms | {same} |"
        )
    print()

    # ---------------------------------------------------------------- Nelder-Mead on flat_walk
    flat = scenes[1]
    model = planning.CostModel(flat)
    V0 = planning.initial_waypoints(flat)
    runs = [
        planning.nelder_mead(
            flat, V0, 200, cost_model=model, xatol=0.0, fatol=0.0, stop_at_zero=False
        )
        for _ in range(max(3, repeat // 2))
    ]
    nm = runs[0]
    nm_seconds = float(np.median([r.seconds for r in runs]))
    start = time.perf_counter()
    reference = minimize(
        lambda x: unpruned_g(model, x.reshape(V0.shape)),
        V0.ravel(),
        method="Nelder-Mead",
        options={
            "maxiter": 200,
            "maxfev": 1_000_000,
            "initial_simplex": planning.fminsearch_simplex(V0.ravel(), 0.05),
            "xatol": 0.0,
            "fatol": 0.0,
        },
    )
    reference_seconds = time.perf_counter() - start
    same_path = bool(reference.fun == nm.cost and reference.nfev + 1 == nm.evaluations)
    print("### Nelder-Mead, 200 iterations, flat_walk")
    print()
    print("| implementation | evaluations | wall time | g: start -> end |")
    print("|---|---|---|---|")
    print(
        f"| `planning.nelder_mead` (batched simplex and shrinks, pruned g), median of "
        f"{len(runs)} | {nm.evaluations} | {nm_seconds:.2f} s | {nm.initial_cost:.3f} -> "
        f"{nm.cost:.3f} |"
    )
    print(
        f"| scipy `minimize` on the pre-change g | {reference.nfev + 1} | "
        f"{reference_seconds:.2f} s | {nm.initial_cost:.3f} -> {reference.fun:.3f} |"
    )
    print()
    print(
        f"Speed-up {reference_seconds / nm_seconds:.1f}x; same final cost and evaluation count: "
        f"{same_path}. "
        "(Evaluations include the start V0.)"
    )
    print()

    # ---------------------------------------------------------------- growth with n
    print("### Growth with n")
    print()
    print(
        f"Point budget `DEFAULT_MAX_POINTS` = {DEFAULT_MAX_POINTS:,} Algorithm-1 "
        "points per scene: above it `CostModel`/`cost` raise `PointBudgetError` before "
        "enumerating (the count comes from the bounds). Extreme points: the most "
        '`bounded_hull_vertices` points of one hull. "budget" = above the budget, not run.'
    )
    print()
    print(
        "| n | scene | Algorithm-1 points | CostModel build | g, Algorithm 1 | extreme points "
        "(max per hull) | g, vertices | budget check |"
    )
    print("|---|---|---|---|---|---|---|---|")
    top = 16 if args.quick else 25
    for n in range(5, top + 1):
        scenario = scene_with(n)
        robot = scenario.robot
        lower, upper = com_coefficient_bounds(
            n, robot.b, scenario.interpolation, scenario.t_min, scenario.t_max
        )
        points = int(algorithm1_point_count(lower, upper).sum())
        Vs = waypoint_sets(scenario, 3)
        build = g_alg = "budget"
        start = time.perf_counter()
        try:
            model = planning.CostModel(scenario)
        except PointBudgetError:
            check = f"{(time.perf_counter() - start) * 1e3:.0f} ms to raise"
        else:
            check = "-"
            build = f"{time.perf_counter() - start:.2f} s"
            reps = repeat if points < 300_000 else 1
            g_alg = f"{per_call(model.cost, Vs, reps) * 1e3:.1f} ms"
            del model
        _VERTEX_CACHE.clear()
        vertices = planning.CostModel(scenario, points="vertices")
        most = int(vertices.evaluate(Vs[0]).n_points.max())
        g_vert = per_call(vertices.cost, Vs, max(1, repeat // 3))
        print(
            f"| {n} | {scenario.name} | {points:,} | {build} | {g_alg} | {most} | "
            f"{g_vert * 1e3:.1f} ms | {check} |"
        )


if __name__ == "__main__":
    main()
