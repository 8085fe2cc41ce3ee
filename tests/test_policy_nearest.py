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


def test_act_gives_the_actions_of_sb3s_predict(policy):
    """The direct forward pass equals ``model.predict(..., deterministic=True)`` bit for bit."""
    env = policy.make_env(scenarios.load("toro_hemisphere"))
    space = env.observation_space
    seed = 3
    rng = np.random.default_rng(seed)
    for trial in range(40):  # spread past the action bounds, so predict's clip acts too
        observation = (space.sample() * rng.uniform(0.0, 4.0)).astype(space.dtype)
        normalized = policy.normalizer.normalize_obs(observation)
        expected, _ = policy.model.predict(normalized, deterministic=True)
        np.testing.assert_array_equal(
            policy.act(observation), np.asarray(expected, dtype=np.float32), err_msg=f"{trial}"
        )
    policy.model.policy.set_training_mode(True)  # a model left in training mode by a caller
    observation = space.sample().astype(space.dtype)
    first = policy.act(observation)
    assert not policy.model.policy.training
    normalized = policy.normalizer.normalize_obs(observation)
    expected, _ = policy.model.predict(normalized, deterministic=True)
    np.testing.assert_array_equal(first, expected)


class _Bumped:
    """A certificate whose groups proven at the rest VRPs fail on part of the segment.

    Wraps the real certificate: ``stance_margins_many`` adds +1 to the margins of the given
    waypoints for V(s) with s in ``window`` on the segment from ``rest`` to ``proposal`` (so
    they pass at both ends), which only a search that re-checks them can see.
    """

    def __init__(self, certificate, rest, proposal, bumped, window):
        self.inner, self.rest, self.direction = certificate, rest, proposal - rest
        self.bumped, self.n, self.window = np.asarray(bumped), certificate.n, window
        self.__dict__["_split_at"] = {}

    def _step(self, V):
        return float(np.sum((V - self.rest) * self.direction) / np.sum(self.direction**2))

    def margins(self, V):
        values = self.inner.waypoint_margins(V).copy()
        if self.window[0] < self._step(V) < self.window[1]:
            values[self.bumped] += 1.0
        return values

    def waypoint_margins(self, V):
        return self.margins(V)

    def stance_margins_many(self, Vs, waypoints):
        return np.array([self.margins(V)[np.asarray(waypoints)] for V in Vs])

    def stance_closure(self, waypoints):
        return self.inner.stance_closure(waypoints)


def _toro_segment(policy):
    """toro_hemisphere's certified proposal and its unbumped nearest step.

    Returns the prepared scene, its certificate, the rest VRPs, the proposal, the step found
    on the real certificate (strictly inside (0, 1)) and the waypoints of the stance groups
    proven at the rest VRPs (not empty).
    """
    from dcm_gym.planning.certificate import certificate_for
    from dcm_gym.planning.scene import prepare
    from dcm_gym.training.policy import _nearest_certified_step

    scene = prepare(scenarios.load("toro_hemisphere"))
    certificate = certificate_for(scene.cost_model)
    raw = policy.propose(scene, nearest=False)
    assert raw.certified
    rest, proposal = scene.rest, raw.final_V
    plain = _nearest_certified_step(certificate, rest, proposal, -1e-3)
    assert plain is not None and 0.0 < plain < 1.0
    failing = np.flatnonzero(certificate.waypoint_margins(rest) > 0.0)
    others = np.setdiff1d(np.arange(certificate.n), certificate.stance_closure(failing))
    assert others.size
    return scene, certificate, rest, proposal, plain, others


def test_nearest_step_rechecks_the_groups_it_did_not_search(policy):
    """A group proven at both ends that fails in between: the returned step must pass it too."""
    from dcm_gym.training.policy import NEAREST_HALVINGS, _nearest_certified_step

    _, certificate, rest, proposal, plain, others = _toro_segment(policy)
    window = (0.5 * plain, 0.5 * (1.0 + plain))  # the unbumped step lies inside the bump
    proven = np.flatnonzero(certificate.waypoint_margins(rest) <= 0.0)
    assert set(others) <= set(proven)
    bumped = _Bumped(certificate, rest, proposal, others, window)
    step = _nearest_certified_step(bumped, rest, proposal, -1e-3)
    # by the bumped margins on every waypoint: certified at the step, not just below it
    assert np.all(bumped.margins(rest + step * (proposal - rest)) <= 0.0)
    below = rest + (step - 2.0**-NEAREST_HALVINGS) * (proposal - rest)
    assert np.max(bumped.margins(below)) > 0.0
    assert step >= window[1]


def test_nearest_step_brackets_the_certified_boundary_on_held_out_walks(policy):
    """On every certified proposal: the step is certified, one resolution step below is not."""
    from dcm_gym.planning.certificate import certificate_for
    from dcm_gym.planning.scene import prepare
    from dcm_gym.training.policy import NEAREST_HALVINGS

    searched = 0
    for seed in scenarios.held_out_seeds(12):
        scene = prepare(scenarios.generate(seed))
        certificate = certificate_for(scene.cost_model)
        placed = policy.propose(scene)
        if not placed.certified or placed.step == 0.0:
            continue
        direction = placed.final_V - scene.rest
        assert certificate.certify(scene.rest + placed.step * direction), seed
        below = placed.step - 2.0**-NEAREST_HALVINGS
        assert not certificate.certify(scene.rest + below * direction), seed
        searched += 1
    assert searched >= 6  # most held-out proposals are certified and moved


def test_a_proposal_failing_where_v_ini_was_proven_is_rejected_after_the_search(
    policy, monkeypatch
):
    """The groups proven at V_ini are certified at the proposal only after the line search.

    Bumped on ``(0.5 s, 1]`` they fail at the proposal itself: the search must return no
    step (not the unbumped one), and the placement must take the rejected path, one g(V)
    deciding between the proposal and V_ini, with the proposal reported uncertified.
    """
    import dcm_gym.planning.certificate as certificate_module
    from dcm_gym.training.policy import _nearest_certified_step

    scene, certificate, rest, proposal, plain, others = _toro_segment(policy)
    bumped = _Bumped(certificate, rest, proposal, others, (0.5 * plain, 1.5))
    assert np.max(bumped.margins(proposal)) > 0.0  # the bumped proposal is not certified
    assert _nearest_certified_step(bumped, rest, proposal, -1e-3) is None
    monkeypatch.setattr(certificate_module, "certificate_for", lambda model: bumped)
    placed = policy.propose(scene)
    assert not placed.certified and placed.evaluations == 1
    # the real g of the proposal is 0 (it is certified unbumped), below g(V_ini): it is kept
    assert placed.final_cost == 0.0 and placed.initial_cost > 0.0
    np.testing.assert_array_equal(placed.V, proposal)
