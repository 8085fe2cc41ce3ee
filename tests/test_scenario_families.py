"""Scene families: each family's geometry, read back from the built scenario's contacts."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dcm_gym.errors import DcmGymError
from dcm_gym.scenarios import families
from dcm_gym.scenarios.families import FAMILIES, family_scene
from dcm_gym.scenarios.generator import HELD_OUT_SEED_START

#: Training seeds only: the report split's scenes (seeds >= REPORT_SEED_START) stay unseen by
#: the tests, and held-out ones are not drawn at random either
SEEDS = st.integers(min_value=0, max_value=HELD_OUT_SEED_START - 1)


def _contacts(scene):
    seen = {}
    for stance in scene.stances:
        for contact in stance:
            seen.setdefault(contact.key, contact)
    return list(seen.values())


def _feet(scene):
    return [c for c in _contacts(scene) if c.kind == "foot"]


def _tilt_deg(contact):
    return math.degrees(math.acos(np.clip(np.asarray(contact.normal)[2], -1.0, 1.0)))


@settings(max_examples=15, deadline=None)
@given(family=st.sampled_from(FAMILIES), seed=SEEDS)
def test_every_family_builds_a_valid_bounded_scene(family, seed):
    scene = family_scene(family, seed)
    assert scene.name == f"{family}-{seed}"
    assert 5 <= scene.n_waypoints <= 12
    # the generator's map: two waypoints per contact-adding stance and at both ends
    counts = np.bincount(scene.waypoint_stances, minlength=len(scene.stances))
    assert counts[0] == 2 and counts[-1] == 2
    sizes = [len(s) for s in scene.stances]
    for k in range(1, len(sizes) - 1):
        assert counts[k] == (2 if sizes[k] > sizes[k - 1] else 1)
    # consecutive stances differ by one added or removed contact set, never both
    for a, b in zip(scene.stances, scene.stances[1:], strict=False):
        ka, kb = {c.key for c in a}, {c.key for c in b}
        assert (ka <= kb) != (kb <= ka)


@settings(max_examples=10, deadline=None)
@given(family=st.sampled_from(FAMILIES), seed=SEEDS)
def test_family_scenes_are_pure_functions_of_family_and_seed(family, seed):
    a, b = family_scene(family, seed), family_scene(family, seed)
    for ca, cb in zip(_contacts(a), _contacts(b), strict=True):
        np.testing.assert_array_equal(ca.position, cb.position)
        np.testing.assert_array_equal(ca.rotation, cb.rotation)
    np.testing.assert_array_equal(a.waypoint_stances, b.waypoint_stances)


@settings(max_examples=15, deadline=None)
@given(seed=SEEDS)
def test_turning_walk_turns_15_to_40_deg_per_step_on_flat_ground(seed):
    scene = family_scene("turning_walk", seed)
    feet = _feet(scene)[2:]  # the placed feet, in order
    yaws = [math.atan2(c.rotation[1, 0], c.rotation[0, 0]) for c in feet]
    turns = np.diff([0.0, *yaws])
    assert np.all(np.abs(turns) >= math.radians(15) - 1e-9)
    assert np.all(np.abs(turns) <= math.radians(40) + 1e-9)
    assert np.all(np.sign(turns) == np.sign(turns[0]))  # one direction
    assert all(_tilt_deg(c) < 1e-6 and abs(c.position[2]) < 1e-12 for c in _feet(scene))
    assert not any(c.kind == "hand" for c in _contacts(scene))


@settings(max_examples=15, deadline=None)
@given(seed=SEEDS, down=st.booleans())
def test_stairs_rise_monotonically_and_each_foot_stands_on_a_tread(seed, down):
    scene = family_scene("stairs_down" if down else "stairs_up", seed)
    heights = [c.position[2] for c in _feet(scene)]
    steps = np.diff(heights[1:])  # from the second start foot on, placement order
    assert np.all(steps <= 1e-12) if down else np.all(steps >= -1e-12)
    levels = np.unique(np.round(heights, 9))
    rises = np.diff(levels)
    assert len(levels) >= 3 and np.ptp(rises) < 1e-8 and 0.12 <= rises[0] <= 0.2
    assert min(heights) >= -1e-12
    for foot in _feet(scene):
        if foot.position[2] < 1e-9:
            continue
        # a box obstacle whose top face holds the foot centre
        tops = [
            o
            for o in scene.obstacles
            if abs(o["center"][2] + o["half_extents"][2] - foot.position[2]) < 1e-9
            and abs(foot.position[0] - o["center"][0]) <= o["half_extents"][0]
        ]
        assert tops, f"no tread under {foot.key}"


@settings(max_examples=15, deadline=None)
@given(seed=SEEDS)
def test_ramp_feet_lie_on_one_tilted_plane_with_its_normal(seed):
    scene = family_scene("ramp", seed)
    on_ramp = [c for c in _feet(scene) if _tilt_deg(c) > 1e-6]
    assert len(on_ramp) >= 2
    tilts = {round(_tilt_deg(c), 9) for c in on_ramp}
    assert len(tilts) == 1 and 10.0 <= tilts.pop() <= 20.0
    n = np.asarray(on_ramp[0].normal)
    # every ramp foot centre satisfies n . p = n . p0 (one plane), and the plane meets z = 0
    # at the ramp's start line x = 0.3
    offsets = [float(n @ np.asarray(c.position)) for c in on_ramp]
    np.testing.assert_allclose(offsets, offsets[0], atol=1e-12)
    np.testing.assert_allclose(n @ np.array([0.3, 0.0, 0.0]), offsets[0], atol=1e-12)
    assert all(0.5 <= c.friction <= 0.8 for c in _feet(scene))


@pytest.mark.parametrize("family,normal_axis", [("table_hand", 2), ("wall_hand", 1)])
@pytest.mark.parametrize("seed", range(6))
def test_hand_families_use_their_support_type(family, normal_axis, seed):
    scene = family_scene(family, seed)
    hands = [c for c in _contacts(scene) if c.kind == "hand"]
    assert len(hands) == 1
    assert abs(np.asarray(hands[0].normal)[normal_axis]) > 0.99
    # the hand is held while a foot swings: some stance has one foot and the hand
    assert any(sorted(c.kind for c in s) == ["foot", "hand"] for s in scene.stances)


@pytest.mark.parametrize("seed", range(6))
def test_two_hands_holds_both_hands_while_stepping_up(seed):
    scene = family_scene("two_hands", seed)
    hands = [c for c in _contacts(scene) if c.kind == "hand"]
    assert len(hands) == 2
    assert {np.sign(h.position[1]) for h in hands} == {-1.0, 1.0}  # one each side
    single = [s for s in scene.stances if sum(c.kind == "foot" for c in s) == 1]
    assert single and all(sum(c.kind == "hand" for c in s) == 2 for s in single)
    rise = max(c.position[2] for c in _feet(scene))
    assert 0.15 <= rise <= 0.35


@settings(max_examples=15, deadline=None)
@given(seed=SEEDS)
def test_stepping_stones_are_small_and_spread(seed):
    scene = family_scene("stepping_stones", seed)
    feet = _feet(scene)
    for foot in feet:
        np.testing.assert_allclose(foot.half_extents, families._STONE_HALF_EXTENTS)
        assert 0.1 - 1e-12 <= foot.position[2] <= 0.3 + 1e-12
    gaps = np.diff([c.position[0] for c in feet[1:]])
    assert np.all(gaps >= 0.4 - 1e-12)


def test_unknown_family_and_bad_seed_raise_naming_the_argument():
    with pytest.raises(DcmGymError, match="family"):
        family_scene("moon_walk", 0)
    with pytest.raises(DcmGymError, match="seed"):
        family_scene("ramp", -1)
    with pytest.raises(DcmGymError, match="seed"):
        family_scene("ramp", "3")
