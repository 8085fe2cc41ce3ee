"""Static equilibrium: dynamic feasibility vs a linear program written plainly with linprog.

Truth: corner forces ``f_ij`` (contact frame) with ``|f_x|, |f_y| <= mu f_z``, ``f_z >= 0``,
summing to the gravity compensation force with zero moment about the CoM. The static region of
CoMs is a vertical prism; points within 5 mm (horizontally) of its boundary may differ.
"""

import functools
import math

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.optimize import linprog

from dcm_gym.contacts import Contact, RobotModel, Stance, WrenchFeasibility, rotation_from_normal

I3 = np.eye(3)
ROBOT = RobotModel()
BAND = 0.005  # m
PRESOLVE = False


def _corner_points(contact):
    c, r = contact.position, contact.rotation
    if contact.half_extents is None:
        return [c]
    hx, hy = contact.half_extents
    out = []
    for sx in (1, -1):
        for sy in (1, -1):
            out.append(c + r @ np.array([sx * hx, sy * hy, 0.0]))
    return out


def _corner_blocks(stance, x):
    """Equality block (6, 3n) and pyramid rows (5n, 3n) of the static LP at CoM x."""
    cols, rows = [], []
    for contact in stance:
        mu, r = contact.friction, contact.rotation
        for p in _corner_points(contact):
            block = np.zeros((6, 3))
            block[:3] = r  # local force (fx, fy, fz) of this corner -> world force
            ax, ay, az = p - x
            block[3:] = np.array([[0.0, -az, ay], [az, 0.0, -ax], [-ay, ax, 0.0]]) @ r
            cols.append(block)
            rows.append(
                np.array([[1, 0, -mu], [-1, 0, -mu], [0, 1, -mu], [0, -1, -mu], [0, 0, -1]])
            )
    return np.hstack(cols), sp.block_diag(rows)


def static_lp(stance, x):
    """True if corner forces in friction pyramids hold the robot statically at CoM x."""
    a_eq, a_ub = _corner_blocks(stance, x)
    res = linprog(
        np.zeros(a_eq.shape[1]),
        A_ub=a_ub,
        b_ub=np.zeros(a_ub.shape[0]),
        A_eq=a_eq,
        b_eq=np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]),  # weight normalized to 1
        bounds=(None, None),
        method="highs",
    )
    assert res.status in (0, 2), res.message
    return res.status == 0


def static_lp_batch(stance, points, chunk=20, method="highs-ds"):
    """static_lp for many CoMs at once: one LP per chunk with an L1 slack per CoM.

    The blocks are independent, so minimizing the summed slack minimizes each CoM's slack;
    a CoM is statically feasible iff its slack is zero.
    """
    out = []
    for start in range(0, len(points), chunk):
        pts = points[start : start + chunk]
        eqs, ubs = zip(*(_corner_blocks(stance, x) for x in pts), strict=True)
        k, m = len(pts), eqs[0].shape[1]
        a_eq = sp.hstack([sp.block_diag(eqs), sp.eye(6 * k), -sp.eye(6 * k)]).tocsc()
        a_ub = sp.hstack([sp.block_diag(ubs), sp.csr_matrix((5 * m // 3 * k, 12 * k))])
        b_eq = np.tile([0.0, 0.0, 1.0, 0.0, 0.0, 0.0], k)
        cost = np.concatenate([np.zeros(m * k), np.ones(12 * k)])
        bounds = [(None, None)] * (m * k) + [(0, None)] * (12 * k)
        res = linprog(
            cost,
            A_ub=a_ub,
            b_ub=np.zeros(a_ub.shape[0]),
            A_eq=a_eq,
            b_eq=b_eq,
            bounds=bounds,
            method=method,
            options={"presolve": PRESOLVE},
        )
        assert res.status == 0, res.message
        slack = res.x[m * k :].reshape(2, k, 6).sum(axis=(0, 2))
        out.append(slack <= 1e-9)
    return np.concatenate(out)


def _near_boundary(stance, x, verdict):
    """The LP verdict flips somewhere on a horizontal circle of radius BAND around x."""
    for angle in np.linspace(0, 2 * math.pi, 16, endpoint=False):
        y = x + BAND * np.array([math.cos(angle), math.sin(angle), 0.0])
        if static_lp(stance, y) != verdict:
            return True
    return False


def _point_in_polygon(pt, poly):
    """Plain ray casting test for a 2-D point in a polygon (vertices in order)."""
    inside = False
    n = len(poly)
    for i in range(n):
        (x1, y1), (x2, y2) = poly[i], poly[(i + 1) % n]
        if (y1 > pt[1]) != (y2 > pt[1]):
            xc = x1 + (pt[1] - y1) * (x2 - x1) / (y2 - y1)
            if pt[0] < xc:
                inside = not inside
    return inside


def _support_polygon(stance):
    pts = np.array([p[:2] for c in stance for p in _corner_points(c)])
    # gift wrapping, written plainly
    start = int(np.lexsort((pts[:, 1], pts[:, 0]))[0])
    hull, current = [], start
    while True:
        hull.append(pts[current])
        cand = (current + 1) % len(pts)
        for j in range(len(pts)):
            d1, d2 = pts[cand] - pts[current], pts[j] - pts[current]
            cross = d1[0] * d2[1] - d1[1] * d2[0]
            if cross < 0 or (cross == 0 and d2 @ d2 > d1 @ d1):
                cand = j
        current = cand
        if current == start:
            break
    return hull


FLAT_FEET = Stance(
    [
        Contact([0.0, -0.1, 0.0], I3, (0.11, 0.05), name="c1"),
        Contact([0.05, 0.12, 0.0], rotation_from_normal([0, 0, 1], [1, 0.3, 0]), (0.11, 0.05)),
    ]
)
HAND_FEET = Stance(
    [
        Contact([0.0, -0.1, 0.0], I3, (0.11, 0.05), name="c1"),
        Contact([0.0, 0.1, 0.0], I3, (0.11, 0.05), name="c2"),
        Contact.from_normal([0.25, 0.4, 0.9], [0, 0, 1], half_extents=(0.05, 0.05), kind="hand"),
    ]
)
WALL_STAIRS = Stance(
    [
        Contact([0.0, 0.1, 0.0], I3, (0.11, 0.05), friction=0.6),
        Contact.from_normal([0.3, -0.1, 0.15], [0.15, 0, 1], half_extents=(0.11, 0.05)),
        Contact.from_normal([0.2, -0.45, 1.0], [0, 1, 0], half_extents=(0.05, 0.05), kind="hand"),
    ]
)
STANCES = {"flat_feet": FLAT_FEET, "hand_feet": HAND_FEET, "wall_stairs": WALL_STAIRS}


def _samples(stance, count, seed):
    rng = np.random.default_rng(seed)
    pos = stance.positions
    lo = pos.min(axis=0) - [0.25, 0.25, 0.0]
    hi = pos.max(axis=0) + [0.25, 0.25, 0.0]
    xy = rng.uniform(lo[:2], hi[:2], (count, 2))
    z = rng.uniform(0.6, 1.2, (count, 1))
    return np.hstack([xy, z])


@functools.cache
def _truth(name, count, seed):
    pts = _samples(STANCES[name], count, seed)
    return pts, static_lp_batch(STANCES[name], pts)


def _check(name, count, seed):
    stance = STANCES[name]
    wf = WrenchFeasibility(ROBOT)
    pts, truth = _truth(name, count, seed)
    assert 0.1 < truth.mean() < 0.9  # both outcomes well represented
    batch = wf.dynamically_feasible_batch(pts, stance, ROBOT.weight_wrench)
    qp = wf.dynamically_feasible_batch(pts, stance, ROBOT.weight_wrench, backend="qp")
    for name, got in (("polytope", batch), ("piqp", qp)):
        bad = np.flatnonzero(got != truth)
        assert bad.size <= 0.01 * count, f"{name}: {bad.size} disagreements"
        for i in bad:
            assert _near_boundary(stance, pts[i], truth[i]), f"{name} disagrees at {pts[i]}"
    # a vertical prism: the verdict does not depend on the CoM height
    lifted = pts + [0.0, 0.0, 0.37]
    again = wf.dynamically_feasible_batch(lifted, stance, ROBOT.weight_wrench)
    assert np.mean(again != batch) < 0.005
    return pts, truth


@pytest.mark.parametrize("name", ["flat_feet", "hand_feet"])  # wall_stairs: slow suite only
def test_static_equilibrium_matches_lp(name):
    _check(name, 2000, seed=11)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(STANCES))
def test_static_equilibrium_matches_lp_many(name):
    _check(name, 10_000, seed=12)


def test_flat_feet_region_is_support_polygon_prism():
    pts, truth = _check("flat_feet", 2000, seed=11)
    poly = _support_polygon(FLAT_FEET)
    wf = WrenchFeasibility(ROBOT)
    got = wf.dynamically_feasible_batch(pts, FLAT_FEET, ROBOT.weight_wrench)
    inside = np.array([_point_in_polygon(p[:2], poly) for p in pts])
    for verdict in (truth, got):
        bad = np.flatnonzero(verdict != inside)
        for i in bad:
            q = pts[i, :2]
            dist = min(
                _segment_distance(q, poly[j], poly[(j + 1) % len(poly)]) for j in range(len(poly))
            )
            assert dist < BAND


def _segment_distance(q, a, b):
    ab, aq = b - a, q - a
    t = min(max(float(aq @ ab) / float(ab @ ab), 0.0), 1.0)
    return float(np.linalg.norm(aq - t * ab))
