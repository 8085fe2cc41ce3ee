"""Duration search: phase durations and stance switch times of a feasible motion.

Given VRP waypoints ``V`` (Section V) and a scenario (stances, waypoint-to-stance map, robot),
:func:`plan_durations` finds the transition phase durations ``τ = [T_1..T_{n-1}]`` in
``[t_min, t_max]`` (Section IV) and the lift-off / touch-down times inside every phase whose
stances differ, such that the CoM trajectory of Section III, sampled at least every 10 ms, is
kinematically and dynamically feasible (Section V, ``FEASIBLE(x, σ, w)`` with
``w = [m (x - v)/b² - m g; 0]``) for the stance active at each sample. It follows the transition
planner of the paper's reference [16]: a per-phase search over each duration, re-validating the
complete trajectory after every change because one duration moves every CoM waypoint
(eq. (30)). The stance model is that of :mod:`dcm_gym.timing.phases`, the settings those of
:class:`~dcm_gym.timing.settings.TimingSettings`.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from dcm_gym.contacts import WrenchFeasibility
from dcm_gym.errors import BudgetExhaustedError
from dcm_gym.timing.assembly import infeasible_error, make_plan
from dcm_gym.timing.evaluate import DurationEvaluation, evaluate_problem, evaluate_problem_many
from dcm_gym.timing.phases import Problem, make_problem
from dcm_gym.timing.plan import DurationPlan
from dcm_gym.timing.proofs import check_reachable
from dcm_gym.timing.settings import BUDGET_RESERVE, TimingSettings, resolve_settings

__all__ = ["confirm_durations", "plan_durations"]


def plan_durations(
    V,
    scenario,
    *,
    xi_f=None,
    x_s=None,
    feasibility: WrenchFeasibility | None = None,
    settings: TimingSettings | None = None,
    **options,
) -> DurationPlan:
    """Find phase durations and stance switch times for a feasible motion (reference [16]).

    Phase i runs from waypoint i to i + 1; waypoint i belongs to stance
    ``scenario.waypoint_stances[i]``. Where consecutive waypoints have different stances A, B,
    the broken contacts ``A - B`` leave at a lift-off time and the made contacts ``B - A``
    touch down at a later time inside phase i; in between, the active stance is ``A ∩ B``
    (which must be non-empty). A broken contact that is re-made (paired by kind: an identical
    contact first, else first broken first re-made) stays in the air at least
    ``min_swing_time``; a contact made by a limb that is free from the start (made, never
    broken before) touches down no earlier than ``min_swing_time`` after the start. Every
    stance should stay feasible ``switch_margin`` beyond its switches.

    Search: start from ``initial_duration`` for every phase and evaluate the whole trajectory
    (Section III, sampled every ``dt`` or less, batch feasibility path); while infeasible, sweep
    over the phases (worst first) and replace each duration by the best of a bracket of
    candidates in ``[t_min, t_max]`` (log grid plus local steps), re-validating the complete
    trajectory for every candidate since one duration moves all CoM waypoints (eq. (30)). Once
    feasible, and with ``shorten``, each duration is bisected down to the shortest feasible
    value (the binary search of [16]), kept ``duration_safety`` times above it. The result is
    re-checked with samples ``check_refinement`` times denser; a failure there restarts the
    search at that density. The coordinate search is local: when it ends infeasible, it is
    restarted from each of ``restart_durations`` for every phase before giving up.

    Args:
        V: VRP waypoints v_1..v_n (n, 3) in m, world frame, n = ``scenario.n_waypoints``.
        scenario: a :class:`~dcm_gym.scenarios.Scenario` (stances, waypoint_stances, robot,
            interpolation, t_min, t_max).
        xi_f: DCM target point ξ_f (3,) in m; default ``V[-1]`` (Section V).
        x_s: CoM start point x_s (3,) in m; default ``V[0]`` (Section V).
        feasibility: :class:`~dcm_gym.contacts.WrenchFeasibility` to use (default: a new one for
            ``scenario.robot``).
        settings: the :class:`~dcm_gym.timing.TimingSettings` (default: ``TimingSettings()``).
        **options: fields of :class:`~dcm_gym.timing.TimingSettings` overriding ``settings``:
            ``dt``, ``min_swing_time``, ``switch_margin``, ``initial_duration``, ``t_min``,
            ``t_max``, ``shorten``, ``shortest_duration``, ``duration_safety``, ``max_sweeps``,
            ``grid_size``, ``check_refinement``, ``restart_durations``, ``time_budget``,
            ``max_evaluations`` (see there).

    Returns:
        A :class:`~dcm_gym.timing.plan.DurationPlan`.

    Raises:
        ShapeError, NonFiniteError, OutOfRangeError, InvalidArgumentError, ScenarioError:
            invalid arguments (each message names the argument).
        TypeError: an option that is not a field of TimingSettings.
        InfeasibleError: no durations within the bounds give a feasible motion; the message
            lists, per failing phase, the stance, the time span and whether kinematics or
            dynamics fail; ``error.report`` holds the same as a dict. Its subclass
            :class:`~dcm_gym.errors.BudgetExhaustedError` when ``time_budget`` or
            ``max_evaluations`` ran out first (the message says so and lists what was tried).
    """
    started = time.perf_counter()
    settings = resolve_settings("plan_durations", settings, options)
    problem = make_problem(V, scenario, settings, xi_f=xi_f, x_s=x_s, feasibility=feasibility)
    settings = problem.settings  # with the duration bounds set
    check_reachable(problem)  # a stance no CoM reaches: no search can succeed
    t_min, t_max = settings.t_min, settings.t_max
    floor = min(max(settings.shortest_duration, t_min), t_max)
    n_phases = len(problem.phases)
    guesses = (settings.initial_duration, *settings.restart_durations)
    first_guesses = [np.full(n_phases, float(np.clip(d, t_min, t_max))) for d in guesses]

    if settings.time_budget is not None:
        problem.deadline = started + settings.time_budget * (1.0 - BUDGET_RESERVE)
    problem.max_evaluations = settings.max_evaluations
    try:
        return _plan(problem, first_guesses, floor, started)
    except BudgetExhaustedError as exhausted:
        raise _budget_error(problem, started, str(exhausted)) from None


def confirm_durations(
    plan: DurationPlan,
    V,
    scenario,
    *,
    feasibility: WrenchFeasibility,
    xi_f=None,
    x_s=None,
    settings: TimingSettings | None = None,
    **options,
) -> DurationPlan | None:
    """``plan``'s durations re-checked with another checker: its plan if they pass, else None.

    The check of a search's result (at ``dt`` and at ``dt / check_refinement``, at the
    plan's switch margin), with ``feasibility`` (for example a stricter, body-aware one); the
    switch times are chosen anew for its masks. Costs two evaluations instead of a search.

    Args:
        plan: a :class:`DurationPlan` of ``V`` on ``scenario``.
        V: VRP waypoints (n, 3), m, as for :func:`plan_durations`.
        scenario: the :class:`~dcm_gym.scenarios.Scenario` of the plan.
        feasibility: the checker to confirm the durations with.
        xi_f: DCM target point (3,), m (default ``V[-1]``).
        x_s: CoM start point (3,), m (default ``V[0]``).
        settings: the :class:`~dcm_gym.timing.TimingSettings` (default: ``TimingSettings()``).
        **options: TimingSettings fields overriding ``settings``.
    """
    started = time.perf_counter()
    settings = resolve_settings("confirm_durations", settings, options)
    problem = make_problem(V, scenario, settings, xi_f=xi_f, x_s=x_s, feasibility=feasibility)
    problem.settings = dataclasses.replace(problem.settings, switch_margin=plan.switch_margin)
    step = problem.settings.dt
    if not evaluate_problem(problem, plan.durations, step).feasible:
        return None
    fine = evaluate_problem(problem, plan.durations, step / problem.settings.check_refinement)
    return make_plan(problem, fine, started, 0) if fine.feasible else None


def _plan(problem: Problem, first_guesses, floor: float, started: float) -> DurationPlan:
    """The searches of :func:`plan_durations`: margins x first guesses x sample refinements."""
    settings = problem.settings
    sweeps = 0
    report = None  # the search from initial_duration under the last margin, as reported
    margins = (settings.switch_margin, 0.0) if settings.switch_margin > 0.0 else (0.0,)
    for margin in margins:
        problem.settings = dataclasses.replace(settings, switch_margin=margin)
        for k, first_guess in enumerate(first_guesses):
            step, tau0 = settings.dt, first_guess
            problem.tried.append(
                f"first guess {float(first_guess[0]):g} s at switch margin {margin:g} s"
            )
            for _attempt in range(3):
                result, n_sweeps = _search(problem, tau0, step)
                sweeps += n_sweeps
                last = (result, step)
                if not result.feasible:
                    break
                if settings.shorten:
                    result = _shorten(problem, result, step, floor)
                fine = evaluate_problem(problem, result.durations, step / settings.check_refinement)
                if fine.feasible:
                    return make_plan(problem, fine, started, sweeps)
                last = (fine, step / settings.check_refinement)
                tau0 = result.durations
                step = step / settings.check_refinement
            if k == 0:
                report = last
    raise infeasible_error(problem, *report)


def _budget_error(problem: Problem, started: float, spent: str) -> BudgetExhaustedError:
    """The error of a search stopped by its budget: what ran out and what was tried."""
    name = getattr(problem.scenario, "name", "")
    tried = "; ".join(problem.tried) if problem.tried else "nothing (no evaluation fitted)"
    error = BudgetExhaustedError(
        f"the duration search for scenario {name!r} ran out of its budget ({spent}) after "
        f"{time.perf_counter() - started:.1f} s and {problem.evaluations} evaluations, before "
        f"finding feasible durations (not a proof that none exist); tried: {tried}. Raise "
        f"time_budget / max_evaluations of TimingSettings to search longer."
    )
    error.report = {
        "budget_exhausted": True,
        "evaluations": problem.evaluations,
        "seconds": time.perf_counter() - started,
        "tried": list(problem.tried),
    }
    return error


def _candidates(current: float, t_min: float, t_max: float, grid_size: int) -> np.ndarray:
    grid = np.geomspace(t_min, t_max, grid_size) if t_max > t_min else np.array([t_min])
    local = current * np.array([0.5, 0.7, 0.85, 1.2, 1.4, 2.0])
    values = np.unique(np.clip(np.concatenate((grid, local)), t_min, t_max))
    return values[np.abs(np.log(values / current)) > 1e-9]


def _sweep_order(ev: DurationEvaluation) -> list[int]:
    n = ev.phase_violation.size
    return sorted(range(n), key=lambda i: (-ev.phase_violation[i], i))


def _search(problem: Problem, tau0: np.ndarray, dt: float) -> tuple[DurationEvaluation, int]:
    """Coordinate sweeps over the phases (worst first) from ``tau0`` while infeasible."""
    settings = problem.settings
    best = evaluate_problem(problem, tau0, dt)
    sweeps = 0
    while not best.feasible and sweeps < settings.max_sweeps:
        sweeps += 1
        improved = False
        for i in _sweep_order(best):
            if best.feasible:
                break
            # every candidate differs from the best only in phase i (an improvement found
            # among them changes phase i alone), so all are evaluated in one batch and
            # taken in order as one at a time would be
            values = _candidates(
                best.durations[i], settings.t_min, settings.t_max, settings.grid_size
            )
            taus = np.repeat(best.durations[None], values.size, axis=0)
            taus[:, i] = values
            evaluations = evaluate_problem_many(problem, taus, dt)
            for ev in evaluations:
                if ev.violation < best.violation - 1e-12:
                    best, improved = ev, True
                    if ev.feasible:
                        break
            if len(evaluations) < values.size and not best.feasible:
                evaluate_problem_many(problem, taus[len(evaluations) :], dt)  # raises: spent
        if not improved:
            break
    return best, sweeps


def _shorten(
    problem: Problem, ev: DurationEvaluation, dt: float, floor: float
) -> DurationEvaluation:
    """Bisect every duration towards the shortest feasible one (>= floor), phase by phase."""
    safety = problem.settings.duration_safety
    best = ev
    for i in range(best.durations.size):
        hi = best.durations[i]
        lo = floor
        if hi <= lo * (1.0 + 1e-6):
            continue
        tau = best.durations.copy()
        tau[i] = lo
        trial = evaluate_problem(problem, tau, dt)
        if trial.feasible:
            shortest, shortest_ev = lo, trial
        else:
            shortest, shortest_ev = hi, best
            for _ in range(6):
                mid = math.sqrt(lo * hi)
                tau = best.durations.copy()
                tau[i] = mid
                trial = evaluate_problem(problem, tau, dt)
                if trial.feasible:
                    hi, shortest, shortest_ev = mid, mid, trial
                else:
                    lo = mid
                if hi / lo < 1.05:
                    break
        target = min(best.durations[i], max(floor, shortest * safety))
        if target > shortest * (1.0 + 1e-9) and target < best.durations[i]:
            tau = best.durations.copy()
            tau[i] = target
            trial = evaluate_problem(problem, tau, dt)
            best = trial if trial.feasible else shortest_ev
        else:
            best = shortest_ev
    return best
