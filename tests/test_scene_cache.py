"""The prepared-scene caches: in memory for the whole pool, on disk per user (issues 11, 21, 22).

A hit must install the stored arrays (no rest-VRP solve, no polytope built), serve exactly
what a fresh build gives, and anything wrong in a file must be rebuilt with a warning.
"""

from __future__ import annotations

import copy
import io
import os
import re
import threading
import warnings
import zipfile

import numpy as np
import pytest

from dcm_gym import planning, scenarios
from dcm_gym.envs import sources
from dcm_gym.planning import scene, scene_cache
from dcm_gym.planning.scene_cache import entry, inputs
from tests._scenes import count_builds

SEED = scenarios.training_seeds(1, 7)[0]


def _files(folder):
    return sorted(folder.glob("*.npz")) if folder.exists() else []


def _forbid_building(monkeypatch):
    """Make every rest-VRP solve and polytope construction fail: a hit must need none."""
    import dcm_gym.contacts.polytope as polytope
    import dcm_gym.planning.rest as rest

    def boom(*args, **kwargs):
        raise AssertionError("rebuilt although the scene was on disk")

    monkeypatch.setattr(rest, "solve_rest_vrps", boom)
    monkeypatch.setattr(polytope.WrenchPolytope, "__init__", boom)
    monkeypatch.setattr(polytope, "_pointed_stance_rows", boom)
    monkeypatch.setattr(polytope, "cone_halfspaces", boom)


def _random_V(scenario, rng, scale=0.05):
    return planning.initial_waypoints(scenario) + rng.normal(0.0, scale, (scenario.n_waypoints, 3))


def test_disk_hit_installs_the_stored_arrays_and_equals_a_fresh_build(disk_cache, monkeypatch):
    counts, undo = count_builds()
    try:
        cold = scene.prepared("k", lambda: scenarios.generate(SEED))
    finally:
        undo()
    n_stances = cold.scenario.n_stances
    # the counters see the fresh build: one solve, one polytope per stance
    assert counts == {"rest": 1, "polytope": n_stances}
    assert len(_files(disk_cache)) == 1
    cold_feasibility = planning.scenario_feasibility(cold.scenario)
    cold_rows = [cold_feasibility.cached_polytope(s) for s in cold.scenario.stances]
    assert all(p is not None for p in cold_rows)
    rng = np.random.default_rng(0)
    Vs = [_random_V(cold.scenario, rng) for _ in range(6)]
    cold_costs = [cold.cost_model.evaluate(V) for V in Vs]
    # a new process would see only the file: fresh scenario object, empty memory cache
    scene.clear_cache()
    _forbid_building(monkeypatch)
    warm = scene.prepared("k", lambda: scenarios.generate(SEED))
    assert warm.scenario is not cold.scenario
    # the stored polytopes are installed in the new scenario's feasibility check
    feasibility = planning.scenario_feasibility(warm.scenario)
    for stance, built in zip(warm.scenario.stances, cold_rows, strict=True):
        installed = feasibility.cached_polytope(stance)
        assert installed is not None and installed is not built
        for name in ("reference", "A", "b", "E", "e"):
            np.testing.assert_array_equal(getattr(installed, name), getattr(built, name))
    np.testing.assert_array_equal(warm.rest, cold.rest)
    assert warm.start_cost == cold.start_cost
    np.testing.assert_array_equal(warm.start_fractions, cold.start_fractions)
    np.testing.assert_array_equal(warm.start_n_points, cold.start_n_points)
    # g at the rest VRPs and at random waypoints: the same as the fresh build
    assert warm.cost_model.evaluate(warm.rest).cost == cold.start_cost
    for V, expected in zip(Vs, cold_costs, strict=True):
        got = warm.cost_model.evaluate(V)
        assert got.cost == expected.cost
        np.testing.assert_array_equal(got.feasible_fractions, expected.feasible_fractions)


def test_changed_scene_misses_and_unchanged_content_hits(disk_cache):
    base = scenarios.load("toro_hemisphere")
    data = scenarios.scenario_to_dict(base)
    scene.prepared("a", lambda: scenarios.scenario_from_dict(copy.deepcopy(data)))
    assert len(_files(disk_cache)) == 1
    # another name and description: the same physics, the same file
    renamed = copy.deepcopy(data)
    renamed["name"], renamed["description"] = "other", "same scene, other words"
    scene.prepared("b", lambda: scenarios.scenario_from_dict(renamed))
    assert len(_files(disk_cache)) == 1
    # a different friction on one contact: another key, another file, other results
    changed = copy.deepcopy(data)
    changed["contacts"]["c3"]["friction"] = 0.3
    entry_c = scene.prepared("c", lambda: scenarios.scenario_from_dict(changed))
    assert len(_files(disk_cache)) == 2
    fresh = planning.CostModel(scenarios.scenario_from_dict(changed))
    assert entry_c.start_cost == fresh.cost(planning.initial_waypoints(fresh.scenario))
    # a moved waypoint map entry or another duration bound: other keys
    feasibility = planning.scenario_feasibility(base)
    keys = {scene_cache.content_key(base, feasibility)}
    for field, value in (("t_max", 9.0), ("waypoint_stances", [0, 1, 1, 1, 2, 3, 3])):
        other = copy.deepcopy(data)
        other[field] = value
        scenario = scenarios.scenario_from_dict(other)
        keys.add(scene_cache.content_key(scenario, planning.scenario_feasibility(scenario)))
    assert len(keys) == 3


@pytest.mark.parametrize("library", ["numpy", "scipy", "piqp", "dcm_gym"])
def test_library_versions_are_part_of_the_key(monkeypatch, library):
    scenario = scenarios.load("toro_hemisphere")
    feasibility = planning.scenario_feasibility(scenario)
    key = scene_cache.content_key(scenario, feasibility)
    versions = inputs.library_versions()
    assert library in versions and versions[library] not in ("", "absent")
    versions[library] = versions[library] + ".post999"
    monkeypatch.setitem(inputs._MEMO, "libraries", versions)
    assert scene_cache.content_key(scenario, feasibility) != key


# ---------------------------------------------------------------------------- damaged files
def _read(path):
    with np.load(path, allow_pickle=False) as data:
        return {name: np.array(data[name]) for name in data.files}


def _write(path, arrays, sign=True, compressed=False):
    """Write arrays as an entry; ``sign`` recomputes the checksum (only the edit is wrong)."""
    if sign:
        arrays = {**arrays, "checksum": np.asarray(entry.checksum(arrays))}
    with open(path, "wb") as handle:
        (np.savez_compressed if compressed else np.savez)(handle, **arrays)


def _edit(name, value):
    def damage(path, raw):
        arrays = _read(path)
        arrays[name] = value(arrays[name])
        _write(path, arrays)

    return damage


def _consistent_fractions(path, raw):
    # a fraction of 1.5 with start_cost updated to sum(1 - fractions): only the range is wrong
    arrays = _read(path)
    arrays["start_fractions"][0] = 1.5
    arrays["start_cost"] = np.asarray(float(np.sum(1.0 - arrays["start_fractions"])))
    _write(path, arrays)


def _unsigned_edit(path, raw):
    # a plausible value changed without updating the checksum
    arrays = _read(path)
    arrays["A_0"][0, 0] += 1e-3
    _write(path, arrays, sign=False)


def _compression_99(path, raw):
    # a member header naming compression method 99 (zipfile: NotImplementedError)
    data = bytearray(raw)
    for signature, offset in ((b"PK\x03\x04", 8), (b"PK\x01\x02", 10)):
        for match in re.finditer(re.escape(signature), bytes(data)):
            data[match.start() + offset : match.start() + offset + 2] = (99).to_bytes(2, "little")
    path.write_bytes(bytes(data))


def _deflated(path, raw):
    _write(path, _read(path), compressed=True)


def _huge_header(path, raw):
    # vrps claims 10^9 rows but holds 3 numbers
    arrays = _read(path)
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": (10**9, 3)}
    )
    with zipfile.ZipFile(path, "w") as archive:
        for name, array in arrays.items():
            member = io.BytesIO()
            np.lib.format.write_array(member, array)
            data = header.getvalue() + np.zeros(3).tobytes() if name == "vrps" else None
            archive.writestr(f"{name}.npy", data if data is not None else member.getvalue())


def _other_scene(path, raw):
    # the entry of another scene with the same shapes, stored under this scene's name
    other = copy.deepcopy(scenarios.scenario_to_dict(scenarios.generate(SEED)))
    for contact in other["contacts"].values():
        contact["position"][0] += 0.05
    scene.clear_cache()
    moved = scenarios.scenario_from_dict(other)
    scene.prepared("moved", lambda: moved)
    (written,) = [p for p in _files(path.parent) if p != path]
    written.replace(path)


DAMAGES = {
    "garbage": lambda path, raw: path.write_bytes(b"not an npz file at all" * 10),
    "truncated": lambda path, raw: path.write_bytes(raw[: len(raw) // 2]),
    "empty": lambda path, raw: path.write_bytes(b""),
    "wrong_shape": _edit("vrps", lambda a: a[:-1]),
    "wrong_dtype": _edit("vrps", lambda a: a.astype(np.float32)),
    "nan_vrps": _edit(
        "vrps", lambda a: np.where(np.arange(a.size).reshape(a.shape) == 1, np.nan, a)
    ),
    "nan_start_cost": _edit("start_cost", lambda a: np.asarray(np.nan)),
    "start_cost_off": _edit("start_cost", lambda a: a + 0.5),
    "nan_fraction": _edit("start_fractions", lambda a: np.where(np.arange(a.size) == 0, np.nan, a)),
    "fraction_above_one": _consistent_fractions,
    "no_hull_points": _edit("start_n_points", lambda a: np.zeros_like(a)),
    "nan_polytope": _edit("b_0", lambda a: np.full_like(a, np.nan)),
    "missing_polytope": lambda path, raw: _write(
        path, {k: v for k, v in _read(path).items() if k != "A_0"}
    ),
    "checksum": _unsigned_edit,
    "compression_99": _compression_99,
    "deflated": _deflated,
    "huge_header": _huge_header,
    "other_scene": _other_scene,
}


@pytest.mark.parametrize("damage", sorted(DAMAGES))
def test_damaged_file_is_rebuilt_replaced_and_named_in_a_warning(disk_cache, damage):
    cold = scene.prepared("k", lambda: scenarios.generate(SEED))
    (path,) = _files(disk_cache)
    DAMAGES[damage](path, path.read_bytes())
    scene.clear_cache()
    with pytest.warns(RuntimeWarning, match=re.escape(path.name)):
        again = scene.prepared("k", lambda: scenarios.generate(SEED))
    # what is served is a fresh build, not the file's content
    np.testing.assert_allclose(again.rest, cold.rest, atol=1e-12)
    assert again.start_cost == cold.start_cost
    np.testing.assert_array_equal(again.start_fractions, cold.start_fractions)
    assert again.cost_model.evaluate(again.rest).cost == cold.start_cost  # with its polytopes
    # the bad file was replaced by a good one, served without a warning next time
    stored = _read(path)
    np.testing.assert_allclose(stored["vrps"], planning.rest_vrps(cold.scenario), atol=1e-12)
    assert float(stored["start_cost"]) == cold.start_cost
    scene.clear_cache()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        served = scene.prepared("k", lambda: scenarios.generate(SEED))
    assert served.start_cost == cold.start_cost


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="named pipes are POSIX")
def test_a_named_pipe_in_place_of_an_entry_is_not_opened(disk_cache):
    scene.prepared("k", lambda: scenarios.generate(SEED))
    (path,) = _files(disk_cache)
    path.unlink()
    os.mkfifo(path)  # opening it to read would block until someone writes
    done, blocked = threading.Event(), []

    def unblock():  # if the reader still waits after 10 s, let it go and say so
        if not done.wait(10.0):
            blocked.append(True)
            with open(path, "wb"):
                pass

    watchdog = threading.Thread(target=unblock, daemon=True)
    watchdog.start()
    scene.clear_cache()
    with pytest.warns(RuntimeWarning, match=re.escape(path.name)):
        scene.prepared("k", lambda: scenarios.generate(SEED))
    done.set()
    watchdog.join()
    assert not blocked
    assert path.is_file()  # replaced by a regular entry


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
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no file to read is a miss, not damage
        prepared = scene.prepared("k", lambda: scenarios.load("toro_hemisphere"))
    assert prepared.rest.shape == (7, 3)
    scene.clear_cache()


def test_memory_cache_holds_the_default_pool():
    # the default env pool has 1000 generated scenes; all of them stay in memory
    source = sources.make_source("training")
    assert source.pool_size <= scene._CACHE_SIZE


def test_stored_file_holds_only_plain_arrays(disk_cache):
    scene.prepared("k", lambda: scenarios.load("toro_hemisphere"))
    (path,) = _files(disk_cache)
    with zipfile.ZipFile(path) as archive:
        assert {info.compress_type for info in archive.infolist()} == {zipfile.ZIP_STORED}
    with np.load(path, allow_pickle=False) as data:  # raises on any object array
        for name in data.files:
            assert data[name].dtype != object
