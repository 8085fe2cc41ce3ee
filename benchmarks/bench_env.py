"""Environment throughput on toro_hemisphere, against the time of one g(V) evaluation.

Run: ``.venv/bin/python benchmarks/bench_env.py [--steps N]``. Prints a markdown table for
``benchmarks/RESULTS.md`` ("Environment throughput"). Everything runs in one process; the
reference (one ``CostModel.evaluate`` of g(V), eq. (38)) is timed in the same run on waypoints
drawn like the environment's, so the ratio shows the overhead of the environment itself.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import gymnasium as gym
import numpy as np

import dcm_gym
from dcm_gym import planning, scenarios
from dcm_gym.envs import VrpPlacementEnv

TARGET_STEPS_PER_SECOND = 1000.0


def time_steps(env, steps: int, seed: int = 0) -> float:
    """Seconds per step of random actions (resets excluded from nothing: they are counted)."""
    env.reset(seed=seed)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(steps)]
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return (time.perf_counter() - start) / steps


def time_cost(scenario, evaluations: int, seed: int = 0) -> float:
    """Seconds per g(V) evaluation at random waypoints in the environment's region."""
    model = planning.CostModel(scenario)
    rest = planning.initial_waypoints(scenario)
    rng = np.random.default_rng(seed)
    region = np.full(3, 0.3)
    samples = [rest + rng.uniform(-1.0, 1.0, rest.shape) * region * 0.3 for _ in range(evaluations)]
    model.evaluate(rest)
    start = time.perf_counter()
    for V in samples:
        model.evaluate(V)
    return (time.perf_counter() - start) / evaluations


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=2000)
    args = parser.parse_args()

    scenario = scenarios.load("toro_hemisphere")
    cost_seconds = time_cost(scenario, args.steps)
    bare = VrpPlacementEnv(scenario="toro_hemisphere")
    bare_seconds = time_steps(bare, args.steps)
    made = gym.make("dcm_gym/VrpPlacement-v0", scenario="toro_hemisphere")
    made_seconds = time_steps(made, args.steps)
    generated = gym.make("dcm_gym/VrpPlacement-v0", scenario="training", n_scenarios=50)
    time_steps(generated, 2000)  # warm the per-scenario cache (rest VRPs, cost models)
    generated_seconds = time_steps(generated, args.steps)

    print(
        f"Machine: {platform.machine()}, {os.cpu_count()} CPUs, Python "
        f"{platform.python_version()}, dcm_gym {dcm_gym.__version__}; {args.steps} steps each.\n"
    )
    print("| Measure | Time per call | Steps/s | Ratio to one g(V) |")
    print("|---|---|---|---|")
    print(
        f"| g(V) evaluation, toro_hemisphere (reference) | {1e3 * cost_seconds:.3f} ms "
        f"| {1 / cost_seconds:.0f} | 1.00 |"
    )
    rows = (
        ("env.step, bare VrpPlacementEnv, toro_hemisphere", bare_seconds),
        ("env.step, gymnasium.make (TimeLimit, checkers), toro_hemisphere", made_seconds),
        ("env.step, gymnasium.make, 50 training scenarios (cached)", generated_seconds),
    )
    for label, seconds in rows:
        print(
            f"| {label} | {1e3 * seconds:.3f} ms | {1 / seconds:.0f} "
            f"| {seconds / cost_seconds:.2f} |"
        )
    overhead = bare_seconds - cost_seconds
    print(
        f"\nEnvironment overhead per step (bare step minus g(V)): {1e3 * overhead:.3f} ms; "
        f"target {TARGET_STEPS_PER_SECOND:.0f} steps/s on toro_hemisphere: "
        f"{'met' if 1 / made_seconds >= TARGET_STEPS_PER_SECOND else 'not met'} "
        f"({1 / made_seconds:.0f} steps/s through gymnasium.make)."
    )


if __name__ == "__main__":
    main()
