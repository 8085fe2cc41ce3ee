"""Training pools down-weight scenes that already start solved (g(V_ini) = 0).

The premises are checked by the corner-force LP of tests/_references_lp.py, not by the
library's g: TINY (tests/test_env.py) starts with every hull point clearly feasible, and
toro_hemisphere starts with some clearly infeasible.
"""

import pytest

from dcm_gym import planning, scenarios
from dcm_gym.envs import VrpPlacementEnv
from dcm_gym.errors import DcmGymError
from tests._references_lp import cost_bounds
from tests.test_env import TINY

TINY_SCHEDULE = [0, 0, 1]  # TINY's waypoint_stances, written out
TORO_SCHEDULE = [0, 0, 1, 1, 2, 3, 3]  # toro_hemisphere.yaml's, written out


@pytest.fixture(scope="module")
def solved():
    scene = scenarios.scenario_from_dict(TINY, where="test")
    g_low, g_high, *_ = cost_bounds(scene, planning.initial_waypoints(scene), TINY_SCHEDULE)
    assert g_high == 0.0  # independent: g(V_ini) = 0 by the LP
    return scene


def _solved_share(env, resets=200):
    solved = 0
    for k in range(resets):
        _, info = env.reset(seed=k)
        solved += info["g_start"] == 0.0
    return solved / resets


def test_pool_redraws_scenes_that_start_solved(solved):
    toro = scenarios.load("toro_hemisphere")
    assert cost_bounds(toro, planning.initial_waypoints(toro), TORO_SCHEDULE)[0] > 0.0
    pool = [solved, toro]
    plain = _solved_share(VrpPlacementEnv(scenario=pool, redraw_feasible=0))
    redrawn = _solved_share(VrpPlacementEnv(scenario=pool, redraw_feasible=4))
    assert 0.35 <= plain <= 0.65  # uniform draws: one scene in two
    assert redrawn <= 0.1  # 0.5 ** 5 = 3 %: kept only when five draws in a row are solved


def test_a_single_solved_scene_is_still_served(solved):
    env = VrpPlacementEnv(scenario=solved)
    _, info = env.reset(seed=0)
    assert info["scenario"] == solved.name and info["g_start"] == 0.0


@pytest.mark.parametrize("value", [-1, 1.5, True, "4"])
def test_bad_redraw_feasible_names_the_argument(value):
    with pytest.raises(DcmGymError, match="redraw_feasible"):
        VrpPlacementEnv(scenario="toro_hemisphere", redraw_feasible=value)
