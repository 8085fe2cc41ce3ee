"""Is a VRP placement executable? Plan its durations and roll it out in PyBullet.

:func:`rollout_waypoints` is the one path from waypoints V to a verdict that ``dcm-gym rollout``,
``dcm-gym evaluate --rollouts`` and ``benchmarks/bench_rollout_success.py`` share: the duration
planner (:func:`~dcm_gym.planning.durations.plan_durations`, through :func:`plan_for_rollout`)
looks for durations whose sampled trajectory is feasible (contact wrenches and reach of
Section V) and keeps the torso clear of the world's solids; when it finds none, the verdict
says so and the failure is the planner's. Otherwise the plan is simulated
(:func:`~dcm_gym.sim.rollout.rollout_plan`) and a failure is the controller's (or the
world's), with the cause of :mod:`dcm_gym.sim.monitor`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace

import numpy as np

from dcm_gym.errors import BudgetExhaustedError, InfeasibleError, OutOfRangeError
from dcm_gym.sim.clearance import BodyAwareFeasibility, torso_clearance
from dcm_gym.timing.budget import SharedBudget
from dcm_gym.timing.search import confirm_durations

__all__ = [
    "RolloutVerdict",
    "rollout_waypoints",
    "plan_for_rollout",
    "plan_verdict",
    "simulate_verdict",
    "VERDICT_FIELDS",
    "TORSO_MARGINS",
    "OPTIONAL_MARGIN_EVALUATIONS",
]

#: Torso clearances (m) the rollout paths' duration planner asks for, in turn: it keeps the
#: first margin for which durations exist. 3 cm absorbs the torso's tracking error (its tilt,
#: its height relative to the CoM with the arms raised) where the scene leaves room for it; the
#: smaller ones keep placements that pass close to a rail executable (and the torso off it).
TORSO_MARGINS = (0.03, 0.015, 0.0)

#: Evaluations a search for a margin above the weakest may use (:func:`plan_for_rollout`): the
#: weakest margin gets the full search, the preferred ones only as much as a feasible search
#: typically needs (a few hundred), so that a scene where they fail does not spend the budget.
OPTIONAL_MARGIN_EVALUATIONS = 400

#: The last (smallest) of :data:`TORSO_MARGINS`: the planned torso must not overlap the world.
TORSO_MARGIN = TORSO_MARGINS[-1]


@dataclass(frozen=True)
class RolloutVerdict:
    """Outcome of planning and simulating one placement (SI units).

    Attributes:
        durations_feasible: the duration planner found durations whose sampled motion is
            feasible (False: the failure is attributed to planning and nothing is simulated).
        success: the rollout met every success criterion (False when not simulated).
        fell: the robot fell.
        cause: ``""`` on success, ``"planner"`` when no feasible durations were found, else the
            primary failure cause (``fell``, ``unplanned contact``, ``slip``, ``tracking``).
        events: every failure event as a dict (cause, time, limb, body, value, detail).
        com_error_max: largest CoM tracking error, m (NaN-free: 0 when not simulated).
        max_slip: largest contact slip, m.
        max_unplanned_force: largest unplanned contact force, N.
        motion_duration: planned motion duration, s (0 when not planned).
        simulated_seconds: simulated time, s.
        wall_seconds: wall time of the simulation loop, s.
        planner_seconds: wall time of the duration planner, s.
        detail: the planner's message when it failed ("no durations keep the torso clear of
            the world's solids" when durations without the torso check exist), else the detail
            of the first event of the primary cause.
        failure_time: time of the first event of the primary cause, s (0 without one).
        failure_phase: its DCM phase (0-based; -1 without one or in the final hold).
        failure_stage: where it happened, readable (``"phase 2, right_leg swinging"``,
            ``"final hold"``; empty without one).
        failure_limb: its limb or link (``"left_leg"``, ``"right_arm_lower"``, ``"torso"``).
        failure_body: the world body it touched (``"ground"``, ``"obstacle0"``).
        disturbance: the name of the disturbance it ran under (empty: none or unnamed).
        waypoints_moved: how far the planner moved the waypoints to keep the torso clear
            (:mod:`dcm_gym.sim.body_placement`), the largest coordinate change in m (0: the
            placement's own waypoints).
    """

    durations_feasible: bool
    success: bool
    fell: bool
    cause: str
    events: list = field(default_factory=list)
    com_error_max: float = 0.0
    max_slip: float = 0.0
    max_unplanned_force: float = 0.0
    motion_duration: float = 0.0
    simulated_seconds: float = 0.0
    wall_seconds: float = 0.0
    planner_seconds: float = 0.0
    detail: str = ""
    failure_time: float = 0.0
    failure_phase: int = -1
    failure_stage: str = ""
    failure_limb: str = ""
    failure_body: str = ""
    disturbance: str = ""
    waypoints_moved: float = 0.0

    def to_dict(self) -> dict:
        """JSON-ready dict of every field."""
        return asdict(self)


#: Field names of :class:`RolloutVerdict`, in order (the rollout columns of result tables).
VERDICT_FIELDS = tuple(RolloutVerdict.__dataclass_fields__)


def plan_for_rollout(
    V, scenario, *, body_clearance=TORSO_MARGINS, move_waypoints: bool = True, **kwargs
):
    """Durations for V that the humanoid can execute (the planner of the rollout paths).

    :func:`~dcm_gym.planning.durations.plan_durations` with, unless ``body_clearance`` is
    ``None``, the torso clearance of :mod:`dcm_gym.sim.clearance` added to its feasibility
    checks. ``body_clearance`` is a margin (m) or a sequence of margins in order of
    preference; the margin of the returned plan is in ``plan.torso_margin``. The search order
    keeps the time bounded where the preferred margins fail:

    1. the plan without the torso check (typically a few dozen evaluations when it exists):
       when it does not exist, no margin can succeed (a wrench/reach failure, one full
       search spent on it);
    2. that plan's durations re-checked with the torso at each margin, largest first (two
       evaluations each): the largest margin they keep is the fallback;
    3. then for each margin in order of preference down to the fallback's: a search at the
       margin, capped at :data:`OPTIONAL_MARGIN_EVALUATIONS` for all but the weakest
       (smallest) margin, whose full search's failure is the torso's (``torso_clear_only``);
       the fallback plan is returned when the searches above it fail or the budget runs out
       during them (a plan that keeps the torso clear is never lost to the budget).
       With ``move_waypoints`` on and no fallback (the plain plan's durations meet the world
       even at the weakest margin), the weakest margin's full search comes last: first the
       body-aware waypoints of :func:`~dcm_gym.sim.body_placement.torso_aware_waypoints`
       (g = 0 and the torso clear at every CoM hull point, proven by their margins) are
       planned as above with what is left of the budget (a few dozen evaluations where the
       full search at V would spend its budget and fail). ``plan.waypoints_moved`` says how
       far they moved (the largest coordinate change, m; 0 for the placement's own V).

    One budget (``time_budget`` s and ``max_evaluations`` of
    :class:`~dcm_gym.timing.TimingSettings`, default 30 s) bounds all of these searches
    together.

    Args:
        V: the placed waypoints (n, 3), m.
        scenario: the scenario.
        body_clearance: torso margin(s), m, or ``None`` for no torso check.
        move_waypoints: allow the body-aware waypoints when the torso meets the world at V.
        **kwargs: ``plan_durations`` options (TimingSettings fields, ``settings``).

    Raises:
        InfeasibleError: no durations give a feasible motion (with a clear torso); its
            ``torso_clear_only`` attribute is True when durations exist without the torso
            check.
        BudgetExhaustedError: (an InfeasibleError) the budget ran out first; the message says
            so and lists the searches tried.
        OutOfRangeError: a negative margin.
    """
    from dcm_gym.timing import plan_durations

    if body_clearance is None or "feasibility" in kwargs:
        plan = plan_durations(V, scenario, **kwargs)
        _set_margin(plan, None)
        return plan
    margins = _margins(body_clearance)
    budget = SharedBudget(kwargs, getattr(scenario, "name", ""))
    weakest = int(np.argmin(margins))
    plain, plain_error = _search(budget, "no torso check", V, scenario, None, kwargs)
    if plain is None:  # a wrench/reach failure: no torso margin can help
        plain_error.torso_clear_only = False
        raise plain_error
    checks = [BodyAwareFeasibility(scenario.robot, torso_clearance(scenario, m)) for m in margins]
    # the plain plan's durations at every margin first (two evaluations each): the largest
    # margin they keep is a fallback that a later search's budget cannot take away
    fallback = None
    for margin, feasibility in sorted(zip(margins, checks, strict=True), key=lambda c: -c[0]):
        budget.options(kwargs)  # raises if nothing is left
        plan = confirm_durations(plain, V, scenario, feasibility=feasibility, **_timing(kwargs))
        budget.spent(f"the plain plan's durations at torso margin {margin:g} m", 2)
        if plan is not None:
            fallback = (margin, plan)
            break
    for index, (margin, feasibility) in enumerate(zip(margins, checks, strict=True)):
        if fallback is not None and margin <= fallback[0]:
            _set_margin(fallback[1], fallback[0], budget)
            return fallback[1]
        cap = None if index == weakest else OPTIONAL_MARGIN_EVALUATIONS
        if index == weakest and move_waypoints and fallback is None:
            moved = _torso_aware_plan(budget, V, scenario, margins, kwargs)
            if moved is not None:
                return moved
        what = f"torso margin {margin:g} m"
        try:
            plan, error = _search(budget, what, V, scenario, feasibility, kwargs, cap)
        except BudgetExhaustedError:
            if fallback is None:
                raise
            plan, error = fallback[1], None
            margin = fallback[0]
        if plan is not None:
            _set_margin(plan, margin, budget)
            return plan
        if index == weakest:  # durations exist, but none keeps the torso clear
            error.torso_clear_only = True
            raise error
    raise AssertionError("unreachable: the weakest margin returns or raises")  # pragma: no cover


def _torso_aware_plan(budget, V, scenario, margins, kwargs):
    """The plan of the torso-aware waypoints near V within ``budget``, or ``None``."""
    from dcm_gym.sim.body_placement import torso_aware_waypoints

    V = np.asarray(V, dtype=float)
    found = torso_aware_waypoints(scenario, V)
    if found is None:
        budget.spent("torso-aware waypoints (none proven)", 0)
        return None
    budget.spent("torso-aware waypoints", 0)
    try:
        options = budget.options(kwargs)
    except BudgetExhaustedError:
        return None
    try:
        plan = plan_for_rollout(
            found[0], scenario, body_clearance=margins, move_waypoints=False, **options
        )
    except InfeasibleError:
        return None
    _set_margin(plan, plan.torso_margin, budget)
    object.__setattr__(plan, "waypoints_moved", float(np.max(np.abs(found[0] - V))))
    return plan


def _search(budget, what: str, V, scenario, feasibility, kwargs, cap: int | None = None):
    """One duration search within what is left of ``budget`` (and at most ``cap`` evaluations).

    Returns ``(plan, None)`` or ``(None, InfeasibleError)`` (also when ``cap`` ran out); a spent
    budget raises its BudgetExhaustedError at once.
    """
    from dcm_gym.timing import plan_durations

    options = budget.options(kwargs)
    if cap is not None:
        options["max_evaluations"] = min(options.get("max_evaluations", cap), cap)
    if feasibility is not None:
        options["feasibility"] = feasibility
    try:
        plan = plan_durations(V, scenario, **options)
    except BudgetExhaustedError as error:
        evaluations = error.report.get("evaluations", 0)
        if cap is None or evaluations < cap:
            raise budget.error(budget.limits(), error) from None
        budget.spent(f"{what} (stopped at {cap} evaluations)", evaluations)
        return None, error
    except InfeasibleError as error:
        budget.spent(what, error.report.get("evaluations", 0) if hasattr(error, "report") else 0)
        return None, error
    budget.spent(what, plan.evaluations)
    return plan, None


def _timing(kwargs) -> dict:
    """The planner options of ``kwargs`` without the budget (a confirmation is two checks)."""
    return {k: v for k, v in kwargs.items() if k not in ("time_budget", "max_evaluations")}


def _margins(body_clearance) -> tuple[float, ...]:
    """The torso margins to try, m (a number or a non-empty sequence of numbers >= 0)."""
    try:
        values = np.atleast_1d(np.asarray(body_clearance, dtype=float))
    except (TypeError, ValueError):
        values = np.empty((0,))
    if values.ndim != 1 or values.size == 0 or not np.all(np.isfinite(values)):
        raise OutOfRangeError(
            f"body_clearance: expected a margin or a sequence of margins in m, got "
            f"{body_clearance!r}"
        )
    if np.any(values < 0.0):
        raise OutOfRangeError(f"body_clearance: margins must be >= 0 m, got {body_clearance!r}")
    return tuple(float(v) for v in values)


def _set_margin(plan, margin: float | None, budget=None) -> None:
    """Record the torso margin on the plan and, with ``budget``, the whole planner time.

    ``planner_seconds`` of a plan from :func:`plan_for_rollout` covers every search it ran
    (the plain one, the margins tried), not only the one that produced the plan.
    """
    try:
        object.__setattr__(plan, "torso_margin", margin)
        if budget is not None:
            object.__setattr__(plan, "planner_seconds", budget.elapsed())
    except AttributeError:  # pragma: no cover - a plan type with slots
        pass


def plan_verdict(V, scenario, *, body_clearance=TORSO_MARGINS, **planner_options):
    """Plan durations for V: ``(plan, None)``, or ``(None, verdict)`` when the planner fails.

    The verdict of a planner failure has ``cause="planner"`` and the planner's first message
    line (or "no durations keep the torso clear of the world's solids"); when the budget ran
    out, the message says so. ``planner_options`` (TimingSettings fields, for example
    ``time_budget``) go to :func:`plan_for_rollout`.
    """
    try:
        plan = plan_for_rollout(
            np.asarray(V, dtype=float), scenario, body_clearance=body_clearance, **planner_options
        )
    except InfeasibleError as error:
        detail = str(error).splitlines()[0][:300]
        if getattr(error, "torso_clear_only", False) and not isinstance(
            error, BudgetExhaustedError
        ):
            detail = "no durations keep the torso clear of the world's solids"
        return None, RolloutVerdict(
            durations_feasible=False,
            success=False,
            fell=False,
            cause="planner",
            detail=detail,
        )
    return plan, None


def simulate_verdict(plan, scenario, *, seed: int = 0, hold: float = 0.5, **kwargs):
    """Simulate a planned motion and sum it up as a :class:`RolloutVerdict`.

    Args:
        plan: a duration plan (:func:`plan_for_rollout`).
        scenario: its scenario.
        seed: seed of the rollout's initial CoM offset.
        hold: simulated time after the motion, s.
        **kwargs: forwarded to :func:`~dcm_gym.sim.rollout.simulate` (gains, disturbance, ...).
    """
    from dcm_gym.sim.rollout import rollout_plan

    record = rollout_plan(plan, scenario, hold=hold, seed=seed, **kwargs)
    events = [event.to_dict() for event in record.failures]
    cause = "" if record.success else record.failure_cause
    failure = record.primary_failure
    disturbance = kwargs.get("disturbance")
    return RolloutVerdict(
        durations_feasible=True,
        success=bool(record.success),
        fell=bool(record.fell),
        cause=cause,
        events=events,
        com_error_max=float(record.com_error_max),
        max_slip=float(record.max_slip),
        max_unplanned_force=float(record.max_unplanned_force),
        motion_duration=float(record.motion_duration),
        simulated_seconds=float(record.simulated_seconds),
        wall_seconds=float(record.wall_seconds),
        planner_seconds=float(plan.planner_seconds),
        detail=failure.detail if failure is not None else "",
        failure_time=0.0 if failure is None else float(failure.time),
        failure_phase=-1 if failure is None or failure.phase is None else int(failure.phase),
        failure_stage="" if failure is None else failure.stage,
        failure_limb="" if failure is None else failure.limb,
        failure_body="" if failure is None else failure.body,
        disturbance="" if disturbance is None else disturbance.name,
        waypoints_moved=float(getattr(plan, "waypoints_moved", 0.0)),
    )


def rollout_waypoints(
    scenario,
    V,
    *,
    seed: int = 0,
    hold: float = 0.5,
    body_clearance=TORSO_MARGINS,
    **kwargs,
) -> RolloutVerdict:
    """Plan durations for the waypoints V on a scenario and simulate the motion.

    :func:`plan_verdict`, then :func:`simulate_verdict`.

    Args:
        scenario: a :class:`~dcm_gym.scenarios.Scenario`.
        V: VRP waypoints (n, 3), m.
        seed: seed of the rollout's initial CoM offset.
        hold: simulated time after the motion, s.
        body_clearance: torso clearance (m), or margins tried in turn, that the duration
            planner keeps from the world's solids (:func:`plan_for_rollout`); ``None`` plans
            on wrench and reach feasibility alone.
        **kwargs: forwarded to :func:`~dcm_gym.sim.rollout.simulate` (gains, disturbance, ...).

    Returns:
        The :class:`RolloutVerdict`.

    Raises:
        ShapeError, NonFiniteError, InvalidArgumentError: bad V or settings.
    """
    plan, failed = plan_verdict(V, scenario, body_clearance=body_clearance)
    if failed is not None:
        disturbance = kwargs.get("disturbance")
        if disturbance is not None and disturbance.name:
            failed = replace(failed, disturbance=disturbance.name)
        return failed
    return simulate_verdict(plan, scenario, seed=seed, hold=hold, **kwargs)
