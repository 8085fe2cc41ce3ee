"""g(V) and the Nelder-Mead baseline on toro_hemisphere: batch (wrench polytope) vs piqp per point.

Run: .venv/bin/python benchmarks/bench_planning.py [--piqp-iterations K]
Prints a markdown section for benchmarks/RESULTS.md ("### g(V) and Nelder-Mead").

- one g(V) evaluation (Algorithm-1 points, 1937 on toro_hemisphere) with the batch backend
  and with one piqp QP (34) per point, the paper's way;
- the full 200-iteration Nelder-Mead (no early stop at g = 0, xatol = fatol = 0) with the
  batch backend; with piqp only the first K iterations are run and the time is extrapolated
  from the measured seconds per evaluation to the batch run's evaluation count;
- rest VRPs (36) for the four stances;
- the paper's Matlab figures (0.43 s, 27.8 s, other hardware) quoted beside.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from dcm_gym import planning, scenarios

PAPER_REST_S = 0.43
PAPER_NM_S = 27.8


def median_time(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--piqp-iterations", type=int, default=3)
    parser.add_argument("--iterations", type=int, default=200)
    args = parser.parse_args()

    scenario = scenarios.load("toro_hemisphere")
    rest = planning.solve_rest_vrps(scenario)
    rest_again = planning.solve_rest_vrps(scenario)
    rest_s = min(rest.seconds, rest_again.seconds)
    V0 = rest.vrps[scenario.waypoint_stances]

    build_start = time.perf_counter()
    batch = planning.CostModel(scenario, backend="batch")
    build_s = time.perf_counter() - build_start
    piqp = planning.CostModel(scenario, backend="piqp")
    polytope = planning.CostModel(scenario, backend="polytope")
    points = int(batch.evaluate(V0).n_points.sum())
    rng = np.random.default_rng(0)
    V1 = V0 + rng.normal(scale=0.03, size=V0.shape)
    g_batch, g_piqp = batch.cost(V1), piqp.cost(V1)
    t_batch = median_time(lambda: batch.cost(V1), 300)
    t_piqp = median_time(lambda: piqp.cost(V1), 3)
    t_polytope = median_time(lambda: polytope.cost(V1), 100)

    nm_batch = planning.nelder_mead(
        scenario, V0, args.iterations, cost_model=batch, xatol=0.0, fatol=0.0, stop_at_zero=False
    )
    nm_stop = planning.nelder_mead(scenario, V0, args.iterations, cost_model=batch)
    nm_piqp = planning.nelder_mead(
        scenario,
        V0,
        args.piqp_iterations,
        cost_model=piqp,
        xatol=0.0,
        fatol=0.0,
        stop_at_zero=False,
    )
    per_eval_piqp = nm_piqp.seconds / nm_piqp.evaluations
    nm_piqp_extrapolated = per_eval_piqp * nm_batch.evaluations
    same_start = np.array_equal(nm_piqp.history, nm_batch.history[: len(nm_piqp.history)])
    cma = planning.cmaes(scenario, V0, 40, cost_model=batch, seed=0)

    cpu = platform.processor() or platform.machine()
    print("### g(V) and Nelder-Mead (bench_planning.py)")
    print()
    print(
        f"Machine: {cpu}, {os.cpu_count()} cores (shared), Python {platform.python_version()}, "
        f"numpy {np.__version__}. Scenario toro_hemisphere: 7 waypoints, {points} "
        f"Algorithm-1 hull points per g(V); CostModel build (bounds + Algorithm 1) "
        f"{build_s:.2f} s."
    )
    print()
    print("| measurement | batch (fused polytope) | piqp per point | ratio | paper (Matlab) |")
    print("|---|---|---|---|---|")
    print(
        f"| one g(V) | {t_batch * 1e3:.2f} ms ({1 / t_batch:.0f} g/s) | {t_piqp:.2f} s | "
        f"{t_piqp / t_batch:.0f}x | - |"
    )
    print(f"| g(V) value at a perturbed V_ini | {g_batch:.4f} | {g_piqp:.4f} | - | - |")
    print(
        f"| one g(V), unfused (`feasible_batch` per stance) | {t_polytope * 1e3:.2f} ms | - | "
        f"{t_polytope / t_batch:.1f}x slower than fused | - |"
    )
    print(
        f"| Nelder-Mead, {args.iterations} iterations ({nm_batch.evaluations} evaluations) | "
        f"{nm_batch.seconds:.2f} s | {nm_piqp_extrapolated:.0f} s (extrapolated from "
        f"{nm_piqp.iterations} iterations, {per_eval_piqp:.2f} s/eval) | "
        f"{nm_piqp_extrapolated / nm_batch.seconds:.0f}x | {PAPER_NM_S} s |"
    )
    print(f"| rest VRPs (36), 4 stances | {rest_s:.2f} s (piqp QPs) | - | - | {PAPER_REST_S} s |")
    print()
    print(
        f"Nelder-Mead g: {nm_batch.initial_cost:.3f} -> {nm_batch.cost:.3f} "
        f"(paper 0.5 -> 0.42); with the default early stop at g = 0 it ends after "
        f"{nm_stop.iterations} iterations, {nm_stop.evaluations} evaluations, "
        f"{nm_stop.seconds:.2f} s. The piqp run follows the same path over its first "
        f"{nm_piqp.iterations} iterations: {same_start}. CMA-ES (seed 0, 40 generations): "
        f"{cma.initial_cost:.3f} -> {cma.cost:.3f} in {cma.iterations} generations, "
        f"{cma.evaluations} evaluations, {cma.seconds:.2f} s. Paper times are Matlab "
        "fminsearch on other hardware."
    )


if __name__ == "__main__":
    main()
