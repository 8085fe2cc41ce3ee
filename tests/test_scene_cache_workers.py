"""The disk scene cache on, as users have it: an env, a process pool and Ray (issue 22).

The rest of the suite runs with ``DCM_GYM_DISK_CACHE=0`` (tests/conftest.py); here the cache
is on in a temporary folder, the workers inherit it, a second run of fresh workers builds
nothing, and everything served equals a build with the cache off.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from dcm_gym import scenarios
from dcm_gym.envs import VrpPlacementEnv
from dcm_gym.parallel import map_ordered
from dcm_gym.planning import scene, scene_cache
from tests._scenes import count_builds

SEEDS = scenarios.training_seeds(3, 31)


def _prepare_in_worker(seed):
    """Prepare one generated scene in a worker; what was served and what had to be built."""
    scene.clear_cache()  # a worker that ran before (Ray reuses them) keeps nothing in memory
    counts, undo = count_builds()
    try:
        prepared = scene.prepared(f"worker-{seed}", lambda: scenarios.generate(seed))
    finally:
        undo()
    return {
        "folder": str(scene_cache.cache_dir()),
        "pid": os.getpid(),
        "builds": counts,
        "rest": np.array(prepared.rest),
        "start_cost": prepared.start_cost,
        "start_fractions": np.array(prepared.start_fractions),
    }


def _fresh_builds(monkeypatch):
    """The independent reference: each scene built in this process with the cache off."""
    with monkeypatch.context() as m:
        m.setenv(scene_cache.ENV_SWITCH, "0")
        scene.clear_cache()
        reference = [_prepare_in_worker(seed) for seed in SEEDS]
        scene.clear_cache()
    assert all(r["builds"]["rest"] == 1 for r in reference)  # really built
    return reference


def _assert_served_like(results, reference):
    for got, expected in zip(results, reference, strict=True):
        np.testing.assert_array_equal(got["rest"], expected["rest"])
        assert got["start_cost"] == expected["start_cost"]
        np.testing.assert_array_equal(got["start_fractions"], expected["start_fractions"])


def _run_twice(disk_cache, monkeypatch, **parallel):
    reference = _fresh_builds(monkeypatch)
    cold = list(map_ordered(_prepare_in_worker, SEEDS, **parallel))
    assert {r["folder"] for r in cold} == {str(disk_cache)}  # the workers inherited the cache
    assert all(r["pid"] != os.getpid() for r in cold)
    assert all(r["builds"]["rest"] == 1 and r["builds"]["polytope"] > 0 for r in cold)
    assert len(list(disk_cache.glob("[0-9a-f]*.npz"))) == len(SEEDS)
    _assert_served_like(cold, reference)
    # new workers: every scene comes from disk, nothing is built
    warm = list(map_ordered(_prepare_in_worker, SEEDS, **parallel))
    assert all(r["builds"] == {"rest": 0, "polytope": 0} for r in warm), [r["builds"] for r in warm]
    _assert_served_like(warm, reference)


def test_process_pool_with_the_disk_cache_on(disk_cache, monkeypatch):
    _run_twice(disk_cache, monkeypatch, workers=2)


@pytest.mark.slow
def test_local_ray_with_the_disk_cache_on(disk_cache, monkeypatch):
    ray = pytest.importorskip("ray")
    import sys

    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    if ray.is_initialized():
        ray.shutdown()  # Ray's workers take the environment of the driver when it starts
    try:
        _run_twice(disk_cache, monkeypatch, workers=2, ray_address="local")
    finally:
        ray.shutdown()
        ray.cloudpickle.unregister_pickle_by_value(sys.modules[__name__])


def _episodes(resets=4):
    """Seeded resets and one fixed step of an env over a small generated pool."""
    env = VrpPlacementEnv(scenario="training", n_scenarios=3)
    out = []
    for k in range(resets):
        observation, info = env.reset(seed=k)
        action = np.full(env.action_space.shape, 0.5, dtype=env.action_space.dtype)
        after, reward, *_ = env.step(action)
        out.append((info["scenario"], info["g_start"], observation, after, reward))
    env.close()
    return out


def _assert_same_episodes(got, expected):
    for a, b in zip(got, expected, strict=True):
        assert a[0] == b[0] and a[1] == b[1] and a[4] == b[4]
        np.testing.assert_array_equal(a[2], b[2])
        np.testing.assert_array_equal(a[3], b[3])


def test_env_with_the_disk_cache_on(disk_cache, monkeypatch):
    with monkeypatch.context() as m:
        m.setenv(scene_cache.ENV_SWITCH, "0")
        scene.clear_cache()
        reference = _episodes()
    scene.clear_cache()
    cold = _episodes()
    _assert_same_episodes(cold, reference)
    stored = list(disk_cache.glob("[0-9a-f]*.npz"))
    assert 1 <= len(stored) <= 3
    # a new process would find only the files: nothing is built, the episodes are the same
    scene.clear_cache()
    counts, undo = count_builds()
    try:
        warm = _episodes()
    finally:
        undo()
    assert counts == {"rest": 0, "polytope": 0}
    _assert_same_episodes(warm, reference)
