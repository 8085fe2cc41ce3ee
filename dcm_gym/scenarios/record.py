"""The :class:`Scenario` record: one VRP placement problem of Section V, validated on build.

The fields are checked against the ranges of :mod:`dcm_gym.scenarios.schema` (the table in
:mod:`dcm_gym.scenarios.scenario`), so Python construction enforces what the YAML loader does.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dcm_gym._validation import short
from dcm_gym.contacts.contact import Contact, Stance
from dcm_gym.contacts.robot import RobotModel
from dcm_gym.dcm.interpolation import PolynomialInterpolation
from dcm_gym.scenarios.schema import (
    MAX_CONTACTS,
    MAX_STANCE_CONTACTS,
    MAX_WAYPOINTS,
    _is_list,
    _read_obstacles,
    _read_waypoint_stances,
    _Reader,
)

__all__ = ["Scenario"]


@dataclass(frozen=True, eq=False)
class Scenario:
    """One VRP placement problem: stances, robot, interpolation and duration bounds.

    Every field is validated when the record is built (see the ranges in the module
    docstring); the arrays and lists are normalized (``waypoint_stances`` to an int64 array,
    ``stances`` and ``obstacles`` to lists).

    Attributes:
        name: scenario name (file stem for shipped scenarios, ``random-<seed>`` for generated).
        stances: the stance sequence ``(sigma_i)`` of Section V, ``list[Stance]``.
        waypoint_stances: stance index of every VRP waypoint, int array (n,) (paper:
            ``[0, 0, 1, 1, 2, 3, 3]``).
        robot: the ``RobotModel`` (mass, CoM height, reach limits).
        interpolation: VRP interpolation ``f`` of eq. (12) (``Smoothstep`` or
            ``PolynomialInterpolation``).
        t_min: lower bound of the transition-phase durations, s, in ``[0.01, t_max)``.
        t_max: upper bound of the transition-phase durations, s, in ``(t_min, 60]``.
        obstacles: obstacle descriptions (dicts with ``type`` and geometry, as in the YAML).
        description: free text.
        contacts: name -> ``Contact``, every contact used by a stance.
        stance_names: contact names of each stance, same order as ``stances``.
        seed: generator seed for generated scenarios (an int in ``[0, 2**63)``), else ``None``.
        source: file the scenario was read from, else ``None``.

    Raises:
        ScenarioError: a field has the wrong type or lies outside its range.
    """

    name: str
    stances: list
    waypoint_stances: np.ndarray
    robot: Any
    interpolation: Any
    t_min: float = 0.1
    t_max: float = 10.0
    obstacles: list = field(default_factory=list)
    description: str = ""
    contacts: dict = field(default_factory=dict)
    stance_names: list = field(default_factory=list)
    seed: int | None = None
    source: str | None = None

    def __post_init__(self) -> None:
        reader = _Reader("Scenario")
        set_ = object.__setattr__  # frozen dataclass: normalize in place once
        set_(self, "name", reader.name("name", self.name))
        if not isinstance(self.description, str):
            raise reader.fail("description", f"expected a string, got {short(self.description)}")
        if not isinstance(self.robot, RobotModel):
            raise reader.fail("robot", f"expected a RobotModel, got {type(self.robot).__name__}")
        if not isinstance(self.interpolation, PolynomialInterpolation):
            raise reader.fail(
                "interpolation",
                "expected a Smoothstep or PolynomialInterpolation, "
                f"got {type(self.interpolation).__name__}",
            )
        t_min, t_max = reader.durations(self.t_min, self.t_max)
        set_(self, "t_min", t_min)
        set_(self, "t_max", t_max)
        stances = self.stances
        if not _is_list(stances) or not stances or len(stances) > MAX_WAYPOINTS:
            raise reader.fail("stances", f"expected a list of 1 to {MAX_WAYPOINTS} Stance objects")
        for k, stance in enumerate(stances):
            if not isinstance(stance, Stance):
                raise reader.fail(f"stances[{k}]", f"expected a Stance, got {short(stance)}")
            if len(stance) > MAX_STANCE_CONTACTS:
                raise reader.fail(
                    f"stances[{k}]", f"has {len(stance)} contacts, at most {MAX_STANCE_CONTACTS}"
                )
        set_(self, "stances", list(stances))
        waypoints = self.waypoint_stances
        if isinstance(waypoints, np.ndarray):
            if waypoints.ndim != 1 or not np.issubdtype(waypoints.dtype, np.integer):
                raise reader.fail("waypoint_stances", "expected a 1-D integer array")
            waypoints = waypoints.tolist()
        set_(self, "waypoint_stances", _read_waypoint_stances(reader, waypoints, len(stances)))
        if not isinstance(self.contacts, Mapping) or len(self.contacts) > MAX_CONTACTS:
            raise reader.fail("contacts", f"expected a mapping of at most {MAX_CONTACTS} contacts")
        for key, contact in self.contacts.items():
            if not isinstance(key, str) or not isinstance(contact, Contact):
                raise reader.fail(f"contacts.{key}", "expected a str -> Contact entry")
        names = self.stance_names
        if not _is_list(names) or (names and len(names) != len(stances)):
            raise reader.fail("stance_names", "expected one list of contact names per stance")
        for k, members in enumerate(names):
            if not _is_list(members) or not all(isinstance(m, str) for m in members):
                raise reader.fail(f"stance_names[{k}]", "expected a list of contact names")
        set_(self, "obstacles", _read_obstacles(reader, self.obstacles))
        set_(self, "seed", reader.seed(self.seed))
        if self.source is not None and not isinstance(self.source, str):
            raise reader.fail("source", f"expected a string or None, got {short(self.source)}")

    @property
    def n_waypoints(self) -> int:
        """Number n of VRP waypoints (rows of V)."""
        return int(self.waypoint_stances.shape[0])

    @property
    def n_stances(self) -> int:
        """Number of stances in the sequence."""
        return len(self.stances)

    @property
    def b(self) -> float:
        """Time constant ``b = sqrt(delta_z / g)`` of the robot, s."""
        return float(self.robot.b)

    def __repr__(self) -> str:
        return (
            f"Scenario(name={self.name!r}, n_stances={self.n_stances}, "
            f"n_waypoints={self.n_waypoints}, waypoint_stances={self.waypoint_stances.tolist()})"
        )
