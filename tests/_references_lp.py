"""An independent corner-force LP for contact wrench feasibility and g(V) (38), for the tests.

Written from the contact model's definition only (the fields ``position``, ``rotation``,
``half_extents``, ``friction`` and ``max_normal_force`` of each contact), sharing no code with
``dcm_gym.contacts`` (no generators, no polytope, no QP):

- a rectangle of half extents (hx, hy) transmits one force f in R^3 (contact frame) at each of
  its 4 corners (+-hx, +-hy, 0); a point contact one force at its origin;
- each corner force lies in the friction pyramid ``|f_x| <= mu f_z, |f_y| <= mu f_z``,
  ``f_z >= 0``, and the sum of a contact's f_z is at most its ``max_normal_force``;
- the total force and the total moment about the CoM x must equal the required CoM wrench.

``wrench_distance`` solves, per query, the LP ``min t`` s.t. ``|M(x) f - w| <= t`` entry by
entry, forces in units of the robot weight m g and torques in m g L (L the torque length scale,
the metric of the library's QP (34)). ``t = 0`` means exactly feasible; otherwise ``t`` is the
inf-norm distance of w to the feasible wrench set, so the Euclidean distance d of the QP's
residual (35) satisfies ``t <= d <= sqrt(6) t``.

The hull points of g(V) (:func:`hull_points`) come from Algorithm 1 by plain enumeration on
coefficient bounds found by search over the phase durations (``tests/_reference_bounds.py``:
quadrature coefficients, grid and zoom), not from ``dcm_gym.hulls.com_coefficient_bounds``, so a
hull bound of the library that is too wide or too narrow shows up as a disagreement with the
LP's g.
"""

from __future__ import annotations

import itertools

import numpy as np
import scipy.sparse as sp
from scipy.optimize import linprog

from dcm_gym.dcm import as_interpolation
from tests._reference_bounds import searched_bounds

SQRT6 = float(np.sqrt(6.0))
#: A clearly infeasible wrench is this many tolerances (times the lever) outside, the band in
#: which the polytope's facet distance may still report it as feasible.
BAND = 10.0
_CHUNK = 150  # queries per LP (a block-diagonal LP: one HiGHS call per chunk)


def _skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _corners(contact) -> np.ndarray:
    """Local corner positions, (4, 3) for a rectangle, (1, 3) for a point, from half_extents."""
    if contact.half_extents is None:
        return np.zeros((1, 3))
    hx, hy = (float(h) for h in contact.half_extents)
    return np.array([[sx * hx, sy * hy, 0.0] for sx in (1, -1) for sy in (1, -1)])


def _contact_data(contacts):
    """World corner points (m, 3), their contact rotations (m, 3, 3), friction, owners."""
    points, rotations, friction, owner = [], [], [], []
    for k, contact in enumerate(contacts):
        R = np.asarray(contact.rotation, dtype=float)
        p = np.asarray(contact.position, dtype=float)
        for corner in _corners(contact):
            points.append(p + R @ corner)
            rotations.append(R)
            friction.append(float(contact.friction))
            owner.append(k)
    return np.array(points), np.array(rotations), np.array(friction), np.array(owner)


def wrench_distance(contacts, X, W, weight: float, torque_scale: float = 1.0) -> np.ndarray:
    """Inf-norm distance of each CoM wrench to the stance's feasible set, in N; (k,).

    Args:
        contacts: the contacts of the stance (an iterable of objects with the fields above).
        X: CoM positions (k, 3), m.
        W: required CoM wrenches (k, 6) ``[f; tau about x]`` in N, N m, world axes.
        weight: m g in N (normalization).
        torque_scale: L in m (torques are divided by it).

    Returns:
        ``t * weight`` (torques in N m / L), 0 (up to the LP's ~1e-9) when exactly feasible.
    """
    contacts = list(contacts)
    X = np.atleast_2d(np.asarray(X, dtype=float))
    W = np.broadcast_to(np.asarray(W, dtype=float), (X.shape[0], 6))
    points, rotations, friction, owner = _contact_data(contacts)
    fmax = np.array([float(c.max_normal_force) for c in contacts])
    out = np.empty(X.shape[0])
    for start in range(0, X.shape[0], _CHUNK):
        stop = min(start + _CHUNK, X.shape[0])
        out[start:stop] = _solve_chunk(
            points, rotations, friction, owner, fmax, X[start:stop], W[start:stop],
            float(weight), float(torque_scale),
        )  # fmt: skip
    return out


def _solve_chunk(points, rotations, friction, owner, fmax, X, W, weight, scale):
    m = points.shape[0]
    nvar = 3 * m + 1  # corner forces (contact frame, units of m g), then t
    # per-query block: wrench rows [M, -1] <= w and [-M, -1] <= -w
    blocks_ub, rhs = [], []
    # friction rows, shared by every query: f_x - mu f_z <= 0, -f_x - mu f_z <= 0, same for y
    fric = np.zeros((4 * m, nvar))
    for c in range(m):
        for r, (axis, sign) in enumerate(itertools.product((0, 1), (1.0, -1.0))):
            fric[4 * c + r, 3 * c + axis] = sign
            fric[4 * c + r, 3 * c + 2] = -friction[c]
    bounded = np.flatnonzero(np.isfinite(fmax))
    cap = np.zeros((bounded.size, nvar))
    for row, k in enumerate(bounded):
        for c in np.flatnonzero(owner == k):
            cap[row, 3 * c + 2] = 1.0
    for x, w in zip(X, W, strict=True):
        M = np.zeros((6, nvar))
        for c in range(m):
            R = rotations[c]
            M[:3, 3 * c : 3 * c + 3] = R
            M[3:, 3 * c : 3 * c + 3] = _skew(points[c] - x) @ R / scale
        target = np.concatenate([w[:3], w[3:] / scale]) / weight
        M[:, -1] = -1.0
        upper = M.copy()
        lower = -M
        lower[:, -1] = -1.0
        blocks_ub.append(np.vstack([upper, lower, fric, cap]))
        rhs.append(np.concatenate([target, -target, np.zeros(4 * m), fmax[bounded] / weight]))
    A = sp.block_diag([sp.csr_matrix(b) for b in blocks_ub], format="csr")
    b = np.concatenate(rhs)
    k = X.shape[0]
    cost = np.zeros(nvar * k)
    cost[nvar - 1 :: nvar] = 1.0
    single = [(None, None), (None, None), (0.0, None)] * m + [(0.0, None)]
    result = linprog(cost, A_ub=A, b_ub=b, bounds=single * k, method="highs")
    if result.status != 0:
        raise RuntimeError(f"reference LP failed: {result.message}")
    return np.maximum(result.x[nvar - 1 :: nvar], 0.0) * weight


def classify(distance, tolerance: float, lever=1.0, band: float = BAND):
    """Split LP distances into clearly feasible / clearly infeasible for a checker of tolerance.

    A checker that accepts a Euclidean residual up to ``tolerance`` (the piqp path: lever 1,
    band 1) must accept ``t <= tol / sqrt6`` and reject ``t > tol``. One that accepts a facet
    distance up to ``tolerance`` about a reference at lever ``1 + |x - p_ref| / L`` (the
    polytope path) must accept ``t <= tol / (sqrt6 lever)``; a facet distance can be smaller
    than the distance, so it must reject only ``t > band tol lever``. In between, either answer
    is allowed.

    Returns:
        ``(feasible, infeasible)`` bool arrays.
    """
    d = np.asarray(distance, dtype=float)
    lever = np.asarray(lever, dtype=float)
    return d <= tolerance / (SQRT6 * lever), d > band * tolerance * lever


# ----------------------------------------------------------------------------- g(V) (38)


def algorithm1_coefficients(lower, upper) -> np.ndarray:
    """Algorithm 1 by plain enumeration: N-1 coordinates at a bound, the free one from sum=1."""
    N = len(lower)
    found = []
    for free in range(N):
        others = [k for k in range(N) if k != free]
        for choice in itertools.product((0, 1), repeat=N - 1):
            a = np.empty(N)
            for k, c in zip(others, choice, strict=True):
                a[k] = upper[k] if c else lower[k]
            a[free] = 1.0 - a[others].sum()
            if lower[free] - 1e-12 <= a[free] <= upper[free] + 1e-12:
                found.append(np.clip(a, lower, upper))
    return np.unique(np.round(np.array(found), 10), axis=0)


_COEFFICIENTS: dict[tuple, list[np.ndarray]] = {}


#: The hulls' documented soundness margin (``dcm_gym.hulls.bounds``: 1e-10 below every lower and
#: above every upper bound but the exact first row, clipped to [0, 1]), written out. It moves a
#: hull point by 1e-10 m, but where the exact bounds make a vertex degenerate it splits it into
#: two points 1.4e-10 apart that g(V) counts twice; the reference hull counts the same points.
HULL_MARGIN = 1e-10


def reference_bounds(scenario, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of XC's entries for n waypoints and the scenario's b, interpolation and duration
    box: found by search over the durations (``tests/_reference_bounds.py``, not the library's
    ``com_coefficient_bounds``), widened by :data:`HULL_MARGIN`."""
    robot = scenario.robot
    b = float(np.sqrt(robot.delta_z / robot.gravity))
    coefficients = tuple(float(c) for c in as_interpolation(scenario.interpolation).coefficients)
    lower, upper = searched_bounds(int(n), b, coefficients, scenario.t_min, scenario.t_max)
    lower, upper = lower.copy(), upper.copy()
    lower[1:] = np.clip(lower[1:] - HULL_MARGIN, 0.0, 1.0)
    upper[1:] = np.clip(upper[1:] + HULL_MARGIN, 0.0, 1.0)
    return lower, upper


def hull_points(scenario, V) -> list[np.ndarray]:
    """Q_i = O_i [V; xi_f = v_n; x_s = v_1] for every waypoint, Algorithm 1 by enumeration on
    the searched bounds of :func:`reference_bounds` (not ``com_coefficient_bounds``)."""
    V = np.asarray(V, dtype=float)
    n = len(V)
    lower, upper = reference_bounds(scenario, n)
    P = np.vstack([V, V[-1], V[0]])
    key = lower.tobytes() + upper.tobytes()
    if key not in _COEFFICIENTS:
        _COEFFICIENTS[key] = [algorithm1_coefficients(lower[i], upper[i]) for i in range(n)]
    return [o @ P for o in _COEFFICIENTS[key]]


_LAST: dict = {}


def _distances(scenario, V, schedule, torque_scale):
    """Per waypoint: hull points Q, reach slack (> 0 inside, m) and LP distance (N, inf when
    out of reach). The last result is kept (the callers classify it under two rules)."""
    V = np.asarray(V, dtype=float)
    key = (id(scenario), V.tobytes(), tuple(int(k) for k in schedule), float(torque_scale))
    if key in _LAST and _LAST[key][0] is scenario:  # the reference pins the id
        return _LAST[key][1]
    robot = scenario.robot
    weight = robot.mass * robot.gravity
    b2 = robot.delta_z / robot.gravity
    out = []
    for i, Q in enumerate(hull_points(scenario, V)):
        contacts = list(scenario.stances[schedule[i]].contacts)
        positions = np.array([c.position for c in contacts])
        dist = np.linalg.norm(Q[:, None, :] - positions[None], axis=2)
        low = np.array([robot.reach[c.kind][0] for c in contacts])
        high = np.array([robot.reach[c.kind][1] for c in contacts])
        slack = np.min(np.minimum(dist - low, high - dist), axis=1)  # > 0 inside the reach
        force = robot.mass * (Q - V[i]) / b2
        force[:, 2] += weight
        wrenches = np.hstack([force, np.zeros_like(force)])
        distance = np.full(len(Q), np.inf)
        reach_ok = slack > 1e-9
        if reach_ok.any():
            distance[reach_ok] = wrench_distance(
                contacts, Q[reach_ok], wrenches[reach_ok], weight, torque_scale
            )
        out.append((Q, slack, distance))
    _LAST.clear()
    _LAST[key] = (scenario, out)
    return out


def point_verdicts(
    scenario, V, schedule, tolerance: float = 1e-3, torque_scale: float = 1.0, metric="polytope"
):
    """Per waypoint: (clearly feasible, clearly infeasible) bool arrays over Q_i, and LP t.

    Args:
        scenario: the scenario (stances, robot, bounds).
        V: waypoints (n, 3).
        schedule: stance index per waypoint, written out by the caller.
        tolerance: the checker's tolerance relative to m g.
        torque_scale: L of the checker's metric.
        metric: ``"polytope"`` (facet distances about the stance's mean contact point, the
            wide band of :func:`classify`) or ``"qp"`` (the residual norm about the CoM: lever
            1, band 1), the decision rule whose clear cases are returned.

    Returns:
        A list of ``(feasible, infeasible, distance)`` per waypoint, with ``distance`` the LP
        distance in N (inf where the point is out of reach).
    """
    robot = scenario.robot
    weight = robot.mass * robot.gravity
    out = []
    for i, (Q, slack, distance) in enumerate(_distances(scenario, V, schedule, torque_scale)):
        positions = np.array([c.position for c in scenario.stances[schedule[i]].contacts])
        reach_ok = slack > 1e-9
        if metric == "qp":
            feasible, infeasible = classify(distance, tolerance * weight, band=1.0)
        else:
            reference = positions.mean(axis=0)
            lever = 1.0 + np.linalg.norm(Q - reference, axis=1) / torque_scale
            feasible, infeasible = classify(distance, tolerance * weight, lever)
        feasible &= reach_ok
        infeasible |= slack < -1e-9
        out.append((feasible, infeasible, distance))
    return out


def cost_bounds(scenario, V, schedule, tolerance: float = 1e-3, metric: str = "polytope"):
    """``(g_low, g_high)``: g(V) (38) with the undecided points counted feasible / infeasible.

    Any checker that decides the clear points as the LP does gives a g(V) in this interval.
    Also returns the per-waypoint intervals of the feasible fractions as two (n,) arrays.
    """
    lo_frac, hi_frac = [], []
    for feasible, infeasible, _ in point_verdicts(scenario, V, schedule, tolerance, metric=metric):
        lo_frac.append(feasible.mean())
        hi_frac.append(1.0 - infeasible.mean())
    lo_frac, hi_frac = np.array(lo_frac), np.array(hi_frac)
    return float(np.sum(1.0 - hi_frac)), float(np.sum(1.0 - lo_frac)), lo_frac, hi_frac
