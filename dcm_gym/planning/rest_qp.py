"""A small dense QP solver with a KKT certificate, for the Gauss-Newton steps of (36).

The step QP of :meth:`~dcm_gym.planning.rest_problem.RestProblem.step` is strictly convex
(its Hessian is positive definite) and has a few dozen variables and rows, of which only a
handful are active at the solution: the cone faces of a hand that holds weight by friction, a
reach limit, a trust-region bound. For such a problem an active-set iteration is a few small
linear solves, where piqp's interior-point method spends about 0.15 ms per QP.

:func:`solve_active_set` guesses the active rows (the previous step's), solves the
equality-constrained problem on them and then *checks* the Karush-Kuhn-Tucker conditions of
the full problem: every row satisfied (primal feasibility) and every active row's multiplier
nonnegative (dual feasibility); stationarity and complementarity hold by construction. For a
strictly convex QP these conditions characterize the unique minimizer, so an accepted answer is
the QP's solution (to rounding, tighter than piqp's 1e-10 tolerances). When the working set
does not settle within a few changes (a degenerate vertex, dependent active rows, a
near-singular Hessian), it returns None and the caller solves the QP with piqp.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack

__all__ = ["solve_active_set"]

#: Largest row violation accepted as feasible (rows and variables are O(1): wrenches in m g).
PRIMAL_TOL = 1e-11
#: Most negative multiplier accepted as nonnegative, relative to the gradient scale.
DUAL_RTOL = 1e-11


def solve_active_set(
    p: np.ndarray,
    c: np.ndarray,
    g: np.ndarray,
    h: np.ndarray,
    a: np.ndarray | None = None,
    b: np.ndarray | None = None,
    working: np.ndarray | None = None,
    max_changes: int = 12,
) -> tuple[np.ndarray, np.ndarray] | None:
    """Minimize ``z' p z / 2 + c' z`` s.t. ``g z <= h`` and ``a z = b``, or None.

    Args:
        p: (n, n) symmetric positive definite Hessian.
        c: (n,) linear term.
        g: (m, n) inequality rows.
        h: (m,) their bounds.
        a: (q, n) equality rows, or None.
        b: (q,) their values, or None.
        working: indices of the inequality rows guessed active (e.g. the previous solve's).
        max_changes: working-set changes (one row added or dropped each) before giving up.

    Returns:
        ``(z, active)``, the minimizer and the indices of its active rows, or None when no
        working set passed the check (the caller then uses a general QP solver). An answer
        satisfies, checked on the returned z itself: every row within :data:`PRIMAL_TOL`
        (active rows with equality), multipliers of the active rows >= ``-DUAL_RTOL`` times
        the gradient scale, and stationarity ``p z + c + [a; g_W]' nu = 0`` to the same
        relative accuracy.
    """
    n, q = p.shape[0], 0 if a is None else a.shape[0]
    factor, info = lapack.dpotrf(p, lower=1)  # p = L L' (Cholesky; fails if p is not PD)
    if info != 0:
        return None
    z_free, info = lapack.dpotrs(factor, -c, lower=1)
    if info != 0 or not np.isfinite(z_free).all():
        return None
    scale = max(1.0, float(np.abs(c).max()) if c.size else 1.0)
    dual_tol = DUAL_RTOL * scale
    active = [] if working is None else sorted({int(i) for i in working})
    for _ in range(max_changes + 1):
        # the equality rows and the working set: z = z_free - p^-1 M' nu, M z = limits
        rows = g[active] if not q else np.vstack([a, g[active]])
        limits = h[active] if not q else np.concatenate([b, h[active]])
        if rows.shape[0]:
            y, info = lapack.dpotrs(factor, rows.T, lower=1)  # p^-1 M'
            if info != 0:
                return None
            _, _, nu, info = lapack.dgesv(rows @ y, rows @ z_free - limits)
            if info != 0 or not np.isfinite(nu).all():
                return None
            z = z_free - y @ nu
        else:
            nu = np.zeros(0)
            z = z_free
        violation = g @ z - h
        worst = int(violation.argmax()) if violation.size else -1
        multipliers = nu[q:]
        drop = int(multipliers.argmin()) if multipliers.size else -1
        full = q + len(active) >= n  # no room for another independent row
        if drop >= 0 and multipliers[drop] < -dual_tol and (full or violation[worst] <= PRIMAL_TOL):
            del active[drop]
            continue
        if worst >= 0 and violation[worst] > PRIMAL_TOL:
            if worst in active or full:  # an active row violated: not trustworthy
                return None
            active.append(worst)
            continue
        # the certificate, on z itself: stationarity and the active rows' equalities (every
        # inequality row is within PRIMAL_TOL above)
        gradient = p @ z + c + rows.T @ nu
        if float(np.abs(gradient).max(initial=0.0)) > 1e2 * dual_tol:
            return None
        if active and float(np.abs(violation[active]).max()) > PRIMAL_TOL:
            return None
        if q and float(np.abs(a @ z - b).max()) > PRIMAL_TOL:
            return None
        return z, np.asarray(active, dtype=np.intp)
    return None
