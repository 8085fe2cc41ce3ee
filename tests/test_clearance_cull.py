"""TorsoClearance.clear skips far (torso part, solid) pairs: the same answers as the full gap.

The reference is ``signed_clearance(com) >= margin``, which evaluates every pair. Worlds of
rotated boxes and spheres, CoM clouds that straddle them (some points clear, some not), and
margins from 0 to 10 cm.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from dcm_gym.sim.clearance import TorsoClearance
from dcm_gym.sim.spec import HumanoidSpec
from dcm_gym.sim.world import Solid

SPEC = HumanoidSpec.from_robot(76.0, 0.9)


def _world(rng, count: int) -> list[Solid]:
    solids = []
    for k in range(count):
        centre = rng.uniform([-1.0, -1.0, 0.0], [1.0, 1.0, 2.0])
        if rng.random() < 0.3:
            solids.append(
                Solid(f"s{k}", "sphere", centre, None, rng.uniform(0.05, 0.5), np.eye(3), 1.0)
            )
        else:
            rot = Rotation.random(random_state=int(rng.integers(2**31))).as_matrix()
            if rng.random() < 0.5:
                rot = np.eye(3)  # scenario boxes are axis-aligned
            half = rng.uniform(0.02, 0.6, 3)
            solids.append(Solid(f"b{k}", "box", centre, half, 0.0, rot, 1.0))
    return solids


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    count=st.integers(1, 6),
    spread=st.sampled_from([0.02, 0.2, 1.0]),
    margin=st.sampled_from([0.0, 0.01, 0.05, 0.1]),
)
def test_clear_is_the_full_gap_test(seed, count, spread, margin):
    rng = np.random.default_rng(seed)
    clearance = TorsoClearance(SPEC, _world(rng, count), margin)
    centre = rng.uniform([-1.5, -1.5, 0.3], [1.5, 1.5, 1.5])
    com = centre + rng.normal(0.0, spread, (int(rng.integers(1, 200)), 3))
    truth = clearance.signed_clearance(com) >= margin
    np.testing.assert_array_equal(clearance.clear(com), truth)


def test_far_and_near_solids_both_decide():
    """One solid far from every point (skipped) and one through the cloud (checked)."""
    far = Solid(
        "far", "box", np.array([10.0, 0.0, 0.5]), np.array([0.5, 0.5, 0.5]), 0.0, np.eye(3), 1.0
    )
    near = Solid(
        "near", "box", np.array([0.0, 0.0, 1.0]), np.array([0.1, 0.1, 0.1]), 0.0, np.eye(3), 1.0
    )
    clearance = TorsoClearance(SPEC, [far, near], 0.02)
    com = np.column_stack([np.linspace(-1.5, 1.5, 301), np.zeros(301), np.full(301, 0.9)])
    got = clearance.clear(com)
    assert 0 < got.sum() < got.size
    np.testing.assert_array_equal(got, clearance.signed_clearance(com) >= 0.02)


def test_a_ceiling_that_only_the_head_meets():
    """The head sphere under a slab: the torso box stays clear, the head decides."""
    slab = Solid(
        "slab", "box", np.array([0.0, 0.0, 1.45]), np.array([1.0, 1.0, 0.1]), 0.0, np.eye(3), 1.0
    )
    clearance = TorsoClearance(SPEC, [slab], 0.02)
    com = np.column_stack([np.zeros(201), np.zeros(201), np.linspace(0.75, 0.91, 201)])
    got = clearance.clear(com)
    assert 0 < got.sum() < got.size
    np.testing.assert_array_equal(got, clearance.signed_clearance(com) >= 0.02)


def test_no_points_give_empty_answers():
    clearance = TorsoClearance(SPEC, _world(np.random.default_rng(0), 3), 0.02)
    assert clearance.clear(np.zeros((0, 3))).shape == (0,)
    assert clearance.signed_clearance(np.zeros((0, 3))).shape == (0,)
