"""Physical ranges of scenario fields (issue 13, "Bad input"), for YAML and Python construction.

The accepted ranges are written out here as numbers (mass 1-1000 kg, delta_z 0.1-3 m, ...), not
read from the package's constants, so a changed or removed check fails these tests.
"""

import copy
import math

import numpy as np
import pytest
import yaml

from dcm_gym import planning, scenarios
from dcm_gym.contacts import Contact, RobotModel, Stance
from dcm_gym.dcm import Smoothstep
from dcm_gym.errors import DcmGymError, InvalidArgumentError, ScenarioError
from dcm_gym.scenarios import scenario as scenario_module

BASE = yaml.safe_load(
    """
name: ranges
seed: 3
robot: {mass: 76.0, delta_z: 0.9, gravity: 9.81, reach: {foot: [0.55, 1.1]}}
interpolation: 5
t_min: 0.1
t_max: 10.0
contacts:
  a: {kind: foot, position: [0, -0.1, 0], normal: [0, 0, 1], half_extents: [0.11, 0.05]}
  b: {kind: foot, position: [0, 0.1, 0], normal: [0, 0, 1], half_extents: [0.11, 0.05],
      friction: 0.7, max_normal_force: 2000.0}
stances: [[a, b], [b]]
waypoint_stances: [0, 0, 1]
obstacles:
  - {type: hemisphere, center: [0.3, -0.1, 0.0], radius: 0.15}
  - {type: box, center: [0.3, 0.4, 0.85], half_extents: [0.15, 0.06, 0.05]}
"""
)


def _edited(path: str, value):
    """BASE with the field at the dotted ``path`` set to ``value`` (``[k]`` indexes lists)."""
    data = copy.deepcopy(BASE)
    node = data
    keys = path.replace("[", ".[").split(".")
    for key in keys[:-1]:
        node = node[int(key[1:-1])] if key.startswith("[") else node[key]
    last = keys[-1]
    if last.startswith("["):
        node[int(last[1:-1])] = value
    else:
        node[last] = value
    return data


def _load_yaml(tmp_path, data):
    path = tmp_path / "case.yaml"
    path.write_text(yaml.safe_dump(data))
    return scenarios.load(path)


# Each row: YAML path, a bad value, the accepted range the message must show.
OUT_OF_RANGE = [
    ("robot.mass", 1e308, "[1, 1000] kg"),
    ("robot.mass", 0.999, "[1, 1000] kg"),
    ("robot.mass", 1000.001, "[1, 1000] kg"),
    ("robot.mass", 0.0, "[1, 1000] kg"),
    ("robot.delta_z", 1e308, "[0.1, 3] m"),
    ("robot.delta_z", 0.0999, "[0.1, 3] m"),
    ("robot.delta_z", 3.001, "[0.1, 3] m"),
    ("robot.gravity", 0.0, "[0.1, 100] m/s^2"),
    ("robot.gravity", 1e6, "[0.1, 100] m/s^2"),
    ("robot.reach.foot", [0.5, 1e308], "[0, 10] m"),
    ("robot.reach.foot", [-0.1, 1.0], "[0, 10] m"),
    ("t_max", 1e308, "(0.01, 60] s"),
    ("t_max", 60.001, "(0.01, 60] s"),
    ("t_min", 1e-308, "[0.01, 60) s"),
    ("t_min", 0.00999, "[0.01, 60) s"),
    ("t_min", -1.0, "[0.01, 60) s"),
    ("contacts.a.friction", 0.0, "(0, 10]"),
    ("contacts.a.friction", -0.2, "(0, 10]"),
    ("contacts.a.friction", 10.001, "(0, 10]"),
    ("contacts.a.friction", 1e308, "(0, 10]"),
    ("contacts.a.position", [1e308, 0.0, 0.0], "[-1000, 1000] m"),
    ("contacts.a.position", [0.0, -1000.001, 0.0], "[-1000, 1000] m"),
    ("contacts.a.half_extents", [1e308, 0.05], "(0, 10] m"),
    ("contacts.a.half_extents", [0.11, 10.001], "(0, 10] m"),
    ("contacts.a.half_extents", [0.11, 0.0], "(0, 10] m"),
    ("contacts.a.half_extents", [0.11, -1e-308], "(0, 10] m"),
    ("contacts.b.max_normal_force", 0.0, "(0, inf] N"),
    ("contacts.b.max_normal_force", -1e308, "(0, inf] N"),
    ("contacts.a.yaw", 1e308, "rad"),
    ("obstacles[0].radius", 1e308, "(0, 100] m"),
    ("obstacles[0].radius", 0.0, "(0, 100] m"),
    ("obstacles[1].half_extents", [0.1, 0.1, 1e308], "(0, 100] m"),
    ("obstacles[0].center", [0.0, 1e308, 0.0], "[-1000, 1000] m"),
]


def _field_of(path: str, value) -> str:
    """The YAML path the error must name (vectors name the offending entry)."""
    if isinstance(value, list):
        bad = [k for k, v in enumerate(value) if v not in (0.0, 0.05, 0.1, 0.11, 0.5, 1.0)]
        return f"{path}[{bad[0] if bad else 1}]"
    return path


@pytest.mark.parametrize(("path", "value", "accepted"), OUT_OF_RANGE)
def test_out_of_range_field_names_the_field_and_its_range(tmp_path, path, value, accepted):
    with pytest.raises(ScenarioError) as info:
        _load_yaml(tmp_path, _edited(path, value))
    message = str(info.value)
    assert message.startswith("case.yaml: ")
    assert _field_of(path, value) in message
    assert accepted in message
    assert isinstance(info.value, DcmGymError) and isinstance(info.value, ValueError)


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize(
    "path",
    [
        "robot.mass",
        "robot.delta_z",
        "robot.gravity",
        "t_min",
        "t_max",
        "contacts.a.friction",
        "contacts.a.yaw",
        "obstacles[0].radius",
    ],
)
def test_nonfinite_numbers_are_refused(path, value):
    with pytest.raises(ScenarioError, match=path.replace("[", r"\[").replace("]", r"\]")):
        scenarios.scenario_from_dict(_edited(path, value))


def test_unbounded_force_is_the_only_infinity_accepted(tmp_path):
    text = yaml.safe_dump(_edited("contacts.b.max_normal_force", 1.0)).replace(
        "max_normal_force: 1.0", "max_normal_force: .inf"
    )
    path = tmp_path / "inf.yaml"
    path.write_text(text)
    assert scenarios.load(path).contacts["b"].max_normal_force == math.inf
    with pytest.raises(ScenarioError, match=r"contacts\.b\.max_normal_force"):
        scenarios.scenario_from_dict(_edited("contacts.b.max_normal_force", math.nan))


# Each row: YAML path and a value on the edge of its range, which must load unchanged.
ON_THE_EDGE = [
    ("robot.mass", 1.0),
    ("robot.mass", 1000.0),
    ("robot.delta_z", 0.1),
    ("robot.delta_z", 3.0),
    ("robot.gravity", 0.1),
    ("robot.gravity", 100.0),
    ("t_min", 0.01),
    ("t_max", 60.0),
    ("contacts.a.friction", 10.0),
    ("contacts.a.friction", 1e-3),
    ("contacts.a.half_extents", [10.0, 10.0]),
    ("contacts.a.position", [1000.0, -1000.0, 1000.0]),
    ("contacts.b.max_normal_force", 1e308),
]


@pytest.mark.parametrize(("path", "value"), ON_THE_EDGE)
def test_values_on_the_edge_of_their_range_load(path, value):
    s = scenarios.scenario_from_dict(_edited(path, value))
    got = {
        "robot.mass": lambda: s.robot.mass,
        "robot.delta_z": lambda: s.robot.delta_z,
        "robot.gravity": lambda: s.robot.gravity,
        "t_min": lambda: s.t_min,
        "t_max": lambda: s.t_max,
        "contacts.a.friction": lambda: s.contacts["a"].friction,
        "contacts.a.half_extents": lambda: s.contacts["a"].half_extents.tolist(),
        "contacts.a.position": lambda: s.contacts["a"].position.tolist(),
        "contacts.b.max_normal_force": lambda: s.contacts["b"].max_normal_force,
    }[path]()
    assert got == value


def test_t_min_must_stay_below_t_max():
    data = _edited("t_min", 5.0)
    data["t_max"] = 5.0
    with pytest.raises(ScenarioError, match=r"t_max: must be > t_min = 5\.0"):
        scenarios.scenario_from_dict(data)


def test_scene_at_the_extremes_of_robot_and_durations_gives_finite_costs():
    """Heaviest, tallest robot with the widest duration bounds: rest VRPs and g stay finite."""
    data = copy.deepcopy(BASE)
    data["robot"] = {"mass": 1000.0, "delta_z": 3.0, "gravity": 0.1}
    data["t_min"], data["t_max"] = 0.01, 60.0
    s = scenarios.scenario_from_dict(data)
    rest = planning.rest_vrps(s)
    assert rest.shape == (2, 3) and np.all(np.isfinite(rest))
    g = planning.cost(planning.initial_waypoints(s), s)
    assert math.isfinite(g) and 0.0 <= g <= s.n_waypoints


# ----------------------------------------------------------------------------- types and keys


@pytest.mark.parametrize("seed", ["abc", True, 1.5, -1, 2**63, [1], None])
def test_seed_must_be_a_nonnegative_integer(seed):
    data = _edited("seed", seed)
    if seed is None:
        assert scenarios.scenario_from_dict(data).seed is None
        return
    with pytest.raises(ScenarioError) as info:
        scenarios.scenario_from_dict(data)
    assert "seed" in str(info.value) and "integer" in str(info.value)


def test_seed_keeps_its_value():
    assert scenarios.scenario_from_dict(_edited("seed", 2**63 - 1)).seed == 2**63 - 1


@pytest.mark.parametrize(
    ("path", "value"),
    [("name", [1, 2]), ("name", 12), ("name", ""), ("description", {"a": 1})],
)
def test_name_and_description_must_be_strings(path, value):
    with pytest.raises(ScenarioError, match=f"{path}: expected a"):
        scenarios.scenario_from_dict(_edited(path, value))


@pytest.mark.parametrize(
    ("where", "accepted"),
    [
        ("", "name, description, robot"),
        ("robot", "mass, delta_z, gravity, reach"),
        ("robot.reach", "foot, hand"),
        ("contacts.a", "kind, position, normal, rotation, yaw"),
        ("obstacles[0]", "type, center, radius"),
        ("obstacles[1]", "type, center, half_extents"),
        ("interpolation", "order, coefficients"),
    ],
)
def test_unknown_keys_name_the_key_and_list_the_accepted_ones(where, accepted):
    data = copy.deepcopy(BASE)
    if where == "interpolation":
        data["interpolation"] = {"order": 5}
    node = data
    for key in where.replace("[", ".[").split(".") if where else []:
        node = node[int(key[1:-1])] if key.startswith("[") else node[key]
    node["colour"] = "red"
    with pytest.raises(ScenarioError) as info:
        scenarios.scenario_from_dict(data)
    message = str(info.value)
    assert (f"{where}.colour" if where else ": colour: ") in message
    assert "unknown field" in message and accepted in message


def test_mixed_type_unknown_keys_are_reported():
    data = copy.deepcopy(BASE)
    data[1] = "x"
    data["zz"] = "y"
    with pytest.raises(ScenarioError, match="unknown field"):
        scenarios.scenario_from_dict(data)


def test_interpolation_needs_exactly_one_of_order_and_coefficients():
    with pytest.raises(ScenarioError, match="exactly one"):
        scenarios.scenario_from_dict(
            _edited("interpolation", {"order": 5, "coefficients": [0.0, 1.0]})
        )
    with pytest.raises(ScenarioError, match="2 to 16 numbers"):
        scenarios.scenario_from_dict(_edited("interpolation", {"coefficients": [0.0] * 16 + [1]}))
    s = scenarios.scenario_from_dict(_edited("interpolation", {"coefficients": [0.0, 1.0]}))
    assert s.interpolation.order == 1


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        ("waypoint_stances", [0] * 64 + [1], "2 to 64"),
        ("stances", [["a"]] * 65, "1 to 64"),
        ("stances", [["a", "b"], ["b", "a", "a"]], "twice"),
        ("stances", [["a", "b"], [["b"]]], r"stances\[1\]\[0\]"),
        ("contacts.a.kind", ["foot"], "contacts.a.kind"),
        ("contacts.a.yaw", 0.1, "contacts.a.yaw"),
        ("contacts.a.normal", [1e-308, 0.0, 0.0], "nonzero"),
        ("contacts.a.position", "0 0 0", "contacts.a.position"),
        ("robot.mass", "76", "robot.mass"),
        ("robot.mass", 10**400, "robot.mass"),
        ("obstacles", [{"type": "box"}] * 257, "at most 256"),
    ],
)
def test_sizes_and_types_are_checked(path, value, message):
    data = _edited(path, value)
    if path == "contacts.a.yaw":  # yaw only goes with a normal
        data["contacts"]["a"].pop("normal")
        data["contacts"]["a"]["rotation"] = np.eye(3).tolist()
    with pytest.raises(ScenarioError, match=message):
        scenarios.scenario_from_dict(data)


def test_huge_normal_is_a_direction():
    s = scenarios.scenario_from_dict(_edited("contacts.a.normal", [0.0, 1e308, 1e308]))
    np.testing.assert_allclose(s.contacts["a"].normal, [0.0, 1 / math.sqrt(2), 1 / math.sqrt(2)])


def test_unreadable_file_is_a_scenario_error(tmp_path):
    path = tmp_path / "bin.yaml"
    path.write_bytes(b"\xff\xfe\x00robot")
    with pytest.raises(ScenarioError, match="bin.yaml"):
        scenarios.load(path)
    deep = tmp_path / "deep.yaml"
    deep.write_text("robot: " + "[" * 5000 + "]" * 5000)
    with pytest.raises(ScenarioError, match="deep.yaml"):
        scenarios.load(deep)


# ----------------------------------------------------------------------------- Python objects


@pytest.mark.parametrize(
    ("kwargs", "field", "accepted"),
    [
        ({"mass": 1e308}, "mass", "[1, 1000] kg"),
        ({"mass": 0.5}, "mass", "[1, 1000] kg"),
        ({"delta_z": 5.0}, "delta_z", "[0.1, 3] m"),
        ({"delta_z": 0.05}, "delta_z", "[0.1, 3] m"),
        ({"gravity": 1e3}, "gravity", "[0.1, 100] m/s^2"),
        ({"reach": {"foot": (0.5, math.inf)}}, "reach['foot'] max", "[0, 10] m"),
        ({"reach": {"foot": (0.5, 20.0)}}, "reach['foot'] max", "[0, 10] m"),
        ({"mass": True}, "mass", "[1, 1000] kg"),
        ({"mass": "heavy"}, "mass", "[1, 1000] kg"),
    ],
)
def test_robot_model_ranges(kwargs, field, accepted):
    with pytest.raises(InvalidArgumentError) as info:
        RobotModel(**kwargs)
    assert str(info.value).startswith(field) and accepted in str(info.value)


@pytest.mark.parametrize(
    ("kwargs", "field", "accepted"),
    [
        ({"friction": 0.0}, "friction", "(0, 10]"),
        ({"friction": 11.0}, "friction", "(0, 10]"),
        ({"position": [0.0, 0.0, 1e308]}, "position.z", "[-1000, 1000] m"),
        ({"position": [-2000.0, 0.0, 0.0]}, "position.x", "[-1000, 1000] m"),
        ({"half_extents": (1e308, 0.05)}, "half_extents.x", "(0, 10] m"),
        ({"half_extents": (0.1, 0.0)}, "half_extents.y", "(0, 10] m"),
        ({"max_normal_force": 0.0}, "max_normal_force", "(0, inf] N"),
        ({"max_normal_force": "a lot"}, "max_normal_force", "(0, inf] N"),
    ],
)
def test_contact_ranges(kwargs, field, accepted):
    args = {"position": [0.0, 0.0, 0.0], "rotation": np.eye(3)}
    args.update(kwargs)
    with pytest.raises(InvalidArgumentError) as info:
        Contact(**args)
    assert str(info.value).startswith(field) and accepted in str(info.value)


def test_contact_accepts_its_range_edges():
    c = Contact([1000.0, -1000.0, 0.0], np.eye(3), (10.0, 10.0), friction=10.0)
    assert c.friction == 10.0 and c.max_normal_force == math.inf
    assert Contact([0, 0, 0], np.eye(3), max_normal_force=1e308).max_normal_force == 1e308


def _python_scenario(**overrides):
    feet = [
        Contact([0, -0.1, 0], np.eye(3), (0.11, 0.05), name="a"),
        Contact([0, 0.1, 0], np.eye(3), (0.11, 0.05), name="b"),
    ]
    kwargs = {
        "name": "py",
        "stances": [Stance(feet), Stance(feet[1:])],
        "waypoint_stances": np.array([0, 0, 1]),
        "robot": RobotModel(),
        "interpolation": Smoothstep(5),
    }
    kwargs.update(overrides)
    return scenarios.Scenario(**kwargs)


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"t_max": 1e308}, r"t_max: must be in \(0\.01, 60\] s"),
        ({"t_min": 1e-308}, r"t_min: must be in \[0\.01, 60\) s"),
        ({"t_min": 2.0, "t_max": 1.0}, "t_max: must be > t_min"),
        ({"t_max": math.nan}, "t_max"),
        ({"name": [1, 2]}, "name: expected a non-empty string"),
        ({"seed": "abc"}, "seed: expected an integer"),
        ({"seed": True}, "seed: expected an integer"),
        ({"seed": -3}, "seed: must be an integer"),
        ({"robot": "toro"}, "robot: expected a RobotModel"),
        ({"interpolation": 5}, "interpolation: expected a Smoothstep"),
        ({"stances": []}, "stances"),
        ({"stances": ["a", "b"]}, r"stances\[0\]: expected a Stance"),
        ({"waypoint_stances": np.array([0, 2, 1])}, r"waypoint_stances\[1\]"),
        ({"waypoint_stances": np.array([0.0, 1.0])}, "integer"),
        ({"obstacles": [{"type": "sphere", "center": [0, 0, 0], "radius": -1.0}]}, "radius"),
        ({"description": None}, "description"),
        ({"contacts": {"a": "foot"}}, "contacts.a"),
        ({"stance_names": [["a"]]}, "stance_names"),
    ],
)
def test_python_scenario_is_validated_on_construction(overrides, message):
    with pytest.raises(ScenarioError, match=message) as info:
        _python_scenario(**overrides)
    assert str(info.value).startswith("Scenario: ")


def test_python_scenario_normalizes_its_fields():
    s = _python_scenario(waypoint_stances=[0, 0, 1], t_min=1, seed=np.int64(4))
    assert s.waypoint_stances.dtype == np.int64 and s.waypoint_stances.tolist() == [0, 0, 1]
    assert s.t_min == 1.0 and isinstance(s.t_min, float) and s.seed == 4
    assert type(s.seed) is int


# ----------------------------------------------------------------------------- shipped scenes


def test_every_shipped_and_generated_scene_is_inside_the_ranges():
    """The ranges leave every shipped, configs/ and generated scenario loadable (300 seeds)."""
    from pathlib import Path

    repo = Path(__file__).resolve().parents[1]
    loaded = [scenarios.load(n) for n in scenarios.names()]
    loaded += [scenarios.load(p) for p in sorted((repo / "configs" / "scenarios").glob("*.yaml"))]
    loaded += [scenarios.generate(seed) for seed in range(300)]
    loaded += scenarios.held_out(30) + scenarios.training(30, seed=700)
    loaded += scenarios.variants("toro_hemisphere", 10)
    assert len(loaded) >= 4 + 4 + 300 + 60 + 10
    for s in loaded:
        assert 1.0 <= s.robot.mass <= 1000.0 and 0.1 <= s.robot.delta_z <= 3.0
        assert 0.01 <= s.t_min < s.t_max <= 60.0
        for c in s.contacts.values():
            assert 0.0 < c.friction <= 10.0 and np.all(np.abs(c.position) <= 1000.0)


def test_the_module_docstring_tables_every_range():
    from dcm_gym.contacts import contact, robot

    doc = scenario_module.__doc__
    constants = [
        robot.MASS_RANGE,
        robot.DELTA_Z_RANGE,
        robot.GRAVITY_RANGE,
        scenario_module.T_MIN_RANGE,
        scenario_module.T_MAX_RANGE,
        contact.POSITION_RANGE,
        contact.HALF_EXTENTS_RANGE,
        contact.FRICTION_RANGE,
        contact.MAX_NORMAL_FORCE_RANGE,
        scenario_module.YAW_RANGE,
        scenario_module.OBSTACLE_SIZE_RANGE,
    ]
    for accepted in constants:
        assert str(accepted) in doc, accepted
    for count in ("16 numbers", "256 contacts", "16 contacts", "64 waypoints"):
        assert count in doc
    assert ">= 0" not in doc.split("friction:")[1].splitlines()[0]
