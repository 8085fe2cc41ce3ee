"""Robot model of Sections III and V: mass, CoM height, gravity and kinematic reach limits."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from dcm_gym._validation import PhysicalRange, in_range
from dcm_gym.contacts.contact import CONTACT_KINDS
from dcm_gym.errors import InvalidArgumentError, OutOfRangeError

__all__ = [
    "RobotModel",
    "DEFAULT_REACH",
    "TORO_MASS",
    "TORO_DELTA_Z",
    "MASS_RANGE",
    "DELTA_Z_RANGE",
    "GRAVITY_RANGE",
    "REACH_RANGE",
]

#: Mass of the TORO-like default robot, in kg.
TORO_MASS = 76.0
#: CoM height Delta z of the TORO-like default robot, in m.
TORO_DELTA_Z = 0.9

#: Default CoM-to-contact distance bounds ``(min, max)`` in m per contact kind (TORO-like guesses):
#: feet: a CoM 0.9 m above two feet 0.2 m apart is 0.906 m from each; the leg (about 0.85 m
#: with the pelvis offset) reaches 1.1 m when stretched sideways/forwards and the CoM may drop
#: to a deep squat of 0.55 m. Hands: a support about 0.5 m from the CoM is comfortable; the arm
#: reaches 0.85 m from the CoM, and closer than 0.15 m the hand would be inside the torso.
DEFAULT_REACH: dict[str, tuple[float, float]] = {"foot": (0.55, 1.10), "hand": (0.15, 0.85)}

# Accepted physical ranges (the table in :mod:`dcm_gym.scenarios.scenario` lists them all).
#: Robot mass, kg: from a small legged toy to a heavy exoskeleton with its wearer.
MASS_RANGE = PhysicalRange(1.0, 1000.0, "kg")
#: CoM height above the contacts, m: b = sqrt(delta_z / g) stays a humanoid's time constant.
DELTA_Z_RANGE = PhysicalRange(0.1, 3.0, "m")
#: Gravitational acceleration, m/s^2: the Moon (1.62) to well beyond Jupiter (24.8).
GRAVITY_RANGE = PhysicalRange(0.1, 100.0, "m/s^2")
#: CoM-to-contact distance bounds of the reach limits, m.
REACH_RANGE = PhysicalRange(0.0, 10.0, "m")


class RobotModel:
    """Lumped-mass robot of the DCM model with kinematic reach limits.

    Args:
        mass: total mass m in kg, in :data:`MASS_RANGE` ``[1, 1000]``. Default: TORO-like 76 kg.
        delta_z: CoM height Delta z in m, in :data:`DELTA_Z_RANGE` ``[0.1, 3]``; sets the time
            constant ``b = sqrt(delta_z / gravity)``.
        gravity: magnitude g of the gravitational acceleration, in m/s^2, in
            :data:`GRAVITY_RANGE` ``[0.1, 100]`` (world gravity is ``[0, 0, -g]``).
        reach: mapping contact kind -> ``(min_dist, max_dist)`` in m, bounds of the distance
            between the CoM and the contact point p_c (Section V, kinematic feasibility), with
            ``0 <= min_dist < max_dist <= 10`` (:data:`REACH_RANGE`). Kinds not given keep
            :data:`DEFAULT_REACH`.

    Raises:
        OutOfRangeError, InvalidArgumentError: invalid arguments.
    """

    __slots__ = ("_mass", "_delta_z", "_gravity", "_reach")

    def __init__(
        self,
        mass: float = TORO_MASS,
        delta_z: float = TORO_DELTA_Z,
        gravity: float = 9.81,
        reach: Mapping[str, tuple[float, float]] | None = None,
    ) -> None:
        self._mass = in_range("mass", mass, MASS_RANGE)
        self._delta_z = in_range("delta_z", delta_z, DELTA_Z_RANGE)
        self._gravity = in_range("gravity", gravity, GRAVITY_RANGE)
        limits = dict(DEFAULT_REACH)
        if reach is not None:
            if not isinstance(reach, Mapping):
                raise InvalidArgumentError("reach: must be a mapping kind -> (min, max)")
            for kind, bounds in reach.items():
                if kind not in CONTACT_KINDS:
                    raise InvalidArgumentError(
                        f"reach: unknown contact kind {kind!r}, expected one of {CONTACT_KINDS}"
                    )
                try:
                    lo, hi = bounds
                except (TypeError, ValueError):
                    raise InvalidArgumentError(
                        f"reach[{kind!r}]: expected a pair (min, max), got {bounds!r}"
                    ) from None
                lo = in_range(f"reach[{kind!r}] min", lo, REACH_RANGE)
                hi = in_range(f"reach[{kind!r}] max", hi, REACH_RANGE)
                if hi <= lo:
                    raise OutOfRangeError(
                        f"reach[{kind!r}]: need 0 <= min < max <= {REACH_RANGE.high:g} m, "
                        f"got ({lo}, {hi})"
                    )
                limits[kind] = (lo, hi)
        self._reach = limits

    @classmethod
    def toro(cls) -> RobotModel:
        """The TORO-like default robot (76 kg, CoM 0.9 m high, :data:`DEFAULT_REACH`)."""
        return cls()

    @property
    def mass(self) -> float:
        """Mass m in kg."""
        return self._mass

    @property
    def delta_z(self) -> float:
        """CoM height Delta z in m."""
        return self._delta_z

    @property
    def gravity(self) -> float:
        """Gravitational acceleration magnitude g in m/s^2."""
        return self._gravity

    @property
    def gravity_vector(self) -> np.ndarray:
        """World gravity ``[0, 0, -g]`` in m/s^2."""
        return np.array([0.0, 0.0, -self._gravity])

    @property
    def b(self) -> float:
        """DCM time constant ``b = sqrt(delta_z / g)`` in s."""
        return math.sqrt(self._delta_z / self._gravity)

    @property
    def weight(self) -> float:
        """Weight m g in N."""
        return self._mass * self._gravity

    @property
    def weight_wrench(self) -> np.ndarray:
        """Gravity compensation wrench ``[0, 0, m g, 0, 0, 0]`` at the CoM (N, N m), (6,)."""
        return np.array([0.0, 0.0, self.weight, 0.0, 0.0, 0.0])

    @property
    def reach(self) -> dict[str, tuple[float, float]]:
        """Contact kind -> ``(min_dist, max_dist)`` CoM-to-contact distance bounds in m."""
        return dict(self._reach)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, RobotModel):
            return NotImplemented
        return (self._mass, self._delta_z, self._gravity, self._reach) == (
            other._mass,
            other._delta_z,
            other._gravity,
            other._reach,
        )

    def __hash__(self) -> int:
        return hash((self._mass, self._delta_z, self._gravity, tuple(sorted(self._reach.items()))))

    def __repr__(self) -> str:
        return (
            f"RobotModel(mass={self._mass}, delta_z={self._delta_z}, gravity={self._gravity}, "
            f"reach={self._reach})"
        )
