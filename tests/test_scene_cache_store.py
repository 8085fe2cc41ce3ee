"""The disk cache on the whole: size bound, eviction order, stale temporary files, info, clear."""

from __future__ import annotations

import os
import time

import pytest
from typer.testing import CliRunner

from dcm_gym import scenarios
from dcm_gym.cli import app
from dcm_gym.errors import InvalidArgumentError
from dcm_gym.planning import scene, scene_cache

SEEDS = scenarios.training_seeds(4, 21)


def _prepare(seed):
    scene.clear_cache()  # as a new process would: only the disk cache remains
    return scene.prepared(f"seed-{seed}", lambda: scenarios.generate(seed))


def _entry_of(seed):
    from dcm_gym import planning

    scenario = scenarios.generate(seed)
    key = scene_cache.content_key(scenario, planning.scenario_feasibility(scenario))
    return scene_cache.cache_location() / f"{key}.npz"


def _age(path, seconds_ago):
    stamp = time.time() - seconds_ago
    os.utime(path, (stamp, stamp))


def test_least_recently_used_entry_is_evicted_first(disk_cache, monkeypatch):
    a, b, c, d = (_entry_of(s) for s in SEEDS)
    for seed in SEEDS:
        _prepare(seed)
    assert sorted(scene_cache.entries()) == sorted([a, b, c, d])
    for path, seconds_ago in ((a, 400), (b, 300), (c, 200), (d, 100)):  # written a, b, c, d
        _age(path, seconds_ago)
    _prepare(SEEDS[0])  # a hit on a: now the most recently used
    assert time.time() - a.stat().st_mtime < 60
    # a bound that holds a, c and d but not b as well
    size = {p: p.stat().st_size for p in (a, b, c, d)}
    bound = size[a] + size[c] + size[d] + size[b] // 2
    monkeypatch.setenv(scene_cache.ENV_MAX_MB, repr(bound / 1e6))
    removed = scene_cache.store.prune(disk_cache)  # what every write runs
    assert removed == [b]
    assert sorted(scene_cache.entries()) == sorted([a, c, d])
    assert scene_cache.entries()[-1] == a  # least recently used first


def test_the_bound_holds_after_every_write(disk_cache, monkeypatch):
    _prepare(SEEDS[0])
    (first,) = scene_cache.entries()
    bound = int(1.5 * first.stat().st_size)
    monkeypatch.setenv(scene_cache.ENV_MAX_MB, repr(bound / 1e6))
    for seed in SEEDS:
        prepared = _prepare(seed)
        total = sum(p.stat().st_size for p in disk_cache.glob("[0-9a-f]*.npz"))
        assert total <= bound
        # evicting never changes what is served
        assert prepared.start_cost == scenarios_cost(seed)


def scenarios_cost(seed):
    from dcm_gym import planning

    scenario = scenarios.generate(seed)
    return planning.cost(planning.initial_waypoints(scenario), scenario)


def test_stale_temporary_files_are_removed_fresh_ones_kept(disk_cache):
    disk_cache.mkdir(parents=True)
    stale, fresh = disk_cache / ".tmp-killed.npz", disk_cache / ".tmp-writing.npz"
    other = disk_cache / "notes.txt"
    for path in (stale, fresh, other):
        path.write_bytes(b"x" * 100)
    _age(stale, scene_cache.store.STALE_TMP_SECONDS + 60)
    _age(other, 10 * scene_cache.store.STALE_TMP_SECONDS)
    _prepare(SEEDS[0])  # a write prunes the folder
    assert not stale.exists()
    assert fresh.exists() and other.exists()  # a write in progress; a file that is not ours


@pytest.mark.parametrize("value", ["abc", "-1", "0", "nan", "inf", "1e400"])
def test_bad_size_bound_names_the_variable(disk_cache, monkeypatch, value):
    monkeypatch.setenv(scene_cache.ENV_MAX_MB, value)
    with pytest.raises(InvalidArgumentError, match=scene_cache.ENV_MAX_MB):
        scene_cache.max_bytes()
    with pytest.raises(InvalidArgumentError, match=scene_cache.ENV_MAX_MB):
        _prepare(SEEDS[0])
    assert not list(disk_cache.glob("[0-9a-f]*.npz"))


def test_default_bound_is_500_megabytes(monkeypatch):
    monkeypatch.delenv(scene_cache.ENV_MAX_MB, raising=False)
    assert scene_cache.max_bytes() == 500 * 10**6
    monkeypatch.setenv(scene_cache.ENV_MAX_MB, "0.25")
    assert scene_cache.max_bytes() == 250_000


def test_cli_info_and_clear(disk_cache, tmp_path):
    runner = CliRunner()
    for seed in SEEDS[:2]:
        _prepare(seed)
    (disk_cache / ".tmp-writing.npz").write_bytes(b"x")
    keep = [tmp_path / "mine.txt", disk_cache / "notes.txt"]
    for path in keep:
        path.write_text("not a cache entry")
    files = sorted(disk_cache.glob("[0-9a-f]*.npz"))
    assert len(files) == 2
    size = sum(p.stat().st_size for p in files)
    done = runner.invoke(app, ["cache", "info"])
    assert done.exit_code == 0, done.output
    assert f"location: {disk_cache}" in done.output
    assert "disk cache: on" in done.output
    assert "entries: 2\n" in done.output
    assert f"({size} bytes)" in done.output
    assert "bound: 500.0 MB (500000000 bytes" in done.output
    assert "temporary files: 1" in done.output
    done = runner.invoke(app, ["cache", "clear"])
    assert done.exit_code == 0, done.output
    assert f"removed 3 files ({size / 1e6:.1f} MB)" in done.output
    assert not list(disk_cache.glob("[0-9a-f]*.npz")) and not list(disk_cache.glob(".tmp-*"))
    assert all(path.exists() for path in keep)
    done = runner.invoke(app, ["cache", "info"])
    assert "entries: 0\n" in done.output


def test_cli_info_when_off_and_with_a_bad_bound(disk_cache, monkeypatch):
    runner = CliRunner()
    monkeypatch.setenv(scene_cache.ENV_SWITCH, "0")
    done = runner.invoke(app, ["cache", "info"])
    assert done.exit_code == 0 and "disk cache: off" in done.output
    monkeypatch.setenv(scene_cache.ENV_MAX_MB, "lots")
    done = runner.invoke(app, ["cache", "info"])
    assert done.exit_code == 2
    assert scene_cache.ENV_MAX_MB in done.output and "Traceback" not in done.output
