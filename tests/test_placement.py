"""planning.place: one API over every placement method, and margin descent's results.

Truths: the corner-force LP of tests/_references_lp (g = 0 of a certified placement, and a
positive LP distance somewhere when a placement is not certified), the box of each method,
and the old entry points (each method must give exactly what it gave before the API).
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from dcm_gym import planning, scenarios
from dcm_gym.errors import InvalidArgumentError
from dcm_gym.planning import Placement, place
from dcm_gym.planning.descent import margin_descent
from tests._references_lp import cost_bounds

TORO_SCHEDULE = [0, 0, 1, 1, 2, 3, 3]  # toro_hemisphere.yaml's waypoint_stances, written out
CORE = ("rest", "nelder_mead", "cmaes", "robust", "margin_descent")


@pytest.mark.parametrize("method", CORE)
def test_core_methods_on_toro(method):
    toro = scenarios.load("toro_hemisphere")
    placed = place(toro, method)
    assert isinstance(placed, Placement) and placed.method == method
    assert placed.V.shape == (7, 3) and not placed.V.flags.writeable
    assert placed.g == pytest.approx(planning.cost(placed.V, toro), abs=1e-12)
    g_low, g_high, *_ = cost_bounds(toro, placed.V, TORO_SCHEDULE)
    assert g_low - 1e-9 <= placed.g <= g_high + 1e-9
    if placed.certified:
        assert g_high == 0.0 or placed.g == 0.0
    assert placed.certified == (method != "rest")  # toro's rest VRPs have g > 0
    with pytest.raises(AttributeError):
        placed.g = 0.0  # frozen


def test_methods_give_what_their_old_entry_points_gave():
    scene = scenarios.generate(11)
    rest = planning.initial_waypoints(scene)
    nm = planning.nelder_mead(scene, max_iterations=40)
    np.testing.assert_array_equal(place(scene, "nelder_mead", max_iterations=40).V, nm.V)
    cma = planning.cmaes(scene, V0=rest, max_evaluations=90, seed=3)
    placed = place(scene, "cmaes", max_evaluations=90, seed=3)
    np.testing.assert_array_equal(placed.V, cma.V)
    assert placed.g == cma.cost and placed.evaluations == cma.evaluations
    robust = planning.robust_placement(scene, rest, max_evaluations=120)
    np.testing.assert_array_equal(place(scene, "robust", max_evaluations=120).V, robust.V)


def test_method_names_and_options_are_checked():
    toro = scenarios.load("toro_hemisphere")
    assert place(toro, "nelder-mead", max_iterations=5).method == "nelder_mead"  # old spelling
    assert place(toro, "CMA-ES", max_evaluations=20).method == "cmaes"
    with pytest.raises(InvalidArgumentError, match="method: unknown 'gradient'"):
        place(toro, "gradient")
    with pytest.raises(InvalidArgumentError, match="options: 'nelder_mead'"):
        place(toro, "nelder_mead", max_evaluations=3)
    with pytest.raises(InvalidArgumentError, match="scene"):
        place(3.0, "rest")
    with pytest.raises(InvalidArgumentError, match=r"scenarios.load\('toro_hemisphere'\)"):
        place("toro_hemisphere", "rest")
    assert set(planning.placement.METHODS) <= set(planning.placement.method_names())


def test_planning_place_does_not_import_torch_or_gymnasium_for_core_methods():
    code = (
        "import sys\n"
        "from dcm_gym import scenarios\n"
        "from dcm_gym.planning import place\n"
        "place(scenarios.load('toro_hemisphere'), 'margin_descent')\n"
        "print(sorted(m for m in ('torch', 'stable_baselines3', 'pybullet') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


# ---------------------------------------------------------------------------- margin descent
@pytest.mark.parametrize("seed", [3])
def test_margin_descent_certified_placements_pass_the_lp(seed):
    scene = scenarios.generate(seed)
    rest = planning.initial_waypoints(scene)
    found = margin_descent(scene, target=0.01, region=0.3)
    assert np.all(np.abs(found.V - rest) <= 0.3 + 1e-12)  # inside the box
    assert found.objective <= found.history[0] + 1e-12  # h never rises
    schedule = [int(k) for k in scene.waypoint_stances]
    if np.max(found.margins) <= -0.01:
        assert cost_bounds(scene, found.V, schedule)[1] == 0.0  # every hull point, by LP
        assert found.cost == 0.0
    else:  # not certified: the LP finds a point outside some polytope or reach
        assert found.cost <= planning.cost(rest, scene) + 1e-12


def test_margin_descent_gets_toro_feasible_from_the_rest_vrps():
    toro = scenarios.load("toro_hemisphere")
    rest = planning.initial_waypoints(toro)
    assert cost_bounds(toro, rest, TORO_SCHEDULE)[0] > 0.0  # g(V_ini) > 0 by the LP
    found = margin_descent(toro, target=0.01)
    assert np.max(found.margins) <= -0.01
    assert cost_bounds(toro, found.V, TORO_SCHEDULE)[1] == 0.0


def test_margin_descent_inputs_are_checked():
    toro = scenarios.load("toro_hemisphere")
    for kwargs, name in [
        ({"region": 0.0}, "region"),
        ({"radius": -1.0}, "radius"),
        ({"max_iterations": 0}, "max_iterations"),
        ({"weight": -0.1}, "weight"),
        ({"target": float("nan")}, "target"),
        ({"start": np.zeros((3, 3))}, "start"),
    ]:
        with pytest.raises(InvalidArgumentError, match=name):
            margin_descent(toro, **kwargs)


def test_toro_paper_is_hard_for_nelder_mead_and_solved_by_margin_descent():
    """The paper's behaviour (Section VI): g(V_ini) about 0.5, Nelder-Mead-200 stalls near 0.4.

    The bands are issue 19's (start 0.45-0.55, end 0.35-0.45), judged by the corner-force LP;
    the stall is Nelder-Mead stopping by its tolerances, so more iterations change nothing.
    """
    scene = scenarios.load("toro_paper")
    schedule = [0, 0, 1, 1, 2, 3, 3]  # the paper's waypoint map, written out
    rest = planning.initial_waypoints(scene)
    g_low, g_high, *_ = cost_bounds(scene, rest, schedule)
    assert 0.45 <= g_low and g_high <= 0.55  # g(V_ini) 0.543, by the LP
    nm = place(scene, "nelder_mead", max_iterations=200)
    nm_low, nm_high, *_ = cost_bounds(scene, nm.V, schedule)
    assert 0.35 <= nm_low and nm_high <= 0.45  # 0.395, by the LP
    assert nm_low - 1e-9 <= nm.g <= nm_high + 1e-9
    longer = planning.nelder_mead(scene, max_iterations=400)
    assert longer.iterations < 200 and longer.cost == nm.g  # stalled, not cut off
    found = margin_descent(scene, target=0.002)  # the legs' 4.3 cm reach annulus: little room
    assert np.max(found.margins) <= -0.002 and found.cost == 0.0
    assert cost_bounds(scene, found.V, schedule)[0] == 0.0  # no hull point infeasible by LP
