"""Rest VRPs of eq. (36): one CoM rest position per stance.

For each stance sigma_i the paper finds a VRP waypoint v_i that can serve as CoM rest position,
i.e. a CoM at which the stance can supply the gravity compensation wrench
``w_d = [-m g; 0] = [0, 0, m g, 0, 0, 0]``, by minimizing

    ||eps_sigma(x)||^2_{Q_d} + ||w_sigma(x)||^2_{Q_sigma} + ||x_z - dz||^2_{Q_z}        (36)

where ``w_sigma(x)`` are the contact wrenches of the distribution (34') below (the paper: of QP
(34)) and ``eps`` their residual (35).

Weights (diagonal, on dimensionless quantities; see :class:`RestWeights`):

- Forces are divided by the weight m g, torques by ``m g * torque_length`` (0.1 m, about half
  a foot length), heights by ``height_length`` (0.1 m), so every term is O(1) for typical
  deviations and the defaults do not depend on the robot's mass.
- ``Q_d`` (``residual = 1e3``) is large: the first term is the only one that encodes
  feasibility, and a residual of 1 % of the weight must outweigh any preference of the other
  terms. Inside the static-equilibrium region it vanishes.
- ``Q_sigma`` weighs what the paper says the term is for: tangential forces (``tangential = 1``)
  and contact torques (``torque = 1``, which centres each contact's centre of pressure); the
  normal forces a tenth of it (``normal = 0.1``). With the distribution (34') unique, the
  normal weight decides how the weight is shared between the contacts: two flat feet share it
  evenly (the CoM above their midpoint); a foot tilted by 7 degrees still takes its share (its
  tangential part costs 0.12^2 / 0.1 = 14 % of its normal force's); a hand on a wall, which
  holds weight by friction alone, costs ten times as much as a foot holding it. At 1e-3 (the
  default while the distribution was arbitrary) a tilted foot carried nothing and the rest CoM
  moved 20 cm toward the other foot; at 1 a wall hand carried up to a quarter of the weight
  and the rest plan of wall_support fell in the rollouts (at 0.1: 3-4 %). Over 20 generated
  training scenes (seeds 5000-5019) g(V_ini) has mean 0.67 and median 0.46 with
  ``normal = 0.1`` (1e-3: 1.69 and 2.27; 1: 0.55 and 0.30; Nelder-Mead on the arbitrary
  distribution before: 0.73 and 0.52).
- ``Q_z`` (``height = 1``): a 10 cm height error costs as much as a 10 % of weight tangential
  force. ``dz`` is measured from the stance's mean foot height (from all contacts when the
  stance has no foot), which equals the paper's ``x_z - dz`` on flat ground at z = 0 and keeps
  the CoM height meaningful on stairs.
- One term beyond the paper (``reach = 1e3`` on the squared reach violation divided by
  ``height_length``, as strong as the residual term): the paper defines v_i as a *feasible*
  CoM position, which includes kinematic feasibility; a squared hinge on the CoM-to-contact
  distances leaving the robot's reach (shrunk by ``reach_margin`` = 2 cm) keeps v_i inside
  the reach. It vanishes for every stance where the three paper terms already place v_i
  within reach (all shipped scenarios), so it changes nothing there.

The distribution ``w_sigma(x)`` in (36) is the unique minimizer of the first two terms
themselves, QP (34') of :mod:`dcm_gym.planning.rest_problem` (QP (34) with ``Q_w = Q_d`` and the
strictly convex regularization ``Q_sigma``). QP (34) alone is not strictly convex: with its
regularization of 1e-9 the force term depended on which of many optimal distributions piqp
returned, so a bound that never binds moved the rest VRPs by centimetres (1e6 N on a TORO
foot: 3.9 cm). With (34') the distribution is unique and (36) is one smooth problem in the CoM
and the distribution, solved per stance by a few Gauss-Newton steps, each one QP (about 3
QPs per stance instead of the 100-200 objective evaluations, each a QP, of the Nelder-Mead
search used before, the counterpart of Matlab's fminsearch that the paper used: 0.43 s for its
four stances). Each QP is solved by a small active-set method whose answer is checked against
the QP's optimality conditions (:mod:`dcm_gym.planning.rest_qp`), by piqp where the check does
not settle. The search starts at the stance's mean foot position raised by dz.
"""

from __future__ import annotations

import time
import weakref
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from dcm_gym.contacts.scenario_shape import validate_scenario
from dcm_gym.errors import InvalidArgumentError
from dcm_gym.planning.rest_problem import RestProblem

__all__ = [
    "RestWeights",
    "RestVrps",
    "solve_rest_vrps",
    "rest_vrps",
    "rest_objective",
    "scenario_feasibility",
    "cached_rest_vrps",
    "remember_rest_vrps",
]


@dataclass(frozen=True)
class RestWeights:
    """Diagonal weights of eq. (36) on dimensionless terms (see the module docstring).

    Attributes:
        residual: Q_d on the residual (35) divided by m g (torques by m g * torque_length).
        tangential: Q_sigma on the contact tangential forces divided by m g.
        normal: Q_sigma on the contact normal forces divided by m g (shares the load).
        torque: Q_sigma on the contact torques divided by m g * torque_length.
        height: Q_z on ``(x_z - z_ref) / height_length``.
        reach: weight of the squared reach violation divided by ``height_length`` (not in the
            paper; 0 disables it).
        torque_length: length scale of torques, m.
        height_length: length scale of heights and reach violations, m.
        reach_margin: the reach interval is shrunk by this much on both sides, m.
    """

    residual: float = 1e3
    tangential: float = 1.0
    normal: float = 0.1
    torque: float = 1.0
    height: float = 1.0
    reach: float = 1e3
    torque_length: float = 0.1
    height_length: float = 0.1
    reach_margin: float = 0.02

    def __post_init__(self) -> None:
        for name in ("residual", "tangential", "normal", "torque", "height", "reach"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0:
                raise InvalidArgumentError(f"weights.{name}: must be finite and >= 0, got {value}")
        for name in ("torque_length", "height_length"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0:
                raise InvalidArgumentError(f"weights.{name}: must be > 0, got {value}")
        if not np.isfinite(self.reach_margin) or self.reach_margin < 0:
            raise InvalidArgumentError("weights.reach_margin: must be >= 0")


@dataclass(frozen=True)
class RestVrps:
    """Result of :func:`solve_rest_vrps`.

    Attributes:
        vrps: rest VRPs v_i, one row per stance, (n_stances, 3), world frame, m.
        objective: value of eq. (36) (plus the reach term) at each v_i, (n_stances,).
        feasible: whether each v_i is a feasible rest CoM (kinematic and dynamic FEASIBLE
            with the gravity compensation wrench), bool (n_stances,).
        evaluations: Gauss-Newton QPs solved per stance (active-set or piqp), int (n_stances,).
        seconds: wall-clock time of the whole solve, s (paper: 0.43 s with fminsearch).
    """

    vrps: np.ndarray
    objective: np.ndarray
    feasible: np.ndarray
    evaluations: np.ndarray
    seconds: float


def _reference_height(stance, delta_z: float) -> float:
    feet = [c.position[2] for c in stance.contacts if c.kind == "foot"]
    heights = feet if feet else [c.position[2] for c in stance.contacts]
    return float(np.mean(heights)) + delta_z


def _start_point(stance, delta_z: float) -> np.ndarray:
    """The mean foot position (of all contacts without a foot) at height ``z_ref``."""
    feet = [c.position for c in stance.contacts if c.kind == "foot"]
    points = np.array(feet if feet else [c.position for c in stance.contacts])
    start = points.mean(axis=0)
    start[2] += delta_z  # the mean height of the same points: _reference_height
    return start


_PROBLEMS: OrderedDict[tuple, RestProblem] = OrderedDict()
_PROBLEMS_SIZE = 64


def _problem(stance, robot, weights: RestWeights) -> RestProblem:
    """A RestProblem for (stance, robot, weights), cached for :func:`rest_objective`."""
    key = (stance.key, robot.mass, robot.delta_z, robot.gravity, repr(robot.reach), weights)
    problem = _PROBLEMS.get(key)
    if problem is None:
        problem = RestProblem(stance, robot, weights, _reference_height(stance, robot.delta_z))
        _PROBLEMS[key] = problem
        if len(_PROBLEMS) > _PROBLEMS_SIZE:
            _PROBLEMS.popitem(last=False)
    else:
        _PROBLEMS.move_to_end(key)
    return problem


def rest_objective(x, stance, feasibility, weights: RestWeights | None = None) -> float:
    """Objective of eq. (36) (plus the reach term) at a CoM candidate x.

    The contact wrenches are the unique distribution (34') at x (see the module docstring), so
    this is ``min_w`` of the objective at x.

    Args:
        x: CoM candidate (3,), world frame, m.
        stance: the stance sigma_i.
        feasibility: a ``WrenchFeasibility`` for the scenario's robot.
        weights: term weights; default :class:`RestWeights`.

    Returns:
        The objective value (dimensionless, >= 0).
    """
    from dcm_gym._validation import as_point

    weights = RestWeights() if weights is None else weights
    xa = as_point("x", x)
    problem = _problem(stance, feasibility.robot, weights)
    return problem.objective(xa, problem.distribution(xa))


_FEASIBILITY: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_REST: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def scenario_feasibility(scenario):
    """The cached ``WrenchFeasibility`` of a scenario's robot (piqp default backend)."""
    from dcm_gym.contacts import WrenchFeasibility

    validate_scenario(scenario)
    checker = _FEASIBILITY.get(scenario)
    if checker is None:
        checker = WrenchFeasibility(scenario.robot)
        _FEASIBILITY[scenario] = checker
    return checker


def solve_rest_vrps(
    scenario,
    weights: RestWeights | None = None,
    *,
    feasibility=None,
    max_evaluations: int = 60,
) -> RestVrps:
    """Solve eq. (36) for every stance of a scenario (Gauss-Newton, one QP per step).

    Args:
        scenario: a :class:`~dcm_gym.scenarios.Scenario` (``.stances``, ``.robot``).
        weights: term weights; default :class:`RestWeights`.
        feasibility: a ``WrenchFeasibility``; default one cached per scenario.
        max_evaluations: Gauss-Newton steps (one QP each) allowed per stance.

    Returns:
        The rest VRPs, their objective values, feasibility flags and the solve time.
    """
    weights = RestWeights() if weights is None else weights
    if not isinstance(weights, RestWeights):
        raise InvalidArgumentError(f"weights: expected RestWeights, got {type(weights).__name__}")
    if isinstance(max_evaluations, bool) or int(max_evaluations) < 1:
        raise InvalidArgumentError(f"max_evaluations: must be >= 1, got {max_evaluations}")
    max_evaluations = int(max_evaluations)
    feasibility = scenario_feasibility(scenario) if feasibility is None else feasibility
    robot = feasibility.robot
    start_time = time.perf_counter()
    count = len(scenario.stances)
    vrps = np.zeros((count, 3))
    objective = np.zeros(count)
    evaluations = np.zeros(count, dtype=np.int64)
    feasible = np.zeros(count, dtype=bool)
    for k, stance in enumerate(scenario.stances):
        start = _start_point(stance, robot.delta_z)  # its height is the reference z_ref
        problem = RestProblem(stance, robot, weights, float(start[2]))
        x, w = problem.solve(start, max_iterations=max_evaluations)
        vrps[k] = x
        objective[k] = problem.objective(x, w)
        evaluations[k] = problem.solves
        feasible[k] = _feasible(x, w, problem, stance, feasibility)
    seconds = time.perf_counter() - start_time
    return RestVrps(vrps, objective, feasible, evaluations, seconds)


def _feasible(x, w, problem: RestProblem, stance, feasibility) -> bool:
    """FEASIBLE(x, sigma, w_d) for the rest VRP x, with w the distribution (34') found there.

    w satisfies the contact constraints, so its residual bounds QP (34)'s from above: within
    the tolerance it settles the answer without a QP (34) solve; otherwise piqp decides.
    """
    # kinematic feasibility (WrenchFeasibility.kinematically_feasible: every CoM-to-contact
    # distance within the robot's reach) from the problem's arrays
    arms = problem.positions - x
    d = np.sqrt(np.einsum("ki,ki->k", arms, arms))
    if not bool(((d >= problem.reach_limits[:, 0]) & (d <= problem.reach_limits[:, 1])).all()):
        return False
    weight = feasibility.robot.weight
    residual = problem.residual(x, w) * weight
    residual[3:] *= problem.length / feasibility.torque_scale
    if float(np.linalg.norm(residual)) <= 0.5 * feasibility.absolute_tolerance:
        return True
    return feasibility.feasible(x, stance, feasibility.robot.weight_wrench)


def cached_rest_vrps(scenario) -> RestVrps | None:
    """The default-weight rest VRPs of a scenario object if already solved, else None."""
    return _REST.get(scenario)


def remember_rest_vrps(scenario, result: RestVrps) -> None:
    """Use ``result`` as the default-weight rest VRPs of this scenario object (scene caches).

    Raises:
        InvalidArgumentError: not a RestVrps or the wrong number of stances.
    """
    validate_scenario(scenario)
    if not isinstance(result, RestVrps):
        raise InvalidArgumentError(f"result: expected RestVrps, got {type(result).__name__}")
    if np.shape(result.vrps) != (len(scenario.stances), 3):
        raise InvalidArgumentError(
            f"result: expected vrps of shape ({len(scenario.stances)}, 3), "
            f"got {np.shape(result.vrps)}"
        )
    _REST[scenario] = result


def rest_vrps(scenario, weights: RestWeights | None = None) -> np.ndarray:
    """Rest VRPs of eq. (36), one per stance, (n_stances, 3), world frame, m.

    Results for the default weights are cached per scenario object.

    Args:
        scenario: the scenario.
        weights: term weights; default :class:`RestWeights`.

    Returns:
        A fresh copy of the rest VRPs.
    """
    validate_scenario(scenario)
    if weights is None:
        cached = _REST.get(scenario)
        if cached is None:
            cached = solve_rest_vrps(scenario)
            _REST[scenario] = cached
        return cached.vrps.copy()
    return solve_rest_vrps(scenario, weights).vrps
