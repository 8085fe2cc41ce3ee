"""Training pools down-weight scenes that already start solved (g(V_ini) = 0)."""

import pytest

from dcm_gym import planning, scenarios
from dcm_gym.envs import VrpPlacementEnv
from dcm_gym.errors import DcmGymError

SOLVED = "random-1000000"  # g(V_ini) = 0: every hull point of the rest VRPs is feasible


def _solved_share(env, resets=200):
    solved = 0
    for k in range(resets):
        _, info = env.reset(seed=k)
        solved += info["g_start"] == 0.0
    return solved / resets


def test_pool_redraws_scenes_that_start_solved():
    solved = scenarios.load(SOLVED)
    assert planning.cost(planning.initial_waypoints(solved), solved) == 0.0  # independent
    pool = [solved, scenarios.load("toro_hemisphere")]
    plain = _solved_share(VrpPlacementEnv(scenario=pool, redraw_feasible=0))
    redrawn = _solved_share(VrpPlacementEnv(scenario=pool, redraw_feasible=4))
    assert 0.35 <= plain <= 0.65  # uniform draws: one scene in two
    assert redrawn <= 0.1  # 0.5 ** 5 = 3 %: kept only when five draws in a row are solved


def test_a_single_solved_scene_is_still_served():
    env = VrpPlacementEnv(scenario=SOLVED)
    _, info = env.reset(seed=0)
    assert info["scenario"] == SOLVED and info["g_start"] == 0.0


@pytest.mark.parametrize("value", [-1, 1.5, True, "4"])
def test_bad_redraw_feasible_names_the_argument(value):
    with pytest.raises(DcmGymError, match="redraw_feasible"):
        VrpPlacementEnv(scenario="toro_hemisphere", redraw_feasible=value)
