"""Batched certificate margins: each row of a batch is the margin of that waypoint set alone.

The single-set path (``waypoint_margins``, a batch of one) is checked against the LP and
brute-force references in tests/test_certificate.py; here the batch axis: stacking sets must
not mix them (an index or broadcast slip across the batch would).
"""

from __future__ import annotations

import numpy as np
import pytest

from dcm_gym import scenarios
from dcm_gym.errors import InvalidArgumentError, ShapeError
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


@pytest.mark.parametrize("name", ["flat_walk", "wall_support"])
def test_stance_margins_are_the_full_margins_of_those_waypoints(name):
    """Some stance groups alone: the values of the full computation, for any subset."""
    scene = prepare(scenarios.load(name))
    certificate = certificate_for(scene.cost_model)
    n = scene.rest.shape[0]
    seed = 5
    rng = np.random.default_rng(seed)
    Vs = scene.rest[None] + rng.uniform(-0.1, 0.1, size=(3, *scene.rest.shape))
    full = certificate.waypoint_margins_many(Vs)
    # the groups, from the model's public layout (not the certificate's own map)
    groups = [np.asarray(group.waypoints) for group in scene.cost_model.stance_groups]
    assert sorted(np.concatenate(groups).tolist()) == list(range(n))
    for trial in range(6):
        chosen = rng.choice(n, size=int(rng.integers(1, n + 1)), replace=False)
        np.testing.assert_array_equal(
            certificate.stance_margins_many(Vs, chosen), full[:, chosen], err_msg=f"{trial}"
        )
        closure = certificate.stance_closure(chosen)
        expected = sorted(w for g in groups if np.isin(g, chosen).any() for w in g.tolist())
        assert closure.tolist() == expected


def test_stance_margins_name_bad_input():
    scene = prepare(scenarios.load("toro_hemisphere"))
    certificate = certificate_for(scene.cost_model)
    Vs = scene.rest[None]
    for bad in ([], [7], [-1], [0.5], [[0, 1]]):
        with pytest.raises(InvalidArgumentError, match="waypoints"):
            certificate.stance_margins_many(Vs, bad)
    with pytest.raises(ShapeError, match="Vs"):
        certificate.stance_margins_many(scene.rest, [0])
