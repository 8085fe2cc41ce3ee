"""The rollout success criteria, pinned: 5 cm CoM error, 50 N unplanned force, 2 cm slip.

``verdict.success`` is the monitor's own judgement, so it cannot tell whether a threshold was
loosened. Here the thresholds are written out as numbers, and each criterion is checked on a
raw :func:`dcm_gym.sim.simulate` record (no duration planner, no ``rollout_waypoints``) of a
short standing motion made to violate exactly that one criterion:

- a start 7 cm off the plan (a tracking error, nothing else);
- low world friction and a 50 N forward push (the feet slip, the CoM keeps up);
- a box beside the right arm and a CoM shift towards it (the arm presses on the box).

The record's fields are compared with measurements taken at the record's instants from
PyBullet's own link states and contact points (the whole-body CoM from the links' masses,
each link's normal force against each world body, the feet's tangential drift), and the
success flag must equal the conjunction of the written-out thresholds.
"""

from __future__ import annotations

import types

import numpy as np
import pytest

pytest.importorskip("pybullet")

from dcm_gym import scenarios  # noqa: E402
from dcm_gym.dcm import Trajectory  # noqa: E402
from dcm_gym.sim import Disturbance, monitor, simulate  # noqa: E402
from dcm_gym.sim.record import RolloutRecorder  # noqa: E402

COM_ERROR = 0.05  # m
UNPLANNED_FORCE = 50.0  # N
SLIP = 0.02  # m


def test_the_thresholds_are_the_documented_numbers():
    assert monitor.SUCCESS_COM_ERROR == COM_ERROR
    assert monitor.SUCCESS_UNPLANNED_FORCE == UNPLANNED_FORCE
    assert monitor.SUCCESS_SLIP == SLIP


def _success_by_the_numbers(record) -> bool:
    return (
        not record.fell
        and record.com_error_max < COM_ERROR
        and record.max_slip < SLIP
        and record.max_unplanned_force < UNPLANNED_FORCE
    )


# ----------------------------------------------------------------- the record's own verdict
def _record(com_error=0.0, slip=0.0, unplanned=0.0, fell=False):
    """A RolloutRecorder's record from two samples and a stand-in monitor with these maxima."""
    recorder = RolloutRecorder(["right_leg"], b=0.3, every=5, time_step=1e-3)
    for t in (0.0, 0.005):
        state = types.SimpleNamespace(com=np.array([com_error, 0.0, 0.9]), com_velocity=np.zeros(3))
        recorder.add_sample(t, state, np.array([0.0, 0.0, 0.9]), np.zeros(3), 0, {"right_leg": 1.0})
    stand_in = types.SimpleNamespace(
        min_normal_force=100.0,
        min_normal_force_contact="c",
        max_slip=slip,
        max_unplanned=unplanned,
        fell=fell,
        fall_time=0.005 if fell else None,
        finish=lambda times, errors: [],
    )
    return recorder.record(
        scenario="numbers", monitor=stand_in, weight=745.0, duration=0.005, user_constraints=0
    )


@pytest.mark.parametrize(
    ("fields", "success"),
    [
        ({}, True),
        ({"com_error": 0.0499}, True),
        ({"com_error": 0.0501}, False),
        ({"slip": 0.0199}, True),
        ({"slip": 0.0201}, False),
        ({"unplanned": 49.9}, True),
        ({"unplanned": 50.1}, False),
        ({"fell": True}, False),
    ],
)
def test_the_record_verdict_at_the_written_out_thresholds(fields, success):
    record = _record(**fields)
    assert record.com_error_max == pytest.approx(fields.get("com_error", 0.0), abs=1e-15)
    assert record.success is success


# ----------------------------------------------------------------- raw rollouts, measured
class _Probe:
    """Measurements at the record's instants, from PyBullet's links and contact points."""

    def __init__(self):
        self.times, self.com = [], []
        self.forces: dict[tuple[str, str], float] = {}  # (link, body) -> largest normal force
        self.feet: dict[str, list] = {"right_leg": [], "left_leg": []}

    def observe(self, hum, t):
        physics, body = hum.physics, hum.body
        masses = [physics.getDynamicsInfo(body, -1)[0]]
        points = [physics.getBasePositionAndOrientation(body)[0]]
        for j in range(physics.getNumJoints(body)):
            masses.append(physics.getDynamicsInfo(body, j)[0])
            points.append(physics.getLinkState(body, j, computeForwardKinematics=1)[0])
        masses = np.array(masses)
        self.times.append(t)
        self.com.append(masses @ np.array(points) / masses.sum())
        names = {-1: "torso"}
        names |= {
            j: physics.getJointInfo(body, j)[12].decode() for j in range(physics.getNumJoints(body))
        }
        worlds = {v: k for k, v in hum.sim.bodies.items()}
        feet = {hum.end_link[limb] for limb in self.feet}
        per_pair: dict[tuple[str, str], float] = {}
        for point in physics.getContactPoints(bodyA=body):
            if point[3] in feet and worlds.get(point[2]) == "ground":
                continue  # the planned contacts of a standing stance
            key = (names[point[3]], worlds.get(point[2], str(point[2])))
            per_pair[key] = per_pair.get(key, 0.0) + float(point[9])
        for key, force in per_pair.items():
            self.forces[key] = max(self.forces.get(key, 0.0), force)
        for limb, trace in self.feet.items():
            trace.append(np.array(physics.getLinkState(body, hum.end_link[limb])[0]))

    def largest_unplanned(self) -> float:
        return max(self.forces.values(), default=0.0)

    def foot_drift(self, after: float) -> float:
        """Largest horizontal displacement of a foot from where it was at ``after`` s, m."""
        times = np.array(self.times)
        start = int(np.searchsorted(times, after))
        drift = 0.0
        for trace in self.feet.values():
            xy = np.array(trace)[:, :2]
            drift = max(drift, float(np.max(np.linalg.norm(xy[start:] - xy[start], axis=1))))
        return drift


def _rollout(monkeypatch, shift=(0.0, 0.0, 0.0), obstacles=(), disturbance=None):
    flat = scenarios.load("flat_walk")
    scenario = types.SimpleNamespace(
        name="stand", stances=[flat.stances[0]], robot=flat.robot, obstacles=list(obstacles)
    )
    robot = flat.robot
    x0 = np.array([0.0, 0.0, robot.delta_z])
    x1 = x0 + np.asarray(shift)
    trajectory = Trajectory(np.array([x0, x0, x1, x1]), x1, x0, [0.2, 0.4, 0.4], robot.b, 5)
    probe = _Probe()
    observe = monitor.RolloutMonitor.observe

    def spy(self, t, *args, **kwargs):  # at the record's own instants, before the monitor
        probe.observe(self.humanoid, t)
        return observe(self, t, *args, **kwargs)

    monkeypatch.setattr(monitor.RolloutMonitor, "observe", spy)
    segments = [(0.0, trajectory.duration, scenario.stances[0])]
    record = simulate(
        scenario, trajectory, segments, hold=0.5, initial_offset_std=0.0, disturbance=disturbance
    )
    times = np.array(probe.times)
    during = trajectory.sample(np.minimum(times, trajectory.duration))
    # after the motion the DCM rests at its end and the CoM converges to it: x' = (xi - x) / b
    xi_end, x_end = during.dcm[-1], during.com[-1]
    decay = np.exp(-np.maximum(times - trajectory.duration, 0.0) / robot.b)[:, None]
    reference = np.where(
        (times > trajectory.duration)[:, None], xi_end + (x_end - xi_end) * decay, during.com
    )
    error = np.linalg.norm(np.array(probe.com) - reference, axis=1)
    return record, probe, error


def test_a_clean_stand_meets_every_criterion(monkeypatch):
    record, probe, error = _rollout(monkeypatch, shift=(0.02, 0.05, 0.0))
    assert record.com_error_max == pytest.approx(error.max(), abs=1e-9)
    assert record.com_error_max < 0.01
    assert probe.largest_unplanned() < 1.0 and record.max_unplanned_force < 1.0
    assert probe.foot_drift(after=0.3) < 0.002 and record.max_slip < 0.002
    assert not record.fell and record.success and _success_by_the_numbers(record)


def test_a_start_7_cm_off_the_plan_fails_on_tracking_alone(monkeypatch):
    offset = Disturbance(initial_com_offset=(0.07, 0.0, 0.0))
    record, probe, error = _rollout(monkeypatch, disturbance=offset)
    # the CoM error, measured from the links: 7 cm at the start, between the thresholds
    assert error[0] == pytest.approx(0.07, abs=0.005)
    assert record.com_error_max == pytest.approx(error.max(), abs=1e-9)
    assert COM_ERROR < record.com_error_max < 0.1
    assert probe.largest_unplanned() < UNPLANNED_FORCE and record.max_slip < SLIP
    assert not record.fell
    assert not record.success and _success_by_the_numbers(record) is False
    assert [e.cause for e in record.failures] == ["tracking"]


def test_feet_slipping_on_low_friction_fail_on_slip_alone(monkeypatch):
    push = Disturbance(friction_scale=0.1, push=(45.0, 0.0, 0.0), push_start=0.2, push_end=0.6)
    record, probe, error = _rollout(monkeypatch, disturbance=push)
    drift = probe.foot_drift(after=0.3)  # about 7 cm
    assert drift > 0.04 and record.max_slip > 0.04  # both twice the 2 cm and more
    assert record.max_slip == pytest.approx(drift, abs=0.01)
    assert record.com_error_max == pytest.approx(error.max(), abs=1e-9)
    assert record.com_error_max < COM_ERROR
    assert probe.largest_unplanned() < UNPLANNED_FORCE and not record.fell
    assert not record.success and _success_by_the_numbers(record) is False
    assert {e.cause for e in record.failures} == {"slip"}


@pytest.mark.parametrize(("box_y", "pressing"), [(-0.37, False), (-0.34, True)])
def test_an_arm_on_a_box_fails_on_unplanned_force_above_50_n(monkeypatch, box_y, pressing):
    box = {"type": "box", "center": [0.0, box_y, 0.95], "half_extents": [0.15, 0.05, 0.2]}
    record, probe, error = _rollout(monkeypatch, shift=(0.0, -0.05, 0.0), obstacles=[box])
    arm = {key: force for key, force in probe.forces.items() if "right_arm" in key[0]}
    assert arm and all(body == "obstacle0" for _, body in arm)  # only the right arm touches
    assert probe.largest_unplanned() == max(arm.values())
    # the light touch (about 3 N: the hanging hand's plate grazes the face 1 cm past the upper
    # arm's capsule) and the press (about 1.6 kN: the face 2.5 cm inside the upper arm) lie on
    # either side of 50 N
    assert (max(arm.values()) > 80.0) if pressing else (1.0 < max(arm.values()) < 30.0), arm
    assert record.max_unplanned_force == pytest.approx(max(arm.values()), rel=1e-9)
    assert record.com_error_max == pytest.approx(error.max(), abs=1e-9)
    assert record.com_error_max < COM_ERROR and record.max_slip < SLIP and not record.fell
    assert record.success is not pressing and _success_by_the_numbers(record) is not pressing
    if pressing:  # the failure names the link and the body
        [event] = [e for e in record.failures if e.cause == "unplanned contact"][:1]
        assert "right_arm" in event.limb and event.body == "obstacle0"
        assert event.value >= UNPLANNED_FORCE
