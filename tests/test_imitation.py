"""Demonstrations, mirroring and behaviour cloning of the placement policy.

Truths: a scene mirrored in the x-z plane built from scratch (its own rest VRPs, cost model and
observation), the certificate/g of the demonstrated targets recomputed from the actions, and
a regression that must reach the targets it was fitted to.
"""

import copy

import numpy as np
import pytest

from dcm_gym import planning, scenarios
from dcm_gym.envs.vrp_placement import VrpPlacementEnv
from dcm_gym.errors import ConfigError, InvalidArgumentError
from dcm_gym.scenarios.scenario import scenario_from_dict, scenario_to_dict
from dcm_gym.training.imitation import (
    collect_demonstrations,
    collect_demonstrations_parallel,
    load_demonstrations,
    mirror_demonstrations,
    pretrain_policy,
)

ENV = {"max_step": 0.3}
MIRROR = np.diag([1.0, -1.0, 1.0])


def _mirrored(scenario):
    data = copy.deepcopy(scenario_to_dict(scenario))
    for contact in data["contacts"].values():
        contact["position"] = (MIRROR @ np.asarray(contact["position"])).tolist()
        contact["rotation"] = (MIRROR @ np.asarray(contact["rotation"]) @ MIRROR).tolist()
    data["obstacles"] = []
    data["name"] = scenario.name + "-mirrored"
    return scenario_from_dict(data)


@pytest.fixture(scope="module")
def demonstrations(tmp_path_factory):
    path = tmp_path_factory.mktemp("demos") / "demos.npz"
    data = collect_demonstrations([8, 17], ENV, max_evaluations=150, out=path, progress=False)
    return path, data


def test_demonstrations_reach_their_recorded_targets(demonstrations):
    path, data = demonstrations
    assert data["observations"].shape == (2, VrpPlacementEnv().observation_space.shape[0])
    assert np.all(np.abs(data["actions"]) <= 1.0)
    env = VrpPlacementEnv(scenario="toro_hemisphere", **ENV)
    for seed, action, cost, margin in zip(
        data["seeds"], data["actions"], data["costs"], data["margins"], strict=True
    ):
        scenario = scenarios.generate(int(seed))
        env.reset(options={"scenario": scenario})
        _, reward, *_ = env.step(action)
        assert -reward == pytest.approx(cost, abs=1e-12)
        model = planning.CostModel(scenario)
        assert (margin <= 0.0) <= (planning.cost(env.waypoints, scenario) == 0.0)
        assert model.cost(env.waypoints) == pytest.approx(cost, abs=1e-12)
    loaded = load_demonstrations(path)
    np.testing.assert_array_equal(loaded["actions"], data["actions"])


def test_demonstration_inputs_are_checked(tmp_path):
    with pytest.raises(InvalidArgumentError, match="training split"):
        collect_demonstrations([scenarios.HELD_OUT_SEED_START], ENV, progress=False)
    with pytest.raises(InvalidArgumentError, match="max_step"):
        collect_demonstrations([1], {"max_step": 0.03}, progress=False)
    with pytest.raises(ConfigError, match="no file"):
        load_demonstrations(tmp_path / "missing.npz")
    np.savez(tmp_path / "bad.npz", observations=np.zeros((1, 3)))
    with pytest.raises(ConfigError, match="lacks"):
        load_demonstrations(tmp_path / "bad.npz")


def test_parallel_collection_checks_every_item_before_any_worker(monkeypatch):
    """The first held-out item is named, whatever chunk it is in, and no job is handed out."""

    def no_fan_out(*args, **kwargs):
        raise AssertionError("work was handed out before the input was checked")

    monkeypatch.setattr("dcm_gym.parallel.map_ordered", no_fan_out)
    start = scenarios.HELD_OUT_SEED_START
    items = list(range(25)) + [start + 7, start + 3]  # held-out seeds in the third chunk
    for _ in range(3):
        with pytest.raises(InvalidArgumentError, match=f"seeds: {start + 7} is not in a training"):
            collect_demonstrations_parallel(items, ENV, workers=2, chunk_size=10, progress=False)
    with pytest.raises(InvalidArgumentError, match="max_step"):
        collect_demonstrations_parallel([1, 2, 3], {"max_step": 0.03}, workers=2, progress=False)


def _without_displacements(obs, layout):
    blocks = obs[2:].reshape(layout.max_waypoints, layout.waypoint_size).copy()
    blocks[:, 1:4] = 0.0
    return np.concatenate([obs[:2], blocks.ravel()])


def test_mirror_matches_the_mirrored_scene():
    """The mirrored observation is the mirrored scene's at the mirrored waypoints; same g.

    (The rest VRPs (36) of the two scenes may differ by a few mm where the rest objective is
    flat, so the displacements from them are left out of the comparison.)
    """
    env = VrpPlacementEnv(scenario="toro_hemisphere", **ENV)
    layout = env.layout
    for seed in (4, 11):
        scenario, mirrored = scenarios.generate(seed), _mirrored(scenarios.generate(seed))
        rng = np.random.default_rng(seed)
        V = planning.initial_waypoints(scenario) + rng.normal(0.0, 0.03, (scenario.n_waypoints, 3))
        obs, _ = env.reset(options={"scenario": scenario, "V": V})
        mirrored_obs, info = env.reset(options={"scenario": mirrored, "V": V @ MIRROR})
        np.testing.assert_allclose(info["V"], V @ MIRROR, atol=1e-12)  # inside both boxes
        np.testing.assert_allclose(
            _without_displacements(mirrored_obs, layout),
            _without_displacements(layout.mirror_y(obs), layout),
            atol=1e-6,
        )
        model, mirrored_model = planning.CostModel(scenario), planning.CostModel(mirrored)
        costs = []
        for _ in range(5):
            W = V + rng.normal(0.0, 0.05, V.shape)
            costs.append(model.cost(W))
            assert mirrored_model.cost(W @ MIRROR) == pytest.approx(costs[-1], abs=1e-9)
        assert max(costs) > 0.0


def test_mirror_demonstrations_doubles_and_flips(demonstrations):
    _, data = demonstrations
    layout = VrpPlacementEnv().layout
    both = mirror_demonstrations(data, layout)
    assert both["actions"].shape[0] == 2 * data["actions"].shape[0]
    np.testing.assert_array_equal(both["actions"][2:, 1::3], -data["actions"][:, 1::3])
    np.testing.assert_array_equal(both["actions"][2:, 0::3], data["actions"][:, 0::3])
    np.testing.assert_array_equal(both["seeds"], np.tile(data["seeds"], 2))


@pytest.mark.parametrize("algo", ["sac", "ppo"])
def test_pretraining_fits_the_demonstrations(demonstrations, algo):
    import torch
    from stable_baselines3 import PPO, SAC

    torch.manual_seed(0)
    torch.set_num_threads(1)
    _, data = demonstrations
    env = VrpPlacementEnv(scenario="toro_hemisphere", **ENV)
    small = {"net_arch": [32, 32]}
    if algo == "sac":
        model = SAC("MlpPolicy", env, seed=0, device="cpu", policy_kwargs=small, buffer_size=64)
    else:
        model = PPO("MlpPolicy", env, seed=0, device="cpu", policy_kwargs=small, n_steps=64)
    before, _ = model.predict(data["observations"], deterministic=True)
    losses = pretrain_policy(model, data, epochs=200, batch_size=2, learning_rate=3e-3)
    after, _ = model.predict(data["observations"], deterministic=True)
    assert losses[-1] < 0.1 * losses[0]
    error_before = np.abs(before - data["actions"]).max()
    assert np.abs(after - data["actions"]).max() < min(0.1, 0.5 * error_before)
    with pytest.raises(InvalidArgumentError, match="epochs"):
        pretrain_policy(model, data, epochs=0)
    bad = dict(data, observations=data["observations"][:, :10])
    with pytest.raises(InvalidArgumentError, match="observations"):
        pretrain_policy(model, bad)


def test_parallel_collection_equals_the_serial_one():
    from dcm_gym.training.imitation import collect_demonstrations_parallel

    serial = collect_demonstrations([8, 17], ENV, max_evaluations=30, progress=False)
    parallel = collect_demonstrations_parallel(
        [8, 17], ENV, max_evaluations=30, workers=2, chunk_size=1, progress=False
    )
    for key in serial:
        np.testing.assert_array_equal(parallel[key], serial[key])
    with pytest.raises(InvalidArgumentError, match="workers"):
        collect_demonstrations_parallel([8, 17], ENV, workers=0)


@pytest.mark.slow
def test_ray_collection_equals_the_serial_one():
    pytest.importorskip("ray")
    import ray

    from dcm_gym.training.imitation import collect_demonstrations_parallel

    serial = collect_demonstrations([8, 17, 30], ENV, max_evaluations=30, progress=False)
    try:
        distributed = collect_demonstrations_parallel(
            [8, 17, 30],
            ENV,
            max_evaluations=30,
            workers=2,
            chunk_size=1,
            progress=False,
            ray_address="local",
        )
    finally:
        ray.shutdown()
    for key in serial:
        np.testing.assert_array_equal(distributed[key], serial[key])


def test_demonstrations_from_scenario_variants():
    from dcm_gym.scenarios.variants import VARIANT_HELD_OUT_START, variant

    training_variant = variant("toro_hemisphere", 3)
    data = collect_demonstrations([training_variant], ENV, max_evaluations=40, progress=False)
    assert list(data["names"]) == ["toro_hemisphere~3"] and list(data["seeds"]) == [-1]
    with pytest.raises(InvalidArgumentError, match="training"):
        collect_demonstrations(
            [variant("toro_hemisphere", VARIANT_HELD_OUT_START)], ENV, progress=False
        )
