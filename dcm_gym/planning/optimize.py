"""Optimal VRP placement of eq. (39): ``V_opt = argmin_V g(V)``, two black-box optimizers.

- :func:`nelder_mead`: the paper's baseline (Matlab fminsearch, 200 iterations, 27.8 s,
  g from 0.5 to 0.42 on its TORO case): the Nelder-Mead of
  ``scipy.optimize.minimize(method="Nelder-Mead")`` step for step (:func:`nelder_mead_steps`,
  the same iterates, evaluations and stop), with the initial simplex and every shrink step
  evaluated in one :meth:`~dcm_gym.planning.cost.CostModel.evaluate_many` call, started at
  V_ini (the rest VRPs of eq. (36) repeated by the waypoint map).
- :func:`cmaes`: a stronger black-box baseline, a small (mu/mu_w, lambda)-CMA-ES written here
  (Hansen, "The CMA Evolution Strategy: A Tutorial", 2016, default parameters), seeded; each
  generation's population is one ``evaluate_many`` call.

g(V) is piecewise constant (a count of feasible points), so both optimizers only see rank
information; both return the best V they evaluated.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from dcm_gym._validation import as_float_array
from dcm_gym.errors import InvalidArgumentError

__all__ = [
    "OptimizationResult",
    "nelder_mead",
    "nelder_mead_steps",
    "cmaes",
    "fminsearch_simplex",
]

#: scipy's stop messages (``scipy.optimize._optimize._status_message``), reproduced.
_MESSAGES = {
    "success": "Optimization terminated successfully.",
    "maxfev": "Maximum number of function evaluations has been exceeded.",
    "maxiter": "Maximum number of iterations has been exceeded.",
}


@dataclass(frozen=True)
class OptimizationResult:
    """Outcome of a VRP optimization.

    Attributes:
        V: best VRP waypoints found, (n, 3), world frame, m.
        cost: g(V) at ``V``.
        initial_cost: g(V0).
        iterations: optimizer iterations (Nelder-Mead steps or CMA-ES generations).
        evaluations: g(V) evaluations, including the initial one.
        seconds: wall-clock time of the optimization (without computing V0), s.
        history: best cost so far after each iteration, (iterations + 1,), starting with
            ``initial_cost``.
        V0: the initial waypoints.
        method: ``"nelder-mead"`` or ``"cmaes"``.
        message: the optimizer's stop reason.
    """

    V: np.ndarray
    cost: float
    initial_cost: float
    iterations: int
    evaluations: int
    seconds: float
    history: np.ndarray
    V0: np.ndarray = field(repr=False, default=None)
    method: str = ""
    message: str = ""


class _Counted:
    """Wraps g(V) on flat vectors: counts evaluations and tracks the best point.

    ``many`` evaluates rows of a (k, d) array in one batch (``function_many`` on (k, n, 3)
    when given, else one call each); counts and the best point are updated in row order, so
    a batch leaves the same state as k single calls.
    """

    def __init__(
        self,
        function: Callable[[np.ndarray], float],
        shape: tuple[int, int],
        function_many: Callable[[np.ndarray], np.ndarray] | None = None,
    ):
        self.function = function
        self.function_many = function_many
        self.shape = shape
        self.evaluations = 0
        self.best_cost = math.inf
        self.best_x: np.ndarray | None = None

    def _record(self, x: np.ndarray, value: float) -> float:
        self.evaluations += 1
        if value < self.best_cost:
            self.best_cost = value
            self.best_x = np.array(x, dtype=np.float64)
        return value

    def __call__(self, x: np.ndarray) -> float:
        value = float(self.function(np.asarray(x, dtype=np.float64).reshape(self.shape)))
        return self._record(x, value)

    def many(self, X: np.ndarray) -> np.ndarray:
        X = np.asarray(X, dtype=np.float64)
        if self.function_many is None or X.shape[0] <= 1:
            return np.array([self(x) for x in X], dtype=np.float64)
        values = np.asarray(self.function_many(X.reshape((-1, *self.shape))), dtype=np.float64)
        for x, value in zip(X, values, strict=True):
            self._record(x, float(value))
        return values


def _batched(model):
    """The model's batched cost (k, n, 3) -> (k,), or None for a plain ``.cost`` object."""
    many = getattr(model, "cost_many", None)
    return many if callable(many) else None


class _Budget(Exception):
    """No evaluations left (scipy's ``_MaxFuncCallError``)."""


def nelder_mead_steps(
    function: Callable[[np.ndarray], float],
    initial_simplex: np.ndarray,
    *,
    function_many: Callable[[np.ndarray], np.ndarray] | None = None,
    max_iterations: float = math.inf,
    max_evaluations: float = math.inf,
    xatol: float = 1e-4,
    fatol: float = 1e-4,
    adaptive: bool = False,
    callback: Callable[[np.ndarray, float], bool] | None = None,
) -> dict:
    """Nelder-Mead of ``scipy.optimize.minimize(method="Nelder-Mead")``, step for step.

    The same expressions, comparisons, sorts and stop tests as scipy 1.17's
    ``_minimize_neldermead`` (no bounds), so for the same function and initial simplex the
    evaluated points, their order, the iterates and the result are identical. The difference:
    the N + 1 points of the initial simplex and the N points of a shrink step, which do not
    depend on each other's values, go to ``function_many`` as one (k, d) batch.

    Args:
        function: f(x) for x (d,).
        initial_simplex: (d + 1, d).
        function_many: f for the rows of a (k, d) array, returning (k,); default one
            ``function`` call per row.
        max_iterations: scipy's ``maxiter`` (iterations start at 1, as there).
        max_evaluations: scipy's ``maxfev``.
        xatol: scipy's simplex-size stop tolerance.
        fatol: scipy's value-spread stop tolerance.
        adaptive: scipy's dimension-adapted coefficients.
        callback: ``callback(best_x, best_f)`` after each iteration; True stops (scipy's
            StopIteration).

    Returns:
        ``{"x", "fun", "nit", "nfev", "message", "stopped", "simplex", "values"}`` as scipy's
        result (``stopped``: the callback asked to stop).
    """
    sim = np.array(initial_simplex, dtype=np.float64)
    if sim.ndim != 2 or sim.shape[0] != sim.shape[1] + 1:
        raise InvalidArgumentError(f"initial_simplex: expected shape (d + 1, d), got {sim.shape}")
    N = sim.shape[1]
    if adaptive:
        dim = float(N)
        rho, chi, psi, sigma = 1, 1 + 2 / dim, 0.75 - 1 / (2 * dim), 1 - 1 / dim
    else:
        rho, chi, psi, sigma = 1, 2, 0.5, 0.5
    calls = [0]

    def func(x: np.ndarray) -> float:
        if calls[0] >= max_evaluations:
            raise _Budget
        calls[0] += 1
        return float(function(np.copy(x)))

    def func_many(X: np.ndarray) -> tuple[np.ndarray, bool]:
        """Values of the first rows the budget allows, and whether it ran out."""
        allowed = int(min(X.shape[0], max(max_evaluations - calls[0], 0)))
        calls[0] += allowed
        if allowed == 0:
            values = np.zeros(0)
        elif function_many is None or allowed == 1:
            values = np.array([float(function(np.copy(x))) for x in X[:allowed]])
        else:
            values = np.asarray(function_many(np.copy(X[:allowed])), dtype=np.float64)
        return values, allowed < X.shape[0]

    fsim = np.full((N + 1,), np.inf, dtype=float)
    values, _ = func_many(sim)
    fsim[: values.size] = values
    ind = np.argsort(fsim)
    sim = np.take(sim, ind, 0)
    fsim = np.take(fsim, ind, 0)
    ind = np.argsort(fsim)
    fsim = np.take(fsim, ind, 0)
    sim = np.take(sim, ind, 0)
    iterations = 1
    stopped = False
    while calls[0] < max_evaluations and iterations < max_iterations:
        try:
            if (
                np.max(np.ravel(np.abs(sim[1:] - sim[0]))) <= xatol
                and np.max(np.abs(fsim[0] - fsim[1:])) <= fatol
            ):
                break
            xbar = np.add.reduce(sim[:-1], 0) / N
            xr = (1 + rho) * xbar - rho * sim[-1]
            fxr = func(xr)
            doshrink = 0
            if fxr < fsim[0]:
                xe = (1 + rho * chi) * xbar - rho * chi * sim[-1]
                fxe = func(xe)
                if fxe < fxr:
                    sim[-1] = xe
                    fsim[-1] = fxe
                else:
                    sim[-1] = xr
                    fsim[-1] = fxr
            elif fxr < fsim[-2]:
                sim[-1] = xr
                fsim[-1] = fxr
            else:
                if fxr < fsim[-1]:  # outside contraction
                    xc = (1 + psi * rho) * xbar - psi * rho * sim[-1]
                    fxc = func(xc)
                    if fxc <= fxr:
                        sim[-1] = xc
                        fsim[-1] = fxc
                    else:
                        doshrink = 1
                else:  # inside contraction
                    xcc = (1 - psi) * xbar + psi * sim[-1]
                    fxcc = func(xcc)
                    if fxcc < fsim[-1]:
                        sim[-1] = xcc
                        fsim[-1] = fxcc
                    else:
                        doshrink = 1
                if doshrink:  # one batch: the new points depend on sim[0] only
                    shrunk = sim[0] + sigma * (sim[1:] - sim[0])
                    values, exhausted = func_many(shrunk)
                    m = values.size
                    sim[1 : 1 + m] = shrunk[:m]
                    fsim[1 : 1 + m] = values
                    if exhausted:  # scipy assigns the next point, then its call fails
                        sim[1 + m] = shrunk[m]
                        raise _Budget
            iterations += 1
        except _Budget:
            pass
        ind = np.argsort(fsim)
        sim = np.take(sim, ind, 0)
        fsim = np.take(fsim, ind, 0)
        if callback is not None and callback(sim[0], float(fsim[0])):
            stopped = True
            break
    if calls[0] >= max_evaluations:
        message = _MESSAGES["maxfev"]
    elif iterations >= max_iterations:
        message = _MESSAGES["maxiter"]
    else:
        message = _MESSAGES["success"]
    return {
        "x": sim[0],
        "fun": float(np.min(fsim)),
        "nit": iterations,
        "nfev": calls[0],
        "message": message,
        "stopped": stopped,
        "simplex": sim,
        "values": fsim,
    }


def _setup(scenario, V0, cost_model, max_iterations):
    from dcm_gym.planning.costmodel import CostModel
    from dcm_gym.planning.costmodel import cost_model as default_model
    from dcm_gym.planning.initial import initial_waypoints

    if isinstance(max_iterations, bool) or not isinstance(max_iterations, int | np.integer):
        raise InvalidArgumentError(f"max_iterations: expected an integer, got {max_iterations!r}")
    if max_iterations < 0:
        raise InvalidArgumentError(f"max_iterations: must be >= 0, got {max_iterations}")
    model = default_model(scenario) if cost_model is None else cost_model
    if not isinstance(model, CostModel) and not callable(getattr(model, "cost", None)):
        raise InvalidArgumentError(
            f"cost_model: expected a CostModel (or an object with .cost(V)), "
            f"got {type(model).__name__}"
        )
    n = scenario.n_waypoints
    V0 = initial_waypoints(scenario) if V0 is None else as_float_array("V0", V0, (n, 3)).copy()
    return model, V0


def fminsearch_simplex(x0: np.ndarray, step: float | None = None) -> np.ndarray:
    """Initial simplex of Nelder-Mead around x0, (len(x0) + 1, len(x0)).

    Args:
        x0: start point (d,).
        step: edge length along each coordinate, m; ``None`` uses Matlab fminsearch's rule
            (5 % of each nonzero coordinate, 0.00025 for zeros), which the paper used.

    Returns:
        The simplex, first row x0.
    """
    x0 = np.asarray(x0, dtype=np.float64)
    if step is None:
        deltas = np.where(x0 != 0.0, 0.05 * x0, 0.00025)
    else:
        deltas = np.full(x0.shape, float(step))
    return np.vstack([x0, x0 + np.diag(deltas)])


def nelder_mead(
    scenario,
    V0=None,
    max_iterations: int = 200,
    *,
    cost_model=None,
    initial_step: float | None = 0.05,
    xatol: float = 1e-4,
    fatol: float = 1e-4,
    stop_at_zero: bool = True,
    callback: Callable[[int, float], None] | None = None,
) -> OptimizationResult:
    """Minimize g(V) (39) with Nelder-Mead, the paper's setup.

    Args:
        scenario: the scenario.
        V0: initial waypoints (n, 3); default V_ini from the rest VRPs (36).
        max_iterations: Nelder-Mead iterations (paper: 200).
        cost_model: a :class:`~dcm_gym.planning.cost.CostModel` (or any object with a
            ``.cost(V) -> float``); default the cached Algorithm-1/batch model of the scenario.
        initial_step: edge of the initial simplex along each coordinate, m (default 5 cm, a
            step large enough to change which hull points are feasible); ``None`` uses
            fminsearch's 5 %-of-coordinate rule (see :func:`fminsearch_simplex`).
        xatol: simplex-size stop tolerance, m (fminsearch's TolX default 1e-4).
        fatol: cost-spread stop tolerance (fminsearch's TolFun default 1e-4).
        stop_at_zero: stop as soon as g(V) = 0 (nothing left to improve), without building
            the simplex when g(V0) = 0 already; benchmarks that time the full iteration count
            pass False (with ``xatol = fatol = 0``).
        callback: called as ``callback(iteration, best_cost)`` after every iteration.

    Returns:
        The :class:`OptimizationResult`; Nelder-Mead is deterministic, so equal inputs give
        equal results.
    """
    model, V0 = _setup(scenario, V0, cost_model, max_iterations)
    if initial_step is not None and not (np.isfinite(initial_step) and initial_step > 0):
        raise InvalidArgumentError(f"initial_step: must be > 0 or None, got {initial_step}")
    shape = V0.shape
    start = time.perf_counter()
    counted = _Counted(model.cost, shape, _batched(model))
    initial_cost = counted(V0.ravel())
    history = [initial_cost]

    def on_iteration(_x, _f) -> bool:
        history.append(counted.best_cost)
        if callback is not None:
            callback(len(history) - 1, counted.best_cost)
        return stop_at_zero and counted.best_cost <= 0.0  # g(V) = 0 cannot be improved

    message = "max_iterations = 0"
    iterations = 0
    if stop_at_zero and initial_cost <= 0.0:
        message = "g(V0) = 0"  # the start cannot be improved: no simplex is built
    elif max_iterations > 0:
        result = nelder_mead_steps(
            counted,
            fminsearch_simplex(V0.ravel(), initial_step),
            function_many=counted.many,
            max_iterations=int(max_iterations),
            max_evaluations=1_000_000,
            xatol=float(xatol),
            fatol=float(fatol),
            callback=on_iteration,
        )
        stopped = result["stopped"]
        message = "g(V) = 0 reached" if stopped else result["message"]
        # the iteration that hits max_iterations has no callback (as in scipy); record it too
        while not stopped and len(history) - 1 < int(result["nit"]):
            history.append(counted.best_cost)
        iterations = len(history) - 1
    seconds = time.perf_counter() - start
    best = V0.ravel() if counted.best_x is None else counted.best_x
    return OptimizationResult(
        V=best.reshape(shape).copy(),
        cost=float(counted.best_cost),
        initial_cost=float(initial_cost),
        iterations=iterations,
        evaluations=counted.evaluations,
        seconds=seconds,
        history=np.array(history),
        V0=V0,
        method="nelder-mead",
        message=message,
    )


def cmaes(
    scenario,
    V0=None,
    max_iterations: int = 200,
    *,
    cost_model=None,
    sigma0: float = 0.03,
    population: int | None = None,
    seed: int = 0,
    max_evaluations: int | None = None,
    callback: Callable[[int, float], None] | None = None,
) -> OptimizationResult:
    """Minimize g(V) (39) with a (mu/mu_w, lambda)-CMA-ES started at V0.

    The strategy samples ``lambda`` candidates ``x_k = m + sigma B D z_k`` (z standard normal)
    per generation, recombines the best ``mu = lambda / 2`` with log-decreasing weights, and
    adapts the step size by cumulative step-size adaptation and the covariance C = B D^2 B^T by
    rank-one plus rank-mu updates, with the default constants of Hansen's tutorial. Ties in
    g(V) (frequent: g counts points) are broken by the candidate order, which is seeded.

    Args:
        scenario: the scenario.
        V0: initial mean (n, 3); default V_ini from the rest VRPs (36).
        max_iterations: generations.
        cost_model: a :class:`~dcm_gym.planning.cost.CostModel` (or any object with a
            ``.cost(V) -> float``); default the cached one.
        sigma0: initial step size, m (3 cm).
        population: lambda; default ``4 + floor(3 ln d)`` with d = 3 n.
        seed: seed of the sampling; equal seeds give equal results.
        max_evaluations: optional cap on g(V) evaluations.
        callback: called as ``callback(generation, best_cost)`` after every generation.

    Returns:
        The :class:`OptimizationResult` with the best V evaluated.
    """
    model, V0 = _setup(scenario, V0, cost_model, max_iterations)
    if not (np.isfinite(sigma0) and sigma0 > 0):
        raise InvalidArgumentError(f"sigma0: must be > 0, got {sigma0}")
    d = V0.size
    lam = 4 + int(3 * math.log(d)) if population is None else int(population)
    if lam < 2:
        raise InvalidArgumentError(f"population: must be >= 2, got {population}")
    budget = math.inf if max_evaluations is None else int(max_evaluations)
    rng = np.random.default_rng(seed)
    mu = lam // 2
    weights = math.log(mu + 0.5) - np.log(np.arange(1, mu + 1))
    weights /= weights.sum()
    mu_eff = 1.0 / float(np.sum(weights**2))
    c_sigma = (mu_eff + 2.0) / (d + mu_eff + 5.0)
    d_sigma = 1.0 + 2.0 * max(0.0, math.sqrt((mu_eff - 1.0) / (d + 1.0)) - 1.0) + c_sigma
    c_c = (4.0 + mu_eff / d) / (d + 4.0 + 2.0 * mu_eff / d)
    c_1 = 2.0 / ((d + 1.3) ** 2 + mu_eff)
    c_mu = min(1.0 - c_1, 2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / ((d + 2.0) ** 2 + mu_eff))
    chi_n = math.sqrt(d) * (1.0 - 1.0 / (4.0 * d) + 1.0 / (21.0 * d * d))

    shape = V0.shape
    start = time.perf_counter()
    counted = _Counted(model.cost, shape, _batched(model))
    initial_cost = counted(V0.ravel())
    history = [initial_cost]
    mean = V0.ravel().copy()
    sigma = float(sigma0)
    p_sigma = np.zeros(d)
    p_c = np.zeros(d)
    C = np.eye(d)
    B = np.eye(d)
    D = np.ones(d)
    inv_sqrt_C = np.eye(d)
    eigen_age = 0
    message = "max_iterations reached"
    generation = 0
    if initial_cost <= 0.0:
        message, max_iterations = "g(V0) = 0", 0  # the start cannot be improved
    for generation in range(1, max_iterations + 1):
        if counted.evaluations + lam > budget:
            message = "max_evaluations reached"
            generation -= 1
            break
        z = rng.standard_normal((lam, d))
        y = (z * D) @ B.T
        x = mean + sigma * y
        values = counted.many(x)  # the population in one evaluate_many call
        order = np.argsort(values, kind="stable")[:mu]
        y_w = weights @ y[order]
        mean = mean + sigma * y_w
        p_sigma = (1 - c_sigma) * p_sigma + math.sqrt(c_sigma * (2 - c_sigma) * mu_eff) * (
            inv_sqrt_C @ y_w
        )
        norm_ps = float(np.linalg.norm(p_sigma))
        h_sigma = (
            norm_ps / math.sqrt(1 - (1 - c_sigma) ** (2 * generation))
            < (1.4 + 2.0 / (d + 1.0)) * chi_n
        )
        p_c = (1 - c_c) * p_c + (h_sigma * math.sqrt(c_c * (2 - c_c) * mu_eff)) * y_w
        rank_mu = (y[order].T * weights) @ y[order]
        delta = (1 - h_sigma) * c_c * (2 - c_c)
        C = (1 - c_1 - c_mu) * C + c_1 * (np.outer(p_c, p_c) + delta * C) + c_mu * rank_mu
        sigma *= math.exp((c_sigma / d_sigma) * (norm_ps / chi_n - 1.0))
        sigma = min(sigma, 1.0)
        eigen_age += lam
        if eigen_age > lam / (c_1 + c_mu) / d / 10.0:
            eigen_age = 0
            C = np.triu(C) + np.triu(C, 1).T
            eigenvalues, B = np.linalg.eigh(C)
            D = np.sqrt(np.maximum(eigenvalues, 1e-20))
            inv_sqrt_C = (B / D) @ B.T
        history.append(counted.best_cost)
        if callback is not None:
            callback(generation, counted.best_cost)
        if counted.best_cost <= 0.0:
            message = "g(V) = 0 reached"
            break
        if sigma * float(D.max()) < 1e-6:
            message = "step size below 1e-6 m"
            break
    seconds = time.perf_counter() - start
    return OptimizationResult(
        V=counted.best_x.reshape(shape).copy(),
        cost=float(counted.best_cost),
        initial_cost=float(initial_cost),
        iterations=int(generation),
        evaluations=counted.evaluations,
        seconds=seconds,
        history=np.array(history),
        V0=V0,
        method="cmaes",
        message=message,
    )
