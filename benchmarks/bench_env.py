"""Environment throughput: the default env (resets included), toro, flat_walk and an n = 12 scene.

Run: ``OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_env.py [--steps N]``. Prints a
markdown table for ``benchmarks/RESULTS.md`` ("Environment throughput"). Everything runs in
one process, one BLAS thread (as in a vector-env worker), seeded random actions, episodes
of ``gymnasium.make``'s 20 steps with their resets counted. Rows:

- ``gymnasium.make("dcm_gym/VrpPlacement-v0")``: the default env, its pool of 1,000 generated
  training scenes. *cold*: a fresh in-memory and disk cache, so every first visit of a scene
  prepares it (rest VRPs (36) and the cost model); *warm*: the same env after every scene of
  the pool was prepared once (what a training run sees after its first pass, or from its
  first step when the disk cache holds the pool); *disk cache only*: a new process's first
  steps (empty in-memory cache) once the disk cache holds the pool;
- one fixed scene each: ``toro_hemisphere`` (n = 7), ``flat_walk`` (n = 11) and a generated
  n = 12 scene (``random-<seed>`` with 12 waypoints, ``max_waypoints=12``).

The ratio column is each row's steps/s over the toro row's, from the same run; the reference
column is ``CostModel.evaluate`` timed on exactly the waypoints the environment visited (the
cost of g(V) alone). The rows are measured round-robin ``--repeats`` times and the median is
reported, so that load on the shared machine hits all rows alike.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import time

import gymnasium as gym

import dcm_gym
import dcm_gym.scenarios
from dcm_gym.envs import sources

TARGET_TORO = 2000.0
TARGET_DEFAULT_RATIO = 0.5


def run_steps(env, steps: int, seed: int) -> tuple[float, list]:
    """Steps per second of seeded random actions (resets included) and the visited V."""
    env.reset(seed=seed)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(steps)]
    visited = []
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, info = env.step(action)
        visited.append((env.unwrapped.prepared_scenario.cost_model, info["V"]))
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - start), visited


def cost_rate(visited: list) -> float:
    """g(V) evaluations per second on the visited (cost model, V) pairs."""
    start = time.perf_counter()
    for model, V in visited:
        model.evaluate(V)
    return len(visited) / (time.perf_counter() - start)


def n12_seed() -> int:
    """The first training seed whose generated scene has 12 waypoints (max_waypoints=12)."""
    for seed in range(10_000):
        if dcm_gym.scenarios.generate(seed, max_waypoints=12).n_waypoints == 12:
            return seed
    raise RuntimeError("no 12-waypoint scene in the first 10,000 seeds")


def warm_pool(env) -> float:
    """Prepare every scene of the env's pool once; returns seconds per scene."""
    source = env.unwrapped.source
    start = time.perf_counter()
    for index in range(source.size):
        sources.prepared(*source.entry(index))
    return (time.perf_counter() - start) / source.size


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    os.environ["DCM_GYM_CACHE_DIR"] = tempfile.mkdtemp(prefix="dcm_gym-bench-env-")
    sources.clear_cache()

    seed12 = n12_seed()
    fixed = {
        "toro_hemisphere (n = 7)": gym.make("dcm_gym/VrpPlacement-v0", scenario="toro_hemisphere"),
        "flat_walk (n = 11)": gym.make("dcm_gym/VrpPlacement-v0", scenario="flat_walk"),
        f"generated random-{seed12} (n = 12)": gym.make(
            "dcm_gym/VrpPlacement-v0",
            scenario=[dcm_gym.scenarios.generate(seed12, max_waypoints=12)],
            max_waypoints=12,
        ),
    }
    default = gym.make("dcm_gym/VrpPlacement-v0")
    # cold: the first steps of the default env on an empty cache (one measurement only: a
    # cache is cold once)
    cold_rate, _ = run_steps(default, args.steps, seed=123)
    prep_seconds = warm_pool(default)
    # disk: a new process's view (empty in-memory cache) once the disk cache holds the pool
    sources.clear_cache()
    disk_rate, _ = run_steps(gym.make("dcm_gym/VrpPlacement-v0"), args.steps, seed=321)
    warm_pool(default)  # back in memory for the warm rows
    envs = {"default env, 1,000 training scenes, warm": default, **fixed}
    for env in fixed.values():
        run_steps(env, 200, seed=0)  # prepare the scene
    rates: dict[str, list[float]] = {label: [] for label in envs}
    costs: dict[str, list[float]] = {label: [] for label in envs}
    for repeat in range(args.repeats):
        for label, env in envs.items():
            rate, visited = run_steps(env, args.steps, seed=repeat)
            rates[label].append(rate)
            costs[label].append(cost_rate(visited))

    toro = statistics.median(rates["toro_hemisphere (n = 7)"])
    print(
        f"Machine: {platform.machine()}, {os.cpu_count()} CPUs (shared), Python "
        f"{platform.python_version()}, dcm_gym {dcm_gym.__version__}, "
        f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}; "
        f"{args.steps} steps per row, median of {args.repeats} round-robin repeats.\n"
    )
    print("| Environment | steps/s | vs toro | g(V) alone on the same V, /s |")
    print("|---|---|---|---|")
    print(
        f"| default env, 1,000 training scenes, cold cache (first {args.steps} steps) "
        f"| {cold_rate:.0f} | {cold_rate / toro:.2f} | - |"
    )
    print(
        f"| default env, 1,000 training scenes, disk cache only (first {args.steps} steps of "
        f"a new process) | {disk_rate:.0f} | {disk_rate / toro:.2f} | - |"
    )
    for label in envs:
        rate = statistics.median(rates[label])
        print(
            f"| {label} | {rate:.0f} | {rate / toro:.2f} | {statistics.median(costs[label]):.0f} |"
        )
    warm = statistics.median(rates["default env, 1,000 training scenes, warm"])
    print(
        f"\nScene preparation (rest VRPs + cost model + g(V_ini)), whole pool: "
        f"{1e3 * prep_seconds:.1f} ms per scene. Targets: toro >= {TARGET_TORO:.0f} steps/s: "
        f"{'met' if toro >= TARGET_TORO else 'not met'} ({toro:.0f}); default env (warm) >= "
        f"{TARGET_DEFAULT_RATIO:.0%} of toro: "
        f"{'met' if warm / toro >= TARGET_DEFAULT_RATIO else 'not met'} ({warm / toro:.0%}); "
        f"cold {cold_rate / toro:.0%}."
    )


if __name__ == "__main__":
    main()
