"""Rest VRPs (36) with the strictly convex distribution (34'): exact, unique and fast (issue 11).

The reference objective is written here from the contact fields and the documented weights
only: the contact wrenches are nonnegative combinations of the corner pyramid edges
``(+-mu, +-mu, 1)`` at the rectangle corners ``(+-hx, +-hy)``, so for a fixed CoM x the
distribution problem (34') is a nonnegative least-squares problem (``scipy.optimize.nnls`` and
the bounded-variable least squares of ``lsq_linear``, active-set methods sharing nothing with
piqp), and (36) is its optimal value plus the height
and reach terms. Nelder-Mead over x on that value is the reference rest VRP.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
from scipy.optimize import lsq_linear, minimize, nnls

from dcm_gym import planning, scenarios

# RestWeights defaults (documented in dcm_gym.planning.rest), restated for the reference
Q_D, Q_T, Q_N, Q_TAU, Q_Z, Q_R = 1e3, 1.0, 0.1, 1.0, 1.0, 1e3
L_TAU, L_Z, MARGIN = 0.1, 0.1, 0.02


def _skew(a):
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


class Reference:
    """(36) with the distribution (34') for one stance, from the contact fields."""

    def __init__(self, stance, robot):
        self.robot = robot
        self.weight = robot.mass * robot.gravity
        self.cols = []  # (R, p, local force g, local torque c x g, contact index)
        for k, contact in enumerate(stance):
            mu = float(contact.friction)
            if contact.half_extents is None:
                corners = [np.zeros(3)]
            else:
                hx, hy = (float(h) for h in contact.half_extents)
                corners = [np.array([sx * hx, sy * hy, 0.0]) for sx in (1, -1) for sy in (1, -1)]
            R = np.asarray(contact.rotation, dtype=float)
            p = np.asarray(contact.position, dtype=float)
            for c in corners:
                for ex, ey in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
                    g = np.array([ex * mu, ey * mu, 1.0])
                    self.cols.append((R, p, g, np.cross(c, g), k))
        self.k = len(stance)
        feet = [c.position[2] for c in stance if c.kind == "foot"]
        heights = feet if feet else [c.position[2] for c in stance]
        self.z_ref = float(np.mean(heights)) + robot.delta_z
        self.positions = [np.asarray(c.position, dtype=float) for c in stance]
        self.limits = [robot.reach[c.kind] for c in stance]
        feet_xy = [c.position for c in stance if c.kind == "foot"]
        start = np.mean(feet_xy if feet_xy else [c.position for c in stance], axis=0)
        start[2] = self.z_ref
        self.start = start

    def value(self, x) -> float:
        x = np.asarray(x, dtype=float)
        rows = 6 + 6 * self.k
        A = np.zeros((rows, len(self.cols)))
        for j, (R, p, g, t, k) in enumerate(self.cols):
            f = R @ g
            A[0:3, j] = np.sqrt(Q_D) * f
            A[3:6, j] = np.sqrt(Q_D) * (R @ t + _skew(p - x) @ f) / L_TAU
            base = 6 + 6 * k
            A[base : base + 2, j] = np.sqrt(Q_T) * g[:2]
            A[base + 2, j] = np.sqrt(Q_N) * g[2]
            A[base + 3 : base + 6, j] = np.sqrt(Q_TAU) * t / L_TAU
        b = np.zeros(rows)
        b[2] = np.sqrt(Q_D)  # the weight, in units of m g
        # two active-set solvers; the residual is recomputed from each (clipped) solution,
        # since scipy 1.17's nnls can report a residual below that of its own solution
        candidates = [nnls(A, b, maxiter=50 * A.shape[1])[0]]
        candidates.append(lsq_linear(A, b, bounds=(0.0, np.inf), method="bvls", tol=1e-15).x)
        value = min(float(np.sum((A @ np.maximum(mu, 0.0) - b) ** 2)) for mu in candidates)
        value += Q_Z * ((x[2] - self.z_ref) / L_Z) ** 2
        for p, (low, high) in zip(self.positions, self.limits, strict=True):
            d = np.linalg.norm(x - p)
            excess = max(0.0, low + MARGIN - d) ** 2 + max(0.0, d - high + MARGIN) ** 2
            value += Q_R * excess / L_Z**2
        return float(value)

    def argmin(self, start=None):
        x0 = self.start if start is None else np.asarray(start, dtype=float)
        simplex = np.vstack([x0, x0 + 0.03 * np.eye(3)])
        res = minimize(
            self.value,
            x0,
            method="Nelder-Mead",
            options={"initial_simplex": simplex, "xatol": 1e-9, "fatol": 1e-16, "maxfev": 6000},
        )
        return res.x, float(res.fun)


def _scene(name):
    if name.startswith("generate-"):
        return scenarios.generate(int(name.split("-")[1]))
    return scenarios.load(name)


# toro: the paper's case; wall_support: tilted hands on walls; generate-205: a stance whose
# rest VRP sits on a reach limit; random-3: a generated training scene
SCENES = ["toro_hemisphere", "wall_support", "generate-205", "random-3"]


@pytest.mark.parametrize("name", SCENES)
def test_rest_vrps_minimize_the_reference_objective(name):
    scenario = _scene(name)
    result = planning.solve_rest_vrps(scenario)
    for k, stance in enumerate(scenario.stances):
        ref = Reference(stance, scenario.robot)
        x_ref, f_ref = ref.argmin()
        ours = ref.value(result.vrps[k])
        # never worse than the reference search, and at the same point
        assert ours <= f_ref + 1e-9 * max(1.0, f_ref), (k, ours, f_ref)
        assert np.linalg.norm(result.vrps[k] - x_ref) < 1e-4, (k, result.vrps[k], x_ref)
        # the reported objective is (36) at the rest VRP
        assert result.objective[k] == pytest.approx(ours, rel=1e-6, abs=1e-12)


def test_rest_objective_is_the_reference_value():
    scenario = scenarios.load("wall_support")
    checker = planning.scenario_feasibility(scenario)
    rng = np.random.default_rng(5)
    for stance in scenario.stances:
        ref = Reference(stance, scenario.robot)
        for _ in range(4):
            x = ref.start + rng.uniform(-0.15, 0.15, 3)
            expected = ref.value(x)
            got = planning.rest_objective(x, stance, checker)
            assert got == pytest.approx(expected, rel=1e-6, abs=1e-10)


def test_two_flat_feet_rest_above_their_midpoint():
    # symmetry: equal feet, equal loads, CoM above the midpoint at the CoM height dz
    scenario = scenarios.load("flat_walk")
    v = planning.rest_vrps(scenario)
    for k, stance in enumerate(scenario.stances):
        if len(stance) == 2:
            mid = stance.positions.mean(axis=0) + np.array([0.0, 0.0, scenario.robot.delta_z])
            np.testing.assert_allclose(v[k], mid, atol=1e-6)


def _toro_with_bound(bound):
    data = scenarios.scenario_to_dict(scenarios.load("toro_hemisphere"))
    data = copy.deepcopy(data)
    if bound is not None:
        data["contacts"]["c2"]["max_normal_force"] = float(bound)
    return scenarios.scenario_from_dict(data)


@pytest.mark.parametrize("bound", [600.0, 1e6, 1e12])
def test_non_binding_bound_moves_rest_vrps_less_than_a_millimetre(bound):
    # 600 N: a real budget row (the unbounded distribution loads c2 with at most ~373 N at
    # the rest VRPs); 1e6 N moved them 3.9 cm and 1e12 N 17.5 cm with the old objective
    free = planning.solve_rest_vrps(_toro_with_bound(None))
    bounded = planning.solve_rest_vrps(_toro_with_bound(bound))
    moved = np.linalg.norm(bounded.vrps - free.vrps, axis=1)
    assert moved.max() < 1e-3, moved
    np.testing.assert_allclose(bounded.objective, free.objective, rtol=1e-6, atol=1e-12)
    scenario = _toro_with_bound(None)
    V = planning.initial_waypoints(scenario)
    assert planning.cost(planning.initial_waypoints(_toro_with_bound(bound)), scenario) == (
        planning.cost(V, scenario)
    )


def test_few_qp_solves_per_stance():
    # Nelder-Mead took 80-200 objective evaluations (one QP each) per stance
    for name in ("toro_hemisphere", "flat_walk", "wall_support"):
        result = planning.solve_rest_vrps(scenarios.load(name))
        assert result.evaluations.max() <= 12, (name, result.evaluations)
