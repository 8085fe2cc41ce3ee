"""Environment throughput on toro_hemisphere, against the time of one g(V) evaluation.

Run: ``.venv/bin/python benchmarks/bench_env.py [--steps N]``. Prints a markdown table for
``benchmarks/RESULTS.md`` ("Environment throughput"). Everything runs in one process. The
reference is ``CostModel.evaluate`` (g(V), eq. (38)) timed on exactly the waypoints the
environment visited, so the ratio isolates the overhead of the environment itself
(action checks, clipping, observation, info). Each figure is the best of ``--repeats`` runs.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import gymnasium as gym

import dcm_gym
from dcm_gym.envs import VrpPlacementEnv

TARGET_STEPS_PER_SECOND = 1000.0


def time_steps(env, steps: int, seed: int = 0) -> tuple[float, list]:
    """Seconds per step of seeded random actions (resets included), and the visited V."""
    env.reset(seed=seed)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(steps)]
    visited = []
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, info = env.step(action)
        visited.append((env.unwrapped._current.cost_model, info["V"]))
        if terminated or truncated:
            env.reset()
    return (time.perf_counter() - start) / steps, visited


def time_cost(visited: list) -> float:
    """Seconds per g(V) evaluation on the visited (cost model, V) pairs."""
    start = time.perf_counter()
    for model, V in visited:
        model.evaluate(V)
    return (time.perf_counter() - start) / len(visited)


def best_of(repeats: int, function, *args):
    results = [function(*args) for _ in range(repeats)]
    return min(results, key=lambda r: r[0] if isinstance(r, tuple) else r)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    rows = []
    envs = (
        ("bare VrpPlacementEnv, toro_hemisphere", VrpPlacementEnv(scenario="toro_hemisphere")),
        (
            "gymnasium.make (TimeLimit, checkers), toro_hemisphere",
            gym.make("dcm_gym/VrpPlacement-v0", scenario="toro_hemisphere"),
        ),
        (
            "gymnasium.make, 10 training scenarios (cached)",
            gym.make("dcm_gym/VrpPlacement-v0", scenario="training", n_scenarios=10),
        ),
    )
    for label, env in envs:
        time_steps(env, min(args.steps, 300))  # warm the per-scenario cache
        step_seconds, visited = best_of(args.repeats, time_steps, env, args.steps)
        cost_seconds = best_of(args.repeats, time_cost, visited)
        rows.append((label, step_seconds, cost_seconds))

    print(
        f"Machine: {platform.machine()}, {os.cpu_count()} CPUs (shared), Python "
        f"{platform.python_version()}, dcm_gym {dcm_gym.__version__}; {args.steps} steps, "
        f"best of {args.repeats}.\n"
    )
    print("| Environment | env.step | Steps/s | g(V) on the same V | Ratio step / g(V) |")
    print("|---|---|---|---|---|")
    for label, step_seconds, cost_seconds in rows:
        print(
            f"| {label} | {1e3 * step_seconds:.3f} ms | {1 / step_seconds:.0f} "
            f"| {1e3 * cost_seconds:.3f} ms | {step_seconds / cost_seconds:.2f} |"
        )
    label, step_seconds, cost_seconds = rows[1]
    print(
        f"\nEnvironment overhead per step on toro_hemisphere (step minus g(V)): "
        f"{1e3 * (step_seconds - cost_seconds):.3f} ms. Target {TARGET_STEPS_PER_SECOND:.0f} "
        f"steps/s: {'met' if 1 / step_seconds >= TARGET_STEPS_PER_SECOND else 'not met'} "
        f"({1 / step_seconds:.0f} steps/s through gymnasium.make; g(V) alone allows "
        f"{1 / cost_seconds:.0f}/s)."
    )


if __name__ == "__main__":
    main()
