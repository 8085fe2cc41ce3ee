"""Normal-force bounds from 1e3 N to 1e308 N against a corner-force LP (issue 13, bad input).

The reference is an LP written here from the contact fields only (position, rotation,
half_extents, friction, max_normal_force): one force per rectangle corner in its friction
pyramid, the sum of a contact's normal forces at most its bound, total force and moment about
the CoM equal to the required wrench. ``min t`` with ``|residual| <= t`` entry by entry
(forces over m g, torques over m g * 1 m, the metric of QP (34)) is the wrench's inf-norm
distance to the feasible set. The library (polytope and piqp paths) must call a wrench
feasible when that distance is below a tenth of its tolerance and infeasible when it is above
ten tolerances (the band between is the tolerance's own ambiguity).
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml
from scipy.optimize import linprog

from dcm_gym import planning
from dcm_gym.planning.rest import scenario_feasibility
from dcm_gym.scenarios import load, scenario_from_dict

BOUNDS = [3e2, 1e3, 1e4, 1e6, 1e9, 1e12, 1e20, 1e100, 1e308]
LP_BOUNDS = (3e2, 1e3)  # bounds that can bind here (the weight is 745 N): LP truth each
TOL = 1e-3  # WrenchFeasibility's default tolerance, in units of m g


def _toro_data() -> dict:
    from pathlib import Path

    import dcm_gym.scenarios as pkg

    path = Path(pkg.__file__).parent / "data" / "toro_hemisphere.yaml"
    return yaml.safe_load(path.read_text())


def _with_bound(bound: float | None):
    data = _toro_data()
    if bound is not None:
        data["contacts"]["c2"]["max_normal_force"] = float(bound)
    return scenario_from_dict(copy.deepcopy(data))


def _skew(a):
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def lp_distance(stance, x, wrench, weight) -> float:
    """Inf-norm distance (units m g, torques per 1 m) of a CoM wrench to the feasible set."""
    blocks, contact_of = [], []
    for k, contact in enumerate(stance):
        R = np.asarray(contact.rotation, dtype=float)
        p = np.asarray(contact.position, dtype=float)
        if contact.half_extents is None:
            corners = [np.zeros(3)]
        else:
            hx, hy = (float(h) for h in contact.half_extents)
            corners = [np.array([sx * hx, sy * hy, 0.0]) for sx in (1, -1) for sy in (1, -1)]
        for c in corners:
            arm = p + R @ c - x
            blocks.append(np.vstack([R, _skew(arm) @ R]))  # wrench about x of a local force
            contact_of.append(k)
    m = len(blocks)
    nvar = 3 * m + 1  # corner forces (local), t
    M = np.hstack(blocks) / weight  # (6, 3m), normalized units
    target = np.asarray(wrench, dtype=float) / weight
    a_ub, b_ub = [], []
    for sign in (1.0, -1.0):  # |M f - w| <= t
        rows = np.hstack([sign * M, -np.ones((6, 1))])
        a_ub.append(rows)
        b_ub.append(sign * target)
    for j in range(m):  # friction pyramid of corner j
        mu = float(stance[contact_of[j]].friction)
        for axis in (0, 1):
            for sign in (1.0, -1.0):
                row = np.zeros(nvar)
                row[3 * j + axis] = sign
                row[3 * j + 2] = -mu
                a_ub.append(row[None])
                b_ub.append(np.zeros(1))
    for k, contact in enumerate(stance):  # normal-force bound
        bound = float(contact.max_normal_force)
        if np.isfinite(bound):
            row = np.zeros(nvar)
            for j in range(m):
                if contact_of[j] == k:
                    row[3 * j + 2] = 1.0
            a_ub.append(row[None])
            b_ub.append(np.array([bound]))  # corner forces are in N
    bounds = [(None, None), (None, None), (0.0, None)] * m + [(0.0, None)]
    cost = np.zeros(nvar)
    cost[-1] = 1.0
    res = linprog(
        cost, A_ub=np.vstack(a_ub), b_ub=np.concatenate(b_ub), bounds=bounds, method="highs"
    )
    assert res.status == 0, res.message
    return float(res.fun)


def _queries(scenario, count: int, seed: int):
    """CoM points near each stance's support and wrenches of (37) with |a| up to ~0.6 g."""
    rng = np.random.default_rng(seed)
    robot = scenario.robot
    out = []
    for stance in scenario.stances:
        centre = stance.positions.mean(axis=0)
        for _ in range(count):
            x = centre + rng.uniform([-0.15, -0.15, 0.8], [0.15, 0.15, 0.95])
            acc = rng.uniform([-2.0, -2.0, -3.0], [2.0, 2.0, 6.0])
            force = robot.mass * (acc + np.array([0.0, 0.0, robot.gravity]))
            out.append((stance, x, np.concatenate([force, np.zeros(3)])))
    return out


def _classify(scenario, queries):
    weight = scenario.robot.weight
    return np.array([lp_distance(s, x, w, weight) for s, x, w in queries])


@pytest.fixture(scope="module")
def reference():
    """LP distances of the same queries without a bound and with each of LP_BOUNDS on c2."""
    free = _with_bound(None)
    queries = _queries(free, 40, seed=3)
    out = {"queries": queries, None: _classify(free, queries)}
    for bound in LP_BOUNDS:
        bounded = _with_bound(bound)
        out[bound] = _classify(bounded, [(_restance(bounded, s), x, w) for s, x, w in queries])
    return out


def _restance(scenario, stance):
    """The stance of ``scenario`` with the same contact names as ``stance``'s position."""
    for candidate in scenario.stances:
        if [tuple(c.position) for c in candidate] == [tuple(c.position) for c in stance]:
            return candidate
    raise AssertionError("stance not found")


@pytest.mark.parametrize("bound", BOUNDS)
def test_feasibility_matches_lp_for_every_bound(bound, reference):
    scenario = _with_bound(bound)
    checker = scenario_feasibility(scenario)
    queries = [(_restance(scenario, s), x, w) for s, x, w in reference["queries"]]
    # the truth: the LP with the bound; from 1e4 N up it equals the LP without the bound for
    # these wrenches (checked directly at 1e4 N and 1e308 N)
    truth = reference[bound] if bound in LP_BOUNDS else reference[None]
    if bound in (1e4, 1e308):
        np.testing.assert_allclose(_classify(scenario, queries), truth, atol=1e-9)
    clear_in = truth <= 0.1 * TOL
    clear_out = truth >= 10.0 * TOL
    assert clear_in.sum() >= 20 and clear_out.sum() >= 20
    for backend in ("polytope", "qp"):
        got = np.array(
            [
                bool(checker.dynamically_feasible_batch(x[None], s, w[None], backend=backend)[0])
                for s, x, w in queries
            ]
        )
        assert np.all(got[clear_in]), (backend, np.flatnonzero(clear_in & ~got))
        assert not np.any(got[clear_out]), (backend, np.flatnonzero(clear_out & got))


def test_the_lowest_bound_binds(reference):
    # the 300 N case must exercise the bound: wrenches feasible without it, infeasible with it
    binding = (reference[None] <= 0.1 * TOL) & (reference[3e2] >= 10.0 * TOL)
    assert binding.sum() >= 5


@pytest.mark.parametrize("bound", [1e6, 1e12, 1e20, 1e308])
def test_huge_bound_leaves_g_and_rest_vrps_unchanged(bound):
    free = _with_bound(None)
    bounded = _with_bound(bound)
    V = planning.initial_waypoints(free)
    # the same waypoints, the same g: the bound never binds for a 76 kg robot standing
    assert planning.cost(V, bounded) == planning.cost(V, free)
    assert planning.CostModel(bounded, backend="piqp").cost(V) == planning.cost(V, free)
    moved = np.linalg.norm(planning.rest_vrps(bounded) - planning.rest_vrps(free), axis=1)
    assert moved.max() < 1e-3


def test_g_of_rest_vrps_with_huge_bound_matches_lp():
    # g(V_ini) with 1e20 N on a foot (issue 13: 4.46 instead of 0.46) against the LP decision
    # of every hull point (reach limits from the robot, the same tolerance band as above)
    scenario = _with_bound(1e20)
    model = planning.CostModel(scenario)
    V = planning.initial_waypoints(scenario)
    robot = scenario.robot
    fractions = model.evaluate(V).feasible_fractions
    for i, Q in enumerate(model.hull_points(V)):
        stance = scenario.stances[int(scenario.waypoint_stances[i])]
        verdicts, sure = [], []
        for q in Q:
            dist = [np.linalg.norm(q - c.position) for c in stance]
            reach = all(
                robot.reach[c.kind][0] + 1e-9 <= d <= robot.reach[c.kind][1] - 1e-9
                for c, d in zip(stance, dist, strict=True)
            )
            force = robot.mass * (q - V[i]) / robot.b**2 + np.array([0, 0, robot.weight])
            t = lp_distance(stance, q, np.concatenate([force, np.zeros(3)]), robot.weight)
            verdicts.append(reach and t <= 0.1 * TOL)
            sure.append((not reach) or t <= 0.1 * TOL or t >= 10.0 * TOL)
        assert all(sure), f"waypoint {i}: a point in the tolerance band"
        assert fractions[i] == pytest.approx(np.mean(verdicts), abs=1e-12), i
    assert planning.cost(V, scenario) == pytest.approx(planning.cost(V, _with_bound(None)))


def test_shipped_scene_loads_unchanged():
    # sanity: the toro data read here is the shipped scenario
    assert _with_bound(None).n_waypoints == load("toro_hemisphere").n_waypoints
