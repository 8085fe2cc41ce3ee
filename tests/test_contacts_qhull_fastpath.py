"""The private-Qhull fast path of the wrench polytopes: present on this scipy, and a loud
(once) rather than silent fallback when a scipy release drops or changes it."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from dcm_gym.contacts import polytope


def _points(seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).normal(size=(60, 5))


def _same_rows(a: np.ndarray, b: np.ndarray, tol: float = 1e-12) -> bool:
    if a.shape != b.shape:
        return False
    dist = np.max(np.abs(a[:, None, :] - b[None, :, :]), axis=2)
    return bool(np.all(dist.min(axis=1) <= tol) and np.all(dist.min(axis=0) <= tol))


@pytest.fixture
def fresh_warning(monkeypatch):
    """A process that has not warned about the fallback yet."""
    monkeypatch.setattr(polytope, "_FALLBACK_WARNED", False)


def test_the_private_qhull_is_available_on_this_scipy():
    # fails when a scipy upgrade removes scipy.spatial._qhull._Qhull: the fast path is lost
    assert polytope._private_qhull() is not None


def test_facet_equations_take_the_fast_path(monkeypatch, fresh_warning):
    def no_convex_hull(points):
        raise AssertionError("the ConvexHull fallback was used")

    monkeypatch.setattr(polytope, "_hull", no_convex_hull)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        eq = polytope._facet_equations(_points())
    assert eq.shape[1] == 6 and eq.shape[0] > 0
    assert polytope._FALLBACK_WARNED is False


class _OtherSignature:
    def __init__(self, *args, **kwargs):
        raise TypeError("__init__() got an unexpected keyword argument 'required_options'")


@pytest.mark.parametrize(
    ("replacement", "reason"),
    [(None, "is not available"), (_OtherSignature, "another signature")],
    ids=["missing", "other-signature"],
)
def test_a_lost_fast_path_warns_once_and_gives_the_same_facets(
    monkeypatch, fresh_warning, replacement, reason
):
    fast = polytope._facet_equations(_points())
    monkeypatch.setattr(polytope, "_private_qhull", lambda: replacement)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        slow = [polytope._facet_equations(_points(seed)) for seed in (0, 1, 2)]
    assert [w.category for w in caught] == [RuntimeWarning]
    assert reason in str(caught[0].message)
    assert "ConvexHull" in str(caught[0].message)
    assert _same_rows(slow[0], fast)
