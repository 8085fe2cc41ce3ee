"""The duration planner's proof of infeasibility before any search (dcm_gym.timing.proofs).

Truths: the gap between two spherical shells against a brute-force minimum over sampled
points of one shell (the exact distance of a point to a shell is elementary); a suite stance
the proof calls unreachable against the reach test itself on a dense cloud of CoM positions
around it (none may pass), and every stance of a walkable shipped scene reached by a sampled
CoM (so the proof must stay silent there).
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from dcm_gym import planning, scenarios
from dcm_gym.contacts import WrenchFeasibility
from dcm_gym.errors import InfeasibleError
from dcm_gym.scenarios import suite as load_suite
from dcm_gym.timing import TimingSettings, plan_durations
from dcm_gym.timing.phases import make_problem
from dcm_gym.timing.proofs import shell_gap, unreachable_stances


def _point_to_shell(points, center, reach) -> np.ndarray:
    r = np.linalg.norm(points - center, axis=1)
    return np.maximum(0.0, np.maximum(reach[0] - r, r - reach[1]))


def _shell_points(rng, center, reach, n: int) -> np.ndarray:
    directions = rng.normal(size=(n, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    radii = rng.uniform(reach[0], reach[1], size=(n, 1))
    return center + radii * directions


@pytest.mark.parametrize(
    "center_b, reach_a, reach_b, kind",
    [
        ((2.0, 0.0, 0.0), (0.0, 0.8), (0.3, 0.9), "apart"),
        ((1.2, 0.5, 0.0), (0.0, 0.8), (0.0, 0.9), "overlapping"),
        ((0.1, 0.0, 0.0), (0.5, 1.0), (0.0, 0.2), "b in a's hole"),
        ((0.05, 0.1, 0.0), (0.0, 0.2), (0.6, 1.2), "a in b's hole"),
        ((0.3, 0.0, 0.1), (0.2, 0.4), (0.25, 0.5), "shells crossing"),
    ],
)
def test_shell_gap_against_sampled_points(center_b, reach_a, reach_b, kind):
    rng = np.random.default_rng(11)
    center_a = np.zeros(3)
    center_b = np.asarray(center_b)
    points = _shell_points(rng, center_a, reach_a, 200_000)
    # add the points of a on the line of the centres, where the extremes lie
    axis = center_b / np.linalg.norm(center_b)
    radii = np.linspace(reach_a[0], reach_a[1], 2001)[:, None]
    points = np.vstack((points, radii * axis, -radii * axis))
    sampled = float(_point_to_shell(points, center_b, reach_b).min())
    gap = shell_gap(center_a, reach_a, center_b, reach_b)
    assert gap <= sampled + 1e-12, kind  # a gap larger than a sampled distance is wrong
    assert sampled - gap < 2e-3, kind
    assert (gap > 0.0) == (kind in ("apart", "b in a's hole", "a in b's hole")), kind
    assert shell_gap(center_b, reach_b, center_a, reach_a) == pytest.approx(gap, abs=1e-12)


def test_an_unreachable_suite_stance_is_proven_and_the_search_skipped():
    scene = next(s for s in load_suite("standard") if s.name == "wall_hand-1000000")
    V = planning.initial_waypoints(scene)
    problem = make_problem(V, scene, TimingSettings().bounded(scene))
    found = unreachable_stances(problem)
    assert [u.stance_index for u in found] == [5]
    # the truth: no CoM position in a dense cloud around the stance passes the reach test
    stance = scene.stances[5]
    checker = WrenchFeasibility(scene.robot)
    centre = np.mean([c.position for c in stance.contacts], axis=0)
    rng = np.random.default_rng(2)
    cloud = centre + rng.uniform(-1.5, 1.5, size=(200_000, 3))
    assert not checker.kinematically_feasible_batch(cloud, stance).any()
    # ... while the stances before it are reached in the same cloud (the cloud is not empty)
    assert checker.kinematically_feasible_batch(cloud, scene.stances[4]).any()
    started = time.perf_counter()
    with pytest.raises(InfeasibleError, match=r"stance 5: the reach shells of") as caught:
        plan_durations(V, scene)
    assert time.perf_counter() - started < 1.0
    assert caught.value.report["evaluations"] == 0
    assert caught.value.report["unreachable_stances"][0]["gap"] == pytest.approx(found[0].gap)


@pytest.mark.parametrize("name", ["toro_hemisphere", "flat_walk", "wall_support"])
def test_no_proof_where_every_stance_is_reached(name):
    scene = scenarios.load(name)
    problem = make_problem(planning.initial_waypoints(scene), scene, TimingSettings())
    checker = WrenchFeasibility(scene.robot)
    rng = np.random.default_rng(4)
    for stance in scene.stances:
        centre = np.mean([c.position for c in stance.contacts], axis=0)
        cloud = centre + rng.uniform(-1.2, 1.2, size=(100_000, 3))
        assert checker.kinematically_feasible_batch(cloud, stance).any(), name
    assert unreachable_stances(problem) == []
