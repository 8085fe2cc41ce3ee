"""Environment throughput: the default env, the one-step env, toro, flat_walk, an n = 12 scene.

Run: ``OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_env.py [--steps N]
[--rows all|one-step]``. Prints markdown tables for ``benchmarks/RESULTS.md`` ("Environment
throughput"). Everything runs in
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

One-step rows (``gymnasium.make("dcm_gym/VrpPlacementOneStep-v0")``: pool of the first 150
training scenes, ``max_step`` 0.3 m, every step ends the episode, so every step is a step and
a reset to a newly drawn scene, both counted; seeded random actions):

- *warm*: ``--steps`` steps after every scene of the pool was prepared once in the process
  (what training sees after its first pass over the pool, or from its first step when the
  disk cache holds the pool and the workers loaded it);
- *cold*: the first ``--cold-steps`` (default 300) steps of a new env with an empty in-memory
  cache and an empty disk cache (a fresh ``DCM_GYM_CACHE_DIR``), so every first visit of a
  scene generates and prepares it (rest VRPs (36), wrench polytopes, cost model, g at the rest
  VRPs) and writes it to the disk cache, inside the timed loop. The process has already
  imported dcm_gym and computed the disk cache's module digests once (a one-off of a process,
  timed separately as ``module digests``);
- *disk cache only*: the first ``--cold-steps`` steps of a new env with an empty in-memory
  cache once the disk cache holds the pool (a new process of a later run).

Each is measured ``--repeats`` times round-robin with the other rows (a cold repeat uses a new
empty disk cache and fresh scenario objects) and the median is reported.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import gymnasium as gym

import dcm_gym
import dcm_gym.scenarios
from dcm_gym.envs import sources

try:  # run as a script (benchmarks/ on sys.path) or imported as benchmarks.<module>
    from _cli import scratch_dir
except ImportError:  # pragma: no cover
    from benchmarks._cli import scratch_dir

TARGET_TORO = 2000.0
TARGET_DEFAULT_RATIO = 0.5
TARGET_ONE_STEP_WARM = 1000.0
TARGET_ONE_STEP_COLD = 300.0
ONE_STEP_ID = "dcm_gym/VrpPlacementOneStep-v0"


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


def one_step_rates(steps: int, cold_steps: int, repeats: int) -> dict[str, list[float]]:
    """Steps/s of the one-step env, warm, cold and disk cache only (see the module docstring)."""
    rates: dict[str, list[float]] = {"warm": [], "cold": [], "disk": []}
    warm_env = gym.make(ONE_STEP_ID)
    warm_dir = scratch_dir("env-onestep-")
    os.environ["DCM_GYM_CACHE_DIR"] = warm_dir
    warm_pool(warm_env)
    warm_keys = _pool_entries(warm_env)
    for repeat in range(repeats):
        # cold: new disk cache, empty in-memory cache, new scenario objects
        os.environ["DCM_GYM_CACHE_DIR"] = scratch_dir("env-cold-")
        sources.clear_cache()
        rate, _ = run_steps(gym.make(ONE_STEP_ID), cold_steps, seed=1000 + repeat)
        rates["cold"].append(rate)
        # disk cache only: the disk cache of the warm pool, empty in-memory cache
        os.environ["DCM_GYM_CACHE_DIR"] = warm_dir
        sources.clear_cache()
        rate, _ = run_steps(gym.make(ONE_STEP_ID), cold_steps, seed=2000 + repeat)
        rates["disk"].append(rate)
        # warm: the pool's prepared scenes back in memory
        sources.clear_cache()
        _restore(warm_keys)
        rate, _ = run_steps(warm_env, steps, seed=repeat)
        rates["warm"].append(rate)
    return rates


def _pool_entries(env) -> list:
    source = env.unwrapped.source
    return [sources.prepared(*source.entry(index)) for index in range(source.size)]


def _restore(entries: list) -> None:
    """Put prepared scenes back into the in-memory cache (the warm state, no rebuild)."""
    from dcm_gym.planning import scene

    for entry in entries:
        scene._CACHE[entry.key] = entry


def module_digest_seconds() -> float:
    """Seconds of the disk cache's module digests (once per process), timed anew."""
    from dcm_gym.planning.scene_cache import inputs

    inputs._MEMO.pop("modules", None)
    start = time.perf_counter()
    inputs.module_digests()
    return time.perf_counter() - start


def print_one_step(args) -> None:
    """The one-step table (median of round-robin repeats)."""
    digests = module_digest_seconds()
    rates = one_step_rates(args.steps, args.cold_steps, args.repeats)
    print(
        f"One-step env (`{ONE_STEP_ID}`, 150 scenes, every step a reset), "
        f"median of {args.repeats} round-robin repeats (all runs: "
        + "; ".join(f"{k} {', '.join(f'{r:.0f}' for r in v)}" for k, v in rates.items())
        + ").\n"
    )
    print("| One-step env | steps/s | target |")
    print("|---|---|---|")
    warm, cold = statistics.median(rates["warm"]), statistics.median(rates["cold"])
    disk = statistics.median(rates["disk"])
    print(
        f"| warm (pool prepared, {args.steps} steps) | {warm:.0f} | >= {TARGET_ONE_STEP_WARM:.0f}: "
        f"{'met' if warm >= TARGET_ONE_STEP_WARM else 'not met'} |"
    )
    print(
        f"| cold (empty memory and disk caches, first {args.cold_steps} steps) | {cold:.0f} | "
        f">= {TARGET_ONE_STEP_COLD:.0f}: {'met' if cold >= TARGET_ONE_STEP_COLD else 'not met'} |"
    )
    print(
        f"| disk cache only (empty memory cache, first {args.cold_steps} steps) | {disk:.0f} | - |"
    )
    print(f"\nModule digests of the disk cache key (once per process): {1e3 * digests:.0f} ms.")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--cold-steps", type=int, default=300)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--rows", choices=("all", "one-step"), default="all")
    args = parser.parse_args()
    print(
        f"Machine: {platform.machine()}, {os.cpu_count()} CPUs (shared), Python "
        f"{platform.python_version()}, dcm_gym {dcm_gym.__version__} "
        f"({os.path.dirname(dcm_gym.__file__)}), "
        f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}; load "
        f"{os.getloadavg()[0]:.2f} at the start.\n"
    )
    print_one_step(args)
    if args.rows == "one-step":
        return
    os.environ["DCM_GYM_CACHE_DIR"] = scratch_dir("env-")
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
    print(f"\n{args.steps} steps per row, median of {args.repeats} round-robin repeats.\n")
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
