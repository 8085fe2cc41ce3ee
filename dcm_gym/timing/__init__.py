"""Duration planner (reference [16] of the paper): phase durations and stance switch times.

For VRP waypoints ``V`` (Section V) it finds the transition phase durations
``τ = [T_1..T_{n-1}]`` in ``[t_min, t_max]`` (Section IV) and the lift-off / touch-down times
for which the CoM trajectory of Section III is feasible at every sample (Section V).

- :mod:`~dcm_gym.timing.settings`: :class:`TimingSettings`, the one settings object.
- :mod:`~dcm_gym.timing.phases`: the phase model (stances, swing supports, swing pairs).
- :mod:`~dcm_gym.timing.evaluate`: :func:`evaluate_durations`, one duration vector checked.
- :mod:`~dcm_gym.timing.search`: :func:`plan_durations`, the coordinate search of [16].
- :mod:`~dcm_gym.timing.assembly`: the plan (or the infeasibility report) of a search.
- :mod:`~dcm_gym.timing.plan`: :class:`DurationPlan` and its parts, :func:`plan_report`.
- :mod:`~dcm_gym.timing.budget`: :class:`SharedBudget`, one budget over several searches.

Sits at the planning level: numpy and the dcm, contacts and planning packages only.
"""

from __future__ import annotations

from dcm_gym.timing.budget import SharedBudget
from dcm_gym.timing.evaluate import DurationEvaluation, evaluate_durations
from dcm_gym.timing.plan import (
    PAPER_MOTION_SECONDS,
    PAPER_PLANNER_SECONDS,
    DurationPlan,
    PhaseSwitch,
    ScheduleSegment,
    SwingInterval,
    contact_label,
    plan_report,
)
from dcm_gym.timing.search import confirm_durations, plan_durations
from dcm_gym.timing.settings import DEFAULT_TIME_BUDGET, MAX_SAMPLE_STEP, TimingSettings

__all__ = [
    "DEFAULT_TIME_BUDGET",
    "MAX_SAMPLE_STEP",
    "PAPER_MOTION_SECONDS",
    "PAPER_PLANNER_SECONDS",
    "DurationEvaluation",
    "DurationPlan",
    "PhaseSwitch",
    "ScheduleSegment",
    "SharedBudget",
    "SwingInterval",
    "TimingSettings",
    "confirm_durations",
    "contact_label",
    "evaluate_durations",
    "plan_durations",
    "plan_report",
]
