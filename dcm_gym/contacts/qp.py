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

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
import piqp

from dcm_gym.contacts.cones import contact_wrench_generators
from dcm_gym.contacts.contact import Stance
from dcm_gym.errors import SolverError

__all__ = [
    "StanceQP",
    "QPSolution",
    "stance_generators",
    "effective_normal_force_bounds",
    "FORCE_BOUND_CAP",
]

#: Normal-force bounds above this multiple of the robot weight m g are treated as unbounded
#: (see :func:`effective_normal_force_bounds`).
FORCE_BOUND_CAP = 1e6


def effective_normal_force_bounds(stance: Stance, weight: float) -> np.ndarray:
    """Each contact's normal-force bound divided by the weight m g, inf where it cannot bind.

    A bound above ``FORCE_BOUND_CAP * m g`` (a million body weights) is treated as unbounded.

    Why such a bound cannot bind: the CoM wrenches the checks ask for are the gravity
    compensation wrench (rest VRPs (36)) and ``[m (q - v_i) / b^2 - m g; 0]`` of (37), whose
    force is at most ``(1 + D / delta_z) m g`` when the waypoints V spread over D metres
    (``b^2 = delta_z / g``, and every hull point q is a convex combination of V's rows). A
    contact realizes a force F with a normal force of about ``F / mu``, so for V within
    D = 100 m, ``delta_z >= 0.1`` m (the robot's range) and ``mu >= 0.01`` the need stays below
    about 1e5 m g, a tenth of the cap. Why the cap is needed: the bounds enter piqp's QP (34) and
    the wrench polytope as ``f_max / (m g)``; at 1e20 N on a 76 kg robot (1.3e17) piqp stops at
    its iteration limit, and the polytope's budget rows multiplied rounding errors of 1e-17 into
    facet shifts of the order of m g (g(V_ini) of toro_hemisphere went from 0.46 to 4.46).

    Returns:
        (K,) normalized bounds ``f_max,k / (m g)``, inf for unbounded contacts.
    """
    fmax = np.array([c.max_normal_force for c in stance], dtype=float) / float(weight)
    fmax[fmax > FORCE_BOUND_CAP] = np.inf
    return fmax


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


_STANCE_GENERATORS: OrderedDict[bytes, tuple[np.ndarray, np.ndarray, np.ndarray]] = OrderedDict()
_STANCE_CACHE_SIZE = 1024


def stance_generators(stance: Stance) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World-frame generators of a stance's wrenches about the world origin.

    Each contact's cone generators are built once in its contact frame
    (:func:`~dcm_gym.contacts.cones.contact_wrench_generators`) and moved with the wrench
    transform ``[[R, 0], [skew(p) R, R]]``; the result is cached per stance content.

    Returns:
        ``(forces, torques, owner)``: forces (3, n) and torques about the origin (3, n) of each
        generator, in world axes (unit normal force each), and ``owner`` (n,) the index of the
        contact each generator belongs to. About a point x the torques are
        ``torques - x x forces``. Read-only (shared).
    """
    key = stance.key
    cached = _STANCE_GENERATORS.get(key)
    if cached is not None:
        _STANCE_GENERATORS.move_to_end(key)
        return cached
    forces, torques, owner = [], [], []
    for k, contact in enumerate(stance):
        gen = contact_wrench_generators(contact)
        rot = contact.rotation
        f = rot @ gen[:3]
        t = rot @ gen[3:] + _skew(contact.position) @ f
        forces.append(f)
        torques.append(t)
        owner.append(np.full(gen.shape[1], k))
    result = (np.hstack(forces), np.hstack(torques), np.concatenate(owner))
    for array in result:
        array.setflags(write=False)
    _STANCE_GENERATORS[key] = result
    if len(_STANCE_GENERATORS) > _STANCE_CACHE_SIZE:
        _STANCE_GENERATORS.popitem(last=False)
    return result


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
        self._contact_map = None
        fmax = effective_normal_force_bounds(stance, self.weight)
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
            h_u = fmax[finite]
            solver.setup(p0, c0, G=np.asfortranarray(g), h_u=h_u, x_l=x_l, x_u=x_u)
        else:
            solver.setup(p0, c0, x_l=x_l, x_u=x_u)
        self._solver = solver

    def matrix(self, x: np.ndarray) -> np.ndarray:
        """Normalized ``M(x) = G_sigma(x) A`` (6, n): generator wrenches about x."""
        m = np.empty((6, self.n))
        m[:3] = self._forces
        m[3:] = (self._torques - _skew(np.asarray(x, dtype=float)) @ self._forces) / (
            self.torque_scale
        )
        return m

    @property
    def contact_map(self) -> np.ndarray:
        """(6K, n) map from coefficients to the stacked contact wrenches (contact frames)."""
        if self._contact_map is None:
            cmap = np.zeros((6 * len(self.stance), self.n))
            start = 0
            for k, contact in enumerate(self.stance):
                gen = contact_wrench_generators(contact)
                cmap[6 * k : 6 * k + 6, start : start + gen.shape[1]] = gen
                start += gen.shape[1]
            cmap.setflags(write=False)
            self._contact_map = cmap
        return self._contact_map

    def solve(self, x: np.ndarray, wrench: np.ndarray) -> QPSolution:
        """Solve QP (34) for CoM ``x`` (3,) and desired CoM wrench ``wrench`` (6,) in N, N m.

        Raises:
            SolverError: piqp did not report ``PIQP_SOLVED``.
        """
        m = self.matrix(x)
        target = wrench * self._row_scale / self.weight
        p = m.T @ m
        p.flat[:: self.n + 1] += self.regularization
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
