"""The torso-clearance box test against a linear program (issue 20, item 5: the fast path).

:func:`dcm_gym.sim.clearance._separation` gives, with precomputed separating axes, the gap of
an upright (axis-aligned) torso box and an oriented solid box (``>= margin``: apart by at least
margin). The reference is independent: the L-infinity distance between the two boxes and the
depth of their overlap, linear programs over a point in each box (scipy's HiGHS). Two convex
boxes are apart when the distance is > 0 and overlap when the depth is > 0 (touching boxes,
neither, are left out), and a separation by ``margin`` along a unit axis means a Euclidean
distance >= margin, hence an L-infinity distance >= margin / sqrt(3). The gap itself is bounded
by the same programs: at most the Euclidean distance (<= sqrt(3) times the L-infinity one) for
boxes apart, and at most ``-2 depth`` for boxes that still overlap when both shrink by
``depth``.
"""

from __future__ import annotations

import numpy as np
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog
from scipy.spatial.transform import Rotation

from dcm_gym.sim.clearance import _separating_axes, _separation
from dcm_gym.sim.world import Solid


def linf_distance(c1, h1, c2, h2, rot2) -> float:
    """min ||x - y||_inf over x in the axis-aligned box (c1, h1), y in the box (c2, h2, rot2).

    Variables x (3), u (3, y = c2 + rot2 u with |u| <= h2), s; minimise s.
    """
    # x - c2 - R u <= s, -(x - c2 - R u) <= s, |x - c1| <= h1, |u| <= h2
    A, b = [], []
    eye = np.eye(3)
    for sign in (1.0, -1.0):
        for i in range(3):
            A.append(np.concatenate([sign * eye[i], -sign * rot2[i], [-1.0]]))
            b.append(sign * c2[i])
    bounds = [(c1[i] - h1[i], c1[i] + h1[i]) for i in range(3)]
    bounds += [(-h2[i], h2[i]) for i in range(3)] + [(0.0, None)]
    res = linprog(np.r_[np.zeros(6), 1.0], A_ub=np.array(A), b_ub=np.array(b), bounds=bounds)
    assert res.status == 0
    return float(res.fun)


def overlap_depth(c1, h1, c2, h2, rot2) -> float:
    """max s with a point inside both boxes shrunk by s (> 0: their interiors overlap)."""
    # variables x (3), u (3), s; x - R u = c2; |x - c1| <= h1 - s; |u| <= h2 - s
    A, b = [], []
    eye = np.eye(3)
    for sign in (1.0, -1.0):
        for i in range(3):
            A.append(np.concatenate([sign * eye[i], np.zeros(3), [1.0]]))
            b.append(h1[i] + sign * c1[i])
            A.append(np.concatenate([np.zeros(3), sign * eye[i], [1.0]]))
            b.append(h2[i])
    A_eq = np.hstack([eye, -rot2, np.zeros((3, 1))])
    res = linprog(
        np.r_[np.zeros(6), -1.0],
        A_ub=np.array(A),
        b_ub=np.array(b),
        A_eq=A_eq,
        b_eq=c2,
        bounds=[(None, None)] * 7,
    )
    assert res.status == 0
    return float(-res.fun)


boxes = st.tuples(*[st.floats(0.02, 0.4)] * 3)
centres = st.tuples(*[st.floats(-0.8, 0.8)] * 3)
quats = st.tuples(*[st.floats(-1.0, 1.0)] * 4).filter(lambda q: np.linalg.norm(q) > 0.2)


@settings(max_examples=150, deadline=None)
@example(  # face to face, touching: left out by assume (the test's first failure)
    h1=(0.25, 0.25, 0.25),
    c1=(0.0, 0.0, 0.0),
    h2=(0.25, 0.25, 0.25),
    c2=(0.0, 0.0, 0.5),
    q=(0.0, 0.0, 0.0, 1.0),
    margin=0.0,
)
@given(h1=boxes, c1=centres, h2=boxes, c2=centres, q=quats, margin=st.sampled_from([0.0, 0.05]))
def test_separated_matches_the_lp_distance(h1, c1, h2, c2, q, margin):
    h1, c1, h2, c2 = (np.asarray(v, dtype=float) for v in (h1, c1, h2, c2))
    rot = Rotation.from_quat(q).as_matrix()
    solid = Solid("box", "box", c2, h2, 0.0, rot, 1.0)
    gap = float(_separation(c1[None], solid, _separating_axes(h1, solid))[0])
    separated = gap >= margin
    distance = linf_distance(c1, h1, c2, h2, rot)
    if margin == 0.0:  # touching boxes (distance 0, no overlap) count as separated
        depth = overlap_depth(c1, h1, c2, h2, rot)
        assume(distance > 1e-6 or depth > 1e-6)
        assert separated == (distance > 0.0), (distance, depth)
        if depth > 0.0:
            assert gap <= -2.0 * depth + 1e-9, (gap, depth)
    elif separated:
        assert distance >= margin / np.sqrt(3.0) - 1e-9
    if distance > 0.0:
        assert gap <= np.sqrt(3.0) * distance + 1e-9, (gap, distance)


def test_separation_is_batched_per_centre():
    """Each row of a batch is decided alone (the axes are shared, the centres are not)."""
    rng = np.random.default_rng(7)
    rot = Rotation.from_euler("xyz", [0.3, -0.5, 0.9]).as_matrix()
    solid = Solid("wall", "box", np.array([0.5, 0.0, 0.5]), np.array([0.1, 0.6, 0.5]), 0.0, rot, 1)
    half = np.array([0.15, 0.2, 0.25])
    axes = _separating_axes(half, solid)
    points = rng.uniform(-1.0, 1.5, size=(64, 3))
    batch = _separation(points, solid, axes) >= 0.0
    for point, decided in zip(points, batch, strict=True):
        assert decided == (linf_distance(point, half, solid.center, solid.half_extents, rot) > 0)
