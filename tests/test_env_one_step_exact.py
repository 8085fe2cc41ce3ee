"""The one-step env's rewards and observations equal g(V) recomputed on freshly built scenes.

``dcm_gym/VrpPlacementOneStep-v0`` resets to a new scene on every step and keeps per scene
what it can (prepared scenes in memory and on disk, padded geometry and observation templates
per scene, the pruned g(V) engine). Truths used here, all built from nothing the env cached:

- the scene regenerated from its seed (a new Scenario object, so a new cost model, rest VRP
  solve and wrench polytopes), its rest VRPs (36) from ``planning.initial_waypoints`` and
  g(V) of (38) from the plain function ``planning.cost``;
- the per-waypoint feasible fractions from the unpruned per-point reference
  ``CostModel(backend="polytope")`` (every Algorithm-1 point through ``feasible_batch``);
- the observation assembled entry by entry from the layout the env documents (g / 12,
  n / 12, per waypoint slot: mask, (v_i - r_i) / 0.3, fraction, per contact slot: mask,
  is_hand, is_surface, p_j - v_i clipped to +-5 m, normal).

The seeded run is replayed with an empty in-memory cache over the disk cache the first run
wrote, so both the preparing and the loading path are checked.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import dcm_gym  # noqa: F401  (registers the ids)
from dcm_gym import planning, scenarios
from dcm_gym.planning import scene
from dcm_gym.planning.costmodel import CostModel

STEPS = 24
SLOTS, CONTACTS = 12, 4


def _seeded_run(seed: int) -> list[tuple]:
    """(scene name, V after the step, reward, step observation, next reset's obs and name)."""
    env = gym.make("dcm_gym/VrpPlacementOneStep-v0")
    obs, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    records = []
    for _ in range(STEPS):
        name = info["scenario"]
        step_obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert truncated or terminated
        V = info["V"]
        obs, info = env.reset()
        records.append((name, V, reward, step_obs, info["scenario"], obs))
    env.close()
    return records


def _expected_observation(scenario, V, rest, fractions, g) -> np.ndarray:
    width = 5 + 9 * CONTACTS
    obs = np.zeros(2 + SLOTS * width)
    obs[0], obs[1] = g / SLOTS, len(V) / SLOTS
    for i, stance_index in enumerate(scenario.waypoint_stances):
        block = 2 + i * width
        obs[block] = 1.0
        obs[block + 1 : block + 4] = (V[i] - rest[i]) / 0.3
        obs[block + 4] = fractions[i]
        for j, contact in enumerate(scenario.stances[int(stance_index)].contacts):
            slot = block + 5 + 9 * j
            obs[slot] = 1.0
            obs[slot + 1] = float(contact.kind == "hand")
            obs[slot + 2] = float(contact.half_extents is not None)
            obs[slot + 3 : slot + 6] = np.clip(np.asarray(contact.position) - V[i], -5.0, 5.0)
            obs[slot + 6 : slot + 9] = contact.normal
    return obs.astype(np.float32)


def _fresh(name: str):
    scenario = scenarios.generate(int(name.removeprefix("random-")))
    assert scenario.name == name
    return scenario


def _check(records) -> None:
    for name, V, reward, step_obs, next_name, next_obs in records:
        scenario = _fresh(name)
        rest = planning.initial_waypoints(scenario)
        g = planning.cost(V, scenario)
        assert reward == -g  # bit-identical
        fractions = CostModel(scenario, backend="polytope").evaluate(V).feasible_fractions
        assert -reward == float(np.sum(1.0 - fractions))
        np.testing.assert_allclose(
            step_obs, _expected_observation(scenario, V, rest, fractions, g), rtol=0, atol=1e-6
        )
        # the next episode starts at the rest VRPs of a newly drawn scene
        following = _fresh(next_name)
        start = planning.initial_waypoints(following)
        breakdown = CostModel(following).evaluate(start)
        expected = _expected_observation(
            following, start, start, breakdown.feasible_fractions, breakdown.cost
        )
        np.testing.assert_allclose(next_obs, expected, rtol=0, atol=1e-6)


def test_one_step_rewards_and_observations_equal_a_fresh_recomputation(disk_cache):
    first = _seeded_run(seed=11)
    assert len({record[0] for record in first}) > STEPS // 2  # many scenes, not one
    _check(first)
    # a new process's view: nothing in memory, every scene from the disk cache just written
    scene.clear_cache()
    assert any(disk_cache.glob("*.npz"))
    second = _seeded_run(seed=11)
    for a, b in zip(first, second, strict=True):
        assert a[0] == b[0] and a[4] == b[4] and a[2] == b[2]
        np.testing.assert_array_equal(a[1], b[1])
        np.testing.assert_array_equal(a[3], b[3])
        np.testing.assert_array_equal(a[5], b[5])
    _check(second)
