"""Proofs of infeasibility that hold for every duration vector (checked before any search).

A stance that the waypoints name is active at one sample at least, whatever the durations
(:mod:`dcm_gym.timing.phases`: a steady phase's stance over the whole phase, a transition's
start stance at its first sample and its end stance at its last). Every sample's CoM must lie
within the robot's reach of each active contact (Section V, ``FEASIBLE``: the distance to
contact ``c`` in ``[lo_c, hi_c]``, :attr:`~dcm_gym.contacts.Robot.reach`). When two contacts of
one such stance have reach shells that do not meet, no CoM position is kinematically feasible
for that stance, so no durations in the box can give a feasible motion, and the search would
only spend its budget to find that out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dcm_gym.contacts import WrenchFeasibility
from dcm_gym.errors import InfeasibleError
from dcm_gym.timing.phases import Problem
from dcm_gym.timing.plan import contact_label

__all__ = ["UnreachableStance", "check_reachable", "shell_gap", "unreachable_stances"]

#: A gap (m) between two reach shells below this is not taken as a proof (float rounding).
GAP_TOLERANCE = 1e-9


@dataclass(frozen=True)
class UnreachableStance:
    """A stance no CoM position can reach: two of its contacts' reach shells do not meet.

    Attributes:
        stance_index: the scenario's stance index.
        contacts: the labels of the two contacts.
        gap: how far apart the two shells are, in m (> 0).
    """

    stance_index: int
    contacts: tuple[str, str]
    gap: float


def shell_gap(center_a, reach_a, center_b, reach_b) -> float:
    """Distance in m between two spherical shells (0 when they meet).

    Shell ``a`` is the set of points whose distance to ``center_a`` lies in
    ``reach_a = (lo, hi)`` (0 <= lo <= hi), likewise ``b``. The distances from ``center_b`` to
    the points of shell ``a`` fill the interval ``[d_min, d + hi_a]`` (``d`` the distance of
    the centres; ``d_min`` is 0 when ``center_b`` lies in shell ``a``, ``lo_a - d`` inside its
    hole, ``d - hi_a`` outside it); the shells meet iff that interval meets ``reach_b``.

    Args:
        center_a: centre of shell a (3,), m.
        reach_a: (lo, hi) radii of shell a, m.
        center_b: centre of shell b (3,), m.
        reach_b: (lo, hi) radii of shell b, m.
    """
    lo_a, hi_a = float(reach_a[0]), float(reach_a[1])
    lo_b, hi_b = float(reach_b[0]), float(reach_b[1])
    d = float(np.linalg.norm(np.asarray(center_a, float) - np.asarray(center_b, float)))
    d_min = max(0.0, lo_a - d, d - hi_a)
    d_max = d + hi_a
    return max(0.0, d_min - hi_b, lo_b - d_max)


def unreachable_stances(problem: Problem) -> list[UnreachableStance]:
    """The stances named by the waypoints whose contacts' reach shells do not all meet.

    Only for a checker whose kinematic test is :class:`~dcm_gym.contacts.WrenchFeasibility`'s
    (subclasses that add constraints, such as a torso clearance, keep it); ``[]`` otherwise.
    """
    checker = problem.checker
    own = type(checker).kinematically_feasible_batch
    if own is not WrenchFeasibility.kinematically_feasible_batch:
        return []
    reach = checker.robot.reach
    stances = problem.scenario.stances
    found = []
    for index in sorted({int(s) for s in np.asarray(problem.scenario.waypoint_stances)}):
        contacts = list(stances[index].contacts)
        worst = None
        for a in range(len(contacts)):
            for b in range(a):
                ca, cb = contacts[a], contacts[b]
                gap = shell_gap(ca.position, reach[ca.kind], cb.position, reach[cb.kind])
                if gap > GAP_TOLERANCE and (worst is None or gap > worst[0]):
                    worst = (gap, (contact_label(cb, b), contact_label(ca, a)))
        if worst is not None:
            found.append(UnreachableStance(index, worst[1], worst[0]))
    return found


def check_reachable(problem: Problem) -> None:
    """Raise when a stance of the waypoints cannot be reached by any CoM position.

    Raises:
        InfeasibleError: the message names the stance, the two contacts and the gap between
            their reach shells; ``error.report`` has ``"unreachable_stances"`` (dicts of
            ``stance``, ``contacts``, ``gap``) and ``"evaluations": 0``.
    """
    found = unreachable_stances(problem)
    if not found:
        return
    name = getattr(problem.scenario, "name", "")
    parts = [
        f"stance {u.stance_index}: the reach shells of {u.contacts[0]} and {u.contacts[1]} are "
        f"{u.gap:.3f} m apart"
        for u in found
    ]
    error = InfeasibleError(
        f"no phase durations give a feasible motion for scenario {name!r}: no CoM position is "
        f"within reach of every contact of a stance the waypoints use ({'; '.join(parts)}), "
        "for any durations (proved before searching)"
    )
    error.report = {
        "unreachable_stances": [
            {"stance": u.stance_index, "contacts": list(u.contacts), "gap": u.gap} for u in found
        ],
        "evaluations": 0,
        "failures": parts,
    }
    raise error
