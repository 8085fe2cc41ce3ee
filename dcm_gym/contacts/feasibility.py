"""FEASIBLE(x, sigma, w) of Section V: dynamic (QP (34)-(35)) and kinematic feasibility.

Tolerance semantics (absolute, scaled by the robot weight): a CoM x is dynamically feasible
for stance sigma and desired CoM wrench w_d when the residual (35) of the QP solution satisfies
``||eps||_2 <= tolerance * m g``, forces in N and torques in N m divided by the torque length
scale L (default 1 m). The default ``tolerance = 1e-3`` is 0.75 N for a 76 kg robot, about a
1 mm shift of the centre of pressure under full weight. piqp solves to about 1e-9 m g; the
QP's regularization r adds roughly ``0.05 r m g`` to the residual of an interior wrench
(measured on the TORO stances), so r up to 1e-3 stays far below the default tolerance.

The batch path (``backend="polytope"``, default) tests the same wrench set in halfspace form:
feasible when every facet's signed distance (and every equality residual) is at most the same
``tolerance * m g``. A facet distance never exceeds the distance to the set, so the two paths
can only differ for wrenches within a few tolerances of the boundary (the QP measures the
distance about the CoM, the polytope about its reference point). Stances with more than
:data:`~dcm_gym.contacts.polytope.MAX_BOUNDED_CONTACTS` contacts of finite normal force have no
polytope (``polytope()`` returns None, with a warning) and their batches use piqp.

Kinematic feasibility: every contact point p_k lies at a distance from the CoM within the
robot's ``reach[kind]`` bounds (inclusive).
"""

from __future__ import annotations

import warnings
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from dcm_gym._validation import as_float_array, as_point, positive_scalar
from dcm_gym.contacts.contact import Stance
from dcm_gym.contacts.polytope import PolytopeTooLargeError, WrenchPolytope
from dcm_gym.contacts.qp import StanceQP
from dcm_gym.contacts.robot import RobotModel
from dcm_gym.errors import InvalidArgumentError, ShapeError

__all__ = ["WrenchFeasibility", "WrenchDistribution", "BACKENDS"]

#: Batch backends: ``"polytope"`` (cached halfspace form, one matrix product) and ``"qp"``
#: (piqp per point, the reference).
BACKENDS = ("polytope", "qp")

_CACHE_SIZE = 256


@dataclass(frozen=True)
class WrenchDistribution:
    """Result of :meth:`WrenchFeasibility.distribute`.

    Attributes:
        wrenches: contact wrenches ``w_k = [f_k; tau_k]`` (K, 6) in each contact frame at p_k,
            in N and N m (the stacked w*_sigma(x) of (34)).
        residual: ``eps = G_sigma(x) w* - w_d`` of eq. (35), (6,), N and N m, world axes.
        residual_norm: ``||eps||`` with torques divided by the torque length scale, in N.
        feasible: ``residual_norm <= tolerance * m g``.
        status: the solver status (``"PIQP_SOLVED"``).
        iterations: solver iterations.
    """

    wrenches: np.ndarray
    residual: np.ndarray
    residual_norm: float
    feasible: bool
    status: str
    iterations: int


def _check_stance(stance) -> Stance:
    if not isinstance(stance, Stance):
        raise InvalidArgumentError(f"stance: expected a Stance, got {type(stance).__name__}")
    return stance


class WrenchFeasibility:
    """Dynamic and kinematic feasibility of CoM positions for stances (Section V).

    Per-stance data (the piqp solver, the wrench polytope) is built on first use and cached by
    the stance's content key, so repeated queries on equal stances reuse it.

    Args:
        robot: the robot model (mass, gravity, reach limits).
        tolerance: residual tolerance relative to the robot weight (see module docstring).
        backend: default backend of the ``*_batch`` methods, ``"polytope"`` or ``"qp"``.
        torque_scale: length L in m weighing torques against forces in ``Q_w`` of (34).
        regularization: Tikhonov weight of QP (34) on normalized coefficients (larger values
            spread the load more evenly and add a little to residuals, see the module docstring).
    """

    def __init__(
        self,
        robot: RobotModel,
        tolerance: float = 1e-3,
        backend: str = "polytope",
        torque_scale: float = 1.0,
        regularization: float = 1e-9,
    ) -> None:
        if not isinstance(robot, RobotModel):
            raise InvalidArgumentError(f"robot: expected a RobotModel, got {type(robot).__name__}")
        self.robot = robot
        self.tolerance = positive_scalar("tolerance", tolerance)
        self.backend = self._check_backend(backend)
        self.torque_scale = positive_scalar("torque_scale", torque_scale)
        self.regularization = positive_scalar("regularization", regularization)
        self._qps: OrderedDict[bytes, StanceQP] = OrderedDict()
        self._polytopes: OrderedDict[bytes, WrenchPolytope | None] = OrderedDict()

    def __getstate__(self) -> dict:
        """Pickle support (vector envs, deepcopy): piqp solvers are rebuilt on demand."""
        state = self.__dict__.copy()
        state["_qps"] = OrderedDict()
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)

    # ------------------------------------------------------------------ helpers
    @staticmethod
    def _check_backend(backend: str | None) -> str:
        if backend not in BACKENDS:
            raise InvalidArgumentError(f"backend: must be one of {BACKENDS}, got {backend!r}")
        return backend

    @property
    def absolute_tolerance(self) -> float:
        """Residual norm bound ``tolerance * m g`` in N."""
        return self.tolerance * self.robot.weight

    def _cached(self, cache: OrderedDict, stance: Stance, build):
        key = stance.key
        if key not in cache:
            item = build(stance)
            cache[key] = item
            if len(cache) > _CACHE_SIZE:
                cache.popitem(last=False)
        else:
            item = cache[key]
            cache.move_to_end(key)
        return item

    def qp(self, stance: Stance) -> StanceQP:
        """The cached piqp QP (34) of a stance."""
        stance = _check_stance(stance)
        return self._cached(
            self._qps,
            stance,
            lambda s: StanceQP(
                s,
                self.robot.weight,
                torque_scale=self.torque_scale,
                regularization=self.regularization,
            ),
        )

    def _residual_norm(self, residual: np.ndarray) -> float:
        scaled = residual.copy()
        scaled[3:] /= self.torque_scale
        return float(np.linalg.norm(scaled))

    @staticmethod
    def _batch_inputs(points, stance, wrenches) -> tuple[np.ndarray, Stance, np.ndarray]:
        stance = _check_stance(stance)
        xa = as_float_array("X", points, (None, 3))
        wa = as_float_array("W", wrenches)
        if wa.shape == (6,):
            wa = np.broadcast_to(wa, (xa.shape[0], 6))
        elif wa.shape != (xa.shape[0], 6):
            raise ShapeError(f"W: expected shape (6,) or ({xa.shape[0]}, 6), got {wa.shape}")
        return xa, stance, wa

    # ------------------------------------------------------------------ single point
    def distribute(self, x, stance: Stance, wrench) -> WrenchDistribution:
        """Solve QP (34) with piqp: contact wrenches realizing ``wrench`` at the CoM x.

        Args:
            x: CoM position (3,) in the world frame, in m.
            stance: the stance.
            wrench: desired CoM wrench w_d (6,) ``[f; tau]`` in N, N m, world axes, about x.

        Returns:
            The distribution, its residual (35) and the feasibility verdict.

        Raises:
            SolverError: piqp failed (its status is in the message).
        """
        xa = as_point("x", x)
        stance = _check_stance(stance)
        wa = as_float_array("wrench", wrench, (6,))
        qp = self.qp(stance)
        sol = qp.solve(xa, wa)
        wrenches = (qp.contact_map @ sol.coefficients).reshape(len(stance), 6)
        norm = self._residual_norm(sol.residual)
        return WrenchDistribution(
            wrenches=wrenches,
            residual=sol.residual,
            residual_norm=norm,
            feasible=bool(norm <= self.absolute_tolerance),
            status=sol.status,
            iterations=sol.iterations,
        )

    def dynamically_feasible(self, x, stance: Stance, wrench) -> bool:
        """True if the residual (35) of QP (34) is within tolerance (piqp path)."""
        return self.distribute(x, stance, wrench).feasible

    def kinematically_feasible(self, x, stance: Stance) -> bool:
        """True if every CoM-to-contact distance lies within the robot's reach for its kind."""
        xa = as_point("x", x)
        return bool(self.kinematically_feasible_batch(xa[None, :], stance)[0])

    def feasible(self, x, stance: Stance, wrench) -> bool:
        """FEASIBLE(x, sigma, w_d): kinematically and dynamically feasible (piqp path)."""
        if not self.kinematically_feasible(x, stance):
            # still validate the wrench argument
            as_float_array("wrench", wrench, (6,))
            return False
        return self.dynamically_feasible(x, stance, wrench)

    # ------------------------------------------------------------------ batches
    def kinematically_feasible_batch(self, X, stance: Stance) -> np.ndarray:
        """Kinematic feasibility of CoM positions X (k, 3); returns bool (k,)."""
        stance = _check_stance(stance)
        xa = as_float_array("X", X, (None, 3))
        ok = np.ones(xa.shape[0], dtype=bool)
        reach = self.robot.reach
        for contact in stance:
            lo, hi = reach[contact.kind]
            dist = np.linalg.norm(xa - contact.position, axis=1)
            ok &= (dist >= lo) & (dist <= hi)
        return ok

    def dynamically_feasible_batch(
        self, X, stance: Stance, W, backend: str | None = None
    ) -> np.ndarray:
        """Dynamic feasibility of CoM positions X (k, 3) for wrenches W (k, 6) or (6,).

        Args:
            X: CoM positions (k, 3), m.
            stance: the stance.
            W: desired CoM wrenches (k, 6) (or one (6,) for all), N and N m.
            backend: ``"polytope"`` or ``"qp"``; default: the instance's backend.

        Returns:
            bool array (k,).
        """
        xa, stance, wa = self._batch_inputs(X, stance, W)
        backend = self._check_backend(self.backend if backend is None else backend)
        if backend == "qp":
            qp = self.qp(stance)
            out = np.empty(xa.shape[0], dtype=bool)
            for i in range(xa.shape[0]):
                sol = qp.solve(xa[i], wa[i])
                out[i] = self._residual_norm(sol.residual) <= self.absolute_tolerance
            return out
        polytope = self.polytope(stance)
        if polytope is None:  # too large for the double description: exact piqp fallback
            return self.dynamically_feasible_batch(xa, stance, wa, backend="qp")
        return polytope.contains(xa, wa, self.absolute_tolerance)

    def dynamic_violation_batch(self, X, stance: Stance, W) -> np.ndarray:
        """How far each CoM wrench is from feasibility, in N (a continuous margin), (k,).

        With the polytope: the largest signed facet distance at p_ref (negative inside, the
        depth below the nearest facet); for stances on the piqp fallback: the residual norm
        of (35) (0 inside). Feasible iff the value is ``<= absolute_tolerance`` in both cases.
        """
        xa, stance, wa = self._batch_inputs(X, stance, W)
        polytope = self.polytope(stance)
        if polytope is not None:
            return polytope.violation(xa, wa)
        qp = self.qp(stance)
        return np.array(
            [self._residual_norm(qp.solve(xa[i], wa[i]).residual) for i in range(xa.shape[0])]
        )

    def feasible_batch(self, X, stance: Stance, W, backend: str | None = None) -> np.ndarray:
        """FEASIBLE for many points: kinematic and dynamic feasibility, bool (k,).

        Points that are kinematically infeasible are not sent to the dynamic check.
        """
        xa, stance, wa = self._batch_inputs(X, stance, W)
        ok = self.kinematically_feasible_batch(xa, stance)
        if np.any(ok):
            idx = np.flatnonzero(ok)
            ok[idx] = self.dynamically_feasible_batch(xa[idx], stance, wa[idx], backend=backend)
        return ok

    def polytope(self, stance: Stance) -> WrenchPolytope | None:
        """The cached wrench polytope of a stance (fast path).

        Returns ``None`` (after one warning) for stances whose bounded-normal-force polytope is
        too large for the double description (see :class:`WrenchPolytope`); their batches are
        then answered by the piqp path.
        """
        stance = _check_stance(stance)
        return self._cached(self._polytopes, stance, self._build_polytope)

    def set_polytope(self, stance: Stance, polytope: WrenchPolytope) -> None:
        """Put a ready polytope of the stance into the cache (e.g. from a scene cache on disk).

        Raises:
            InvalidArgumentError: the polytope belongs to another weight or torque scale.
        """
        stance = _check_stance(stance)
        if not isinstance(polytope, WrenchPolytope):
            raise InvalidArgumentError(
                f"polytope: expected a WrenchPolytope, got {type(polytope).__name__}"
            )
        if polytope.weight != self.robot.weight or polytope.torque_scale != self.torque_scale:
            raise InvalidArgumentError(
                "polytope: weight and torque_scale must match this WrenchFeasibility "
                f"({self.robot.weight}, {self.torque_scale}), got "
                f"({polytope.weight}, {polytope.torque_scale})"
            )
        self._cached(self._polytopes, stance, lambda s: polytope)

    def cached_polytope(self, stance: Stance) -> WrenchPolytope | None:
        """The stance's polytope if it is already built (never builds one), else None."""
        return self._polytopes.get(_check_stance(stance).key)

    def _build_polytope(self, stance: Stance) -> WrenchPolytope | None:
        try:
            return WrenchPolytope(stance, self.robot.weight, torque_scale=self.torque_scale)
        except PolytopeTooLargeError as exc:
            warnings.warn(f"{exc}; falling back to the piqp path", RuntimeWarning, stacklevel=3)
            return None
