"""The methods compared, the scenarios they run on, and one scenario's evaluation.

Each method starts from the rest VRPs ``V_ini`` of eq. (36) and runs through
:func:`dcm_gym.planning.place`; a row reports the g(V) of eq. (38) of its final waypoints.
:func:`evaluate_case` is a module-level function of one picklable :class:`_Job`, so that
:func:`dcm_gym.parallel.map_ordered` can run scenarios in worker processes or Ray tasks.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dcm_gym.errors import InvalidArgumentError
from dcm_gym.training.evaluation.robust import PLAN_KEY
from dcm_gym.training.evaluation.rollouts import _rollout_columns, _rollout_function

__all__ = ["METHODS", "evaluate_case"]

METHODS = (
    "rest",
    "nelder_mead",
    "cmaes",
    "margin_descent",
    "policy",
    "policy+nm",
    "policy+descent",
)
_LABELS = {
    "rest": "rest VRPs (36)",
    "nelder_mead": "Nelder-Mead",
    "cmaes": "CMA-ES",
    "policy": "policy",
    "margin_descent": "margin descent",
    "policy+nm": "policy + Nelder-Mead",
    "policy+descent": "policy + margin descent",
}
_TIE = 1e-9


def _cases(include_toro, n_scenarios, held_out_seed, suites, scenario_paths) -> list[tuple]:
    """(group, scenario) pairs to evaluate, in report order."""
    from dcm_gym import scenarios
    from dcm_gym.scenarios.suites import suite

    if isinstance(suites, str) or isinstance(scenario_paths, str | Path):
        raise InvalidArgumentError("suites and scenario_paths: expected lists, got one string")
    cases: list[tuple[str, Any]] = []
    if include_toro:
        cases.append(("toro", scenarios.load("toro_hemisphere")))
    if int(n_scenarios) > 0:
        cases += [("held_out", s) for s in scenarios.held_out(int(n_scenarios), seed=held_out_seed)]
    for name in suites:
        cases += [(str(name), s) for s in suite(name)]
    cases += [("user", scenarios.load(p)) for p in scenario_paths]
    if not cases:
        raise InvalidArgumentError(
            "n_scenarios: no scenario to evaluate (0, no toro, no suite and no scenario file)"
        )
    return cases


def _group_title(group: str) -> str:
    if group == "user":
        return "User scenarios"
    if group == "held_out":
        return "Held-out generated scenarios"
    if group == "toro":
        return "toro_hemisphere"
    return f"Suite `{group}`"


@dataclass(frozen=True)
class _Job:
    """One scenario's evaluation, everything a worker needs (picklable)."""

    group: str
    scenario: Any
    methods: tuple[str, ...]
    nm_iterations: int
    refine_iterations: int
    cmaes_evaluations: int | None
    policy_path: str | None
    rollout: bool
    rollout_seed: int
    robust: bool = False


_POLICIES: dict[str | None, Any] = {}


def _policy(path: str | None):
    """The policy of ``path`` (None: the shipped one), loaded once per process."""
    if path not in _POLICIES:
        from dcm_gym.training.policy import load_policy, load_shipped_policy

        _POLICIES[path] = load_shipped_policy() if path is None else load_policy(path)
    return _POLICIES[path]


def evaluate_case(job: _Job) -> list[dict[str, Any]]:
    """Every method of ``job`` on its scenario: the rows of one scenario, in method order.

    A module-level function of one picklable job, so that :func:`dcm_gym.parallel.map_ordered`
    can run it in worker processes or Ray tasks; the rows depend only on the job. With
    ``job.robust`` each rolled-out row also carries its duration plan (or None) and scenario
    under private keys, for the disturbance cases of
    :func:`~dcm_gym.training.evaluation.robust.robust_rollouts`, which removes them.
    """
    from dcm_gym.planning.certificate import certificate_for
    from dcm_gym.planning.placement import place
    from dcm_gym.planning.scene import prepare

    scenario, chosen = job.scenario, job.methods
    start = time.perf_counter()
    entry = prepare(scenario)
    certificate_for(entry.cost_model)  # shared preparation of the policy's check
    prep_seconds = time.perf_counter() - start
    results: dict[str, tuple[float, float, int]] = {}
    finals: dict[str, np.ndarray] = {}  # each method's waypoints, those of its reported g
    placements = {}
    proposal = None  # the policy's own placement, whose nearest step s the rows report
    if "rest" in chosen:
        placements["rest"] = place(entry, "rest")
        results["rest"] = (entry.start_cost, prep_seconds, 1)
    nm_evaluations = None
    if "nelder_mead" in chosen:
        placements["nelder_mead"] = place(entry, "nelder_mead", max_iterations=job.nm_iterations)
        nm_evaluations = placements["nelder_mead"].evaluations
    if "cmaes" in chosen:
        budget = job.cmaes_evaluations or nm_evaluations or 22 * job.nm_iterations // 10
        placements["cmaes"] = place(entry, "cmaes", max_evaluations=int(budget), seed=0)
    if "margin_descent" in chosen:
        placements["margin_descent"] = place(entry, "margin_descent")
    if {"policy", "policy+nm", "policy+descent"} & set(chosen):
        policy = _policy(job.policy_path)
        placed = proposal = place(entry, "policy", policy=policy)
        if "policy" in chosen:
            placements["policy"] = placed
        if "policy+nm" in chosen:
            placements["policy+nm"] = place(
                entry, "policy+nm", start=placed, refine_iterations=job.refine_iterations
            )
        if "policy+descent" in chosen:
            placements["policy+descent"] = place(entry, "policy+descent", start=placed)
    for method in chosen:
        placed = placements[method]
        if method != "rest":
            results[method] = (placed.g, placed.seconds, placed.evaluations)
        finals[method] = np.array(placed.V)
    best = min(cost for cost, _, _ in results.values())
    reference = _best_known(job.group).get(scenario.name)
    rollout = _rollout_function() if job.rollout else None
    rows = []
    for method, (cost, seconds, evaluations) in results.items():
        row = {
            "scenario": scenario.name,
            "group": job.group,
            "n_waypoints": int(scenario.n_waypoints),
            "method": method,
            "g": float(cost),
            "g_start": float(entry.start_cost),
            "seconds": float(seconds),
            "evaluations": int(evaluations),
            "best": bool(cost <= best + _TIE),
        }
        if reference is not None:
            row["best_known_g"] = float(reference)
            row["gap"] = float(cost - reference)
        if method in ("policy", "policy+nm", "policy+descent") and proposal is not None:
            details = proposal.details
            if "step" in details:  # the nearest certified step s of the policy's proposal
                row["policy_step"] = float(details["step"])
                row["policy_certified"] = bool(details.get("proposal_certified", False))
        if rollout is not None and job.robust:
            plan, verdict = _plan_verdict(finals[method], scenario)
            if plan is not None:
                verdict = _simulate_verdict(plan, scenario, seed=job.rollout_seed)
            row.update(_rollout_columns(verdict))
            row[PLAN_KEY], row["_scenario"] = plan, scenario
        elif rollout is not None:
            verdict = rollout(scenario, finals[method], seed=job.rollout_seed)
            row.update(_rollout_columns(verdict))
        rows.append(row)
    return rows


def _plan_verdict(V, scenario):
    from dcm_gym.sim.executability import plan_verdict

    return plan_verdict(V, scenario)


def _simulate_verdict(plan, scenario, *, seed: int):
    from dcm_gym.sim.executability import simulate_verdict

    return simulate_verdict(plan, scenario, seed=seed)


def _best_known(group: str) -> dict[str, float]:
    """The shipped best-known g of a suite's scenes ({} for other groups or no file)."""
    from dcm_gym.errors import ScenarioError
    from dcm_gym.scenarios import best_known
    from dcm_gym.scenarios.suites import SUITES

    if group not in SUITES:
        return {}
    try:
        return best_known(group)
    except ScenarioError:
        return {}
