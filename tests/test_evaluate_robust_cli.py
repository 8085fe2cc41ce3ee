"""``dcm-gym evaluate --rollouts --robust`` end to end, checked against raw simulations.

The command runs for real (one held-out scene, the rest VRPs, the ``standard`` protocol's 9
cases and a shove no plan survives); its rows are then compared with PyBullet rollouts of the
same plan made here with ``dcm_gym.sim.simulate`` and the success thresholds written out as
numbers, not with the ``simulate_verdict`` path the command takes. The aggregation itself is
counted by hand in tests/test_evaluate_robust.py, the physics of each case in
tests/test_disturbance_protocol.py.
"""

import json

import pytest

pytest.importorskip("pybullet")

from typer.testing import CliRunner  # noqa: E402

from dcm_gym import planning, scenarios  # noqa: E402
from dcm_gym.cli import app  # noqa: E402
from dcm_gym.sim import Disturbance, disturbances, protocols, simulate  # noqa: E402
from dcm_gym.sim.executability import plan_for_rollout  # noqa: E402

#: A case no plan survives (a 600 N lateral shove over the whole motion), added to the
#: protocol so that a case dropped on the way to its rollout shows as a pass.
SHOVE = Disturbance(push=(0.0, 600.0, 0.0), name="shove-600N")
#: The cases re-simulated here: the torso mass and the push act on different parts of the
#: world, the shove must fail.
CHECKED = ("mass+10kg", "push-lateral-20N", SHOVE.name)


def _success(record) -> bool:
    """The fixed criteria of dcm_gym.sim.monitor, as numbers."""
    return (
        not record.fell
        and record.com_error_max < 0.05
        and record.max_slip < 0.02
        and record.max_unplanned_force < 50.0
    )


@pytest.mark.slow
def test_evaluate_robust_rows_match_raw_rollouts_of_each_case(tmp_path, monkeypatch):
    standard = protocols.disturbances
    monkeypatch.setattr(
        protocols, "disturbances", lambda name, seed=0: (*standard(name, seed=seed), SHOVE)
    )
    out = tmp_path / "robust"
    args = ["evaluate", "--n-scenarios", "1", "--no-toro", "--method", "rest", "--rollouts"]
    args += ["--robust", "--no-progress", "--out", str(out)]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output

    cases = {case.name: case for case in (*disturbances("standard", seed=0), SHOVE)}
    [row] = json.loads((out / "results.json").read_text())
    scenario = scenarios.held_out(1)[0]
    assert row["scenario"] == scenario.name and row["method"] == "rest"
    assert row["robust_protocol"] == "standard" and row["robust_cases"] == len(cases) == 10
    assert {key[len("robust:") :] for key in row if key.startswith("robust:")} == set(cases)

    plan = plan_for_rollout(planning.initial_waypoints(scenario), scenario)
    segments = [(s.start, s.end, s.stance) for s in plan.contact_schedule]
    nominal = simulate(scenario, plan.trajectory, segments, hold=0.5, seed=0)
    assert row["rollout_success"] is _success(nominal)
    outcomes = {}
    for name in CHECKED:
        record = simulate(
            scenario, plan.trajectory, segments, hold=0.5, seed=0, disturbance=cases[name]
        )
        outcomes[name] = _success(record)
        if name == SHOVE.name:
            assert not outcomes[name] and record.fell
        causes = {event.cause for event in record.failures}
        cell = row[f"robust:{name}"]
        assert (cell == "ok") if outcomes[name] else (cell in causes), (name, cell, causes)
    # the pushed rollout is not the nominal one: the push moves the CoM
    pushed = simulate(
        scenario, plan.trajectory, segments, hold=0.5, seed=0, disturbance=cases[CHECKED[1]]
    )
    assert abs(pushed.com_error_max - nominal.com_error_max) > 1e-4

    passed = sum(row[f"robust:{name}"] == "ok" for name in cases)
    assert row["robust_passed"] == passed
    assert passed <= 9 and row["robust_share"] == pytest.approx(passed / 10)
    assert row["robust_success"] is False  # the shove fails
    table = (out / "table.md").read_text()
    assert "robust success (all cases)" in table
    nominal_cell = f"{int(row['rollout_success'])}/1 ({100 * int(row['rollout_success'])} %)"
    robust_cell = "0/1 (0 %)"
    share_cell = f"{100 * passed / 10:.0f} %"
    assert f"| 1 | {nominal_cell} | {robust_cell} | {share_cell} |" in table
