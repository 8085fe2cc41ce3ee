"""The exact g(V) = 0 certificate and the margin-optimal placement, against independent truths.

- ``bounded_simplex_support``: scipy ``linprog`` and brute force over the vertices of Algorithm 1.
- margins: the worst row and reach violation found by enumerating every Algorithm-1 point,
  with the stance per waypoint written out here and the rows of a fresh stance polytope; their
  signs against the corner-force LP of tests/_references_lp.py.
- ``certify``: FEASIBLE per point through piqp QPs (34) (``CostModel(backend="piqp")``).
"""

import functools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from dcm_gym import planning, scenarios
from dcm_gym.contacts import WrenchFeasibility
from dcm_gym.errors import InvalidArgumentError, ShapeError
from dcm_gym.hulls import bounded_simplex_vertices
from dcm_gym.planning.certificate import SAFETY, FeasibilityCertificate, bounded_simplex_support
from dcm_gym.planning.robust import robust_placement
from tests._references_lp import hull_points, point_verdicts
from tests.test_planning import SMALL


@functools.cache
def _prepared(name):
    scenario = scenarios.load(name) if name == "toro_hemisphere" else scenarios.generate(int(name))
    model = planning.CostModel(scenario)
    return scenario, model, FeasibilityCertificate(model), planning.initial_waypoints(scenario)


def _random_bounds(rng, k):
    lower = rng.uniform(0.0, 0.4, k)
    lower *= 0.9 / max(lower.sum(), 0.9)  # sum(lower) <= 0.9 < 1
    upper = lower + rng.uniform(0.0, 0.8, k)
    upper[rng.integers(k)] += 1.0  # sum(upper) >= 1
    return lower, upper


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(2, 7))
def test_support_matches_linprog_and_vertices(seed, k):
    rng = np.random.default_rng(seed)
    lower, upper = _random_bounds(rng, k)
    c = rng.normal(size=(5, k))
    greedy = bounded_simplex_support(c, lower, upper)
    vertices = bounded_simplex_vertices(lower, upper)
    np.testing.assert_allclose(greedy, np.max(c @ vertices.T, axis=1), atol=1e-10)
    for row, value in zip(c, greedy, strict=True):
        box = list(zip(lower, upper, strict=True))
        lp = linprog(-row, A_eq=np.ones((1, k)), b_eq=[1.0], bounds=box)
        assert lp.status == 0
        assert value == pytest.approx(-lp.fun, abs=1e-8)


def test_support_rejects_empty_sets_and_bad_shapes():
    with pytest.raises(InvalidArgumentError, match="empty"):
        bounded_simplex_support(np.ones(3), np.full(3, 0.5), np.ones(3))
    with pytest.raises(InvalidArgumentError, match="broadcast"):
        bounded_simplex_support(np.ones((2, 3)), np.zeros(4), np.ones(4))


# stance per waypoint, written out from the scenario files / generator (not read from a model)
SCHEDULES = {
    "toro_hemisphere": [0, 0, 1, 1, 2, 3, 3],
    "3": [0, 0, 1, 1, 2, 3, 3, 4, 4],
    "8": [0, 0, 1, 1, 2, 3, 3, 4, 4],
    "17": [0, 0, 1, 1, 2, 3, 3, 4, 4],
    "small": [0, 0, 1, 2],
}


def _plain_margins(scenario, schedule, V):
    """The margins' definition point by point, built from the scenario alone.

    For every Algorithm-1 point q of waypoint i (tests/_references_lp.hull_points): the reach
    violation of every contact of stance ``schedule[i]`` (m), and the rows of that stance's
    wrench polytope (a fresh ``WrenchFeasibility``, not the model's tables) at the wrench (37)
    ``[m (q - v_i) / b^2 + m g e_z; 0]`` about q, moved to the polytope's reference and
    normalized; the worst of all, minus the tolerance for the rows, plus SAFETY.
    """
    robot = scenario.robot
    checker = WrenchFeasibility(robot)
    weight = robot.mass * robot.gravity
    limit = checker.tolerance
    out = np.empty(len(V))
    for i, Q in enumerate(hull_points(scenario, V)):
        stance = scenario.stances[schedule[i]]
        contacts = list(stance.contacts)
        d = np.linalg.norm(Q[:, None, :] - np.array([c.position for c in contacts])[None], axis=2)
        low = np.array([robot.reach[c.kind][0] for c in contacts])
        high = np.array([robot.reach[c.kind][1] for c in contacts])
        worst = np.max(np.maximum(low - d, d - high))
        polytope = checker.polytope(stance)
        f = robot.mass * (Q - V[i]) * robot.gravity / robot.delta_z
        f[:, 2] += weight
        w_ref = np.hstack([f, np.cross(Q - polytope.reference, f)]) / weight
        w_ref[:, 3:] /= polytope.torque_scale
        if polytope.b.size:
            worst = max(worst, np.max(w_ref @ polytope.A.T - polytope.b) - limit)
        if polytope.e.size:
            worst = max(worst, np.max(np.abs(w_ref @ polytope.E.T - polytope.e)) - limit)
        out[i] = worst + SAFETY
    return out


def _scenario(name):
    return scenarios.scenario_from_dict(SMALL) if name == "small" else _prepared(name)[0]


@pytest.mark.parametrize("name", ["toro_hemisphere", "3", "17"])
def test_margins_equal_the_worst_point(name):
    scenario, model, certificate, rest = _prepared(name)
    rng = np.random.default_rng(1)
    for V in [rest] + [rest + rng.normal(0.0, 0.06, rest.shape) for _ in range(5)]:
        plain = _plain_margins(scenario, SCHEDULES[name], V)
        np.testing.assert_allclose(certificate.waypoint_margins(V), plain, atol=1e-9)


@pytest.mark.parametrize(
    ("name", "scales"), [("toro_hemisphere", (0.03, 0.08)), ("small", (0.02, 0.05, 0.1, 0.15))]
)
def test_margin_signs_match_the_corner_force_lp(name, scales):
    """margin_i <= 0: no point of Q_i is clearly infeasible by the LP (tests/_references_lp.py);
    margin_i > 0: some point is not clearly feasible. Schedules are written out above."""
    scenario = _scenario(name)
    certificate = FeasibilityCertificate(planning.CostModel(scenario))
    rest = planning.initial_waypoints(scenario)
    rng = np.random.default_rng(5)
    signs, decided = set(), 0
    for V in [rest] + [rest + rng.normal(0.0, s, rest.shape) for s in scales]:
        margins = certificate.waypoint_margins(V)
        verdicts = point_verdicts(scenario, V, SCHEDULES[name])
        for i, (feasible, infeasible, _) in enumerate(verdicts):
            if margins[i] <= 0.0:
                assert not infeasible.any(), (name, i, margins[i])
            else:
                assert not feasible.all(), (name, i, margins[i])
            signs.add(bool(margins[i] <= 0.0))
            decided += bool(feasible.all() or infeasible.any())
    assert signs == {True, False}
    assert decided >= 0.9 * (1 + len(scales)) * len(rest), "the LP left too many undecided"


@pytest.mark.parametrize("name", ["8", "17"])
def test_certificate_is_exactly_g_zero(name):
    scenario, model, certificate, rest = _prepared(name)
    rng = np.random.default_rng(2)
    best = robust_placement(scenario, rest, max_evaluations=300, cost_model=model).V
    scales = np.linspace(0.0, 0.08, 20)
    candidates = [rest, best] + [best + rng.normal(0.0, s, rest.shape) for s in scales]
    seen = set()
    for V in candidates:
        fractions = model.evaluate(V).feasible_fractions
        margins = certificate.waypoint_margins(V)
        np.testing.assert_array_equal(margins <= 0.0, fractions == 1.0)
        assert certificate.certify(V) == (model.cost(V) == 0.0)
        seen.add(certificate.certify(V))
    assert seen == {True, False}  # both answers were exercised


def test_certificate_agrees_with_piqp_points():
    scenario = scenarios.scenario_from_dict(SMALL)
    model = planning.CostModel(scenario)
    reference = planning.CostModel(scenario, backend="piqp")
    certificate = FeasibilityCertificate(model)
    rest = planning.initial_waypoints(scenario)
    rng = np.random.default_rng(3)
    answers = []
    for V in [rest] + [rest + rng.normal(0.0, 0.05, rest.shape) for _ in range(6)]:
        fractions = reference.evaluate(V).feasible_fractions
        np.testing.assert_array_equal(certificate.waypoint_margins(V) <= 0.0, fractions == 1.0)
        answers.append(certificate.certify(V))
    assert any(answers) and not all(answers)


def test_certificate_rejects_other_models_and_bad_v():
    scenario, model, certificate, rest = _prepared("toro_hemisphere")
    with pytest.raises(InvalidArgumentError, match="points='algorithm1'"):
        FeasibilityCertificate(planning.CostModel(scenario, backend="piqp"))
    with pytest.raises(ShapeError):
        certificate.waypoint_margins(rest[:-1])


def test_robust_placement_gets_a_margin_inside_the_box():
    scenario, model, certificate, rest = _prepared("toro_hemisphere")
    result = robust_placement(scenario, rest, region=0.2, max_evaluations=400, cost_model=model)
    assert np.all(np.abs(result.V - rest) <= 0.2 + 1e-12)
    assert np.max(result.margins) < np.max(certificate.waypoint_margins(rest))
    assert np.max(result.margins) < 0.0
    assert result.cost == 0.0 == model.cost(result.V)  # a negative margin proves g = 0
    with pytest.raises(InvalidArgumentError, match="region"):
        robust_placement(scenario, rest, region=0.0)
    with pytest.raises(InvalidArgumentError, match="max_evaluations"):
        robust_placement(scenario, rest, max_evaluations=0)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), st.floats(0.0, 0.12))
def test_certificate_matches_g_at_random_waypoints(seed, scale):
    """Property: margins <= 0 exactly where every hull point is feasible (toro_hemisphere)."""
    scenario, model, certificate, rest = _prepared("toro_hemisphere")
    V = rest + np.random.default_rng(seed).normal(0.0, scale, rest.shape)
    fractions = model.evaluate(V).feasible_fractions
    np.testing.assert_array_equal(certificate.waypoint_margins(V) <= 0.0, fractions == 1.0)


def test_stances_without_a_polytope_are_checked_point_by_point():
    scenario = scenarios.load("toro_hemisphere")
    model = planning.CostModel(scenario)
    group = len(model._stance_groups) - 1  # the last stance's hulls are partly infeasible
    stance = model._stance_groups[group][0]  # as if its polytope could not be built
    model._fused_by_stance[stance] = None
    model._fused[group] = None
    certificate = FeasibilityCertificate(model)
    rest = planning.initial_waypoints(scenario)
    rng = np.random.default_rng(4)
    answers = set()
    for V in [rest] + [rest + rng.normal(0.0, 0.04, rest.shape) for _ in range(8)]:
        fractions = model.evaluate(V).feasible_fractions
        np.testing.assert_array_equal(certificate.waypoint_margins(V) <= 0.0, fractions == 1.0)
        answers.update(bool(f == 1.0) for f in fractions[model._stance_groups[group][1]])
    assert answers == {True, False}
