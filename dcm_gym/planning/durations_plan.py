"""Alias of the duration planner's result types, now in :mod:`dcm_gym.timing.plan`.

Kept for old imports; new code imports them from :mod:`dcm_gym.timing`.
"""

from __future__ import annotations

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

__all__ = [
    "DurationPlan",
    "PhaseSwitch",
    "ScheduleSegment",
    "SwingInterval",
    "contact_label",
    "plan_report",
    "PAPER_PLANNER_SECONDS",
    "PAPER_MOTION_SECONDS",
]
