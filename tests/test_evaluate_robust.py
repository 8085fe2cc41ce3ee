"""Robust success in the evaluation, aggregated on a tiny example counted by hand.

The rollouts are replaced by fixed outcomes per (plan, case), so that every number of the
rows, the summary and the table can be counted by hand; the physics of the cases is tested in
tests/test_disturbance_protocol.py.
"""

import json

import pytest

pytest.importorskip("pybullet")

from dcm_gym.errors import InvalidArgumentError  # noqa: E402
from dcm_gym.sim import Disturbance  # noqa: E402
from dcm_gym.training import evaluate  # noqa: E402
from dcm_gym.training.evaluation import robust  # noqa: E402
from dcm_gym.training.evaluation.robust import (  # noqa: E402
    PLAN_KEY,
    policy_step_line,
    robust_rollouts,
    robust_table,
)
from dcm_gym.training.evaluation.tables import summarize  # noqa: E402

CASES = tuple(Disturbance(torso_mass_offset=k, name=n) for k, n in ((1, "a"), (2, "b"), (3, "c")))

#: (plan token, case) -> failure cause ("" passes); every other pair passes.
FAILS = {("rest-2", "b"): "fell", ("nm-1", "a"): "slip", ("nm-1", "c"): "unplanned contact"}


def _row(scene, method, plan, nominal=True):
    row = {"scenario": scene, "group": "held_out", "method": method, "g": 0.0, "seconds": 0.1}
    row.update(evaluations=1, best=True, rollout_success=nominal, rollout_fell=False)
    row.update(rollout_cause="" if nominal else "slip", durations_feasible=plan is not None)
    row.update({PLAN_KEY: plan, "_scenario": scene})
    return row


def _rows():
    return [
        _row("s1", "rest", "rest-1"),  # all cases pass: robust
        _row("s2", "rest", "rest-2"),  # b falls: 2 of 3
        _row("s3", "rest", "rest-3", nominal=False),  # the cases pass, the nominal slipped
        _row("s4", "rest", None, nominal=False),  # no durations: every case is the planner's
        _row("s1", "nelder_mead", "nm-1"),  # a slips, c touches: 1 of 3
        _row("s2", "nelder_mead", "nm-2"),  # all pass
    ]


def _fake_case(job):
    cause = FAILS.get((job.plan, job.disturbance.name), "")
    return {
        "success": not cause,
        "cause": cause,
        "stage": "phase 2, left_leg swinging" if cause else "",
        "limb": "left_leg" if cause == "slip" else "",
        "body": "ground" if cause == "slip" else "",
        "simulated_seconds": 1.0,
        "wall_seconds": 1.0,
    }


@pytest.fixture
def rolled(monkeypatch):
    seen = []

    def fake(job):
        seen.append((job.row, job.plan, job.disturbance.name, job.seed))
        return _fake_case(job)

    monkeypatch.setattr(robust, "_run_case", fake)
    rows = _rows()
    robust_rollouts(rows, CASES, "tiny", seed=5)
    return rows, seen


def test_every_plan_runs_every_case_once(rolled):
    rows, seen = rolled
    plans = {0: "rest-1", 1: "rest-2", 2: "rest-3", 4: "nm-1", 5: "nm-2"}  # row 3: no plan
    expected = {(k, plan, case.name, 5) for k, plan in plans.items() for case in CASES}
    assert sorted(seen) == sorted(expected)
    assert all(PLAN_KEY not in row and "_scenario" not in row for row in rows)
    json.dumps(rows, allow_nan=False)


def test_the_rows_count_their_cases(rolled):
    rows, _ = rolled
    by = {(r["scenario"], r["method"]): r for r in rows}
    assert [by["s1", "rest"][f"robust:{c}"] for c in "abc"] == ["ok", "ok", "ok"]
    assert [by["s2", "rest"][f"robust:{c}"] for c in "abc"] == ["ok", "fell", "ok"]
    assert [by["s4", "rest"][f"robust:{c}"] for c in "abc"] == ["planner"] * 3
    nm = by["s1", "nelder_mead"]
    assert [nm[f"robust:{c}"] for c in "abc"] == ["slip", "ok", "unplanned contact"]
    assert nm["robust_failures"] == (
        "a: slip (phase 2, left_leg swinging; left_leg on ground); "
        "c: unplanned contact (phase 2, left_leg swinging)"
    )
    shares = [r["robust_share"] for r in rows]
    assert shares == pytest.approx([1.0, 2 / 3, 1.0, 0.0, 1 / 3, 1.0])
    assert [r["robust_success"] for r in rows] == [True, False, False, False, False, True]
    assert [r["robust_passed"] for r in rows] == [3, 2, 3, 0, 1, 3]
    assert {r["robust_cases"] for r in rows} == {3} and {r["robust_protocol"] for r in rows} == {
        "tiny"
    }


def test_the_summary_and_table_count_by_method(rolled):
    rows, _ = rolled
    summary = summarize(rows, ("rest", "nelder_mead"))
    rest, nm = summary["rest"]["robust"], summary["nelder_mead"]["robust"]
    assert (rest["n_plans"], rest["nominal_successes"], rest["robust_successes"]) == (4, 2, 1)
    assert rest["mean_case_share"] == pytest.approx((1 + 2 / 3 + 1 + 0) / 4)
    assert rest["cases"] == {
        "a": {"passed": 3, "causes": {"planner": 1}},
        "b": {"passed": 2, "causes": {"fell": 1, "planner": 1}},
        "c": {"passed": 3, "causes": {"planner": 1}},
    }
    assert (nm["n_plans"], nm["nominal_successes"], nm["robust_successes"]) == (2, 2, 1)
    assert nm["mean_case_share"] == pytest.approx((1 / 3 + 1) / 2)
    assert nm["cases"]["a"] == {"passed": 1, "causes": {"slip": 1}}
    table = robust_table(summary).splitlines()
    assert "`tiny`" in table[0] and "3 cases" in table[0]
    assert table[4] == "| rest VRPs (36) | 4 | 2/4 (50 %) | 1/4 (25 %) | 67 % |"
    assert table[5] == "| Nelder-Mead | 2 | 2/2 (100 %) | 1/2 (50 %) | 67 % |"
    assert table[9] == "| a | 3/4 (planner 1) | 1/2 (slip 1) |"
    assert table[10] == "| b | 2/4 (fell 1, planner 1) | 2/2 |"
    assert table[11] == "| c | 3/4 (planner 1) | 1/2 (unplanned contact 1) |"
    json.dumps(summary, allow_nan=False)
    plain = [{k: v for k, v in r.items() if not k.startswith("robust")} for r in rows]
    assert robust_table(summarize(plain, ("rest",))) == ""


def test_the_policy_step_distribution():
    rows = []
    for k, (step, certified) in enumerate([(0.0, 1), (0.25, 1), (0.5, 1), (1.0, 1), (1.0, 0)]):
        row = _row(f"s{k}", "policy", None)
        row.update(policy_step=step, policy_certified=bool(certified))
        rows.append({key: v for key, v in row.items() if not key.startswith("_")})
    stats = summarize(rows, ("policy",))["policy"]["policy_step"]
    assert (stats["n"], stats["certified"], stats["at_rest"], stats["full"]) == (5, 4, 1, 1)
    assert (stats["min"], stats["median"], stats["max"]) == (0.0, 0.375, 1.0)
    assert (stats["q25"], stats["q75"]) == pytest.approx((0.1875, 0.625))
    line = policy_step_line(summarize(rows, ("policy",)))
    assert "4 of 5 proposals certified" in line and "min 0.000" in line
    rest = {key: v for key, v in _row("s9", "rest", None).items() if not key.startswith("_")}
    assert policy_step_line(summarize([rest], ("rest",))) == ""


def test_bad_robust_arguments_fail_before_any_work(tmp_path):
    with pytest.raises(InvalidArgumentError, match="robust.*rollouts"):
        evaluate.run_comparison(tmp_path / "a", n_scenarios=1, robust=True, rollouts=False)
    with pytest.raises(InvalidArgumentError, match="protocol.*'gentle'"):
        evaluate.run_comparison(
            tmp_path / "b", n_scenarios=1, rollouts=True, robust=True, protocol="gentle"
        )
    with pytest.raises(InvalidArgumentError, match="seed"):
        evaluate.run_comparison(
            tmp_path / "c", n_scenarios=1, rollouts=True, robust=True, protocol_seed=-1
        )
    assert not any(tmp_path.iterdir())  # nothing was written
