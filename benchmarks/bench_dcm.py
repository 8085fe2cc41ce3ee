"""DCM trajectory benchmark: closed forms vs scipy solve_ivp, waypoint_matrices throughput.

Run: .venv/bin/python benchmarks/bench_dcm.py
Prints a markdown section for benchmarks/RESULTS.md.
"""

from __future__ import annotations

import os
import platform
import time

import numpy as np
from scipy.integrate import solve_ivp

from dcm_gym.dcm import (
    Smoothstep,
    Trajectory,
    time_constant,
    waypoint_matrices,
    waypoint_matrices_batch,
)


def best_of(fn, repeat=3):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - start)
    return min(times), result


def main() -> None:
    rng = np.random.default_rng(0)
    V = np.column_stack([np.linspace(0, 0.9, 7), 0.1 * (-1) ** np.arange(7), np.full(7, 0.9)])
    b = time_constant(0.9)
    interp = Smoothstep(5)
    durations = np.full(6, 0.75)
    tr = Trajectory(V, V[-1], V[0], durations, b, interp)
    times = np.sort(rng.uniform(0, tr.duration, 100_000))

    t_closed, sample = best_of(lambda: tr.sample(times))

    starts = tr.phase_start_times

    def vrp(t):
        i = min(np.searchsorted(starts[1:-1], t, side="right"), 5)
        f = interp(np.clip((t - starts[i]) / durations[i], 0, 1))
        return (1 - f) * V[i] + f * V[i + 1]

    def reference():
        back = solve_ivp(
            lambda t, y: (y - vrp(t)) / b,
            (tr.duration, 0),
            V[-1],
            rtol=1e-10,
            atol=1e-12,
            dense_output=True,
        )
        fwd = solve_ivp(
            lambda t, y: (back.sol(t) - y) / b,
            (0, tr.duration),
            V[0],
            rtol=1e-10,
            atol=1e-12,
            t_eval=times,
        )
        return back.sol(times).T, fwd.y.T

    t_ivp, (dcm_ref, com_ref) = best_of(reference, repeat=1)
    dev = max(np.abs(sample.dcm - dcm_ref).max(), np.abs(sample.com - com_ref).max())

    rates = {}
    for n in (7, 50):
        d = rng.uniform(0.1, 2.0, n - 1)
        calls = 2000 if n == 7 else 500
        start = time.perf_counter()
        for _ in range(calls):
            waypoint_matrices(d, b, interp)
        rates[n] = calls / (time.perf_counter() - start)
        batch = rng.uniform(0.1, 2.0, (10_000, n - 1))
        t_batch, _ = best_of(lambda batch=batch: waypoint_matrices_batch(batch, b, interp))
        rates[f"batch{n}"] = batch.shape[0] / t_batch

    print(
        f"Machine: {platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, "
        f"numpy {np.__version__}"
    )
    print()
    print("| measurement | value |")
    print("|---|---|")
    print(f"| 1e5 samples, closed form (`Trajectory.sample`) | {t_closed * 1e3:.1f} ms |")
    print(f"| same samples, `solve_ivp` (rtol 1e-10) | {t_ivp * 1e3:.0f} ms |")
    print(f"| speed-up closed form / solve_ivp | **{t_ivp / t_closed:.0f}x** |")
    print(f"| max deviation from solve_ivp | {dev:.1e} m |")
    print(f"| `waypoint_matrices` calls/s, n = 7 | {rates[7]:,.0f} |")
    print(f"| `waypoint_matrices` calls/s, n = 50 | {rates[50]:,.0f} |")
    for n in (7, 50):
        print(
            f"| `waypoint_matrices_batch` matrices/s, n = {n} (batches of 1e4) | "
            f"{rates[f'batch{n}']:,.0f} |"
        )


if __name__ == "__main__":
    main()
