"""The shortcuts of the fast scene preparation (issue 11), each against an independent truth.

- Wrench polytopes read Qhull's merged facets directly: the reference is scipy's public
  ``ConvexHull`` (triangulated output) with its facet equations de-duplicated by
  ``np.unique``, as the preparation did before, and every facet must support all points.
- Repeated facet rows are removed with a sort key: the reference is ``np.unique(axis=0)``.
- The Gauss-Newton QPs of the rest VRPs (36) are solved by a checked active-set method: the
  references are piqp's solution of the same QP and the optimality conditions verified here
  with a bounded least-squares fit of the multipliers (``scipy.optimize.lsq_linear``).
"""

from __future__ import annotations

import numpy as np
import piqp
import pytest
from scipy.optimize import lsq_linear
from scipy.spatial import ConvexHull

from dcm_gym import planning, scenarios
from dcm_gym.contacts import polytope
from dcm_gym.contacts.qp import stance_generators
from dcm_gym.planning import rest
from dcm_gym.planning import rest_problem as rest_problem_module
from dcm_gym.planning.rest_problem import RestProblem
from dcm_gym.planning.rest_qp import solve_active_set


def _scene(name):
    if name.startswith("generate-"):
        return scenarios.generate(int(name.split("-")[1]))
    return scenarios.load(name)


SCENES = ["toro_hemisphere", "wall_support", "stairs_up", "generate-205", "generate-5004"]


# --------------------------------------------------------------------------- polytope facets


def _cross_section(stance):
    """Unit generators about the stance centre, and their cross-section points (or None)."""
    forces, torques, _ = stance_generators(stance)
    reference = stance.positions.mean(axis=0)
    torques = torques - np.cross(reference, forces.T).T
    gens = np.vstack([forces, torques]).T
    gens = gens / np.linalg.norm(gens, axis=1, keepdims=True)
    c = polytope._pointing_direction(gens)
    if c is None:
        return gens, None
    q, _ = np.linalg.qr(np.column_stack([c, np.eye(6)]))  # any basis orthogonal to c
    basis = q[:, 1:]
    return gens, (gens @ basis) / (gens @ c)[:, None]


def _reference_facets(points):
    """scipy's public ConvexHull: triangulated facets, de-duplicated as sets of equations."""
    eq = ConvexHull(points).equations
    _, idx = np.unique(np.round(eq, 9), axis=0, return_index=True)
    return eq[np.sort(idx)]


def _same_rows(a, b, tol):
    if a.shape != b.shape:
        return False
    dist = np.max(np.abs(a[:, None, :] - b[None, :, :]), axis=2)
    return bool(np.all(dist.min(axis=1) <= tol) and np.all(dist.min(axis=0) <= tol))


@pytest.mark.parametrize("name", SCENES + ["generate-5000", "generate-5001"])
def test_merged_facets_are_the_triangulated_hulls_facets(name):
    checked = 0
    for stance in _scene(name).stances:
        _, points = _cross_section(stance)
        if points is None:
            continue
        ours = polytope._facet_equations(points)
        ref = _reference_facets(points)
        assert _same_rows(ours, ref, 1e-12), (name, ours.shape, ref.shape)
        # each row is a facet: unit normal, every point inside, at least 5 points on it
        values = points @ ours[:, :-1].T + ours[:, -1]
        np.testing.assert_allclose(np.linalg.norm(ours[:, :-1], axis=1), 1.0, atol=1e-12)
        assert values.max() <= 1e-10
        assert np.all(np.sum(values > -1e-9, axis=0) >= points.shape[1])
        checked += 1
    assert checked > 0


@pytest.mark.parametrize("name", ["wall_support", "generate-5002"])
def test_polytope_rows_equal_those_of_the_triangulated_hull(name):
    # the whole WrenchPolytope: its rows are the reference hull's facets mapped to the cone
    scenario = _scene(name)
    checked = 0
    for stance in scenario.stances:
        gens, points = _cross_section(stance)
        if points is None:
            continue  # an unpointed cone: tests below
        checked += 1
        poly = polytope.WrenchPolytope(stance, scenario.robot.weight)
        # cone rows a . w <= 0: a is orthogonal to the facet's generators and
        # nonpositive on all; compare with the reference facets moved the same way
        c = polytope._pointing_direction(gens)
        q, _ = np.linalg.qr(np.column_stack([c, np.eye(6)]))
        eq = _reference_facets(points)
        normals = eq[:, :-1] @ q[:, 1:].T + eq[:, -1:] * c
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        assert _same_rows(poly.A, normals, 1e-9)
        assert np.all(poly.b == 0.0) and poly.E.shape[0] == 0
        assert np.max(gens @ poly.A.T) <= 1e-9
    assert checked >= 2, f"{name}: {checked} pointed stances compared"


def _numpy_unique_rows(rows, decimals=9):
    if rows.shape[0] == 0:
        return rows
    _, idx = np.unique(np.round(rows, decimals), axis=0, return_index=True)
    return rows[np.sort(idx)]


def _row_cases(seed, count=400):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        n, d = int(rng.integers(1, 40)), int(rng.integers(1, 7))
        base = rng.integers(-2, 3, (int(rng.integers(1, 6)), d)) * rng.choice([1.0, 0.5, 1e-10])
        rows = base[rng.integers(0, len(base), n)]
        rows = rows + rng.choice([0.0, 1e-13, -1e-13, 3e-10], (n, d))
        rows[rng.random((n, d)) < 0.2] *= -0.0
        yield rows
        yield rng.normal(size=(n, d))  # distinct rows: the sort-key shortcut


def test_unique_rows_match_numpy_unique():
    for rows in _row_cases(0):
        ours = polytope._unique_rows(rows)
        np.testing.assert_array_equal(ours, _numpy_unique_rows(rows))


def test_unique_rows_with_colliding_keys(monkeypatch):
    # a key on the first column only: different rows share keys, the full sort decides
    key = np.zeros_like(polytope._ROW_KEY)
    key[0] = 1.0
    monkeypatch.setattr(polytope, "_ROW_KEY", key)
    for rows in _row_cases(1):
        rows = np.round(rows * 3.0) / 3.0  # many equal first columns
        np.testing.assert_array_equal(polytope._unique_rows(rows), _numpy_unique_rows(rows))


# --------------------------------------------------------------------------- active-set QPs


def _piqp(p, c, g, h, a=None, b=None):
    solver = piqp.DenseSolver()
    solver.settings.verbose = False
    solver.settings.eps_abs = 1e-12
    solver.settings.eps_rel = 1e-12
    solver.settings.max_iter = 500
    kwargs = {} if a is None else {"A": np.asfortranarray(a), "b": b}
    solver.setup(np.asfortranarray(p), c, G=np.asfortranarray(g), h_u=h, **kwargs)
    assert solver.solve() == piqp.PIQP_SOLVED
    return np.asarray(solver.result.x, dtype=float)


def _kkt_residual(p, c, g, h, a, b, z):
    """Largest violation of the QP's optimality conditions at z, multipliers fitted here.

    Rows within 1e-9 of their bound may carry a multiplier >= 0, the equality rows a free
    one: a bounded least-squares fit (``lsq_linear``, bvls) of ``-(p z + c)`` by their
    normals; its residual is the stationarity error. Returns max(primal violation,
    stationarity error).
    """
    active = np.flatnonzero(g @ z - h >= -1e-9)
    matrix = g[active].T
    low = np.zeros(active.size)
    if a is not None:
        matrix = np.hstack([matrix, a.T])
        low = np.concatenate([low, np.full(a.shape[0], -np.inf)])
    gradient = p @ z + c
    if matrix.shape[1]:
        fit = lsq_linear(matrix, -gradient, bounds=(low, np.inf), method="bvls", tol=1e-15)
        stationarity = float(np.linalg.norm(matrix @ fit.x + gradient))
    else:
        stationarity = float(np.linalg.norm(gradient))
    primal = max(float(np.max(g @ z - h)), 0.0)
    if a is not None:
        primal = max(primal, float(np.max(np.abs(a @ z - b))))
    return max(primal, stationarity)


def _random_qp(rng):
    n = int(rng.integers(3, 25))
    m = int(rng.integers(1, 3 * n))
    q = int(rng.integers(0, 3)) if n > 4 else 0
    root = rng.normal(size=(n + 2, n))
    p = root.T @ root + rng.uniform(1e-3, 1.0) * np.eye(n)
    c = rng.normal(size=n) * rng.choice([1.0, 100.0])
    g = rng.normal(size=(m, n))
    x0 = rng.normal(size=n)  # a point satisfying every row: the QP is feasible
    h = g @ x0 + rng.exponential(1.0, m) * rng.choice([0.0, 1.0], m, p=[0.3, 0.7])
    a = rng.normal(size=(q, n)) if q else None
    b = a @ x0 if q else None
    return p, c, g, h, a, b


def test_active_set_solves_random_qps_exactly():
    rng = np.random.default_rng(11)
    solved = 0
    for _ in range(300):
        p, c, g, h, a, b = _random_qp(rng)
        found = solve_active_set(p, c, g, h, a, b, max_changes=40)
        if found is None:
            continue
        z, active = found
        solved += 1
        assert _kkt_residual(p, c, g, h, a, b, z) <= 1e-8 * max(1.0, np.abs(c).max())
        ref = _piqp(p, c, g, h, a, b)
        np.testing.assert_allclose(z, ref, atol=1e-6 * max(1.0, np.abs(ref).max()))
        assert np.all(np.abs(g[active] @ z - h[active]) <= 1e-9)
    assert solved >= 240  # a fallback, not the rule


def test_active_set_from_a_wrong_working_set():
    # a guess of the wrong rows (all, or random ones) still ends at the minimizer or at None
    rng = np.random.default_rng(12)
    tried = solved = 0
    for _ in range(200):
        p, c, g, h, a, b = _random_qp(rng)
        ref = _piqp(p, c, g, h, a, b)
        guesses = [np.arange(min(g.shape[0], p.shape[0] - (0 if a is None else a.shape[0])))]
        guesses.append(rng.choice(g.shape[0], size=min(3, g.shape[0]), replace=False))
        for guess in guesses:
            found = solve_active_set(p, c, g, h, a, b, working=guess, max_changes=40)
            tried += 1
            if found is None:
                continue  # None is allowed (piqp takes over); a wrong answer is not
            solved += 1
            np.testing.assert_allclose(found[0], ref, atol=1e-6 * max(1.0, np.abs(ref).max()))
    assert solved >= tried // 2, f"only {solved} of {tried} wrong-start solves ended at a point"


def test_active_set_refuses_an_infeasible_qp():
    # x <= -1 and -x <= -1 (x >= 1): no KKT point exists, the solver must not return one
    p, c = np.eye(1), np.zeros(1)
    g, h = np.array([[1.0], [-1.0]]), np.array([-1.0, -1.0])
    assert solve_active_set(p, c, g, h, max_changes=20) is None


def _step_cases(name, rng):
    """(problem, x0, w0, radius, force0) on the Gauss-Newton path of each stance and off it."""
    scenario = _scene(name)
    robot = scenario.robot
    weights = rest.RestWeights()
    weight_force = np.array([0.0, 0.0, 1.0])  # the first step's torque linearization
    for stance in scenario.stances:
        start = rest._start_point(stance, robot.delta_z)
        problem = RestProblem(stance, robot, weights, float(start[2]))
        x, w = problem.solve(start)
        yield problem, start, np.zeros(problem.nw), 0.5, weight_force  # the first step
        yield problem, x, w, 0.5, None  # at the rest VRP
        yield problem, x + rng.uniform(-0.05, 0.05, 3), w, 0.5, None
        yield problem, x + rng.uniform(-0.3, 0.3, 3), 0.5 * w, 1e-3, None  # a binding radius


@pytest.mark.parametrize("name", SCENES)
def test_rest_steps_are_the_qp_minimizers(name, monkeypatch):
    # each step QP, captured on its way to the solver: the active-set answer satisfies the
    # QP's optimality conditions (checked here) and is at least as good as piqp's
    captured = []

    def capture(p, c, g, h, a=None, b=None, working=None, max_changes=12):
        found = solve_active_set(p, c, g, h, a, b, working, max_changes)
        captured.append(((p, c, g, h, a, b), found))
        return found

    monkeypatch.setattr(rest_problem_module, "solve_active_set", capture)
    rng = np.random.default_rng(7)
    checked = 0
    for i, (problem, x0, w0, radius, force0) in enumerate(_step_cases(name, rng)):
        problem._working = None
        captured.clear()
        w, dx = problem.step(x0, w0, radius, force0)
        (qp, found) = captured[-1]
        if found is None:
            assert i % 4 >= 2, (name, i)  # off the search path piqp may take over
            continue
        checked += 1
        p, c, g, h, a, b = qp
        z = found[0]
        np.testing.assert_allclose(np.concatenate([w - w0, dx]), z[: problem.nw + 3], atol=1e-14)
        scale = max(1.0, float(np.abs(c).max()))
        assert _kkt_residual(p, c, g, h, a, b, z) <= 1e-9 * scale, (name, i)
        ref = _piqp(p, c, g, h, a, b)
        value, value_ref = 0.5 * z @ p @ z + c @ z, 0.5 * ref @ p @ ref + c @ ref
        assert value <= value_ref + 1e-12 * scale * max(1.0, abs(value_ref)), (name, i)
        np.testing.assert_allclose(z, ref, atol=1e-4)  # piqp's own accuracy is ~1e-7..1e-5
    stances = len(_scene(name).stances)
    assert checked >= 2 * stances, f"{name}: {checked} of {4 * stances} step QPs checked"


@pytest.mark.parametrize("name", SCENES)
def test_rest_vrps_equal_the_piqp_path(name, monkeypatch):
    scenario = _scene(name)
    fast = planning.solve_rest_vrps(scenario)
    monkeypatch.setattr(rest_problem_module, "solve_active_set", lambda *args, **kw: None)
    ref = planning.solve_rest_vrps(_scene(name))
    np.testing.assert_allclose(fast.vrps, ref.vrps, atol=1e-6)
    np.testing.assert_allclose(fast.objective, ref.objective, rtol=1e-6, atol=1e-12)
    np.testing.assert_array_equal(fast.feasible, ref.feasible)


@pytest.mark.parametrize("name", ["wall_support", "generate-5002"])
def test_newton_step_model_is_the_second_order_expansion(name, monkeypatch):
    # the step QP's objective (times 2: (36) is twice the model) against the exact objective
    # of (36) along a direction: its error shrinks like t^3 with the exact Hessian (Newton),
    # like t^2 without it (Gauss-Newton)
    captured = []

    def capture(p, c, g, h, a=None, b=None, working=None, max_changes=12):
        captured.append((p.copy(), c.copy()))
        return solve_active_set(p, c, g, h, a, b, working, max_changes)

    monkeypatch.setattr(rest_problem_module, "solve_active_set", capture)
    scenario = _scene(name)
    robot = scenario.robot
    rng = np.random.default_rng(3)
    for stance in scenario.stances[1:3]:
        start = rest._start_point(stance, robot.delta_z)
        problem = RestProblem(stance, robot, rest.RestWeights(), float(start[2]))
        x, w = problem.solve(start)
        x0, w0 = x + rng.uniform(-0.03, 0.03, 3), 1.2 * w  # off the solution, residual != 0
        direction = rng.normal(size=problem.nw + 3)
        errors = {}
        for newton in (True, False):
            captured.clear()
            problem.step(x0, w0, 0.5, newton=newton)
            p, c = captured[0]  # the step's first QP (a non-convex Newton model is retried)
            value = problem.objective(x0, w0)
            errs = []
            for t in (2e-3, 1e-3):
                z = np.zeros(problem.nvar)
                z[: problem.nw + 3] = t * direction
                model = value + z @ p @ z + 2.0 * c @ z
                exact = problem.objective(x0 + z[problem.nw :][:3], w0 + z[: problem.nw])
                errs.append(abs(exact - model))
            errors[newton] = errs
        assert errors[True][0] / errors[True][1] > 6.0, errors  # ~8: third order
        assert errors[False][0] / errors[False][1] < 5.0, errors  # ~4: second order
        assert errors[True][1] < errors[False][1]


def test_a_non_convex_newton_model_falls_back_to_gauss_newton(monkeypatch):
    # far from the solution (20 % too much force) Newton's model is not convex: the step is
    # then the Gauss-Newton QP's minimizer (never an indefinite QP handed to a solver)
    captured = []

    def capture(p, c, g, h, a=None, b=None, working=None, max_changes=12):
        captured.append(p.copy())
        return solve_active_set(p, c, g, h, a, b, working, max_changes)

    monkeypatch.setattr(rest_problem_module, "solve_active_set", capture)
    scenario = _scene("wall_support")
    robot = scenario.robot
    seen = 0
    for stance in scenario.stances:
        start = rest._start_point(stance, robot.delta_z)
        problem = RestProblem(stance, robot, rest.RestWeights(), float(start[2]))
        x, w = problem.solve(start)
        captured.clear()
        w_newton, dx_newton = problem.step(x + 0.03, 1.2 * w, 0.5, newton=True)
        if np.linalg.eigvalsh(captured[0]).min() >= 0.0:
            continue
        seen += 1
        assert len(captured) == 2  # retried with the Gauss-Newton model
        w_gauss, dx_gauss = problem.step(x + 0.03, 1.2 * w, 0.5, newton=False)
        np.testing.assert_allclose(w_newton, w_gauss, atol=1e-12)
        np.testing.assert_allclose(dx_newton, dx_gauss, atol=1e-12)
    assert seen > 0


# --------------------------------------------------------------------------- cones = everything


def _unpointed_stances():
    """Stances of generated scenes whose wrench cone is not pointed (opposing wall hands)."""
    out = []
    for seed in (5000, 5028):
        for stance in scenarios.generate(seed).stances:
            gens, points = _cross_section(stance)
            if points is None:
                out.append(stance)
    return out


def test_whole_space_cones_admit_every_wrench_by_the_lp():
    from dcm_gym.contacts import RobotModel
    from tests._references_lp import wrench_distance

    stances = _unpointed_stances()
    assert len(stances) >= 4
    weight = RobotModel().weight
    rng = np.random.default_rng(21)
    for stance in stances:
        poly = polytope.WrenchPolytope(stance, weight)
        assert poly.A.shape[0] == 0 and poly.E.shape[0] == 0  # certified: no row at all
        # the corner-force LP: any wrench, at any CoM, up to 3 m g and 3 m g m
        x = stance.positions.mean(axis=0) + rng.uniform(-0.5, 0.5, (30, 3))
        w = rng.uniform(-3.0, 3.0, (30, 6)) * weight
        assert np.all(wrench_distance(stance, x, w, weight) <= 1e-6 * weight)


def _squeeze(foot_x):
    """Two point hands squeezing a bar along y, a point foot at (foot_x, 0, 0) (mu 0.2)."""
    from dcm_gym.contacts import Contact, Stance

    return Stance(
        [
            Contact.from_normal([0.3, 0.3, 1.0], [0, -1, 0], friction=0.6, kind="hand"),
            Contact.from_normal([0.3, -0.3, 1.0], [0, 1, 0], friction=0.6, kind="hand"),
            Contact([foot_x, 0.0, 0.0], np.eye(3), friction=0.2),
        ]
    )


def test_a_synthetic_whole_space_cone_by_the_lp():
    # the foot under the bar: any wrench (the hands squeeze, the foot's force turns about it)
    from dcm_gym.contacts import RobotModel
    from tests._references_lp import wrench_distance

    stance = _squeeze(0.3)
    weight = RobotModel().weight
    poly = polytope.WrenchPolytope(stance, weight)
    assert poly.A.shape[0] == 0 and poly.E.shape[0] == 0
    rng = np.random.default_rng(23)
    x = stance.positions.mean(axis=0) + rng.uniform(-0.5, 0.5, (30, 3))
    w = rng.uniform(-3.0, 3.0, (30, 6)) * weight
    assert np.all(wrench_distance(stance, x, w, weight) <= 1e-6 * weight)


def test_a_cone_with_lines_that_is_not_everything_keeps_its_facets():
    # the foot away from the bar: lines (the squeeze), full rank, not everything
    from dcm_gym.contacts import RobotModel
    from tests._references_lp import classify, wrench_distance

    stance = _squeeze(0.8)
    forces, torques, _ = stance_generators(stance)
    gens = np.vstack([forces, torques - np.cross(stance.positions.mean(axis=0), forces.T).T]).T
    gens /= np.linalg.norm(gens, axis=1, keepdims=True)
    assert polytope._pointing_direction(gens) is None  # not pointed
    assert not polytope._spans_everything(gens)
    weight = RobotModel().weight
    poly = polytope.WrenchPolytope(stance, weight)
    assert poly.A.shape[0] > 0
    rng = np.random.default_rng(22)
    x = stance.positions.mean(axis=0) + rng.uniform(-0.3, 0.3, (200, 3))
    w = rng.uniform(-1.5, 1.5, (200, 6)) * weight
    distance = wrench_distance(stance, x, w, weight)
    tol = 1e-6 * weight
    lever = 1.0 + np.linalg.norm(x - poly.reference, axis=1)
    feasible, infeasible = classify(distance, tol, lever)
    ours = poly.violation(x, w) <= tol
    assert feasible.any() and infeasible.any()
    assert np.all(ours[feasible]) and not np.any(ours[infeasible])
