"""The shipped policy's nearest certified step (``TrainedPolicy.place(nearest=True)``).

The returned waypoints must lie on the segment from the rest VRPs to the policy's proposal,
have g = 0 by the independent corner-force LP of ``tests/_references_lp.py``, and the step
just below the returned one (the bisection's last rejected point) must not: every hull point
of it exactly feasible would mean the search stopped short of the nearest step.
"""

from __future__ import annotations

import numpy as np
import pytest

from dcm_gym import planning, scenarios
from tests._references_lp import cost_bounds, point_verdicts

pytest.importorskip("stable_baselines3")

TORO_SCHEDULE = [0, 0, 1, 1, 2, 3, 3]  # toro_hemisphere.yaml's waypoint_stances, written out


@pytest.fixture(scope="module")
def policy():
    from dcm_gym.training import load_shipped_policy

    return load_shipped_policy()


def test_nearest_step_is_the_closest_zero_cost_point_of_the_segment(policy):
    from dcm_gym.training.policy import NEAREST_HALVINGS

    toro = scenarios.load("toro_hemisphere")
    env = policy.make_env(toro)
    raw = policy.place(toro, env=env, nearest=False)
    near = policy.place(toro, env=env)
    rest = planning.initial_waypoints(toro)
    assert raw.certified and near.certified and raw.step == 1.0
    np.testing.assert_array_equal(raw.V, raw.final_V)
    np.testing.assert_array_equal(near.final_V, raw.V)  # the same proposal
    assert 0.0 < near.step < 1.0  # toro's rest VRPs have g > 0, the proposal moves them
    np.testing.assert_allclose(near.V, rest + near.step * (raw.V - rest), atol=1e-12)
    # g = 0 at the returned step, by the LP (the undecided points counted infeasible)
    g_low, g_high, *_ = cost_bounds(toro, near.V, TORO_SCHEDULE)
    assert g_high == 0.0
    # ... and not one resolution step below: there some hull point is not clearly feasible by
    # the LP (out of reach, or outside the band in which any checker must accept the wrench)
    below = rest + (near.step - 2.0**-NEAREST_HALVINGS) * (raw.V - rest)
    verdicts = point_verdicts(toro, below, TORO_SCHEDULE)
    refused = sum(int((~feasible).sum()) for feasible, _, _ in verdicts)
    assert refused > 0, "the step below the returned one is clearly feasible: not the nearest"
    assert cost_bounds(toro, below, TORO_SCHEDULE)[1] > 0.0
    # the step moves the waypoints less than the proposal, by the step's fraction
    moved = np.linalg.norm(near.V - rest, axis=1)
    np.testing.assert_allclose(moved, near.step * np.linalg.norm(raw.V - rest, axis=1))


def test_nearest_returns_the_rest_vrps_when_they_already_have_zero_cost(policy):
    # a training scene whose rest VRPs are feasible (by the LP below): the nearest step is 0,
    # whether the proposal is certified (the search stops at s = 0) or not (rejected for V_ini)
    scene = scenarios.generate(17)
    schedule = [int(k) for k in scene.waypoint_stances]  # input data, not the code tested
    rest = planning.initial_waypoints(scene)
    assert cost_bounds(scene, rest, schedule)[1] == 0.0  # every hull point clearly feasible
    env = policy.make_env(scene)
    placed = policy.place(scene, env=env)
    assert placed.step == 0.0
    np.testing.assert_array_equal(placed.V, rest)
    assert placed.cost == 0.0 and placed.initial_cost == 0.0


def test_policy_places_a_prepared_scene_as_one_env_step_would(policy):
    """No env reset in the placement: the proposal is the env's step from the reset state."""
    from dcm_gym.planning.scene import prepare

    for scene in [scenarios.load("toro_hemisphere"), scenarios.generate(5), scenarios.generate(9)]:
        env = policy.make_env(scene)
        observation, info = env.reset(options={"scenario": scene})
        expected = env.unwrapped.waypoints_after(policy.act(observation))
        placed = policy.propose(prepare(scene), check=False)
        np.testing.assert_array_equal(placed.final_V, expected)
        assert placed.initial_cost == info["g"]
        assert placed.final_cost == pytest.approx(planning.cost(expected, scene), abs=1e-12)
