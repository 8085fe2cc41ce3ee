"""Contact schedules for the whole-body controller: which limb holds which contact when.

A :class:`LimbSchedule` turns a sequence of timed stances (from a
:class:`~dcm_gym.planning.durations_plan.DurationPlan`, or made by hand with
:func:`schedule_from_switch_times`) into per-limb contact intervals and swing intervals. Contacts
are assigned to the humanoid's limbs by kind: in the first stance, feet and hands are given to the
right or left limb by their lateral position; a contact made later goes to a free limb of its kind
(the one closest to it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dcm_gym._validation import as_float_array
from dcm_gym.contacts import Contact, Stance
from dcm_gym.errors import InvalidArgumentError, NonFiniteError, OutOfRangeError

__all__ = [
    "ContactInterval",
    "SwingPlan",
    "LimbSchedule",
    "schedule_from_switch_times",
    "LIMBS_BY_KIND",
]

#: Limbs that can hold a contact of each kind.
LIMBS_BY_KIND = {"foot": ("right_leg", "left_leg"), "hand": ("right_arm", "left_arm")}


@dataclass(frozen=True)
class ContactInterval:
    """A limb holding one contact during ``[start, end]`` (s)."""

    limb: str
    contact: Contact
    start: float
    end: float


@dataclass(frozen=True)
class SwingPlan:
    """A limb moving to its next contact during ``[start, end]`` (s).

    ``origin`` is the contact it leaves (``None`` when the limb starts free: its pose is then
    measured when the swing starts).
    """

    limb: str
    origin: Contact | None
    target: Contact
    start: float
    end: float


class LimbSchedule:
    """Timed stances with a contact-to-limb assignment.

    Args:
        segments: consecutive ``(start, end, stance)`` triples covering ``[0, duration]`` (s).
        reference_point: a point between the limbs (the start CoM), world frame, m; used to tell
            right from left in the first stance.
        max_reach_time: longest time a free limb spends moving to its next contact, s.

    Raises:
        InvalidArgumentError: segments not consecutive, a stance that is not a ``Stance``, or a
            contact no free limb can take.
        NonFiniteError: non-finite times.
    """

    def __init__(self, segments, reference_point, max_reach_time: float = 1.2) -> None:
        segments = list(segments)
        if not segments:
            raise InvalidArgumentError("segments: at least one (start, end, stance) is needed")
        ref = as_float_array("reference_point", reference_point, (3,))
        starts, ends, stances = [], [], []
        for k, item in enumerate(segments):
            try:
                start, end, stance = item
            except (TypeError, ValueError):
                raise InvalidArgumentError(
                    f"segments[{k}]: expected a (start, end, stance) triple"
                ) from None
            if not isinstance(stance, Stance):
                raise InvalidArgumentError(
                    f"segments[{k}]: stance must be a Stance, got {type(stance).__name__}"
                )
            if len(stance) == 0:
                raise InvalidArgumentError(f"segments[{k}]: the stance has no contact")
            start, end = float(start), float(end)
            if not (np.isfinite(start) and np.isfinite(end)):
                raise NonFiniteError(f"segments[{k}]: start and end must be finite")
            if end < start:
                raise OutOfRangeError(f"segments[{k}]: end {end} < start {start}")
            if k == 0 and abs(start) > 1e-9:
                raise OutOfRangeError(f"segments[0]: must start at 0 s, got {start}")
            if k > 0 and abs(start - ends[-1]) > 1e-9:
                raise InvalidArgumentError(
                    f"segments[{k}]: starts at {start} s but the previous segment ends at "
                    f"{ends[-1]} s"
                )
            starts.append(start)
            ends.append(end)
            stances.append(stance)
        self.starts = np.array(starts)
        self.ends = np.array(ends)
        self.stances = stances
        self.duration = float(ends[-1])
        self.max_reach_time = float(max_reach_time)
        self.assignment = self._assign(ref)
        self.intervals, self.swings = self._limb_intervals()

    # ------------------------------------------------------------------ assignment
    def _assign(self, ref: np.ndarray) -> list[dict[str, Contact]]:
        """Limb -> contact map of every segment."""
        maps: list[dict[str, Contact]] = []
        previous: dict[str, Contact] = {}
        for k, stance in enumerate(self.stances):
            keys = {c.key for c in stance}
            current = {limb: c for limb, c in previous.items() if c.key in keys}
            held = {c.key for c in current.values()}
            new = [c for c in stance if c.key not in held]
            for contact in new:
                if contact.kind not in LIMBS_BY_KIND:
                    raise InvalidArgumentError(
                        f"segments[{k}]: contact {contact.name!r} has unknown kind {contact.kind!r}"
                    )
                free = [limb for limb in LIMBS_BY_KIND[contact.kind] if limb not in current]
                if not free:
                    raise InvalidArgumentError(
                        f"segments[{k}]: no free {contact.kind} limb for contact "
                        f"{contact.name!r}; the humanoid has two of each kind"
                    )
                if len(free) == 1:
                    limb = free[0]
                elif k == 0:
                    same = [c for c in new if c.kind == contact.kind]
                    if len(same) == 2:
                        lower = min(same, key=lambda c: c.position[1])
                        limb = free[0] if contact is lower else free[1]
                    else:
                        limb = free[0] if contact.position[1] < ref[1] else free[1]
                else:
                    limb = self._closest_free(contact, free, maps, ref)
                current[limb] = contact
            maps.append(current)
            previous = current
        return maps

    @staticmethod
    def _closest_free(contact, free, maps, ref) -> str:
        """The free limb on the contact's side.

        A limb that held a contact before takes the new contact nearest to its last one; else
        the side is judged against the other limb of the kind (when it holds a contact) or
        against the reference point.
        """
        last: dict[str, np.ndarray] = {}
        for segment in maps:
            for limb, c in segment.items():
                last[limb] = np.asarray(c.position)
        position = np.asarray(contact.position)
        if all(limb in last for limb in free):
            return min(free, key=lambda limb: float(np.linalg.norm(last[limb] - position)))
        others = [limb for limb in LIMBS_BY_KIND[contact.kind] if limb not in free]
        side_y = last[others[0]][1] if others and others[0] in last else ref[1]
        right, left = LIMBS_BY_KIND[contact.kind]
        preferred = right if position[1] < side_y else left
        return preferred if preferred in free else free[0]

    def _limb_intervals(self) -> tuple[dict[str, list[ContactInterval]], list[SwingPlan]]:
        intervals: dict[str, list[ContactInterval]] = {}
        for k, mapping in enumerate(self.assignment):
            for limb, contact in mapping.items():
                runs = intervals.setdefault(limb, [])
                if runs and runs[-1].contact.key == contact.key and runs[-1].end >= self.starts[k]:
                    runs[-1] = ContactInterval(limb, contact, runs[-1].start, float(self.ends[k]))
                else:
                    runs.append(
                        ContactInterval(limb, contact, float(self.starts[k]), float(self.ends[k]))
                    )
        swings: list[SwingPlan] = []
        for limb, runs in intervals.items():
            for j, run in enumerate(runs):
                if j == 0 and run.start > 0.0:
                    start = max(0.0, run.start - self.max_reach_time)
                    swings.append(SwingPlan(limb, None, run.contact, start, run.start))
                if j + 1 < len(runs):
                    swings.append(
                        SwingPlan(
                            limb, run.contact, runs[j + 1].contact, run.end, runs[j + 1].start
                        )
                    )
        swings.sort(key=lambda s: s.start)
        return intervals, swings

    # ------------------------------------------------------------------ queries
    def segment_index(self, t: float) -> int:
        """Index of the segment active at time t (s); clipped to the last one after the end."""
        k = int(np.searchsorted(self.starts, t, side="right") - 1)
        return min(max(k, 0), len(self.stances) - 1)

    def contacts_at(self, t: float) -> dict[str, Contact]:
        """Limb -> contact held at time t."""
        return self.assignment[self.segment_index(t)]

    def swing_at(self, limb: str, t: float) -> SwingPlan | None:
        """The swing of ``limb`` in progress at time t, if any."""
        for swing in self.swings:
            if swing.limb == limb and swing.start <= t < swing.end:
                return swing
        return None


def schedule_from_switch_times(stances, switch_times, duration: float):
    """Segments ``(start, end, stance)`` of a stance sequence switching at the given times.

    A hand-made schedule (the duration planner gives the real one): stance k is active from
    ``switch_times[k - 1]`` to ``switch_times[k]``. A contact that is in neither neighbour of a
    switch is not handled here: use the planner's swing support instead.

    Args:
        stances: the k stances in order.
        switch_times: k - 1 increasing times in ``(0, duration)``, s.
        duration: motion duration, s.

    Returns:
        List of ``(start, end, stance)``.
    """
    stances = list(stances)
    times = as_float_array("switch_times", switch_times, (len(stances) - 1,))
    if np.any(np.diff(times) <= 0.0) or (times.size and (times[0] <= 0 or times[-1] >= duration)):
        raise OutOfRangeError("switch_times: must increase strictly inside (0, duration)")
    bounds = np.concatenate(([0.0], times, [float(duration)]))
    return [(bounds[k], bounds[k + 1], stance) for k, stance in enumerate(stances)]
