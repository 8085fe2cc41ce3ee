"""Named, seeded disturbance protocols: the same robustness test in every report.

:func:`disturbances` returns a protocol's cases, each a named
:class:`~dcm_gym.sim.disturbance.Disturbance` that the controller does not know of. The
``standard`` protocol (world frame: x frontal, y lateral):

============================  =========================================================
case                          disturbance
============================  =========================================================
``mass-10kg``                 torso 10 kg lighter than the robot model
``mass+10kg``                 torso 10 kg heavier
``push-lateral-20N``          20 N along +y on the torso CoM, the whole rollout
``push-frontal-20N``          20 N along +x, the whole rollout
``impulse-lateral-60N``       60 N along +y for 0.2 s from mid-motion (12 N s)
``friction-x0.8``             every world surface's friction times 0.8 (the plan keeps
                              the scenario's friction)
``com-offset-1`` .. ``-3``    the start CoM off the plan's start point by 1 to 2 cm in a
                              horizontal direction, drawn from ``seed``
============================  =========================================================

"The whole rollout" includes the final hold after the motion. Equal seeds give equal cases.
"""

from __future__ import annotations

import numpy as np

from dcm_gym.errors import InvalidArgumentError
from dcm_gym.sim.disturbance import Disturbance

__all__ = ["PROTOCOLS", "disturbances"]

#: Names of the protocols of :func:`disturbances`.
PROTOCOLS = ("standard",)

#: The standard protocol's offset lengths, m: uniform in this range.
_OFFSET_RANGE = (0.01, 0.02)
#: Initial CoM offset cases of the standard protocol.
_OFFSET_CASES = 3


def _check_seed(seed) -> int:
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or int(seed) < 0:
        raise InvalidArgumentError(f"seed: must be an integer >= 0, got {seed!r}")
    return int(seed)


def _standard(seed: int) -> tuple[Disturbance, ...]:
    rng = np.random.default_rng([seed, 20])
    cases = [
        Disturbance(torso_mass_offset=-10.0, name="mass-10kg"),
        Disturbance(torso_mass_offset=10.0, name="mass+10kg"),
        Disturbance(push=(0.0, 20.0, 0.0), name="push-lateral-20N"),
        Disturbance(push=(20.0, 0.0, 0.0), name="push-frontal-20N"),
        Disturbance(
            push=(0.0, 60.0, 0.0),
            push_start=0.0,
            push_end=0.2,
            push_origin=0.5,
            name="impulse-lateral-60N",
        ),
        Disturbance(friction_scale=0.8, name="friction-x0.8"),
    ]
    angles = rng.uniform(0.0, 2.0 * np.pi, _OFFSET_CASES)
    lengths = rng.uniform(*_OFFSET_RANGE, _OFFSET_CASES)
    for k, (angle, length) in enumerate(zip(angles, lengths, strict=True), 1):
        offset = (float(length * np.cos(angle)), float(length * np.sin(angle)), 0.0)
        cases.append(Disturbance(initial_com_offset=offset, name=f"com-offset-{k}"))
    return tuple(cases)


def disturbances(name: str = "standard", *, seed: int = 0) -> tuple[Disturbance, ...]:
    """The named cases of a disturbance protocol.

    Args:
        name: a protocol of :data:`PROTOCOLS` (``"standard"``).
        seed: seed of the protocol's random cases (the initial CoM offsets), >= 0.

    Returns:
        The protocol's :class:`~dcm_gym.sim.disturbance.Disturbance` cases, each with a
        distinct ``name``, in report order.

    Raises:
        InvalidArgumentError: an unknown protocol name or a bad seed.
    """
    if not isinstance(name, str) or name.strip().lower() not in PROTOCOLS:
        raise InvalidArgumentError(
            f"protocol: unknown disturbance protocol {name!r}; the protocols are {PROTOCOLS}"
        )
    seed = _check_seed(seed)
    return _standard(seed)
