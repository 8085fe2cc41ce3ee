"""Growth with n: the point budget, the Algorithm-1 point count, and ``points="vertices"``.

Truths used here:

- the point count against the vertices the enumeration produces (``bounded_simplex_vertices``)
  and, for small N, against a brute force over every candidate of the paper's enumeration;
- the budget error against the count, the clock and ``tracemalloc`` (nothing large allocated);
- the g = 0 decisions of ``points="vertices"`` against Algorithm 1's, waypoint by waypoint,
  on generated and shipped scenes at random V; where they could differ (a lower reach limit
  cutting into a hull between its extreme points) the Algorithm-1 points are checked one by one.
"""

from __future__ import annotations

import time
import tracemalloc

import numpy as np
import pytest

from dcm_gym import planning, scenarios
from dcm_gym.errors import DcmGymError, InvalidArgumentError
from dcm_gym.hulls import bounded_simplex_vertices, com_coefficient_bounds
from dcm_gym.planning.costmodel import (
    DEFAULT_MAX_POINTS,
    CostModel,
    PointBudgetError,
    algorithm1_point_count,
)
from dcm_gym.scenarios import generator

from ._hull_cases import brute_force_vertices, random_bounds


def _brute_force_count(lo, hi):
    """Distinct feasible candidates of the paper's enumeration (every j, every lo/hi pattern)."""
    return len(brute_force_vertices(lo, hi))


@pytest.mark.parametrize("seed", range(30))
def test_point_count_equals_brute_force(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 9))
    lo, hi = random_bounds(rng, n, degenerate=0.3 if seed % 3 == 0 else 0.0)
    assert int(algorithm1_point_count(lo, hi)) == _brute_force_count(lo, hi)


@pytest.mark.parametrize("seed", range(12))
def test_point_count_with_vertices_at_bounds_only(seed):
    # lattice bounds (multiples of 1/4): vertices with every coordinate at a bound, which every
    # free index generates and the enumeration keeps once (the first free index's rule)
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(3, 8))
    lo = rng.integers(0, 2, n) * 0.25
    hi = lo + rng.integers(0, 3, n) * 0.25
    if lo.sum() > 1.0 or hi.sum() < 1.0:
        lo = np.zeros(n)
        hi = np.full(n, 0.5)
    expected = _brute_force_count(lo, hi)
    assert int(algorithm1_point_count(lo, hi)) == expected
    assert bounded_simplex_vertices(lo, hi).shape[0] == expected


@pytest.mark.parametrize("interpolation", [3, 5, 7])
def test_point_count_equals_the_enumeration_of_scene_bounds(interpolation):
    for n in range(2, 14):
        lower, upper = com_coefficient_bounds(n, 0.3, interpolation, 0.1, 10.0)
        counts = algorithm1_point_count(lower, upper)
        expected = [bounded_simplex_vertices(lower[i], upper[i]).shape[0] for i in range(n)]
        np.testing.assert_array_equal(counts, expected)


def test_point_count_rejects_bad_bounds():
    with pytest.raises(InvalidArgumentError, match="lower, upper"):
        algorithm1_point_count(np.zeros(3), np.ones(4))
    with pytest.raises(InvalidArgumentError, match="sum"):
        algorithm1_point_count(np.full(3, 0.5), np.ones(3))


def _scene_with(n_waypoints):
    for seed in range(200):
        scenario = generator.generate(seed, n_steps=8, max_waypoints=n_waypoints)
        if scenario.n_waypoints == n_waypoints:
            return scenario
    raise AssertionError(f"no generated scene with {n_waypoints} waypoints")  # pragma: no cover


def test_n21_scene_raises_before_allocating():
    scenario = _scene_with(21)
    robot = scenario.robot
    # the coefficient bounds are an input of the count (cached per n, b, interpolation); their
    # one-off cost belongs to hulls/bounds.py, not to the budget check timed here
    com_coefficient_bounds(21, robot.b, scenario.interpolation, scenario.t_min, scenario.t_max)
    tracemalloc.start()
    start = time.perf_counter()
    with pytest.raises(PointBudgetError) as info:
        CostModel(scenario)
    seconds = time.perf_counter() - start
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert seconds < 1.0
    assert peak < 20e6  # bytes: no vertex, point or product was formed
    message = str(info.value)
    lower, upper = com_coefficient_bounds(
        21, robot.b, scenario.interpolation, scenario.t_min, scenario.t_max
    )
    count = int(algorithm1_point_count(lower, upper).sum())
    assert count > 30 * DEFAULT_MAX_POINTS
    for part in (f"{count:,}", f"{DEFAULT_MAX_POINTS:,}", "max_points", 'points="vertices"'):
        assert part in message
    assert isinstance(info.value, DcmGymError)
    V = planning.initial_waypoints(scenario)
    with pytest.raises(PointBudgetError, match="max_points"):
        planning.cost(V, scenario)
    # the extreme points have no budget: the same scene evaluates
    breakdown = CostModel(scenario, points="vertices").evaluate(V)
    assert 0.0 <= breakdown.cost <= scenario.n_waypoints
    assert breakdown.n_points.max() < 1000


def test_budget_is_a_threshold_on_the_count():
    toro = scenarios.load("toro_hemisphere")
    total = int(planning.cost_model(toro).evaluate(planning.initial_waypoints(toro)).n_points.sum())
    assert total == 1937
    with pytest.raises(PointBudgetError, match="1,937"):
        CostModel(toro, max_points=total - 1)
    with pytest.raises(PointBudgetError):
        CostModel(toro, points="samples", max_points=total - 1)
    CostModel(toro, max_points=total)
    CostModel(toro, max_points=None)
    CostModel(toro, points="vertices", max_points=1)
    for bad in (0, -5, "many", True):
        with pytest.raises(InvalidArgumentError, match="max_points"):
            CostModel(toro, max_points=bad)


def _lower_reach_cuts_in(model, V, i):
    """Whether some Algorithm-1 point of waypoint i is closer to a contact than its lower limit."""
    P = model.stacked_points(V)
    q = bounded_simplex_vertices(model.lower[i], model.upper[i]) @ P
    stance = model.scenario.stances[int(model.waypoint_stances[i])]
    for contact in stance.contacts:
        low = model.robot.reach[contact.kind][0]
        if np.any(np.linalg.norm(q - contact.position, axis=1) < low):
            return True
    return False


@pytest.mark.parametrize(
    "name",
    ["toro_hemisphere", "flat_walk", "stairs_up"] + [f"random-{s}" for s in range(10)],
)
def test_vertices_zero_decisions_agree_with_algorithm1(name):
    if name.startswith("random-"):
        scenario = generator.generate(int(name.split("-")[1]))
    else:
        scenario = scenarios.load(name)
    algorithm1 = CostModel(scenario)
    vertices = CostModel(scenario, points="vertices")
    V0 = planning.initial_waypoints(scenario)
    rng = np.random.default_rng(len(name))
    decisions = set()
    for scale in (0.0, 0.01, 0.02, 0.04, 0.08):
        V = V0 + rng.normal(0.0, scale, V0.shape)
        zero_a = algorithm1.evaluate(V).feasible_fractions == 1.0
        zero_v = vertices.evaluate(V).feasible_fractions == 1.0
        # every extreme point is an Algorithm-1 point: all of Q_i feasible => all of K_i
        assert not np.any(zero_a & ~zero_v), (scale, zero_a, zero_v)
        # convexity of the rows and upper limits: all of K_i feasible => all of Q_i, unless a
        # lower reach limit cuts into the hull
        for i in np.flatnonzero(zero_v & ~zero_a):
            assert _lower_reach_cuts_in(algorithm1, V, i), (scale, i)
        decisions.update(zip(zero_a.tolist(), zero_v.tolist(), strict=True))
    assert {(True, True), (False, False)} <= decisions
