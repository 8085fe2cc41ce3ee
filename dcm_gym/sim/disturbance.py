"""Model errors and pushes applied to the simulated robot, for robustness checks.

A :class:`Disturbance` changes the world, never the controller: the torso's simulated mass
differs from the robot model by ``torso_mass_offset`` (the controller keeps using the model
mass of its :class:`~dcm_gym.contacts.RobotModel`), and a constant ``push`` force acts on the
torso's CoM during ``[push_start, push_end]``. The measured whole-body CoM follows the true
masses.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet

from dcm_gym._validation import as_float_array
from dcm_gym.errors import InvalidArgumentError

__all__ = ["Disturbance"]


@dataclass(frozen=True)
class Disturbance:
    """A torso mass error and a constant push (world frame, SI units).

    Attributes:
        torso_mass_offset: mass added to the simulated torso, kg (negative removes mass); the
            torso keeps at least half of its mass.
        push: force on the torso CoM, N (3,).
        push_start: start of the push, s.
        push_end: end of the push, s (``inf``: until the rollout ends).
    """

    torso_mass_offset: float = 0.0
    push: tuple[float, float, float] = (0.0, 0.0, 0.0)
    push_start: float = 0.0
    push_end: float = float("inf")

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

    def apply(self, humanoid, t: float) -> None:
        """Apply the push for this physics step (PyBullet clears external forces every step)."""
        if not any(self.push) or not self.push_start <= t <= self.push_end:
            return
        position, _ = humanoid.physics.getBasePositionAndOrientation(humanoid.body)
        humanoid.physics.applyExternalForce(
            humanoid.body, -1, list(self.push), list(position), pybullet.WORLD_FRAME
        )
