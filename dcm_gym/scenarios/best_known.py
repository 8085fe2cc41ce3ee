"""Best-known g(V) of eq. (38) for every scene of the shipped suites, with its waypoints.

Written by ``benchmarks/best_known.py`` (every placement method with long budgets and
restarts, the lowest g kept, never replaced by a worse one) into
``dcm_gym/scenarios/data/best_known/<suite>.json``. A best-known g of 0 is proven: the exact
certificate (:mod:`dcm_gym.planning.certificate`) or the cost model's point-by-point check
found every hull point feasible. A best-known g above 0 is an upper bound on the optimum.
Its ``status`` says what is known below it: ``"infeasible_in_box"`` when
:func:`dcm_gym.planning.infeasibility.box_lower_bound` proves hull points infeasible at every V
of the box ``V_ini +- 0.3 m`` (``box_bound``: g >= ``lower_bound`` > 0 there, so no V of the
box reaches g = 0), else ``"unsolved"`` (neither the optimum nor a proof). Nelder-Mead
and CMA-ES search all of R^(n x 3), the other methods the box ``V_ini +- 0.3 m``, so the
best-known waypoints need not lie in that box.
"""

from __future__ import annotations

import json
from functools import lru_cache
from importlib import resources

import numpy as np

from dcm_gym.errors import ScenarioError

__all__ = ["SOLVED_GAP", "best_known", "best_known_entries", "best_known_waypoints"]

#: A scene counts as solved to its best-known g when a method's g is within this of it (every
#: table that reports "solved to best-known" uses it).
SOLVED_GAP = 1e-3


@lru_cache(maxsize=8)
def _load(suite: str) -> dict:
    from dcm_gym.scenarios.suites import SUITES

    if suite not in SUITES:
        raise ScenarioError(f"suite: unknown {suite!r}; expected one of {SUITES}")
    path = resources.files("dcm_gym.scenarios") / "data" / "best_known" / f"{suite}.json"
    if not path.is_file():
        raise ScenarioError(
            f"suite {suite!r}: no best-known file shipped (run benchmarks/best_known.py)"
        )
    data = json.loads(path.read_text())
    scenes = data.get("scenes") if isinstance(data, dict) else None
    if not isinstance(scenes, dict) or not scenes:
        raise ScenarioError(f"suite {suite!r}: the best-known file has no 'scenes' mapping")
    for name, entry in scenes.items():
        g = entry.get("g") if isinstance(entry, dict) else None
        if not isinstance(g, int | float) or not np.isfinite(g) or g < 0.0:
            raise ScenarioError(f"suite {suite!r}: scene {name!r} has no valid best-known g")
    return data


def best_known(suite: str) -> dict[str, float]:
    """``{scene name: best-known g}`` for a shipped suite.

    Raises:
        ScenarioError: an unknown suite, or no (valid) shipped file for it.
    """
    return {name: float(entry["g"]) for name, entry in _load(suite)["scenes"].items()}


def best_known_waypoints(suite: str) -> dict[str, np.ndarray]:
    """``{scene name: (n, 3) waypoints}`` that reach each scene's best-known g."""
    return {
        name: np.asarray(entry["V"], dtype=np.float64)
        for name, entry in _load(suite)["scenes"].items()
    }


def best_known_entries(suite: str) -> dict[str, dict]:
    """The whole record per scene: g, V, method, status, box bound (g > 0), each method's g."""
    return {name: dict(entry) for name, entry in _load(suite)["scenes"].items()}
