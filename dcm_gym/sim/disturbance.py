"""Model errors, pushes and start errors applied to the simulated robot, for robustness checks.

A :class:`Disturbance` changes the world, never the controller, which keeps planning and
tracking with the scenario's :class:`~dcm_gym.contacts.RobotModel` and friction:

- ``torso_mass_offset``: the simulated torso's mass differs from the robot model (the measured
  whole-body CoM follows the true masses);
- ``push``: a constant force on the torso's CoM during a time window (``push_start`` to
  ``push_end``, counted from ``push_origin`` times the planned motion duration, so that a
  window can sit at mid-motion whatever the plan's duration);
- ``friction_scale``: every world surface's friction times this factor (the plan keeps the
  scenario's friction);
- ``initial_com_offset``: the robot starts with its CoM this far from the plan's start point.

Named, seeded sets of disturbances are the protocols of :mod:`dcm_gym.sim.protocols`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import pybullet

from dcm_gym._validation import as_float_array
from dcm_gym.errors import InvalidArgumentError

__all__ = ["Disturbance", "MAX_INITIAL_COM_OFFSET"]

#: Largest initial CoM offset a disturbance may ask for, m (the start pose must stay reachable).
MAX_INITIAL_COM_OFFSET = 0.1


@dataclass(frozen=True)
class Disturbance:
    """A torso mass error, a push, a friction factor and a start offset (world frame, SI units).

    Attributes:
        torso_mass_offset: mass added to the simulated torso, kg (negative removes mass); the
            torso keeps at least half of its mass.
        push: force on the torso CoM, N (3,).
        push_start: start of the push, s after the push origin (>= 0).
        push_end: end of the push, s after the push origin (``inf``: until the rollout ends);
            the push acts at the physics steps with ``start <= t < end``.
        push_origin: where the push window's times count from, as a share of the planned
            motion duration in [0, 1] (0: the rollout's start; 0.5: mid-motion).
        friction_scale: factor on the friction of every world surface (> 0).
        initial_com_offset: offset of the robot's start CoM from the plan's start point (3,),
            m, at most :data:`MAX_INITIAL_COM_OFFSET` long.
        name: a name for reports (``"mass+10kg"``; empty for an unnamed disturbance).
    """

    torso_mass_offset: float = 0.0
    push: tuple[float, float, float] = (0.0, 0.0, 0.0)
    push_start: float = 0.0
    push_end: float = float("inf")
    push_origin: float = 0.0
    friction_scale: float = 1.0
    initial_com_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    name: str = ""

    def __post_init__(self) -> None:
        if not np.isfinite(self.torso_mass_offset):
            raise InvalidArgumentError(
                f"torso_mass_offset: must be finite, got {self.torso_mass_offset}"
            )
        push = as_float_array("push", self.push, (3,))
        object.__setattr__(self, "push", tuple(float(v) for v in push))
        if np.isnan(self.push_start) or np.isnan(self.push_end) or self.push_end < self.push_start:
            raise InvalidArgumentError(
                f"push_start, push_end: need push_start <= push_end, got {self.push_start}, "
                f"{self.push_end}"
            )
        if not np.isfinite(self.push_start) or self.push_start < 0.0:
            raise InvalidArgumentError(
                f"push_start: must be a finite number >= 0 s, got {self.push_start}"
            )
        if not (np.isfinite(self.push_origin) and 0.0 <= self.push_origin <= 1.0):
            raise InvalidArgumentError(
                f"push_origin: must be a share of the motion duration in [0, 1], got "
                f"{self.push_origin}"
            )
        if not (np.isfinite(self.friction_scale) and self.friction_scale > 0.0):
            raise InvalidArgumentError(
                f"friction_scale: must be a finite number > 0, got {self.friction_scale}"
            )
        offset = as_float_array("initial_com_offset", self.initial_com_offset, (3,))
        if float(np.linalg.norm(offset)) > MAX_INITIAL_COM_OFFSET:
            raise InvalidArgumentError(
                f"initial_com_offset: {np.round(offset, 4).tolist()} m is longer than "
                f"{MAX_INITIAL_COM_OFFSET} m"
            )
        object.__setattr__(self, "initial_com_offset", tuple(float(v) for v in offset))
        if not isinstance(self.name, str):
            raise InvalidArgumentError(f"name: expected a string, got {type(self.name).__name__}")

    def for_motion(self, duration: float) -> Disturbance:
        """The same disturbance with its push window in absolute rollout time (origin 0).

        Args:
            duration: the planned motion duration, s.
        """
        duration = float(duration)
        if not (np.isfinite(duration) and duration >= 0.0):
            raise InvalidArgumentError(f"duration: must be a finite number >= 0, got {duration}")
        shift = self.push_origin * duration
        return dataclasses.replace(
            self,
            push_start=self.push_start + shift,
            push_end=self.push_end + shift,
            push_origin=0.0,
        )

    def pushes_at(self, t: float) -> bool:
        """Whether the push acts at rollout time t (s; window counted from the rollout start)."""
        return any(self.push) and self.push_start <= t < self.push_end

    def prepare(self, humanoid) -> None:
        """Change the simulated torso mass (before the first step)."""
        if self.torso_mass_offset == 0.0:
            return
        mass = humanoid.base_mass + float(self.torso_mass_offset)
        if mass < 0.5 * humanoid.base_mass:
            raise InvalidArgumentError(
                f"torso_mass_offset: {self.torso_mass_offset} kg leaves the torso less than half "
                f"of its {humanoid.base_mass:.1f} kg"
            )
        humanoid.set_torso_mass(mass)

    def apply(self, humanoid, t: float) -> bool:
        """Apply the push for this physics step (PyBullet clears external forces every step).

        The window is taken as absolute rollout time: call it on :meth:`for_motion`'s result
        when ``push_origin`` is not 0. Returns whether the push acted.
        """
        if not self.pushes_at(t):
            return False
        position, _ = humanoid.physics.getBasePositionAndOrientation(humanoid.body)
        humanoid.physics.applyExternalForce(
            humanoid.body, -1, list(self.push), list(position), pybullet.WORLD_FRAME
        )
        return True

    def to_dict(self) -> dict:
        """JSON-ready dict of every field (an infinite ``push_end`` as None)."""
        out = dataclasses.asdict(self)
        out["push"] = list(self.push)
        out["initial_com_offset"] = list(self.initial_com_offset)
        out["push_end"] = None if not np.isfinite(self.push_end) else float(self.push_end)
        return out
