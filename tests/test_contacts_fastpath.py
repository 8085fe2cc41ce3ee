"""The wrench-polytope path and the piqp QP (34), each against an independent truth.

- a corner-force LP written from the contact fields alone (tests/_references_lp.py: no
  generators, polytope or QP code of the package);
- a flat-ground dynamic truth (line of action through the VRP's projection).
"""

import warnings
import zlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from dcm_gym.contacts import (
    Contact,
    RobotModel,
    Stance,
    WrenchFeasibility,
    com_wrench,
    rotation_from_normal,
)
from tests._references_lp import classify, wrench_distance

I3 = np.eye(3)
ROBOT = RobotModel()
FOOT = (0.11, 0.05)


def _stances():
    c1 = Contact([0.0, -0.1, 0.0], I3, FOOT)
    c2 = Contact([0.0, 0.1, 0.0], I3, FOOT)
    hand = Contact.from_normal([0.25, 0.4, 0.9], [0, -0.3, 1], half_extents=(0.05, 0.05))
    c4 = Contact([0.62, -0.1, 0.0], I3, FOOT, max_normal_force=900.0)
    wall = Contact.from_normal([0.3, -0.5, 1.1], [0, 1, 0], kind="hand")  # point on a wall
    grip = Contact.from_normal([0.3, 0.5, 1.1], [0.2, -1, 0.3], kind="hand")
    bounded_hand = Contact.from_normal(
        [0.25, 0.4, 0.9], [0, 0, 1], half_extents=(0.04, 0.04), max_normal_force=250.0
    )
    return {
        "one_foot": Stance([c1]),
        "coplanar_feet": Stance([c1, c2]),
        "feet_hand": Stance([c1, c2, hand]),
        "hand_bounded_foot": Stance([c2, hand, c4]),
        "one_point": Stance([wall]),
        "two_points": Stance([wall, grip]),
        "foot_point": Stance([c1, wall]),
        "two_bounded": Stance([c2, bounded_hand, c4]),
        "collinear_points": Stance(
            [Contact([0.1 * i, 0.0, 0.0], I3, friction=0.5, kind="foot") for i in range(3)]
        ),
        "duplicate_feet": Stance([c1, c1, c2]),
    }


def _random_queries(stance, count, rng):
    center = stance.positions.mean(axis=0)
    x = center + rng.uniform([-0.4, -0.4, 0.4], [0.4, 0.4, 1.0], (count, 3))
    x[:, 2] = np.clip(x[:, 2], 0.3, None)
    scale = ROBOT.weight
    w = np.zeros((count, 6))
    w[:, 2] = scale * rng.uniform(0.0, 2.0, count)
    w[:, :2] = scale * rng.normal(0.0, 0.3, (count, 2))
    w[:, 3:] = scale * rng.normal(0.0, 0.05, (count, 3)) * (rng.random((count, 1)) < 0.5)
    return x, w


def _corner_force_wrenches(stance, x, rng):
    """CoM wrenches about x of random corner forces in the (square) friction pyramids.

    Written here from the contact fields: half of the tangential components sit on a pyramid
    face (|f_x| = mu f_z or |f_y| = mu f_z), some contacts are scaled past their force bound.
    """
    w = np.zeros((len(x), 6))
    for i in range(len(x)):
        for c in stance:
            R = np.asarray(c.rotation)
            if c.half_extents is None:
                local = np.zeros((1, 3))
            else:
                hx, hy = c.half_extents
                local = np.array([[hx, hy, 0], [-hx, hy, 0], [-hx, -hy, 0], [hx, -hy, 0]])
            fz = rng.exponential(1.0, len(local)) * (rng.random(len(local)) < 0.7)
            total = ROBOT.weight * rng.uniform(0.0, 1.0)
            if np.isfinite(c.max_normal_force):
                total = c.max_normal_force * rng.uniform(0.5, 1.2)
            fz *= total / max(fz.sum(), 1e-9)
            u = rng.uniform(-1.0, 1.0, (len(local), 2))
            u = np.where(rng.random(u.shape) < 0.5, np.sign(u), u)  # on a face
            forces = np.column_stack([c.friction * fz[:, None] * u, fz]) @ R.T
            points = c.position + local @ R.T
            w[i, :3] += forces.sum(axis=0)
            w[i, 3:] += np.cross(points - x[i], forces).sum(axis=0)
    return w


def _compare(wf, stance, x, w, name=""):
    """Both backends against the corner-force LP of tests/_references_lp.py.

    The LP's inf-norm distance t decides: the piqp path must accept t <= tol / sqrt(6) and reject
    t > tol; the polytope path (facet distance about its reference) must accept
    t <= tol / (sqrt(6) lever) and reject t > 10 tol lever. Returns the LP's clear verdicts.
    """
    tol = wf.absolute_tolerance
    distance = wrench_distance(stance, x, w, ROBOT.weight, wf.torque_scale)
    fast = wf.dynamically_feasible_batch(x, stance, w)
    slow = np.array(
        [wf.distribute(xi, stance, wi).residual_norm <= tol for xi, wi in zip(x, w, strict=True)]
    )
    yes, no = classify(distance, tol, band=1.0)
    assert np.all(slow[yes]) and not np.any(slow[no]), (name, distance[yes & ~slow])
    assert np.mean(yes | no) > 0.95, "too many queries in the undecided band"
    lever = 1.0 + np.linalg.norm(x - stance.positions.mean(axis=0), axis=1) / wf.torque_scale
    yes, no = classify(distance, tol, lever)
    assert np.all(fast[yes]), (name, distance[yes & ~fast])
    assert not np.any(fast[no]), (name, distance[no & fast])
    head = slice(0, 20)
    assert np.array_equal(
        slow[head], wf.dynamically_feasible_batch(x[head], stance, w[head], backend="qp")
    )
    return yes


@pytest.mark.parametrize("name", sorted(_stances()))
def test_fast_path_and_piqp_match_the_corner_force_lp(name):
    stance = _stances()[name]
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    wf = WrenchFeasibility(ROBOT)
    x, w = _random_queries(stance, 200, rng)
    _compare(wf, stance, x, w, name)
    # wrenches made of random corner forces (some scaled past the force bounds), perturbed
    w_comb = _corner_force_wrenches(stance, x, rng)
    w_comb += rng.normal(0.0, 0.25 * ROBOT.weight, w_comb.shape) * (rng.random((len(x), 1)) < 0.5)
    feasible = _compare(wf, stance, x, w_comb, name)
    assert 0.05 < feasible.mean() < 0.99
    # also wrenches of real CoM motions, eq. (37): many feasible points near the stance
    v = x + rng.normal(0.0, 0.03, x.shape)
    wv = com_wrench(x, v, ROBOT)
    _compare(wf, stance, x, wv, name)


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), count=st.integers(1, 3))
def test_fast_path_and_piqp_match_the_lp_on_random_stances(seed, count):
    rng = np.random.default_rng(seed)
    contacts = []
    for i in range(count):
        rot = Rotation.random(random_state=int(rng.integers(2**31))).as_matrix()
        tilt = rotation_from_normal(rot[:, 2] * [0.5, 0.5, 1.0] + [0, 0, 0.6])
        contacts.append(
            Contact(
                rng.uniform([-0.4, -0.4, 0.0], [0.4, 0.4, 1.0]),
                tilt,
                None if rng.random() < 0.3 else rng.uniform(0.02, 0.12, 2),
                friction=float(rng.uniform(0.3, 1.0)),
                max_normal_force=float(rng.uniform(300, 1500)) if i == 0 else np.inf,
            )
        )
    stance = Stance(contacts)
    wf = WrenchFeasibility(ROBOT)
    x, w = _random_queries(stance, 60, rng)
    _compare(wf, stance, x, w)


def _bounded_contacts(count):
    return [
        Contact([0, -0.1, 0], I3, FOOT, max_normal_force=800),
        Contact([0, 0.1, 0], I3, FOOT, max_normal_force=800),
        Contact([0.3, 0.3, 0.9], I3, (0.05, 0.05), max_normal_force=300, kind="hand"),
        Contact([0.3, -0.3, 0.9], I3, (0.05, 0.05), max_normal_force=300, kind="hand"),
    ][:count]


@pytest.mark.slow
def test_three_bounded_contacts_match_piqp():
    stance = Stance(_bounded_contacts(3))
    wf = WrenchFeasibility(ROBOT)
    x, w = _random_queries(stance, 300, np.random.default_rng(8))
    assert _compare(wf, stance, x, w).any()


def test_four_bounded_contacts_fall_back_to_piqp():
    contacts = _bounded_contacts(4)
    stance = Stance(contacts)
    wf = WrenchFeasibility(ROBOT)
    rng = np.random.default_rng(5)
    x, w = _random_queries(stance, 30, rng)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        got = wf.dynamically_feasible_batch(x, stance, w)
    assert any("piqp" in str(c.message) for c in caught)
    want = np.array([wf.dynamically_feasible(xi, stance, wi) for xi, wi in zip(x, w, strict=True)])
    assert np.array_equal(got, want)
    w = np.vstack([w, _corner_force_wrenches(stance, x, rng)])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        feasible = _compare(wf, stance, np.vstack([x, x]), w)
    assert 0.05 < feasible.mean() < 0.95


def _in_rectangle_union_hull(q, feet):
    """Point-in-convex-polygon for the hull of the two axis-aligned feet (plain half-planes)."""
    corners = []
    for c in feet:
        for sx in (1, -1):
            for sy in (1, -1):
                corners.append(c.position[:2] + [sx * FOOT[0], sy * FOOT[1]])
    corners = np.array(corners)
    xs, ys = corners[:, 0], corners[:, 1]
    return xs.min() <= q[0] <= xs.max() and ys.min() <= q[1] <= ys.max()


def test_flat_ground_line_of_action_through_vrp_projection():
    """NOTES.md: VRP at height dz, CoM at the same height: feasible iff the VRP's ground
    projection is in the support polygon and |q - v| <= mu dz per pyramid axis."""
    feet = Stance([Contact([0, -0.1, 0], I3, FOOT), Contact([0, 0.1, 0], I3, FOOT)])
    mu, dz = feet[0].friction, ROBOT.delta_z
    wf = WrenchFeasibility(ROBOT)
    rng = np.random.default_rng(21)
    v = np.column_stack([rng.uniform(-0.2, 0.2, 3000), rng.uniform(-0.25, 0.25, 3000)])
    v = np.column_stack([v, np.full(3000, dz)])
    q = v + np.column_stack([rng.uniform(-1, 1, (3000, 2)) * mu * dz * 1.3, np.zeros(3000)])
    got = wf.dynamically_feasible_batch(q, feet, com_wrench(q, v, ROBOT))
    for qi, vi, ok in zip(q, v, got, strict=True):
        support = _in_rectangle_union_hull(vi, feet)
        friction = abs(qi[0] - vi[0]) <= mu * dz and abs(qi[1] - vi[1]) <= mu * dz
        margin = min(
            abs(abs(vi[0]) - FOOT[0]),
            abs(abs(vi[1]) - 0.15),
            abs(abs(qi[0] - vi[0]) - mu * dz),
            abs(abs(qi[1] - vi[1]) - mu * dz),
        )
        if margin > 0.005:
            assert ok == (support and friction), (qi, vi)
    assert 0.1 < got.mean() < 0.9


def test_dynamic_violation_is_consistent_with_decisions():
    stance = _stances()["feet_hand"]
    wf = WrenchFeasibility(ROBOT)
    x, w = _random_queries(stance, 300, np.random.default_rng(4))
    margin = wf.dynamic_violation_batch(x, stance, w)
    assert np.all(np.isfinite(margin))
    ok = wf.dynamically_feasible_batch(x, stance, w)
    assert np.array_equal(ok, margin <= wf.absolute_tolerance)
    # well inside / well outside the polytope: the piqp residual gives the same verdict
    inside = np.flatnonzero(margin < -5.0)
    for i in inside[:20]:
        assert wf.distribute(x[i], stance, w[i]).residual_norm <= wf.absolute_tolerance
    outside = np.flatnonzero(margin > 5.0)
    for i in outside[:20]:
        assert wf.distribute(x[i], stance, w[i]).residual_norm > wf.absolute_tolerance
