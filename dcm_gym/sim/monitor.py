"""What a rollout is judged by: contact slip, unplanned contact, falls and tracking, with causes.

:class:`RolloutMonitor` reads PyBullet's contact points and the measured state at the recording
rate and keeps, besides the running maxima of the success criteria, one :class:`FailureEvent`
per cause and place: which limb or link, against which world body, when it first crossed its
threshold and the worst value it reached. The rollout loop (:mod:`dcm_gym.sim.rollout`) only
calls :meth:`RolloutMonitor.observe`; it does not judge.

Every link of the humanoid collides (:mod:`dcm_gym.sim.spec`), so a shin on a step edge or
a forearm on a wall is a real contact with a real force, and it is counted here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "FailureEvent",
    "RolloutMonitor",
    "FAILURE_CAUSES",
    "primary_cause",
    "SUCCESS_COM_ERROR",
    "SUCCESS_SLIP",
    "SUCCESS_UNPLANNED_FORCE",
]

#: Largest CoM tracking error (m) of a successful rollout.
SUCCESS_COM_ERROR = 0.05
#: Largest normal force (N) on the robot outside its planned contacts in a successful rollout.
SUCCESS_UNPLANNED_FORCE = 50.0
#: Largest contact slip (m) of a successful rollout.
SUCCESS_SLIP = 0.02
#: Failure causes, in the order a failed rollout is attributed to them.
FAILURE_CAUSES = ("fell", "unplanned contact", "slip", "tracking")
#: Fall criteria: CoM below this share of the robot's Delta z, torso tilt (rad), CoM error (m).
FALL_HEIGHT_SHARE = 0.6
FALL_TILT = 0.7
FALL_COM_ERROR = 0.3


@dataclass
class FailureEvent:
    """One violated success criterion (world frame, SI units).

    Attributes:
        cause: one of :data:`FAILURE_CAUSES`.
        time: when the criterion was first violated, s.
        limb: the limb or link involved (``"right_arm"``, ``"left_leg_extend_link"``,
            ``"torso"``; empty for a fall or a tracking failure).
        body: the world body touched (``"ground"``, ``"obstacle0"``, ``"support2"``; empty when
            none is involved).
        value: worst value reached: force in N, slip or CoM error in m, tilt in rad for a fall.
        detail: a readable sentence.
        phase: the DCM phase at ``time`` (0-based, as in ``Trajectory.phase_start_times``),
            or None after the motion, in the final hold.
        segment: the contact schedule segment at ``time`` (0-based).
        swinging: the limbs in swing at ``time``.

    For a fall, ``limb`` and ``body`` name the link other than a planned contact pressing
    hardest on a world body at that instant (empty when none touches); for a slip, ``body``
    is the world body under the slipping limb.
    """

    cause: str
    time: float
    limb: str
    body: str
    value: float
    detail: str = ""
    phase: int | None = None
    segment: int = 0
    swinging: tuple[str, ...] = ()

    @property
    def stage(self) -> str:
        """Where in the motion it happened: ``"phase 2, right_leg swinging"``, ``"final hold"``."""
        where = "final hold" if self.phase is None else f"phase {self.phase}"
        if self.swinging:
            where += f", {' and '.join(self.swinging)} swinging"
        return where

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return {
            "cause": self.cause,
            "time": float(self.time),
            "limb": self.limb,
            "body": self.body,
            "value": float(self.value),
            "detail": self.detail,
            "phase": None if self.phase is None else int(self.phase),
            "segment": int(self.segment),
            "swinging": list(self.swinging),
            "stage": self.stage,
        }


class RolloutMonitor:
    """Accumulates the success criteria of a rollout and the failure events behind them.

    Args:
        humanoid: the :class:`~dcm_gym.sim.humanoid.Humanoid`.
        schedule: its :class:`~dcm_gym.sim.schedule.LimbSchedule`.
        body_names: PyBullet body id -> world body name (``Simulation.bodies`` inverted).
        delta_z: the robot's nominal CoM height, m (fall criterion).
        blend_time: the controller's force-blend time; slip and the normal-force margin are
            measured only where a contact is settled (outside the blends), s.
        duration: planned motion duration, s.
        phase_starts: start times of the plan's DCM phases and its end time (``(n,)``,
            ``Trajectory.phase_start_times``), s; None: the whole motion is phase 0.
    """

    def __init__(
        self,
        humanoid,
        schedule,
        body_names: dict,
        delta_z: float,
        blend_time: float,
        duration: float,
        phase_starts=None,
    ) -> None:
        self.humanoid = humanoid
        self.schedule = schedule
        self.body_names = dict(body_names)
        self.delta_z = float(delta_z)
        self.blend_time = float(blend_time)
        self.duration = float(duration)
        bounds = [0.0, self.duration] if phase_starts is None else phase_starts
        self.phase_starts = np.asarray(bounds, dtype=float)
        self.limb_of = {humanoid.end_link[limb]: limb for limb in humanoid.limbs}
        self.link_names = {-1: "torso"}
        for j in range(humanoid.n_joints):
            self.link_names[j] = humanoid.physics.getJointInfo(humanoid.body, j)[12].decode()
        self.events: dict[tuple[str, str, str], FailureEvent] = {}
        self.anchors: dict[tuple[str, float], np.ndarray] = {}
        self.max_slip = 0.0
        self.max_unplanned = 0.0
        self.min_normal_force = np.inf
        self.min_normal_force_contact = ""
        self.fell = False
        self.fall_time: float | None = None
        self.touching: dict[str, str] = {}  # limb -> world body it presses on hardest now

    # ------------------------------------------------------------------ events
    def phase_at(self, t: float) -> int | None:
        """The DCM phase at time t (0-based; None after the motion)."""
        if t > self.duration + 1e-9:
            return None
        inner = self.phase_starts[1:-1]
        return int(np.searchsorted(inner, t, side="right"))

    def _event(self, cause: str, t: float, limb: str, body: str, value: float, detail: str):
        key = (cause, limb, body)
        event = self.events.get(key)
        if event is None:
            swinging = tuple(
                name
                for name in self.humanoid.limbs
                if self.schedule.swing_at(name, min(t, self.duration)) is not None
            )
            self.events[key] = FailureEvent(
                cause,
                float(t),
                limb,
                body,
                float(value),
                detail,
                phase=self.phase_at(t),
                segment=self.schedule.segment_index(t),
                swinging=swinging,
            )
        elif value > event.value:
            event.value = float(value)

    def _touches_target(self, limb: str, t: float, position) -> bool:
        """A swinging limb's contact point on its target surface late in the swing."""
        swing = self.schedule.swing_at(limb, t)
        if swing is None or t < 0.5 * (swing.start + swing.end):
            return False
        target = swing.target
        offset = np.asarray(position) - np.asarray(target.position)
        normal = np.asarray(target.normal)
        lateral = offset - (offset @ normal) * normal
        half = 0.0 if target.half_extents is None else float(np.max(target.half_extents))
        return abs(offset @ normal) < 0.03 and float(np.linalg.norm(lateral)) < half + 0.05

    # ------------------------------------------------------------------ observe
    def observe(self, t: float, state, contact_points, com_reference) -> dict[str, float]:
        """Judge one recorded instant; returns the total normal force per limb end box (N).

        Args:
            t: simulated time, s.
            state: the measured :class:`~dcm_gym.sim.humanoid.HumanoidState`.
            contact_points: ``getContactPoints(bodyA=robot)`` of this instant.
            com_reference: the planned CoM at t (3,), m.
        """
        limbs = list(self.humanoid.limbs)
        forces = dict.fromkeys(limbs, 0.0)
        stray: dict[tuple[str, str], float] = {}
        pressing: dict[tuple[str, str], float] = {}
        k = self.schedule.segment_index(t)
        holding = self.schedule.assignment[k]
        for point in contact_points:
            link, other, force = point[3], point[2], float(point[9])
            limb = self.limb_of.get(link)
            body = self.body_names.get(other, str(other))
            if limb is not None:
                forces[limb] += force
                pressing[(limb, body)] = pressing.get((limb, body), 0.0) + force
                if limb in holding or self._touches_target(limb, t, point[5]):
                    continue
                where = limb
            else:
                where = self.link_names.get(link, str(link))
            stray[(where, body)] = stray.get((where, body), 0.0) + force
        self.touching = {}
        for limb, body in sorted(pressing, key=pressing.get):
            self.touching[limb] = body  # the largest force last
        for (where, body), force in stray.items():
            self.max_unplanned = max(self.max_unplanned, force)
            if force >= SUCCESS_UNPLANNED_FORCE:
                self._event(
                    "unplanned contact",
                    t,
                    where,
                    body,
                    force,
                    f"{where.replace('_', ' ')} pressed on {body} with {force:.0f} N",
                )
        self._slip(t, state, holding, forces)
        tilt = float(np.arccos(np.clip(state.base_rotation[2, 2], -1.0, 1.0)))
        error = float(np.linalg.norm(state.com - np.asarray(com_reference)))
        low = state.com[2] < FALL_HEIGHT_SHARE * self.delta_z
        if low or tilt > FALL_TILT or error > FALL_COM_ERROR:
            self.fell, self.fall_time = True, float(t)
            why = "CoM low" if low else ("torso tilted" if tilt > FALL_TILT else "CoM far off")
            where, body = max(stray, key=stray.get) if stray else ("", "")
            touch = f"; {where.replace('_', ' ')} on {body}" if where else ""
            self._event("fell", t, where, body, tilt, f"fell at {t:.2f} s ({why}{touch})")
        return forces

    def _slip(self, t: float, state, holding: dict, forces: dict) -> None:
        duration, blend = self.duration, self.blend_time
        for limb, contact in holding.items():
            ts = min(t, duration)
            run = next(r for r in self.schedule.intervals[limb] if r.start <= ts <= r.end + 1e-9)
            settled = t >= run.start + blend + 0.05 and (
                t <= run.end - blend or run.end >= duration
            )
            if not settled:
                continue
            if forces[limb] < self.min_normal_force:
                self.min_normal_force = forces[limb]
                self.min_normal_force_contact = contact.name or limb
            point, _ = self.humanoid.end_pose(state, limb)
            anchor = self.anchors.setdefault((limb, run.start), point)
            normal = np.asarray(contact.normal)
            delta = point - anchor
            slip = float(np.linalg.norm(delta - (delta @ normal) * normal))
            self.max_slip = max(self.max_slip, slip)
            if slip >= SUCCESS_SLIP:
                name = contact.name or "its contact"
                self._event(
                    "slip",
                    t,
                    limb,
                    self.touching.get(limb, ""),
                    slip,
                    f"{limb.replace('_', ' ')} slipped on {name}",
                )

    def finish(self, times, com_error) -> list[FailureEvent]:
        """Add the tracking event and return every failure event, earliest first.

        Args:
            times: recorded times (k,), s.
            com_error: CoM error norms at those times (k,), m.
        """
        com_error = np.asarray(com_error, dtype=float)
        over = np.flatnonzero(com_error >= SUCCESS_COM_ERROR)
        if over.size:
            self._event(
                "tracking",
                float(times[over[0]]),
                "",
                "",
                float(com_error.max()),
                f"CoM error {100 * com_error.max():.1f} cm",
            )
        return sorted(self.events.values(), key=lambda e: (e.time, FAILURE_CAUSES.index(e.cause)))


def primary_cause(events) -> str:
    """The cause a failed rollout is attributed to (empty when there is no event).

    The earliest fall, unplanned contact or slip; a tracking error (which usually precedes a
    fall or follows a collision) only when it is the sole event.
    """
    events = list(events)
    if not events:
        return ""
    physical = [e for e in events if e.cause != "tracking"]
    pool = physical or events
    return min(pool, key=lambda e: (e.time, FAILURE_CAUSES.index(e.cause))).cause
