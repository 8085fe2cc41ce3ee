"""Seeded scene families: the terrain and contact types a benchmark has to cover.

:func:`dcm_gym.scenarios.generate` draws one kind of scene (a hand-supported walk over uneven
footholds). :func:`family_scene` draws from a named family instead, each a distinct
locomotion problem:

==================  ============================================================================
family              scene
==================  ============================================================================
``turning_walk``    flat walking that turns: each step changes the heading by 15-40 deg, the
                    feet yawed with it, strides 0.35-0.6 m, no hands.
``stairs_up``       2-3 stairs of 12-20 cm rise and 25-35 cm run, one stair per step; in 30 %
                    of the scenes 2 stairs with a rail hand.
``stairs_down``     the same stairs, walked down from the top landing.
``ramp``            an up- or downhill ramp of 10-20 deg: the feet are tilted with the slope
                    (friction 0.5-0.8), so friction and tilt bind.
``table_hand``      1-2 long strides (0.6-0.8 m) with one hand pushing down on a table beside
                    the path, placed first and released last.
``wall_hand``       the same strides with one hand pressed against a wall beside the path.
``two_hands``       onto a platform 0.7-0.9 m ahead and 15-35 cm up, both feet, while both
                    hands are on supports (table or wall on each side).
``stepping_stones`` small stones (14 x 9 cm) 0.4-0.7 m apart, offset sideways and in height
                    (+-10 cm), no hands.
==================  ============================================================================

Every family is seeded (``family_scene(family, seed)`` is a pure function of its arguments),
holds at most 12 VRP waypoints, and uses the generator's waypoint-to-stance map: two VRP
waypoints for the first, the last and every contact-adding stance, one for a stance that
removes a contact. Scenes are named
``<family>-<seed>``. Obstacles describe the stairs, tables and walls (plots and PyBullet
rollouts); footholds with no obstacle under them get their support from
:func:`dcm_gym.sim.world.world_solids`.
"""

from __future__ import annotations

import math

import numpy as np

from dcm_gym.errors import InvalidArgumentError
from dcm_gym.scenarios.generator import _REACH, _check_int, _contact, _hand, _waypoint_map
from dcm_gym.scenarios.scenario import Scenario, scenario_from_dict

__all__ = ["FAMILIES", "family_scene", "family_scenes"]

FAMILIES = (
    "turning_walk",
    "stairs_up",
    "stairs_down",
    "ramp",
    "table_hand",
    "wall_hand",
    "two_hands",
    "stepping_stones",
)
"""Names of the scene families of :func:`family_scene`."""

_STONE_HALF_EXTENTS = (0.07, 0.045)
_HAND_SUPPORTS = {"table_hand": "table", "wall_hand": "wall"}


class _Sequence:
    """Contacts and stances of one scene, built step by step."""

    def __init__(self, friction: float) -> None:
        self.friction = friction
        self.contacts: dict[str, dict] = {}
        self.obstacles: list[dict] = []
        self.stances: list[list[str]] = []
        self.added: list[bool] = []
        self.active: list[str] = []
        self.hands: list[str] = []
        self.n_hands = 0

    def start(self, left: dict, right: dict) -> None:
        self.contacts["l0"], self.contacts["r0"] = left, right
        self.active = ["l0", "r0"]
        self._push(True)

    def _push(self, added: bool) -> None:
        self.stances.append(list(self.active))
        self.added.append(added)

    def place(self, name: str, contact: dict) -> None:
        self.contacts[name] = contact
        self.active.append(name)
        self._push(True)

    def lift(self, name: str) -> None:
        self.active.remove(name)
        self._push(False)

    def add_hands(self, rng, sides, forward: float, ground: float, support: str | None) -> None:
        """Place hands on the given sides at once (one contact-adding stance)."""
        for side in sides:
            name = f"h{self.n_hands}"
            self.n_hands += 1
            kind = support or ("table" if rng.random() < 0.5 else "wall")
            contact, obstacle = _hand_on(rng, kind, side, forward, ground, self.friction)
            self.contacts[name] = contact
            self.obstacles.append(obstacle)
            self.hands.append(name)
            self.active.append(name)
        self._push(True)

    def release_hands(self) -> None:
        for hand in self.hands:
            self.active.remove(hand)
        self.hands.clear()
        self._push(False)

    def scenario(self, name: str, description: str, seed: int) -> Scenario:
        data = {
            "name": name,
            "description": description,
            "robot": {"mass": 76.0, "delta_z": 0.9, "reach": dict(_REACH)},
            "interpolation": 5,
            "t_min": 0.1,
            "t_max": 10.0,
            "contacts": self.contacts,
            "stances": self.stances,
            "waypoint_stances": _waypoint_map(self.added),
            "obstacles": self.obstacles,
            "seed": seed,
        }
        return scenario_from_dict(data, where=f"family_scene({name!r})")


def _hand_on(rng, kind: str, side: float, forward: float, ground: float, friction: float):
    """A hand contact on a table (pushed down on) or a wall (normal towards the robot)."""
    for _ in range(64):  # _hand draws the support type itself: draw until it is the one asked
        contact, obstacle = _hand(rng, side, forward, ground, friction)
        is_wall = abs(np.asarray(contact["rotation"])[1, 2]) > 0.5
        if is_wall == (kind == "wall"):
            return contact, obstacle
    raise AssertionError("unreachable: _hand draws each support type with probability 1/2")


def _foot(position, friction: float, *, normal=(0.0, 0.0, 1.0), yaw: float = 0.0, half=None):
    contact = _contact("foot", position, normal, friction, yaw)
    if half is not None:
        contact["half_extents"] = list(half)
    return contact


def _lateral(heading: float, side: float, width: float) -> np.ndarray:
    """Offset of a foot from the path's centre line, side +1 left, -1 right."""
    return side * width * np.array([-math.sin(heading), math.cos(heading), 0.0])


def _turning_walk(rng, seq: _Sequence) -> str:
    width = 0.1
    heading = 0.0
    centre = np.zeros(3)
    seq.start(
        _foot(centre + _lateral(0.0, 1, width), seq.friction),
        _foot(centre + _lateral(0.0, -1, width), seq.friction),
    )
    feet = {"l": "l0", "r": "r0"}
    turn_sign = 1.0 if rng.random() < 0.5 else -1.0
    n_steps = int(rng.integers(2, 4))
    swing = "l" if turn_sign > 0 else "r"  # step with the foot on the inside of the turn first
    for step in range(n_steps):
        heading += turn_sign * math.radians(rng.uniform(15.0, 40.0))
        centre = centre + rng.uniform(0.35, 0.6) * np.array(
            [math.cos(heading), math.sin(heading), 0.0]
        )
        side = 1.0 if swing == "l" else -1.0
        seq.lift(feet[swing])
        name = f"{swing}{step + 1}"
        seq.place(name, _foot(centre + _lateral(heading, side, width), seq.friction, yaw=heading))
        feet[swing] = name
        swing = "r" if swing == "l" else "l"
    return f"Flat walk turning {math.degrees(heading):+.0f} deg in {n_steps} steps."


def _stairs(rng, seq: _Sequence, down: bool) -> str:
    rise = rng.uniform(0.12, 0.2)
    run = rng.uniform(0.25, 0.35)
    rail = rng.random() < 0.3
    n_stairs = 2 if rail else int(rng.integers(2, 4))  # n <= 12 waypoints
    top = n_stairs * rise

    def level(k: int) -> float:  # foot height on stair k (0 = start landing)
        return top - k * rise if down else k * rise

    # a box under every raised level, from the ground (z = 0) to the level's tread
    for k in range(n_stairs + 1):
        h = level(k)
        if h > 1e-9:
            x0 = -0.25 if k == 0 else k * run - 0.5 * run
            x1 = k * run + 0.5 * run if k < n_stairs else k * run + 0.35
            seq.obstacles.append(
                {
                    "type": "box",
                    "center": [0.5 * (x0 + x1), 0.0, 0.5 * h],
                    "half_extents": [0.5 * (x1 - x0), 0.4, 0.5 * h],
                }
            )
    seq.start(_foot([0.0, 0.1, level(0)], seq.friction), _foot([0.0, -0.1, level(0)], seq.friction))
    feet = {"l": "l0", "r": "r0"}
    if rail:
        seq.add_hands(rng, [1.0 if rng.random() < 0.5 else -1.0], 0.0, level(0), "table")
    swing = "r" if rng.random() < 0.5 else "l"
    for k in range(1, n_stairs + 1):
        seq.lift(feet[swing])
        y = 0.1 if swing == "l" else -0.1
        name = f"{swing}{k}"
        seq.place(name, _foot([k * run, y, level(k)], seq.friction))
        feet[swing] = name
        swing = "r" if swing == "l" else "l"
    if rail:
        seq.release_hands()
    way = "down" if down else "up"
    hand = " with a rail hand" if rail else ""
    return f"{n_stairs} stairs {way} ({100 * rise:.0f} cm rise, {100 * run:.0f} cm run){hand}."


def _ramp(rng, seq: _Sequence) -> str:
    slope = math.radians(rng.uniform(10.0, 20.0)) * (1.0 if rng.random() < 0.5 else -1.0)
    normal = (-math.sin(slope), 0.0, math.cos(slope))
    start = 0.3  # the ramp starts 30 cm ahead of the start stance

    def on_ramp(x: float, y: float) -> list[float]:
        return [x, y, max(x - start, 0.0) * math.tan(slope)]

    seq.start(_foot([0.0, 0.1, 0.0], seq.friction), _foot([0.0, -0.1, 0.0], seq.friction))
    feet = {"l": "l0", "r": "r0"}
    swing = "r" if rng.random() < 0.5 else "l"
    x = 0.0
    n_steps = int(rng.integers(2, 4))
    for step in range(n_steps):
        x = x + rng.uniform(0.35, 0.55) if step else start + rng.uniform(0.1, 0.25)
        y = 0.1 if swing == "l" else -0.1
        seq.lift(feet[swing])
        name = f"{swing}{step + 1}"
        seq.place(name, _foot(on_ramp(x, y), seq.friction, normal=normal))
        feet[swing] = name
        swing = "r" if swing == "l" else "l"
    way = "up" if slope > 0 else "down"
    return f"A {abs(math.degrees(slope)):.0f} deg ramp {way}, {n_steps} steps on the slope."


def _hand_walk(rng, seq: _Sequence, support: str) -> str:
    seq.start(_foot([0.0, 0.1, 0.0], seq.friction), _foot([0.0, -0.1, 0.0], seq.friction))
    feet = {"l": [0.0, 0.1, 0.0], "r": [0.0, -0.1, 0.0]}
    names = {"l": "l0", "r": "r0"}
    swing = "r" if rng.random() < 0.5 else "l"
    n_steps = int(rng.integers(1, 3))
    side = 1.0 if rng.random() < 0.5 else -1.0
    seq.add_hands(rng, [side], 0.0, 0.0, support)  # held over every step: n <= 12 waypoints
    for step in range(n_steps):
        other = "l" if swing == "r" else "r"
        seq.lift(names[swing])
        y = (0.1 if swing == "l" else -0.1) + rng.uniform(-0.03, 0.03)
        feet[swing] = [feet[other][0] + rng.uniform(0.6, 0.8), y, 0.0]
        names[swing] = f"{swing}{step + 1}"
        seq.place(names[swing], _foot(feet[swing], seq.friction, yaw=rng.uniform(-0.15, 0.15)))
        swing = other
    seq.release_hands()
    return f"{n_steps} long stride(s) with one hand on a {support}."


def _two_hands(rng, seq: _Sequence) -> str:
    seq.start(_foot([0.0, 0.1, 0.0], seq.friction), _foot([0.0, -0.1, 0.0], seq.friction))
    swing = "r" if rng.random() < 0.5 else "l"
    other = "l" if swing == "r" else "r"
    seq.add_hands(rng, [1.0, -1.0], 0.0, 0.0, None)
    rise = rng.uniform(0.15, 0.35)
    stride = rng.uniform(0.7, 0.9)
    for k, side in enumerate((swing, other)):  # step up, then bring the other foot up too
        seq.lift(f"{side}0")
        y = 0.1 if side == "l" else -0.1
        seq.place(f"{side}1", _foot([stride + 0.05 * k, y, rise], seq.friction))
    seq.obstacles.append(
        {
            "type": "box",
            "center": [stride + 0.2, 0.0, 0.5 * rise],
            "half_extents": [0.35, 0.4, 0.5 * rise],
        }
    )
    seq.release_hands()
    return f"A {100 * stride:.0f} cm step {100 * rise:.0f} cm up, both hands on supports."


def _stepping_stones(rng, seq: _Sequence) -> str:
    base = 0.2
    seq.start(
        _foot([0.0, 0.1, base], seq.friction, half=_STONE_HALF_EXTENTS),
        _foot([0.0, -0.1, base], seq.friction, half=_STONE_HALF_EXTENTS),
    )
    feet = {"l": "l0", "r": "r0"}
    swing = "r" if rng.random() < 0.5 else "l"
    x = 0.0
    n_steps = int(rng.integers(2, 4))
    for step in range(n_steps):
        x += rng.uniform(0.4, 0.7)
        y = (0.1 if swing == "l" else -0.1) + rng.uniform(-0.05, 0.1) * (
            1.0 if swing == "l" else -1.0
        )
        z = base + rng.uniform(-0.1, 0.1)
        seq.lift(feet[swing])
        name = f"{swing}{step + 1}"
        seq.place(name, _foot([x, y, z], seq.friction, half=_STONE_HALF_EXTENTS))
        feet[swing] = name
        swing = "r" if swing == "l" else "l"
    return f"{n_steps} steps over stepping stones up to 70 cm apart."


def family_scene(family: str, seed: int) -> Scenario:
    """Draw one scene of a named family.

    Args:
        family: one of :data:`FAMILIES`.
        seed: nonnegative integer; equal (family, seed) pairs give equal scenes.

    Returns:
        A validated :class:`Scenario` named ``<family>-<seed>`` with ``seed`` set.

    Raises:
        InvalidArgumentError: unknown family or a bad seed.
    """
    if family not in FAMILIES:
        raise InvalidArgumentError(f"family: unknown {family!r}; the families are {FAMILIES}")
    seed = _check_int("seed", seed, 0)
    rng = np.random.default_rng([FAMILIES.index(family), seed])
    friction = float(rng.uniform(0.5, 0.8) if family == "ramp" else rng.uniform(0.6, 0.9))
    seq = _Sequence(friction)
    if family == "turning_walk":
        text = _turning_walk(rng, seq)
    elif family in ("stairs_up", "stairs_down"):
        text = _stairs(rng, seq, down=family == "stairs_down")
    elif family == "ramp":
        text = _ramp(rng, seq)
    elif family in _HAND_SUPPORTS:
        text = _hand_walk(rng, seq, _HAND_SUPPORTS[family])
    elif family == "two_hands":
        text = _two_hands(rng, seq)
    else:
        text = _stepping_stones(rng, seq)
    return seq.scenario(f"{family}-{seed}", f"{text} Family {family!r}, seed {seed}.", seed)


def family_scenes(family: str, seeds) -> list[Scenario]:
    """:func:`family_scene` for each seed of ``seeds``."""
    return [family_scene(family, s) for s in seeds]
