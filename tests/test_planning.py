"""Rest VRPs (36), g(V) (38) and the optimizers (39), each against an independent truth.

- Static equilibrium of rest VRPs: a scipy ``linprog`` over corner forces in the friction
  pyramids written here, plus the reach limits checked plainly.
- g(V): the definition computed plainly (loop over waypoints, Algorithm 1 brute force on the
  hull bounds, FEASIBLE per point through the piqp QP), and bounds/limits of the definition.
"""

import functools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from dcm_gym import planning, scenarios
from dcm_gym.errors import NonFiniteError, ShapeError
from dcm_gym.hulls import com_coefficient_bounds
from tests._references_lp import algorithm1_coefficients as brute_force_vertices
from tests._references_lp import cost_bounds

_FOOT = {"kind": "foot", "normal": [0, 0, 1], "half_extents": [0.1, 0.05]}
SMALL = {
    "name": "small",
    "robot": {"mass": 60.0, "delta_z": 0.85, "reach": {"foot": [0.6, 1.0], "hand": [0.15, 0.7]}},
    "interpolation": 5,
    "contacts": {
        "l": dict(_FOOT, position=[0, 0.1, 0]),
        "r": dict(_FOOT, position=[0, -0.1, 0]),
        "h": {
            "kind": "hand",
            "position": [0.3, 0.35, 0.85],
            "normal": [0, 0, 1],
            "half_extents": [0.05, 0.04],
        },
    },
    "stances": [["l", "r"], ["l", "r", "h"], ["l", "h"]],
    "waypoint_stances": [0, 0, 1, 2],
}


@pytest.fixture(scope="module")
def small():
    return scenarios.scenario_from_dict(SMALL)


@functools.cache
def _toro():
    return scenarios.load("toro_hemisphere")


@pytest.fixture(scope="module")
def toro():
    return _toro()


# ----------------------------------------------------------------------------- independent truth


def static_equilibrium_lp(x, stance, mass, gravity=9.81):
    """True if corner forces in the friction pyramids hold the weight with zero CoM moment."""
    columns_force, columns_moment, caps = [], [], []
    blocks = []
    for contact in stance.contacts:
        R = np.asarray(contact.rotation)
        corners = np.asarray(contact.corners)
        start = len(columns_force)
        for corner in corners:
            for axis in range(3):  # a corner force (fx, fy, fz) in the contact frame
                direction = R[:, axis]
                columns_force.append(direction)
                columns_moment.append(np.cross(corner - x, direction))
        blocks.append((start, len(corners), contact.friction, contact.max_normal_force))
    count = len(columns_force)
    A_eq = np.vstack([np.array(columns_force).T, np.array(columns_moment).T])
    b_eq = np.array([0.0, 0.0, mass * gravity, 0.0, 0.0, 0.0])
    A_ub, b_ub = [], []
    for start, corners, mu, fmax in blocks:
        for c in range(corners):
            i = start + 3 * c
            for axis in (0, 1):
                for sign in (1.0, -1.0):
                    row = np.zeros(count)
                    row[i + axis] = sign
                    row[i + 2] = -mu
                    A_ub.append(row)
                    b_ub.append(0.0)
            row = np.zeros(count)
            row[i + 2] = -1.0
            A_ub.append(row)
            b_ub.append(0.0)
        if np.isfinite(fmax):
            row = np.zeros(count)
            row[[start + 3 * c + 2 for c in range(corners)]] = 1.0
            A_ub.append(row)
            b_ub.append(fmax)
        caps.append(fmax)
    result = linprog(
        np.zeros(count),
        A_ub=np.array(A_ub),
        b_ub=np.array(b_ub),
        A_eq=A_eq,
        b_eq=b_eq,
        bounds=[(None, None)] * count,
        method="highs",
    )
    return result.status == 0


def within_reach(x, stance, reach):
    return all(
        reach[c.kind][0] <= np.linalg.norm(x - c.position) <= reach[c.kind][1]
        for c in stance.contacts
    )


def plain_cost(V, scenario):
    """g(V) of eq. (38) straight from its definition, one piqp QP per point."""
    from dcm_gym.contacts import WrenchFeasibility

    robot = scenario.robot
    checker = WrenchFeasibility(robot)
    n = len(V)
    lower, upper = com_coefficient_bounds(
        n, robot.b, scenario.interpolation, scenario.t_min, scenario.t_max
    )
    P = np.vstack([V, V[-1], V[0]])  # [V; xi_f = v_n; x_s = v_1]
    total = 0.0
    for i in range(n):
        stance = scenario.stances[scenario.waypoint_stances[i]]
        Q = brute_force_vertices(lower[i], upper[i]) @ P
        feasible = 0
        for q in Q:
            force = robot.mass * (q - V[i]) / robot.b**2 - robot.mass * np.array([0, 0, -9.81])
            wrench = np.concatenate([force, np.zeros(3)])
            feasible += bool(checker.feasible(q, stance, wrench))
        total += 1.0 - feasible / len(Q)
    return total


# ----------------------------------------------------------------------------- rest VRPs (36)


@pytest.mark.parametrize(
    "name", ["toro_hemisphere", "flat_walk", "stairs_up", "wall_support", "random-0", "random-9"]
)
def test_rest_vrps_are_statically_feasible(name):
    s = scenarios.load(name)
    result = planning.solve_rest_vrps(s)
    assert result.vrps.shape == (s.n_stances, 3)
    assert result.feasible.all()
    for v, stance in zip(result.vrps, s.stances, strict=True):
        assert static_equilibrium_lp(v, stance, s.robot.mass)
        assert within_reach(v, stance, s.robot.reach)


def test_rest_vrp_of_symmetric_stance_is_centred(small):
    v = planning.rest_vrps(small)[0]
    np.testing.assert_allclose(v, [0.0, 0.0, 0.85], atol=2e-3)


def test_rest_vrps_lp_rejects_points_outside_support(small):
    # sanity of the LP oracle itself: far outside the feet, no static equilibrium
    assert not static_equilibrium_lp(np.array([0.5, 0.0, 0.85]), small.stances[0], 60.0)
    assert static_equilibrium_lp(np.array([0.0, 0.0, 0.85]), small.stances[0], 60.0)


def test_initial_waypoints_repeat_rest_vrps(toro):
    rest = planning.rest_vrps(toro)
    V0 = planning.initial_waypoints(toro)
    np.testing.assert_array_equal(V0, rest[[0, 0, 1, 1, 2, 3, 3]])


def test_rest_weights_validation():
    with pytest.raises(ValueError, match="weights.residual"):
        planning.RestWeights(residual=-1.0)


# ----------------------------------------------------------------------------- g(V) (38)


def test_cost_equals_plain_definition(small):
    rng = np.random.default_rng(4)
    V0 = planning.initial_waypoints(small)
    model = planning.CostModel(small, backend="piqp")
    values = []
    for k in range(3):
        V = V0 + (0 if k == 0 else rng.normal(scale=0.06, size=V0.shape))
        values.append(plain_cost(V, small))
        assert model.cost(V) == pytest.approx(values[-1], abs=1e-12)
    assert max(values) > 0.05, "the perturbed V must exercise infeasible points"


def test_cost_equals_plain_definition_toro(toro):
    V = planning.initial_waypoints(toro) + np.array([0.03, -0.02, 0.01])
    ours = planning.CostModel(toro, backend="piqp").cost(V)
    assert ours == pytest.approx(plain_cost(V, toro), abs=1e-12)


# stance per waypoint, written out from the scenario files (not read from the model)
TORO_SCHEDULE = [0, 0, 1, 1, 2, 3, 3]
SMALL_SCHEDULE = [0, 0, 1, 2]


def assert_within_lp(breakdowns, scenario, V, schedule):
    """g(V) and the fractions of each backend lie in the corner-force LP's intervals (38).

    ``breakdowns`` maps a backend name to its evaluation at V. The LP (tests/_references_lp.py)
    decides every Algorithm-1 point except those in the band where the backend's own rule may
    go either way (narrow for piqp's residual, wider for the polytope's facet distances); the
    interval counts those either way. Returns the LP's g_high for the piqp rule.
    """
    intervals = {m: cost_bounds(scenario, V, schedule, metric=m) for m in ("qp", "polytope")}
    for backend, breakdown in breakdowns.items():
        g_low, g_high, f_low, f_high = intervals["qp" if backend == "piqp" else "polytope"]
        assert g_low - 1e-12 <= breakdown.cost <= g_high + 1e-12, (
            backend, breakdown.cost, g_low, g_high,
        )  # fmt: skip
        assert np.all(breakdown.feasible_fractions >= f_low - 1e-12), backend
        assert np.all(breakdown.feasible_fractions <= f_high + 1e-12), backend
    g_low, g_high, *_ = intervals["qp"]
    assert g_high - g_low <= 0.05, "the LP left too many points undecided"
    return g_high


def test_backends_match_the_corner_force_lp(toro, small):
    for scenario, schedule, scale, count in (
        (toro, TORO_SCHEDULE, 0.05, 2),
        (small, SMALL_SCHEDULE, 0.1, 4),
    ):
        rng = np.random.default_rng(0)
        V0 = planning.initial_waypoints(scenario)
        models = {b: planning.CostModel(scenario, backend=b) for b in planning.COST_BACKENDS}
        costs = []
        for k in range(count):
            V = V0 + (0 if k == 0 else rng.normal(scale=scale, size=V0.shape))
            breakdowns = {b: model.evaluate(V) for b, model in models.items()}
            costs.append(assert_within_lp(breakdowns, scenario, V, schedule))
        assert max(costs) > 0.3, "the perturbed V must exercise infeasible points"


@pytest.mark.slow
def test_backends_match_the_corner_force_lp_with_wall_contacts():
    # hands on walls (non-coplanar contacts): the fused rows and piqp against the LP
    scenario = scenarios.load("wall_support")
    schedule = [0, 0, 1, 2, 3, 4, 5, 6, 6]  # wall_support.yaml's waypoint_stances
    rng = np.random.default_rng(3)
    V0 = planning.initial_waypoints(scenario)
    models = {b: planning.CostModel(scenario, backend=b) for b in ("batch", "piqp")}
    V = V0 + rng.normal(scale=0.05, size=V0.shape)
    breakdowns = {b: model.evaluate(V) for b, model in models.items()}
    assert assert_within_lp(breakdowns, scenario, V, schedule) > 0.3


def test_batch_and_piqp_backends_agree(toro, small):
    rng = np.random.default_rng(0)
    for scenario in (toro, small):
        V0 = planning.initial_waypoints(scenario)
        batch = planning.CostModel(scenario, backend="batch")
        piqp = planning.CostModel(scenario, backend="piqp")
        for k in range(2):
            V = V0 + (0 if k == 0 else rng.normal(scale=0.05, size=V0.shape))
            a, b = batch.evaluate(V), piqp.evaluate(V)
            np.testing.assert_array_equal(a.n_points, b.n_points)
            # identical decisions away from the feasibility tolerance band
            assert abs(a.cost - b.cost) <= 0.01
            np.testing.assert_allclose(a.feasible_fractions, b.feasible_fractions, atol=0.01)


@pytest.mark.parametrize("name", ["toro_hemisphere", "wall_support", "random-3"])
def test_fused_batch_equals_feasible_batch(name):
    # the fused test in CostModel against WrenchFeasibility.feasible_batch (polytope path)
    s = _toro() if name == "toro_hemisphere" else scenarios.load(name)
    fused = planning.CostModel(s, backend="batch")
    reference = planning.CostModel(s, backend="polytope")
    rng = np.random.default_rng(2)
    V0 = planning.initial_waypoints(s)
    for k in range(4):
        V = V0 + (0 if k == 0 else rng.normal(scale=0.06, size=V0.shape))
        a, b = fused.evaluate(V), reference.evaluate(V)
        np.testing.assert_array_equal(a.feasible_fractions, b.feasible_fractions)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_bounded_force_stance_falls_back_to_piqp():
    # three rectangles with a normal-force cap: no polytope (too many vertices), piqp instead
    import copy

    data = copy.deepcopy(SMALL)
    for contact in data["contacts"].values():
        contact["max_normal_force"] = 500.0
    s = scenarios.scenario_from_dict(data)
    # 5 cm forward and left of the rest VRPs: part of the hulls is infeasible (g ~ 0.2)
    V = planning.initial_waypoints(s) + np.array([0.05, 0.05, 0.0])
    batch = planning.CostModel(s, backend="batch").evaluate(V)
    piqp = planning.CostModel(s, backend="piqp").evaluate(V)
    np.testing.assert_allclose(batch.feasible_fractions, piqp.feasible_fractions, atol=0.02)
    g_high = assert_within_lp({"batch": batch, "piqp": piqp}, s, V, SMALL_SCHEDULE)
    assert batch.cost > 0.1 and g_high > 0.1


def test_cost_zero_when_every_point_feasible(small):
    # all waypoints at the double-support rest point of a scenario whose stances all hold it:
    # every hull point is that point, with the gravity compensation wrench
    data = dict(SMALL, stances=[["l", "r"], ["l", "r", "h"]], waypoint_stances=[0, 0, 1, 1])
    s = scenarios.scenario_from_dict(data)
    v = planning.rest_vrps(s)[0]
    V = np.tile(v, (4, 1))
    for points in planning.POINT_SETS:
        breakdown = planning.CostModel(s, points=points).evaluate(V)
        assert breakdown.cost == 0.0
        np.testing.assert_array_equal(breakdown.feasible_fractions, 1.0)
    assert plain_cost(V, s) == 0.0


def test_cost_n_when_out_of_reach(small):
    V = np.tile([5.0, 0.0, 0.85], (small.n_waypoints, 1))
    assert planning.cost(V, small) == small.n_waypoints


@settings(max_examples=15, deadline=None)
@given(
    st.lists(
        st.floats(min_value=-0.4, max_value=0.4, allow_nan=False),
        min_size=12,
        max_size=12,
    )
)
def test_cost_in_range_and_fractions_consistent(offsets):
    s = _toro()
    V = planning.initial_waypoints(s)
    V[:4] += np.reshape(offsets, (4, 3))
    b = planning.cost_model(s).evaluate(V)
    assert 0.0 <= b.cost <= s.n_waypoints
    assert np.all((b.feasible_fractions >= 0) & (b.feasible_fractions <= 1))
    assert b.cost == pytest.approx(np.sum(1 - b.feasible_fractions))
    assert b.n_points[0] == 1  # H_x1 = {x_s}


def test_cost_model_points_match_algorithm1(toro):
    model = planning.cost_model(toro)
    V = planning.initial_waypoints(toro) + 0.01
    lower, upper = model.lower, model.upper
    P = np.vstack([V, V[-1], V[0]])
    for i, Q in enumerate(model.hull_points(V)):
        expected = brute_force_vertices(lower[i], upper[i]) @ P
        assert Q.shape == expected.shape
        np.testing.assert_allclose(np.sort(Q, axis=0), np.sort(expected, axis=0), atol=1e-9)


def test_vertices_and_samples_options(toro):
    V = planning.initial_waypoints(toro) + np.array([0.05, 0.0, 0.0])
    vertices = planning.CostModel(toro, points="vertices").evaluate(V)
    samples = planning.CostModel(toro, points="samples", n_samples=40).evaluate(V)
    again = planning.CostModel(toro, points="samples", n_samples=40).evaluate(V)
    for b in (vertices, samples):
        assert 0.0 <= b.cost <= toro.n_waypoints
    assert samples.cost == again.cost
    assert samples.n_points.tolist() == [40] * toro.n_waypoints
    assert np.all(vertices.n_points <= planning.cost_model(toro).evaluate(V).n_points)


@pytest.mark.parametrize(
    ("V", "error"),
    [
        (np.zeros((6, 3)), ShapeError),
        (np.zeros((7, 2)), ShapeError),
        (np.zeros(21), ShapeError),
        (np.full((7, 3), np.nan), NonFiniteError),
        (np.full((7, 3), np.inf), NonFiniteError),
    ],
)
def test_bad_V_raises(toro, V, error):
    with pytest.raises(error, match="V"):
        planning.cost(V, toro)
    with pytest.raises(error):
        planning.nelder_mead(toro, V, max_iterations=1)


def test_bad_options(toro):
    with pytest.raises(ValueError, match="points"):
        planning.CostModel(toro, points="grid")
    with pytest.raises(ValueError, match="backend"):
        planning.CostModel(toro, backend="gpu")
    with pytest.raises(ValueError, match="max_iterations"):
        planning.nelder_mead(toro, max_iterations=-1)


# ----------------------------------------------------------------------------- optimizers (39)


def test_nelder_mead_lowers_cost_and_is_deterministic(toro):
    a = planning.nelder_mead(toro, max_iterations=12)
    b = planning.nelder_mead(toro, max_iterations=12)
    assert a.initial_cost == pytest.approx(planning.cost(planning.initial_waypoints(toro), toro))
    assert a.cost < a.initial_cost
    np.testing.assert_array_equal(a.V, b.V)
    np.testing.assert_array_equal(a.history, b.history)
    assert a.cost == planning.cost(a.V, toro)  # the reported cost is the cost of V
    assert np.all(np.diff(a.history) <= 0) and a.history[0] == a.initial_cost
    assert len(a.history) == a.iterations + 1 and a.evaluations > a.iterations


def test_cmaes_lowers_cost_and_is_seeded(toro):
    a = planning.cmaes(toro, max_iterations=4, seed=3)
    b = planning.cmaes(toro, max_iterations=4, seed=3)
    assert a.cost < a.initial_cost
    np.testing.assert_array_equal(a.V, b.V)
    assert a.cost == planning.cost(a.V, toro)
    assert a.evaluations <= 1 + 4 * (4 + int(3 * np.log(21)))


def test_zero_iterations_returns_start(toro):
    r = planning.nelder_mead(toro, max_iterations=0)
    np.testing.assert_array_equal(r.V, planning.initial_waypoints(toro))
    assert r.cost == r.initial_cost and r.evaluations == 1


@pytest.mark.slow
def test_nelder_mead_full_paper_setup(toro):
    r = planning.nelder_mead(toro, max_iterations=200)
    assert r.cost < r.initial_cost
    assert r.iterations <= 200


class _Quadratic:
    """A smooth stand-in for g(V) with a known minimum (the optimizers' own correctness)."""

    def __init__(self, target):
        self.target = target

    def cost(self, V):
        return float(np.sum((V - self.target) ** 2))


def test_cmaes_converges_on_a_quadratic(toro):
    target = planning.initial_waypoints(toro) + 0.05
    result = planning.cmaes(toro, max_iterations=250, cost_model=_Quadratic(target), seed=1)
    assert result.cost < 1e-8
    np.testing.assert_allclose(result.V, target, atol=1e-4)
    assert np.all(np.diff(result.history) <= 0)


def test_nelder_mead_descends_on_a_quadratic(toro):
    target = planning.initial_waypoints(toro) + 0.05
    quadratic = _Quadratic(target)
    start = quadratic.cost(planning.initial_waypoints(toro))
    result = planning.nelder_mead(toro, max_iterations=400, cost_model=quadratic)
    assert result.cost < 0.05 * start


@pytest.mark.parametrize("call", ["rest_vrps", "initial_waypoints", "cost", "nelder_mead"])
def test_planning_rejects_a_name_instead_of_a_scenario(call):
    args = {"cost": (np.zeros((7, 3)), "toro_hemisphere")}.get(call, ("toro_hemisphere",))
    with pytest.raises(ValueError, match="scenario"):
        getattr(planning, call)(*args)
