"""Wrench cones and the grasp map (33) against plain corner-force computations."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog
from scipy.spatial.transform import Rotation

from dcm_gym.contacts import (
    Contact,
    Stance,
    contact_wrench_faces,
    contact_wrench_generators,
    grasp_matrix,
    rectangle_wrench_cone_faces,
)
from dcm_gym.contacts.polytope import WrenchPolytope, cone_halfspaces


def corner_pyramid_lp(hx, hy, mu, wrench):
    """Does some set of corner forces with |fx|,|fy| <= mu fz give ``wrench`` at the centre?"""
    corners = [(hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy)]
    a_eq = np.zeros((6, 12))
    a_ub = np.zeros((20, 12))
    for i, (cx, cy) in enumerate(corners):
        j = 3 * i
        a_eq[0:3, j : j + 3] = np.eye(3)
        # torque of force (fx, fy, fz) at (cx, cy, 0): (cy fz, -cx fz, cx fy - cy fx)
        a_eq[3, j + 2] = cy
        a_eq[4, j + 2] = -cx
        a_eq[5, j + 0] = -cy
        a_eq[5, j + 1] = cx
        rows = [[1, 0, -mu], [-1, 0, -mu], [0, 1, -mu], [0, -1, -mu], [0, 0, -1]]
        a_ub[5 * i : 5 * i + 5, j : j + 3] = rows
    res = linprog(
        np.zeros(12),
        A_ub=a_ub,
        b_ub=np.zeros(20),
        A_eq=a_eq,
        b_eq=wrench,
        bounds=(None, None),
        method="highs",
    )
    assert res.status in (0, 2)
    return res.status == 0


def _random_local_wrenches(hx, hy, mu, count, rng):
    fz = rng.uniform(0.2, 2.0, count)
    w = np.empty((count, 6))
    w[:, 0] = rng.uniform(-1.3, 1.3, count) * mu * fz
    w[:, 1] = rng.uniform(-1.3, 1.3, count) * mu * fz
    w[:, 2] = fz
    w[:, 3] = rng.uniform(-1.3, 1.3, count) * hy * fz
    w[:, 4] = rng.uniform(-1.3, 1.3, count) * hx * fz
    w[:, 5] = rng.uniform(-1.3, 1.3, count) * mu * (hx + hy) * fz
    return w


@settings(max_examples=6, deadline=None)
@given(
    hx=st.floats(0.02, 0.2),
    hy=st.floats(0.02, 0.2),
    mu=st.floats(0.2, 1.2),
    seed=st.integers(0, 2**31 - 1),
)
def test_rectangle_cone_equals_corner_pyramid_cone(hx, hy, mu, seed):
    rng = np.random.default_rng(seed)
    wrenches = _random_local_wrenches(hx, hy, mu, 60, rng)
    faces = rectangle_wrench_cone_faces((hx, hy), mu)
    contact = Contact([0.0, 0.0, 0.0], np.eye(3), (hx, hy), friction=mu)
    poly = WrenchPolytope(Stance([contact]), weight=1.0)
    gens = contact_wrench_generators(contact)
    # every generator (corner force on a pyramid edge) satisfies the face form
    assert np.all(faces @ gens <= 1e-12)
    inside_closed = np.max(wrenches @ faces.T, axis=1)
    viol = poly.violation(np.zeros((len(wrenches), 3)), wrenches)
    for w, margin, v in zip(wrenches, inside_closed, viol, strict=True):
        truth = corner_pyramid_lp(hx, hy, mu, w)
        scale = 1e-6 * np.linalg.norm(w)
        if abs(margin) > scale:
            assert truth == (margin < 0), (w, margin)
        if abs(v) > scale:
            assert truth == (v < 0), (w, v)


def test_single_rectangle_facets_match_closed_form():
    contact = Contact([0.0, 0.0, 0.0], np.eye(3), (0.11, 0.05), friction=0.7)
    a, c = cone_halfspaces(contact_wrench_generators(contact).T)
    assert c.shape[0] == 0
    h, e = contact_wrench_faces(contact)
    assert e.shape[0] == 0
    h = h / np.linalg.norm(h, axis=1, keepdims=True)
    # same set of facet normals (both unit rows)
    assert a.shape == h.shape
    dist = np.linalg.norm(a[:, None, :] - h[None, :, :], axis=2)
    assert np.all(dist.min(axis=1) < 1e-9) and np.all(dist.min(axis=0) < 1e-9)


def test_point_contact_cone():
    contact = Contact([0.0, 0.0, 0.0], np.eye(3), friction=0.5)
    gens = contact_wrench_generators(contact)
    assert gens.shape == (6, 4) and np.allclose(gens[3:], 0.0)
    h, e = contact_wrench_faces(contact)
    assert np.all(h @ gens <= 1e-12) and np.allclose(e @ gens, 0.0)
    poly = WrenchPolytope(Stance([contact]), weight=1.0)
    assert poly.E.shape[0] == 3  # zero torque, a 3-D cone
    ok = poly.violation(np.zeros((3, 3)), [[0.1, -0.2, 1.0, 0, 0, 0]] * 3)
    assert np.all(ok <= 1e-12)
    bad = poly.violation(np.zeros((2, 3)), [[0.6, 0, 1.0, 0, 0, 0], [0, 0, 1.0, 0.01, 0, 0]])
    assert np.all(bad > 1e-3)


def _random_stance(rng, count):
    contacts = []
    for _ in range(count):
        rot = Rotation.random(random_state=rng.integers(2**31)).as_matrix()
        point = rng.random() < 0.3
        contacts.append(
            Contact(
                rng.uniform(-0.5, 0.5, 3),
                rot,
                None if point else rng.uniform(0.02, 0.15, 2),
                friction=rng.uniform(0.3, 1.0),
            )
        )
    return Stance(contacts)


def _plain_total_wrench(stance, lams, x):
    """Sum of corner forces (world) and their moments about x, written without the grasp map."""
    force, moment = np.zeros(3), np.zeros(3)
    for contact, lam in zip(stance, lams, strict=True):
        mu, r = contact.friction, contact.rotation
        edges = [(mu, mu, 1.0), (-mu, mu, 1.0), (-mu, -mu, 1.0), (mu, -mu, 1.0)]
        if contact.half_extents is None:
            points = [contact.position]
        else:
            hx, hy = contact.half_extents
            points = [
                contact.position + r @ np.array([sx * hx, sy * hy, 0.0])
                for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1))
            ]
        i = 0
        for p in points:
            for edge in edges:
                f = lam[i] * (r @ np.array(edge))
                force += f
                moment += np.cross(p - x, f)
                i += 1
    return np.concatenate([force, moment])


@pytest.mark.parametrize("seed", range(5))
def test_grasp_map_matches_corner_forces_and_finite_differences(seed):
    rng = np.random.default_rng(seed)
    stance = _random_stance(rng, 3)
    lams = [rng.uniform(0, 1, contact_wrench_generators(c).shape[1]) for c in stance]
    local = np.concatenate(
        [contact_wrench_generators(c) @ lam for c, lam in zip(stance, lams, strict=True)]
    )
    x = rng.uniform(-1, 1, 3)
    total = grasp_matrix(stance, x) @ local
    assert np.allclose(total, _plain_total_wrench(stance, lams, x), atol=1e-12)
    # d(moment about x)/dx by central differences of the plain moments equals skew(F)
    h = 1e-6
    jac_fd = np.zeros((3, 3))
    jac_g = np.zeros((3, 3))
    for j in range(3):
        dx = np.zeros(3)
        dx[j] = h
        jac_fd[:, j] = (
            _plain_total_wrench(stance, lams, x + dx)[3:]
            - _plain_total_wrench(stance, lams, x - dx)[3:]
        ) / (2 * h)
        jac_g[:, j] = (grasp_matrix(stance, x + dx) @ local - grasp_matrix(stance, x - dx) @ local)[
            3:
        ] / (2 * h)
    f = total[:3]
    skew_f = np.array([[0, -f[2], f[1]], [f[2], 0, -f[0]], [-f[1], f[0], 0]])
    assert np.allclose(jac_fd, skew_f, atol=1e-6)
    assert np.allclose(jac_g, jac_fd, atol=1e-6)
    assert grasp_matrix(stance, x).shape == (6, 6 * len(stance))
