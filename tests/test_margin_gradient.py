"""FeasibilityCertificate.margins_and_gradient against central finite differences of the margins.

Truth: the margins of ``waypoint_margins`` differentiated numerically (central differences
where the function is smooth there, one-sided ones at kinks). The gradient is a separate,
hand-derived closed form (dcm_gym.planning.margin_gradient), so agreement is a cross-check.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dcm_gym import planning, scenarios
from dcm_gym.planning.certificate import certificate_for

H = 1e-6


def _scene(name):
    if name.startswith("random-"):
        return scenarios.generate(int(name.split("-")[1]))
    return scenarios.load(name)


SCENES = ["toro_hemisphere", "random-3", "random-20"]


def _one_sided(certificate, V, j, d, step):
    E = np.zeros_like(V)
    E[j, d] = step
    return (certificate.waypoint_margins(V + E) - certificate.waypoint_margins(V)) / step


@pytest.fixture(scope="module", params=SCENES)
def scene(request):
    scenario = _scene(request.param)
    return scenario, certificate_for(planning.cost_model(scenario))


@settings(max_examples=6, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), noise=st.sampled_from([0.01, 0.03, 0.06]))
def test_gradient_matches_central_differences(scene, seed, noise):
    scenario, certificate = scene
    rng = np.random.default_rng(seed)
    V = planning.initial_waypoints(scenario) + rng.normal(0.0, noise, (scenario.n_waypoints, 3))
    margins, J = certificate.margins_and_gradient(V)
    np.testing.assert_allclose(margins, certificate.waypoint_margins(V), rtol=0, atol=1e-12)
    assert J.shape == (V.shape[0], V.shape[0], 3)
    compared = 0
    for j in range(V.shape[0]):
        for d in range(3):
            forward = _one_sided(certificate, V, j, d, H)
            backward = _one_sided(certificate, V, j, d, -H)
            smooth = np.abs(forward - backward) < 1e-6  # no kink within H of V
            central = 0.5 * (forward + backward)
            np.testing.assert_allclose(J[smooth, j, d], central[smooth], atol=2e-6)
            compared += int(smooth.sum())
    assert compared >= 0.9 * V.size * V.shape[0]  # nearly every entry was checked


def test_wrench_and_reach_rows_are_both_checked():
    """Some waypoints' margins are set by a wrench row, some by a reach limit (both paths)."""
    scenario = scenarios.suite("hard")[1]
    certificate = certificate_for(planning.cost_model(scenario))
    rng = np.random.default_rng(5)
    V = planning.initial_waypoints(scenario) + rng.normal(0.0, 0.01, (scenario.n_waypoints, 3))
    _, J = certificate.margins_and_gradient(V)
    norms = np.linalg.norm(J.reshape(J.shape[0], -1), axis=1)
    # a reach-set margin moves at unit speed along the point (the folded weights sum to 1)
    reach = np.isclose(
        [np.linalg.norm(J[i].sum(axis=0)) for i in range(J.shape[0])], 1.0, atol=1e-9
    )
    assert reach.any() and (~reach & (norms > 0)).any()
    for j in range(V.shape[0]):
        for d in range(3):
            central = 0.5 * (
                _one_sided(certificate, V, j, d, H) + _one_sided(certificate, V, j, d, -H)
            )
            np.testing.assert_allclose(J[:, j, d], central, atol=2e-6)


@pytest.mark.parametrize("name", SCENES)
def test_subgradient_at_kinks(name):
    """Where the active row changes, J[i] . u is at most the directional derivative along u.

    Each margin is a maximum of smooth functions, so its one-sided derivative along u is the
    largest active gradient's dot product with u: at least that of the gradient returned.
    At V_ini the first two waypoints coincide and some margins have a kink.
    """
    scenario = _scene(name)
    certificate = certificate_for(planning.cost_model(scenario))
    V = planning.initial_waypoints(scenario)
    margins, J = certificate.margins_and_gradient(V)
    rng = np.random.default_rng(0)
    kinks = 0
    for _ in range(20):
        u = rng.normal(size=V.shape)
        u /= np.linalg.norm(u)
        ahead = (certificate.waypoint_margins(V + H * u) - margins) / H
        behind = (margins - certificate.waypoint_margins(V - H * u)) / H
        predicted = np.einsum("ijd,jd->i", J, u)
        assert np.all(ahead >= predicted - 1e-5)
        assert np.all(behind <= predicted + 1e-5)  # -(directional derivative along -u)
        kinks += int(np.any(ahead - behind > 1e-3))
    assert kinks > 0  # V_ini has kinks: the subgradient case was exercised
