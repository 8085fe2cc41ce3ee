"""Batched certificate margins: each row of a batch is the margin of that waypoint set alone.

The single-set path (``waypoint_margins``, a batch of one) is checked against the LP and
brute-force references in tests/test_certificate.py; here the batch axis: stacking sets must
not mix them (an index or broadcast slip across the batch would).
"""

from __future__ import annotations

import numpy as np
import pytest

from dcm_gym import scenarios
from dcm_gym.errors import ShapeError
from dcm_gym.planning.certificate import certificate_for
from dcm_gym.planning.scene import prepare


@pytest.mark.parametrize("name", ["toro_hemisphere", "wall_support"])
def test_batched_margins_equal_one_set_at_a_time(name):
    scene = prepare(scenarios.load(name))
    certificate = certificate_for(scene.cost_model)
    seed = 11
    rng = np.random.default_rng(seed)
    Vs = scene.rest[None] + rng.uniform(-0.12, 0.12, size=(5, *scene.rest.shape))
    batch = certificate.waypoint_margins_many(Vs)
    assert batch.shape == (5, scene.rest.shape[0])
    singles = np.array([certificate.waypoint_margins(V) for V in Vs])
    np.testing.assert_array_equal(batch, singles, err_msg=f"seed {seed}")
    # the sets differ, so their margins do: a batch that repeated one row would not
    assert np.unique(batch.round(12), axis=0).shape[0] == 5
    # reversed order gives reversed rows
    np.testing.assert_array_equal(certificate.waypoint_margins_many(Vs[::-1]), batch[::-1])


def test_batched_margins_name_bad_input():
    scene = prepare(scenarios.load("toro_hemisphere"))
    certificate = certificate_for(scene.cost_model)
    with pytest.raises(ShapeError, match="Vs"):
        certificate.waypoint_margins_many(scene.rest)
    with pytest.raises(ShapeError, match="V"):
        certificate.waypoint_margins(scene.rest[:-1])
