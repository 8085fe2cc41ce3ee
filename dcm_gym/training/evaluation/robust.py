"""Robust success in the comparison: every plan rolled out under every disturbance case.

With ``robust=True`` (``dcm-gym evaluate --rollouts --robust``) the duration plan of each
rolled-out row (made once, in :func:`~dcm_gym.training.evaluation.cases.evaluate_case`) is
simulated again under every case of a disturbance protocol
(:func:`dcm_gym.sim.disturbances`); the cases are independent jobs for
:func:`dcm_gym.parallel.map_ordered`, so they run in parallel with ``workers`` or on Ray.

A robust row gets :data:`ROBUST_COLUMNS` and one ``robust:<case>`` column per case: ``ok`` or
the case's failure cause (``planner`` for every case when no durations were found). A plan is
robust when its nominal rollout and every case succeed. Per method, the statistics are the
nominal and robust success, the mean share of cases passed and, per case, the failure causes.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dcm_gym._atomic import save_figure

__all__ = ["ROBUST_COLUMNS", "case_column"]

#: Columns every robust row gets, besides one ``robust:<case>`` column per case.
ROBUST_COLUMNS = (
    "robust_success",
    "robust_share",
    "robust_passed",
    "robust_cases",
    "robust_protocol",
    "robust_failures",
)
#: Key of the duration plan a rolled-out row carries between the two stages (never written).
PLAN_KEY = "_plan"


def case_column(name: str) -> str:
    """The row column of one disturbance case's outcome."""
    return f"robust:{name}"


@dataclass(frozen=True)
class _CaseJob:
    """One plan under one disturbance case (picklable)."""

    row: int
    scenario: Any
    plan: Any
    disturbance: Any
    seed: int


def _run_case(job: _CaseJob) -> dict[str, Any]:
    """The outcome of one case: success, cause and where the failure happened."""
    from dcm_gym.sim.executability import simulate_verdict

    verdict = simulate_verdict(job.plan, job.scenario, seed=job.seed, disturbance=job.disturbance)
    return {
        "success": bool(verdict.success),
        "cause": str(verdict.cause),
        "stage": str(verdict.failure_stage),
        "limb": str(verdict.failure_limb),
        "body": str(verdict.failure_body),
        "simulated_seconds": float(verdict.simulated_seconds),
        "wall_seconds": float(verdict.wall_seconds),
    }


def _where(outcome: dict[str, Any]) -> str:
    touch = " on ".join(part for part in (outcome["limb"], outcome["body"]) if part)
    return "; ".join(part for part in (outcome["stage"], touch) if part)


def robust_rollouts(
    rows: list[dict[str, Any]],
    cases,
    protocol: str,
    *,
    seed: int = 0,
    workers: int = 1,
    ray_address: str | None = None,
    on_result=None,
) -> None:
    """Roll every planned row out under every case and add the robust columns (in place).

    Rows that carry :data:`PLAN_KEY` are the robust ones (a plan, or None when the planner
    found no durations); the key is removed from every row.

    Args:
        rows: the comparison's rows.
        cases: the protocol's :class:`~dcm_gym.sim.disturbance.Disturbance` cases.
        protocol: the protocol's name (for the ``robust_protocol`` column).
        seed: seed of each rollout's initial CoM offset (as the nominal rollout's).
        workers: worker processes (or local Ray CPUs).
        ray_address: a Ray address, or None.
        on_result: ``on_result(index, outcome)`` after each case (progress).
    """
    from dcm_gym.parallel import map_ordered

    cases = tuple(cases)
    jobs = [
        _CaseJob(k, row["_scenario"], row[PLAN_KEY], case, int(seed))
        for k, row in enumerate(rows)
        if row.get(PLAN_KEY) is not None
        for case in cases
    ]
    outcomes: dict[int, list[dict[str, Any]]] = {}
    results = map_ordered(
        _run_case, jobs, workers=workers, ray_address=ray_address, on_result=on_result
    )
    for job, outcome in zip(jobs, results, strict=True):
        outcomes.setdefault(job.row, []).append(outcome)
    for k, row in enumerate(rows):
        planned = PLAN_KEY in row
        row.pop(PLAN_KEY, None)
        row.pop("_scenario", None)
        if not planned:
            continue
        found = outcomes.get(k)
        if found is None:  # no durations: every case fails at the planner
            found = [
                dict(success=False, cause="planner", stage="", limb="", body="") for _ in cases
            ]
        passed = sum(o["success"] for o in found)
        row["robust_success"] = bool(row.get("rollout_success")) and passed == len(cases)
        row["robust_share"] = passed / len(cases)
        row["robust_passed"] = int(passed)
        row["robust_cases"] = len(cases)
        row["robust_protocol"] = str(protocol)
        failures = []
        for case, outcome in zip(cases, found, strict=True):
            row[case_column(case.name)] = "ok" if outcome["success"] else outcome["cause"]
            if not outcome["success"]:
                where = _where(outcome)
                text = f"{case.name}: {outcome['cause']}"
                failures.append(text + (f" ({where})" if where else ""))
        row["robust_failures"] = "; ".join(failures)


def _robust_statistics(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Robust statistics of one method's robust rows (see :func:`summarize`)."""
    names = [key[len("robust:") :] for key in rows[0] if key.startswith("robust:")]
    n = len(rows)
    per_case = {}
    for name in names:
        outcomes = [r.get(case_column(name), "") for r in rows]
        causes: dict[str, int] = {}
        for outcome in outcomes:
            if outcome != "ok":
                causes[outcome or "unknown"] = causes.get(outcome or "unknown", 0) + 1
        per_case[name] = {"passed": n - sum(causes.values()), "causes": causes}
    nominal = sum(bool(r["rollout_success"]) for r in rows)
    robust = sum(bool(r["robust_success"]) for r in rows)
    return {
        "protocol": str(rows[0]["robust_protocol"]),
        "n_plans": n,
        "nominal_successes": nominal,
        "nominal_success_rate": nominal / n,
        "robust_successes": robust,
        "robust_success_rate": robust / n,
        "mean_case_share": float(np.mean([r["robust_share"] for r in rows])),
        "cases": per_case,
    }


def robust_table(summary: dict[str, dict[str, Any]]) -> str:
    """Markdown tables of the robust statistics: per method, then per case (empty without)."""
    methods = [m for m in summary if "robust" in summary[m]]
    if not methods:
        return ""
    first = summary[methods[0]]["robust"]
    lines = [
        f"Robustness under the `{first['protocol']}` disturbance protocol "
        f"({len(first['cases'])} cases, unknown to the controller):",
        "",
        "| Method | plans | nominal success | robust success (all cases) "
        "| mean share of cases passed |",
        "|---|---|---|---|---|",
    ]
    for method in methods:
        stats = summary[method]["robust"]
        n = stats["n_plans"]
        lines.append(
            f"| {summary[method]['label']} | {n} "
            f"| {stats['nominal_successes']}/{n} ({100 * stats['nominal_success_rate']:.0f} %) "
            f"| {stats['robust_successes']}/{n} ({100 * stats['robust_success_rate']:.0f} %) "
            f"| {100 * stats['mean_case_share']:.0f} % |"
        )
    lines += ["", "| Case | " + " | ".join(summary[m]["label"] for m in methods) + " |"]
    lines.append("|---|" + "---|" * len(methods))
    for name in first["cases"]:
        cells = []
        for method in methods:
            stats = summary[method]["robust"]
            case = stats["cases"].get(name, {"passed": 0, "causes": {}})
            causes = ", ".join(f"{c} {k}" for c, k in case["causes"].items())
            cell = f"{case['passed']}/{stats['n_plans']}"
            cells.append(cell + (f" ({causes})" if causes else ""))
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _policy_step_statistics(rows: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The distribution of the policy's nearest certified step s over its certified rows."""
    steps = np.array(
        [r["policy_step"] for r in rows if "policy_step" in r and r.get("policy_certified")],
        dtype=float,
    )
    total = sum("policy_step" in r for r in rows)
    if total == 0:
        return None
    out: dict[str, Any] = {"n": int(total), "certified": int(steps.size)}
    if steps.size:
        q = np.quantile(steps, [0.0, 0.25, 0.5, 0.75, 1.0])
        out.update(
            min=float(q[0]),
            q25=float(q[1]),
            median=float(q[2]),
            q75=float(q[3]),
            max=float(q[4]),
            mean=float(steps.mean()),
            at_rest=int(np.sum(steps == 0.0)),
            full=int(np.sum(steps == 1.0)),
        )
    return out


def policy_step_line(summary: dict[str, dict[str, Any]]) -> str:
    """One line on the policy's nearest-step share s (empty when no policy row has it)."""
    stats = summary.get("policy", {}).get("policy_step")
    if not stats:
        return ""
    text = (
        f"Policy's nearest certified step s (share of its proposal kept, 1 = all): "
        f"{stats['certified']} of {stats['n']} proposals certified"
    )
    if stats["certified"]:
        text += (
            f"; s over them: min {stats['min']:.3f}, quartiles {stats['q25']:.3f} / "
            f"{stats['median']:.3f} / {stats['q75']:.3f}, max {stats['max']:.3f}, mean "
            f"{stats['mean']:.3f}; s = 0 (V_ini certified) {stats['at_rest']}, s = 1 "
            f"{stats['full']}"
        )
    return text + "."


def robust_figure(out: Path, summary: dict[str, dict[str, Any]]) -> str | None:
    """``robust_success.png``: per method, nominal and robust success and each case's passes."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    methods = [m for m in summary if "robust" in summary[m]]
    if not methods:
        return None
    names = list(summary[methods[0]]["robust"]["cases"])
    figure = Figure(figsize=(11, 4), dpi=110)
    FigureCanvasAgg(figure)
    left, right = figure.subplots(1, 2, gridspec_kw={"width_ratios": [1, 2]})
    width = 0.8 / len(methods)
    positions = np.arange(3)
    for index, method in enumerate(methods):
        stats = summary[method]["robust"]
        values = [
            stats["nominal_success_rate"],
            stats["robust_success_rate"],
            stats["mean_case_share"],
        ]
        left.bar(
            positions + (index - (len(methods) - 1) / 2) * width,
            values,
            width,
            color=f"C{index}",
            label=summary[method]["label"],
        )
        shares = [stats["cases"][c]["passed"] / stats["n_plans"] for c in names]
        right.bar(
            np.arange(len(names)) + (index - (len(methods) - 1) / 2) * width,
            shares,
            width,
            color=f"C{index}",
            label=summary[method]["label"],
        )
    left.set_xticks(positions, ["nominal", "robust\n(all cases)", "mean share\nof cases"])
    left.set_ylim(0.0, 1.05)
    left.set_ylabel("share of plans")
    left.legend(fontsize=7)
    protocol = summary[methods[0]]["robust"]["protocol"]
    left.set_title(f"`{protocol}` protocol, n = {summary[methods[0]]['robust']['n_plans']}")
    right.set_xticks(np.arange(len(names)), names, rotation=30, ha="right", fontsize=7)
    right.set_ylim(0.0, 1.05)
    right.set_ylabel("share of plans passing the case")
    right.set_title("per disturbance case", fontsize=9)
    figure.tight_layout()
    path = Path(out) / "robust_success.png"
    save_figure(figure, path)
    return str(path)
