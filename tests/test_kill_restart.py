"""A run killed with SIGKILL at a random moment leaves nothing that passes for a complete result,
and restarting it into the same ``--out`` with ``--overwrite`` gives the uninterrupted result.

``dcm-gym evaluate`` (a run folder) and ``dcm-gym demonstrations`` (one ``.npz`` file) each run
three times as real processes: once uninterrupted (the reference), once killed with SIGKILL at
a random moment (the seed is printed; for evaluate a moment of the work after its run folder
appears, writing included; for demonstrations past most of the imports), once restarted with
``--overwrite``.
After the kill, the folder must not pass :func:`dcm_gym.runs.is_complete` (unless the run had
finished) and every file under a final name must be whole; a plain restart must be refused;
the restarted run must equal the reference (the rows without wall times, every array).
"""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from dcm_gym import runs
from dcm_gym._atomic import is_temporary

ROOT = Path(__file__).resolve().parents[1]
EVALUATE = ["evaluate", "--no-toro", "--n-scenarios", "4", "--no-progress"]
EVALUATE += ["--method", "rest", "--method", "nelder_mead", "--nm-iterations", "40"]
DEMONSTRATIONS = ["demonstrations", "--count", "10", "--max-evaluations", "60"]
DEMONSTRATIONS += ["--workers", "1", "--no-progress"]
DEMONSTRATIONS += ["--experiment", str(ROOT / "configs" / "experiments" / "shipped.yml")]
TIMING_KEYS = ("seconds",)


def _start(args: list[str], cwd: Path) -> subprocess.Popen:
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}
    return subprocess.Popen(
        [sys.executable, "-m", "dcm_gym", *args],
        cwd=cwd,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )


def _appeared(process: subprocess.Popen, path: Path | None) -> float:
    """Seconds until ``path`` exists (0 without one), polled while the process runs."""
    started = time.perf_counter()
    while path is not None and not path.exists() and process.poll() is None:
        time.sleep(0.005)
    return time.perf_counter() - started


def _run(args: list[str], cwd: Path, marker: Path | None = None) -> tuple[int, str, float]:
    """Exit status, stderr, and the seconds from ``marker`` appearing (or the start) to the end."""
    process = _start(args, cwd)
    _appeared(process, marker)
    started = time.perf_counter()
    _, stderr = process.communicate(timeout=300)
    return process.returncode, stderr, time.perf_counter() - started


def _killed(args: list[str], cwd: Path, after: float, marker: Path | None = None) -> int:
    """Start, wait for ``marker`` (the run folder's), then SIGKILL ``after`` seconds later."""
    process = _start(args, cwd)
    _appeared(process, marker)
    try:
        process.wait(timeout=after)
    except subprocess.TimeoutExpired:
        process.send_signal(signal.SIGKILL)
        process.wait(timeout=60)
    return process.returncode


def _rows(folder: Path) -> list[dict]:
    rows = json.loads((folder / "results.json").read_text())
    return [{k: v for k, v in row.items() if k not in TIMING_KEYS} for row in rows]


def _check_evaluate(tmp_path: Path, rng: random.Random) -> None:
    reference, out = tmp_path / "reference", tmp_path / "out"
    marker = reference / runs.RUN_MARKER  # the work starts when the folder is made
    code, stderr, seconds = _run([*EVALUATE, "--out", str(reference)], tmp_path, marker)
    assert code == 0, stderr
    assert runs.is_complete(reference)

    after = rng.uniform(0.0, 1.0) * seconds  # a moment of the work, the writing included
    code = _killed([*EVALUATE, "--out", str(out)], tmp_path, after, out / runs.RUN_MARKER)
    print(f"evaluate: work {seconds:.2f} s, killed {after:.2f} s into it (exit {code})")
    if code == 0:  # it finished first: then it is the complete result
        assert runs.is_complete(out) and _rows(out) == _rows(reference)
    elif runs.is_complete(out):  # killed after its last write, while the process exited
        assert code == -signal.SIGKILL
        assert _rows(out) == _rows(reference), "a killed run passes for a complete one"
        assert _listing(out) == _listing(reference), "a killed run passes for a complete one"
    else:
        assert code == -signal.SIGKILL
        for path in out.rglob("*.json") if out.is_dir() else []:
            if not is_temporary(path):
                json.loads(path.read_text())  # every file under its final name is whole
        if out.is_dir() and any(out.iterdir()):
            refused, stderr, _ = _run([*EVALUATE, "--out", str(out)], tmp_path)
            assert refused == 2 and "--overwrite" in stderr, stderr

    code, stderr, _ = _run([*EVALUATE, "--out", str(out), "--overwrite"], tmp_path)
    assert code == 0, stderr
    assert runs.is_complete(out)
    assert _rows(out) == _rows(reference)
    assert _listing(out) == _listing(reference)
    assert not [p.name for p in out.iterdir() if is_temporary(p)]


def _listing(folder: Path) -> set[str]:
    """The files a run folder's COMPLETE marker lists."""
    return set(json.loads((folder / runs.COMPLETE_MARKER).read_text())["files"])


def _arrays(path: Path) -> dict[str, list]:
    with np.load(path) as data:
        return {key: data[key].tolist() for key in data.files}


def _check_demonstrations(tmp_path: Path, rng: random.Random) -> None:
    reference, out = tmp_path / "reference.npz", tmp_path / "demos" / "demos.npz"
    code, stderr, seconds = _run([*DEMONSTRATIONS, "--out", str(reference)], tmp_path)
    assert code == 0, stderr
    expected = _arrays(reference)

    after = rng.uniform(0.4, 1.0) * seconds  # mostly past the imports, into the work
    code = _killed([*DEMONSTRATIONS, "--out", str(out)], tmp_path, after)
    print(f"demonstrations: {seconds:.2f} s, killed after {after:.2f} s (exit {code})")
    assert code in (0, -signal.SIGKILL)
    if out.exists():  # only ever the whole file under its final name
        assert _arrays(out) == expected, "a killed run left a partial file under the final name"

    code, stderr, _ = _run([*DEMONSTRATIONS, "--out", str(out), "--overwrite"], tmp_path)
    assert code == 0, stderr
    assert _arrays(out) == expected
    assert sorted(p.name for p in out.parent.iterdir()) == ["demos.npz"]  # no temporary left


def _seed() -> int:
    seed = int.from_bytes(os.urandom(2), "little")
    print(f"kill test seed: {seed}")
    return seed


def test_killed_evaluate_restarts_to_the_uninterrupted_result(tmp_path):
    _check_evaluate(tmp_path, random.Random(_seed()))


def test_killed_demonstrations_restart_to_the_uninterrupted_result(tmp_path):
    _check_demonstrations(tmp_path, random.Random(_seed()))


@pytest.mark.slow
@pytest.mark.parametrize("seed", [11, 12, 13])
def test_killed_runs_at_more_moments(tmp_path, seed):
    rng = random.Random(seed)
    print(f"kill test seed: {seed}")
    (tmp_path / "evaluate").mkdir()
    _check_evaluate(tmp_path / "evaluate", rng)
    (tmp_path / "demonstrations").mkdir()
    _check_demonstrations(tmp_path / "demonstrations", rng)
