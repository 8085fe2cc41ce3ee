"""The prepared-scene caches: in memory for the whole pool, on disk per user (issue 11)."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest

from dcm_gym import planning, scenarios
from dcm_gym.envs import sources
from dcm_gym.planning import scene, scene_cache


@pytest.fixture
def disk(tmp_path, monkeypatch):
    """The disk cache on, in tmp_path; the memory cache empty before and after."""
    monkeypatch.setenv(scene_cache.ENV_DIR, str(tmp_path))
    monkeypatch.setenv(scene_cache.ENV_SWITCH, "1")
    scene.clear_cache()
    yield tmp_path / "scenes"
    scene.clear_cache()


def _files(folder):
    return sorted(folder.glob("*.npz")) if folder.exists() else []


def _forbid_building(monkeypatch):
    """Make any rest-VRP solve or double description fail: a hit must not need them."""
    import dcm_gym.contacts.polytope as polytope
    import dcm_gym.planning.rest as rest

    def boom(*args, **kwargs):
        raise AssertionError("rebuilt although the scene was on disk")

    monkeypatch.setattr(rest, "solve_rest_vrps", boom)
    monkeypatch.setattr(polytope, "cone_halfspaces", boom)


def _random_V(scenario, rng, scale=0.05):
    return planning.initial_waypoints(scenario) + rng.normal(0.0, scale, (scenario.n_waypoints, 3))


def test_disk_hit_equals_cold_build(disk, monkeypatch):
    seed = scenarios.training_seeds(1, 7)[0]
    cold = scene.prepared("k", lambda: scenarios.generate(seed))
    assert len(_files(disk)) == 1
    rng = np.random.default_rng(0)
    Vs = [_random_V(cold.scenario, rng) for _ in range(6)]
    cold_costs = [cold.cost_model.evaluate(V) for V in Vs]
    # a new process would see only the file: fresh scenario object, empty memory cache
    scene.clear_cache()
    _forbid_building(monkeypatch)
    warm = scene.prepared("k", lambda: scenarios.generate(seed))
    assert warm.scenario is not cold.scenario
    np.testing.assert_array_equal(warm.rest, cold.rest)
    assert warm.start_cost == cold.start_cost
    np.testing.assert_array_equal(warm.start_fractions, cold.start_fractions)
    np.testing.assert_array_equal(warm.start_n_points, cold.start_n_points)
    # the loaded polytopes give the same g as the built ones, and g at the rest VRPs matches
    # a fresh evaluation
    assert warm.cost_model.evaluate(warm.rest).cost == cold.start_cost
    for V, expected in zip(Vs, cold_costs, strict=True):
        got = warm.cost_model.evaluate(V)
        assert got.cost == expected.cost
        np.testing.assert_array_equal(got.feasible_fractions, expected.feasible_fractions)


def test_changed_scene_misses_and_unchanged_content_hits(disk):
    base = scenarios.load("toro_hemisphere")
    data = scenarios.scenario_to_dict(base)
    scene.prepared("a", lambda: scenarios.scenario_from_dict(copy.deepcopy(data)))
    assert len(_files(disk)) == 1
    # another name and description: the same physics, the same file
    renamed = copy.deepcopy(data)
    renamed["name"], renamed["description"] = "other", "same scene, other words"
    scene.prepared("b", lambda: scenarios.scenario_from_dict(renamed))
    assert len(_files(disk)) == 1
    # a different friction on one contact: another key, another file, other results
    changed = copy.deepcopy(data)
    changed["contacts"]["c3"]["friction"] = 0.3
    entry = scene.prepared("c", lambda: scenarios.scenario_from_dict(changed))
    assert len(_files(disk)) == 2
    fresh = planning.CostModel(scenarios.scenario_from_dict(changed))
    assert entry.start_cost == fresh.cost(planning.initial_waypoints(fresh.scenario))
    # a moved waypoint map entry or another duration bound: other keys
    feasibility = planning.scenario_feasibility(base)
    keys = {scene_cache.content_key(base, feasibility)}
    for field, value in (("t_max", 9.0), ("waypoint_stances", [0, 1, 1, 1, 2, 3, 3])):
        other = copy.deepcopy(data)
        other[field] = value
        scenario = scenarios.scenario_from_dict(other)
        keys.add(scene_cache.content_key(scenario, planning.scenario_feasibility(scenario)))
    assert len(keys) == 3


def test_package_version_is_part_of_the_key(disk, monkeypatch):
    scenario = scenarios.load("toro_hemisphere")
    feasibility = planning.scenario_feasibility(scenario)
    key = scene_cache.content_key(scenario, feasibility)
    monkeypatch.setattr(scene_cache, "_version", lambda: "999.0")
    assert scene_cache.content_key(scenario, feasibility) != key


def test_edited_algorithm_code_changes_the_key(disk, monkeypatch, tmp_path):
    # a copy of rest.py with one weight changed stands for an edited checkout
    import importlib.util

    scenario = scenarios.load("toro_hemisphere")
    feasibility = planning.scenario_feasibility(scenario)
    key = scene_cache.content_key(scenario, feasibility)
    source = Path(importlib.util.find_spec("dcm_gym.planning.rest").origin).read_text()
    edited = tmp_path / "rest.py"
    edited.write_text(source.replace("normal: float = ", "normal: float = 2 * "))
    real_find_spec = importlib.util.find_spec

    def find_spec(name, *args):
        spec = real_find_spec(name, *args)
        if name == "dcm_gym.planning.rest":
            spec = importlib.util.spec_from_file_location(name, edited)
        return spec

    monkeypatch.setattr(importlib.util, "find_spec", find_spec)
    monkeypatch.setattr(scene_cache, "_CODE_DIGEST", [])
    assert scene_cache.content_key(scenario, feasibility) != key


@pytest.mark.parametrize("damage", ["garbage", "truncated", "wrong_shape", "empty"])
def test_corrupt_file_is_ignored_and_rebuilt(disk, damage):
    seed = scenarios.training_seeds(1, 3)[0]
    cold = scene.prepared("k", lambda: scenarios.generate(seed))
    (path,) = _files(disk)
    raw = path.read_bytes()
    if damage == "garbage":
        path.write_bytes(b"not an npz file at all" * 10)
    elif damage == "truncated":
        path.write_bytes(raw[: len(raw) // 2])
    elif damage == "empty":
        path.write_bytes(b"")
    else:
        with np.load(path) as data:
            arrays = {name: np.array(data[name]) for name in data.files}
        arrays["vrps"] = arrays["vrps"][:-1]
        with open(path, "wb") as handle:
            np.savez(handle, **arrays)
    scene.clear_cache()
    again = scene.prepared("k", lambda: scenarios.generate(seed))
    np.testing.assert_allclose(again.rest, cold.rest, atol=1e-12)
    assert again.start_cost == cold.start_cost
    # the rebuild rewrote a valid file
    with np.load(path, allow_pickle=False) as data:
        assert data["vrps"].shape == (cold.scenario.n_stances, 3)


def test_disabled_disk_cache_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv(scene_cache.ENV_DIR, str(tmp_path))
    monkeypatch.setenv(scene_cache.ENV_SWITCH, "0")
    scene.clear_cache()
    assert scene_cache.cache_dir() is None
    scene.prepared("k", lambda: scenarios.load("toro_hemisphere"))
    assert not list(tmp_path.rglob("*.npz"))
    scene.clear_cache()


def test_unwritable_folder_is_not_an_error(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("a file where the folder should be")
    monkeypatch.setenv(scene_cache.ENV_DIR, str(blocker))
    monkeypatch.setenv(scene_cache.ENV_SWITCH, "1")
    scene.clear_cache()
    entry = scene.prepared("k", lambda: scenarios.load("toro_hemisphere"))
    assert entry.rest.shape == (7, 3)
    scene.clear_cache()


def test_memory_cache_holds_the_default_pool():
    # the default env pool has 1000 generated scenes; all of them stay in memory
    source = sources.make_source("training")
    assert source.pool_size <= scene._CACHE_SIZE


def test_stored_file_holds_only_arrays(disk):
    scene.prepared("k", lambda: scenarios.load("toro_hemisphere"))
    (path,) = _files(disk)
    with np.load(path, allow_pickle=False) as data:  # raises on any object array
        for name in data.files:
            assert data[name].dtype != object
