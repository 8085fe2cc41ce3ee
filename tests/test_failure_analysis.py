"""Failure analysis: a failed rollout names its phase, the limbs swinging, the link and the body.

Truths: the plan's own phase start times and contact schedule (read with plain loops), PyBullet's
joint names and body ids, and Newton (the push impulse is force times the time it acted).
"""

import numpy as np
import pytest

pytest.importorskip("pybullet")

from dcm_gym import planning, scenarios  # noqa: E402
from dcm_gym.sim import (  # noqa: E402
    Disturbance,
    Humanoid,
    HumanoidSpec,
    LimbSchedule,
    RolloutMonitor,
    Simulation,
    rollout_plan,
)
from dcm_gym.sim.executability import RolloutVerdict, simulate_verdict  # noqa: E402
from dcm_gym.timing import plan_durations  # noqa: E402
from dcm_gym.training.evaluation.rollouts import _rollout_columns  # noqa: E402


@pytest.fixture(scope="module")
def pushed():
    """flat_walk pushed over: 300 N along +y from mid-motion until it falls."""
    scenario = scenarios.load("flat_walk")
    plan = plan_durations(planning.initial_waypoints(scenario), scenario)
    case = Disturbance(push=(0.0, 300.0, 0.0), push_origin=0.5, name="shove")
    return scenario, plan, case, rollout_plan(plan, scenario, hold=0.5, disturbance=case)


def _phase_by_hand(starts, t):
    for k in range(len(starts) - 1):
        if starts[k] <= t < starts[k + 1]:
            return k
    return None


def test_a_fall_is_placed_in_its_phase_with_the_swinging_limb(pushed):
    scenario, plan, case, record = pushed
    assert record.fell and record.failure_cause == "fell"
    fall = record.primary_failure
    assert fall.cause == "fell" and fall.time == record.fall_time
    half = 0.5 * plan.trajectory.duration
    assert half < fall.time < plan.trajectory.duration  # pushed from mid-motion on
    assert fall.phase == _phase_by_hand(plan.trajectory.phase_start_times, fall.time)
    active = [s for s in plan.contact_schedule if s.start <= fall.time < s.end]
    assert len(active) == 1
    assert fall.segment == list(plan.contact_schedule).index(active[0])
    # flat_walk's contacts are named by side: the leg whose side holds nothing swings
    held = {contact.name[0] for contact in active[0].stance}
    expected = tuple(
        leg for side, leg in (("r", "right_leg"), ("l", "left_leg")) if side not in held
    )
    assert expected and fall.swinging == expected
    assert fall.stage == f"phase {fall.phase}, {expected[0]} swinging"
    for event in record.failures:
        assert event.phase == _phase_by_hand(plan.trajectory.phase_start_times, event.time)
    # the push acted from mid-motion up to the fall: impulse = F * time, within one 1 ms step
    pushed_for = record.push_impulse[1] / 300.0
    assert pushed_for == pytest.approx(fall.time - half, abs=1.5e-3)
    assert record.disturbance["name"] == "shove"
    assert record.disturbance["push_start"] == pytest.approx(half)


def test_the_failure_reaches_the_json_the_rows_and_the_figure(pushed):
    scenario, plan, case, record = pushed
    fall = record.primary_failure
    summary = record.summary()
    assert summary["failure"]["phase"] == fall.phase and summary["failure"]["cause"] == "fell"
    assert summary["failure"]["swinging"] == list(fall.swinging)
    assert all("phase" in e and "stage" in e for e in summary["failures"])
    figure = record.figure()
    marks = [line for ax in figure.axes for line in ax.get_lines() if line.get_gid() == "failure"]
    assert len(marks) == 4 and all(line.get_xdata()[0] == fall.time for line in marks)
    texts = [t.get_text() for t in figure.axes[3].texts]
    assert any(t.startswith("fell") and fall.stage in t for t in texts), texts
    verdict = simulate_verdict(plan, scenario, disturbance=case)  # the same deterministic run
    row = _rollout_columns(verdict)
    assert row["rollout_cause"] == "fell" and verdict.disturbance == "shove"
    assert row["rollout_phase"] == fall.phase and row["rollout_stage"] == fall.stage
    assert row["rollout_failure_time"] == pytest.approx(fall.time)
    assert _rollout_columns(RolloutVerdict(True, True, False, ""))["rollout_phase"] == -1


def test_a_fall_names_the_link_pressing_on_a_world_body():
    """A tilted torso with the right shin on the ground: the fall names the shin and the ground."""
    scenario = scenarios.load("flat_walk")
    sim = Simulation()
    try:
        ground = sim.add_ground(friction=0.7)
        humanoid = Humanoid(sim, HumanoidSpec.from_robot(76.0, 0.9))
        spec = humanoid.spec
        base = np.array([0.0, 0.0, spec.hip_height + spec.torso_offset])
        tilt = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # 90 deg roll
        humanoid.reset_configuration(base, np.zeros(humanoid.n_joints), base_rotation=tilt)
        state = humanoid.read_state()
        shin = int(humanoid.limb_joints["right_leg"][3])
        end = humanoid.end_link["right_leg"]
        schedule = LimbSchedule([(0.0, 1.0, scenario.stances[0])], base)
        names = {body: name for name, body in sim.bodies.items()}
        monitor = RolloutMonitor(
            humanoid, schedule, names, 0.9, 0.1, 1.0, phase_starts=[0.0, 0.4, 1.0]
        )
        body = humanoid.body
        point = (0, body, ground, shin, -1, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0, 0, 1), 0.0, 20.0)
        planned = (
            0,
            body,
            ground,
            end,
            -1,
            (0.0, 0.0, 0.0),
            (0.0, 0.0, 0.0),
            (0, 0, 1),
            0.0,
            500.0,
        )
        monitor.observe(0.5, state, [point, planned], state.com)
        assert monitor.fell
        fall = next(e for e in monitor.events.values() if e.cause == "fell")
        assert fall.limb == sim.physics.getJointInfo(body, shin)[12].decode()
        assert fall.body == "ground" and fall.phase == 1
        assert "on ground" in fall.detail
    finally:
        sim.close()
