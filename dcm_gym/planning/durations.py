"""Alias of the duration planner, which lives in :mod:`dcm_gym.timing` (kept for old imports).

``plan_durations``, ``evaluate_durations`` and the result types are those of
:mod:`dcm_gym.timing`; new code imports them from there.
"""

from __future__ import annotations

from dcm_gym.timing import (
    MAX_SAMPLE_STEP,
    DurationEvaluation,
    DurationPlan,
    PhaseSwitch,
    ScheduleSegment,
    SwingInterval,
    TimingSettings,
    evaluate_durations,
    plan_durations,
    plan_report,
)

__all__ = [
    "plan_durations",
    "evaluate_durations",
    "DurationEvaluation",
    "DurationPlan",
    "PhaseSwitch",
    "ScheduleSegment",
    "SwingInterval",
    "TimingSettings",
    "plan_report",
    "MAX_SAMPLE_STEP",
]
