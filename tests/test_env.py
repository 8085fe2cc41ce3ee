"""Tests of dcm_gym/VrpPlacement-v0 (Gymnasium and SB3 conventions, spaces, bad input).

Expected values are rebuilt plainly from the scenario (contact geometry, rest VRPs of
``dcm_gym.planning``) and from the documented action scaling, never read back from the env.
"""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

import dcm_gym  # noqa: F401  (registers the env)
from dcm_gym import planning, scenarios
from dcm_gym.envs import VrpPlacementEnv
from dcm_gym.envs.observation import CONTACT_SIZE, GLOBAL_SIZE, WAYPOINT_HEAD
from dcm_gym.errors import InvalidArgumentError, NonFiniteError, ScenarioError, ShapeError

ENV_ID = "dcm_gym/VrpPlacement-v0"

# A small real scenario (two feet, then single support on the left foot): its hulls have few
# points, so 10^4 steps of the real g(V) stay fast.
TINY = {
    "name": "tiny_shift",
    "robot": {"mass": 60.0, "delta_z": 0.85, "reach": {"foot": [0.5, 1.1], "hand": [0.1, 0.8]}},
    "interpolation": 3,
    "contacts": {
        "l": {"kind": "foot", "position": [0.0, 0.1, 0.0], "normal": [0, 0, 1],
              "half_extents": [0.1, 0.05]},
        "r": {"kind": "foot", "position": [0.0, -0.1, 0.0], "normal": [0, 0, 1],
              "half_extents": [0.1, 0.05]},
    },
    "stances": [["l", "r"], ["l"]],
    "waypoint_stances": [0, 0, 1],
}  # fmt: skip


@pytest.fixture(scope="module")
def tiny():
    return scenarios.scenario_from_dict(TINY, where="test")


@pytest.fixture(scope="module")
def toro():
    return scenarios.load("toro_hemisphere")


def _layout_blocks(env, obs):
    blocks = obs[GLOBAL_SIZE:].reshape(env.max_waypoints, WAYPOINT_HEAD + CONTACT_SIZE * 4)
    contacts = blocks[:, WAYPOINT_HEAD:].reshape(env.max_waypoints, 4, CONTACT_SIZE)
    return blocks, contacts


def _unexpected(records):
    return [str(r.message) for r in records]


# ----------------------------------------------------------------------------- checkers
def test_gymnasium_and_sb3_check_env_without_warnings():
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(ENV_ID, scenario="toro_hemisphere", render_mode="rgb_array")
    with warnings.catch_warnings(record=True) as records:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
        sb3_check_env(env.unwrapped, warn=True)
    assert _unexpected(records) == []
    env.close()


def test_generator_source_passes_check_env():
    from gymnasium.utils.env_checker import check_env

    env = gym.make(ENV_ID, scenario="training", n_scenarios=2)
    with warnings.catch_warnings(record=True) as records:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=True)
    assert _unexpected(records) == []


# ----------------------------------------------------------------------------- seeding
def _rollout(seed: int, steps: int = 6, **kwargs):
    env = gym.make(ENV_ID, **kwargs)
    obs, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    trace = [(obs.copy(), None, info["scenario"])]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        trace.append((obs.copy(), reward, info["scenario"]))
        if terminated or truncated:
            break
    env.close()
    return trace


def test_same_seed_gives_identical_rollouts():
    first = _rollout(3, scenario="training", n_scenarios=2)
    second = _rollout(3, scenario="training", n_scenarios=2)
    assert len(first) == len(second)
    for (obs_a, rew_a, name_a), (obs_b, rew_b, name_b) in zip(first, second, strict=True):
        np.testing.assert_array_equal(obs_a, obs_b)
        assert rew_a == rew_b
        assert name_a == name_b


def test_different_seeds_give_different_scenarios():
    env = VrpPlacementEnv(scenario="training", n_scenarios=2)
    names = {env.reset(seed=seed)[1]["scenario"] for seed in range(8)}
    assert len(names) == 2
    assert names <= {f"random-{s}" for s in scenarios.training_seeds(2)}


def test_held_out_split_is_disjoint_from_training():
    env = VrpPlacementEnv(scenario="held_out", n_scenarios=1)
    _, info = env.reset(seed=0)
    assert info["scenario"] == f"random-{scenarios.held_out_seeds(1)[0]}"
    assert scenarios.held_out_seeds(1)[0] not in scenarios.training_seeds(1000)


# ----------------------------------------------------------------------------- dynamics
def test_reset_starts_at_rest_vrps_and_reports_g(toro):
    env = VrpPlacementEnv(scenario="toro_hemisphere")
    obs, info = env.reset(seed=0)
    expected = planning.initial_waypoints(toro)
    np.testing.assert_allclose(info["V"], expected)
    assert info["g"] == pytest.approx(planning.cost(expected, toro))
    assert info["g_start"] == info["g"]
    assert info["g"] == pytest.approx(np.sum(1.0 - info["feasible_fractions"]))
    assert isinstance(info["is_success"], bool)
    assert obs.dtype == np.float32 and obs in env.observation_space


def test_step_moves_waypoints_by_scaled_action_within_region(toro):
    env = VrpPlacementEnv(scenario="toro_hemisphere", max_step=0.02)
    _, info = env.reset(seed=0)
    rest = planning.initial_waypoints(toro)
    n = rest.shape[0]
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    action[: 3 * n] = np.tile([0.5, -1.0, 0.25], n)
    action[3 * n :] = 1.0  # padded slots: ignored
    _, reward, terminated, truncated, info = env.step(action)
    np.testing.assert_allclose(info["V"], rest + np.array([0.01, -0.02, 0.005]), atol=1e-12)
    assert isinstance(reward, float) and reward == -info["g"]
    assert reward == pytest.approx(-planning.cost(info["V"], toro))
    assert type(terminated) is bool and type(truncated) is bool and truncated is False
    # many large steps end on the documented box around each rest VRP
    for _ in range(40):
        _, _, terminated, _, info = env.step(np.ones(env.action_space.shape, np.float32))
        if terminated:
            break
    upper = rest + env.region_half_extents
    assert np.all(info["V"] <= upper + 1e-12)
    if not terminated:
        np.testing.assert_allclose(info["V"], upper)


def test_observation_encodes_geometry_relative_to_waypoints(toro):
    env = VrpPlacementEnv(scenario="toro_hemisphere")
    obs, info = env.reset(seed=0)
    V = info["V"]
    blocks, contacts = _layout_blocks(env, obs)
    n = toro.n_waypoints
    assert obs[0] == pytest.approx(info["g"] / env.max_waypoints, rel=1e-6)
    assert obs[1] == pytest.approx(n / env.max_waypoints)
    np.testing.assert_array_equal(blocks[:n, 0], 1.0)
    np.testing.assert_array_equal(blocks[n:], 0.0)
    np.testing.assert_allclose(blocks[:n, 4], info["feasible_fractions"], atol=1e-6)
    for i, stance_index in enumerate(toro.waypoint_stances):
        stance_contacts = list(toro.stances[int(stance_index)].contacts)
        for j in range(4):
            slot = contacts[i, j]
            if j >= len(stance_contacts):
                np.testing.assert_array_equal(slot, 0.0)
                continue
            contact = stance_contacts[j]
            assert slot[0] == 1.0
            assert slot[1] == (1.0 if contact.kind == "hand" else 0.0)
            assert slot[2] == (0.0 if contact.half_extents is None else 1.0)
            np.testing.assert_allclose(slot[3:6], np.asarray(contact.position) - V[i], atol=1e-6)
            np.testing.assert_allclose(slot[6:9], contact.normal, atol=1e-6)


def test_observations_stay_in_space_over_10k_random_steps(tiny):
    env = gym.make(ENV_ID, scenario=tiny, max_step=0.1, max_episode_steps=50)
    obs, _ = env.reset(seed=1)
    env.action_space.seed(1)
    low, high = env.observation_space.low, env.observation_space.high
    for _ in range(10_000):
        action = env.action_space.sample()
        obs, reward, terminated, truncated, info = env.step(action)
        assert obs.dtype == np.float32
        assert np.all(obs >= low) and np.all(obs <= high)
        assert np.isfinite(reward) and np.all(np.isfinite(obs))
        if terminated or truncated:
            obs, _ = env.reset()
    env.close()


@pytest.mark.slow
def test_observations_stay_in_space_on_generated_scenarios():
    env = gym.make(ENV_ID, scenario="training", n_scenarios=20, max_step=0.1)
    env.reset(seed=2)
    env.action_space.seed(2)
    for _ in range(10_000):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        assert obs in env.observation_space and np.isfinite(reward)
        if terminated or truncated:
            env.reset()


def test_reset_options_force_scenario_and_waypoints(tiny, toro):
    env = VrpPlacementEnv(scenario="toro_hemisphere")
    _, info = env.reset(seed=0, options={"scenario": tiny})
    assert info["scenario"] == "tiny_shift"
    rest = planning.initial_waypoints(tiny)
    V = rest + np.array([0.05, 0.0, -0.05])
    _, info = env.reset(options={"scenario": tiny, "V": V})
    np.testing.assert_allclose(info["V"], V)
    assert info["g"] == pytest.approx(planning.cost(V, tiny))
    _, info = env.reset(options={"scenario": "toro_hemisphere"})
    assert info["scenario"] == toro.name


def test_scenario_list_source_draws_each_member(tiny):
    env = VrpPlacementEnv(scenario=["toro_hemisphere", tiny])
    names = {env.reset(seed=seed)[1]["scenario"] for seed in range(10)}
    assert names == {"toro_hemisphere", "tiny_shift"}


def test_success_terminates_when_threshold_reached():
    env = VrpPlacementEnv(scenario="toro_hemisphere", success_threshold=10.0)
    _, info = env.reset(seed=0)
    assert info["is_success"] is True
    _, _, terminated, _, info = env.step(env.action_space.sample())
    assert terminated is True and info["is_success"] is True
    env = VrpPlacementEnv(
        scenario="toro_hemisphere", success_threshold=10.0, terminate_on_success=False
    )
    env.reset(seed=0)
    assert env.step(env.action_space.sample())[2] is False


# ----------------------------------------------------------------------------- render/close
def test_rgb_array_render_and_close_twice():
    env = gym.make(ENV_ID, scenario="toro_hemisphere", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.shape[0] > 100 and frame.shape[1] > 100
    assert frame.std() > 0  # something was drawn
    env.step(env.action_space.sample())
    assert env.render().shape == frame.shape
    env.close()
    env.close()


def test_close_before_reset_is_allowed():
    env = VrpPlacementEnv(scenario="toro_hemisphere")
    env.close()
    env.close()


# ----------------------------------------------------------------------------- vector envs
def test_gymnasium_make_vec_async():
    envs = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="async", scenario="toro_hemisphere")
    obs, infos = envs.reset(seed=0)
    assert obs.shape == (2, *envs.single_observation_space.shape) and obs.dtype == np.float32
    obs, rewards, terminated, truncated, infos = envs.step(envs.action_space.sample())
    assert rewards.shape == (2,) and np.all(np.isfinite(rewards))
    envs.close()


def test_sb3_make_vec_env_subproc():
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    from dcm_gym.training.train import make_env

    venv = make_vec_env(
        make_env,
        n_envs=2,
        seed=0,
        env_kwargs={"env_id": ENV_ID, "scenario": "toro_hemisphere", "max_episode_steps": 3},
        vec_env_cls=SubprocVecEnv,
    )
    start = venv.reset()
    assert start.shape == (2, *venv.observation_space.shape)
    steps_since_reset = np.zeros(2, dtype=int)
    ended = np.zeros(2, dtype=int)
    for _ in range(7):  # crosses the 3-step TimeLimit twice: auto-reset in the workers
        obs, rewards, dones, infos = venv.step(
            np.stack([venv.action_space.sample() for _ in range(2)])
        )
        steps_since_reset += 1
        assert np.all(np.isfinite(rewards)) and np.all(rewards <= 0.0)
        for i, (done, info) in enumerate(zip(dones, infos, strict=True)):
            if not done:
                continue
            # an episode ends by success (g = 0) or by the TimeLimit after exactly 3 steps
            truncated = info.get("TimeLimit.truncated", False)
            assert truncated == (steps_since_reset[i] == 3) or rewards[i] == 0.0
            assert info["terminal_observation"] in venv.observation_space
            # the worker reset: the returned observation is the start of a new episode
            np.testing.assert_array_equal(obs[i], start[i])
            steps_since_reset[i] = 0
            ended[i] += 1
        assert np.all(steps_since_reset < 3)
    assert np.all(ended >= 2)
    venv.close()


# ----------------------------------------------------------------------------- bad input
def test_unknown_scenario_name_is_a_clear_error():
    with pytest.raises(ScenarioError, match="no_such_scenario"):
        gym.make(ENV_ID, scenario="no_such_scenario")
    with pytest.raises(ScenarioError, match="toro_hemisphere"):  # lists the known names
        VrpPlacementEnv(scenario="no_such_scenario")


def test_bad_actions_raise_clear_errors():
    env = VrpPlacementEnv(scenario="toro_hemisphere")
    with pytest.raises(gym.error.ResetNeeded):
        env.step(env.action_space.sample())
    env.reset(seed=0)
    with pytest.raises(ShapeError, match="action"):
        env.step(np.zeros(5, dtype=np.float32))
    bad = np.zeros(env.action_space.shape, dtype=np.float32)
    bad[4] = np.nan
    with pytest.raises(NonFiniteError, match="action"):
        env.step(bad)
    bad[4] = np.inf
    with pytest.raises(NonFiniteError, match="action"):
        env.step(bad)
    with pytest.raises(InvalidArgumentError, match="options"):
        env.reset(options={"scenaro": "toro_hemisphere"})


def test_bad_constructor_arguments():
    with pytest.raises(InvalidArgumentError, match="max_step"):
        VrpPlacementEnv(scenario="toro_hemisphere", max_step=-0.1)
    with pytest.raises(InvalidArgumentError, match="region_half_extents"):
        VrpPlacementEnv(scenario="toro_hemisphere", region_half_extents=(0.1, 0.2))
    with pytest.raises(InvalidArgumentError, match="render_mode"):
        VrpPlacementEnv(scenario="toro_hemisphere", render_mode="human")
    with pytest.raises(InvalidArgumentError, match="max_waypoints"):
        VrpPlacementEnv(scenario="toro_hemisphere", max_waypoints=4).reset(seed=0)
    with pytest.raises(InvalidArgumentError, match="n_scenarios"):
        VrpPlacementEnv(scenario="training", n_scenarios=0)
