"""The smoothed count of dcm_gym.planning.smoothed_cost against finite differences and the LP.

Truths: central differences of G(V) for its gradient; the corner-force LP of
tests/_references_lp for the count of failing points (g_hat must lie in the LP's interval of
g(V), the undecided points counted either way).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dcm_gym import planning, scenarios
from dcm_gym.errors import InvalidArgumentError
from dcm_gym.planning.descent import margin_descent
from dcm_gym.planning.smoothed_cost import SmoothedCost, smoothed_cost
from tests._references_lp import cost_bounds

TORO_SCHEDULE = [0, 0, 1, 1, 2, 3, 3]  # toro_hemisphere.yaml's waypoint_stances, written out


@pytest.fixture(scope="module")
def toro():
    scenario = scenarios.load("toro_hemisphere")
    return scenario, planning.cost_model(scenario)


@settings(max_examples=5, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), temperature=st.sampled_from([0.003, 0.02, 0.05]))
def test_gradient_matches_central_differences(toro, seed, temperature):
    scenario, model = toro
    rng = np.random.default_rng(seed)
    V = planning.initial_waypoints(scenario) + rng.normal(0.0, 0.03, (7, 3))
    smoothed = SmoothedCost(model, max_points=60)
    value, gradient, _ = smoothed(V, temperature=temperature)
    step = 1e-7
    for j in range(7):
        for d in range(3):
            E = np.zeros_like(V)
            E[j, d] = step
            plus = smoothed(V + E, temperature=temperature)[0]
            minus = smoothed(V - E, temperature=temperature)[0]
            central = (plus - minus) / (2 * step)
            # a kink (active row or sign change) between the two points spoils the difference
            assert gradient[j, d] == pytest.approx(central, rel=1e-4, abs=1e-3 / temperature)


@pytest.mark.parametrize("noise", [0.0, 0.03, 0.08])
def test_failing_share_lies_in_the_lp_interval(toro, noise):
    scenario, model = toro
    rng = np.random.default_rng(11)
    V = planning.initial_waypoints(scenario) + rng.normal(0.0, noise, (7, 3))
    _, _, g_hat = smoothed_cost(model, V)
    g_low, g_high, *_ = cost_bounds(scenario, V, TORO_SCHEDULE)
    assert g_low - 1e-9 <= g_hat <= g_high + 1e-9
    assert g_hat == pytest.approx(model.cost(V), abs=1e-12)  # the batch decision, point by point


def test_low_temperature_tends_to_the_count(toro):
    scenario, model = toro
    V = planning.initial_waypoints(scenario)
    g = model.cost(V)
    values = [smoothed_cost(model, V, temperature=t, hinge=0.0)[0] for t in (0.05, 0.005, 1e-5)]
    assert abs(values[-1] - g) < abs(values[0] - g)
    assert values[-1] == pytest.approx(g, abs=0.02)


def test_margin_descent_second_phase_lowers_g_on_an_uncertified_scene():
    """A hard-suite scene where no V in the box is certified: the smoothed phase lowers g."""
    scene = scenarios.suite("hard")[2]  # stairs_down-1001000
    rest = planning.initial_waypoints(scene)
    budget = {"max_iterations": 6, "smooth_points": 80, "temperatures": (0.02, 0.004)}
    margins_only = margin_descent(scene, smooth_iterations=0, **budget)
    both = margin_descent(scene, smooth_iterations=5, **budget)
    assert np.max(both.margins) > 0.0 and both.cost > 0.0  # not certified
    assert both.cost < margins_only.cost <= planning.cost(rest, scene) + 1e-12
    assert np.all(np.abs(both.V - rest) <= 0.3 + 1e-12)
    # the reported g is g at the returned V (43k hull points: too many for the LP here; the
    # LP brackets the smoothed count's failing share on toro above)
    assert both.cost == pytest.approx(planning.cost(both.V, scene), abs=1e-12)


def test_smoothed_inputs_are_checked(toro):
    scenario, _ = toro
    for kwargs, name in [
        ({"smooth_iterations": -1}, "smooth_iterations"),
        ({"temperatures": (0.01, 0.0)}, "temperatures"),
        ({"smooth_points": 0}, "smooth_points"),
    ]:
        with pytest.raises(InvalidArgumentError, match=name):
            margin_descent(scenario, **kwargs)


def test_stances_whose_cone_is_the_whole_space():
    """Opposing wall hands: some stances' polytopes have no rows; only reach limits remain."""
    scene = scenarios.family_scene("two_hands", 4)  # a training seed
    model = planning.cost_model(scene)
    assert any(g.fused is not None and g.fused.b.size == 0 for g in model.stance_groups)
    rng = np.random.default_rng(2)
    V = planning.initial_waypoints(scene) + rng.normal(0.0, 0.02, (scene.n_waypoints, 3))
    value, gradient, g_hat = smoothed_cost(model, V)
    assert np.isfinite(value) and np.all(np.isfinite(gradient))
    assert g_hat == pytest.approx(model.cost(V), abs=1e-12)  # the batch decision, point by point
