"""The simulated world of a scenario: ground, obstacles, supports and their friction.

:func:`world_solids` lists the static bodies (scenario obstacles, and a support under every
contact that lies neither on the ground nor on a box's top face) with the friction of the
contacts made on them (:func:`surface_frictions`); :func:`build_world` adds them and the ground
plane to a :class:`~dcm_gym.sim.client.Simulation`. The same list serves the torso clearance
check of :mod:`dcm_gym.sim.clearance`, so that plan checks and physics see one world.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dcm_gym._validation import positive_scalar
from dcm_gym.sim.client import Simulation
from dcm_gym.sim.humanoid import matrix_to_quaternion

__all__ = [
    "Solid",
    "box_distance",
    "world_solids",
    "build_world",
    "ground_height",
    "surface_frictions",
    "SUPPORT_RIM",
    "MIN_SUPPORT_RIM",
]

#: Rim (m) by which a support (column or plate) under a contact extends past the contact's
#: rectangle on every side: a plate a hand holds is a real plate, not the hand's outline.
SUPPORT_RIM = 0.05
#: Smallest rim (m) of a plate on a box obstacle whose face ends closer (:func:`world_solids`).
MIN_SUPPORT_RIM = 0.01


def _supported(contact, obstacles, ground: float = 0.0) -> bool:
    """True when a contact lies on the ground or on the top face of a box obstacle."""
    p = np.asarray(contact.position)
    n = np.asarray(contact.normal)
    if abs(p[2] - ground) < 1e-6 and n[2] > 0.999:
        return True
    for obstacle in obstacles:
        if str(obstacle.get("type", "")).lower() != "box":
            continue
        c = np.asarray(obstacle["center"], dtype=float)
        h = np.asarray(obstacle["half_extents"], dtype=float)
        if (
            n[2] > 0.999
            and abs(p[2] - (c[2] + h[2])) < 1e-3
            and np.all(np.abs(p[:2] - c[:2]) <= h[:2] + 1e-6)
        ):
            return True
    return False


def ground_height(scenario) -> float:
    """Height of the ground plane, m: 0, or the lowest foot contact corner when one is lower."""
    lowest = 0.0
    for stance in scenario.stances:
        for contact in stance:
            if contact.kind == "foot":
                lowest = min(lowest, float(np.min(np.asarray(contact.corners)[:, 2])))
    return lowest


def _scenario_contacts(scenario) -> list:
    """Every distinct contact of a scenario's stances, in order of first use."""
    contacts = {}
    for stance in scenario.stances:
        for contact in stance:
            contacts.setdefault(contact.key, contact)
    return list(contacts.values())


def box_distance(points, centre, half_extents, rotation=None) -> np.ndarray:
    """Distance (m) of points to a box (0 inside), broadcast over points and box centres.

    Args:
        points: points (..., 3), m.
        centre: the box centre (..., 3), m.
        half_extents: its half extents (3,), m, along its own axes.
        rotation: its rotation matrix (3, 3), columns the box axes; ``None``: axis-aligned.

    Returns:
        The distances, the broadcast shape of ``points`` and ``centre`` less the last axis.
    """
    delta = np.asarray(points, dtype=float) - np.asarray(centre, dtype=float)
    if rotation is not None:
        delta = delta @ np.asarray(rotation, dtype=float)  # rows: R^T (p - c)
    outside = np.maximum(np.abs(delta) - np.asarray(half_extents, dtype=float), 0.0)
    return np.linalg.norm(outside, axis=-1)


def _box_distance(point, obstacle) -> float:
    """Distance (m) of a point to an axis-aligned box obstacle dict (0 inside)."""
    return float(box_distance(point, obstacle["center"], obstacle["half_extents"]))


def surface_frictions(scenario) -> dict:
    """Friction coefficient of every world surface, taken from the contacts made on it.

    Returns ``{"ground": mu, "obstacles": [mu per obstacle], "default": mu}``: the ground takes
    the smallest friction of the foot contacts on it (all feet when none is on it), a box takes
    the smallest friction of the contacts on its surface (within 1 cm), and a surface that
    holds no contact (a hemisphere to step over) takes the scenario's smallest friction.
    Bullet multiplies the two bodies' coefficients, so with the robot's end boxes at 1.0 the
    simulated friction of a contact equals its scenario ``friction``.
    """
    contacts = _scenario_contacts(scenario)
    ground = ground_height(scenario)
    default = min((c.friction for c in contacts), default=1.0)
    feet = [c for c in contacts if c.kind == "foot"]
    on_ground = [
        c.friction for c in feet if abs(float(np.min(np.asarray(c.corners)[:, 2])) - ground) < 1e-3
    ]
    ground_mu = min(on_ground or [c.friction for c in feet] or [default])
    obstacles = []
    for obstacle in getattr(scenario, "obstacles", []) or []:
        held = []
        if str(obstacle.get("type", "")).lower() == "box":
            held = [c.friction for c in contacts if _box_distance(c.position, obstacle) < 0.01]
        obstacles.append(min(held) if held else default)
    return {"ground": float(ground_mu), "obstacles": obstacles, "default": float(default)}


@dataclass(frozen=True)
class Solid:
    """A static body of the simulated world (world frame, SI units).

    Attributes:
        name: body name in ``Simulation.bodies`` (``obstacle3``, ``support1``).
        kind: ``"box"`` or ``"sphere"``.
        center: centre (3,), m.
        half_extents: box half extents (3,), m (``None`` for a sphere).
        radius: sphere radius, m (0 for a box).
        rotation: box rotation (3, 3) (identity for scenario boxes).
        friction: friction coefficient of its surface.
    """

    name: str
    kind: str
    center: np.ndarray
    half_extents: np.ndarray | None
    radius: float
    rotation: np.ndarray
    friction: float


def _support_rim(position, rotation, half, obstacles) -> np.ndarray:
    """Rim (m) of a support plate past its contact along the contact's x and y axes, (2,).

    :data:`SUPPORT_RIM`, except where the contact lies on a box obstacle (within 1 cm: a
    tilted hand on a rail's top, a palm on a wall): there the plate is that obstacle's surface
    tilted to the contact and ends where the obstacle's face ends (a rim of at least
    :data:`MIN_SUPPORT_RIM`), so that it does not stand out past a rail as a wall that is not
    there.
    """
    rim = np.full(2, SUPPORT_RIM)
    for obstacle in obstacles:
        if (
            str(obstacle.get("type", "")).lower() != "box"
            or _box_distance(position, obstacle) > 0.01
        ):
            continue
        centre = np.asarray(obstacle["center"], dtype=float)
        extent = np.asarray(obstacle["half_extents"], dtype=float)
        face = np.ones(3, dtype=bool)
        face[int(np.argmax(np.abs(rotation[:, 2])))] = False  # the face's own axes only
        for j in range(2):
            axis = rotation[:, j]
            room = np.inf
            for sign in (1.0, -1.0):
                for i in np.flatnonzero(face & (np.abs(axis) > 1e-9)):
                    step = sign * axis[i]
                    bound = centre[i] + np.sign(step) * extent[i]
                    room = min(room, (bound - position[i]) / step)
            rim[j] = min(rim[j], max(room - half[j], MIN_SUPPORT_RIM))
    return rim


def world_solids(scenario) -> list[Solid]:
    """The static bodies :func:`build_world` adds besides the ground, in the order it adds them.

    Hemispheres become spheres centred on their base (the lower half underground); boxes stay
    boxes; a contact that is neither on the ground nor on a box's top face gets a support under
    it: a column down to the ground for a horizontal foot contact, else a 4 cm plate oriented
    with the contact (:data:`SUPPORT_RIM` wider than the foot or hand on every side, less where
    the contact lies on a box obstacle whose face ends closer, :func:`_support_rim`).
    Frictions follow :func:`surface_frictions`; a support has its contact's.
    """
    ground = ground_height(scenario)
    frictions = surface_frictions(scenario)
    obstacles = list(getattr(scenario, "obstacles", []) or [])
    solids = []
    for k, (obstacle, friction) in enumerate(zip(obstacles, frictions["obstacles"], strict=True)):
        kind = str(obstacle.get("type", "")).lower()
        centre = np.asarray(obstacle["center"], dtype=float)
        if kind in ("hemisphere", "sphere"):
            radius = float(obstacle["radius"])
            solids.append(
                Solid(f"obstacle{k}", "sphere", centre, None, radius, np.eye(3), friction)
            )
        elif kind == "box":
            half = np.asarray(obstacle["half_extents"], dtype=float)
            solids.append(Solid(f"obstacle{k}", "box", centre, half, 0.0, np.eye(3), friction))
    for k, contact in enumerate(_scenario_contacts(scenario)):
        if _supported(contact, obstacles, ground):
            continue
        rot = np.asarray(contact.rotation, dtype=float)
        half = np.asarray(
            contact.half_extents if contact.half_extents is not None else (0.05, 0.05)
        )
        position = np.asarray(contact.position, dtype=float)
        depth = 0.02
        if rot[2, 2] > 0.999 and contact.kind == "foot" and position[2] - ground > 0.04:
            depth = 0.5 * (position[2] - ground)  # a column from the ground up
        rim = _support_rim(position, rot, half, obstacles)
        solids.append(
            Solid(
                f"support{k}",
                "box",
                position - depth * rot[:, 2],
                np.array([half[0] + rim[0], half[1] + rim[1], depth]),
                0.0,
                rot,
                float(contact.friction),
            )
        )
    return solids


def build_world(sim: Simulation, scenario, *, friction_scale: float = 1.0) -> None:
    """Add the ground, the scenario's obstacles and a support under any other contact.

    The ground plane is at z = 0, or lower when a foot contact lies below 0 (the other contacts
    then stand on supports, like stepping stones). Hemispheres become static spheres centred on
    their base (the lower half underground); boxes become static boxes; a contact that is
    neither on the ground nor on a box's top face gets a static support under it: a column
    down to the ground for a horizontal contact, else a 4 cm plate oriented with the contact.
    Every surface has the friction of the contacts made on it (:func:`surface_frictions`); a
    support has its contact's.

    Args:
        sim: the simulation to build in.
        scenario: the scenario.
        friction_scale: factor on every surface's friction (> 0; a disturbance of
            :mod:`dcm_gym.sim.disturbance`: the plan keeps the scenario's friction).

    Raises:
        OutOfRangeError, NonFiniteError: a friction_scale that is not a finite number > 0.
    """
    scale = positive_scalar("friction_scale", friction_scale)
    frictions = surface_frictions(scenario)
    sim.add_ground(friction=scale * frictions["ground"], height=ground_height(scenario))
    for solid in world_solids(scenario):
        if solid.kind == "sphere":
            sim.add_sphere(solid.name, solid.center, solid.radius, scale * solid.friction)
            continue
        colour = (
            (0.55, 0.45, 0.35, 1.0) if solid.name.startswith("obstacle") else (0.5, 0.5, 0.55, 1.0)
        )
        sim.add_box(
            solid.name,
            solid.center,
            solid.half_extents,
            scale * solid.friction,
            rgba=colour,
            quaternion=matrix_to_quaternion(solid.rotation),
        )
