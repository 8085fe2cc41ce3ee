"""Seeded random variants of a scenario: the same stances, contacts moved and tilted a little.

A variant keeps a scenario's robot, interpolation, stance sequence and waypoint map, and moves
every contact by a uniform random offset (``position_jitter`` m per axis) and tilts its frame by
a random rotation of at most ``max_tilt`` rad about a random horizontal axis. Variants widen a
learned policy's training family around hand-made scenes such as ``toro_hemisphere`` without
training on the scene itself: variant seeds are drawn from ``[0, VARIANT_HELD_OUT_START)`` for
training and from ``VARIANT_HELD_OUT_START`` on for validation.
"""

from __future__ import annotations

import copy
import math

import numpy as np

from dcm_gym._validation import short
from dcm_gym.errors import InvalidArgumentError, OutOfRangeError

__all__ = ["VARIANT_HELD_OUT_START", "variant", "variants"]

VARIANT_HELD_OUT_START = 1_000_000
"""First variant seed kept for validation; training variants use seeds below it."""


def _tilt(rng: np.random.Generator, max_tilt: float) -> np.ndarray:
    angle = rng.uniform(0.0, max_tilt)
    azimuth = rng.uniform(0.0, 2.0 * math.pi)
    axis = np.array([math.cos(azimuth), math.sin(azimuth), 0.0])
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)  # Rodrigues


def variant(scenario, seed: int, *, position_jitter: float = 0.03, max_tilt: float = 0.05):
    """One random variant of ``scenario`` (a Scenario or a shipped scenario's name).

    Args:
        scenario: the scenario to vary.
        seed: nonnegative integer; equal seeds give equal variants.
        position_jitter: half width of the uniform offset of each contact, per axis, m (>= 0).
        max_tilt: largest tilt of each contact frame, rad, in [0, pi/4].

    Returns:
        A validated Scenario named ``<name>~<seed>`` with ``seed`` set.

    Raises:
        InvalidArgumentError: a negative or non-integer seed.
        OutOfRangeError: jitter or tilt out of range.
        ScenarioError: unknown name, or a variant that fails validation.
    """
    from dcm_gym import scenarios
    from dcm_gym.scenarios.scenario import scenario_from_dict, scenario_to_dict

    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise InvalidArgumentError(f"seed: expected an integer >= 0, got {short(seed)}")
    if not (np.isfinite(position_jitter) and position_jitter >= 0.0):
        raise OutOfRangeError(f"position_jitter: must be finite and >= 0 m, got {position_jitter}")
    if not (0.0 <= max_tilt <= math.pi / 4):
        raise OutOfRangeError(f"max_tilt: must lie in [0, pi/4] rad, got {max_tilt}")
    base = scenarios.load(scenario) if isinstance(scenario, str) else scenario
    data = copy.deepcopy(scenario_to_dict(base))
    rng = np.random.default_rng([int(seed), 0x5CE7])
    for name in sorted(data["contacts"]):
        contact = data["contacts"][name]
        offset = rng.uniform(-position_jitter, position_jitter, 3)
        contact["position"] = (np.asarray(contact["position"]) + offset).tolist()
        contact["rotation"] = (_tilt(rng, max_tilt) @ np.asarray(contact["rotation"])).tolist()
    data["name"] = f"{base.name}~{int(seed)}"
    data["description"] = f"Random variant {int(seed)} of {base.name}."
    data["seed"] = int(seed)
    data["obstacles"] = []
    return scenario_from_dict(data, where=f"variant({base.name!r}, seed={int(seed)})")


def variants(scenario, count: int, seed: int = 0, **kwargs) -> list:
    """``count`` variants of ``scenario`` with seeds ``seed, seed + 1, ...`` (see :func:`variant`).

    Raises:
        OutOfRangeError: ``count < 1``.
    """
    if isinstance(count, bool) or int(count) != count or int(count) < 1:
        raise OutOfRangeError(f"count: must be an integer >= 1, got {short(count)}")
    return [variant(scenario, int(seed) + k, **kwargs) for k in range(int(count))]
