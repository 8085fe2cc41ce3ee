"""A first-order VRP placement: a trust-region bundle method on the certificate margins.

:func:`dcm_gym.planning.robust.robust_placement` minimizes the margin objective

    ``h(V) = max_i m_i(V) + weight * mean_i max(m_i(V), -cap)``

with Nelder-Mead, seeing only its values. Each margin ``m_i`` is a maximum of smooth functions
of V whose active one is known exactly, and
:meth:`~dcm_gym.planning.certificate.FeasibilityCertificate.margins_and_gradient` gives its
(sub)gradient in closed form. :func:`margin_descent` uses them: at the current V it models
every margin by the largest of its linearizations (cuts) at V and at the trial points rejected
since V was accepted, minimizes the model of h inside a trust region (a small linear program,
the epigraph form: ``min t + weight * mean(s)`` with ``cuts <= t``, ``cuts <= s_i``,
``s_i >= -cap``), and accepts the step when h falls by at least a tenth of what the model
predicted, growing or shrinking the region as usual. Rejected steps add their cuts, which is
what gets the method over the kinks where the active row changes (a bundle method; see
Kiwiel, "Methods of Descent for Nondifferentiable Optimization", 1985).

``h < 0`` proves g(V) = 0 (eq. (38)); the method stops as soon as ``max_i m_i <= -target``
unless ``stop_at_zero`` is off.

Off the feasible set the margins say little about g: the worst point of a hull can be far out
while most of its points pass. When the margin phase ends without proving g = 0, a second
phase minimizes the smoothed count of :mod:`dcm_gym.planning.smoothed_cost` (every kept hull
point's violation through a sigmoid, with its exact gradient) by L-BFGS-B in the same box, at
decreasing temperatures, starting from the lowest-g V so far. The result is the lowest-g V
that either phase reached (g evaluated exactly by the cost model).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linprog

from dcm_gym._validation import as_float_array
from dcm_gym.errors import InvalidArgumentError

__all__ = ["MarginDescent", "margin_descent"]


@dataclass(frozen=True)
class MarginDescent:
    """Outcome of :func:`margin_descent`.

    Attributes:
        V: (n, 3) waypoints, m, inside ``V0 +- region``.
        margins: (n,) certificate margins at V (``<= 0``: every hull point feasible).
        objective: h(V).
        cost: g(V) of (38).
        evaluations: margin-and-gradient evaluations, plus the smoothed count's.
        iterations: linear programs solved (margin phase).
        seconds: wall time, s.
        history: h after each accepted step, starting with h(V0).
    """

    V: np.ndarray
    margins: np.ndarray
    objective: float
    cost: float
    evaluations: int
    iterations: int
    seconds: float
    history: list[float] = field(default_factory=list)


def margin_descent(
    scenario,
    V0=None,
    *,
    region: float = 0.3,
    max_iterations: int = 20,
    weight: float = 0.1,
    cap: float = 0.05,
    radius: float = 0.05,
    target: float = 0.0,
    stop_at_zero: bool = True,
    start=None,
    smooth_iterations: int = 10,
    temperatures: tuple[float, ...] = (0.05, 0.01, 0.003),
    smooth_points: int = 200,
    cost_model=None,
    certificate=None,
) -> MarginDescent:
    """Minimize the margin objective h(V) inside ``V0 +- region`` with exact (sub)gradients.

    Args:
        scenario: the scenario.
        V0: start and box centre, (n, 3); default V_ini (rest VRPs (36)).
        region: half extent of the box around V0, m (> 0).
        max_iterations: trust-region steps (linear programs), >= 1.
        weight: weight of the mean term of h (>= 0).
        cap: margins below ``-cap`` no longer count in the mean term (>= 0).
        radius: initial trust-region half extent, m (> 0).
        target: stop once every margin is ``<= -target`` (with ``stop_at_zero``), >= 0.
        stop_at_zero: stop at the first V whose margins prove g = 0 (and reach ``target``).
        start: the first iterate, (n, 3), clipped into the box; default V0.
        smooth_iterations: L-BFGS-B iterations per temperature of the second phase (0: no
            second phase), >= 0.
        temperatures: the smoothed count's temperatures, in order, each > 0.
        smooth_points: hull points per waypoint in the smoothed count, >= 1.
        cost_model: a default-point, batch-backend CostModel; default the cached one.
        certificate: what gives the margins: an object with ``waypoint_margins(V)`` and
            ``margins_and_gradient(V)`` whose margins are at least the cost model's
            certificate margins (so that margins <= 0 still prove g = 0), for example
            :class:`~dcm_gym.sim.body_placement.TorsoAwareMargins`; default the model's
            :class:`~dcm_gym.planning.certificate.FeasibilityCertificate`.

    Returns:
        The :class:`MarginDescent`: of the accepted iterates (V0 included), the one with the
        lowest g(V), ties broken by h. Off the feasible set h and g can disagree, so g is
        evaluated at every accepted V whose margins do not already prove g = 0.

    Raises:
        InvalidArgumentError: a non-positive region, radius or iteration count, or a negative
            weight, cap or target.
        ShapeError, NonFiniteError: bad V0.
    """
    from dcm_gym.planning.certificate import certificate_for
    from dcm_gym.planning.costmodel import cost_model as default_model
    from dcm_gym.planning.initial import initial_waypoints
    from dcm_gym.planning.robust import margin_objective

    for name, value in (("region", region), ("radius", radius)):
        if not np.isfinite(value) or value <= 0.0:
            raise InvalidArgumentError(f"{name}: must be finite and > 0 m, got {value}")
    if isinstance(max_iterations, bool) or int(max_iterations) < 1:
        raise InvalidArgumentError(f"max_iterations: must be >= 1, got {max_iterations}")
    for name, value in (("weight", weight), ("cap", cap), ("target", target)):
        if not np.isfinite(value) or value < 0.0:
            raise InvalidArgumentError(f"{name}: must be finite and >= 0, got {value}")
    if isinstance(smooth_iterations, bool) or int(smooth_iterations) < 0:
        raise InvalidArgumentError(f"smooth_iterations: must be >= 0, got {smooth_iterations}")
    temperatures = tuple(float(t) for t in temperatures)
    if not all(np.isfinite(t) and t > 0.0 for t in temperatures):
        raise InvalidArgumentError(f"temperatures: each must be > 0, got {temperatures}")
    if isinstance(smooth_points, bool) or int(smooth_points) < 1:
        raise InvalidArgumentError(f"smooth_points: must be >= 1, got {smooth_points}")
    model = default_model(scenario) if cost_model is None else cost_model
    certificate = certificate_for(model) if certificate is None else certificate
    V0 = initial_waypoints(scenario) if V0 is None else as_float_array("V0", V0, (model.n, 3))
    low, high = V0 - region, V0 + region
    n = model.n

    def h(margins: np.ndarray) -> float:
        return margin_objective(margins, weight, cap)

    def done(margins: np.ndarray) -> bool:  # target >= 0: every margin <= -target proves g = 0
        return stop_at_zero and bool(np.all(margins <= -target))

    began = time.perf_counter()
    V = V0.copy() if start is None else np.clip(as_float_array("start", start, V0.shape), low, high)
    margins, J = certificate.margins_and_gradient(V)
    value = h(margins)
    evaluations, iterations = 1, 0
    history = [value]
    best_g = [float(model.cost(V)), value, V]  # the lowest g seen at an accepted V (then h)
    cuts = [(V.copy(), margins, J)]  # linearizations of the margins: at V, then rejected trials
    rho = float(radius)
    while iterations < int(max_iterations) and not done(margins) and rho > 1e-6:
        iterations += 1
        step, predicted = _model_step(cuts, V, low, high, rho, weight, cap, n)
        if step is None or value - predicted <= 1e-10:
            if len(cuts) == 1:
                rho *= 0.25  # the model sees no descent at this radius
                continue
            cuts = cuts[:1]
            rho *= 0.5
            continue
        trial = np.clip(V + step, low, high)
        trial_margins, trial_J = certificate.margins_and_gradient(trial)
        evaluations += 1
        trial_value = h(trial_margins)
        ratio = (value - trial_value) / (value - predicted)
        if ratio >= 0.1:
            V, margins, J, value = trial, trial_margins, trial_J, trial_value
            history.append(value)
            cuts = [(V.copy(), margins, J)]
            g = 0.0 if np.max(margins) <= 0.0 else float(model.cost(V))
            if (g, value) < (best_g[0], best_g[1]):
                best_g = [g, value, V]
            if ratio >= 0.75 and np.max(np.abs(step)) >= 0.9 * rho:
                rho = min(2.0 * rho, region)
        else:
            cuts.append((trial, trial_margins, trial_J))
            if len(cuts) > 8:
                cuts = cuts[:1] + cuts[-7:]
            rho *= 0.5
    if best_g[0] > 0.0 and int(smooth_iterations) > 0 and temperatures:
        smoothed = _smoothed_descent(
            model,
            best_g[2],
            best_g[0],
            (low, high),
            int(smooth_iterations),
            temperatures,
            int(smooth_points),
        )
        evaluations += smoothed[2]
        if smoothed[0] < best_g[0]:
            best_g = [smoothed[0], np.inf, smoothed[1]]
    if best_g[2] is not V:  # an earlier V had the lower g (h and g disagree off g = 0)
        V = best_g[2]
        margins = certificate.waypoint_margins(V)
        value = h(margins)
    seconds = time.perf_counter() - began
    return MarginDescent(
        V=V,
        margins=margins,
        objective=value,
        cost=best_g[0],
        evaluations=evaluations,
        iterations=iterations,
        seconds=seconds,
        history=history,
    )


def _smoothed_descent(model, V, g, box, iterations, temperatures, points):
    """L-BFGS-B on the smoothed count at each temperature, from the previous end point.

    ``g`` is g(V) of the start (the caller has it); ``box`` is ``(low, high)``. Returns
    ``(g, V, evaluations)`` of the lowest g(V) among V and the end points, each g exact (by
    the cost model).
    """
    from scipy.optimize import minimize

    from dcm_gym.planning.smoothed_cost import SmoothedCost

    smoothed = SmoothedCost(model, max_points=points)
    shape = V.shape
    low, high = box
    bounds = list(zip(low.ravel(), high.ravel(), strict=True))
    best = (g, V)  # g(V), known to the caller
    evaluations = 0
    for temperature in temperatures:

        def objective(x: np.ndarray, temperature=temperature):
            value, gradient, _ = smoothed(x.reshape(shape), temperature=temperature)
            return value, gradient.ravel()

        found = minimize(
            objective,
            V.ravel(),
            jac=True,
            method="L-BFGS-B",
            bounds=bounds,
            options={"maxiter": iterations},
        )
        evaluations += int(found.nfev)
        V = np.clip(found.x.reshape(shape), low, high)
        g = float(model.cost(V))
        if g < best[0]:
            best = (g, V)
    return best[0], best[1], evaluations


def _model_step(cuts, V, low, high, rho, weight, cap, n):
    """The step minimizing the cutting-plane model of h in the trust region, and its value.

    Variables ``x = [delta (3n), t, s (n)]``; each cut ``(W, m, J)`` gives, per waypoint i,
    the affine model ``m_i + J_i . (V + delta - W)`` of margin i, bounded above by t and s_i.
    """
    d = 3 * n
    rows, rhs = [], []
    for W, m, J in cuts:
        G = J.reshape(n, d)
        offset = m + G @ (V - W).ravel()  # the cut's value at delta = 0
        for slot in (d, None):  # <= t, then <= s_i
            A = np.zeros((n, d + 1 + n))
            A[:, :d] = G
            if slot is None:
                A[:, d + 1 :] = -np.eye(n)
            else:
                A[:, d] = -1.0
            rows.append(A)
            rhs.append(-offset)
    c = np.zeros(d + 1 + n)
    c[d] = 1.0
    c[d + 1 :] = weight / n
    lower = np.maximum((low - V).ravel(), -rho)
    upper = np.minimum((high - V).ravel(), rho)
    bounds = list(zip(lower, upper, strict=True)) + [(None, None)] + [(-cap, None)] * n
    solved = linprog(
        c, A_ub=np.vstack(rows), b_ub=np.concatenate(rhs), bounds=bounds, method="highs"
    )
    if solved.status != 0:
        return None, np.inf
    return solved.x[:d].reshape(n, 3), float(solved.fun)
