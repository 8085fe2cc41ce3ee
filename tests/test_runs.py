"""Run folders (dcm_gym.runs): one folder per job, never shared, even within one second."""

from __future__ import annotations

import threading
from pathlib import Path

import pytest

from dcm_gym import runs
from dcm_gym.errors import InvalidArgumentError


@pytest.fixture
def frozen_stamp(monkeypatch):
    """Every call sees the same second, as jobs started together do."""
    monkeypatch.setattr(runs, "_stamp", lambda: "20240101-000000")


def test_default_folder_is_job_and_timestamp_under_root(tmp_path, frozen_stamp):
    path = runs.make_run_dir("demo", root=tmp_path / "runs")
    assert path == tmp_path / "runs" / "demo-20240101-000000"
    assert path.is_dir()


def test_default_root_is_runs_in_the_working_directory(tmp_path, monkeypatch, frozen_stamp):
    monkeypatch.chdir(tmp_path)
    assert runs.make_run_dir("demo") == Path("runs") / "demo-20240101-000000"
    assert (tmp_path / "runs" / "demo-20240101-000000").is_dir()


def test_same_second_gets_suffixes(tmp_path, frozen_stamp):
    names = [runs.make_run_dir("job", root=tmp_path).name for _ in range(3)]
    assert names == ["job-20240101-000000", "job-20240101-000000-1", "job-20240101-000000-2"]


def test_a_folder_created_after_the_check_is_not_shared(tmp_path, monkeypatch, frozen_stamp):
    # The race of an exists()-then-mkdir(exist_ok=True) scheme, made deterministic: the other
    # job creates the folder after this one looked, so a look-first check sees nothing.
    first = runs.make_run_dir("job", root=tmp_path)
    monkeypatch.setattr(Path, "exists", lambda self, *a, **k: False)
    second = runs.make_run_dir("job", root=tmp_path)
    assert second != first
    assert second.name == "job-20240101-000000-1"


def test_concurrent_jobs_never_share_a_folder(tmp_path, frozen_stamp):
    n = 16
    barrier = threading.Barrier(n)
    got: list[Path] = []
    lock = threading.Lock()

    def start():
        barrier.wait()
        path = runs.make_run_dir("job", root=tmp_path)
        with lock:
            got.append(path)

    threads = [threading.Thread(target=start) for _ in range(n)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert len(got) == n
    assert len(set(got)) == n
    assert all(path.is_dir() for path in got)


def test_explicit_out_is_created_and_a_used_one_refused(tmp_path):
    out = tmp_path / "a" / "b"
    assert runs.make_run_dir("job", out) == out
    assert out.is_dir() and (out / runs.RUN_MARKER).is_file()
    (out / "keep.txt").write_text("x")
    runs.finish_run(out)
    with pytest.raises(InvalidArgumentError, match=r"not empty; pass --overwrite"):
        runs.make_run_dir("job", str(out))
    assert (out / "keep.txt").exists()


def test_jobs_alias_is_the_public_function():
    from dcm_gym.jobs import _runs

    assert _runs.make_run_dir is runs.make_run_dir
