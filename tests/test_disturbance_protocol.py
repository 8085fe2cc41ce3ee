"""The disturbance protocol acts on the simulated world as specified, and only there.

Truths: Newton's law on a free body (a push of F for a time T changes its velocity by F T / m),
PyBullet's own read-back of masses and friction coefficients (``getDynamicsInfo``), the CoM
summed from PyBullet's link states, and the numbers of issue 20 for the ``standard`` protocol.
"""

import numpy as np
import pytest

pytest.importorskip("pybullet")

from dcm_gym import planning, scenarios  # noqa: E402
from dcm_gym.errors import InvalidArgumentError  # noqa: E402
from dcm_gym.sim import (  # noqa: E402
    PROTOCOLS,
    Disturbance,
    Humanoid,
    HumanoidSpec,
    Simulation,
    disturbances,
    simulate,
    world_solids,
)
from dcm_gym.sim import rollout as rollout_module  # noqa: E402
from dcm_gym.timing import plan_durations  # noqa: E402
from tests._scenes import with_frictions  # noqa: E402


class _FreeBody:
    """A free box in zero gravity, the ``physics``/``body`` pair a Disturbance pushes."""

    def __init__(self, mass: float) -> None:
        self.sim = Simulation(time_step=1e-3)
        self.physics = self.sim.physics
        self.physics.setGravity(0.0, 0.0, 0.0)
        shape = self.physics.createCollisionShape(3, halfExtents=[0.1, 0.1, 0.1])  # GEOM_BOX
        self.body = self.physics.createMultiBody(mass, shape, -1, [0.0, 0.0, 5.0])
        self.physics.changeDynamics(self.body, -1, linearDamping=0.0, angularDamping=0.0)

    def velocity(self) -> np.ndarray:
        return np.array(self.physics.getBaseVelocity(self.body)[0])


def test_a_push_gives_a_free_body_the_impulse_of_its_window():
    """60 N for 0.2 s from mid-motion on 2 kg: nothing before, then 12 N s = 6 m/s along +y."""
    mass, dt = 2.0, 1e-3
    case = Disturbance(push=(0.0, 60.0, 0.0), push_end=0.2, push_origin=0.5)
    window = case.for_motion(2.0)  # a 2 s motion: the window is [1.0, 1.2) s
    free = _FreeBody(mass)
    try:
        velocities = []
        for i in range(1500):
            window.apply(free, i * dt)
            free.sim.step()
            velocities.append(free.velocity())
        velocities = np.array(velocities)
        # before the window (steps 0..999 end at t <= 1.0 s) the body is at rest
        assert np.abs(velocities[:1000]).max() == 0.0
        # during it, a = F / m = 30 m/s^2: 10 steps in, v = 30 * 0.01 = 0.3 m/s
        assert velocities[1009, 1] == pytest.approx(0.3, rel=1e-9)
        # after it: exactly 200 steps of 60 N, v = 60 * 0.2 / 2 = 6 m/s, then constant
        np.testing.assert_allclose(velocities[1199:], [[0.0, 6.0, 0.0]] * 301, atol=1e-9)
        angular = np.array(free.physics.getBaseVelocity(free.body)[1])
        assert np.abs(angular).max() < 1e-12  # the push acts through the CoM
    finally:
        free.sim.close()


def test_a_constant_push_accelerates_a_free_body_by_f_over_m():
    mass, dt, steps = 3.0, 1e-3, 400
    free = _FreeBody(mass)
    try:
        push = Disturbance(push=(20.0, 0.0, 0.0))  # the whole rollout
        for i in range(steps):
            push.apply(free, i * dt)
            free.sim.step()
        # semi-implicit Euler: v = a t exactly, x = a dt^2 n (n + 1) / 2
        a = 20.0 / mass
        assert free.velocity()[0] == pytest.approx(a * steps * dt, rel=1e-9)
        x = free.physics.getBasePositionAndOrientation(free.body)[0][0]
        assert x == pytest.approx(a * dt**2 * steps * (steps + 1) / 2, rel=1e-9)
    finally:
        free.sim.close()


@pytest.mark.parametrize("offset", [-10.0, 10.0])
def test_the_mass_offset_changes_the_torso_mass_pybullet_simulates(offset):
    sim = Simulation()
    try:
        humanoid = Humanoid(sim, HumanoidSpec.from_robot(76.0, 0.9))
        before = sim.physics.getDynamicsInfo(humanoid.body, -1)[0]
        links = [sim.physics.getDynamicsInfo(humanoid.body, j)[0] for j in range(humanoid.n_joints)]
        Disturbance(torso_mass_offset=offset).prepare(humanoid)
        assert sim.physics.getDynamicsInfo(humanoid.body, -1)[0] == pytest.approx(before + offset)
        after = [sim.physics.getDynamicsInfo(humanoid.body, j)[0] for j in range(humanoid.n_joints)]
        assert after == links  # only the torso
        with pytest.raises(InvalidArgumentError, match="torso_mass_offset"):
            Disturbance(torso_mass_offset=-0.6 * before).prepare(humanoid)
    finally:
        sim.close()


def _pybullet_com(physics, body) -> np.ndarray:
    """Whole-body CoM from PyBullet's own masses and link CoM positions."""
    total = physics.getDynamicsInfo(body, -1)[0]
    moment = total * np.array(physics.getBasePositionAndOrientation(body)[0])
    for j in range(physics.getNumJoints(body)):
        mass = physics.getDynamicsInfo(body, j)[0]
        position = physics.getLinkState(body, j, computeForwardKinematics=True)[0]
        total += mass
        moment += mass * np.array(position)
    return moment / total


def test_simulate_applies_mass_friction_offset_and_window_to_the_world(monkeypatch):
    """What ``simulate`` builds under a disturbance, read back from PyBullet before step one."""
    # wall_support: the ground under the feet, a plate on the wall under the hand
    scenario, _ = with_frictions(scenarios.load("wall_support"), foot=0.6, hand=0.9)
    plan = plan_durations(planning.initial_waypoints(scenario), scenario)
    seen = {}

    def capture(sim, humanoid, controller, settings):
        physics = sim.physics
        seen["torso"] = physics.getDynamicsInfo(humanoid.body, -1)[0]
        seen["friction"] = {n: physics.getDynamicsInfo(b, -1)[1] for n, b in sim.bodies.items()}
        seen["end"] = [
            physics.getDynamicsInfo(humanoid.body, humanoid.end_link[limb])[1]
            for limb in humanoid.limbs
        ]
        seen["com"] = _pybullet_com(physics, humanoid.body)
        seen["window"] = (settings.disturbance.push_start, settings.disturbance.push_end)
        return "captured"

    monkeypatch.setattr(rollout_module, "_run", capture)
    segments = [(s.start, s.end, s.stance) for s in plan.contact_schedule]
    case = Disturbance(
        torso_mass_offset=10.0,
        push=(0.0, 60.0, 0.0),
        push_end=0.2,
        push_origin=0.5,
        friction_scale=0.8,
        initial_com_offset=(0.015, -0.01, 0.0),
    )
    assert simulate(scenario, plan.trajectory, segments, disturbance=case, initial_offset_std=0.0)
    nominal = Simulation()
    try:
        torso = nominal.physics.getDynamicsInfo(
            Humanoid(nominal, HumanoidSpec.for_scenario(scenario)).body, -1
        )[0]
    finally:
        nominal.close()
    assert seen["torso"] == pytest.approx(torso + 10.0)
    # every surface: 0.8 times the friction of the scenario contacts made on it
    assert seen["friction"]["ground"] == pytest.approx(0.8 * 0.6)
    supports = [s.name for s in world_solids(scenario) if s.name.startswith("support")]
    assert len(supports) == 1 and seen["friction"][supports[0]] == pytest.approx(0.8 * 0.9)
    for solid in world_solids(scenario):  # the scenario's friction, kept by the plan
        assert seen["friction"][solid.name] == pytest.approx(0.8 * solid.friction)
    solids = {solid.name for solid in world_solids(scenario)}
    assert set(seen["friction"]) == {"ground", "humanoid"} | solids
    assert seen["end"] == [1.0] * 4  # Bullet multiplies: the contact's friction is the world's
    start = plan.trajectory.com_waypoints[0]
    np.testing.assert_allclose(seen["com"] - start, [0.015, -0.01, 0.0], atol=2e-4)
    half = 0.5 * plan.trajectory.duration
    assert seen["window"] == pytest.approx((half, half + 0.2))


def test_the_standard_protocol_is_the_one_of_issue_20():
    assert "standard" in PROTOCOLS
    cases = {case.name: case for case in disturbances("standard", seed=0)}
    assert len(cases) == 9
    assert cases["mass-10kg"].torso_mass_offset == -10.0
    assert cases["mass+10kg"].torso_mass_offset == 10.0
    lateral, frontal = cases["push-lateral-20N"], cases["push-frontal-20N"]
    assert lateral.push == (0.0, 20.0, 0.0) and frontal.push == (20.0, 0.0, 0.0)
    for push in (lateral, frontal):  # over the whole motion
        assert push.push_start == 0.0 and push.push_end == float("inf")
    impulse = cases["impulse-lateral-60N"].for_motion(3.0)
    assert np.linalg.norm(impulse.push) == 60.0
    assert (impulse.push_start, impulse.push_end) == pytest.approx((1.5, 1.7))
    assert cases["friction-x0.8"].friction_scale == 0.8
    offsets = [cases[f"com-offset-{k}"].initial_com_offset for k in (1, 2, 3)]
    for offset in offsets:
        assert offset[2] == 0.0 and 0.01 <= np.linalg.norm(offset) <= 0.02
    assert len({tuple(o) for o in offsets}) == 3
    # only the disturbance each case names
    plain = Disturbance()
    for name, case in cases.items():
        changed = {
            field
            for field in ("torso_mass_offset", "push", "friction_scale", "initial_com_offset")
            if getattr(case, field) != getattr(plain, field)
        }
        assert len(changed) == 1, (name, changed)


def test_the_protocol_is_deterministic_for_a_seed():
    assert disturbances("standard", seed=7) == disturbances("standard", seed=7)
    other = disturbances("standard", seed=8)
    assert other != disturbances("standard", seed=7)
    assert other[:6] == disturbances("standard", seed=7)[:6]  # only the offsets are drawn


def test_bad_protocols_and_disturbances_are_rejected():
    with pytest.raises(InvalidArgumentError, match="protocol.*'gentle'.*standard"):
        disturbances("gentle")
    with pytest.raises(InvalidArgumentError, match="seed"):
        disturbances("standard", seed=-1)
    with pytest.raises(InvalidArgumentError, match="friction_scale"):
        Disturbance(friction_scale=0.0)
    with pytest.raises(InvalidArgumentError, match="friction_scale"):
        Disturbance(friction_scale=float("nan"))
    with pytest.raises(InvalidArgumentError, match="initial_com_offset"):
        Disturbance(initial_com_offset=(0.2, 0.0, 0.0))
    with pytest.raises(InvalidArgumentError, match="initial_com_offset"):
        Disturbance(initial_com_offset=(0.0, float("inf"), 0.0))
    with pytest.raises(InvalidArgumentError, match="push_origin"):
        Disturbance(push_origin=1.5)
    with pytest.raises(InvalidArgumentError, match="push_start"):
        Disturbance(push_start=-0.1)
