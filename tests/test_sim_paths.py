"""Limb paths of dcm_gym.sim.limbs: end points, smooth ends, straight approach, clearance.

The clearance truth is an independent closed form: the distance between the end box (an
oriented box) and a sphere, from the sphere centre clamped into the box frame, not PyBullet's
closest-point queries that the planner itself uses.
"""

import numpy as np
import pytest

pytest.importorskip("pybullet")

from dcm_gym.contacts import Contact  # noqa: E402
from dcm_gym.sim import Humanoid, HumanoidSpec, Simulation  # noqa: E402
from dcm_gym.sim.limbs import LimbPlanner, interpolate_rotation  # noqa: E402
from tests._seeds import seed_for  # noqa: E402


def _world(sphere_centre=None, radius=0.15):
    sim = Simulation()
    sim.add_ground()
    if sphere_centre is not None:
        sim.add_sphere("obstacle", sphere_centre, radius)
    humanoid = Humanoid(sim, HumanoidSpec.from_robot(76.0, 0.9))
    spec = humanoid.spec
    q = np.zeros(humanoid.n_joints)
    base = np.array([0.0, 0.0, spec.hip_height + spec.torso_offset])
    humanoid.reset_configuration(base, q)
    return sim, humanoid


def _box_sphere_distance(point, rotation, half, centre, radius):
    """Signed distance of an end box (contact-face centre ``point``) to a sphere."""
    box_centre = point + half[2] * rotation[:, 2]
    local = rotation.T @ (np.asarray(centre) - box_centre)
    clamped = np.clip(local, -half, half)
    return float(np.linalg.norm(local - clamped)) - radius


def _foot_contact(position):
    return Contact(position, np.eye(3), half_extents=(0.11, 0.05), friction=0.7, kind="foot")


def _sample(path, count=400):
    times = np.linspace(path.start, path.end, count)
    return times, [path.pose(t) for t in times]


def test_path_starts_at_the_limb_ends_in_the_target_and_approaches_along_the_normal():
    sim, humanoid = _world()
    try:
        state = humanoid.read_state()
        start, _ = humanoid.end_pose(state, "right_leg")
        origin = _foot_contact(start)
        target = _foot_contact([0.5, -0.1, 0.0])
        planner = LimbPlanner(sim, humanoid, approach=0.06)
        path = planner.plan("right_leg", state, 1.0, 1.8, target, origin, press_depth=0.004)
        p0, v0, r0 = path.pose(1.0)
        p1, v1, r1 = path.pose(1.8)
        np.testing.assert_allclose(p0, start, atol=1e-9)
        np.testing.assert_allclose(p1, [0.5, -0.1, -0.004], atol=1e-9)
        assert np.linalg.norm(v0) < 1e-3 and np.linalg.norm(v1) < 1e-3  # min-jerk ends
        np.testing.assert_allclose(r1, np.eye(3), atol=1e-9)
        # the last 6 cm run straight down the normal, above the target
        times, poses = _sample(path)
        late = [p for t, (p, _, _) in zip(times, poses, strict=True) if p[2] < 0.055 and t > 1.4]
        assert late and all(np.linalg.norm(p[:2] - [0.5, -0.1]) < 1e-6 for p in late)
        # the path clears the ground in its middle (the swing lifts the foot)
        middle = [p[2] for t, (p, _, _) in zip(times, poses, strict=True) if 1.25 < t < 1.55]
        assert min(middle) > 0.03
    finally:
        sim.close()


def test_path_over_the_hemisphere_keeps_its_clearance():
    centre, radius = np.array([0.33, -0.1, 0.0]), 0.15
    sim, humanoid = _world(centre, radius)
    try:
        state = humanoid.read_state()
        start, _ = humanoid.end_pose(state, "right_leg")
        origin = _foot_contact(start)
        target = _foot_contact([0.62, -0.1, 0.0])
        half = np.asarray(humanoid.limbs["right_leg"].end_half_extents)
        planner = LimbPlanner(sim, humanoid, clearance=0.05)
        path = planner.plan("right_leg", state, 0.0, 0.8, target, origin)
        assert path.clear
        _, poses = _sample(path, 800)
        distances = np.array(
            [_box_sphere_distance(p, r, half, centre, radius) for p, _, r in poses]
        )
        assert distances.min() > 0.0  # never touches the hemisphere
        shares = np.array([path.share(t) for t in np.linspace(0.0, 0.8, 800)])
        middle = (shares > 0.3) & (shares < 0.7)
        assert distances[middle].min() > 0.8 * 0.05  # full clearance in the middle (smoothing)
        # the obstacle is really in the way: without push-out the straight path hits it
        straight = LimbPlanner(sim, humanoid, clearance=0.05, iterations=0)
        unplanned = straight.plan("right_leg", state, 0.0, 0.8, target, origin)
        assert not unplanned.clear
        _, poses = _sample(unplanned, 800)
        assert min(_box_sphere_distance(p, r, half, centre, radius) for p, _, r in poses) < 0.0
    finally:
        sim.close()


def test_the_descent_after_the_hemisphere_keeps_room_for_a_lagging_foot():
    """A fast foot lags 2-4 cm behind and below its path while it comes down from the apex; the
    path must keep most of its clearance until the straight approach begins (6 cm above the
    target), not only in its middle (a heel that clipped the hemisphere in toro_hemisphere)."""
    centre, radius = np.array([0.33, -0.1, 0.0]), 0.15
    sim, humanoid = _world(centre, radius)
    try:
        state = humanoid.read_state()
        start, _ = humanoid.end_pose(state, "right_leg")
        target = _foot_contact([0.62, -0.1, 0.0])
        half = np.asarray(humanoid.limbs["right_leg"].end_half_extents)
        planner = LimbPlanner(sim, humanoid, clearance=0.05, approach=0.06)
        path = planner.plan("right_leg", state, 0.0, 0.8, target, _foot_contact(start))
        times, poses = _sample(path, 1600)
        points = np.array([p for p, _, _ in poses])
        shares = np.array([path.share(t) for t in times])
        descent = (shares > 0.5) & (points[:, 2] > 0.06 + 1e-6)
        distances = np.array(
            [_box_sphere_distance(p, r, half, centre, radius) for p, _, r in poses]
        )
        assert descent.sum() > 50
        assert distances[descent].min() > 0.75 * 0.05
    finally:
        sim.close()


def test_a_path_reported_clear_never_touches_the_obstacle():
    """Property: the planner's ``clear`` flag is truthful against the closed-form distance.

    Spheres of random place and size near the right foot's straight path; cases whose sphere
    covers the start or the target foot are drawn again. Every path reported clear is
    checked; in enough of the cases the straight path (no push-out) would hit the sphere, so
    that the planner had something to avoid.
    """
    seed = seed_for("sim_paths", 12)
    rng = np.random.default_rng(seed)
    counts = {"clear": 0, "blocked": 0, "in the way": 0, "redrawn": 0}
    target_position = np.array([0.65, -0.1, 0.0])
    while counts["clear"] + counts["blocked"] < 12:
        x, dy, radius = rng.uniform(0.15, 0.45), rng.uniform(-0.12, 0.12), rng.uniform(0.06, 0.16)
        centre = np.array([x, -0.1 + dy, 0.0])
        if np.linalg.norm(target_position - centre) < radius + 0.13:
            counts["redrawn"] += 1  # the sphere covers the target
            continue
        sim, humanoid = _world(centre, radius)
        try:
            state = humanoid.read_state()
            start, _ = humanoid.end_pose(state, "right_leg")
            half = np.asarray(humanoid.limbs["right_leg"].end_half_extents)
            if _box_sphere_distance(start, np.eye(3), half, centre, radius) < 0.02:
                counts["redrawn"] += 1  # the sphere covers the start foot: no path can leave
                continue
            planner = LimbPlanner(sim, humanoid)
            target = _foot_contact(target_position)
            path = planner.plan("right_leg", state, 0.0, 0.8, target, _foot_contact(start))
            _, poses = _sample(path, 500)
            worst = min(_box_sphere_distance(p, r, half, centre, radius) for p, _, r in poses)
            if path.clear:
                assert worst > -1e-3, (seed, x, dy, radius, worst)
                counts["clear"] += 1
            else:
                counts["blocked"] += 1
            straight = LimbPlanner(sim, humanoid, iterations=0)
            unplanned = straight.plan("right_leg", state, 0.0, 0.8, target, _foot_contact(start))
            _, poses = _sample(unplanned, 500)
            hit = min(_box_sphere_distance(p, r, half, centre, radius) for p, _, r in poses)
            counts["in the way"] += int(hit < 0.0)
        finally:
            sim.close()
    print(counts)
    assert counts["clear"] >= 6, f"seed {seed}: too few paths were clear (checked): {counts}"
    assert counts["in the way"] >= 2, f"seed {seed}: the spheres were rarely in the way: {counts}"
    assert counts["redrawn"] < 60, f"seed {seed}: {counts}"


def test_rotation_interpolation_reaches_the_target():
    angle = 2.5
    end = np.array(
        [[1.0, 0.0, 0.0], [0.0, np.cos(angle), -np.sin(angle)], [0.0, np.sin(angle), np.cos(angle)]]
    )
    np.testing.assert_allclose(interpolate_rotation(np.eye(3), end, 1.0), end, atol=1e-12)
    half = interpolate_rotation(np.eye(3), end, 0.5)
    np.testing.assert_allclose(half @ half, end, atol=1e-12)  # geodesic: two halves make it
