"""Shared random instances and the brute-force enumeration for the bounded-hull tests."""

import itertools


def random_bounds(rng, n, degenerate=0.0):
    """Random nonempty bounds (redrawn until the box meets the plane)."""
    while True:
        lo = rng.uniform(0.0, 1.0 / n, n) * rng.uniform(0.2, 1.0)
        hi = lo + rng.uniform(0.0, 2.5 / n, n)
        mask = rng.random(n) < degenerate
        hi[mask] = lo[mask]
        if lo.sum() <= 1.0 <= hi.sum():
            return lo, hi


def brute_force_vertices(lo, hi):
    """Every candidate of the paper's enumeration, kept when feasible, deduplicated."""
    n = len(lo)
    found = set()
    for j in range(n):
        others = [i for i in range(n) if i != j]
        for choice in itertools.product([0, 1], repeat=n - 1):
            a = [0.0] * n
            for i, c in zip(others, choice, strict=True):
                a[i] = hi[i] if c else lo[i]
            a[j] = 1.0 - sum(a[i] for i in others)
            if lo[j] - 1e-12 <= a[j] <= hi[j] + 1e-12:
                a[j] = min(max(a[j], lo[j]), hi[j])
                found.add(tuple(round(x, 10) for x in a))
    return found


def brute_force_extreme_points(P, lo, hi, margin=1e-9):
    """Extreme points of Conv({a @ P : a a vertex of O_A}), by one separating LP per point.

    The points come from :func:`brute_force_vertices`; a point q is extreme when some direction
    c (entries in [-1, 1]) has ``c · q >= c · q_k + t`` for every other distinct point q_k with
    t > ``margin``: strictly separated, so a point on a face of the hull of the others (or a
    copy of another point) is not extreme. Returns the extreme points and the smallest t found.
    """
    import numpy as np
    from scipy.optimize import linprog

    P = np.asarray(P, dtype=float)
    Q = np.array(sorted(brute_force_vertices(lo, hi))) @ P
    distinct = []
    for q in Q:
        if all(np.linalg.norm(q - r) > margin for r in distinct):
            distinct.append(q)
    Q = np.array(distinct)
    dim = Q.shape[1]
    if len(Q) == 1:
        return Q, np.inf
    extreme, smallest = [], np.inf
    for k, q in enumerate(Q):
        others = np.delete(Q, k, axis=0)
        # maximize t subject to c · (q_j - q) + t <= 0 for every other point q_j
        res = linprog(
            np.r_[np.zeros(dim), -1.0],
            A_ub=np.hstack([others - q, np.ones((len(others), 1))]),
            b_ub=np.zeros(len(others)),
            bounds=[(-1.0, 1.0)] * dim + [(None, 1.0)],
            method="highs",
        )
        assert res.status == 0
        t = -res.fun
        if t > margin:
            extreme.append(q)
            smallest = min(smallest, t)
    return np.array(extreme), smallest
