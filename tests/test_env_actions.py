"""Action clipping and the reward of dcm_gym/VrpPlacement-v0, against plain recomputations.

- Out-of-range actions must act exactly as the clipped action: the next V is rebuilt here from
  the documented rule ``clip(V + clip(a, -1, 1) * max_step, r - h, r + h)`` (``r`` the rest VRPs
  of ``dcm_gym.planning``, ``max_step`` and ``h = region_half_extents`` the env's documented
  attributes), and the observation and reward must equal those of the clipped action.
- The reward is ``-g(V)``: g is recounted by the piqp backend (one QP (34) per point) and by the
  corner-force LP of tests/_references_lp.py, for several V with g = 0 and g > 0.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import dcm_gym  # noqa: F401  (registers the env)
from dcm_gym import planning, scenarios
from dcm_gym.envs import VrpPlacementEnv
from tests._references_lp import cost_bounds
from tests.test_env import TINY

ENV_ID = "dcm_gym/VrpPlacement-v0"
TINY_SCHEDULE = [0, 0, 1]  # TINY's waypoint_stances, written out


@pytest.fixture(scope="module")
def tiny():
    return scenarios.scenario_from_dict(TINY, where="test")


def _expected_next(V, action, rest, max_step, half):
    n = len(V)
    step = np.clip(np.asarray(action, dtype=float).reshape(-1, 3)[:n], -1.0, 1.0) * max_step
    return np.clip(V + step, rest - half, rest + half)


def _pair(scenario, **kwargs):
    a = VrpPlacementEnv(scenario=scenario, **kwargs)
    b = VrpPlacementEnv(scenario=scenario, **kwargs)
    a.reset(seed=0)
    b.reset(seed=0)
    return a, b


@pytest.mark.parametrize("value", [5.0, -7.0, 1e6, -1e30])
@pytest.mark.parametrize("name", ["tiny", "toro_hemisphere"])
def test_out_of_range_actions_act_as_the_clipped_action(tiny, name, value):
    scenario = tiny if name == "tiny" else scenarios.load(name)
    env, reference = _pair(scenario, max_step=0.02)
    rest = planning.initial_waypoints(scenario)
    n = len(rest)
    rng = np.random.default_rng(int(abs(value)) % 1000)
    V = rest.copy()
    for _ in range(3):
        raw = rng.uniform(-1.0, 1.0, env.action_space.shape)
        raw[rng.random(raw.shape) < 0.5] = value  # half of the entries out of range
        raw[: 3 * n : 4] = value  # at least every fourth active entry
        clipped = np.clip(raw, -1.0, 1.0)
        obs, reward, terminated, truncated, info = env.step(raw.astype(np.float64))
        obs_ref, reward_ref, terminated_ref, _, info_ref = reference.step(clipped)
        V = _expected_next(V, raw, rest, env.max_step, env.region_half_extents)
        np.testing.assert_allclose(info["V"], V, rtol=0.0, atol=1e-12)
        np.testing.assert_array_equal(info["V"], info_ref["V"])
        np.testing.assert_array_equal(obs, obs_ref)
        assert reward == reward_ref and terminated == terminated_ref and truncated is False
        assert obs in env.observation_space
        if terminated:
            break


def test_large_actions_saturate_at_one_step_per_axis(tiny):
    env = gym.make(ENV_ID, scenario=tiny, max_step=(0.01, 0.02, 0.03))
    env.reset(seed=0)
    base = env.unwrapped
    rest = planning.initial_waypoints(tiny)
    action = np.full(base.action_space.shape, 1e6)
    action[1::3] = -1e6
    *_, info = env.step(action)
    np.testing.assert_allclose(info["V"], rest + [0.01, -0.02, 0.03], rtol=0.0, atol=1e-12)
    # padded slots are ignored whatever their value
    action = np.zeros(base.action_space.shape)
    action[3 * len(rest) :] = 1e9
    *_, info_padded = env.step(action)
    np.testing.assert_array_equal(info_padded["V"], info["V"])


def _waypoint_sets(scenario, rng):
    rest = planning.initial_waypoints(scenario)
    sets = [rest, rest + [0.04, 0.0, 0.0]]
    sets += [rest + rng.normal(0.0, 0.08, rest.shape) for _ in range(6)]
    return sets


@pytest.mark.parametrize("name", ["tiny", "small"])
def test_reward_is_minus_g_recounted_independently(tiny, name):
    from tests.test_planning import SMALL, SMALL_SCHEDULE

    if name == "tiny":
        scenario, schedule = tiny, TINY_SCHEDULE
    else:
        scenario, schedule = scenarios.scenario_from_dict(SMALL), SMALL_SCHEDULE
    env = VrpPlacementEnv(scenario=scenario, region_half_extents=0.5)
    env.reset(seed=0)
    piqp = planning.CostModel(scenario, backend="piqp")
    zero = np.zeros(env.action_space.shape)
    signs = set()
    for V in _waypoint_sets(scenario, np.random.default_rng(11)):
        env.reset(options={"V": V})
        _, reward, _, _, info = env.step(zero)
        np.testing.assert_array_equal(info["V"], V)  # inside the region: not clipped
        g_low, g_high, *_ = cost_bounds(scenario, V, schedule)
        assert -g_high - 1e-12 <= reward <= -g_low + 1e-12, (reward, g_low, g_high)
        # piqp decides the points of the tolerance band its own way: a point or two apart
        assert abs(reward + piqp.cost(V)) <= 0.1
        # the sign: -g(V) is 0 exactly when every point is feasible, negative otherwise
        if g_high == 0.0:
            assert reward == 0.0
            signs.add("zero")
        if g_low > 0.0:
            assert reward < 0.0
            signs.add("negative")
    assert signs == {"zero", "negative"}, "both g = 0 and g > 0 must be exercised"


def test_reward_decreases_when_the_waypoints_leave_the_feasible_region(tiny):
    # walking every waypoint sideways off the feet: g grows from 0, the reward falls below 0
    env = VrpPlacementEnv(scenario=tiny, max_step=0.05, terminate_on_success=False)
    env.reset(seed=0)
    action = np.zeros(env.action_space.shape)
    action[0 : 3 * tiny.n_waypoints : 3] = 1.0  # +x for every waypoint
    rewards = []
    for _ in range(6):
        _, reward, _, _, info = env.step(action)
        g_low, g_high, *_ = cost_bounds(tiny, info["V"], TINY_SCHEDULE)
        assert -g_high - 1e-12 <= reward <= -g_low + 1e-12, (reward, g_low, g_high)
        rewards.append(reward)
    assert rewards[0] == 0.0 or rewards[0] > rewards[-1]
    assert rewards[-1] < 0.0
    assert all(b <= a + 1e-12 for a, b in zip(rewards, rewards[1:], strict=False))
