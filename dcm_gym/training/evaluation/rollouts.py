"""PyBullet rollouts in the comparison: the row columns, their statistics and table cells.

Every method's final waypoints V go through
:func:`dcm_gym.sim.executability.rollout_waypoints` (the duration planner, then a PyBullet
rollout); a rolled-out row gets :data:`ROLLOUT_COLUMNS`, and a failure is attributed to one of
:data:`ROLLOUT_CAUSES` (``planner`` when no feasible durations were found), with where it
happened: the time and DCM phase (``rollout_phase``, 0-based; -1 without a failure or in the
final hold), the limbs swinging (``rollout_stage``), the limb or link and the world body it
touched (``rollout_limb``, ``rollout_body``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from dcm_gym.errors import InvalidArgumentError

__all__ = ["ROLLOUT_CAUSES", "ROLLOUT_COLUMNS"]

#: Columns a rolled-out row gets (rows that were not rolled out have none of these keys).
ROLLOUT_COLUMNS = (
    "rollout_success",
    "rollout_fell",
    "rollout_cause",
    "durations_feasible",
    "rollout_com_error_max",
    "rollout_detail",
    "rollout_failure_time",
    "rollout_phase",
    "rollout_stage",
    "rollout_limb",
    "rollout_body",
)
#: Failure causes in report order: the duration planner's, then the rollout monitor's.
ROLLOUT_CAUSES = ("planner", "fell", "unplanned contact", "slip", "tracking")
_CAUSE_COLORS = {
    "planner": "tab:gray",
    "fell": "tab:red",
    "unplanned contact": "tab:orange",
    "slip": "tab:purple",
    "tracking": "tab:blue",
}


def _rollout_function():
    """:func:`~dcm_gym.sim.executability.rollout_waypoints`, or a clear error without pybullet."""
    try:
        from dcm_gym.sim.executability import rollout_waypoints
    except ModuleNotFoundError as error:
        if (error.name or "").split(".")[0] not in ("pybullet", "pybullet_utils"):
            raise
        raise InvalidArgumentError(
            "rollouts: PyBullet rollouts need pybullet; install the `sim` extra "
            "(pip install 'dcm_gym[sim]') or run without rollouts"
        ) from error
    return rollout_waypoints


def _rollout_columns(verdict) -> dict[str, Any]:
    """The :data:`ROLLOUT_COLUMNS` of a row from a rollout verdict."""
    return {
        "rollout_success": bool(verdict.success),
        "rollout_fell": bool(verdict.fell),
        "rollout_cause": str(verdict.cause),
        "durations_feasible": bool(verdict.durations_feasible),
        "rollout_com_error_max": float(verdict.com_error_max),
        "rollout_detail": str(verdict.detail),
        "rollout_failure_time": float(verdict.failure_time),
        "rollout_phase": int(verdict.failure_phase),
        "rollout_stage": str(verdict.failure_stage),
        "rollout_limb": str(verdict.failure_limb),
        "rollout_body": str(verdict.failure_body),
    }


def _rollout_statistics(rolled: list[dict[str, Any]]) -> dict[str, Any]:
    """Rollout statistics of one method's rolled-out rows (see :func:`summarize`)."""
    failed = [r for r in rolled if not r["rollout_success"]]
    counts: dict[str, int] = {}
    for r in failed:
        cause = r["rollout_cause"] or "unknown"
        counts[cause] = counts.get(cause, 0) + 1
    order = [c for c in ROLLOUT_CAUSES if c in counts] + sorted(set(counts) - set(ROLLOUT_CAUSES))
    toro = [r for r in rolled if r["group"] == "toro"]
    successes = len(rolled) - len(failed)
    return {
        "n_rollouts": len(rolled),
        "rollout_successes": successes,
        "rollout_success_rate": successes / len(rolled),
        "falls": sum(bool(r["rollout_fell"]) for r in rolled),
        "causes": {cause: counts[cause] for cause in order},
        "durations_feasible_rate": float(np.mean([bool(r["durations_feasible"]) for r in rolled])),
        "toro_rollout_success": bool(toro[0]["rollout_success"]) if toro else None,
        "toro_rollout_cause": str(toro[0]["rollout_cause"]) if toro else None,
    }


def _rollout_cells(stats: dict[str, Any]) -> str:
    """The rollout cells of one table line (``-`` for a method without rollouts)."""
    if "n_rollouts" not in stats:
        return " - | - | - | - | - |"
    n = stats["n_rollouts"]
    feasible = round(stats["durations_feasible_rate"] * n)
    causes = ", ".join(f"{cause} {count}" for cause, count in stats["causes"].items()) or "-"
    toro = stats["toro_rollout_success"]
    if toro is None:
        toro_cell = "-"
    else:
        toro_cell = "success" if toro else f"failed ({stats['toro_rollout_cause'] or 'unknown'})"
    return (
        f" {stats['rollout_successes']}/{n} ({100 * stats['rollout_success_rate']:.0f} %) "
        f"| {stats['falls']} | {causes} "
        f"| {feasible}/{n} ({100 * stats['durations_feasible_rate']:.0f} %) | {toro_cell} |"
    )


def _postfix(text: str, rolled: list[bool]) -> str:
    """Progress-bar postfix: the current step, and the rollouts so far when any."""
    if not rolled:
        return text
    return f"{text} | rollouts {sum(rolled)}/{len(rolled)} ok"


def _rollout_header(limit: int | None, seed: int, count: int, include_toro: bool) -> str:
    where = (
        "every scenario" if limit is None else f"the first {int(limit)} scenario(s) of each group"
    )
    if limit is not None and include_toro:
        where = "toro_hemisphere and " + where
    return (
        f"Rollouts: {count}, every method's final waypoints on {where} (duration planner, "
        f"then PyBullet; seed {int(seed)}); cause `planner`: no feasible durations.\n\n"
    )
