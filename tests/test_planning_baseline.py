"""``dcm-gym baseline`` and ``run_baseline``: the paper's workflow end to end, tiny budgets."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from dcm_gym.cli import app
from dcm_gym.jobs.baseline import PAPER, run_baseline

runner = CliRunner()


def test_run_baseline_writes_report_and_figures(tmp_path):
    summary = run_baseline("toro_hemisphere", tmp_path, max_iterations=5)
    for name in ("fig9_initial.png", "fig10_optimal.png", "cost_history.png"):
        assert (tmp_path / name).stat().st_size > 10_000
    saved = json.loads((tmp_path / "report.json").read_text())
    assert saved["final_cost"] == summary["final_cost"] <= summary["initial_cost"]
    assert saved["iterations"] <= 5 and saved["evaluations"] >= saved["iterations"]
    assert len(saved["V_opt"]) == 7 and all(saved["rest_feasible"])
    assert saved["rest_seconds"] > 0
    report = (tmp_path / "report.md").read_text()
    for number in ("0.43", "0.50", "0.42", "27.8"):
        assert number in report
    assert PAPER["seconds"] == 27.8


def test_run_baseline_cmaes_and_other_scenario(tmp_path):
    summary = run_baseline(
        "wall_support", tmp_path, optimizer="cmaes", max_iterations=2, plots=False
    )
    assert summary["optimizer"] == "cmaes" and summary["files"] == []
    assert summary["final_cost"] <= summary["initial_cost"]
    assert "27.8" not in summary["report"]  # paper numbers only beside the paper's case


def test_run_baseline_rejects_bad_input(tmp_path):
    with pytest.raises(ValueError, match="optimizer"):
        run_baseline("toro_hemisphere", tmp_path, optimizer="bfgs")
    with pytest.raises(ValueError, match="unknown scenario"):
        run_baseline("nope", tmp_path)


def test_cli_baseline(tmp_path):
    result = runner.invoke(
        app,
        ["baseline", "--scenario", "toro_hemisphere", "--iterations", "3", "--out", str(tmp_path)],
    )
    assert result.exit_code == 0, result.output
    assert "g(V_ini)" in result.output and "27.8" in result.output
    assert (tmp_path / "fig10_optimal.png").is_file()


def test_cli_baseline_unknown_scenario(tmp_path):
    result = runner.invoke(app, ["baseline", "--scenario", "nope", "--out", str(tmp_path)])
    assert result.exit_code == 2
    assert "unknown scenario" in result.output


def test_optimizers_stop_at_once_when_the_start_is_feasible():
    from dcm_gym import planning, scenarios

    scenario = scenarios.generate(17)  # every hull point of V_ini is feasible
    V0 = planning.initial_waypoints(scenario)
    assert planning.cost(V0, scenario) == 0.0
    for result in (
        planning.nelder_mead(scenario, V0, 50),
        planning.cmaes(scenario, V0, 50, seed=0),
    ):
        assert result.evaluations == 1 and result.iterations == 0 and result.cost == 0.0
        np.testing.assert_array_equal(result.V, V0)
    forced = planning.nelder_mead(scenario, V0, 2, stop_at_zero=False)
    assert forced.evaluations > 1 and forced.iterations == 2
