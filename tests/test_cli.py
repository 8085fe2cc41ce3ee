"""The console script: every subcommand is wired and documents itself; demo step 1 runs."""

import json

import pytest
from typer.testing import CliRunner

from dcm_gym.cli import app
from dcm_gym.jobs.demo import trajectory_example

runner = CliRunner()


@pytest.mark.parametrize("name", ["demo", "train", "evaluate", "baseline", "rollout", "bench"])
def test_subcommand_help(name):
    result = runner.invoke(app, [name, "--help"])
    assert result.exit_code == 0, result.output
    assert "Usage" in result.output


def test_trajectory_example_writes_figure_and_waypoints(tmp_path):
    result = trajectory_example(tmp_path)
    assert (tmp_path / "trajectory.png").stat().st_size > 10_000
    assert result["n_waypoints"] == 7
    com = result["com_waypoints_m"]
    assert com[0] == pytest.approx([0.0, 0.0, 0.9])  # x_1 = x_s = v_1
    json.dumps(result)


def test_bench_rejects_missing_folder(tmp_path):
    result = runner.invoke(app, ["bench", "--dir", str(tmp_path / "nope")])
    assert result.exit_code != 0
    assert "--dir" in result.output


def test_evaluate_user_scenario_with_baselines_only(tmp_path):
    from dcm_gym import scenarios

    args = ["evaluate", "--no-toro", "--n-scenarios", "0", "--no-progress"]
    args += ["--scenario", str(scenarios.data_dir() / "wall_support.yaml")]
    args += ["--method", "rest", "--method", "nelder_mead", "--nm-iterations", "5"]
    result = runner.invoke(app, [*args, "--out", str(tmp_path / "run")])
    assert result.exit_code == 0, result.output
    rows = json.loads((tmp_path / "run" / "results.json").read_text())
    assert [(r["scenario"], r["group"], r["method"]) for r in rows] == [
        ("wall_support", "user", "rest"),
        ("wall_support", "user", "nelder_mead"),
    ]
    assert rows[1]["g"] <= rows[0]["g"]
    bad = runner.invoke(app, [*args, "--method", "gradient", "--out", str(tmp_path / "bad")])
    assert bad.exit_code == 2
    assert "methods" in bad.output
