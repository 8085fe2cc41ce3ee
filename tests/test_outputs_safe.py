"""Outputs are written safely: atomically, never over an earlier run by accident, marked complete.

* every file of a run folder reaches its name through ``os.replace`` of a temporary file in
  the same folder (checked by spying on ``os.replace`` during real evaluate and baseline
  runs), and a writer that dies half-way leaves the earlier file as it was;
* ``--out`` refuses an existing file or a non-empty folder unless ``--overwrite`` is given,
  and ``--overwrite`` empties only dcm-gym run folders;
* ``demonstrations --out`` writes exactly the path it reports, and refuses a folder;
* the ``COMPLETE`` marker is written last and lists every file with its SHA-256 (checked
  against hashlib here), so an unfinished or altered run does not pass for a complete one.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from dcm_gym import runs, scenarios
from dcm_gym.cli import app

runner = CliRunner()
FLAT = str(scenarios.data_dir() / "flat_walk.yaml")
EVALUATE = ["evaluate", "--no-toro", "--n-scenarios", "0", "--scenario", FLAT, "--no-progress"]
EVALUATE += ["--method", "rest", "--method", "nelder_mead", "--nm-iterations", "3"]
DEMONSTRATIONS = ["demonstrations", "--count", "1", "--max-evaluations", "10", "--workers", "1"]
DEMONSTRATIONS += ["--no-progress"]


def _files(folder: Path) -> set[str]:
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file()}


@pytest.fixture
def replaced(monkeypatch) -> list[Path]:
    """Every destination ``os.replace`` moves a file onto during the test."""
    destinations: list[Path] = []
    real = os.replace

    def spy(source, destination, *args, **kwargs):
        real(source, destination, *args, **kwargs)
        destinations.append(Path(destination).resolve())

    monkeypatch.setattr(os, "replace", spy)
    return destinations


def test_every_result_file_is_renamed_into_place_and_listed_complete(tmp_path, replaced):
    from dcm_gym.jobs.baseline import run_baseline
    from dcm_gym.training.evaluate import run_comparison

    evaluated = tmp_path / "evaluate"
    run_comparison(
        evaluated,
        n_scenarios=0,
        include_toro=False,
        scenario_paths=[FLAT],
        methods=("rest", "nelder_mead"),
        nm_iterations=3,
        progress=False,
        figures=True,
    )
    based = tmp_path / "baseline"
    run_baseline("flat_walk", based, max_iterations=2, plots=True)
    for folder, expected in (
        (evaluated, {"results.json", "results.csv", "table.md", "summary.json", "g_bar.png"}),
        (based, {"report.md", "report.json", "fig9_initial.png", "cost_history.png"}),
    ):
        files = _files(folder)
        assert expected <= files
        written = files - {runs.RUN_MARKER}
        direct = sorted(f for f in written if (folder / f).resolve() not in replaced)
        assert not direct, f"written in place, not renamed: {direct}"
        assert replaced.index((folder / runs.COMPLETE_MARKER).resolve()) == max(
            replaced.index((folder / f).resolve()) for f in written
        ), "COMPLETE is not the last file written"
        listing = json.loads((folder / runs.COMPLETE_MARKER).read_text())["files"]
        assert set(listing) == written - {runs.COMPLETE_MARKER}
        for name, entry in listing.items():
            data = (folder / name).read_bytes()
            assert entry == {"bytes": len(data), "sha256": hashlib.sha256(data).hexdigest()}
        assert runs.is_complete(folder)
        assert not [f for f in os.listdir(folder) if ".tmp" in f]
    # an altered, a missing or an unfinished run does not pass for a complete one
    (based / "report.json").write_text("{}")
    assert not runs.is_complete(based)
    (evaluated / "table.md").unlink()
    assert not runs.is_complete(evaluated)
    unfinished = runs.make_run_dir("job", tmp_path / "unfinished")
    (unfinished / "results.json").write_text("[]")
    assert not runs.is_complete(unfinished)


def test_a_writer_that_dies_half_way_leaves_the_earlier_file(tmp_path, monkeypatch):
    from dcm_gym.training import imitation

    out = tmp_path / "demos.npz"
    earlier = {key: np.arange(3) for key in ("observations", "actions", "margins")}
    imitation._save(earlier, out)
    before = out.read_bytes()

    def dies(file, **arrays):
        Path(file).write_bytes(b"PK\x03\x04 half an archive")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np, "savez_compressed", dies)
    with pytest.raises(OSError, match="No space left"):
        imitation._save({"observations": np.zeros(5)}, out)
    assert out.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["demos.npz"]  # the temporary file is gone too


def test_temporaries_of_killed_writers_are_removed_on_the_next_write(tmp_path):
    from dcm_gym import _atomic

    done = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        text=True,
        capture_output=True,
        check=True,
    )
    dead = int(done.stdout)  # a process that has ended: its temporaries are stale
    stale = tmp_path / f".results.{dead}-0123abcd.tmp.json"
    live = tmp_path / f".results.{os.getpid()}-4567cdef.tmp.json"  # a writer still running
    other = tmp_path / f".table.{dead}-89abcdef.tmp.md"  # another file's: left to its writer
    for path in (stale, live, other):
        path.write_text("partial")
    _atomic.write_text(tmp_path / "results.json", "[]")
    assert sorted(os.listdir(tmp_path)) == sorted(["results.json", live.name, other.name])


def test_out_refuses_a_used_folder_unless_overwrite_and_only_empties_run_folders(tmp_path):
    out = tmp_path / "run"
    first = runner.invoke(app, [*EVALUATE, "--out", str(out)])
    assert first.exit_code == 0, first.output
    assert runs.is_complete(out)
    marker = (out / runs.COMPLETE_MARKER).read_bytes()

    again = runner.invoke(app, [*EVALUATE, "--out", str(out)])
    assert again.exit_code == 2
    assert again.stderr.splitlines() == [
        f"error: out: {out} is not empty; pass --overwrite (overwrite=True) to replace the run "
        "in it, or choose a new folder"
    ]
    assert (out / runs.COMPLETE_MARKER).read_bytes() == marker  # untouched

    (out / "stale_from_an_earlier_run.json").write_text("{}")
    replaced = runner.invoke(app, [*EVALUATE, "--out", str(out), "--overwrite"])
    assert replaced.exit_code == 0, replaced.output
    assert not (out / "stale_from_an_earlier_run.json").exists()
    assert runs.is_complete(out)
    assert json.loads((out / "results.json").read_text())[0]["scenario"] == "flat_walk"

    mine = tmp_path / "my_folder"
    mine.mkdir()
    (mine / "thesis.tex").write_text("keep me")
    refused = runner.invoke(app, [*EVALUATE, "--out", str(mine), "--overwrite"])
    assert refused.exit_code == 2
    assert "not a dcm-gym run folder" in refused.stderr
    assert _files(mine) == {"thesis.tex"}

    a_file = tmp_path / "results.txt"
    a_file.write_text("keep me")
    refused = runner.invoke(app, [*EVALUATE, "--out", str(a_file), "--overwrite"])
    assert refused.exit_code == 2 and "is a file" in refused.stderr
    assert a_file.read_text() == "keep me"


def test_demonstrations_write_the_reported_path_and_refuse_folders(tmp_path):
    from dcm_gym.training.imitation import load_demonstrations

    named = tmp_path / "demos"  # no suffix: numpy would write demos.npz behind our back
    result = runner.invoke(app, [*DEMONSTRATIONS, "--out", str(named)])
    assert result.exit_code == 0, result.output
    written = tmp_path / "demos.npz"
    assert result.stdout.strip().endswith(f"in {written}")
    assert sorted(os.listdir(tmp_path)) == ["demos.npz"]
    first = load_demonstrations(written)
    assert first["seeds"].tolist() == [0]

    again = runner.invoke(app, [*DEMONSTRATIONS, "--out", str(written)])
    assert again.exit_code == 2
    assert again.stderr.splitlines() == [
        f"error: out: {written} exists; pass --overwrite (overwrite=True) to replace it"
    ]
    replaced = runner.invoke(app, [*DEMONSTRATIONS, "--out", str(named), "--overwrite"])
    assert replaced.exit_code == 0, replaced.output
    second = load_demonstrations(written)
    assert {k: v.tolist() for k, v in second.items()} == {k: v.tolist() for k, v in first.items()}

    folder = tmp_path / "a_folder"
    folder.mkdir()
    refused = runner.invoke(app, [*DEMONSTRATIONS, "--out", str(folder)])
    assert refused.exit_code == 2 and "is a folder" in refused.stderr
    assert not folder.with_name("a_folder.npz").exists() and not any(folder.iterdir())


def test_nested_jobs_share_the_open_folder_and_only_the_outer_one_completes_it(tmp_path):
    outer = runs.make_run_dir("demo", tmp_path / "demo")
    assert runs.make_run_dir("baseline", outer) == outer  # a step writing into it
    (outer / "report.json").write_text("{}")
    assert runs.finish_run(outer) is None  # the step is done, the demo is not
    assert not (outer / runs.COMPLETE_MARKER).exists()
    (outer / "summary.json").write_text("{}")
    assert runs.finish_run(outer) == outer / runs.COMPLETE_MARKER
    assert runs.is_complete(outer)
    assert set(json.loads((outer / "COMPLETE").read_text())["files"]) == {
        "report.json",
        "summary.json",
    }
