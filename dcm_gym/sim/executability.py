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

from dataclasses import asdict, dataclass, field

import numpy as np

from dcm_gym.errors import InfeasibleError
from dcm_gym.sim.clearance import BodyAwareFeasibility, torso_clearance

__all__ = ["RolloutVerdict", "rollout_waypoints", "plan_for_rollout", "VERDICT_FIELDS"]

#: Torso clearance (m) the rollout paths' duration planner keeps from the world's solids: the
#: planned torso must not overlap them; contact from tracking errors is then the controller's.
TORSO_MARGIN = 0.0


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

    def to_dict(self) -> dict:
        """JSON-ready dict of every field."""
        return asdict(self)


#: Field names of :class:`RolloutVerdict`, in order (the rollout columns of result tables).
VERDICT_FIELDS = tuple(RolloutVerdict.__dataclass_fields__)


def plan_for_rollout(V, scenario, *, body_clearance: float | None = TORSO_MARGIN, **kwargs):
    """Durations for V that the humanoid can execute (the planner of the rollout paths).

    :func:`~dcm_gym.planning.durations.plan_durations` with, unless ``body_clearance`` is
    ``None``, the torso clearance of :mod:`dcm_gym.sim.clearance` (margin in m) added to its
    feasibility checks.

    Raises:
        InfeasibleError: no durations give a feasible motion (with a clear torso).
    """
    from dcm_gym.planning.durations import plan_durations

    if body_clearance is not None:
        kwargs.setdefault(
            "feasibility",
            BodyAwareFeasibility(scenario.robot, torso_clearance(scenario, body_clearance)),
        )
    return plan_durations(V, scenario, **kwargs)


def rollout_waypoints(
    scenario,
    V,
    *,
    seed: int = 0,
    hold: float = 0.5,
    body_clearance: float | None = TORSO_MARGIN,
    **kwargs,
) -> RolloutVerdict:
    """Plan durations for the waypoints V on a scenario and simulate the motion.

    Args:
        scenario: a :class:`~dcm_gym.scenarios.Scenario`.
        V: VRP waypoints (n, 3), m.
        seed: seed of the rollout's initial CoM offset.
        hold: simulated time after the motion, s.
        body_clearance: torso clearance (m) the duration planner keeps from the world's solids
            (:func:`plan_for_rollout`); ``None`` plans on wrench and reach feasibility alone.
        **kwargs: forwarded to :func:`~dcm_gym.sim.rollout.simulate` (gains, disturbance, ...).

    Returns:
        The :class:`RolloutVerdict`.

    Raises:
        ShapeError, NonFiniteError, InvalidArgumentError: bad V or settings.
    """
    from dcm_gym.sim.rollout import rollout_plan

    V = np.asarray(V, dtype=float)
    try:
        plan = plan_for_rollout(V, scenario, body_clearance=body_clearance)
    except InfeasibleError as error:
        detail = str(error).splitlines()[0][:300]
        if body_clearance is not None:
            try:  # tell a torso-clearance failure from a wrench/reach one
                plan_for_rollout(V, scenario, body_clearance=None)
                detail = "no durations keep the torso clear of the world's solids"
            except InfeasibleError:
                pass
        return RolloutVerdict(
            durations_feasible=False,
            success=False,
            fell=False,
            cause="planner",
            detail=detail,
        )
    record = rollout_plan(plan, scenario, hold=hold, seed=seed, **kwargs)
    events = [event.to_dict() for event in record.failures]
    cause = "" if record.success else record.failure_cause
    primary = [e for e in events if e["cause"] == cause] or events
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
        detail=primary[0]["detail"] if primary else "",
    )
