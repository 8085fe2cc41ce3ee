"""Scenario records, their YAML schema and the physical ranges every field must lie in.

A scenario is everything the VRP placement problem of Section V needs besides the VRPs
themselves: the robot model, the contacts, the sequence of stances ``(sigma_i)``, which stance
each VRP waypoint belongs to, the VRP interpolation function ``f`` of eq. (12) and the bounds
``[t_min, t_max]`` of the transition-phase durations used for the hulls of Section IV.

YAML schema (every length in m, every mass in kg, every duration in s)::

    name: toro_hemisphere            # optional, a string; defaults to the file stem
    description: free text           # optional, a string
    seed: 7                          # optional, generator seed: an integer >= 0
    robot:
      mass: 76.0                     # kg
      delta_z: 0.9                   # CoM height above the contacts (b = sqrt(dz/g))
      gravity: 9.81                  # optional
      reach:                         # optional, kind -> [min, max] CoM-to-contact distance
        foot: [0.55, 1.15]
        hand: [0.2, 0.9]
    interpolation: 5                 # smoothstep order 1/3/5/7, or {order: 5},
                                     # or {coefficients: [...]} (polynomial s(tau), low to high)
    t_min: 0.1                       # optional, duration bounds of eq. (29)-(31)
    t_max: 10.0
    contacts:                        # name -> contact
      c1:
        kind: foot                   # foot | hand
        position: [0.0, -0.1, 0.0]   # contact point, world frame
        normal: [0, 0, 1]            # either normal (x axis chosen from world x) ...
        rotation: [[...], ...]       # ... or the full 3x3 contact frame (z = normal)
        yaw: 0.0                     # optional with normal: heading of the x axis, rad
        half_extents: [0.11, 0.05]   # optional; absent or null means a point contact
        friction: 0.7                # optional, > 0 (default 0.7)
        max_normal_force: 1500.0     # optional (default unbounded)
    stances:                         # list of lists of contact names (sigma_1 ... sigma_k)
      - [c1, c2]
    waypoint_stances: [0, 0, 1]      # stance index of each VRP waypoint, non-decreasing,
                                     # starting at 0, ending at k-1, no stance skipped
    obstacles:                       # optional, plotted and simulated as static bodies
      - {type: hemisphere, center: [0.33, -0.1, 0.0], radius: 0.15}
      - {type: box, center: [...], half_extents: [...]}

Every other key, at any level, is refused with the list of the accepted ones.

Accepted ranges. Every number must be finite (only ``max_normal_force`` may be ``.inf``). The
checks run whenever a :class:`Scenario`, :class:`~dcm_gym.contacts.Contact` or
:class:`~dcm_gym.contacts.RobotModel` is built, so the YAML loader and Python construction
enforce the same ranges; the constants live next to the class that checks them.

=================================== ============================ ==============================
field                               accepted                     constant
=================================== ============================ ==============================
robot.mass                          [1, 1000] kg                 ``robot.MASS_RANGE``
robot.delta_z                       [0.1, 3] m                   ``robot.DELTA_Z_RANGE``
robot.gravity                       [0.1, 100] m/s^2             ``robot.GRAVITY_RANGE``
robot.reach.<kind>: [min, max]      each in [0, 10] m, min < max ``robot.REACH_RANGE``
t_min                               [0.01, 60) s, below t_max    ``T_MIN_RANGE``
t_max                               (0.01, 60] s, above t_min    ``T_MAX_RANGE``
contacts.<c>.position[k]            [-1000, 1000] m              ``contact.POSITION_RANGE``
contacts.<c>.normal                 3 numbers, length >= 1e-9    (a direction, any length)
contacts.<c>.rotation               orthonormal 3x3, det +1      (tolerance 1e-6)
contacts.<c>.yaw                    [-6.28319, 6.28319] rad      ``YAW_RANGE`` (one turn)
contacts.<c>.half_extents[k]        (0, 10] m                    ``contact.HALF_EXTENTS_RANGE``
contacts.<c>.friction               (0, 10]                      ``contact.FRICTION_RANGE``
contacts.<c>.max_normal_force       (0, inf] N                   ``MAX_NORMAL_FORCE_RANGE``
obstacles[k].center[j]              [-1000, 1000] m              ``contact.POSITION_RANGE``
obstacles[k].radius, half_extents   (0, 100] m                   ``OBSTACLE_SIZE_RANGE``
interpolation.coefficients          2 to 16 numbers              ``MAX_COEFFICIENTS``
contacts                            1 to 256 contacts            ``MAX_CONTACTS``
stances[k]                          1 to 16 contacts             ``MAX_STANCE_CONTACTS``
waypoint_stances                    2 to 64 waypoints            ``MAX_WAYPOINTS``
seed                                integer, 0 <= seed < 2**63   ``MAX_SEED``
name / description                  non-empty string / string
=================================== ============================ ==============================

Friction 0 is refused: at mu = 0 the linearized pyramid collapses onto the normal ray and the
rectangle's wrench cone loses its interior; use a small mu such as 0.01 for a slippery contact.
The ranges are wide enough for every shipped and generated scenario and narrow enough that the
hull bounds of Section IV and the wrench QP (34) stay well conditioned.

Errors are :class:`~dcm_gym.errors.ScenarioError` (a ``DcmGymError`` and ``ValueError``) that
name the file and the field's YAML path, and the accepted range, for example
``toro.yaml: contacts.c3.friction: must be in (0, 10], got 0.0``.

Layout: :mod:`~dcm_gym.scenarios.schema` holds the accepted fields and ranges and the field
reader, :mod:`~dcm_gym.scenarios.record` the :class:`Scenario` record, and
:mod:`~dcm_gym.scenarios.conversion` the dict / YAML conversion; this module exports them all.
"""

from __future__ import annotations

from dcm_gym.scenarios.conversion import scenario_from_dict, scenario_from_yaml, scenario_to_dict
from dcm_gym.scenarios.record import Scenario
from dcm_gym.scenarios.schema import (
    CONTACT_KINDS,
    MAX_COEFFICIENTS,
    MAX_CONTACTS,
    MAX_SEED,
    MAX_STANCE_CONTACTS,
    MAX_WAYPOINTS,
    OBSTACLE_SIZE_RANGE,
    OBSTACLE_TYPES,
    T_MAX_RANGE,
    T_MIN_RANGE,
    YAW_RANGE,
    contact_frame,
)

__all__ = [
    "Scenario",
    "scenario_from_dict",
    "scenario_from_yaml",
    "scenario_to_dict",
    "contact_frame",
    "CONTACT_KINDS",
    "OBSTACLE_TYPES",
    "T_MIN_RANGE",
    "T_MAX_RANGE",
    "YAW_RANGE",
    "OBSTACLE_SIZE_RANGE",
    "MAX_COEFFICIENTS",
    "MAX_CONTACTS",
    "MAX_STANCE_CONTACTS",
    "MAX_WAYPOINTS",
    "MAX_SEED",
]
