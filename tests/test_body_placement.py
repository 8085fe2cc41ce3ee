"""Body-aware waypoints: g = 0 and the torso clear at every CoM hull point (issue 20).

Development scene ``random-1760027`` (NAMED_REPORT_SEEDS): its rest VRPs V_ini have g = 0, but
with the CoM over the stance foot beside the hand rail the full-size torso meets the rail at
every duration, and the planner found none. The checks are independent of the margins being
tested: g by the cost model (every Algorithm-1 point through the wrench QP model), the torso by
:meth:`TorsoClearance.clear` at the hull points of :meth:`CostModel.group_points` (not the
coefficient vertices the margins use) and along the planned path, and the gradient by central
differences of the margins' values.
"""

from __future__ import annotations

import numpy as np
import pytest

from dcm_gym import scenarios
from dcm_gym.errors import InfeasibleError
from dcm_gym.planning.certificate import certificate_for
from dcm_gym.planning.costmodel import cost_model
from dcm_gym.planning.initial import initial_waypoints
from dcm_gym.sim.body_placement import TorsoAwareMargins, torso_aware_waypoints
from dcm_gym.sim.clearance import torso_clearance
from dcm_gym.sim.executability import plan_for_rollout


@pytest.fixture(scope="module")
def rail_scene():
    return scenarios.generate(1760027)


def _hull_clear(scenario, V, margin: float) -> np.ndarray:
    """Per hull point of every waypoint: is the torso clear by margin (the model's points)?"""
    model = cost_model(scenario)
    clearance = torso_clearance(scenario, margin)
    P = np.vstack([V, V[-1:], V[:1]])
    out = []
    for group in model.stance_groups:
        q, _relative, _owner = model.group_points(group, P)
        out.append(clearance.clear(q, scenario.stances[group.stance]))
    return np.concatenate(out)


def test_the_rest_vrps_meet_the_rail(rail_scene):
    V = initial_waypoints(rail_scene)
    assert cost_model(rail_scene).cost(V) == 0.0
    assert not np.all(_hull_clear(rail_scene, V, 0.0))


def test_torso_aware_waypoints_keep_g_zero_and_clear_the_torso(rail_scene):
    V = initial_waypoints(rail_scene)
    found = torso_aware_waypoints(rail_scene, V, margin=0.03)
    assert found is not None
    moved, margins = found
    assert np.all(margins <= 0.0)
    assert np.all(np.abs(moved - V) <= 0.3 + 1e-12)  # inside V_ini +- region
    assert cost_model(rail_scene).cost(moved) == 0.0
    assert np.all(_hull_clear(rail_scene, moved, 0.03))


def test_torso_margin_gradient_matches_central_differences(rail_scene):
    model = cost_model(rail_scene)
    margins = TorsoAwareMargins(certificate_for(model), torso_clearance(rail_scene, 0.0), 0.03)
    rng = np.random.default_rng(3)
    V0 = initial_waypoints(rail_scene)
    checked = 0
    for _ in range(4):
        V = V0 + rng.uniform(-0.05, 0.05, size=V0.shape)
        value, jacobian = margins.margins_and_gradient(V)
        torso, _ = margins.torso_margins(V)
        for i in np.flatnonzero(torso > margins.certificate.waypoint_margins(V) + 1e-3):
            numeric = np.zeros_like(V)
            for j, k in np.ndindex(*V.shape):
                step = np.zeros_like(V)
                step[j, k] = 1e-6
                up = margins.torso_margins(V + step)[0][i]
                down = margins.torso_margins(V - step)[0][i]
                numeric[j, k] = (up - down) / 2e-6
            assert value[i] == pytest.approx(torso[i])
            np.testing.assert_allclose(jacobian[i], numeric, atol=1e-4)
            checked += 1
    assert checked >= 4


@pytest.mark.slow
def test_the_planner_moves_the_waypoints_where_no_duration_clears_the_torso(rail_scene):
    V = initial_waypoints(rail_scene)
    with pytest.raises(InfeasibleError) as raised:
        plan_for_rollout(V, rail_scene, move_waypoints=False)
    assert raised.value.torso_clear_only
    plan = plan_for_rollout(V, rail_scene)
    assert plan.waypoints_moved > 0.0
    clearance = torso_clearance(rail_scene, 0.0)
    times = np.linspace(0.0, plan.duration, 301)
    com = plan.sample(times).com
    clear = [clearance.clear(x, plan.stance_at(t))[0] for t, x in zip(times, com, strict=True)]
    assert all(clear)
