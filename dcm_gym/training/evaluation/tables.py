"""Per-method statistics of the comparison rows and their markdown table.

Statistics of g(V) (eq. (38)) over one group of scenarios, the wall times and g evaluations,
the gap to a suite's shipped best-known g, and (with rollouts) the rollout statistics of
:mod:`dcm_gym.training.evaluation.rollouts`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from dcm_gym.scenarios.best_known import SOLVED_GAP
from dcm_gym.training.evaluation.cases import _LABELS, _group_title
from dcm_gym.training.evaluation.robust import _policy_step_statistics, _robust_statistics
from dcm_gym.training.evaluation.rollouts import _rollout_cells, _rollout_statistics

__all__ = ["SOLVED_GAP", "markdown_table", "summarize"]


def summarize(
    rows: list[dict[str, Any]], methods: Sequence[str], group: str = "held_out"
) -> dict[str, dict[str, Any]]:
    """Per-method statistics over one group's rows, plus the toro_hemisphere result.

    When rows carry :data:`ROLLOUT_COLUMNS`, the rollout statistics cover the method's
    rolled-out rows of the group and of toro_hemisphere for ``group="held_out"`` (the
    default table), else of the group only.

    Args:
        rows: per scenario and method, as :func:`run_comparison` writes them.
        methods: the methods to summarize, in order (methods without rows are left out).
        group: ``"held_out"`` (default), a suite name, ``"user"`` or ``"toro"``; without rows
            of the group the statistics fall back to toro_hemisphere's.

    Returns:
        method -> ``{"mean_g", "median_g", "best_share", "seconds_mean", "seconds_median",
        "evaluations_mean", "n", "toro_g", "toro_seconds"}`` (NaN-free; None when missing),
        plus, on a suite with shipped best-known g, ``"mean_gap"`` (g minus the best-known
        g, averaged) and ``"solved_to_best"`` (share within :data:`SOLVED_GAP` of it),
        plus, with rollouts, ``"n_rollouts"``, ``"rollout_successes"``,
        ``"rollout_success_rate"``, ``"falls"`` (count), ``"causes"`` (cause -> count over
        the failed rollouts, in :data:`ROLLOUT_CAUSES` order, ``"planner"`` included),
        ``"durations_feasible_rate"``, ``"toro_rollout_success"`` and
        ``"toro_rollout_cause"`` (None when toro_hemisphere was not rolled out),
        plus, with robust rollouts, ``"robust"``: ``{"protocol", "n_plans",
        "nominal_successes", "nominal_success_rate", "robust_successes",
        "robust_success_rate", "mean_case_share", "cases" (case -> {"passed", "causes"})}``
        over the same rows, plus, for the policy methods, ``"policy_step"``: the distribution
        of the policy's nearest certified step s (``n``, ``certified``, ``min``, ``q25``,
        ``median``, ``q75``, ``max``, ``mean``, ``at_rest``, ``full``).
    """
    summary: dict[str, dict[str, Any]] = {}
    for method in methods:
        held = [r for r in rows if r["method"] == method and r["group"] == group]
        toro = [r for r in rows if r["method"] == method and r["group"] == "toro"]
        pool = held or toro
        if not pool:
            continue
        costs = np.array([r["g"] for r in pool])
        seconds = np.array([r["seconds"] for r in pool])
        summary[method] = {
            "label": _LABELS[method],
            "n": len(pool),
            "mean_g": float(costs.mean()),
            "median_g": float(np.median(costs)),
            "best_share": float(np.mean([r["best"] for r in pool])),
            "seconds_mean": float(seconds.mean()),
            "seconds_median": float(np.median(seconds)),
            "evaluations_mean": float(np.mean([r["evaluations"] for r in pool])),
            "toro_g": toro[0]["g"] if toro else None,
            "toro_seconds": toro[0]["seconds"] if toro else None,
            "over": group if held else "toro",
        }
        gaps = [r["gap"] for r in pool if "gap" in r]
        if gaps:  # a suite with shipped best-known g (dcm_gym.scenarios.best_known)
            summary[method]["mean_gap"] = float(np.mean(gaps))
            summary[method]["solved_to_best"] = float(np.mean(np.array(gaps) <= SOLVED_GAP))
        groups = ("held_out", "toro") if group == "held_out" else (group,)
        rolled = [
            r
            for r in rows
            if r["method"] == method and "rollout_success" in r and r["group"] in groups
        ]
        if rolled:
            summary[method].update(_rollout_statistics(rolled))
            robust = [r for r in rolled if "robust_success" in r]
            if robust:
                summary[method]["robust"] = _robust_statistics(robust)
        steps = _policy_step_statistics(pool)
        if steps is not None:
            summary[method]["policy_step"] = steps
    reference = summary.get("nelder_mead")
    for stats in summary.values():
        if reference is not None and stats["seconds_mean"] > 0.0:
            stats["speedup_vs_nm"] = reference["seconds_mean"] / stats["seconds_mean"]
        else:
            stats["speedup_vs_nm"] = None
    return summary


def markdown_table(summary: dict[str, dict[str, Any]]) -> str:
    """Markdown table of :func:`summarize`'s statistics.

    With rollout statistics in the summary, the columns "rollout success", "falls", "failure
    causes" (e.g. ``fell 1, slip 2``), "durations feasible" and "rollout toro_hemisphere"
    follow; without them the table is the g-only one.
    """
    with_rollouts = any("n_rollouts" in stats for stats in summary.values())
    with_gaps = any("mean_gap" in stats for stats in summary.values())
    header = (
        "| Method | mean g | median g | best on | s / scenario | g evals | vs NM time "
        "| g toro_hemisphere |"
    )
    rule = "|---|---|---|---|---|---|---|---|"
    if with_gaps:
        header += " gap to best-known g | solved to best-known |"
        rule += "---|---|"
    if with_rollouts:
        header += (
            " rollout success | falls | failure causes | durations feasible "
            "| rollout toro_hemisphere |"
        )
        rule += "---|---|---|---|---|"
    lines = [header, rule]
    for stats in summary.values():
        speed = stats["speedup_vs_nm"]
        toro = stats["toro_g"]
        if speed is None:
            versus = "-"
        elif stats is summary.get("nelder_mead"):
            versus = "reference"
        elif speed >= 1.0:
            versus = f"{speed:.3g}x faster"
        else:
            versus = f"{1.0 / speed:.3g}x slower"
        lines.append(
            f"| {stats['label']} | {stats['mean_g']:.4f} | {stats['median_g']:.4f} "
            f"| {100 * stats['best_share']:.0f} % | {_seconds(stats['seconds_mean'])} "
            f"| {stats['evaluations_mean']:.3g} "
            f"| {versus} "
            f"| {'-' if toro is None else f'{toro:.4f}'} |"
            + (_gap_cells(stats) if with_gaps else "")
            + (_rollout_cells(stats) if with_rollouts else "")
        )
    return "\n".join(lines)


def _gap_cells(stats: dict[str, Any]) -> str:
    if "mean_gap" not in stats:
        return " - | - |"
    return f" {stats['mean_gap']:.4f} | {100 * stats['solved_to_best']:.0f} % |"


def _seconds(value: float) -> str:
    if value >= 1.0:
        return f"{value:.2f}"
    if value >= 1e-3:
        return f"{1e3 * value:.1f} ms"
    return f"{1e6 * value:.0f} us"


def _table_header(policy, cases, nm_iterations: int, refine_iterations: int) -> str:
    counts: dict[str, int] = {}
    for group, _ in cases:
        counts[group] = counts.get(group, 0) + 1
    held = counts.pop("held_out", 0)
    counts.pop("toro", None)
    extra = "".join(f"; {_group_title(g).lower()}: {k}" for g, k in counts.items())
    text = (
        f"Held-out generated scenarios: {held}{extra}; Nelder-Mead: {nm_iterations} "
        f"iterations; refinement: {refine_iterations} iterations.\n"
    )
    if policy is not None:
        record = policy.record
        text += (
            f"Policy: {record.get('algo')} from {policy.path.name}, {record.get('timesteps')} "
            f"training steps, seed {record.get('seed')}, commit {record.get('commit')}.\n"
        )
    return text + "\n"
