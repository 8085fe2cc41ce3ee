"""Uniform samples of a CoM hull (``points="samples"``), flat hulls included.

A level walk puts every VRP at one height, so its CoM hulls are flat; Qhull's 3-D split of a
flat point set is degenerate (it named its point at infinity and the sampler indexed past the
points: ``CostModel(flat_walk, points="samples")`` raised IndexError). Truth here: membership
by the 2-D hull's halfspaces in the plane, and area (volume) shares counted by rejection
sampling in a bounding box, written in the test.
"""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

from dcm_gym import planning, scenarios
from dcm_gym.planning.costmodel.points import uniform_hull_samples


def _inside_share(points_2d, box_lo, box_hi, test, rng, count=200_000):
    """Share of the polygon's area where ``test(u)`` holds: rejection sampling in its box."""
    hull = ConvexHull(points_2d)
    u = rng.uniform(box_lo, box_hi, (count, 2))
    inside = np.all(u @ hull.equations[:, :2].T + hull.equations[:, 2] <= 1e-12, axis=1)
    return float(np.mean(test(u[inside])))


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), count=st.integers(4, 40))
def test_a_flat_hull_is_sampled_uniformly_in_its_plane(seed, count):
    rng = np.random.default_rng(seed)
    flat = rng.uniform(-0.3, 0.3, (count, 2))
    if ConvexHull(flat).volume < 1e-3:  # a sliver: shares are too noisy to compare
        return
    frame = Rotation.random(random_state=seed).as_matrix()
    origin = rng.uniform(-1.0, 1.0, 3)
    points = origin + flat @ frame[:, :2].T  # a polygon in a tilted plane in 3-D
    samples = uniform_hull_samples(points, 6000, np.random.default_rng(seed + 1))
    local = (samples - origin) @ frame
    assert np.max(np.abs(local[:, 2])) < 1e-9  # in the plane
    hull = ConvexHull(flat)
    assert np.all(local[:, :2] @ hull.equations[:, :2].T + hull.equations[:, 2] <= 1e-9)
    cut = float(np.median(flat[:, 0]))
    truth = _inside_share(flat, flat.min(0), flat.max(0), lambda u: u[:, 0] < cut, rng)
    share = float(np.mean(local[:, 0] < cut))
    assert abs(share - truth) < 0.035, (share, truth)  # 6000 samples: sigma <= 0.0065


def test_a_solid_hull_is_sampled_uniformly():
    rng = np.random.default_rng(3)
    corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 2) for z in (0, 0.5)], float)
    points = np.vstack([corners, rng.uniform([0, 0, 0], [1, 2, 0.5], (30, 3))])
    samples = uniform_hull_samples(points, 8000, rng)
    assert np.all(samples >= -1e-12) and np.all(samples <= [1, 2, 0.5] + np.array(1e-12))
    for axis, half in ((0, 0.5), (1, 1.0), (2, 0.25)):  # every half box holds half the volume
        assert abs(np.mean(samples[:, axis] < half) - 0.5) < 0.03


def test_sampled_g_runs_on_a_level_walk():
    scene = scenarios.load("flat_walk")
    V = planning.initial_waypoints(scene)
    model = planning.CostModel(scene, points="samples", n_samples=32)
    g = float(model.cost(V))
    assert 0.0 <= g <= model.n
    assert np.isfinite(g)
