"""``dcm-gym rollout`` on the paper's toro_hemisphere case (hand on the support, step over)."""

import json

import pytest
from typer.testing import CliRunner

pytest.importorskip("pybullet")

from dcm_gym.cli import app  # noqa: E402


def test_rollout_cli_toro_hemisphere(tmp_path):
    result = CliRunner().invoke(
        app,
        [
            "rollout",
            "--scenario",
            "toro_hemisphere",
            "--baseline",
            "rest",
            "--no-gif",
            "--out",
            str(tmp_path),
        ],
    )
    assert result.exit_code == 0, result.output
    summary = json.loads((tmp_path / "rollout.json").read_text())
    assert summary["success"] and not summary["fell"]
    assert summary["com_error_max_m"] < 0.05
    assert summary["paper_planner_seconds"] == 1.7 and summary["paper_motion_duration"] == 3.8
    assert summary["motion_duration"] > 0 and summary["planner_seconds"] > 0
    assert (tmp_path / "com_tracking.png").exists() and not (tmp_path / "rollout.gif").exists()
    assert "paper: 3.8 s" in result.output


def test_rollout_cli_rejects_unknown_baseline(tmp_path):
    result = CliRunner().invoke(app, ["rollout", "--baseline", "magic", "--out", str(tmp_path)])
    assert result.exit_code != 0
