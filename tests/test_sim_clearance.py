"""Torso clearance (dcm_gym.sim.clearance) against PyBullet's own collision detection.

The truth is PyBullet: the humanoid's torso link placed at the CoM's standing offset and its
closest points to the world's bodies, built by ``build_world`` from the same scenario.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("pybullet")

from dcm_gym import planning, scenarios  # noqa: E402
from dcm_gym.errors import OutOfRangeError  # noqa: E402
from dcm_gym.sim import (  # noqa: E402
    Humanoid,
    Simulation,
    build_world,
    plan_for_rollout,
    torso_clearance,
    world_solids,
)
from dcm_gym.sim.clearance import TorsoClearance  # noqa: E402
from dcm_gym.sim.executability import TORSO_MARGIN, TORSO_MARGINS  # noqa: E402
from dcm_gym.sim.world import Solid  # noqa: E402
from dcm_gym.timing import plan_durations  # noqa: E402


@pytest.fixture(scope="module")
def world():
    """A development scene (dcm_gym.scenarios.splits) with rails/walls and a tilted-hand
    support plate, in PyBullet."""
    scenario = scenarios.load("random-1000022")
    clearance = torso_clearance(scenario, margin=0.0)
    sim = Simulation()
    build_world(sim, scenario)
    humanoid = Humanoid(sim, clearance.spec)
    yield scenario, clearance, sim, humanoid
    sim.close()


def _pybullet_distance(sim, humanoid, clearance, com) -> float:
    """Signed distance of the torso link to the world with the robot standing, its CoM at com.

    The CoM is PyBullet's (link masses and positions), not the clearance model's offset.
    """
    q = np.zeros(humanoid.n_joints)
    humanoid.reset_configuration(np.zeros(3), q)
    base = np.asarray(com) - humanoid.read_state().com  # the standing pose translates rigidly
    humanoid.reset_configuration(base, q)
    best = np.inf
    for name, body in sim.bodies.items():
        if body == humanoid.body or name == "ground":
            continue
        for point in sim.physics.getClosestPoints(humanoid.body, body, 0.3, linkIndexA=-1):
            best = min(best, point[8])
    return best


def test_world_solids_are_the_bodies_pybullet_gets(world):
    scenario, _, sim, _ = world
    names = {s.name for s in world_solids(scenario)}
    assert names == {n for n in sim.bodies if n not in ("ground", "humanoid")}
    assert any(n.startswith("support") for n in names)  # a rotated support plate is checked too


def test_clear_agrees_with_pybullet(world):
    """CoM points around the one that puts the torso's CoM on the rail's inner top edge.

    Points within PyBullet's contact margin of the boundary are not judged; the others must
    agree, and both sides (clear and colliding) must be met among them.
    """
    scenario, clearance, sim, humanoid = world
    rail = next(s for s in world_solids(scenario) if s.name == "obstacle0")
    edge = rail.center + [
        0.0,
        -np.sign(rail.center[1]) * rail.half_extents[1],
        rail.half_extents[2],
    ]
    verdicts = {"clear": 0, "colliding": 0, "on the boundary": 0}

    @settings(max_examples=60, deadline=None, derandomize=True)
    @given(st.floats(-0.2, 0.2), st.floats(-0.4, 0.4), st.floats(-0.35, 0.35))
    def check(dx, dy, dz):
        com = edge + np.array([dx, dy, dz]) - [0.0, 0.0, 0.05]
        distance = _pybullet_distance(sim, humanoid, clearance, com)
        if abs(distance) < 0.005:
            verdicts["on the boundary"] += 1  # within PyBullet's contact margin
            return
        assert bool(clearance.clear(com)[0]) == (distance > 0.0), (dx, dy, dz, distance)
        verdicts["clear" if distance > 0.0 else "colliding"] += 1

    check()
    assert verdicts["clear"] >= 5 and verdicts["colliding"] >= 5, verdicts  # 20 and 40 here


def test_points_known_to_collide_and_to_be_clear(world):
    scenario, clearance, sim, humanoid = world
    rail = next(s for s in world_solids(scenario) if s.name == "obstacle0")
    inside = rail.center - clearance.boxes[0][0]  # the torso box centred in the rail
    assert not clearance.clear(inside)[0]  # the torso centred in the rail
    assert _pybullet_distance(sim, humanoid, clearance, inside) < 0.0
    far = np.array([-2.0, 0.0, 0.9])
    assert clearance.clear(far)[0] and _pybullet_distance(sim, humanoid, clearance, far) > 0.0


def test_margin_must_be_nonnegative(world):
    _, clearance, _, _ = world
    with pytest.raises(OutOfRangeError, match="margin"):
        TorsoClearance(clearance.spec, [], margin=-0.01)


def test_the_rollout_planner_keeps_the_torso_clear():
    """A placement whose CoM path puts the torso into a hand rail: plain durations exist, but
    with the torso check the planner finds durations with a clear torso. No durations keep
    the first (3 cm) margin here, so the planner must fall back to the next one, not to the
    bare no-overlap margin that leaves the torso grazing the rail in PyBullet."""
    # the first held-out scene (of 50; a development scene, dcm_gym.scenarios.splits) whose
    # Nelder-Mead plan does so with the full-size torso box, the torso placed by the stance's
    # limbs (random-1000025 did with the slimmed chest; with the full box no durations clear it)
    scenario = scenarios.load("random-1000009")
    V = planning.nelder_mead(scenario, max_iterations=200).V
    plain = plan_durations(V, scenario)
    check = torso_clearance(scenario, margin=TORSO_MARGIN)

    def clear(plan, count):
        times = np.linspace(0.0, plan.trajectory.duration, count)
        samples = plan.trajectory.sample(times).com
        ok = [check.clear(x, plan.stance_at(t))[0] for x, t in zip(samples, times, strict=True)]
        return np.array(ok), samples, times

    assert not np.all(clear(plain, 400)[0])  # the plain plan's torso meets the rail
    plan = plan_for_rollout(V, scenario)
    assert plan.torso_margin in TORSO_MARGINS and 0.0 < plan.torso_margin < TORSO_MARGINS[0]
    ok, samples, times = clear(plan, 200)
    assert np.all(ok)
    # the truth: PyBullet's distance of the torso link to the world, the robot posed by IK
    # with its limbs on the stance's contacts and its CoM at each sampled CoM
    from dcm_gym.sim.schedule import LimbSchedule, schedule_from_switch_times
    from dcm_gym.sim.start import initial_pose

    sim = Simulation()
    try:
        build_world(sim, scenario)
        humanoid = Humanoid(sim, check.spec)
        distance = np.inf
        for com, t in zip(samples[::4], times[::4], strict=True):
            stance = plan.stance_at(t)
            schedule = LimbSchedule(schedule_from_switch_times([stance], [], 1.0), com)
            initial_pose(humanoid, schedule, com)
            for name, body in sim.bodies.items():
                if body == humanoid.body or name == "ground":
                    continue
                for point in sim.physics.getClosestPoints(humanoid.body, body, 0.3, linkIndexA=-1):
                    distance = min(distance, point[8])
    finally:
        sim.close()
    assert distance > 0.012  # at least 1.5 cm, less 3 mm for PyBullet's contact margin


def test_margins_must_be_nonnegative_numbers():
    scenario = scenarios.load("flat_walk")
    V = planning.initial_waypoints(scenario)
    for bad in (-0.01, (0.03, -0.01), (), "x"):
        with pytest.raises(OutOfRangeError, match="body_clearance"):
            plan_for_rollout(V, scenario, body_clearance=bad)


def _flip(predicate, lo: float, hi: float, steps: int = 30) -> float:
    """Bisection of the value where a boolean predicate changes between lo and hi."""
    low = predicate(lo)
    assert predicate(hi) != low
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        if predicate(mid) == low:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def test_the_torso_meets_the_rail_at_the_height_pybullet_says(world):
    """Lowering the CoM beside the rail: the torso box (the full inertial box) reaches the
    rail's top at one CoM height; the model and PyBullet must put it at the same height
    (within 3 mm)."""
    scenario, clearance, sim, humanoid = world
    rail = next(s for s in world_solids(scenario) if s.name == "obstacle0")
    side = -np.sign(rail.center[1])
    edge = rail.center + [0.0, side * rail.half_extents[1], rail.half_extents[2]]
    ((_, half),) = clearance.boxes
    # a lateral offset at which the torso overlaps the rail in y by half its half width
    y = edge[1] + side * 0.5 * half[1]

    def com(dz):
        return np.array([rail.center[0], y, edge[2] + dz])

    truth = _flip(lambda dz: _pybullet_distance(sim, humanoid, clearance, com(dz)) > 0.0, -0.2, 0.3)
    model = _flip(lambda dz: bool(clearance.clear(com(dz))[0]), -0.2, 0.3)
    assert abs(truth - model) < 0.003


def test_the_head_meets_an_overhang_at_the_height_pybullet_says():
    """Raising the CoM under a box overhang: the head (on top of the torso box) touches it
    first; the model and PyBullet put that touch at the same CoM height (within 3 mm)."""
    spec = torso_clearance(scenarios.load("flat_walk")).spec
    overhang = Solid(
        "overhang",
        "box",
        np.array([0.05, 0.0, 2.0]),
        np.array([0.3, 0.5, 0.05]),
        0.0,
        np.eye(3),
        1.0,
    )
    clearance = TorsoClearance(spec, [overhang], margin=0.0)
    sim = Simulation()
    try:
        sim.add_box("overhang", overhang.center, overhang.half_extents)
        humanoid = Humanoid(sim, spec)

        def com(dz):
            return np.array([0.0, 0.0, 1.2 + dz])

        truth = _flip(
            lambda dz: _pybullet_distance(sim, humanoid, clearance, com(dz)) > 0.0, 0.6, -0.2
        )
        model = _flip(lambda dz: bool(clearance.clear(com(dz))[0]), 0.6, -0.2)
    finally:
        sim.close()
    assert abs(truth - model) < 0.003
    # the head, not the torso box, met it: the box's top is still 10 cm below the overhang
    ((offset, half),) = clearance.boxes
    assert 1.2 + model + offset[2] + half[2] < overhang.center[2] - overhang.half_extents[2] - 0.1


@pytest.mark.parametrize("name", ["random-3", "toro_hemisphere"])
def test_the_torso_offset_of_a_stance_is_pybullets(name):
    """With its limbs on a stance's contacts, the torso sits where PyBullet's whole-body CoM
    puts it: the robot posed by IK (``initial_pose``, the rollout's start) with its CoM at each
    planned CoM waypoint, the torso link's position less PyBullet's mass-weighted CoM agrees
    with the model's within 1 mm; the standing offset misses it by more than 5 mm somewhere
    (an arm on a wall or rail carries its mass away from the torso)."""
    from dcm_gym.sim.schedule import LimbSchedule, schedule_from_switch_times
    from dcm_gym.sim.start import initial_pose

    scenario = scenarios.load(name)
    clearance = torso_clearance(scenario, margin=0.0)
    plan = plan_durations(planning.initial_waypoints(scenario), scenario)
    com_waypoints = plan.trajectory.com_waypoints
    sim = Simulation()
    errors, standing = [], []
    try:
        humanoid = Humanoid(sim, clearance.spec)
        for com, index in zip(com_waypoints, scenario.waypoint_stances, strict=True):
            stance = scenario.stances[index]
            schedule = LimbSchedule(schedule_from_switch_times([stance], [], 1.0), com)
            initial_pose(humanoid, schedule, com)
            state = humanoid.read_state()
            np.testing.assert_allclose(state.com, com, atol=1e-4)
            truth = state.base_position
            model = clearance.torso_positions(com, stance)[0]
            errors.append(float(np.linalg.norm(model - truth)))
            standing.append(float(np.linalg.norm(com + clearance.lift - truth)))
    finally:
        sim.close()
    assert max(errors) < 0.001, errors
    assert max(standing) > 0.005, standing


@settings(max_examples=60, deadline=None)
@given(
    point=st.lists(st.floats(-0.6, 0.6), min_size=3, max_size=3),
    half=st.lists(st.floats(0.02, 0.3), min_size=3, max_size=3),
    angles=st.lists(st.floats(-np.pi, np.pi), min_size=3, max_size=3),
)
def test_box_distance_is_the_distance_to_the_nearest_point_of_the_box(point, half, angles):
    """Against brute force: the nearest of a dense grid over the rotated box's volume."""
    from scipy.spatial.transform import Rotation

    from dcm_gym.sim.world import box_distance

    rotation = Rotation.from_euler("xyz", angles).as_matrix()
    centre = np.array([0.1, -0.2, 0.3])
    half = np.asarray(half)
    grid = np.stack(np.meshgrid(*[np.linspace(-1.0, 1.0, 41)] * 3, indexing="ij"), -1)
    box_points = centre + (grid.reshape(-1, 3) * half) @ rotation.T
    brute = float(np.min(np.linalg.norm(box_points - np.asarray(point), axis=1)))
    spacing = float(np.linalg.norm(half / 20.0))  # a grid cell's diagonal
    distance = float(box_distance(point, centre, half, rotation))
    assert distance <= brute + 1e-12
    assert distance >= brute - 0.5 * spacing - 1e-12
    inside = np.all(np.abs((np.asarray(point) - centre) @ rotation) <= half)
    assert (distance == 0.0) == bool(inside)
