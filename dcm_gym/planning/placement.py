"""One placement API for every way of choosing the VRP waypoints V of a scene.

``place(scene, method, **options) -> Placement`` runs one method on a prepared scene
(:mod:`dcm_gym.planning.scene`) and returns a frozen :class:`Placement`: the waypoints, their
g(V) of eq. (38), whether the exact certificate proves g = 0, the g(V) evaluations and wall
time the method spent, and method-specific details.

Methods (:func:`method_names`):

- ``rest``: V_ini, the rest VRPs (36) repeated by the waypoint map (no search).
- ``nelder_mead``: the paper's baseline on g(V), eq. (39) (``max_iterations``, 200).
- ``cmaes``: CMA-ES on g(V) (``max_evaluations``, ``seed``).
- ``robust``: Nelder-Mead on the certificate margins (``region``, ``max_evaluations``).
- ``margin_descent``: a first-order method on the same margin objective, with the margins'
  exact gradient (:mod:`dcm_gym.planning.descent`).
- ``policy``, ``policy+nm``, ``policy+descent``: the learned placement policy, alone or
  refined; registered by :mod:`dcm_gym.training.placement` (imported on first use, so that
  planning itself never imports torch).

Other packages add methods with :func:`register_method`. Old spellings (``nelder-mead``,
``cma-es``, ...) are accepted and mapped to the names above.
"""

from __future__ import annotations

import importlib
import inspect
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from dcm_gym.errors import InvalidArgumentError

__all__ = [
    "METHODS",
    "Placement",
    "canonical_method",
    "method_names",
    "place",
    "register_method",
]

#: The methods of :func:`place`, in report order.
METHODS = (
    "rest",
    "nelder_mead",
    "cmaes",
    "robust",
    "margin_descent",
    "policy",
    "policy+nm",
    "policy+descent",
)

#: Other spellings accepted for a method name.
ALIASES = {
    "nelder-mead": "nelder_mead",
    "neldermead": "nelder_mead",
    "nm": "nelder_mead",
    "cma-es": "cmaes",
    "cma_es": "cmaes",
    "margin-descent": "margin_descent",
    "descent": "margin_descent",
    "policy-nm": "policy+nm",
    "policy_nm": "policy+nm",
    "policy-descent": "policy+descent",
    "policy_descent": "policy+descent",
}

#: Methods registered by a module outside planning, imported on first use.
_LAZY = {
    "policy": "dcm_gym.training.placement",
    "policy+nm": "dcm_gym.training.placement",
    "policy+descent": "dcm_gym.training.placement",
}

_REGISTRY: dict[str, Callable[..., Placement]] = {}


@dataclass(frozen=True)
class Placement:
    """VRP waypoints chosen by one placement method, with their cost.

    Attributes:
        V: (n, 3) waypoints, world frame, m (read-only).
        g: g(V) of eq. (38), in [0, n].
        certified: the exact certificate proves g(V) = 0 (every hull point feasible).
        evaluations: g(V) or margin evaluations the method made.
        seconds: wall time of the method, s (the scene's preparation excluded).
        method: the method's name (one of :func:`method_names`).
        details: method-specific values (iterations, history, the policy's step, ...).
    """

    V: np.ndarray
    g: float
    certified: bool
    evaluations: int
    seconds: float
    method: str
    details: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        V = np.array(self.V, dtype=np.float64, copy=True)
        V.setflags(write=False)
        object.__setattr__(self, "V", V)
        object.__setattr__(self, "details", MappingProxyType(dict(self.details)))

    @property
    def cost(self) -> float:
        """g(V), the name the older result types use."""
        return self.g


def register_method(name: str, function: Callable[..., Placement]) -> None:
    """Add (or replace) a placement method: ``function(scene, **options) -> Placement``.

    ``scene`` is a :class:`dcm_gym.planning.scene.PreparedScenario`.
    """
    if not isinstance(name, str) or not name:
        raise InvalidArgumentError(f"name: expected a non-empty string, got {name!r}")
    _REGISTRY[name] = function


def canonical_method(name: str) -> str:
    """The method's name as :func:`place` knows it (old spellings mapped).

    Raises:
        InvalidArgumentError: an unknown method, with the known ones listed.
    """
    key = str(name).strip().lower() if isinstance(name, str) else name
    key = ALIASES.get(key, key)
    if key not in _REGISTRY and key not in _LAZY:
        raise InvalidArgumentError(f"method: unknown {name!r}; expected one of {method_names()}")
    return key


def method_names() -> tuple[str, ...]:
    """Every method :func:`place` accepts: the built-in ones, then any registered later."""
    extra = tuple(m for m in _REGISTRY if m not in METHODS)
    return METHODS + extra


def place(scene, method: str, **options) -> Placement:
    """Place the VRP waypoints of ``scene`` with ``method``.

    Args:
        scene: a Scenario (``dcm_gym.scenarios.load(name)``) or a
            :class:`~dcm_gym.planning.scene.PreparedScenario`.
        method: one of :func:`method_names` (old spellings accepted).
        **options: the method's options (see each method; unknown ones raise).

    Returns:
        The :class:`Placement`.

    Raises:
        InvalidArgumentError: an unknown method or option, or a bad option value.
    """
    from dcm_gym.planning.scene import prepare

    key = canonical_method(method)
    if key not in _REGISTRY:
        importlib.import_module(_LAZY[key])
    function = _REGISTRY[key]
    try:
        inspect.signature(function).bind(None, **options)
    except TypeError as error:
        raise InvalidArgumentError(f"options: {key!r} does not take them ({error})") from None
    return function(prepare(scene), **options)


def certified(scene, V) -> bool:
    """The exact certificate's verdict on V for a prepared scene (g(V) = 0 proven)."""
    from dcm_gym.planning.certificate import certificate_for

    return certificate_for(scene.cost_model).certify(V)


def result(scene, V, g, *, evaluations, seconds, method, **details) -> Placement:
    """A :class:`Placement` of V on ``scene``, its certificate checked here."""
    return Placement(
        V=V,
        g=float(g),
        certified=bool(g == 0.0 and certified(scene, V)),
        evaluations=int(evaluations),
        seconds=float(seconds),
        method=method,
        details=details,
    )


# ---------------------------------------------------------------------- built-in methods
def _rest(scene) -> Placement:
    return result(scene, scene.rest, scene.start_cost, evaluations=1, seconds=0.0, method="rest")


def _nelder_mead(scene, *, max_iterations: int = 200, V0=None) -> Placement:
    from dcm_gym.planning.optimize import nelder_mead

    start = time.perf_counter()
    V0 = scene.rest if V0 is None else V0
    found = nelder_mead(
        scene.scenario, V0=V0, max_iterations=max_iterations, cost_model=scene.cost_model
    )
    return _from_optimization(scene, found, "nelder_mead", time.perf_counter() - start)


def _cmaes(
    scene, *, max_evaluations: int = 440, seed: int = 0, sigma0: float = 0.03, V0=None
) -> Placement:
    from dcm_gym.planning.optimize import cmaes

    start = time.perf_counter()
    V0 = scene.rest if V0 is None else V0
    found = cmaes(
        scene.scenario,
        V0=V0,
        max_evaluations=int(max_evaluations),
        seed=seed,
        sigma0=sigma0,
        cost_model=scene.cost_model,
    )
    return _from_optimization(scene, found, "cmaes", time.perf_counter() - start)


def _from_optimization(scene, found, method: str, seconds: float) -> Placement:
    return result(
        scene,
        found.V,
        found.cost,
        evaluations=found.evaluations,
        seconds=seconds,
        method=method,
        iterations=int(found.iterations),
        initial_g=float(found.initial_cost),
        history=np.asarray(found.history, dtype=float).tolist(),
        message=found.message,
    )


def _margins_placement(scene, optimizer, method: str, V0, **options) -> Placement:
    """Run a margin optimizer (``robust_placement`` or ``margin_descent``) on a prepared scene."""
    start = time.perf_counter()
    V0 = scene.rest if V0 is None else V0
    found = optimizer(scene.scenario, V0, cost_model=scene.cost_model, **options)
    extra = {"iterations": int(found.iterations)} if hasattr(found, "iterations") else {}
    if hasattr(found, "history"):
        extra["history"] = list(found.history)
    return result(
        scene,
        found.V,
        found.cost,
        evaluations=found.evaluations,
        seconds=time.perf_counter() - start,
        method=method,
        margins=found.margins.tolist(),
        objective=float(found.objective),
        **extra,
    )


def _robust(
    scene,
    *,
    region: float = 0.3,
    max_evaluations: int = 1000,
    weight: float = 0.1,
    cap: float = 0.05,
    V0=None,
) -> Placement:
    from dcm_gym.planning.robust import robust_placement

    options = {"max_evaluations": max_evaluations}
    return _margins_placement(
        scene, robust_placement, "robust", V0, region=region, weight=weight, cap=cap, **options
    )


def _margin_descent(
    scene,
    *,
    region: float = 0.3,
    max_iterations: int = 20,
    weight: float = 0.1,
    cap: float = 0.05,
    radius: float = 0.05,
    smooth_iterations: int = 10,
    V0=None,
) -> Placement:
    from dcm_gym.planning.descent import margin_descent

    options = {"radius": radius, "smooth_iterations": smooth_iterations}
    options.update(max_iterations=max_iterations, region=region, weight=weight, cap=cap)
    return _margins_placement(scene, margin_descent, "margin_descent", V0, **options)


for _name, _function in (
    ("rest", _rest),
    ("nelder_mead", _nelder_mead),
    ("cmaes", _cmaes),
    ("robust", _robust),
    ("margin_descent", _margin_descent),
):
    register_method(_name, _function)
