"""Scenario loading, schema errors, the generator and its splits, plotting smoke test."""

from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from dcm_gym import scenarios
from dcm_gym.errors import ScenarioError

REPO = Path(__file__).resolve().parents[1]

TORO_YAML = """
robot: {mass: 76.0, delta_z: 0.9}
interpolation: 5
contacts:
  a: {kind: foot, position: [0, -0.1, 0], normal: [0, 0, 1], half_extents: [0.11, 0.05]}
  b: {kind: foot, position: [0, 0.1, 0], normal: [0, 0, 1], half_extents: [0.11, 0.05]}
stances: [[a, b], [b]]
waypoint_stances: [0, 0, 1]
"""


def _write(tmp_path, text, name="case.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _mutated(tmp_path, edit):
    data = yaml.safe_load(TORO_YAML)
    edit(data)
    return _write(tmp_path, yaml.safe_dump(data))


def test_names_and_shipped_files():
    names = scenarios.names()
    for required in ("toro_hemisphere", "flat_walk", "stairs_up", "wall_support"):
        assert required in names
    # shipped inside the package, and configs/scenarios points at the same files
    data = scenarios.data_dir()
    assert (data / "toro_hemisphere.yaml").is_file()
    assert "dcm_gym" in data.parts
    configs = REPO / "configs" / "scenarios"
    assert sorted(p.name for p in configs.glob("*.yaml")) == sorted(f"{n}.yaml" for n in names)


def test_toro_hemisphere_matches_spec():
    s = scenarios.load("toro_hemisphere")
    assert s.n_waypoints == 7 and s.n_stances == 4
    assert s.waypoint_stances.tolist() == [0, 0, 1, 1, 2, 3, 3]
    assert s.stance_names == [["c1", "c2"], ["c1", "c2", "c3"], ["c2", "c3"], ["c2", "c3", "c4"]]
    assert s.robot.mass == 76.0 and s.robot.delta_z == 0.9
    assert s.interpolation.order == 5 and s.t_min == 0.1 and s.t_max == 10.0
    np.testing.assert_allclose(s.contacts["c1"].position, [0, -0.1, 0])
    np.testing.assert_allclose(s.contacts["c4"].position, [0.62, -0.1, 0])
    assert s.contacts["c3"].kind == "hand"
    assert any(o["type"] == "hemisphere" and o["radius"] == 0.15 for o in s.obstacles)
    # the stances hold the very contact objects of the contact table
    assert s.stances[1].contacts[2] is s.contacts["c3"]


@pytest.mark.parametrize("name", ["toro_hemisphere", "flat_walk", "stairs_up", "wall_support"])
def test_shipped_scenarios_are_consistent(name):
    s = scenarios.load(name)
    for contact in s.contacts.values():
        R = np.asarray(contact.rotation)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(R[:, 2], contact.normal)
    steps = np.diff(s.waypoint_stances)
    assert set(steps.tolist()) <= {0, 1}
    assert s.waypoint_stances[0] == 0 and s.waypoint_stances[-1] == s.n_stances - 1


def test_wall_support_has_vertical_wall_hand_and_stairs_rise():
    wall = scenarios.load("wall_support")
    hands = [c for c in wall.contacts.values() if c.kind == "hand"]
    assert hands and all(abs(c.normal[2]) < 1e-12 for c in hands)
    stairs = scenarios.load("stairs_up")
    heights = sorted({round(float(c.position[2]), 6) for c in stairs.contacts.values()})
    assert heights == [0.0, 0.15, 0.3, 0.45]
    walk = scenarios.load("flat_walk")
    feet_moves = [n for n in walk.contacts if n not in ("l0", "r0")]
    assert len(feet_moves) == 4


def test_load_by_path_and_random_name(tmp_path):
    path = _write(tmp_path, TORO_YAML, "mine.yaml")
    s = scenarios.load(path)
    assert s.name == "mine" and s.n_waypoints == 3
    assert scenarios.load(str(path)).source == str(path)
    assert scenarios.load(path) is s  # parsed once while the file is unchanged
    import os

    os.utime(path, ns=(0, 10**9))
    assert scenarios.load(path) is not s
    r = scenarios.load("random-7")
    assert r.seed == 7 and r.name == "random-7"


def test_unknown_name():
    with pytest.raises(ScenarioError, match="unknown scenario 'nope'"):
        scenarios.load("nope")
    with pytest.raises(ValueError):
        scenarios.load("nope")
    with pytest.raises(ScenarioError, match="not found"):
        scenarios.load("missing_file.yaml")


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda d: d["robot"].pop("mass"), "robot.mass"),
        (lambda d: d["robot"].update(mass=-1.0), "robot.mass"),
        (lambda d: d["robot"].update(delta_z="high"), "robot.delta_z"),
        (lambda d: d["contacts"]["a"].update(friction=-0.2), "contacts.a.friction"),
        (lambda d: d["contacts"]["a"].update(normal=[0, 0, 0]), "contacts.a.normal"),
        (lambda d: d["contacts"]["a"].update(position=[0, 0]), "contacts.a.position"),
        (lambda d: d["contacts"]["a"].update(kind="knee"), "contacts.a.kind"),
        (lambda d: d["contacts"]["a"].update(half_extents=[0.1, -0.05]), "contacts.a.half_extents"),
        (lambda d: d["contacts"]["a"].update(colour="red"), "contacts.a.colour"),
        (
            lambda d: (
                d["contacts"]["a"].pop("normal"),
                d["contacts"]["a"].update(rotation=[[1, 0, 0], [0, 2, 0], [0, 0, 1]]),
            ),
            "contacts.a.rotation",
        ),
        (lambda d: d["stances"].append(["a", "zz"]), "stances[2]"),
        (lambda d: d.update(stances=[]), "stances"),
        (lambda d: d.update(waypoint_stances=[0, 0, 2]), "waypoint_stances[2]"),
        (lambda d: d.update(waypoint_stances=[1, 0, 1]), "waypoint_stances"),
        (lambda d: d.update(interpolation=4), "interpolation"),
        (lambda d: d.update(t_min=2.0, t_max=1.0), "t_max"),
        (lambda d: d.pop("robot"), "robot"),
        (lambda d: d.update(speed=3), "speed"),
        (
            lambda d: d.update(obstacles=[{"type": "cone", "center": [0, 0, 0]}]),
            "obstacles[0].type",
        ),
        (lambda d: d.update(obstacles=[{"type": "hemisphere", "center": [0, 0, 0]}]), "radius"),
    ],
)
def test_malformed_file_names_the_field(tmp_path, edit, field):
    path = _mutated(tmp_path, edit)
    with pytest.raises(ScenarioError) as info:
        scenarios.load(path)
    message = str(info.value)
    assert field in message
    assert "case.yaml" in message


def test_not_yaml_and_not_mapping(tmp_path):
    with pytest.raises(ScenarioError, match="not valid YAML"):
        scenarios.load(_write(tmp_path, "robot: [1, 2\n"))
    with pytest.raises(ScenarioError, match="mapping"):
        scenarios.load(_write(tmp_path, "- 1\n- 2\n"))


@pytest.mark.parametrize("name", ["toro_hemisphere", "random-3"])
def test_dict_round_trip(name):
    s = scenarios.load(name)
    back = scenarios.scenario_from_dict(scenarios.scenario_to_dict(s))
    assert back.stance_names == s.stance_names
    np.testing.assert_array_equal(back.waypoint_stances, s.waypoint_stances)
    for key, contact in s.contacts.items():
        other = back.contacts[key]
        np.testing.assert_allclose(other.position, contact.position)
        np.testing.assert_allclose(other.rotation, contact.rotation)
        assert other.kind == contact.kind and other.friction == contact.friction
    assert back.robot.reach == s.robot.reach


def test_save_then_load_gives_the_same_problem(tmp_path):
    from dcm_gym import planning

    original = scenarios.generate(21)
    path = scenarios.save(original, tmp_path / "out" / "g21.yaml")
    back = scenarios.load(path)
    assert back.name == original.name and back.seed == 21
    V = planning.initial_waypoints(original)
    assert planning.cost(V + 0.02, back) == planning.cost(V + 0.02, original)


# ----------------------------------------------------------------------------- generator


def test_generator_is_seeded_and_deterministic():
    a = scenarios.scenario_to_dict(scenarios.generate(11))
    b = scenarios.scenario_to_dict(scenarios.generate(11))
    c = scenarios.scenario_to_dict(scenarios.generate(12))
    assert a == b
    assert a != c


@pytest.mark.parametrize("seed", range(0, 40))
def test_generated_scenarios_are_valid(seed):
    s = scenarios.generate(seed)
    assert 5 <= s.n_waypoints <= 9
    kinds = []
    for stance in s.stances:
        members = list(stance.contacts)
        assert 2 <= len(members) <= 4
        assert any(c.kind == "foot" for c in members), "every stance keeps a foot down"
        kinds += [c.kind for c in members]
    assert "hand" in kinds and "foot" in kinds
    # consecutive stances differ (a contact made or broken)
    for before, after in zip(s.stance_names, s.stance_names[1:], strict=False):
        assert set(before) != set(after)
    # uneven terrain: foothold normals stay within the tilt limit
    for c in s.contacts.values():
        if c.kind == "foot":
            assert c.normal[2] >= np.cos(np.radians(12.0)) - 1e-12
    assert s.waypoint_stances[0] == 0 and s.waypoint_stances[-1] == s.n_stances - 1
    assert set(np.diff(s.waypoint_stances).tolist()) <= {0, 1}


def test_generator_covers_variety():
    generated = [scenarios.generate(seed) for seed in range(30)]
    heights = [c.position[2] for s in generated for c in s.contacts.values() if c.kind == "foot"]
    assert np.ptp(heights) > 0.05
    sizes = {len(st.contacts) for s in generated for st in s.stances}
    assert sizes == {2, 3, 4}
    walls = [c for s in generated for c in s.contacts.values() if abs(c.normal[2]) < 0.5]
    assert walls, "some hands push on walls"


def test_splits_are_disjoint_and_reproducible():
    train = scenarios.training_seeds(50, seed=0)
    held = scenarios.held_out_seeds(50, seed=0)
    assert not set(train) & set(held)
    assert max(train) < scenarios.HELD_OUT_SEED_START <= min(held)
    a = scenarios.held_out(2, seed=3)
    b = scenarios.held_out(2, seed=3)
    assert [x.name for x in a] == [y.name for y in b]
    assert scenarios.scenario_to_dict(a[0]) == scenarios.scenario_to_dict(b[0])
    assert [s.seed for s in scenarios.training(2, seed=5)] == [5, 6]


@pytest.mark.parametrize(
    "kwargs",
    [
        {"seed": -1},
        {"seed": 1.5},
        {"seed": 0, "max_waypoints": 2},
        {"seed": 0, "n_steps": 0},
        {"seed": 0, "max_tilt_deg": 45.0},
    ],
)
def test_generator_bad_arguments(kwargs):
    with pytest.raises(ValueError):
        scenarios.generate(**kwargs)


def test_training_seeds_stay_below_held_out():
    with pytest.raises(ValueError, match="seed"):
        scenarios.training_seeds(10, seed=scenarios.HELD_OUT_SEED_START - 5)


def test_plot_scenario_smoke(tmp_path):
    import matplotlib.pyplot as plt

    from dcm_gym.scenarios.plot import plot_cost_history, plot_scenario

    s = scenarios.load("toro_hemisphere")
    V = np.array([c.position for c in s.contacts.values()])[[0, 0, 1, 1, 2, 3, 3]] + [0, 0, 0.9]
    fig, ax = plot_scenario(s, {"V": V}, hull_points=[V[:3], V[3:]])
    fig.savefig(tmp_path / "s.png")
    plt.close(fig)
    fig, _ = plot_cost_history({"nm": np.array([0.5, 0.4, 0.4])}, paper=(0.5, 0.42))
    fig.savefig(tmp_path / "h.png")
    plt.close(fig)
    assert (tmp_path / "s.png").stat().st_size > 1000
    wall = scenarios.load("wall_support")
    fig, _ = plot_scenario(wall)
    plt.close(fig)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(-1, 1, allow_nan=False), min_size=3, max_size=3).filter(
        lambda v: np.linalg.norm(v) > 1e-3
    ),
    st.floats(-np.pi, np.pi, allow_nan=False),
)
def test_contact_frame_is_a_rotation_with_z_along_the_normal(normal, yaw):
    R = scenarios.contact_frame(normal, yaw)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(R[:, 2], np.asarray(normal) / np.linalg.norm(normal), atol=1e-12)
    heading = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    tangent = heading - R[:, 2] * (heading @ R[:, 2])
    if np.linalg.norm(tangent) > 1e-3:  # x follows the heading projected onto the plane
        np.testing.assert_allclose(R[:, 0], tangent / np.linalg.norm(tangent), atol=1e-9)


def test_contact_frame_rejects_zero_normal():
    with pytest.raises(ScenarioError, match="normal"):
        scenarios.contact_frame([0, 0, 0])
