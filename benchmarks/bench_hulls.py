"""Bounded hulls: Algorithm 1 enumeration vs bounded_hull_vertices; coefficient-bound cost/slack.

Run: ``.venv/bin/python benchmarks/bench_hulls.py [--quick]``. Prints a markdown section
(paste into benchmarks/RESULTS.md under "Bounded hulls").

1. For N = 9 (n = 7 waypoints, the paper's case) and N = 22 (n = 20), the hull of a CoM
   waypoint (rows 2 and n/2 of the XC bounds of ``com_coefficient_bounds``, points
   ``[V; xi_f; x_s]`` of a 3-D walk): Algorithm 1 (``bounded_hull_points``, the N 2^(N-1)
   enumeration), Algorithm 1 followed by Qhull for the extreme points, and
   ``bounded_hull_vertices`` (facets, the default, and the Qhull facet expansion). Equality of
   the hulls: same extreme points (as sets, 1e-9 m), relative volume difference, mutual
   containment. Ratios are from this run.
2. ``com_coefficient_bounds`` time (cache cleared) for n = 7 and n = 20.
3. Slack of the bounds against sampled extremes of XC (log-uniform samples, box corners, and
   every adjacent pair of durations on a grid with the others at structured corner patterns),
   then after polishing the worst entries by local optimization from their best sample. Slack
   is (bound - extreme found) / (upper - lower); a violation would be an extreme beyond a bound.
"""

from __future__ import annotations

import argparse
import itertools
import os
import platform
import time
from functools import partial

import numpy as np
from scipy.optimize import minimize
from scipy.spatial import ConvexHull

from dcm_gym.dcm import Smoothstep, time_constant, waypoint_matrices_batch
from dcm_gym.hulls import (
    bounded_hull_points,
    bounded_hull_vertices,
    com_coefficient_bounds,
    hull_volume,
    points_in_hull,
)
from dcm_gym.hulls.bounds import _bounds_cached

B = time_constant(0.9)
INTERP = Smoothstep(5)
POLISH = 40  # entries per side whose sampled slack is polished by local optimization


def walk(n: int, rng: np.random.Generator) -> np.ndarray:
    """[V; xi_f; x_s] for an n-waypoint walk (xi_f = v_n, x_s = v_1 as in the paper)."""
    x = np.linspace(0.0, 0.15 * (n - 1), n)
    y = 0.1 * (-1.0) ** np.arange(n) * (np.arange(n) > 0)
    z = 0.9 + 0.02 * rng.normal(size=n)
    V = np.column_stack([x, y, z])
    return np.vstack([V, V[-1], V[0]])


def timed(func, repeat: int) -> tuple[float, object]:
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = func()
        best = min(best, time.perf_counter() - t0)
    return best, out


def same_points(a: np.ndarray, b: np.ndarray, tol: float = 1e-9) -> bool:
    if len(a) != len(b):
        return False
    d = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)
    return bool(np.all(d.min(axis=1) <= tol) and np.all(d.min(axis=0) <= tol))


def hull_rows(quick: bool):
    rng = np.random.default_rng(0)
    for n in (7, 20):
        lower, upper = com_coefficient_bounds(n, B, INTERP)
        P = walk(n, rng)
        for i in (1, n // 2):
            slow_repeat = 5 if n == 7 else 1
            lo_i, hi_i = lower[i], upper[i]
            t_alg1, Q = timed(partial(bounded_hull_points, P, lo_i, hi_i), slow_repeat)
            t_qhull, hull = timed(partial(ConvexHull, Q), slow_repeat)
            reference = Q[hull.vertices]
            t_fast, fast = timed(partial(bounded_hull_vertices, P, lo_i, hi_i), 10)
            t_exp, expansion = timed(
                partial(bounded_hull_vertices, P, lo_i, hi_i, method="expansion"), 5
            )
            volume = hull.volume
            rel = abs(hull_volume(fast) - volume) / volume
            contained = bool(
                np.all(points_in_hull(Q, fast, tol=1e-9))
                and np.all(points_in_hull(fast, reference, tol=1e-9))
            )
            yield (
                f"| {n + 2} | {i + 1} | {len(Q):,} | {len(fast)} | {t_alg1 * 1e3:,.1f} | "
                f"{(t_alg1 + t_qhull) * 1e3:,.1f} | {t_fast * 1e3:.2f} | {t_exp * 1e3:.1f} | "
                f"**{t_alg1 / t_fast:,.0f}x** | {(t_alg1 + t_qhull) / t_fast:,.0f}x | "
                f"{same_points(reference, fast)} / {same_points(reference, expansion)} | "
                f"{rel:.1e} | {contained} |"
            )
            del Q, hull
            if quick:
                break


def bound_times() -> list[str]:
    rows = []
    for n in (7, 20):
        _bounds_cached.cache_clear()
        t0 = time.perf_counter()
        com_coefficient_bounds(n, B, INTERP)
        first = time.perf_counter() - t0
        t0 = time.perf_counter()
        com_coefficient_bounds(n, B, INTERP)
        cached = time.perf_counter() - t0
        rows.append(f"| {n} | {first:.2f} s | {cached * 1e6:.0f} µs |")
    return rows


def structured_durations(n: int, grid: int, t_min: float, t_max: float):
    """Chunks of duration vectors: adjacent pairs on a grid, others in 3 blocks of min/max."""
    m = n - 1
    g = np.geomspace(t_min, t_max, grid)
    pair_grid = np.array(list(itertools.product(g, g)))
    for p in range(m - 1):
        for split in range(p + 1):
            for a, bb, c in itertools.product((t_min, t_max), repeat=3):
                block = np.empty((len(pair_grid), m))
                block[:, :split] = a
                block[:, split:p] = bb
                block[:, p : p + 2] = pair_grid
                block[:, p + 2 :] = c
                yield block


def polish(n: int, entry: tuple[int, int], start: np.ndarray, sense: float, box) -> float:
    """Local L-BFGS-B (batched forward-difference gradient) on one XC entry from a sample."""
    k, j = entry
    step = 1e-7

    def value_and_grad(s: np.ndarray):
        trial = np.vstack([s, s + step * np.eye(len(s))])
        values = sense * waypoint_matrices_batch(np.exp(trial), B, INTERP)[1][:, k, j]
        return -values[0], -(values[1:] - values[0]) / step

    res = minimize(value_and_grad, np.log(start), jac=True, method="L-BFGS-B", bounds=box)
    return -sense * float(res.fun)


def slack_rows(quick: bool) -> list[str]:
    rows = []
    rng = np.random.default_rng(1)
    t_min, t_max = 0.1, 10.0
    for n in (5, 7) if quick else (5, 7, 20):
        lower, upper = com_coefficient_bounds(n, B, INTERP)
        lo_seen = np.full(lower.shape, np.inf)
        hi_seen = np.full(lower.shape, -np.inf)
        arg_lo = np.zeros((*lower.shape, n - 1))
        arg_hi = np.zeros((*lower.shape, n - 1))
        count = 0
        chunks = [np.exp(rng.uniform(np.log(t_min), np.log(t_max), size=(10_000, n - 1)))]
        if n - 1 <= 12:
            chunks.append(np.array(list(itertools.product([t_min, t_max], repeat=n - 1))))
        grid = 25 if n <= 7 else 9
        for chunk in itertools.chain(chunks, structured_durations(n, grid, t_min, t_max)):
            XC = waypoint_matrices_batch(chunk, B, INTERP)[1]
            low, high = XC.min(axis=0), XC.max(axis=0)
            better = low < lo_seen
            arg_lo[better] = chunk[XC.argmin(axis=0)[better]]
            better = high > hi_seen
            arg_hi[better] = chunk[XC.argmax(axis=0)[better]]
            lo_seen = np.minimum(lo_seen, low)
            hi_seen = np.maximum(hi_seen, high)
            count += len(chunk)
        span = np.maximum(upper - lower, 1e-300)
        violation = max(float(np.max(lower - lo_seen)), float(np.max(hi_seen - upper)), 0.0)
        mask = (hi_seen - lo_seen) > 1e-9
        slack_lo = np.where(mask, (lo_seen - lower) / span, 0.0)
        slack_hi = np.where(mask, (upper - hi_seen) / span, 0.0)
        sampled = (float(slack_lo.max()), float(slack_hi.max()))
        # Polish the entries sampling left furthest from their bound (local optimization).
        box = [(np.log(t_min), np.log(t_max))] * (n - 1)
        polished = []
        for slack, arg, sense in ((slack_lo, arg_lo, -1.0), (slack_hi, arg_hi, 1.0)):
            worst = np.argsort(slack.ravel())[::-1][:POLISH]
            for flat in worst:
                if slack.ravel()[flat] <= 1e-6:
                    continue
                entry = np.unravel_index(flat, slack.shape)
                found = polish(n, entry, arg[entry], sense, box)
                bound = upper[entry] if sense > 0 else lower[entry]
                violation = max(violation, sense * (found - bound))
                slack.ravel()[flat] = min(
                    slack.ravel()[flat], sense * (bound - found) / span[entry]
                )
            polished.append(float(slack.max()))
        rows.append(
            f"| {n} | {count:,} | {violation:.1e} | {sampled[0]:.1e} / {sampled[1]:.1e} | "
            f"{polished[0]:.1e} / {polished[1]:.1e} | {float(np.median(slack_hi[mask])):.1e} |"
        )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="one row per N, no n = 20 slack")
    args = parser.parse_args()
    print(
        f"Machine: {platform.machine()}, {os.cpu_count()} logical CPUs, Python "
        f"{platform.python_version()}, numpy {np.__version__}; smoothstep 5, b = "
        f"{B:.4f} s (delta_z 0.9 m), durations in [0.1, 10] s.\n"
    )
    print("### Algorithm 1 vs `bounded_hull_vertices`\n")
    print(
        "| N | waypoint | Alg. 1 points | extreme points | Alg. 1 (ms) | Alg. 1 + Qhull (ms) | "
        "fast, facets (ms) | fast, expansion (ms) | ratio Alg. 1 / fast | "
        "ratio (Alg. 1 + Qhull) / fast | same vertices (facets / expansion) | "
        "volume rel. diff | mutual containment |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for row in hull_rows(args.quick):
        print(row, flush=True)
    print("\n### `com_coefficient_bounds` cost\n")
    print("| n | first call | cached call |")
    print("|---|---|---|")
    for row in bound_times():
        print(row, flush=True)
    print("\n### Slack of the bounds against sampled extremes\n")
    print(
        "| n | duration vectors | worst violation | max slack lower / upper, sampled | "
        f"max slack lower / upper, after polishing the {POLISH} worst | median slack, upper |"
    )
    print("|---|---|---|---|---|---|")
    for row in slack_rows(args.quick):
        print(row, flush=True)


if __name__ == "__main__":
    main()
