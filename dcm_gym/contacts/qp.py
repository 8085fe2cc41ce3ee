"""The wrench distribution QP (34) solved with piqp, and its residual (35).

Variables are the nonnegative coefficients ``lam`` of the contact wrench cone generators
(:func:`~dcm_gym.contacts.cones.contact_wrench_generators`), so unilaterality, friction and the
centre-of-pressure limits hold by construction; a finite ``max_normal_force`` adds one linear
row per contact (each generator carries unit normal force). With ``M(x) = G_sigma(x) A`` the
problem is ``min_lam ||M(x) lam - w_d||^2 + r ||lam||^2`` s.t. ``lam >= 0``,
``sum_k lam <= f_max,k``. Only P and c change with x and w_d, so one piqp solver per stance is
set up once and updated for every query.

Internally wrenches are scaled by the robot weight m g (forces) and by ``m g L`` (torques, L the
torque length scale), so the objective's weight ``Q_w`` of (34) is
``diag(1, 1, 1, 1/L^2, 1/L^2, 1/L^2) / (m g)^2``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import piqp

from dcm_gym.contacts.cones import contact_wrench_generators
from dcm_gym.contacts.contact import Stance
from dcm_gym.errors import SolverError

__all__ = ["StanceQP", "QPSolution", "stance_generators"]


def stance_generators(stance: Stance) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World-frame generators of a stance's wrenches about the world origin.

    Returns:
        ``(forces, torques, owner)``: forces (3, n) and torques about the origin (3, n) of each
        generator, in world axes (unit normal force each), and ``owner`` (n,) the index of the
        contact each generator belongs to. About a point x the torques are
        ``torques - x x forces``.
    """
    forces, torques, owner = [], [], []
    for k, contact in enumerate(stance):
        gen = contact_wrench_generators(contact)
        rot = contact.rotation
        f = rot @ gen[:3]
        t = rot @ gen[3:] + np.cross(contact.position, f.T).T
        forces.append(f)
        torques.append(t)
        owner.append(np.full(gen.shape[1], k))
    return np.hstack(forces), np.hstack(torques), np.concatenate(owner)


@dataclass(frozen=True)
class QPSolution:
    """Raw solution of QP (34) in physical units.

    Attributes:
        coefficients: generator coefficients lam (n,), in N of normal force, clipped at 0.
        wrench: total wrench ``G_sigma(x) w*`` at the CoM (6,), N and N m, world axes.
        residual: ``eps = G_sigma(x) w* - w_d`` of eq. (35), (6,), N and N m.
        status: piqp status name (``"PIQP_SOLVED"``).
        iterations: interior-point iterations used.
    """

    coefficients: np.ndarray
    wrench: np.ndarray
    residual: np.ndarray
    status: str
    iterations: int


class StanceQP:
    """QP (34) for one stance, with a persistent piqp solver updated per query.

    Args:
        stance: the stance.
        weight: robot weight m g in N (scale of the normalized problem).
        torque_scale: length L in m that weighs torques against forces in ``Q_w``.
        regularization: r > 0, Tikhonov weight on the normalized coefficients (keeps P positive
            definite and the distribution unique; its effect on the residual is O(r)).
        eps: piqp absolute and relative tolerances.
        max_iter: piqp iteration limit.
    """

    def __init__(
        self,
        stance: Stance,
        weight: float,
        torque_scale: float = 1.0,
        regularization: float = 1e-9,
        eps: float = 1e-9,
        max_iter: int = 250,
    ) -> None:
        self.stance = stance
        self.weight = float(weight)
        self.torque_scale = float(torque_scale)
        self.regularization = float(regularization)
        forces, torques, owner = stance_generators(stance)
        self._forces = forces
        self._torques = torques
        self.owner = owner
        self.n = forces.shape[1]
        self._row_scale = np.array([1.0, 1.0, 1.0] + [1.0 / self.torque_scale] * 3)
        fmax = np.array([c.max_normal_force for c in stance])
        finite = np.flatnonzero(np.isfinite(fmax))
        solver = piqp.DenseSolver()
        solver.settings.verbose = False
        solver.settings.eps_abs = eps
        solver.settings.eps_rel = eps
        solver.settings.max_iter = max_iter
        p0 = np.asfortranarray(np.eye(self.n))
        c0 = np.zeros(self.n)
        x_l = np.zeros(self.n)
        x_u = np.full(self.n, np.inf)
        if finite.size:
            g = np.zeros((finite.size, self.n))
            for row, k in enumerate(finite):
                g[row, owner == k] = 1.0
            h_u = fmax[finite] / self.weight
            solver.setup(p0, c0, G=np.asfortranarray(g), h_u=h_u, x_l=x_l, x_u=x_u)
        else:
            solver.setup(p0, c0, x_l=x_l, x_u=x_u)
        self._solver = solver

    def matrix(self, x: np.ndarray) -> np.ndarray:
        """Normalized ``M(x) = G_sigma(x) A`` (6, n): generator wrenches about x."""
        torques = self._torques - np.cross(x, self._forces.T).T
        return np.vstack([self._forces, torques]) * self._row_scale[:, None]

    def solve(self, x: np.ndarray, wrench: np.ndarray) -> QPSolution:
        """Solve QP (34) for CoM ``x`` (3,) and desired CoM wrench ``wrench`` (6,) in N, N m.

        Raises:
            SolverError: piqp did not report ``PIQP_SOLVED``.
        """
        m = self.matrix(x)
        target = wrench * self._row_scale / self.weight
        p = m.T @ m
        p[np.diag_indices_from(p)] += self.regularization
        c = -(m.T @ target)
        self._solver.update(P=np.asfortranarray(p), c=c)
        status = self._solver.solve()
        if status != piqp.PIQP_SOLVED:
            name = str(status).rsplit(".", 1)[-1]
            raise SolverError(
                f"piqp failed on the wrench QP (34) at x={np.round(x, 6).tolist()}: status {name}"
            )
        lam = np.maximum(np.asarray(self._solver.result.x, dtype=float), 0.0)
        achieved = m @ lam
        residual = (achieved - target) / self._row_scale * self.weight
        return QPSolution(
            coefficients=lam * self.weight,
            wrench=achieved / self._row_scale * self.weight,
            residual=residual,
            status="PIQP_SOLVED",
            iterations=int(self._solver.result.info.iter),
        )
