"""Box lower bounds on g(V): each step against brute force, the bound against the cost model.

Truths: enumeration of every corner of the box (the extremes of a linear map and of a bilinear
function over a product of boxes are at corners), dense samples inside it, the rows evaluated
directly by the cost model's wrench (eq. (37)), and the cost model's own count g(V) at sampled
and optimized V of the box; a scene whose g = 0 is certified inside the box must get no bound.
"""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dcm_gym import planning, scenarios
from dcm_gym.errors import InvalidArgumentError
from dcm_gym.planning.infeasibility import (
    box_lower_bound,
    coordinate_box,
    joint_reach_proof,
    reach_excess,
    row_minima,
    row_terms,
    waypoint_row_minima,
    waypoint_weights,
)

finite = st.floats(-2.0, 2.0, allow_nan=False, allow_infinity=False)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_the_coordinate_box_is_the_range_over_every_corner(seed):
    rng = np.random.default_rng(seed)
    n = 4
    W = rng.normal(size=(3, n))
    low = rng.normal(size=(n, 3))
    high = low + rng.uniform(0.0, 1.0, (n, 3))
    q_low, q_high = coordinate_box(W, low, high)
    # every corner of the (n x 3) box, coordinate by coordinate (they are separable)
    for axis in range(3):
        corners = np.array(list(itertools.product(*zip(low[:, axis], high[:, axis], strict=True))))
        values = corners @ W.T  # (2^n, 3 points)
        np.testing.assert_allclose(q_low[:, axis], values.min(axis=0), atol=1e-12)
        np.testing.assert_allclose(q_high[:, axis], values.max(axis=0), atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(finite, min_size=3, max_size=3),
    st.lists(st.floats(0.01, 1.0), min_size=3, max_size=3),
    st.lists(finite, min_size=3, max_size=3),
    st.floats(0.0, 1.5),
    st.floats(0.0, 1.5),
)
def test_the_reach_excess_is_the_boxs_nearest_and_farthest_distance(
    corner, size, position, low, extra
):
    q_low = np.array([corner])
    q_high = q_low + np.array([size])
    position = np.array(position)
    high = low + extra
    excess = reach_excess(q_low, q_high, position, low, high)[0]
    # dense samples and every corner of the box
    axes = [np.linspace(q_low[0, a], q_high[0, a], 41) for a in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    distance = np.linalg.norm(grid - position, axis=1)
    corners = np.array(list(itertools.product(*zip(q_low[0], q_high[0], strict=True))))
    farthest = np.linalg.norm(corners - position, axis=1).max()
    spacing = np.linalg.norm(np.array(size) / 40)
    nearest_sampled = distance.min()
    # the exact nearest distance is within one grid cell of the samples' nearest
    expected = max(nearest_sampled - high, low - farthest)
    assert expected - spacing - 1e-9 <= excess <= expected + 1e-9
    # when the box is proven out of reach, every sample is out of reach
    if excess > 0:
        assert np.all((distance > high) | (distance < low))


def _random_rows(rng, r):
    """Rows of the physical form: M antisymmetric (the torque q x v), the rest arbitrary."""
    R0, Lq, Lv = rng.normal(size=r), rng.normal(size=(3, r)), rng.normal(size=(3, r))
    a = rng.normal(size=(3, r))
    M = np.zeros((3, 3, r))
    M[1, 2], M[2, 1] = a[0], -a[0]
    M[2, 0], M[0, 2] = a[1], -a[1]
    M[0, 1], M[1, 0] = a[2], -a[2]
    return R0, Lq, Lv, M


def _rows_at(rows, q, v):
    R0, Lq, Lv, M = rows
    return R0 + q @ Lq + v @ Lv + np.einsum("ka,abr,kb->kr", q, M, v)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_row_minima_are_the_minimum_over_both_boxes_corners(seed):
    rng = np.random.default_rng(seed)
    rows = _random_rows(rng, 5)
    w = rng.uniform(-0.5, 1.5, 2)
    p_low = rng.normal(size=(2, 3))
    p_high = p_low + rng.uniform(0.0, 1.0, (2, 3))
    v_low = rng.normal(size=3)
    v_high = v_low + rng.uniform(0.0, 1.0, 3)
    minima = row_minima(rows, w, p_low, p_high, v_low, v_high)
    for k in range(2):
        v_corners = np.array(list(itertools.product(*zip(v_low, v_high, strict=True))))
        p_corners = np.array(list(itertools.product(*zip(p_low[k], p_high[k], strict=True))))
        v = np.repeat(v_corners, len(p_corners), axis=0)
        p = np.tile(p_corners, (len(v_corners), 1))
        values = _rows_at(rows, w[k] * v + p, v)  # q = w v + q'
        np.testing.assert_allclose(minima[k], values.min(axis=0), atol=1e-10)
        # and no interior point goes lower
        v = rng.uniform(v_low, v_high, (500, 3))
        p = rng.uniform(p_low[k], p_high[k], (500, 3))
        assert np.all(_rows_at(rows, w[k] * v + p, v) >= minima[k] - 1e-10)


@pytest.fixture(scope="module")
def proven_scene():
    """``table_hand-1001002`` (hard): a hand contact out of reach everywhere in the box."""
    (scenario,) = [s for s in scenarios.suite("hard") if s.name == "table_hand-1001002"]
    scene = planning.prepare(scenario)
    return scene, box_lower_bound(scene.cost_model, scene.rest, 0.3)


def test_the_row_terms_are_the_cost_models_wrench_rows(proven_scene):
    scene, _ = proven_scene
    model = scene.cost_model
    rng = np.random.default_rng(0)
    for group in model.stance_groups:
        table = group.fused.row_table()
        terms = row_terms(model, table)
        q = rng.normal(0.0, 1.0, (50, 3))
        v = rng.normal(0.0, 1.0, (50, 3))
        direct = model.origin_wrenches(q, q - v) @ table
        np.testing.assert_allclose(_rows_at(terms, q, v), direct, atol=1e-9)
        M = terms[3]
        np.testing.assert_allclose(M, -np.swapaxes(M, 0, 1), atol=1e-12)


def test_a_waypoints_row_minima_are_linear_programs_over_the_box(proven_scene):
    # For v_i at a corner of its box the row is linear in the other waypoints: scipy's
    # linprog over their box, the least over v_i's 8 corners, is the row's minimum.
    from scipy.optimize import linprog

    scene, _ = proven_scene
    model = scene.cost_model
    low, high = scene.rest - 0.3, scene.rest + 0.3
    group = model.stance_groups[1]
    i = int(group.waypoints[0])
    W = waypoint_weights(model, i)
    terms = row_terms(model, group.fused.row_table())
    R0, Lq, Lv, M = terms
    picks = np.random.default_rng(2).choice(len(W), 4, replace=False)
    minima = waypoint_row_minima(terms, W[picks], i, low, high)
    others = [j for j in range(model.n) if j != i]
    bounds = [(low[j, a], high[j, a]) for j in others for a in range(3)]
    for row in (0, M.shape[2] // 2, M.shape[2] - 1):
        for k, m in enumerate(picks):
            best = np.inf
            for v in itertools.product(*zip(low[i], high[i], strict=True)):
                v = np.array(v)
                slope = Lq[:, row] + M[:, :, row] @ v  # d R / d q at this v_i
                constant = R0[row] + v @ Lv[:, row] + W[m, i] * (v @ Lq[:, row])
                c = np.concatenate([W[m, j] * slope for j in others])
                found = linprog(c, bounds=bounds, method="highs")
                best = min(best, constant + found.fun)
            assert minima[k, row] == pytest.approx(best, abs=1e-9)


def _hull_infeasible(model, V, waypoint, point):
    """The cost model's own verdict on one hull point at V (reach, then rows)."""
    P = model.stacked_points(V)
    for group in model.stance_groups:
        if waypoint in group.waypoints:
            q, relative, owner = model.group_points(group, P)
            stance = model.scenario.stances[group.stance]
            ok = model.check(q, relative, stance)
            index = np.flatnonzero(owner == waypoint)[point]
            return ok[index] == 0.0
    raise AssertionError(f"waypoint {waypoint} in no stance group")


def test_g_stays_above_the_bound_everywhere_in_the_box(proven_scene):
    scene, bound = proven_scene
    model = scene.cost_model
    assert bound.infeasible and bound.witness["kind"] == "reach"
    # 129 of waypoint 8's and 9's points are out of a contact's reach in the whole box
    assert bound.proven.sum() == bound.by_reach.sum() > 0
    np.testing.assert_allclose(bound.lower_bound, np.sum(bound.proven / bound.points))
    np.testing.assert_array_equal(bound.points, [len(o) for o in model.vertices])
    rng = np.random.default_rng(1)
    low, high = scene.rest - 0.3, scene.rest + 0.3
    samples = [low, high, scene.rest] + list(rng.uniform(low, high, (30, *low.shape)))
    samples.append(planning.place(scene, "policy+descent").V)  # an optimized V of the box
    for V in samples:
        assert model.cost(V) >= bound.lower_bound - 1e-12
        assert _hull_infeasible(model, V, bound.witness["waypoint"], bound.witness["point"])


def test_a_tiny_box_proves_exactly_the_points_infeasible_at_its_centre(proven_scene):
    # a box of 1e-7 m: every point the cost model finds infeasible at V0 (by reach or by a
    # wrench row, none within 1e-6 of its limit here) is proven, and nothing else
    scene, _ = proven_scene
    model = scene.cost_model
    g = model.cost(scene.rest)
    tiny = box_lower_bound(model, scene.rest, 1e-7)
    assert tiny.proven.sum() > tiny.by_reach.sum() > 0  # rows and reach both prove points
    assert tiny.lower_bound == pytest.approx(g, abs=1e-9)
    wider = box_lower_bound(model, scene.rest, 1e-3)
    assert 0.0 < wider.lower_bound < g


@pytest.mark.parametrize("index", [0, 3, 9])
def test_scenes_certified_inside_the_box_get_no_bound(index):
    # best-known g = 0 at V in the box (the certificate proves it): any bound > 0 is unsound
    scenario = scenarios.suite("hard")[index]
    V = scenarios.best_known_waypoints("hard")[scenario.name]
    scene = planning.prepare(scenario)
    inside = bool(np.all(np.abs(V - scene.rest) <= 0.3))
    if not inside:  # Nelder-Mead / CMA-ES may have left the box: use the descent's V
        V = planning.place(scene, "policy+descent").V
    assert planning.certificate_for(scene.cost_model).certify(V)
    bound = box_lower_bound(scene.cost_model, scene.rest, 0.3)
    assert bound.lower_bound == 0.0 and not bound.infeasible and bound.witness is None
    assert bound.joint == {} and bound.joint_all is None
    # a wider box still proves nothing here, a box far away from the contacts proves much
    far = box_lower_bound(scene.cost_model, scene.rest + [0.0, 0.0, 2.0], 0.1)
    assert far.infeasible and far.by_reach.sum() == far.points.sum()


def test_bad_arguments_are_refused_with_the_argument_named(proven_scene):
    scene, _ = proven_scene
    for region in (0.0, -0.1, float("nan")):
        with pytest.raises(InvalidArgumentError, match="region"):
            box_lower_bound(scene.cost_model, scene.rest, region)
    with pytest.raises(ValueError, match="V0"):
        box_lower_bound(scene.cost_model, scene.rest[:-1], 0.3)


def _upper_reach_excess(model, V, waypoint):
    """Largest ``|q - p_c| - high_c`` over the waypoint's hull points and contacts, m."""
    P = model.stacked_points(V)
    for group in model.stance_groups:
        if waypoint in group.waypoints:
            q, _, owner = model.group_points(group, P)
            q = q[owner == waypoint]
            reach = group.reach
            distance = np.linalg.norm(q[:, None, :] - reach.positions_T.T[None], axis=2)
            return float(np.max(distance - reach.high[None, :]))
    raise AssertionError(f"waypoint {waypoint} in no stance group")


@pytest.fixture(scope="module")
def joint_scene():
    """``wall_hand-1001002`` (hard): waypoint 8's points are never all within reach together."""
    (scenario,) = [s for s in scenarios.suite("hard") if s.name == "wall_hand-1001002"]
    scene = planning.prepare(scenario)
    return scene, joint_reach_proof(scene.cost_model, scene.rest, 0.3, [8])


def test_the_joint_proof_holds_at_every_v_tried_in_the_box(joint_scene):
    scene, proof = joint_scene
    model = scene.cost_model
    assert proof.proven and proof.margin > 1e-3
    # no single point of waypoint 8 is out of reach in the whole box: only the joint test
    bound = box_lower_bound(model, scene.rest, 0.3)
    assert bound.proven[8] == 0 and 8 in bound.joint
    assert bound.lower_bound >= 1.0 / bound.points[8]
    rng = np.random.default_rng(3)
    low, high = scene.rest - 0.3, scene.rest + 0.3
    samples = [low, high, scene.rest, *rng.uniform(low, high, (40, *low.shape))]
    samples.append(planning.place(scene, "policy+descent").V)
    samples.append(scenarios.best_known_waypoints("hard")["wall_hand-1001002"])
    for V in samples:
        assert np.all(np.abs(V - scene.rest) <= 0.3 + 1e-12)
        assert _upper_reach_excess(model, V, 8) >= proof.margin - 1e-12
        assert model.cost(V) >= bound.lower_bound


def test_the_joint_proofs_margin_is_its_multipliers_minimum_over_the_box(joint_scene):
    # the certificate read back: scipy's linprog minimizes y . (A V - b) over the box
    from scipy.optimize import linprog

    scene, proof = joint_scene
    A, b = proof.cuts
    y = proof.multipliers
    assert np.all(y >= 0.0) and y.sum() > 0.0 and len(y) == len(b) == len(A)
    low, high = (scene.rest - 0.3).ravel(), (scene.rest + 0.3).ravel()
    found = linprog(y @ A, bounds=list(zip(low, high, strict=True)), method="highs")
    assert (found.fun - y @ b) / y.sum() == pytest.approx(proof.margin, abs=1e-9)
    # and every V of the box exceeds some cut by the margin (random V)
    V = np.random.default_rng(4).uniform(low, high, (200, low.size))
    assert np.all(np.max(V @ A.T - b, axis=1) >= proof.margin - 1e-12)


def test_joint_proofs_refuse_bad_arguments(joint_scene):
    scene, _ = joint_scene
    model = scene.cost_model
    with pytest.raises(InvalidArgumentError, match="region"):
        joint_reach_proof(model, scene.rest, 0.0, [8])
    with pytest.raises(InvalidArgumentError, match="waypoints"):
        joint_reach_proof(model, scene.rest, 0.3, [])
    with pytest.raises(InvalidArgumentError, match="waypoints"):
        joint_reach_proof(model, scene.rest, 0.3, [model.n])
    with pytest.raises(InvalidArgumentError, match="max_rounds"):
        joint_reach_proof(model, scene.rest, 0.3, [8], max_rounds=0)
