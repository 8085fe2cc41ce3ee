"""Seeded random multi-contact sequences for training and held-out evaluation.

Every generated scenario is a short hand-supported walk over uneven terrain: the robot starts
in double support, and for each step it places a hand (on a horizontal rail or a vertical wall
beside its path) if none is placed (sometimes one on each side at once), lifts one foot,
places it 55-75 cm further (a long, hand-supported stride as over an obstacle) on a foothold
of random height and tilt, and may release the hands again. Stances therefore hold 2 to 4
contacts (two feet, one or two hands), and the single-support phase of every step is hand
supported, as in the paper's TORO example. Strides are long on purpose: with shorter ones
every hull point of V_ini is feasible and the task is trivial.

Waypoint-to-stance map: a stance that adds a contact (and the first and last stances, where
the robot starts and ends at rest) gets two VRP waypoints, a stance that removes one gets a
single waypoint; this reproduces the paper's
``[0, 0, 1, 1, 2, 3, 3]`` for its four stances.

Splits: seeds in ``[0, HELD_OUT_SEED_START)`` are the training range, seeds from
``HELD_OUT_SEED_START`` on are held out. :func:`training` and :func:`held_out` draw from
disjoint ranges, so no held-out scenario is ever seen in training.
"""

from __future__ import annotations

import math

import numpy as np

from dcm_gym._validation import short
from dcm_gym.errors import InvalidArgumentError, OutOfRangeError
from dcm_gym.scenarios.scenario import Scenario, contact_frame, scenario_from_dict

__all__ = [
    "generate",
    "training",
    "held_out",
    "training_seeds",
    "held_out_seeds",
    "HELD_OUT_SEED_START",
]

HELD_OUT_SEED_START = 1_000_000
"""First seed of the held-out range; training seeds lie below it."""

_FOOT_HALF_EXTENTS = (0.11, 0.05)
_HAND_HALF_EXTENTS = (0.05, 0.04)
_REACH = {"foot": [0.6, 1.04], "hand": [0.15, 0.7]}


def _check_int(name: str, value, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise InvalidArgumentError(f"{name}: expected an integer, got {short(value)}")
    if value < low:
        raise OutOfRangeError(f"{name}: must be >= {low}, got {value}")
    return int(value)


def _tilted_normal(rng: np.random.Generator, max_tilt: float) -> np.ndarray:
    tilt = rng.uniform(0.0, max_tilt)
    azimuth = rng.uniform(0.0, 2.0 * math.pi)
    return np.array(
        [math.sin(tilt) * math.cos(azimuth), math.sin(tilt) * math.sin(azimuth), math.cos(tilt)]
    )


def _contact(kind, position, normal, friction, yaw=0.0) -> dict:
    half = _FOOT_HALF_EXTENTS if kind == "foot" else _HAND_HALF_EXTENTS
    return {
        "kind": kind,
        "position": [float(p) for p in position],
        "rotation": contact_frame(normal, yaw).tolist(),
        "half_extents": list(half),
        "friction": float(friction),
    }


def _hand(rng, side, forward, ground, friction) -> tuple[dict, dict]:
    """One hand contact beside the path and its support (rail or wall) for plotting."""
    if rng.random() < 0.5:  # horizontal rail, pushed down on
        position = [
            forward + rng.uniform(0.1, 0.3),
            side * rng.uniform(0.3, 0.4),
            ground + rng.uniform(0.8, 0.95),
        ]
        contact = _contact("hand", position, _tilted_normal(rng, math.radians(5.0)), friction)
        support = {
            "type": "box",
            "center": [position[0], position[1], position[2] - 0.03],
            "half_extents": [0.12, 0.05, 0.03],
        }
    else:  # vertical wall beside the path, normal towards the robot
        position = [
            forward + rng.uniform(0.1, 0.3),
            side * rng.uniform(0.4, 0.5),
            ground + rng.uniform(0.95, 1.15),
        ]
        contact = _contact("hand", position, [0.0, -side, 0.0], friction)
        support = {
            "type": "box",
            "center": [position[0], position[1] + side * 0.03, position[2]],
            "half_extents": [0.3, 0.03, 0.3],
        }
    return contact, support


def generate(
    seed: int,
    *,
    n_steps: int | None = None,
    max_waypoints: int = 9,
    max_tilt_deg: float = 12.0,
    step_height: float = 0.1,
    mass: float = 76.0,
    delta_z: float = 0.9,
    interpolation: int = 5,
) -> Scenario:
    """Draw one random multi-contact scenario.

    Args:
        seed: nonnegative integer; equal seeds (and arguments) give equal scenarios.
        n_steps: number of foot steps; default draws 1 or 2. Steps are dropped from the end
            when the waypoint count would exceed ``max_waypoints`` (at least one is kept).
        max_waypoints: upper bound on the number n of VRP waypoints, >= 5.
        max_tilt_deg: largest foothold tilt from horizontal, deg, in [0, 30].
        step_height: largest height change between consecutive footholds, m, >= 0.
        mass: robot mass, kg.
        delta_z: nominal CoM height above the contacts, m.
        interpolation: smoothstep order of the VRP interpolation.

    Returns:
        A validated :class:`Scenario` named ``random-<seed>`` with ``seed`` set.

    Raises:
        InvalidArgumentError: an argument has the wrong type or range.
    """
    seed = _check_int("seed", seed, 0)
    max_waypoints = _check_int("max_waypoints", max_waypoints, 5)
    if n_steps is not None:
        n_steps = _check_int("n_steps", n_steps, 1)
    if not 0.0 <= float(max_tilt_deg) <= 30.0:
        raise OutOfRangeError(f"max_tilt_deg: must be in [0, 30], got {max_tilt_deg}")
    if not float(step_height) >= 0.0:
        raise OutOfRangeError(f"step_height: must be >= 0, got {step_height}")
    rng = np.random.default_rng(seed)
    max_tilt = math.radians(float(max_tilt_deg))
    drawn_steps = int(rng.integers(1, 3))  # always drawn, so the stream does not shift
    if n_steps is None:
        n_steps = drawn_steps

    contacts: dict[str, dict] = {}
    obstacles: list[dict] = []
    feet = {"l": np.array([0.0, 0.1, 0.0]), "r": np.array([0.0, -0.1, 0.0])}
    friction = float(rng.uniform(0.6, 0.9))
    contacts["l0"] = _contact("foot", feet["l"], [0, 0, 1], friction)
    contacts["r0"] = _contact("foot", feet["r"], [0, 0, 1], friction)
    active = ["l0", "r0"]
    active_by_side = {"l": "l0", "r": "r0"}
    stances: list[list[str]] = [list(active)]
    added: list[bool] = [True]
    hands: list[str] = []
    swing = "r" if rng.random() < 0.5 else "l"
    hand_count = 0

    def push(stance_added: bool) -> None:
        stances.append(list(active))
        added.append(stance_added)

    for step in range(n_steps):
        ground = 0.5 * (feet["l"][2] + feet["r"][2])
        forward = 0.5 * (feet["l"][0] + feet["r"][0])
        if not hands:
            first_side = 1.0 if rng.random() < 0.5 else -1.0
            sides = [first_side, -first_side] if rng.random() < 0.3 else [first_side]
            for side in sides:
                name = f"h{hand_count}"
                hand_count += 1
                contacts[name], obstacle = _hand(rng, side, forward, ground, friction)
                obstacles.append(obstacle)
                hands.append(name)
                active.append(name)
            push(True)
        # lift the swing foot (hand supported), then place it further on
        active.remove(active_by_side[swing])
        push(False)
        other = "l" if swing == "r" else "r"
        stride = rng.uniform(0.55, 0.75)
        height = feet[swing][2] + rng.uniform(-0.5, 1.0) * step_height
        lateral = (0.1 if swing == "l" else -0.1) + rng.uniform(-0.03, 0.03)
        feet[swing] = np.array([feet[other][0] + stride, lateral, height])
        name = f"{swing}{step + 1}"
        contacts[name] = _contact(
            "foot", feet[swing], _tilted_normal(rng, max_tilt), friction, rng.uniform(-0.2, 0.2)
        )
        active.append(name)
        active_by_side[swing] = name
        push(True)
        if step == n_steps - 1 or rng.random() < 0.5:
            for hand in hands:
                active.remove(hand)
            hands.clear()
            push(False)
        swing = other
        if _count_waypoints(added) > max_waypoints and step > 0:
            # drop this step: rebuild is simpler than undoing, so stop with what fits
            return generate(
                seed,
                n_steps=step,
                max_waypoints=max_waypoints,
                max_tilt_deg=max_tilt_deg,
                step_height=step_height,
                mass=mass,
                delta_z=delta_z,
                interpolation=interpolation,
            )

    waypoint_stances = _waypoint_map(added)
    used = {name for stance in stances for name in stance}
    data = {
        "name": f"random-{seed}",
        "description": f"Random hand-supported walk, {n_steps} step(s), generator seed {seed}.",
        "robot": {"mass": float(mass), "delta_z": float(delta_z), "reach": dict(_REACH)},
        "interpolation": int(interpolation),
        "t_min": 0.1,
        "t_max": 10.0,
        "contacts": {k: v for k, v in contacts.items() if k in used},
        "stances": stances,
        "waypoint_stances": waypoint_stances,
        "obstacles": obstacles,
        "seed": seed,
    }
    return scenario_from_dict(data, where=f"generate(seed={seed})")


def _waypoint_map(added: list[bool]) -> list[int]:
    """Two waypoints for the first, the last and every contact-adding stance, else one."""
    last = len(added) - 1
    return [
        k
        for k, was_added in enumerate(added)
        for _ in range(2 if was_added or k in (0, last) else 1)
    ]


def _count_waypoints(added: list[bool]) -> int:
    return len(_waypoint_map(added))


def training_seeds(count: int, seed: int = 0) -> list[int]:
    """Seeds of the training split: ``seed, seed + 1, ...``, all below the held-out range.

    Args:
        count: number of seeds, >= 1.
        seed: first seed, >= 0.

    Returns:
        ``count`` consecutive seeds.

    Raises:
        OutOfRangeError: the seeds would reach into the held-out range.
    """
    count = _check_int("count", count, 1)
    seed = _check_int("seed", seed, 0)
    if seed + count > HELD_OUT_SEED_START:
        raise OutOfRangeError(
            f"seed: training seeds must stay below {HELD_OUT_SEED_START}, got {seed}+{count}"
        )
    return list(range(seed, seed + count))


def held_out_seeds(count: int, seed: int = 0) -> list[int]:
    """Seeds of the held-out split: ``HELD_OUT_SEED_START + seed + k``.

    Args:
        count: number of seeds, >= 1.
        seed: offset into the held-out range, >= 0.

    Returns:
        ``count`` consecutive seeds, disjoint from every training seed.
    """
    count = _check_int("count", count, 1)
    seed = _check_int("seed", seed, 0)
    start = HELD_OUT_SEED_START + seed
    return list(range(start, start + count))


def training(count: int, seed: int = 0, **kwargs) -> list[Scenario]:
    """Training scenarios ``generate(s)`` for ``s`` in :func:`training_seeds`.

    Args:
        count: number of scenarios.
        seed: first training seed.
        **kwargs: forwarded to :func:`generate`.
    """
    return [generate(s, **kwargs) for s in training_seeds(count, seed)]


def held_out(count: int, seed: int = 0, **kwargs) -> list[Scenario]:
    """Held-out scenarios ``generate(s)`` for ``s`` in :func:`held_out_seeds`.

    Args:
        count: number of scenarios.
        seed: offset into the held-out seed range.
        **kwargs: forwarded to :func:`generate`.
    """
    return [generate(s, **kwargs) for s in held_out_seeds(count, seed)]
