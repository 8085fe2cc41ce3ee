"""The pruned g(V) path, ``evaluate_many`` and the batched Nelder-Mead keep every decision.

Truths used here:

- g(V) of the default model (pruning + per-point test of the open rows) against the unpruned
  per-stance reference ``CostModel(backend="polytope")``, which sends every Algorithm-1 point
  through ``WrenchFeasibility.feasible_batch`` (kinematic norms and ``WrenchPolytope.contains``,
  another code path), on shipped and generated scenes and random V; and against one piqp QP
  (34) per point on a scene where the pruning settles whole hulls both ways;
- ``evaluate_many`` against k ``evaluate`` calls (exact equality);
- ``nelder_mead_steps`` (batched initial simplex and shrink) against
  ``scipy.optimize.minimize(method="Nelder-Mead")``: the same evaluated points in the same
  order, the same iterates, result and stop message.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from dcm_gym import planning, scenarios
from dcm_gym.planning.costmodel import CostModel
from dcm_gym.planning.optimize import fminsearch_simplex, nelder_mead_steps
from dcm_gym.scenarios import generator

SHIPPED = ["toro_hemisphere", "flat_walk", "stairs_up", "wall_support"]


def _scene(name):
    if name.startswith("random-"):
        return generator.generate(int(name.split("-")[1]))
    return scenarios.load(name)


def _waypoint_sets(scenario, seed, count=6):
    V0 = planning.initial_waypoints(scenario)
    rng = np.random.default_rng(seed)
    scales = [0.0, 0.01, 0.03, 0.06, 0.12, 0.25]
    return [V0 + rng.normal(0.0, scales[k % len(scales)], V0.shape) for k in range(count)]


class _Outcomes:
    """Counts how the pruning settled each (V, waypoint): all pass, all fail, per point."""

    def __init__(self, monkeypatch):
        self.counts = {"all pass": 0, "all fail": 0, "per point": 0}
        original = CostModel._prune

        def prune(model, Ps):
            pruned = original(model, Ps)
            status = pruned["status"]
            self.counts["all pass"] += int(np.sum(status == 1))
            self.counts["all fail"] += int(np.sum(status == 0))
            self.counts["per point"] += int(np.sum(status == -1))
            return pruned

        monkeypatch.setattr(CostModel, "_prune", prune)


@pytest.mark.parametrize("name", SHIPPED + [f"random-{s}" for s in range(8)])
def test_pruned_g_equals_the_unpruned_per_point_reference(name, monkeypatch):
    outcomes = _Outcomes(monkeypatch)
    scenario = _scene(name)
    fast = CostModel(scenario)
    reference = CostModel(scenario, backend="polytope")
    for V in _waypoint_sets(scenario, seed=len(name)):
        a, b = fast.evaluate(V), reference.evaluate(V)
        np.testing.assert_array_equal(a.feasible_fractions, b.feasible_fractions)
        assert a.cost == b.cost
    assert outcomes.counts["per point"] > 0


def test_every_pruning_outcome_is_exercised(monkeypatch):
    outcomes = _Outcomes(monkeypatch)
    for name in ["flat_walk", "stairs_up", "random-0", "random-3"]:
        scenario = _scene(name)
        fast, reference = CostModel(scenario), CostModel(scenario, backend="polytope")
        for V in _waypoint_sets(scenario, seed=7, count=6):
            assert fast.cost(V) == reference.cost(V)
    assert min(outcomes.counts.values()) > 0, outcomes.counts


def test_pruned_g_equals_piqp_per_point():
    # one piqp QP (34) per point, the paper's way; toro_hemisphere has hulls settled as all
    # feasible, all infeasible and split, depending on V
    scenario = scenarios.load("toro_hemisphere")
    fast = CostModel(scenario)
    piqp = CostModel(scenario, backend="piqp")
    V0 = planning.initial_waypoints(scenario)
    for V in (V0, V0 + np.array([0.04, -0.03, 0.02])):
        a, b = fast.evaluate(V), piqp.evaluate(V)
        # identical decisions away from the QP's tolerance band (as in test_planning.py)
        np.testing.assert_allclose(a.feasible_fractions, b.feasible_fractions, atol=0.01)


def test_pruning_tests_few_points_on_flat_walk(monkeypatch):
    # the speed of the 11-waypoint scenes comes from settling most hulls without their points
    scenario = scenarios.load("flat_walk")
    model = CostModel(scenario)
    tested = []
    original = CostModel._count_points

    def count(self, P, i, *args):
        tested.append(int(self._n_points[i]))
        return original(self, P, i, *args)

    monkeypatch.setattr(CostModel, "_count_points", count)
    model.cost(planning.initial_waypoints(scenario))
    assert sum(tested) < 0.5 * model._n_points.sum()


@pytest.mark.parametrize("name", ["toro_hemisphere", "stairs_up", "random-2"])
def test_evaluate_many_equals_evaluate(name):
    scenario = _scene(name)
    model = CostModel(scenario)
    Vs = np.array(_waypoint_sets(scenario, seed=3, count=9))
    many = model.evaluate_many(Vs)
    assert len(many) == len(Vs)
    for V, b in zip(Vs, many, strict=True):
        single = model.evaluate(V)
        assert b.cost == single.cost
        np.testing.assert_array_equal(b.feasible_fractions, single.feasible_fractions)
        np.testing.assert_array_equal(b.n_points, single.n_points)
    np.testing.assert_array_equal(model.cost_many(Vs), [b.cost for b in many])
    assert model.evaluate_many(np.zeros((0, scenario.n_waypoints, 3))) == []


def test_evaluate_many_other_models_and_bad_input():
    scenario = scenarios.load("toro_hemisphere")
    Vs = np.array(_waypoint_sets(scenario, seed=5, count=3))
    model = CostModel(scenario, backend="polytope")
    assert [b.cost for b in model.evaluate_many(Vs)] == [model.cost(V) for V in Vs]
    from dcm_gym.errors import NonFiniteError, ShapeError

    with pytest.raises(ShapeError, match="Vs"):
        model.evaluate_many(Vs[:, :3])
    bad = Vs.copy()
    bad[1, 2, 0] = np.nan
    with pytest.raises(NonFiniteError, match="Vs"):
        model.evaluate_many(bad)


class _Recorder:
    def __init__(self, model, shape):
        self.model, self.shape, self.points = model, shape, []

    def one(self, x):
        self.points.append(np.array(x))
        return self.model.cost(x.reshape(self.shape))

    def many(self, X):
        self.points.extend(np.array(X))
        return self.model.cost_many(X.reshape((-1, *self.shape)))


@pytest.mark.parametrize(
    ("name", "iterations", "adaptive", "max_evaluations"),
    [
        ("toro_hemisphere", 120, False, 10**6),  # many shrink steps (g is piecewise constant)
        ("toro_hemisphere", 60, True, 10**6),
        ("toro_hemisphere", 100, False, 500),  # the budget runs out inside a shrink batch
        ("flat_walk", 40, False, 10**6),
    ],
)
def test_batched_nelder_mead_equals_scipy(name, iterations, adaptive, max_evaluations):
    scenario = scenarios.load(name)
    model = planning.cost_model(scenario)
    V0 = planning.initial_waypoints(scenario)
    simplex = fminsearch_simplex(V0.ravel(), 0.05)
    ours, theirs = _Recorder(model, V0.shape), _Recorder(model, V0.shape)
    result = nelder_mead_steps(
        ours.one,
        simplex,
        function_many=ours.many,
        max_iterations=iterations,
        max_evaluations=max_evaluations,
        xatol=0.0,
        fatol=0.0,
        adaptive=adaptive,
    )
    reference = minimize(
        theirs.one,
        V0.ravel(),
        method="Nelder-Mead",
        options={
            "maxiter": iterations,
            "maxfev": max_evaluations,
            "initial_simplex": simplex,
            "xatol": 0.0,
            "fatol": 0.0,
            "adaptive": adaptive,
        },
    )
    assert len(ours.points) == len(theirs.points) == result["nfev"] == reference.nfev
    np.testing.assert_array_equal(np.array(ours.points), np.array(theirs.points))
    np.testing.assert_array_equal(result["x"], reference.x)
    np.testing.assert_array_equal(result["simplex"], reference.final_simplex[0])
    assert result["nit"] == reference.nit
    assert result["message"] == reference.message
    if max_evaluations < 10**6:
        assert reference.nfev == max_evaluations
    if name == "toro_hemisphere" and not adaptive:
        # the shrink batches were exercised: more evaluations than 2 per iteration
        assert result["nfev"] > 3 * iterations


def test_nelder_mead_and_cmaes_results_unchanged_by_batching():
    # the same optimizers through a plain .cost object (no evaluate_many): identical results
    scenario = scenarios.load("toro_hemisphere")
    model = planning.cost_model(scenario)

    class Plain:
        def cost(self, V):
            return model.cost(V)

    for run in (planning.nelder_mead, planning.cmaes):
        kwargs = {"stop_at_zero": False} if run is planning.nelder_mead else {}
        batched = run(scenario, max_iterations=30, cost_model=model, **kwargs)
        plain = run(scenario, max_iterations=30, cost_model=Plain(), **kwargs)
        np.testing.assert_array_equal(batched.V, plain.V)
        np.testing.assert_array_equal(batched.history, plain.history)
        assert batched.evaluations == plain.evaluations


def test_pickled_model_gives_the_same_g():
    import pickle

    scenario = scenarios.load("flat_walk")
    model = CostModel(scenario)
    Vs = np.array(_waypoint_sets(scenario, seed=9, count=4))
    before = model.cost_many(Vs)
    data = pickle.dumps(model)
    assert len(data) < 1.5 * sum(o.nbytes for o in model._vertices_T)  # vertices stored once
    clone = pickle.loads(data)
    assert clone.vertices[3].base is clone._vertices_T[3]  # one copy of the vertices
    np.testing.assert_array_equal(clone.cost_many(Vs), before)
    np.testing.assert_array_equal([clone.cost(V) for V in Vs], before)
