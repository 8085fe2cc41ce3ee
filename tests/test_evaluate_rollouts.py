"""Rollout columns of the comparison: statistics and table from hand-made rows, and one small
``run_comparison(rollouts=True)`` that must agree with an independent rollout.

The sim is being reworked, so nothing here asserts that a rollout succeeds: only structure,
counts and agreement.
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from dcm_gym.errors import InvalidArgumentError
from dcm_gym.training import evaluate
from dcm_gym.training.evaluate import ROLLOUT_COLUMNS, markdown_table, summarize


def _row(scenario, group, method, g, *, rollout=None):
    row = {
        "scenario": scenario,
        "group": group,
        "n_waypoints": 6,
        "method": method,
        "g": g,
        "g_start": 0.5,
        "seconds": 0.01,
        "evaluations": 1,
        "best": g == 0.0,
    }
    if rollout is not None:
        success, fell, cause = rollout
        row.update(
            rollout_success=success,
            rollout_fell=fell,
            rollout_cause=cause,
            durations_feasible=cause != "planner",
            rollout_com_error_max=0.0 if cause == "planner" else 0.02,
            rollout_detail="" if success else f"{cause} detail",
        )
    return row


def _rolled_rows():
    return [
        _row("toro_hemisphere", "toro", "rest", 0.4, rollout=(False, True, "fell")),
        _row("random-1", "held_out", "rest", 0.3, rollout=(False, False, "slip")),
        _row("random-2", "held_out", "rest", 0.2, rollout=(False, False, "slip")),
        _row("random-3", "held_out", "rest", 0.1, rollout=(True, False, "")),
        _row("toro_hemisphere", "toro", "nelder_mead", 0.0, rollout=(True, False, "")),
        _row("random-1", "held_out", "nelder_mead", 0.0, rollout=(False, False, "planner")),
        _row("random-2", "held_out", "nelder_mead", 0.0, rollout=(True, False, "")),
        _row("random-3", "held_out", "nelder_mead", 0.0, rollout=(True, False, "")),
    ]


def test_summarize_counts_rollouts_over_every_rolled_row():
    summary = summarize(_rolled_rows(), ("rest", "nelder_mead"))
    rest, nm = summary["rest"], summary["nelder_mead"]
    assert rest["n"] == 3 and rest["n_rollouts"] == 4  # g over held-out, rollouts over all
    assert rest["rollout_successes"] == 1 and rest["rollout_success_rate"] == pytest.approx(0.25)
    assert rest["falls"] == 1
    assert rest["causes"] == {"fell": 1, "slip": 2}
    assert rest["durations_feasible_rate"] == 1.0
    assert rest["toro_rollout_success"] is False and rest["toro_rollout_cause"] == "fell"
    assert nm["rollout_success_rate"] == pytest.approx(0.75) and nm["falls"] == 0
    assert nm["causes"] == {"planner": 1}
    assert nm["durations_feasible_rate"] == pytest.approx(0.75)
    assert nm["toro_rollout_success"] is True
    json.dumps(summary, allow_nan=False)  # NaN-free


def test_summarize_partial_rollouts_and_none_at_all():
    rows = _rolled_rows()[:2] + [_row("random-9", "held_out", "rest", 0.5)]  # one not rolled out
    stats = summarize(rows, ("rest",))["rest"]
    assert (
        stats["n"] == 2 and stats["n_rollouts"] == 2 and stats["causes"] == {"fell": 1, "slip": 1}
    )
    plain = [{k: v for k, v in r.items() if k not in ROLLOUT_COLUMNS} for r in _rolled_rows()]
    summary = summarize(plain, ("rest", "nelder_mead"))
    for stats in summary.values():
        assert "n_rollouts" not in stats and "causes" not in stats
        assert "toro_rollout_success" not in stats


def test_markdown_table_rollout_columns_present_and_absent():
    rows = _rolled_rows()
    table = markdown_table(summarize(rows, ("rest", "nelder_mead")))
    header, rule, rest, nm = table.splitlines()
    for column in ("rollout success", "falls", "failure causes", "durations feasible"):
        assert f"| {column} |" in header
    assert header.count("|") == rule.count("|") == rest.count("|") == nm.count("|")
    rest_cells = [cell.strip() for cell in rest.strip("|").split("|")]
    assert rest_cells[-5:] == ["1/4 (25 %)", "1", "fell 1, slip 2", "4/4 (100 %)", "failed (fell)"]
    nm_cells = [cell.strip() for cell in nm.strip("|").split("|")]
    assert nm_cells[-5:] == ["3/4 (75 %)", "0", "planner 1", "3/4 (75 %)", "success"]

    plain = [{k: v for k, v in r.items() if k not in ROLLOUT_COLUMNS} for r in rows]
    old = markdown_table(summarize(plain, ("rest", "nelder_mead")))
    assert "rollout" not in old and "failure causes" not in old
    assert old.splitlines()[0].count("|") == 9  # the g-only table, unchanged
    assert old.splitlines()[2:] == [line.rsplit("|", 6)[0] + "|" for line in (rest, nm)]


def test_all_successes_show_no_cause():
    rows = [_row("random-1", "held_out", "rest", 0.0, rollout=(True, False, ""))]
    stats = summarize(rows, ("rest",))["rest"]
    assert stats["causes"] == {} and stats["rollout_success_rate"] == 1.0
    assert stats["toro_rollout_success"] is None
    cells = [c.strip() for c in markdown_table({"rest": stats}).splitlines()[2].split("|")]
    assert cells[-6:-1] == ["1/1 (100 %)", "0", "-", "1/1 (100 %)", "-"]


def test_rollouts_without_pybullet_raise_before_any_work(monkeypatch, tmp_path):
    import builtins

    real_import = builtins.__import__

    def without_pybullet(name, *args, **kwargs):
        if name == "dcm_gym.sim.executability":
            raise ModuleNotFoundError("No module named 'pybullet'", name="pybullet")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", without_pybullet)
    with pytest.raises(InvalidArgumentError, match=r"rollouts.*`sim` extra"):
        evaluate._rollout_function()
    with pytest.raises(InvalidArgumentError, match=r"rollouts.*`sim` extra"):
        evaluate.run_comparison(
            tmp_path, n_scenarios=1, methods=("rest",), rollouts=True, include_toro=False
        )
    assert not (tmp_path / "results.csv").exists()
    with pytest.raises(InvalidArgumentError, match="rollout_limit"):
        evaluate.run_comparison(tmp_path, n_scenarios=1, methods=("rest",), rollout_limit=-1)
    with pytest.raises(InvalidArgumentError, match="cmaes_evaluations"):
        evaluate.run_comparison(tmp_path, n_scenarios=1, methods=("cmaes",), cmaes_evaluations=0)


def test_comparison_with_rollouts_agrees_with_an_independent_rollout(tmp_path):
    """The row against a raw ``simulate`` of the same plan (not the ``rollout_waypoints`` that
    ``run_comparison`` calls) and against the success thresholds written out as numbers."""
    pytest.importorskip("pybullet")
    from dcm_gym import planning, scenarios
    from dcm_gym.sim import simulate
    from dcm_gym.sim.executability import plan_for_rollout

    result = evaluate.run_comparison(
        tmp_path,
        n_scenarios=1,
        methods=("rest",),
        rollouts=True,
        include_toro=False,
        figures=True,
        progress=False,
    )
    out = tmp_path
    [row] = result["rows"]
    assert set(ROLLOUT_COLUMNS) <= set(row)
    scenario = scenarios.held_out(1)[0]
    assert row["scenario"] == scenario.name
    # the duration planner is shared (tests/test_durations.py checks it); the rollout is not
    plan = plan_for_rollout(planning.initial_waypoints(scenario), scenario)
    segments = [(s.start, s.end, s.stance) for s in plan.contact_schedule]
    record = simulate(scenario, plan.trajectory, segments, hold=0.5, seed=0)
    success = (
        not record.fell
        and record.com_error_max < 0.05
        and record.max_slip < 0.02
        and record.max_unplanned_force < 50.0
    )
    assert row["durations_feasible"] is True  # this scene's rest VRPs have durations
    assert row["rollout_success"] is success is record.success
    assert row["rollout_fell"] is record.fell
    assert row["rollout_com_error_max"] == pytest.approx(record.com_error_max, abs=1e-9)
    causes = {event.cause for event in record.failures}
    assert (row["rollout_cause"] == "") if success else (row["rollout_cause"] in causes)

    [saved] = json.loads((out / "results.json").read_text())
    assert {k: saved[k] for k in ROLLOUT_COLUMNS} == {k: row[k] for k in ROLLOUT_COLUMNS}
    with (out / "results.csv").open() as handle:
        [line] = list(csv.DictReader(handle))
    assert set(ROLLOUT_COLUMNS) <= set(line)
    assert line["rollout_success"] == str(success)
    assert line["rollout_cause"] == row["rollout_cause"]
    stats = result["summary"]["rest"]
    assert stats["n_rollouts"] == 1 and stats["falls"] == int(record.fell)
    assert stats["rollout_success_rate"] == float(success)
    assert stats["causes"] == ({} if success else {row["rollout_cause"]: 1})
    table = (out / "table.md").read_text()
    assert "rollout success" in table and "failure causes" in table and "Rollouts: 1" in table
    figure = out / "rollout_success.png"
    assert str(figure) in result["figures"] and figure.stat().st_size > 1000
    assert np.isfinite(row["rollout_com_error_max"])


def test_cli_and_demo_pass_the_rollout_options(monkeypatch, tmp_path):
    from typer.testing import CliRunner

    import dcm_gym.training
    from dcm_gym.cli import app
    from dcm_gym.jobs import demo

    calls = []

    def fake(out_dir, **kwargs):
        calls.append(kwargs)
        return {"table": "table", "out_dir": str(out_dir)}

    monkeypatch.setattr(dcm_gym.training, "run_comparison", fake)
    monkeypatch.setattr(evaluate, "run_comparison", fake)
    args = ["evaluate", "--n-scenarios", "0", "--out", str(tmp_path / "a"), "--no-progress"]
    result = CliRunner().invoke(app, [*args, "--rollouts", "--rollout-seed", "3"])
    assert result.exit_code == 0, result.output
    result = CliRunner().invoke(app, [*args, "--rollout-limit", "2"])
    assert result.exit_code == 0, result.output
    assert [(c["rollouts"], c["rollout_seed"], c["rollout_limit"]) for c in calls] == [
        (True, 3, None),
        (False, 0, 2),
    ]
    demo._comparison(tmp_path / "b", 50)
    assert calls[-1]["rollouts"] is True
    assert calls[-1]["rollout_limit"] == demo.DEMO_ROLLOUT_LIMIT == 3
    assert calls[-1]["n_scenarios"] == 50
