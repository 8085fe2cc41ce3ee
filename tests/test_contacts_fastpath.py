"""The cached wrench-polytope path against the piqp QP (34), and a flat-ground dynamic truth."""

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
    contact_wrench_generators,
    grasp_matrix,
    rotation_from_normal,
)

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


def _compare(wf, stance, x, w, name=""):
    fast = wf.dynamically_feasible_batch(x, stance, w)
    residual = np.array(
        [wf.distribute(xi, stance, wi).residual_norm for xi, wi in zip(x, w, strict=True)]
    )
    slow = residual <= wf.absolute_tolerance
    head = slice(0, 20)
    assert np.array_equal(
        slow[head], wf.dynamically_feasible_batch(x[head], stance, w[head], backend="qp")
    )
    bad = np.flatnonzero(fast != slow)
    # decisions may differ only inside the tolerance band around the boundary
    poly = wf.polytope(stance)
    lever = 1.0 + np.linalg.norm(x - poly.reference, axis=1)
    band = 10.0 * wf.absolute_tolerance * lever
    assert np.all(residual[bad] <= band[bad]), (name, residual[bad])
    return slow


@pytest.mark.parametrize("name", sorted(_stances()))
def test_fast_path_matches_piqp(name):
    stance = _stances()[name]
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    wf = WrenchFeasibility(ROBOT)
    x, w = _random_queries(stance, 200, rng)
    _compare(wf, stance, x, w, name)
    # wrenches made of random corner forces (some scaled past the force bounds), perturbed
    gens = [contact_wrench_generators(c) for c in stance]
    w_comb = np.zeros_like(w)
    for i in range(len(x)):
        local = []
        for c, g in zip(stance, gens, strict=True):
            lam = rng.exponential(1.0, g.shape[1]) * (rng.random(g.shape[1]) < 0.5)
            total = ROBOT.weight * rng.uniform(0.0, 1.0)
            if np.isfinite(c.max_normal_force):
                total = c.max_normal_force * rng.uniform(0.5, 1.2)
            local.append(g @ (lam * total / max(lam.sum(), 1e-9)))
        w_comb[i] = grasp_matrix(stance, x[i]) @ np.concatenate(local)
    w_comb += rng.normal(0.0, 0.25 * ROBOT.weight, w_comb.shape) * (rng.random((len(x), 1)) < 0.5)
    slow = _compare(wf, stance, x, w_comb, name)
    assert 0.05 < slow.mean() < 0.99
    # also wrenches of real CoM motions, eq. (37): many feasible points near the stance
    v = x + rng.normal(0.0, 0.03, x.shape)
    wv = com_wrench(x, v, ROBOT)
    _compare(wf, stance, x, wv, name)


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), count=st.integers(1, 3))
def test_fast_path_matches_piqp_random_stances(seed, count):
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
