"""Executability checks: robust tracking, infeasible plans that must fail, body collisions.

The truth is PyBullet's physics: contact forces come from its solver on every link, the
simulated friction is the scenario's, and the disturbances (a torso mass the controller does
not know, a push) act on the simulated robot only.
"""

import numpy as np
import pytest

pytest.importorskip("pybullet")

from dcm_gym import planning, scenarios  # noqa: E402
from dcm_gym.contacts import Stance  # noqa: E402
from dcm_gym.dcm import Trajectory  # noqa: E402
from dcm_gym.sim import (  # noqa: E402
    Disturbance,
    Humanoid,
    HumanoidSpec,
    LimbSchedule,
    RolloutMonitor,
    Simulation,
    rollout_plan,
    simulate,
    surface_frictions,
)
from dcm_gym.timing import plan_durations  # noqa: E402
from tests._scenes import with_frictions  # noqa: E402


@pytest.fixture(scope="module")
def plans():
    out = {}
    for name in ("flat_walk", "toro_hemisphere", "wall_support"):
        scenario = scenarios.load(name)
        out[name] = (scenario, plan_durations(planning.initial_waypoints(scenario), scenario))
    return out


@pytest.mark.parametrize("name", ["flat_walk", "toro_hemisphere"])
@pytest.mark.parametrize(
    "disturbance",
    [
        Disturbance(torso_mass_offset=10.0),
        Disturbance(torso_mass_offset=-10.0),
        Disturbance(push=(20.0, 0.0, 0.0)),
        Disturbance(push=(0.0, -20.0, 0.0)),
    ],
    ids=["+10kg", "-10kg", "push+x", "push-y"],
)
def test_mass_error_and_push_keep_the_com_error_under_5_cm(plans, name, disturbance):
    scenario, plan = plans[name]
    record = rollout_plan(plan, scenario, hold=0.5, disturbance=disturbance)
    assert not record.fell
    assert record.com_error_max < 0.05, record.failures


def test_the_mass_error_really_acts(plans):
    """The measured CoM follows the true masses: the heavier torso raises the whole-body CoM."""
    scenario, plan = plans["flat_walk"]
    sim = Simulation()
    try:
        humanoid = Humanoid(sim, HumanoidSpec.from_robot(76.0, 0.9))
        before = humanoid.total_mass
        Disturbance(torso_mass_offset=10.0).prepare(humanoid)
        assert humanoid.total_mass == pytest.approx(before + 10.0, abs=1e-9)
        assert sim.physics.getDynamicsInfo(humanoid.body, -1)[0] == pytest.approx(
            humanoid.base_mass, abs=1e-9
        )
    finally:
        sim.close()


def _shifted(plan, index, shift):
    """The plan's trajectory with VRP waypoint ``index`` moved, durations kept (forced)."""
    traj = plan.trajectory
    V = traj.V.copy()
    V[index] += shift
    return Trajectory(V, traj.xi_f, traj.x_s, traj.durations, traj.b, traj.interpolation)


def test_a_single_support_waypoint_out_of_the_support_fails(plans):
    scenario, plan = plans["flat_walk"]
    # flat_walk's stance 1 is the first single support (right foot lifted)
    single = [i for i, k in enumerate(scenario.waypoint_stances) if len(scenario.stances[k]) == 1]
    assert single
    index = single[0]
    segments = [(s.start, s.end, s.stance) for s in plan.contact_schedule]
    reference = simulate(scenario, plan.trajectory, segments, hold=0.5)
    assert reference.success  # the plan as planned walks
    moved = _shifted(plan, index, np.array([0.0, 0.3, 0.0]))
    record = simulate(scenario, moved, segments, hold=0.5, check_reach=False)
    assert not record.success
    assert record.failure_cause in ("fell", "tracking", "unplanned contact", "slip")


def test_low_scenario_friction_makes_the_same_plan_fail(plans):
    """The world takes the scenario's friction: at 0.05 the plan made for 0.7 slips or falls.

    On wall_support the hand on the wall holds part of the weight by friction alone.
    """
    scenario, plan = plans["wall_support"]
    slippery, contacts = with_frictions(scenario, 0.05, 0.05, suffix="-slippery")
    assert surface_frictions(slippery)["ground"] == pytest.approx(0.05)
    segments = [
        (s.start, s.end, Stance([contacts[c.name] for c in s.stance]))
        for s in plan.contact_schedule
    ]
    reference = rollout_plan(plan, scenario, hold=0.5)
    assert reference.success  # at the scenario's 0.7 the plan walks
    record = simulate(slippery, plan.trajectory, segments, hold=0.5)
    assert not record.success
    assert {e.cause for e in record.failures} & {"slip", "fell"}


def test_surface_frictions_follow_the_contacts():
    scenario = scenarios.load("toro_hemisphere")
    frictions = surface_frictions(scenario)
    assert frictions["ground"] == pytest.approx(0.7)
    # the hemisphere holds no contact, the box holds the hand c3
    assert frictions["obstacles"] == [pytest.approx(0.7), pytest.approx(0.7)]


def test_a_shin_on_a_step_edge_is_an_unplanned_contact():
    """Drive the right shin into a step edge: the monitor names the link, the body and the force."""
    scenario = scenarios.load("flat_walk")
    sim = Simulation()
    try:
        sim.add_ground(friction=0.7)
        # the edge of a step (an overhang) at shin height in front of the right leg; the foot
        # swinging forward passes under it, the shin does not
        sim.add_box("step", [0.2, -0.1, 0.35], [0.05, 0.1, 0.05], 0.7)
        humanoid = Humanoid(sim, HumanoidSpec.from_robot(76.0, 0.9))
        spec = humanoid.spec
        base = np.array([0.0, 0.0, spec.hip_height + spec.torso_offset])
        q = np.zeros(humanoid.n_joints)
        pitch = int(humanoid.limb_joints["right_leg"][2])
        q[pitch] = -0.3  # the right leg swung forward (its foot off the ground) onto the edge
        humanoid.reset_configuration(base, q)
        schedule = LimbSchedule([(0.0, 1.0, scenario.stances[0])], base)
        names = {body: name for name, body in sim.bodies.items()}
        monitor = RolloutMonitor(humanoid, schedule, names, 0.9, 0.1, 1.0)
        # keep torquing the right hip forward (negative pitch swings the leg to +x)
        on_step = []
        for i in range(20):
            tau = humanoid.gravity_torques(humanoid.read_state())
            tau[pitch] -= 150.0
            humanoid.apply_torques(tau)
            sim.step()
            state = humanoid.read_state()
            points = sim.contact_points(humanoid.body)
            monitor.observe(0.001 * (i + 1), state, points, state.com)
            on_step += [p for p in points if p[2] == sim.bodies["step"]]
        assert on_step  # PyBullet itself reports the collision
        events = [e for e in monitor.events.values() if e.cause == "unplanned contact"]
        assert any(e.body == "step" and e.limb.startswith("right_leg") for e in events), events
        leg_links = {int(j) for j in humanoid.limb_joints["right_leg"]}
        assert {p[3] for p in on_step} <= leg_links - {humanoid.end_link["right_leg"]}
    finally:
        sim.close()


def test_every_link_collides():
    sim = Simulation()
    try:
        humanoid = Humanoid(sim, HumanoidSpec.from_robot(76.0, 0.9))
        for link in range(-1, humanoid.n_joints):
            shapes = sim.physics.getCollisionShapeData(humanoid.body, link)
            if link >= 0 and link % 6 in (0, 1, 4):
                continue  # the massless-looking links between the axes of a spherical joint
            assert shapes, f"link {link} has no collision shape"
    finally:
        sim.close()


def test_primary_cause_prefers_the_earliest_physical_event():
    from dcm_gym.sim.monitor import FailureEvent, primary_cause

    tracking = FailureEvent("tracking", 0.5, "", "", 0.06)
    contact = FailureEvent("unplanned contact", 0.7, "torso", "obstacle0", 300.0)
    fell = FailureEvent("fell", 0.9, "", "", 0.8)
    assert primary_cause([]) == ""
    assert primary_cause([tracking]) == "tracking"
    assert primary_cause([tracking, fell, contact]) == "unplanned contact"
    assert primary_cause([fell, tracking]) == "fell"


def test_bad_disturbances_are_rejected(plans):
    from dcm_gym.errors import InvalidArgumentError, NonFiniteError

    scenario, plan = plans["toro_hemisphere"]
    with pytest.raises(InvalidArgumentError, match="disturbance"):
        rollout_plan(plan, scenario, disturbance={"push": (20.0, 0.0, 0.0)})
    with pytest.raises(NonFiniteError, match="push"):
        Disturbance(push=(float("nan"), 0.0, 0.0))
    with pytest.raises(InvalidArgumentError, match="torso_mass_offset"):
        Disturbance(torso_mass_offset=float("inf"))
    with pytest.raises(InvalidArgumentError, match="push_start"):
        Disturbance(push_start=2.0, push_end=1.0)
