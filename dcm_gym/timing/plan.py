"""Result types of the duration planner: phase durations, stance switches and contact schedule.

A :class:`DurationPlan` is what the transition planner of the paper's reference [16] hands to a
whole-body controller: the phase durations ``T_1..T_{n-1}`` (Section IV's ``τ``), the lift-off and
touch-down times of every contact change, the resulting DCM/CoM :class:`~dcm_gym.dcm.Trajectory`
and the active stance at every time (``stance_at`` / ``contact_schedule``). Plans are built by
:mod:`dcm_gym.timing.assembly` from the durations that :mod:`dcm_gym.timing.search` finds.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dcm_gym._validation import as_times, finite_scalar
from dcm_gym.contacts import Contact, Stance
from dcm_gym.dcm import Trajectory, TrajectorySample
from dcm_gym.errors import InvalidArgumentError

__all__ = [
    "DurationPlan",
    "PhaseSwitch",
    "ScheduleSegment",
    "SwingInterval",
    "plan_report",
    "PAPER_PLANNER_SECONDS",
    "PAPER_MOTION_SECONDS",
]

#: Planner execution time the paper reports for ``toro_hemisphere`` (Section VI), in s.
PAPER_PLANNER_SECONDS = 1.7
#: Total motion duration the paper reports for ``toro_hemisphere`` (Section VI), in s.
PAPER_MOTION_SECONDS = 3.8


def contact_label(contact: Contact, index: int | None = None) -> str:
    """Human-readable label of a contact (its name, else its kind and index)."""
    if contact.name:
        return contact.name
    return contact.kind if index is None else f"{contact.kind}{index}"


@dataclass(frozen=True)
class PhaseSwitch:
    """Stance change inside one transition phase (phase i goes from waypoint i to i + 1).

    Before ``lift_off`` the phase's start stance is active, between ``lift_off`` and
    ``touch_down`` the intersection of the two stances (the swing), after ``touch_down`` the end
    stance.

    Attributes:
        phase: phase index i (0-based).
        from_stance: scenario stance index of waypoint i.
        to_stance: scenario stance index of waypoint i + 1.
        lift_off: time at which the broken contacts leave, in s from the start of the motion;
            ``None`` when no contact is broken in this phase.
        touch_down: time at which the made contacts touch down, in s from the start of the
            motion; ``None`` when no contact is made in this phase.
        broken: labels of the contacts broken in this phase.
        made: labels of the contacts made in this phase.
    """

    phase: int
    from_stance: int
    to_stance: int
    lift_off: float | None
    touch_down: float | None
    broken: tuple[str, ...]
    made: tuple[str, ...]


@dataclass(frozen=True)
class SwingInterval:
    """A limb in the air: a broken contact and the contact it is re-made at.

    Contacts are paired by kind, first broken first re-made (an identical contact first), as
    described in :func:`~dcm_gym.timing.plan_durations`.

    Attributes:
        from_contact: label of the contact broken at ``lift_off`` (``None`` for a limb that is in
            the air from the start of the motion).
        to_contact: label of the contact made at ``touch_down`` (``None`` for a limb that stays
            in the air until the end).
        lift_off: lift-off time in s (``None`` with ``from_contact``).
        touch_down: touch-down time in s (``None`` with ``to_contact``).
        from_position: world position of the broken contact (3,), or ``None``.
        to_position: world position of the made contact (3,), or ``None``.
    """

    from_contact: str | None
    to_contact: str | None
    lift_off: float | None
    touch_down: float | None
    from_position: np.ndarray | None = None
    to_position: np.ndarray | None = None

    @property
    def duration(self) -> float | None:
        """Swing time ``touch_down - lift_off`` in s (``None`` when one end is open)."""
        if self.lift_off is None or self.touch_down is None:
            return None
        return self.touch_down - self.lift_off


@dataclass(frozen=True)
class ScheduleSegment:
    """A time interval ``[start, end)`` with one active stance (the last one includes ``end``).

    Attributes:
        start: start time in s.
        end: end time in s.
        stance: the active :class:`~dcm_gym.contacts.Stance`.
        stance_index: scenario stance index when the active stance equals one of the scenario's
            stances, else ``None`` (the intersection of two stances during a swing).
        contacts: labels of the active contacts.
    """

    start: float
    end: float
    stance: Stance
    stance_index: int | None
    contacts: tuple[str, ...]


@dataclass(frozen=True)
class DurationPlan:
    """Phase durations and stance switches of a feasible multi-contact motion.

    Attributes:
        durations: phase durations ``T_1..T_{n-1}`` in s, (n - 1,).
        switches: one :class:`PhaseSwitch` per phase whose stances differ, in phase order.
        swings: :class:`SwingInterval` of every limb that leaves or joins the support.
        contact_schedule: consecutive :class:`ScheduleSegment` covering ``[0, duration]``.
        trajectory: the DCM/CoM :class:`~dcm_gym.dcm.Trajectory` for ``durations``.
        planner_seconds: wall-clock time of the planner, in s.
        check_dt: largest sampling step of the final feasibility check, in s.
        evaluations: number of full-trajectory feasibility evaluations.
        sweeps: number of coordinate sweeps over the phases (0 when the first guess was feasible).
        scenario_name: name of the planned scenario.
        switch_margin: time in s each stance stays feasible past its switches in this plan.
        min_swing_time: least swing time in s the plan was made for.
    """

    durations: np.ndarray
    switches: tuple[PhaseSwitch, ...]
    swings: tuple[SwingInterval, ...]
    contact_schedule: tuple[ScheduleSegment, ...]
    trajectory: Trajectory
    planner_seconds: float
    check_dt: float
    evaluations: int
    sweeps: int
    scenario_name: str = ""
    switch_margin: float = 0.0
    min_swing_time: float = 0.0
    _segment_starts: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not self.contact_schedule:
            raise InvalidArgumentError("contact_schedule: must contain at least one segment")
        starts = np.array([s.start for s in self.contact_schedule])
        object.__setattr__(self, "_segment_starts", starts)

    @property
    def duration(self) -> float:
        """Total motion duration ``Σ T_i`` in s."""
        return self.trajectory.duration

    @property
    def phase_start_times(self) -> np.ndarray:
        """Start time of every waypoint (phase i starts at waypoint i), in s, (n,)."""
        return self.trajectory.phase_start_times

    def segment_indices(self, times) -> np.ndarray:
        """Index into :attr:`contact_schedule` of the segment active at each time.

        Args:
            times: times in s, scalar or (k,), each in ``[0, duration]``.

        Returns:
            Integer array (k,).

        Raises:
            OutOfRangeError: a time outside ``[0, duration]``.
        """
        t = as_times("times", times, self.duration)
        idx = np.searchsorted(self._segment_starts, t, side="right") - 1
        return np.clip(idx, 0, len(self.contact_schedule) - 1)

    def segment_at(self, t: float) -> ScheduleSegment:
        """The schedule segment active at time ``t`` (s)."""
        return self.contact_schedule[int(self.segment_indices(finite_scalar("t", t))[0])]

    def stance_at(self, t: float) -> Stance:
        """Active stance at time ``t`` in s (the swing support between lift-off and touch-down)."""
        return self.segment_at(t).stance

    def contacts_at(self, t: float) -> tuple[str, ...]:
        """Labels of the contacts active at time ``t`` in s."""
        return self.segment_at(t).contacts

    def sample(self, times) -> TrajectorySample:
        """Sample the planned trajectory (see :meth:`dcm_gym.dcm.Trajectory.sample`)."""
        return self.trajectory.sample(times)


def plan_report(plan: DurationPlan) -> dict:
    """Summary of a plan for the demo and logs, beside the paper's Section VI figures.

    Args:
        plan: a :class:`DurationPlan`.

    Returns:
        A JSON-serialisable dict with ``planner_seconds``, ``motion_duration`` (s),
        ``durations``, ``switches``, ``evaluations``, ``sweeps``, ``check_dt`` and the paper's
        ``paper_planner_seconds`` (1.7 s) and ``paper_motion_duration`` (3.8 s).

    Raises:
        InvalidArgumentError: ``plan`` is not a DurationPlan.
    """
    if not isinstance(plan, DurationPlan):
        raise InvalidArgumentError(f"plan: expected a DurationPlan, got {type(plan).__name__}")
    return {
        "scenario": plan.scenario_name,
        "planner_seconds": float(plan.planner_seconds),
        "motion_duration": float(plan.duration),
        "n_phases": int(plan.durations.size),
        "durations": [float(t) for t in plan.durations],
        "switches": [
            {
                "phase": s.phase,
                "from_stance": s.from_stance,
                "to_stance": s.to_stance,
                "lift_off": s.lift_off,
                "touch_down": s.touch_down,
                "broken": list(s.broken),
                "made": list(s.made),
            }
            for s in plan.switches
        ],
        "swings": [
            {
                "from": w.from_contact,
                "to": w.to_contact,
                "lift_off": w.lift_off,
                "touch_down": w.touch_down,
            }
            for w in plan.swings
        ],
        "evaluations": int(plan.evaluations),
        "sweeps": int(plan.sweeps),
        "check_dt": float(plan.check_dt),
        "switch_margin": float(plan.switch_margin),
        "min_swing_time": float(plan.min_swing_time),
        "paper_planner_seconds": PAPER_PLANNER_SECONDS,
        "paper_motion_duration": PAPER_MOTION_SECONDS,
    }
