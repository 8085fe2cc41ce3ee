"""Contacts, stances, robot model, com_wrench: properties and bad input."""

import math

import numpy as np
import pytest

from dcm_gym.contacts import (
    Contact,
    RobotModel,
    Stance,
    WrenchFeasibility,
    com_wrench,
    rotation_from_normal,
)
from dcm_gym.contacts.qp import StanceQP
from dcm_gym.errors import (
    InvalidArgumentError,
    NonFiniteError,
    OutOfRangeError,
    ShapeError,
    SolverError,
)

I3 = np.eye(3)


def _feet():
    return Stance(
        [
            Contact([0, -0.1, 0], I3, (0.11, 0.05), name="c1"),
            Contact([0, 0.1, 0], I3, (0.11, 0.05), name="c2"),
        ]
    )


def test_contact_properties():
    rot = rotation_from_normal([0.0, -1.0, 1.0])
    c = Contact([0.2, 0.3, 0.9], rot, (0.05, 0.04), friction=0.5, kind="hand", name="h")
    assert np.allclose(c.normal, np.array([0, -1, 1]) / math.sqrt(2))
    assert np.allclose(rot.T @ rot, I3) and np.isclose(np.linalg.det(rot), 1.0)
    corners = c.corners
    assert corners.shape == (4, 3)
    # corners lie in the contact plane, at the right distances from the centre
    assert np.allclose((corners - c.position) @ c.normal, 0.0)
    assert np.allclose(np.linalg.norm(corners - c.position, axis=1), math.hypot(0.05, 0.04))
    p = Contact([1, 2, 3], I3)
    assert p.is_point and p.corners.shape == (1, 3) and np.allclose(p.corners[0], [1, 2, 3])
    s = Stance([c, p])
    assert len(s) == 2 and list(s) == [c, p] and s[1] is p
    assert s.positions.shape == (2, 3)
    assert Stance([c, p]).key == s.key and Stance([p, c]).key != s.key


def test_robot_model():
    r = RobotModel()
    assert r.mass == 76.0
    assert np.isclose(r.b, math.sqrt(r.delta_z / 9.81))
    assert np.allclose(r.weight_wrench, [0, 0, 76.0 * 9.81, 0, 0, 0])
    assert set(r.reach) == {"foot", "hand"}
    r2 = RobotModel(50.0, 0.8, reach={"hand": (0.1, 0.7)})
    assert r2.reach["hand"] == (0.1, 0.7) and r2.reach["foot"] == r.reach["foot"]


def test_default_reach_is_toro_like():
    r = RobotModel()
    wf = WrenchFeasibility(r)
    feet = _feet()
    assert wf.kinematically_feasible([0.0, 0.0, 0.9], feet)
    hand = Contact([0.25, 0.4, 0.9], I3, (0.05, 0.05), kind="hand")
    com = np.array([0.1, 0.0, 0.9])
    assert 0.4 < np.linalg.norm(hand.position - com) < 0.6
    assert wf.kinematically_feasible(com, Stance(list(feet) + [hand]))
    assert not wf.kinematically_feasible([0.0, 0.0, 2.0], feet)


def test_kinematic_batch_matches_plain_distances():
    r = RobotModel(reach={"foot": (0.6, 1.0), "hand": (0.2, 0.6)})
    wf = WrenchFeasibility(r)
    hand = Contact([0.25, 0.4, 0.9], I3, (0.05, 0.05), kind="hand")
    stance = Stance(list(_feet()) + [hand])
    rng = np.random.default_rng(3)
    pts = rng.uniform([-0.5, -0.5, 0.3], [0.6, 0.7, 1.3], (500, 3))
    got = wf.kinematically_feasible_batch(pts, stance)
    for x, ok in zip(pts, got, strict=True):
        want = True
        for c in stance:
            lo, hi = r.reach[c.kind]
            d = math.sqrt(sum((x[i] - c.position[i]) ** 2 for i in range(3)))
            want = want and lo <= d <= hi
        assert ok == want
    assert 0 < got.sum() < len(got)


def test_com_wrench_definition():
    r = RobotModel()
    assert np.allclose(com_wrench([0.1, 0.2, 0.9], [0.1, 0.2, 0.9], r), r.weight_wrench)
    x = np.array([[0.1, 0.0, 0.9], [0.0, 0.3, 1.0]])
    v = np.array([0.0, 0.1, 0.85])
    w = com_wrench(x, v, r)
    assert w.shape == (2, 6)
    for i in range(2):
        acc = (x[i] - v) / r.b**2  # xddot from eq. (2)
        want = r.mass * acc - r.mass * np.array([0, 0, -9.81])
        assert np.allclose(w[i, :3], want) and np.allclose(w[i, 3:], 0.0)


@pytest.mark.parametrize(
    "kwargs, err",
    [
        ({"rotation": np.diag([1.0, 1.0, 0.0])}, OutOfRangeError),  # zero normal
        ({"rotation": np.diag([1.0, 1.0, 2.0])}, OutOfRangeError),  # non-unit normal
        ({"rotation": [[1, 0.1, 0], [0, 1, 0], [0, 0, 1]]}, OutOfRangeError),
        ({"rotation": np.diag([1.0, 1.0, -1.0])}, OutOfRangeError),  # det -1
        ({"rotation": np.eye(2)}, ShapeError),
        ({"position": [0, np.nan, 0]}, NonFiniteError),
        ({"position": [0, 0]}, ShapeError),
        ({"friction": -0.5}, OutOfRangeError),
        ({"friction": 0.0}, OutOfRangeError),
        ({"friction": np.inf}, NonFiniteError),
        ({"half_extents": (0.1, 0.0)}, OutOfRangeError),
        ({"half_extents": (0.1,)}, ShapeError),
        ({"max_normal_force": -1.0}, OutOfRangeError),
        ({"max_normal_force": np.nan}, NonFiniteError),
        ({"kind": "knee"}, InvalidArgumentError),
    ],
)
def test_contact_bad_input(kwargs, err):
    args = {"position": [0.0, 0.0, 0.0], "rotation": I3}
    args.update(kwargs)
    with pytest.raises(err) as info:
        Contact(**args)
    assert isinstance(info.value, ValueError)
    name = next(iter(kwargs))
    assert name in str(info.value)


def test_zero_normal_and_bad_stance():
    with pytest.raises(OutOfRangeError, match="normal"):
        Contact.from_normal([0, 0, 0], [0, 0, 0])
    with pytest.raises(InvalidArgumentError, match="contacts"):
        Stance([])
    with pytest.raises(InvalidArgumentError, match="contacts"):
        Stance([Contact([0, 0, 0], I3), "foot"])


@pytest.mark.parametrize(
    "kwargs",
    [
        {"mass": -1.0},
        {"mass": np.nan},
        {"delta_z": 0.0},
        {"gravity": -9.81},
        {"reach": {"foot": (1.0, 0.5)}},
        {"reach": {"tail": (0.1, 0.5)}},
        {"reach": {"hand": (-0.1, 0.5)}},
    ],
)
def test_robot_bad_input(kwargs):
    with pytest.raises(ValueError):
        RobotModel(**kwargs)


def test_feasibility_bad_input():
    r = RobotModel()
    feet = _feet()
    with pytest.raises(OutOfRangeError):
        WrenchFeasibility(r, tolerance=-1e-3)
    with pytest.raises(InvalidArgumentError, match="backend"):
        WrenchFeasibility(r, backend="magic")
    with pytest.raises(InvalidArgumentError, match="robot"):
        WrenchFeasibility("toro")
    wf = WrenchFeasibility(r)
    w = r.weight_wrench
    with pytest.raises(NonFiniteError, match="x"):
        wf.distribute([0.0, np.nan, 0.9], feet, w)
    with pytest.raises(NonFiniteError, match="x"):
        wf.feasible([np.nan, 0.0, 0.9], feet, w)
    with pytest.raises(NonFiniteError, match="x"):
        wf.kinematically_feasible([np.inf, 0.0, 0.9], feet)
    with pytest.raises(NonFiniteError, match="X"):
        wf.feasible_batch([[0.0, 0.0, np.nan]], feet, w)
    with pytest.raises(ShapeError, match="W"):
        wf.feasible_batch(np.zeros((3, 3)), feet, np.zeros((2, 6)))
    with pytest.raises(ShapeError, match="X"):
        wf.dynamically_feasible_batch(np.zeros((3, 2)), feet, w)
    with pytest.raises(ShapeError, match="wrench"):
        wf.dynamically_feasible([0, 0, 0.9], feet, np.zeros(3))
    with pytest.raises(NonFiniteError, match="wrench"):
        wf.dynamically_feasible([0, 0, 0.9], feet, [0, 0, np.nan, 0, 0, 0])
    with pytest.raises(InvalidArgumentError, match="stance"):
        wf.feasible([0, 0, 0.9], [Contact([0, 0, 0], I3)], w)
    with pytest.raises(ShapeError, match="x"):
        com_wrench(np.zeros((2, 2)), np.zeros(3), r)
    with pytest.raises(NonFiniteError, match="v"):
        com_wrench(np.zeros(3), [0, 0, np.nan], r)


def test_solver_failure_is_reported():
    r = RobotModel()
    qp = StanceQP(_feet(), r.weight, max_iter=1)
    with pytest.raises(SolverError, match="status"):
        qp.solve(np.array([0.3, 0.0, 0.9]), r.weight_wrench)


def test_distribution_balances_the_wrench():
    r = RobotModel()
    wf = WrenchFeasibility(r)
    feet = _feet()
    x = np.array([0.03, -0.02, 0.9])
    d = wf.distribute(x, feet, r.weight_wrench)
    assert d.feasible and d.status == "PIQP_SOLVED"
    assert d.wrenches.shape == (2, 6) and d.residual.shape == (6,)
    # re-assemble the CoM wrench plainly: forces in world, moments about x
    total = np.zeros(6)
    for c, wk in zip(feet, d.wrenches, strict=True):
        f = c.rotation @ wk[:3]
        total[:3] += f
        total[3:] += np.cross(c.position - x, f) + c.rotation @ wk[3:]
    assert np.allclose(total - r.weight_wrench, d.residual, atol=1e-6)
    assert np.linalg.norm(d.residual) < wf.absolute_tolerance
    # each contact wrench is in its own cone: CoP inside the foot, friction respected
    for c, wk in zip(feet, d.wrenches, strict=True):
        fz = wk[2]
        assert fz >= -1e-9
        assert abs(wk[0]) <= c.friction * fz + 1e-6 and abs(wk[1]) <= c.friction * fz + 1e-6
        assert abs(wk[3]) <= c.half_extents[1] * fz + 1e-6
        assert abs(wk[4]) <= c.half_extents[0] * fz + 1e-6


def test_feasibility_pickles_and_deepcopies():
    import copy
    import pickle

    r = RobotModel()
    wf = WrenchFeasibility(r)
    feet = _feet()
    pts = np.array([[0.0, 0.0, 0.9], [0.3, 0.0, 0.9]])
    before = wf.feasible_batch(pts, feet, r.weight_wrench)
    assert wf.feasible(pts[0], feet, r.weight_wrench)
    for clone in (pickle.loads(pickle.dumps(wf)), copy.deepcopy(wf)):
        assert np.array_equal(clone.feasible_batch(pts, feet, r.weight_wrench), before)
        assert clone.feasible(pts[0], feet, r.weight_wrench)
        assert not clone.feasible(pts[1], feet, r.weight_wrench)


def test_value_equality():
    a = Contact([0, 0.1, 0], I3, (0.11, 0.05), name="c2")
    b = Contact([0.0, 0.1, 0.0], np.eye(3), [0.11, 0.05], name="c2")
    assert a == b and hash(a) == hash(b)
    assert a != Contact([0, 0.1, 0], I3, (0.11, 0.05), name="other")
    assert a != Contact([0, 0.1, 0], I3, (0.11, 0.06), name="c2")
    assert Stance([a]) == Stance([b]) and Stance([a]) != Stance([a, a])
    assert RobotModel() == RobotModel(76.0, 0.9) and RobotModel() != RobotModel(mass=70.0)
    assert len({RobotModel(), RobotModel()}) == 1
