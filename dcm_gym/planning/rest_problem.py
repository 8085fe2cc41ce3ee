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

The search is Gauss-Newton on ``(x, w)`` (the bilinear torque linearized about the current
iterate, every other term exact), each step one piqp QP that also holds the cone constraints,
with a trust region on the CoM step and a backtracking line search on the exact objective. A
fixed point of the iteration is a KKT point of the exact problem. A handful of QPs per stance
replace the few hundred of a Nelder-Mead search over x.
"""

from __future__ import annotations

import numpy as np
import piqp

from dcm_gym.contacts.cones import contact_wrench_faces
from dcm_gym.contacts.qp import effective_normal_force_bounds
from dcm_gym.errors import SolverError

__all__ = ["RestProblem"]


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


class RestProblem:
    """Problem (36) with the distribution (34') for one stance.

    Args:
        stance: the stance.
        robot: the robot model (weight, reach limits, delta_z).
        weights: a :class:`~dcm_gym.planning.rest.RestWeights`.
        z_ref: reference CoM height ``mean foot height + dz``, m.
        eps: piqp tolerances.
    """

    def __init__(self, stance, robot, weights, z_ref: float, eps: float = 1e-10) -> None:
        self.stance = stance
        self.weights = weights
        self.z_ref = float(z_ref)
        contacts = list(stance)
        k = len(contacts)
        self.k = k
        length = float(weights.torque_length)
        self.length = length
        self.positions = np.array([c.position for c in contacts], dtype=float)
        self.rotations = np.array([c.rotation for c in contacts], dtype=float)
        low = []
        high = []
        for c in contacts:
            lo, hi = robot.reach[c.kind]
            low.append(lo + weights.reach_margin)
            high.append(hi - weights.reach_margin)
        self.low = np.array(low)
        self.high = np.array(high)
        nw = 6 * k
        self.nw = nw
        self.nvar = nw + 3 + 2 * k  # wrenches, CoM step, reach slacks (high, low)
        # force rows: sum_k R_k f_k; torque rows without the (p_k - x) x R_k f_k part
        blocks = self.rotations.transpose(1, 0, 2)  # (3, K, 3): R_k side by side
        zeros = np.zeros_like(blocks)
        self.bf = np.concatenate([blocks, zeros], axis=2).reshape(3, nw)
        self.btau = np.concatenate([zeros, blocks], axis=2).reshape(3, nw)
        # diagonal Q_sigma on the normalized contact wrenches (strictly convex: all > 0 is
        # required for uniqueness; RestWeights allows 0, then a floor keeps it PD)
        diag = np.array(
            [weights.tangential, weights.tangential, weights.normal] + [weights.torque] * 3
        )
        self.qsigma = np.tile(np.maximum(diag, 1e-9), k)
        # cone faces in normalized coordinates: h_f f + h_tau tau <= 0 with tau = L tau_n
        scale = np.array([1.0, 1.0, 1.0, length, length, length])
        faces = [contact_wrench_faces(c) for c in contacts]
        n_faces = sum(h.shape[0] for h, _ in faces)
        n_eq = sum(e.shape[0] for _, e in faces)
        self.n_faces = n_faces
        # rows: faces, then reach rows (filled per iterate):
        # u.dx - s_hi <= high - d0 and -u.dx - s_lo <= d0 - low
        self._g = np.zeros((n_faces + 2 * k, self.nvar))
        self._a = np.zeros((n_eq, self.nvar))
        row = eq = 0
        for i, (h, e) in enumerate(faces):
            self._g[row : row + h.shape[0], 6 * i : 6 * i + 6] = h * scale
            self._a[eq : eq + e.shape[0], 6 * i : 6 * i + 6] = e
            row += h.shape[0]
            eq += e.shape[0]
        slack = np.arange(k)
        self._g[n_faces + slack, nw + 3 + slack] = -1.0
        self._g[n_faces + k + slack, nw + 3 + k + slack] = -1.0
        self._faces = self._g[:n_faces, :nw].copy()
        fmax = effective_normal_force_bounds(stance, robot.weight)
        self.x_l = np.full(self.nvar, -np.inf)
        self.x_u = np.full(self.nvar, np.inf)
        for i in range(k):
            if np.isfinite(fmax[i]):
                self.x_u[6 * i + 2] = fmax[i]
        self.x_l[nw + 3 :] = 0.0
        self.eps = eps
        self._solver = None
        self.solves = 0

    # ------------------------------------------------------------------ exact objective
    def objective(self, x: np.ndarray, w: np.ndarray) -> float:
        """Exact value of (36) with the distribution w (normalized, (6K,)) at the CoM x."""
        wt = self.weights
        wk = w.reshape(-1, 6)
        rf = np.einsum("kij,kj->ki", self.rotations, wk[:, :3])  # world forces
        force = rf.sum(axis=0)
        arms = self.positions - x
        moment = arms[:, [1, 2, 0]] * rf[:, [2, 0, 1]] - arms[:, [2, 0, 1]] * rf[:, [1, 2, 0]]
        moment = moment.sum(axis=0)
        torque_res = self.btau @ w + moment / self.length
        force[2] -= 1.0
        value = wt.residual * float(force @ force + torque_res @ torque_res)
        value += float(self.qsigma @ (w * w))
        value += wt.height * ((x[2] - self.z_ref) / wt.height_length) ** 2
        if wt.reach > 0:
            d = np.sqrt(np.einsum("ki,ki->k", arms, arms))
            excess = np.maximum(0.0, d - self.high) ** 2 + np.maximum(0.0, self.low - d) ** 2
            value += wt.reach * float(excess.sum()) / wt.height_length**2
        return value

    def residual(self, x: np.ndarray, w: np.ndarray) -> np.ndarray:
        """Residual (35) ``G(x) w - w_d`` of the distribution w at x, normalized (6,).

        Forces over m g, torques about x over ``m g L`` (L = ``weights.torque_length``).
        """
        wk = w.reshape(-1, 6)
        rf = np.einsum("kij,kj->ki", self.rotations, wk[:, :3])
        arms = self.positions - x
        moment = np.cross(arms, rf).sum(axis=0)
        force = rf.sum(axis=0)
        force[2] -= 1.0
        return np.concatenate([force, self.btau @ w + moment / self.length])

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
        self, x0: np.ndarray, w0: np.ndarray, radius: float, force0: np.ndarray | None = None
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

        Returns:
            ``(w, dx)``: the new distribution and the CoM step.
        """
        wt = self.weights
        nw, k = self.nw, self.k
        arms = self.positions - x0
        sq = np.sqrt(wt.residual)
        # residual model r = C [dw; dx] + r0 on the 7 coupled rows (force, torque, height)
        c_mat = np.zeros((7, nw + 3))
        c_mat[:3, :nw] = self.bf
        c_mat[3:6, :nw] = self.btau
        for i in range(k):
            c_mat[3:6, 6 * i : 6 * i + 3] += _skew(arms[i]) @ self.rotations[i] / self.length
        force0 = self.bf @ w0 if force0 is None else force0
        c_mat[3:6, nw:] = _skew(force0) / self.length
        c_mat[:6] *= sq
        c_mat[6, nw + 2] = np.sqrt(wt.height) / wt.height_length
        r0 = c_mat[:, :nw] @ w0
        r0[2] -= sq
        r0[6] = np.sqrt(wt.height) * (x0[2] - self.z_ref) / wt.height_length
        nvar = self.nvar
        p = np.zeros((nvar, nvar))
        p[: nw + 3, : nw + 3] = c_mat.T @ c_mat
        c = np.zeros(nvar)
        c[: nw + 3] = c_mat.T @ r0
        idx = np.arange(nw)
        p[idx, idx] += self.qsigma
        c[:nw] += self.qsigma * w0
        reach_w = wt.reach / wt.height_length**2 if wt.reach > 0 else 0.0
        tail = np.arange(nw + 3, nvar)
        p[tail, tail] += max(reach_w, 1e-9)
        step_idx = np.arange(nw, nw + 3)
        p[step_idx, step_idx] += 1e-12
        p[idx, idx] += 1e-12
        # constraints on w0 + dw: faces, reach rows (u.dx - s_hi <= high - d0, ...)
        d = np.sqrt(np.einsum("ki,ki->k", arms, arms))
        u = -arms / np.maximum(d, 1e-12)[:, None]  # d(distance)/dx
        g = self._g
        g[self.n_faces : self.n_faces + k, nw : nw + 3] = u
        g[self.n_faces + k :, nw : nw + 3] = -u
        h_u = np.concatenate([-(self._faces @ w0), self.high - d, d - self.low])
        x_l = self.x_l.copy()
        x_u = self.x_u.copy()
        x_u[:nw] -= w0
        x_l[nw : nw + 3] = -radius
        x_u[nw : nw + 3] = radius
        b = -(self._a[:, :nw] @ w0) if self._a.shape[0] else None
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
        self.solves += 1
        if status != piqp.PIQP_SOLVED:
            name = str(status).rsplit(".", 1)[-1]
            raise SolverError(
                f"piqp failed on the rest-VRP problem (36) at x={np.round(x0, 6).tolist()}: "
                f"status {name}"
            )
        z = np.asarray(self._solver.result.x, dtype=float)
        return w0 + z[:nw], z[nw : nw + 3]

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
        limit, overshoots and zigzags; the parabola takes the zigzag out), then halving.
        """
        full = self.objective(x + dx, w + dw)
        if not np.isfinite(value):
            return 1.0, full
        slack = 1e-12 * abs(value)
        if full <= value + slack and float(np.max(np.abs(dx))) < 1e-6:
            return 1.0, full  # the quadratic-convergence regime: the full step is right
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
        """Gauss-Newton search from the CoM x0; returns ``(x, w)`` (normalized wrenches).

        The first step starts from w = 0 with the torque linearized about the target force
        (the weight, ``[0, 0, 1]``), later ones about the current distribution's force. Each
        step gets a backtracking line search on the exact objective (a step without decrease
        shrinks the trust region). Stops when a full step moves the CoM by less than 1e-7 m
        (the convergence is quadratic: the next step would be far below that).
        """
        x = np.asarray(x0, dtype=float).copy()
        nw = self.nw
        w = np.zeros(nw)
        force0 = np.array([0.0, 0.0, 1.0])
        value = np.inf
        radius = 0.5
        for _ in range(max_iterations):
            w_full, dx = self.step(x, w, radius, force0)
            step, new = self._line_search(x, w, dx, w_full - w, value)
            if step == 0.0:  # no decrease along the step: smaller trust region
                radius *= 0.1
                if radius < 1e-9:
                    break
                continue
            x, w, value = x + step * dx, w + step * (w_full - w), new
            force0 = self.bf @ w
            if float(np.max(np.abs(dx))) < 1e-7:
                break
        return x, w
