"""The rest-VRP problem (36) of one stance as a joint search over the CoM and the distribution.

Eq. (36) weighs the residual (35) and the contact wrenches ``w_sigma(x)`` of the distribution
QP (34) at a CoM candidate x. QP (34) alone is not strictly convex (many distributions realize
the same total wrench), so the force term of (36) would depend on which optimum a solver
returns, and a bound that never binds could move the rest VRPs. Here the distribution is the
minimizer of the first two terms of (36) themselves,

    w_sigma(x) = argmin_w ||G_sigma(x) w - w_d||^2_{Q_d} + ||w||^2_{Q_sigma}        (34')

over the contact wrench cones (and the normal-force bounds), i.e. QP (34) with ``Q_w = Q_d``
plus the strictly convex regularization ``Q_sigma`` (positive definite, so ``w_sigma(x)`` is
unique and an inactive bound changes nothing). Then (36) is

    v = argmin_x min_w ||G(x) w - w_d||^2_{Q_d} + ||w||^2_{Q_sigma} + ||x_z - dz||^2_{Q_z}
        (+ the reach term of :class:`~dcm_gym.planning.rest.RestWeights`),

one smooth problem in ``(x, w)``: for a fixed w it is a convex quadratic in x, for a fixed x a
convex QP in w, and the only non-linearity is the bilinear torque ``x x f`` of ``G(x) w``.

Variables (normalized, the units of :class:`~dcm_gym.planning.rest.RestWeights`): per contact
``w_k = [f_k / (m g); tau_k / (m g L)]`` in its contact frame, constrained by the contact's
wrench cone in face form (:func:`~dcm_gym.contacts.cones.contact_wrench_faces`, the same cone
as the generators of QP (34)), ``f_z,k <= f_max,k / (m g)`` for finite bounds.

The search is Newton's method on ``(x, w)`` (the bilinear torque expanded to second order about
the current iterate, every other term exact), each step one QP that also holds the cone constraints,
with a trust region on the CoM step and a backtracking line search on the exact objective. A
fixed point of the iteration is a KKT point of the exact problem. A handful of QPs per stance
replace the few hundred of a Nelder-Mead search over x. Each QP is strictly convex with a few
active rows: :func:`~dcm_gym.planning.rest_qp.solve_active_set` solves it from the previous
step's active rows and checks its optimality conditions (about 0.05 ms, where piqp took
0.15-0.2 ms); piqp solves the QPs it does not settle, and those with a fixed CoM (radius 0).
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np
import piqp

from dcm_gym.contacts.cones import _shape_key, contact_wrench_faces
from dcm_gym.contacts.qp import effective_normal_force_bounds
from dcm_gym.errors import SolverError
from dcm_gym.planning.rest_qp import solve_active_set

__all__ = ["RestProblem"]


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _rows(stance, weight: float, weights, length: float):
    """The constant rows of the step QPs of a stance (see :meth:`RestProblem.step`).

    Inequality rows: the cone faces in normalized coordinates (``h_f f + h_tau tau <= 0``
    with ``tau = L tau_n``), the reach rows (``u.dx - s_hi <= high - d0`` and
    ``-u.dx - s_lo <= d0 - low``, CoM columns filled per iterate), then for the active-set
    solver the finite bounds as rows (upper: bounded normal forces and the CoM step; lower:
    the CoM step and the slacks). piqp takes the first two groups as rows and the rest as
    variable bounds.

    Returns:
        ``(n_faces, g_all, a, x_l, x_u, upper, lower)``.
    """
    contacts = stance.contacts
    k = len(contacts)
    nw = 6 * k
    nvar = nw + 3 + 2 * k
    faces = [_scaled_faces(c, length) for c in contacts]
    n_faces = sum(h.shape[0] for h, _ in faces)
    n_eq = sum(e.shape[0] for _, e in faces)
    fmax = effective_normal_force_bounds(stance, weight)
    x_l = np.full(nvar, -np.inf)
    x_u = np.full(nvar, np.inf)
    bounded = np.flatnonzero(np.isfinite(fmax))
    x_u[6 * bounded + 2] = fmax[bounded]
    x_l[nw + 3 :] = 0.0
    upper = np.concatenate([6 * bounded + 2, np.arange(nw, nw + 3)])
    lower = np.arange(nw, nvar)
    n_rows = n_faces + 2 * k
    g_all = np.zeros((n_rows + upper.size + lower.size, nvar))
    a = np.zeros((n_eq, nvar))
    row = eq = 0
    for i, (h, e) in enumerate(faces):
        g_all[row : row + h.shape[0], 6 * i : 6 * i + 6] = h
        row += h.shape[0]
        if e.shape[0]:
            a[eq : eq + e.shape[0], 6 * i : 6 * i + 6] = e
            eq += e.shape[0]
    slack = np.arange(2 * k)
    g_all[n_faces + slack, nw + 3 + slack] = -1.0
    g_all[n_rows + np.arange(upper.size), upper] = 1.0
    g_all[n_rows + upper.size + np.arange(lower.size), lower] = -1.0
    return n_faces, g_all, a, x_l, x_u, upper, lower


_SCALED_FACES: OrderedDict[tuple, tuple[np.ndarray, np.ndarray]] = OrderedDict()


def _scaled_faces(contact, length: float) -> tuple[np.ndarray, np.ndarray]:
    """The contact's cone faces on normalized wrenches ``[f; tau / L]`` (cached per shape)."""
    key = (_shape_key(contact), length)
    cached = _SCALED_FACES.get(key)
    if cached is None:
        h, e = contact_wrench_faces(contact)
        h = h * np.array([1.0, 1.0, 1.0, length, length, length])
        for array in (h, e):
            array.setflags(write=False)
        cached = (h, e)
        _SCALED_FACES[key] = cached
        if len(_SCALED_FACES) > 4096:
            _SCALED_FACES.popitem(last=False)
    return cached


class RestProblem:
    """Problem (36) with the distribution (34') for one stance.

    Args:
        stance: the stance.
        robot: the robot model (weight, reach limits, delta_z).
        weights: a :class:`~dcm_gym.planning.rest.RestWeights`.
        z_ref: reference CoM height ``mean foot height + dz``, m.
        eps: piqp tolerances.

    Attributes:
        solves: step QPs solved so far (either solver).
        piqp_solves: those that piqp solved (radius 0, or the active-set check did not
            settle).
        predicted_change: the last step's predicted change of the exact objective (36).
    """

    def __init__(self, stance, robot, weights, z_ref: float, eps: float = 1e-10) -> None:
        self.stance = stance
        self.weights = weights
        self.z_ref = float(z_ref)
        contacts = stance.contacts
        k = len(contacts)
        self.k = k
        length = float(weights.torque_length)
        self.length = length
        self.positions = np.array([c.position for c in contacts], dtype=float)
        self.rotations = np.array([c.rotation for c in contacts], dtype=float)
        reach = robot.reach  # a fresh dict per access
        limits = np.array([reach[c.kind] for c in contacts], dtype=float).reshape(k, 2)
        self.reach_limits = limits  # (K, 2) unshrunk [low, high] (kinematic feasibility)
        self.low = limits[:, 0] + weights.reach_margin
        self.high = limits[:, 1] - weights.reach_margin
        nw = 6 * k
        self.nw = nw
        self.nvar = nw + 3 + 2 * k  # wrenches, CoM step, reach slacks (high, low)
        # force rows: sum_k R_k f_k; torque rows without the (p_k - x) x R_k f_k part
        blocks = self.rotations.transpose(1, 0, 2)  # (3, K, 3): R_k side by side
        zeros = np.zeros_like(blocks)
        self.bf = np.concatenate([blocks, zeros], axis=2).reshape(3, nw)
        self.btau = np.concatenate([zeros, blocks], axis=2).reshape(3, nw)
        # the residual (35) is G0 w - [x x (bf w) / L] - w_d, G0 = [bf; btau + [p_k]x R_k / L]
        # ([p]x R has the columns p x R e_j)
        pos = self.positions[:, :, None]  # (K, 3, 1) against R_k's columns (K, 3, 3)
        rot = self.rotations
        moments = np.empty_like(rot)
        moments[:, 0] = pos[:, 1] * rot[:, 2] - pos[:, 2] * rot[:, 1]
        moments[:, 1] = pos[:, 2] * rot[:, 0] - pos[:, 0] * rot[:, 2]
        moments[:, 2] = pos[:, 0] * rot[:, 1] - pos[:, 1] * rot[:, 0]
        self._g0 = np.empty((6, nw))
        self._g0[:3] = self.bf
        self._g0[3:] = self.btau
        self._g0[3:].reshape(3, k, 6)[:, :, :3] += moments.transpose(1, 0, 2) / length
        rows = _rows(stance, robot.weight, weights, length)
        self.n_faces, self._g_all, self._a, self.x_l, self.x_u, self._upper, self._lower = rows
        self._g = self._g_all[: self.n_faces + 2 * k]  # a view: one place for the reach columns
        self._faces = self._g[: self.n_faces, :nw].copy()
        # diagonal Q_sigma on the normalized contact wrenches (strictly convex: all > 0 is
        # required for uniqueness; RestWeights allows 0, then a floor keeps it PD)
        diag = np.array(
            [weights.tangential, weights.tangential, weights.normal] + [weights.torque] * 3
        )
        self.qsigma = np.tile(np.maximum(diag, 1e-9), k)
        reach_w = weights.reach / weights.height_length**2 if weights.reach > 0 else 0.0
        self._p_diagonal = np.concatenate(
            [self.qsigma + 1e-12, np.full(3, 1e-12), np.full(2 * k, max(reach_w, 1e-9))]
        )
        self._h_all = np.zeros(self._g_all.shape[0])
        # the constant parts of the residual model of step()
        self._sq = float(np.sqrt(weights.residual))
        self._sqh = float(np.sqrt(weights.height)) / weights.height_length
        self._g0_scaled = self._g0 * self._sq
        self._bf_scaled = self.bf * (self._sq / length)
        self._c_mat = np.zeros((7, self.nvar))
        self._c_mat[6, nw + 2] = self._sqh
        self._working: np.ndarray | None = None
        self.eps = eps
        self._solver = None
        self.solves = 0
        self.piqp_solves = 0
        self.predicted_change = 0.0

    # ------------------------------------------------------------------ exact objective
    def objective(self, x: np.ndarray, w: np.ndarray) -> float:
        """Exact value of (36) with the distribution w (normalized, (6K,)) at the CoM x."""
        wt = self.weights
        res = self.residual(x, w)
        value = wt.residual * float(res @ res) + float(self.qsigma @ (w * w))
        value += wt.height * ((x[2] - self.z_ref) / wt.height_length) ** 2
        if wt.reach > 0:
            arms = self.positions - x
            d = np.sqrt(np.einsum("ki,ki->k", arms, arms))
            excess = np.maximum(0.0, d - self.high) ** 2 + np.maximum(0.0, self.low - d) ** 2
            value += wt.reach * float(excess.sum()) / wt.height_length**2
        return value

    def residual(self, x: np.ndarray, w: np.ndarray) -> np.ndarray:
        """Residual (35) ``G(x) w - w_d`` of the distribution w at x, normalized (6,).

        Forces over m g, torques about x over ``m g L`` (L = ``weights.torque_length``).
        """
        res = self._g0 @ w  # force and torque about the world origin (over L)
        f = res[:3]
        # torque about x: minus x x f
        res[3] -= (x[1] * f[2] - x[2] * f[1]) / self.length
        res[4] -= (x[2] * f[0] - x[0] * f[2]) / self.length
        res[5] -= (x[0] * f[1] - x[1] * f[0]) / self.length
        res[2] -= 1.0
        return res

    # ------------------------------------------------------------------ one QP
    def _setup(self, p, c, g, h_u, x_l, x_u, b) -> None:
        solver = piqp.DenseSolver()
        solver.settings.verbose = False
        solver.settings.eps_abs = self.eps
        solver.settings.eps_rel = self.eps
        solver.settings.max_iter = 200
        kwargs = {}
        if b is not None:
            kwargs = {"A": np.asfortranarray(self._a), "b": b}
        solver.setup(
            np.asfortranarray(p),
            c,
            G=np.asfortranarray(g),
            h_u=h_u,
            x_l=x_l,
            x_u=x_u,
            **kwargs,
        )
        self._solver = solver

    def step(
        self,
        x0: np.ndarray,
        w0: np.ndarray,
        radius: float,
        force0: np.ndarray | None = None,
        newton: bool = False,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Solve the Gauss-Newton QP about ``(x0, w0)``.

        The QP's unknowns are the changes ``(dw, dx)`` and the reach slacks, so that its
        objective is small near the solution and piqp's tolerances act on the step, not on the
        (large) constant part of the objective. The bilinear torque ``x x f`` is linearized as
        ``x0 x f + dx x f0`` (``f0`` the total force of w0); every other term is exact.

        Args:
            x0: CoM of the linearization, m.
            w0: normalized distribution of the linearization (6K,); it must satisfy the cone
                constraints (0 does).
            radius: bound on each CoM step coordinate, m (0 fixes x: the QP (34') at x0).
            force0: total force of the torque linearization; default that of w0.
            newton: add the bilinear torque's second derivative weighted by the residual at
                ``(x0, w0)`` (the exact Hessian of (36): Newton's instead of Gauss-Newton's
                model, quadratic convergence near the solution); ignored where that model is
                not convex.

        Returns:
            ``(w, dx)``: the new distribution and the CoM step.
        """
        nw, k, nvar = self.nw, self.k, self.nvar
        sq = self._sq
        # residual model r = C [dw; dx; slacks] + r0 on the 7 coupled rows (force, torque,
        # height), scaled by sqrt(Q_d) and sqrt(Q_z): torque rows about x0 are G0's minus
        # [x0]x bf / L, and [f0]x dx / L for the CoM step; no slack columns
        c_mat = self._c_mat
        c_mat[:6, :nw] = self._g0_scaled
        c_mat[3:6, :nw] -= _skew(x0) @ self._bf_scaled
        force0 = self.bf @ w0 if force0 is None else force0
        c_mat[3:6, nw : nw + 3] = _skew(force0) * (sq / self.length)
        r0 = c_mat[:, :nw] @ w0
        r0[2] -= sq
        r0[6] = self._sqh * (x0[2] - self.z_ref)
        p_gauss = c_mat.T @ c_mat
        p_gauss.flat[:: nvar + 1] += self._p_diagonal  # Q_sigma, reach slacks, 1e-12 floors
        p = p_gauss
        if newton:
            # d2/dx dw of Q_d r_tau . (-x x bf w) / L, with r_tau the torque residual at x0
            cross = _skew(r0[3:6]) @ self._bf_scaled  # r0 is sqrt(Q_d) r: Q_d r x bf / L
            p = p_gauss.copy()
            p[nw : nw + 3, :nw] += cross
            p[:nw, nw : nw + 3] += cross.T
        c = c_mat.T @ r0
        c[:nw] += self.qsigma * w0
        # constraints on w0 + dw: faces, reach rows (u.dx - s_hi <= high - d0, ...), bounds
        arms = self.positions - x0
        d = np.sqrt(np.einsum("ki,ki->k", arms, arms))
        u = arms / -np.maximum(d, 1e-12)[:, None]  # d(distance)/dx
        nf = self.n_faces
        g = self._g
        g[nf : nf + k, nw : nw + 3] = u
        g[nf + k :, nw : nw + 3] = -u
        h_all = self._h_all
        h_all[:nf] = self._faces @ -w0
        h_all[nf : nf + k] = self.high - d
        h_all[nf + k : nf + 2 * k] = d - self.low
        n_upper = self._upper.size
        upper = h_all[nf + 2 * k : nf + 2 * k + n_upper]
        upper[:-3] = self.x_u[self._upper[:-3]] - w0[self._upper[:-3]]
        upper[-3:] = radius
        h_all[nf + 2 * k + n_upper : nf + 2 * k + n_upper + 3] = radius
        b = -(self._a[:, :nw] @ w0) if self._a.shape[0] else None
        self.solves += 1
        z = None
        if radius > 0.0:
            a_eq = self._a if b is not None else None
            found = solve_active_set(p, c, self._g_all, h_all, a_eq, b, self._working)
            if found is None and p is not p_gauss:
                # Newton's model need not be convex far from the solution: Gauss-Newton's is
                p = p_gauss
                found = solve_active_set(p, c, self._g_all, h_all, a_eq, b, self._working)
            if found is not None:
                z, self._working = found
        if z is None:
            self._working = None
            p = p_gauss  # convex, as piqp requires
            x_l = self.x_l.copy()
            x_u = self.x_u.copy()
            x_u[:nw] -= w0
            x_l[nw : nw + 3] = -radius
            x_u[nw : nw + 3] = radius
            z = self._solve_piqp(p, c, g, h_all[: nf + 2 * k].copy(), x_l, x_u, b, x0)
        # the model's change of the exact objective (twice the QP's: (36) = 2 x model)
        self.predicted_change = float(z @ (p @ z) + 2.0 * (c @ z))
        return w0 + z[:nw], z[nw : nw + 3]

    def _solve_piqp(self, p, c, g, h_u, x_l, x_u, b, x0) -> np.ndarray:
        """The step QP with piqp (radius 0, or where the active-set check did not settle)."""
        self.piqp_solves += 1
        if self._solver is None:
            self._setup(p, c, g, h_u, x_l, x_u, b)
        else:
            kwargs = {} if b is None else {"b": b}
            self._solver.update(
                P=np.asfortranarray(p),
                c=c,
                G=np.asfortranarray(g),
                h_u=h_u,
                x_l=x_l,
                x_u=x_u,
                **kwargs,
            )
        status = self._solver.solve()
        if status != piqp.PIQP_SOLVED:
            name = str(status).rsplit(".", 1)[-1]
            raise SolverError(
                f"piqp failed on the rest-VRP problem (36) at x={np.round(x0, 6).tolist()}: "
                f"status {name}"
            )
        return np.asarray(self._solver.result.x, dtype=float)

    # ------------------------------------------------------------------ search
    def distribution(self, x: np.ndarray, refinements: int = 2) -> np.ndarray:
        """The unique distribution (34') at the CoM x, normalized (6K,).

        Solved from w = 0, then re-solved about the result (piqp's tolerances are relative to
        the objective's size, which the second solve makes small).
        """
        xa = np.asarray(x, dtype=float)
        w = np.zeros(self.nw)
        for _ in range(1 + int(refinements)):
            w, _ = self.step(xa, w, 0.0)
        return w

    def _line_search(self, x, w, dx, dw, value: float) -> tuple[float, float]:
        """Step length along ``(dx, dw)`` and the objective there; ``(0, value)`` if none helps.

        The full step, or the minimizer of the parabola through the steps 0, 1/2 and 1 when
        that is better (a Gauss-Newton model that ignores curvature, e.g. of an active reach
        limit, overshoots and zigzags; the parabola takes the zigzag out), then halving. The
        full step is taken without trying others where the model predicted it well: at least
        3/4 of the predicted decrease realized (:attr:`predicted_change` of the step), or a
        decrease with a CoM step below 1 um (the quadratic-convergence regime).
        """
        full = self.objective(x + dx, w + dw)
        if not np.isfinite(value):
            return 1.0, full
        slack = 1e-12 * abs(value)
        if full <= value + slack and float(np.abs(dx).max()) < 1e-6:
            return 1.0, full  # the quadratic-convergence regime: the full step is right
        predicted = self.predicted_change
        if predicted < 0.0 and value - full >= 0.75 * -predicted:
            return 1.0, full  # the model holds along the step: no overshoot to take out
        half = self.objective(x + 0.5 * dx, w + 0.5 * dw)
        candidates = [(full, 1.0), (half, 0.5)]
        curvature = 2.0 * (full - 2.0 * half + value)
        if curvature > 0.0:
            slope = full - value - curvature
            best = float(np.clip(-slope / (2.0 * curvature), 0.05, 1.0))
            if abs(best - 1.0) > 0.05 and abs(best - 0.5) > 0.05:
                candidates.append((self.objective(x + best * dx, w + best * dw), best))
        new, step = min(candidates)
        while new > value + slack and step > 1e-3:
            step *= 0.5
            new = self.objective(x + step * dx, w + step * dw)
        if new > value + slack:
            return 0.0, value
        return step, new

    def solve(self, x0: np.ndarray, max_iterations: int = 30) -> tuple[np.ndarray, np.ndarray]:
        """Newton search from the CoM x0; returns ``(x, w)`` (normalized wrenches).

        The first step starts from w = 0 with the torque linearized about the target force
        (the weight, ``[0, 0, 1]``; Gauss-Newton: the residual-weighted second derivative is 0
        there anyway), later ones about the current distribution's force with the exact
        Hessian (``newton=True`` of :meth:`step`). Each step gets a backtracking line search on
        the exact objective (a step without decrease shrinks the trust region). Stops when a
        full step moves the CoM by less than 1e-7 m (the convergence is quadratic: the next
        step would be far below that; Gauss-Newton alone converged linearly, at a rate of
        about 0.04 per step, as the residual (35) at the rest VRP is not exactly 0).
        """
        x = np.asarray(x0, dtype=float).copy()
        nw = self.nw
        w = np.zeros(nw)
        force0 = np.array([0.0, 0.0, 1.0])
        value = np.inf
        radius = 0.5
        for _ in range(max_iterations):
            w_full, dx = self.step(x, w, radius, force0, newton=np.isfinite(value))
            step, new = self._line_search(x, w, dx, w_full - w, value)
            if step == 0.0:  # no decrease along the step: smaller trust region
                radius *= 0.1
                if radius < 1e-9:
                    break
                continue
            x, w, value = x + step * dx, w + step * (w_full - w), new
            force0 = self.bf @ w
            if float(np.abs(dx).max()) < 1e-7:
                break
        return x, w
