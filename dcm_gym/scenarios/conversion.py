"""Scenarios from and to plain mappings and YAML files (the schema of :mod:`.scenario`).

:func:`scenario_from_dict` reads the robot, the interpolation ``f`` of eq. (12), the duration
bounds of eqs. (29)-(31), the contacts, the stances and the waypoints' stance indices, each
field checked by :class:`~dcm_gym.scenarios.schema._Reader`; :func:`scenario_to_dict` is its
inverse and :func:`scenario_from_yaml` reads a file.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from dcm_gym._validation import short
from dcm_gym._yaml import load_file
from dcm_gym.contacts.contact import (
    FRICTION_RANGE,
    HALF_EXTENTS_RANGE,
    MAX_NORMAL_FORCE_RANGE,
    POSITION_RANGE,
    Contact,
    Stance,
)
from dcm_gym.contacts.robot import (
    DELTA_Z_RANGE,
    GRAVITY_RANGE,
    MASS_RANGE,
    REACH_RANGE,
    RobotModel,
)
from dcm_gym.dcm.interpolation import PolynomialInterpolation
from dcm_gym.errors import DcmGymError, ScenarioError
from dcm_gym.scenarios.record import Scenario
from dcm_gym.scenarios.schema import (
    _CONTACT_FIELDS,
    _INTERPOLATION_FIELDS,
    _ROBOT_FIELDS,
    _SMOOTHSTEP_ORDERS,
    _TOP_FIELDS,
    CONTACT_KINDS,
    MAX_COEFFICIENTS,
    MAX_CONTACTS,
    MAX_STANCE_CONTACTS,
    MAX_WAYPOINTS,
    YAW_RANGE,
    _is_list,
    _read_obstacles,
    _read_waypoint_stances,
    _Reader,
    contact_frame,
)

__all__ = ["scenario_from_dict", "scenario_from_yaml", "scenario_to_dict"]


def _build_interpolation(reader: _Reader, value):
    from dcm_gym.dcm import Smoothstep

    if isinstance(value, Mapping):
        spec = reader.fields("interpolation", value, _INTERPOLATION_FIELDS)
        if len(spec) != 1:
            raise reader.fail("interpolation", "give exactly one of 'order' and 'coefficients'")
        if "coefficients" in spec:
            path = "interpolation.coefficients"
            coefficients = spec["coefficients"]
            if not _is_list(coefficients) or not 2 <= len(coefficients) <= MAX_COEFFICIENTS:
                raise reader.fail(path, f"expected a list of 2 to {MAX_COEFFICIENTS} numbers")
            numbers = [reader.number(f"{path}[{k}]", c) for k, c in enumerate(coefficients)]
            try:
                return PolynomialInterpolation(numbers)
            except (ValueError, DcmGymError) as exc:
                raise reader.fail(path, str(exc)) from None
        value = spec["order"]
        path = "interpolation.order"
    else:
        path = "interpolation"
    if isinstance(value, bool) or not isinstance(value, int) or value not in _SMOOTHSTEP_ORDERS:
        raise reader.fail(
            path, f"smoothstep order must be one of {_SMOOTHSTEP_ORDERS}, got {short(value)}"
        )
    return Smoothstep(int(value))


def _build_robot(reader: _Reader, value) -> RobotModel:
    robot = reader.fields("robot", value, _ROBOT_FIELDS)
    reader.require("robot", robot, ("mass", "delta_z"))
    kwargs: dict[str, Any] = {
        "mass": reader.number("robot.mass", robot["mass"], MASS_RANGE),
        "delta_z": reader.number("robot.delta_z", robot["delta_z"], DELTA_Z_RANGE),
    }
    if "gravity" in robot:
        kwargs["gravity"] = reader.number("robot.gravity", robot["gravity"], GRAVITY_RANGE)
    if "reach" in robot:
        reach_in = reader.fields("robot.reach", robot["reach"], CONTACT_KINDS)
        reach = {}
        for kind, bounds in reach_in.items():
            path = f"robot.reach.{kind}"
            low, high = reader.vector(path, bounds, 2, REACH_RANGE)
            if high <= low:
                raise reader.fail(path, f"need min < max, got {[low, high]}")
            reach[kind] = (float(low), float(high))
        kwargs["reach"] = reach
    try:
        return RobotModel(**kwargs)
    except (ValueError, DcmGymError) as exc:
        raise reader.fail("robot", str(exc)) from None


def _build_contact(reader: _Reader, name: str, value) -> Contact:
    path = f"contacts.{name}"
    spec = reader.fields(path, value, _CONTACT_FIELDS)
    kind = spec.get("kind", "foot")
    if not isinstance(kind, str) or kind not in CONTACT_KINDS:
        raise reader.fail(f"{path}.kind", f"must be one of {CONTACT_KINDS}, got {short(kind)}")
    reader.require(path, spec, ("position",))
    position = reader.vector(f"{path}.position", spec["position"], 3, POSITION_RANGE)
    if ("normal" in spec) == ("rotation" in spec):
        raise reader.fail(f"{path}.normal", "give exactly one of 'normal' and 'rotation'")
    if "normal" in spec:
        normal = reader.vector(f"{path}.normal", spec["normal"], 3)
        yaw = reader.number(f"{path}.yaw", spec.get("yaw", 0.0), YAW_RANGE)
        try:
            rotation = contact_frame(normal, yaw)
        except ScenarioError as exc:
            raise reader.fail(f"{path}.normal", str(exc).removeprefix("normal: ")) from None
    else:
        if "yaw" in spec:
            raise reader.fail(f"{path}.yaw", "only allowed with 'normal', not with 'rotation'")
        rotation = reader.matrix(f"{path}.rotation", spec["rotation"])
        if (
            np.max(np.abs(rotation)) > 1.0 + 1e-6
            or not np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-6)
            or (np.linalg.det(rotation) < 0)
        ):
            raise reader.fail(f"{path}.rotation", "must be a rotation matrix (orthonormal, det +1)")
    half_extents = spec.get("half_extents")
    if half_extents is not None:
        extents = reader.vector(f"{path}.half_extents", half_extents, 2, HALF_EXTENTS_RANGE)
        half_extents = tuple(float(h) for h in extents)
    kwargs: dict[str, Any] = {
        "half_extents": half_extents,
        "friction": reader.number(f"{path}.friction", spec.get("friction", 0.7), FRICTION_RANGE),
        "name": name,
        "kind": kind,
    }
    if spec.get("max_normal_force") is not None:
        kwargs["max_normal_force"] = reader.number(
            f"{path}.max_normal_force", spec["max_normal_force"], MAX_NORMAL_FORCE_RANGE
        )
    try:
        return Contact(position, rotation, **kwargs)
    except (ValueError, DcmGymError) as exc:
        raise reader.fail(path, str(exc)) from None


def _read_stances(reader: _Reader, value, contacts: dict) -> tuple[list, list]:
    if not _is_list(value) or not 1 <= len(value) <= MAX_WAYPOINTS:
        raise reader.fail(
            "stances", f"expected a list of 1 to {MAX_WAYPOINTS} lists of contact names"
        )
    stances, stance_names = [], []
    for k, names in enumerate(value):
        path = f"stances[{k}]"
        if not _is_list(names) or not 1 <= len(names) <= MAX_STANCE_CONTACTS:
            raise reader.fail(path, f"expected a list of 1 to {MAX_STANCE_CONTACTS} contact names")
        for j, contact_name in enumerate(names):
            if not isinstance(contact_name, str | int) or isinstance(contact_name, bool):
                raise reader.fail(
                    f"{path}[{j}]", f"expected a contact name, got {short(contact_name)}"
                )
            if str(contact_name) not in contacts:
                raise reader.fail(f"{path}[{j}]", f"unknown contact {short(contact_name)}")
        members = [str(c) for c in names]
        if len(set(members)) != len(members):
            raise reader.fail(path, "lists a contact twice")
        try:
            stances.append(Stance([contacts[c] for c in members]))
        except (ValueError, DcmGymError) as exc:
            raise reader.fail(path, str(exc)) from None
        stance_names.append(members)
    return stances, stance_names


def scenario_from_dict(data, *, name: str | None = None, where: str = "scenario") -> Scenario:
    """Build a :class:`Scenario` from a mapping following the schema in the module docstring.

    Args:
        data: the parsed YAML mapping.
        name: default name when ``data`` has no ``name`` field.
        where: label used as the prefix of error messages (usually the file name).

    Returns:
        The validated scenario.

    Raises:
        ScenarioError: a field is missing, unknown, of the wrong type or outside its range
            (see the module docstring); the message names it by its YAML path.
    """
    reader = _Reader(where)
    data = reader.fields("", data, _TOP_FIELDS)
    reader.require("", data, ("robot", "contacts", "stances", "waypoint_stances"))
    scenario_name = reader.name("name", data.get("name", name or "scenario"))
    description = data.get("description")
    if description is not None and not isinstance(description, str):
        raise reader.fail("description", f"expected a string, got {short(description)}")
    seed = reader.seed(data.get("seed"))
    robot = _build_robot(reader, data["robot"])
    interpolation = _build_interpolation(reader, data.get("interpolation", 5))
    t_min, t_max = reader.durations(data.get("t_min", 0.1), data.get("t_max", 10.0))

    contact_specs = reader.mapping("contacts", data["contacts"])
    if not 1 <= len(contact_specs) <= MAX_CONTACTS:
        raise reader.fail("contacts", f"must name 1 to {MAX_CONTACTS} contacts")
    keys = [str(k) for k in contact_specs]
    if len(set(keys)) != len(keys):
        raise reader.fail("contacts", "two contact names read as the same string")
    contacts = {str(k): _build_contact(reader, str(k), v) for k, v in contact_specs.items()}
    stances, stance_names = _read_stances(reader, data["stances"], contacts)
    waypoint_stances = _read_waypoint_stances(reader, data["waypoint_stances"], len(stances))
    obstacles = _read_obstacles(reader, data.get("obstacles"))
    try:
        return Scenario(
            name=scenario_name,
            stances=stances,
            waypoint_stances=waypoint_stances,
            robot=robot,
            interpolation=interpolation,
            t_min=t_min,
            t_max=t_max,
            obstacles=obstacles,
            description=(description or "").strip(),
            contacts=contacts,
            stance_names=stance_names,
            seed=seed,
        )
    except ScenarioError as exc:  # checked above already; name the file all the same
        raise reader.fail("<scenario>", str(exc)) from None


def scenario_from_yaml(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file.

    Args:
        path: file path.

    Returns:
        The scenario; its name defaults to the file stem.

    Raises:
        ScenarioError: the file is missing or unreadable, larger than 1 MB, not UTF-8, not
            YAML, breaks a bound of :mod:`dcm_gym._yaml` (nesting, scalar length, alias
            expansion), or breaks the schema; the message names the file and the field.
    """
    path = Path(path)
    data = load_file(path, ScenarioError, what="scenario file")
    scenario = scenario_from_dict(data, name=path.stem, where=path.name)
    return _with_source(scenario, str(path))


def _with_source(scenario: Scenario, source: str) -> Scenario:
    from dataclasses import replace

    return replace(scenario, source=source)


def scenario_to_dict(scenario: Scenario) -> dict:
    """Inverse of :func:`scenario_from_dict` (YAML-ready plain types).

    Args:
        scenario: a scenario whose contacts carry ``name``; the robot's reach and the
            interpolation order are written when they can be read back.

    Returns:
        A mapping that :func:`scenario_from_dict` turns back into an equal scenario.
    """
    robot = scenario.robot
    robot_dict: dict[str, Any] = {
        "mass": float(robot.mass),
        "delta_z": float(robot.delta_z),
        "gravity": float(getattr(robot, "gravity", 9.81)),
    }
    reach = getattr(robot, "reach", None)
    if isinstance(reach, Mapping):
        robot_dict["reach"] = {str(k): [float(v[0]), float(v[1])] for k, v in reach.items()}
    interp = scenario.interpolation
    coefficients = getattr(interp, "coefficients", None)
    if coefficients is not None and type(interp).__name__ == "PolynomialInterpolation":
        interp_dict: Any = {"coefficients": [float(c) for c in np.ravel(coefficients)]}
    else:
        interp_dict = int(interp.order)
    contacts = {}
    for name, contact in scenario.contacts.items():
        entry: dict[str, Any] = {
            "kind": str(getattr(contact, "kind", "foot")),
            "position": np.asarray(contact.position, dtype=float).tolist(),
            "rotation": np.asarray(contact.rotation, dtype=float).tolist(),
            "friction": float(contact.friction),
        }
        half = getattr(contact, "half_extents", None)
        if half is not None:
            entry["half_extents"] = [float(h) for h in np.ravel(half)]
        force = float(getattr(contact, "max_normal_force", math.inf))
        if math.isfinite(force):
            entry["max_normal_force"] = force
        contacts[name] = entry
    out: dict[str, Any] = {
        "name": scenario.name,
        "description": scenario.description,
        "robot": robot_dict,
        "interpolation": interp_dict,
        "t_min": float(scenario.t_min),
        "t_max": float(scenario.t_max),
        "contacts": contacts,
        "stances": [list(names) for names in scenario.stance_names],
        "waypoint_stances": [int(i) for i in scenario.waypoint_stances],
        "obstacles": [dict(o) for o in scenario.obstacles],
    }
    if scenario.seed is not None:
        out["seed"] = int(scenario.seed)
    return out
