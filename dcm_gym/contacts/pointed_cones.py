"""Whether a cone of unit generators is pointed, and whether it is the whole space.

The wrench cones of :mod:`dcm_gym.contacts.polytope` (the stance's feasible wrenches, the
fast exact check of Section V's future work) take their fast path when the cone is pointed:
:func:`_pointing_direction` finds a direction c with ``g . c > 0`` for every generator g, whose
plane ``c . w = 1`` cuts the cone in a polytope. A cone that is not pointed may be the whole
space (contacts pushing against each other from all sides); :func:`_spans_everything` proves
that with the minimum-norm point of the generators' convex hull (:func:`_min_norm_weights`).
:func:`_orthogonal_basis` spans the cross-section plane.
"""

from __future__ import annotations

import numpy as np
import piqp

__all__: list[str] = []


def _pointing_direction(gens: np.ndarray) -> np.ndarray | None:
    """A unit c with ``gens @ c >= 1e-3`` for all (unit) generators, or None (cone not pointed).

    Tries the generators' mean direction, then the max-margin direction: the minimum-norm
    point of the generators' convex hull (``min |gens' lam|``, ``lam >= 0``, ``sum(lam) = 1``,
    by ``scipy.optimize.nnls`` with the sum as a heavily weighted row: 2-3x faster than a QP),
    and where that does not give a margin of 1e-3 the max-margin QP
    ``argmin ||c||^2 s.t. gens @ c >= 1`` (piqp), which also tells a cone that is not pointed.
    """
    c = gens.sum(axis=0)
    norm = float(np.linalg.norm(c))
    if norm > 0.0:
        c = c / norm
        if float((gens @ c).min()) >= 0.05:
            return c
    c = _min_norm_direction(gens)
    if c is not None and float((gens @ c).min()) >= 1e-3:
        return c
    dim = gens.shape[1]
    solver = piqp.DenseSolver()
    solver.settings.verbose = False
    solver.settings.max_iter = 100
    solver.setup(
        np.asfortranarray(np.eye(dim)),
        np.zeros(dim),
        G=np.asfortranarray(-gens),
        h_u=-np.ones(gens.shape[0]),
    )
    if solver.solve() != piqp.PIQP_SOLVED:
        return None
    c = np.asarray(solver.result.x, dtype=float)
    norm = float(np.linalg.norm(c))
    if norm <= 0.0:
        return None
    c = c / norm
    return c if float(np.min(gens @ c)) >= 1e-3 else None


def _min_norm_direction(gens: np.ndarray) -> np.ndarray | None:
    """Unit direction of the minimum-norm point of the generators' convex hull, or None."""
    from scipy.optimize import nnls

    n, dim = gens.shape
    matrix = np.empty((dim + 1, n))
    matrix[:dim] = gens.T
    matrix[dim] = 1e3  # sum(lam) = 1 as a row of weight 1e3
    target = np.zeros(dim + 1)
    target[dim] = 1e3
    try:
        lam, _ = nnls(matrix, target, maxiter=50 * n)
    except (RuntimeError, ValueError):  # pragma: no cover - iteration limit
        return None
    point = gens.T @ lam
    norm = float(np.linalg.norm(point))
    if not np.isfinite(norm) or norm <= 1e-9:
        return None
    return point / norm


def _orthogonal_basis(c: np.ndarray) -> np.ndarray:
    """Orthonormal basis (D, D - 1) of the directions orthogonal to the unit vector c.

    The columns 2..D of the Householder reflection that swaps c and -+e_1 (sign chosen
    against cancellation): orthonormal, and orthogonal to the reflection's first column +-c.
    """
    v = c.copy()
    v[0] += 1.0 if c[0] >= 0.0 else -1.0
    reflection = np.eye(c.size) - (2.0 / float(v @ v)) * np.outer(v, v)
    return reflection[:, 1:]


def _min_norm_weights(gens: np.ndarray) -> tuple[np.ndarray, float] | None:
    """Weights ``lam >= 0``, ``sum(lam) = 1`` minimizing ``|gens' lam|``, and that norm.

    The minimum-norm point of the generators' convex hull (a piqp QP, a 1e-9 regularization
    of lam spreads the weights): 0 when the cone is not pointed. None if piqp fails.
    """
    n, dim = gens.shape
    solver = piqp.DenseSolver()
    solver.settings.verbose = False
    solver.settings.eps_abs = 1e-10
    solver.settings.eps_rel = 1e-10
    solver.settings.max_iter = 100
    # variables (lam, y): min |y|^2 / 2 + 1e-9 |lam|^2 / 2, y = gens' lam, sum(lam) = 1
    hessian = np.diag(np.concatenate([np.full(n, 1e-9), np.ones(dim)]))
    equality = np.zeros((dim + 1, n + dim))
    equality[:dim, :n] = gens.T
    equality[:dim, n:] = -np.eye(dim)
    equality[dim, :n] = 1.0
    rhs = np.zeros(dim + 1)
    rhs[dim] = 1.0
    lower = np.concatenate([np.zeros(n), np.full(dim, -np.inf)])
    solver.setup(
        np.asfortranarray(hessian),
        np.zeros(n + dim),
        A=np.asfortranarray(equality),
        b=rhs,
        x_l=lower,
        x_u=np.full(n + dim, np.inf),
    )
    if solver.solve() != piqp.PIQP_SOLVED:
        return None
    lam = np.maximum(np.asarray(solver.result.x, dtype=float)[:n], 0.0)
    return lam, float(np.linalg.norm(gens.T @ lam))


def _spans_everything(gens: np.ndarray) -> bool:
    """True when the cone of the (unit) generators is the whole space, by a certificate.

    With weights ``lam >= 0`` on a set S of generators and ``r = sum_S lam_i g_i``: a unit
    normal a of a supporting halfspace (``a . g <= 0`` for every generator) has
    ``a . g_i >= -|r| / lam_i`` on S (the terms ``lam_i a . g_i`` are <= 0 and sum to
    ``a . r``), so ``|G_S a| <= sqrt(|S|) |r| / min_S lam``; if that is below the smallest
    singular value of ``G_S``, no such a exists and the cone is everything. This settles the
    stances whose contacts push against each other from all sides (two opposing wall hands
    and the feet: any wrench), where the hull of the origin and the generators in 6-D has
    thousands of facets, none through the origin (8-12 ms).
    """
    found = _min_norm_weights(gens)
    if found is None:
        return False
    lam, residual = found
    if lam.max() <= 0.0:
        return False
    support = np.flatnonzero(lam >= 1e-3 * lam.max())
    if support.size < gens.shape[1]:
        return False
    sing = np.linalg.svd(gens[support], compute_uv=False)
    bound = np.sqrt(support.size) * residual / float(lam[support].min())
    return bool(sing[-1] > 10.0 * bound + 1e-12)
