"""PyBullet rollouts: standing, the flat-walk plan, an infeasible plan, determinism, bad input.

The truth here is PyBullet's contact physics: the CoM is measured from the simulated links and
every contact force comes from the contact solver, so a plan that cannot be realized falls.
"""

import types

import numpy as np
import pytest

pytest.importorskip("pybullet")

from dcm_gym import planning, scenarios  # noqa: E402
from dcm_gym.contacts import Contact, Stance  # noqa: E402
from dcm_gym.dcm import Trajectory  # noqa: E402
from dcm_gym.errors import InvalidArgumentError, NonFiniteError  # noqa: E402
from dcm_gym.sim import rollout_plan, simulate  # noqa: E402
from dcm_gym.timing import plan_durations  # noqa: E402


@pytest.fixture(scope="module")
def flat():
    return scenarios.load("flat_walk")


def _standing_scenario(flat):
    """The first (double-support) stance of flat_walk as a one-stance scenario."""
    return types.SimpleNamespace(
        name="stand", stances=[flat.stances[0]], robot=flat.robot, obstacles=[]
    )


def _stand_trajectory(robot, shift=(0.0, 0.0, 0.0), durations=(0.3, 0.6, 0.6)):
    x0 = np.array([0.0, 0.0, robot.delta_z])
    x1 = x0 + np.asarray(shift)
    V = np.array([x0, x0, x1, x1])
    return Trajectory(V, x1, x0, list(durations), robot.b, 5)


def test_stands_and_tracks_a_com_shift_in_double_support(flat):
    scenario = _standing_scenario(flat)
    trajectory = _stand_trajectory(flat.robot, shift=(0.02, 0.05, 0.0))
    record = simulate(
        scenario, trajectory, [(0.0, trajectory.duration, scenario.stances[0])], hold=0.6
    )
    assert not record.fell
    assert record.com_error_max < 0.02
    assert record.max_slip < 0.005
    # the CoM really moved (measured from PyBullet's links), and both feet stayed loaded
    assert record.com[-1, 1] == pytest.approx(0.05, abs=0.01)
    assert record.min_normal_force > 100.0
    weight = flat.robot.weight
    total = record.normal_forces["right_leg"] + record.normal_forces["left_leg"]
    assert np.median(total) == pytest.approx(weight, rel=0.05)


def test_flat_walk_plan_completes_without_fall(flat):
    plan = plan_durations(planning.initial_waypoints(flat), flat)
    record = rollout_plan(plan, flat, hold=0.3)
    assert not record.fell
    assert record.com_error_max < 0.05
    assert record.success
    # the robot walked: final CoM near the planned end, over the last stance
    assert record.com[-1, 0] == pytest.approx(plan.trajectory.com_waypoints[-1, 0], abs=0.05)
    assert record.max_unplanned_force < 50.0
    assert record.user_constraints == 0  # nothing fixes the robot to the world


def test_infeasible_plan_falls_or_diverges(flat):
    """VRPs far outside the support polygon: no contact forces can realize this motion."""
    scenario = _standing_scenario(flat)
    trajectory = _stand_trajectory(flat.robot, shift=(0.0, 0.35, 0.0), durations=(0.2, 0.4, 0.4))
    record = simulate(
        scenario, trajectory, [(0.0, trajectory.duration, scenario.stances[0])], hold=1.0
    )
    assert record.fell or record.com_error_max > 0.1
    assert not record.success


def test_same_seed_same_rollout_other_seed_differs(flat):
    scenario = _standing_scenario(flat)
    trajectory = _stand_trajectory(flat.robot, durations=(0.2, 0.2, 0.2))
    segments = [(0.0, trajectory.duration, scenario.stances[0])]
    a = simulate(scenario, trajectory, segments, hold=0.0, seed=7)
    b = simulate(scenario, trajectory, segments, hold=0.0, seed=7)
    c = simulate(scenario, trajectory, segments, hold=0.0, seed=8)
    np.testing.assert_array_equal(a.com, b.com)
    np.testing.assert_array_equal(a.normal_forces["left_leg"], b.normal_forces["left_leg"])
    assert not np.array_equal(a.com, c.com)


def test_frames_and_gif(flat, tmp_path):
    scenario = _standing_scenario(flat)
    trajectory = _stand_trajectory(flat.robot, durations=(0.05, 0.05, 0.05))
    record = simulate(
        scenario,
        trajectory,
        [(0.0, trajectory.duration, scenario.stances[0])],
        hold=0.0,
        frame_fps=20.0,
        frame_size=(32, 24),
    )
    assert len(record.frames) == 3
    assert record.frames[0].shape == (24, 32, 3) and record.frames[0].dtype == np.uint8
    assert record.save_gif(tmp_path / "r.gif").stat().st_size > 0
    assert record.plot(tmp_path / "r.png").stat().st_size > 0


# ---------------------------------------------------------------------- bad input
def test_trajectory_leaving_the_stances_is_rejected(flat):
    scenario = _standing_scenario(flat)
    trajectory = _stand_trajectory(flat.robot, shift=(1.5, 0.0, 0.0))
    with pytest.raises(InvalidArgumentError, match="reach"):
        simulate(scenario, trajectory, [(0.0, trajectory.duration, scenario.stances[0])])


def test_contact_missing_from_the_scenario_is_rejected(flat):
    scenario = _standing_scenario(flat)
    trajectory = _stand_trajectory(flat.robot)
    stray = Contact([0.3, 0.1, 0.0], np.eye(3), half_extents=(0.11, 0.05), name="stray")
    stance = Stance([*scenario.stances[0], stray])
    with pytest.raises(InvalidArgumentError, match="stray"):
        simulate(scenario, trajectory, [(0.0, trajectory.duration, stance)])


def test_three_feet_cannot_be_held(flat):
    stray = Contact([0.3, 0.1, 0.0], np.eye(3), half_extents=(0.11, 0.05), name="third")
    stance = Stance([*flat.stances[0], stray])
    scenario = types.SimpleNamespace(name="x", stances=[stance], robot=flat.robot, obstacles=[])
    trajectory = _stand_trajectory(flat.robot)
    with pytest.raises(InvalidArgumentError, match="no free foot limb"):
        simulate(scenario, trajectory, [(0.0, trajectory.duration, stance)])


def test_schedule_must_cover_the_trajectory(flat):
    scenario = _standing_scenario(flat)
    trajectory = _stand_trajectory(flat.robot)
    with pytest.raises(InvalidArgumentError, match="cover"):
        simulate(scenario, trajectory, [(0.0, 0.5, scenario.stances[0])])
    with pytest.raises(InvalidArgumentError, match="starts at"):
        simulate(
            scenario,
            trajectory,
            [(0.0, 0.5, scenario.stances[0]), (0.6, trajectory.duration, scenario.stances[0])],
        )


def test_non_finite_plans_are_rejected(flat):
    scenario = _standing_scenario(flat)
    trajectory = _stand_trajectory(flat.robot)
    with pytest.raises(NonFiniteError):
        simulate(scenario, trajectory, [(0.0, np.nan, scenario.stances[0])])
    broken = _stand_trajectory(flat.robot)
    broken.V = broken.V.copy()
    broken.V[1, 0] = np.inf
    with pytest.raises(NonFiniteError, match="V"):
        simulate(scenario, broken, [(0.0, broken.duration, scenario.stances[0])])
    with pytest.raises(ValueError):
        Trajectory(np.full((4, 3), np.nan), np.zeros(3), np.zeros(3), [0.3] * 3, 0.3, 5)


def test_wrong_time_constant_and_types_are_rejected(flat):
    scenario = _standing_scenario(flat)
    x0 = np.array([0.0, 0.0, 0.9])
    trajectory = Trajectory(np.array([x0, x0]), x0, x0, [0.5], 0.25, 5)
    with pytest.raises(InvalidArgumentError, match="time constant"):
        simulate(scenario, trajectory, [(0.0, 0.5, scenario.stances[0])])
    with pytest.raises(InvalidArgumentError, match="Trajectory"):
        simulate(scenario, "plan", [(0.0, 0.5, scenario.stances[0])])
    with pytest.raises(InvalidArgumentError, match="DurationPlan"):
        rollout_plan(object(), scenario)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 6, 11])
def test_generated_scenarios_roll_out(seed):
    """Seeded random multi-contact scenarios (hands on walls and supports, uneven steps)."""
    scenario = scenarios.generate(seed)
    plan = plan_durations(planning.initial_waypoints(scenario), scenario)
    record = rollout_plan(plan, scenario, hold=0.3)
    assert not record.fell
    assert record.success, record.summary()


@pytest.mark.slow
def test_a_torso_the_planner_predicts_on_a_rail_presses_on_it_in_pybullet():
    """random-3's rest VRPs with durations planned without the body: the single-foot stance's
    waypoint lies 7 cm past the foot towards a hand rail, where the full-size torso box cannot
    stand. The torso clearance (the body model the rollout planner uses) predicts the contact
    before any simulation, and PyBullet's contact physics then reports the torso on that rail;
    ``plan_for_rollout`` refuses such a plan rather than returning it."""
    from dcm_gym.errors import InfeasibleError
    from dcm_gym.sim.clearance import torso_clearance
    from dcm_gym.sim.executability import plan_for_rollout

    scenario = scenarios.generate(3)
    V = planning.initial_waypoints(scenario)
    plan = plan_durations(V, scenario)
    check = torso_clearance(scenario, margin=0.0)
    times = np.linspace(0.0, plan.trajectory.duration, 200)
    coms = plan.trajectory.sample(times).com
    clear = np.array(
        [check.clear(x, plan.stance_at(t))[0] for x, t in zip(coms, times, strict=True)]
    )
    assert not clear.all()  # predicted: the torso meets a solid
    record = rollout_plan(plan, scenario, hold=0.3)
    torso = [e for e in record.failures if e.cause == "unplanned contact" and e.limb == "torso"]
    assert torso and torso[0].value >= 50.0, record.summary()
    first_predicted = times[np.flatnonzero(~clear)[0]]
    assert torso[0].time >= first_predicted - 0.3  # not a contact from somewhere else
    try:
        safe = plan_for_rollout(V, scenario)
    except InfeasibleError:
        return  # no torso-clear durations for these waypoints: refused, with the planner's cause
    times = np.linspace(0.0, safe.trajectory.duration, 200)
    coms = safe.trajectory.sample(times).com
    check = torso_clearance(scenario, margin=safe.torso_margin)
    assert all(check.clear(x, safe.stance_at(t))[0] for x, t in zip(coms, times, strict=True))
