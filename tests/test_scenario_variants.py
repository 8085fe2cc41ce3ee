"""Random scenario variants: same structure, contacts moved and tilted within the bounds."""

import numpy as np
import pytest

from dcm_gym import scenarios
from dcm_gym.errors import InvalidArgumentError, OutOfRangeError
from dcm_gym.scenarios.variants import variant, variants


def test_variants_move_contacts_within_bounds_and_keep_the_structure():
    base = scenarios.load("toro_hemisphere")
    batch = variants("toro_hemisphere", 3, seed=5, position_jitter=0.02, max_tilt=0.1)
    assert [v.name for v in batch] == [f"toro_hemisphere~{k}" for k in (5, 6, 7)]
    for v in batch:
        assert v.stance_names == base.stance_names
        np.testing.assert_array_equal(v.waypoint_stances, base.waypoint_stances)
        moved = []
        for name, contact in base.contacts.items():
            other = v.contacts[name]
            offset = np.asarray(other.position) - np.asarray(contact.position)
            assert np.all(np.abs(offset) <= 0.02 + 1e-12)
            moved.append(np.abs(offset).max())
            R = np.asarray(other.rotation)
            np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
            cos_tilt = float(np.asarray(contact.rotation)[:, 2] @ R[:, 2])
            assert np.arccos(np.clip(cos_tilt, -1.0, 1.0)) <= 0.1 + 1e-9
            assert other.kind == contact.kind and other.friction == contact.friction
        assert max(moved) > 0.0
    again = variant(base, 6, position_jitter=0.02, max_tilt=0.1)
    for name in base.contacts:
        np.testing.assert_array_equal(
            again.contacts[name].position, batch[1].contacts[name].position
        )
    assert not np.array_equal(batch[0].contacts["c1"].position, batch[1].contacts["c1"].position)


def test_zero_jitter_and_tilt_reproduce_the_scenario():
    base = scenarios.load("wall_support")
    same = variant(base, 0, position_jitter=0.0, max_tilt=0.0)
    for name, contact in base.contacts.items():
        np.testing.assert_allclose(same.contacts[name].position, contact.position, atol=1e-15)
        np.testing.assert_allclose(same.contacts[name].rotation, contact.rotation, atol=1e-15)


def test_variant_arguments_are_checked():
    with pytest.raises(InvalidArgumentError, match="seed"):
        variant("toro_hemisphere", -1)
    with pytest.raises(OutOfRangeError, match="position_jitter"):
        variant("toro_hemisphere", 0, position_jitter=-0.1)
    with pytest.raises(OutOfRangeError, match="max_tilt"):
        variant("toro_hemisphere", 0, max_tilt=1.0)
    with pytest.raises(OutOfRangeError, match="count"):
        variants("toro_hemisphere", 0)
