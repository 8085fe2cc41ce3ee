"""Bad input to any command is one line on stderr, exit status 2, no traceback, no run folder.

Every ``dcm-gym`` command is run with bad input: unknown scenarios, a hostile scene file,
damaged policy folders (a corrupt ``model.zip``, ``config.yml`` or ``vecnormalize.pkl``),
missing config files, an ``--out`` that is a file. Each must exit with status 2 and print
exactly one line, ``error: ...`` naming the argument or the file, on stderr; and it must not
leave a ``runs/<job>-<time>/`` folder behind. Most run in-process (typer's CliRunner); the
issue's reproducers also run as real processes, where a traceback would reach stderr.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from dcm_gym.cli import app

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()


@pytest.fixture(scope="module")
def policies(tmp_path_factory) -> dict[str, Path]:
    """Copies of the shipped policy folder, each with one file damaged."""
    from dcm_gym.training import shipped_policy_path

    folder = tmp_path_factory.mktemp("policies")
    made = {}
    for name, damaged, content in (
        ("model", "model.zip", b"PK\x03\x04 not really a zip"),
        ("config", "config.yml", b"algo: [ppo\n"),
        ("stats", "vecnormalize.pkl", b"\x80\x04 truncated pickle"),
    ):
        copy = folder / name
        shutil.copytree(shipped_policy_path(), copy)
        (copy / damaged).write_bytes(content)
        made[name] = copy
    return made


@pytest.fixture(scope="module")
def bomb(tmp_path_factory) -> Path:
    from tests import _hostile_yaml

    path = tmp_path_factory.mktemp("scenes") / "bomb.yaml"
    path.write_text(_hostile_yaml.scene_text("description", _hostile_yaml._bomb()))
    return path


def _cases(policies: dict[str, Path], bomb: Path, tmp: Path) -> list[tuple[list[str], str]]:
    a_file = tmp / "a_file.txt"
    a_file.write_text("not a folder")
    folder = tmp / "a_folder"
    folder.mkdir(exist_ok=True)
    policy_only = ["--n-scenarios", "1", "--no-toro", "--method", "policy", "--no-progress"]
    return [
        (["demo", "--scenario", "does_not_exist"], "unknown scenario 'does_not_exist'"),
        (["demo", "--out", str(a_file)], "a_file.txt is a file"),
        (["demonstrations", "--count", "1", "--out", str(folder)], "a_folder is a folder"),
        (["demonstrations", "--experiment", "missing.yml"], "missing.yml: config file not found"),
        (["train", "--config", "missing.yml", "--timesteps", "1"], "missing.yml: config file"),
        (["evaluate", "--scenario", str(bomb), "--no-toro"], "bomb.yaml: description["),
        (["evaluate", "--method", "gradient"], "methods: unknown ['gradient']"),
        (["evaluate", "--policy", str(policies["model"]), *policy_only], "model.zip: cannot be"),
        (["evaluate", "--policy", str(policies["config"]), *policy_only], "config.yml: not valid"),
        (["evaluate", "--policy", str(policies["stats"]), *policy_only], "vecnormalize.pkl: can"),
        (["evaluate", "--out", str(a_file), "--method", "rest"], "a_file.txt is a file"),
        (["baseline", "--scenario", "nope"], "unknown scenario 'nope'"),
        (["baseline", "--scenario", str(bomb)], "bomb.yaml: description["),
        (["baseline", "--iterations", "0"], "max_iterations: must be >= 1"),
        (["rollout", "--scenario", "does_not_exist"], "unknown scenario 'does_not_exist'"),
        (["rollout", "--baseline", "gradient"], "--baseline: must be one of"),
        (["rollout", "--policy", str(policies["model"])], "model.zip: cannot be loaded"),
        (["rollout", "--out", str(a_file), "--baseline", "rest"], "a_file.txt is a file"),
        (["bench", "--dir", str(tmp / "nope")], "--dir: "),
    ]


def test_every_command_reports_bad_input_in_one_line(policies, bomb, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # a run folder made by mistake would land in ./runs
    problems = []
    for args, expected in _cases(policies, bomb, tmp_path):
        result = runner.invoke(app, args)
        lines = result.stderr.splitlines()
        label = " ".join(args).replace(str(tmp_path), "<tmp>")
        if result.exit_code != 2 or not isinstance(result.exception, SystemExit):
            problems.append(f"{label}: exit {result.exit_code}, {result.exception!r}")
        elif len(lines) != 1 or not lines[0].startswith("error: ") or expected not in lines[0]:
            problems.append(f"{label}: stderr {result.stderr[:300]!r}")
        if "Traceback" in result.output:
            problems.append(f"{label}: a traceback")
    assert not problems, "\n".join(problems)
    assert not (tmp_path / "runs").exists(), sorted(p.name for p in (tmp_path / "runs").iterdir())


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["rollout", "--scenario", "does_not_exist"], "unknown scenario 'does_not_exist'"),
        (["evaluate", "--policy", "POLICY", "--n-scenarios", "1", "--method", "policy"], "model"),
        # usage errors of the command line itself: one line too, not a usage box
        (["evaluate", "--workers", "abc"], "Invalid value for '--workers'"),
        (["evaluat"], "No such command 'evaluat'"),
        (["rollout", "--bogus"], "No such option: --bogus"),
    ],
)
def test_the_console_script_prints_no_traceback(args, expected, policies, tmp_path):
    """The issue's reproducers as real processes: stderr is the one error line."""
    args = [str(policies["model"]) if a == "POLICY" else a for a in args]
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}
    done = subprocess.run(
        [sys.executable, "-m", "dcm_gym", *args],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
        env=env,
    )
    assert done.returncode == 2, done.stderr
    assert len(done.stderr.splitlines()) == 1, done.stderr
    assert done.stderr.startswith("error: ") and expected in done.stderr
    assert not (tmp_path / "runs").exists()
