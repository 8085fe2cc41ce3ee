"""Compare learned VRP placement with the paper's optimizers on g(V) of eq. (38).

Methods, each started from the rest VRPs ``V_ini`` of (36):

* ``rest``: ``V_ini`` itself (the paper's starting point);
* ``nelder_mead``: Nelder-Mead on g(V), ``nm_iterations`` iterations (200 as in the paper);
* ``cmaes``: CMA-ES on g(V), the stronger black-box baseline;
* ``margin_descent``: a trust-region bundle method on the certificate margins with their exact
  gradient (:mod:`dcm_gym.planning.descent`);
* ``policy``: the trained policy (:meth:`TrainedPolicy.place`). A one-step policy proposes all
  waypoints at once without evaluating g and checks the proposal with the exact certificate
  of :mod:`dcm_gym.planning.certificate`; only a rejected proposal costs one g(V), to return
  the better of it and ``V_ini``. Multi-step policies run one deterministic episode (one g per
  step) and return its best waypoints;
* ``policy+nm``: the policy's waypoints refined by a short Nelder-Mead run (skipped at g = 0);
* ``policy+descent``: the policy's waypoints refined by margin descent (skipped when certified).

Every method runs through :func:`dcm_gym.planning.place`.

Scenarios: ``toro_hemisphere`` (Section VI) and ``n_scenarios`` held-out generated scenarios.
Wall times exclude the per-scenario preparation every method shares (rest VRPs (36), the
cost model and its certificate), which is reported separately as the time of ``rest``. The
g of a method's result is computed outside its timing when the method did not need it.

Rollouts (``rollouts=True``, ``dcm-gym evaluate --rollouts``): every method's final waypoints
V (the ones whose g is reported) go through
:func:`dcm_gym.sim.executability.rollout_waypoints`: the duration planner, then a PyBullet
rollout. Each rolled-out row gets :data:`ROLLOUT_COLUMNS`; the summary adds the success rate,
falls, failure causes (``planner`` when the duration planner found no feasible durations, so
that a failure is attributed to planning, else the controller's ``fell``, ``slip``,
``unplanned contact`` or ``tracking``) and the share of feasible durations, and the table and
``rollout_success.png`` show them. Rollouts are outside every method's timing.
"""

from __future__ import annotations

import csv
import json
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dcm_gym.errors import InvalidArgumentError

__all__ = [
    "METHODS",
    "ROLLOUT_COLUMNS",
    "ROLLOUT_CAUSES",
    "run_comparison",
    "evaluate_case",
    "summarize",
    "markdown_table",
    "read_monitor_logs",
]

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
#: A scene counts as solved to its best-known g when a method's g is within this of it.
SOLVED_GAP = 1e-3

#: Columns a rolled-out row gets (rows that were not rolled out have none of these keys).
ROLLOUT_COLUMNS = (
    "rollout_success",
    "rollout_fell",
    "rollout_cause",
    "durations_feasible",
    "rollout_com_error_max",
    "rollout_detail",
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


def run_comparison(
    out_dir: str | Path,
    policy_path: str | Path | None = None,
    n_scenarios: int = 50,
    nm_iterations: int = 200,
    *,
    refine_iterations: int = 30,
    cmaes_evaluations: int | None = None,
    include_toro: bool = True,
    held_out_seed: int = 0,
    suites: Sequence[str] = (),
    scenario_paths: Sequence[str | Path] = (),
    methods: Sequence[str] = METHODS,
    progress: bool = True,
    figures: bool = True,
    rollouts: bool = False,
    rollout_seed: int = 0,
    rollout_limit: int | None = None,
    workers: int = 1,
    ray_address: str | None = None,
) -> dict[str, Any]:
    """Run every method on the evaluation scenarios and write a table and figures.

    Args:
        out_dir: folder for ``results.csv``, ``results.json``, ``table.md`` and the figures.
        policy_path: a trained policy folder; default the shipped policy.
        n_scenarios: held-out generated scenarios (``dcm_gym.scenarios.held_out``), >= 0.
        nm_iterations: Nelder-Mead iterations (the paper's 200).
        refine_iterations: Nelder-Mead iterations after the policy in ``policy+nm``.
        cmaes_evaluations: CMA-ES evaluation budget; default the evaluations Nelder-Mead used
            on the same scenario.
        include_toro: evaluate ``toro_hemisphere`` too (reported in its own column).
        held_out_seed: offset into the held-out seed range.
        suites: names of shipped suites (:func:`dcm_gym.scenarios.suite`) to evaluate too;
            their rows have ``group`` = the suite name and the table gets one section each.
        scenario_paths: a user's scenario YAML files (or shipped names), group ``user``.
        methods: subset of :data:`METHODS` to run.
        progress: show a tqdm progress bar (with the rollout count when rolling out).
        figures: write ``g_bar.png``, ``g_vs_time.png`` and ``training_curves.png``, and
            ``rollout_success.png`` when rollouts ran.
        rollouts: roll out every method's final waypoints in PyBullet (needs the ``sim``
            extra) and add :data:`ROLLOUT_COLUMNS` to the rolled-out rows.
        rollout_seed: seed of each rollout's initial CoM offset.
        rollout_limit: roll out on ``toro_hemisphere`` (when included) and the first
            ``rollout_limit`` scenarios of each other group (held-out, each suite, the
            user's) only; default every scenario. Rows of the
            other scenarios lack the rollout keys in ``rows`` and ``results.json`` and have
            empty rollout cells in ``results.csv`` (whose header is the union of all keys).
        workers: worker processes (>= 1), or the CPUs of a local Ray with
            ``ray_address="local"``. Every scenario is evaluated on its own (seeded), so the
            rows equal a serial run's except for the wall-clock ``seconds``.
        ray_address: run on Ray: ``"auto"`` (a running cluster), a ``ray://`` address, or
            ``"local"``; needs the ``ray`` extra.

    Returns:
        ``{"out_dir", "summary" (method -> statistics over the held-out rows, or the first
        group evaluated), "groups" (group -> such a summary), "rows" (per scenario and
        method), "table" (markdown), "figures" (paths), "policy" (its record)}``.

    Raises:
        InvalidArgumentError: unknown method, negative counts, no scenario at all, bad
            ``workers`` / ``ray_address``, or ``rollouts`` without pybullet installed.
        ScenarioError: an unknown suite or an unreadable scenario file.
    """
    from tqdm.auto import tqdm

    from dcm_gym.parallel import check_parallel_arguments, map_ordered
    from dcm_gym.planning.placement import ALIASES
    from dcm_gym.runs import make_run_dir

    if isinstance(methods, str):
        methods = (methods,)
    methods = [ALIASES.get(str(m).strip().lower(), m) for m in methods]
    unknown = set(methods) - set(METHODS)
    if unknown:
        raise InvalidArgumentError(f"methods: unknown {sorted(unknown)}; expected {METHODS}")
    if int(n_scenarios) < 0 or int(nm_iterations) < 1 or int(refine_iterations) < 0:
        raise InvalidArgumentError(
            "n_scenarios must be >= 0, nm_iterations >= 1 and refine_iterations >= 0, got "
            f"{n_scenarios}, {nm_iterations}, {refine_iterations}"
        )
    if cmaes_evaluations is not None and int(cmaes_evaluations) < 1:
        raise InvalidArgumentError(
            f"cmaes_evaluations: must be >= 1 or None, got {cmaes_evaluations}"
        )
    if rollout_limit is not None and int(rollout_limit) < 0:
        raise InvalidArgumentError(f"rollout_limit: must be >= 0 or None, got {rollout_limit}")
    workers, ray_address = check_parallel_arguments(workers, ray_address)
    if rollouts:
        _rollout_function()  # a clear error without pybullet, before any work
    chosen = [m for m in METHODS if m in methods]
    cases = _cases(include_toro, n_scenarios, held_out_seed, suites, scenario_paths)
    out = make_run_dir("evaluate", out_dir)

    policy = None
    if {"policy", "policy+nm", "policy+descent"} & set(chosen):
        policy = _policy(None if policy_path is None else str(policy_path))

    jobs = []
    seen: dict[str, int] = {}  # scenes so far per group, for rollout_limit
    for group, scenario in cases:
        roll_here = rollouts and (
            group == "toro" or rollout_limit is None or seen.get(group, 0) < int(rollout_limit)
        )
        seen[group] = seen.get(group, 0) + 1
        jobs.append(
            _Job(
                group=group,
                scenario=scenario,
                methods=tuple(chosen),
                nm_iterations=int(nm_iterations),
                refine_iterations=int(refine_iterations),
                cmaes_evaluations=cmaes_evaluations,
                policy_path=None if policy_path is None else str(policy_path),
                rollout=bool(roll_here),
                rollout_seed=int(rollout_seed),
            )
        )

    rolled: list[bool] = []  # rollout successes so far, for the progress bar
    bar = tqdm(total=len(jobs), desc="evaluate", disable=not progress)

    def advance(index: int, case_rows: list[dict[str, Any]]) -> None:
        rolled.extend(r["rollout_success"] for r in case_rows if "rollout_success" in r)
        bar.set_postfix_str(_postfix(jobs[index].scenario.name, rolled))
        bar.update(1)

    rows: list[dict[str, Any]] = []
    for case_rows in map_ordered(
        evaluate_case, jobs, workers=workers, ray_address=ray_address, on_result=advance
    ):
        rows += case_rows
    bar.close()

    groups = list(dict.fromkeys(r["group"] for r in rows))
    group_summaries = {
        g: summarize(rows, chosen, group=g) for g in groups if g != "toro" or len(groups) == 1
    }
    main_group = "held_out" if "held_out" in groups else next(iter(group_summaries), "toro")
    summary = summarize(rows, chosen, group=main_group)
    table = markdown_table(summary)
    if main_group not in ("held_out", "toro"):
        count = len({r["scenario"] for r in rows if r["group"] == main_group})
        table = f"**{_group_title(main_group)}** ({count} scenes)\n\n" + table
    for g, stats in group_summaries.items():
        if g != main_group:
            count = len({r["scenario"] for r in rows if r["group"] == g})
            table += f"\n\n**{_group_title(g)}** ({count} scenes)\n\n" + markdown_table(stats)
    _write_rows(out, rows)
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    (out / "groups.json").write_text(json.dumps(group_summaries, indent=2))
    header = _table_header(policy, cases, nm_iterations, refine_iterations)
    if rollouts:
        header += _rollout_header(rollout_limit, rollout_seed, len(rolled), include_toro)
    (out / "table.md").write_text(header + table + "\n")
    written: list[str] = []
    if figures:
        written = _figures(out, rows, summary, policy)
    return {
        "out_dir": str(out),
        "summary": summary,
        "groups": group_summaries,
        "rows": rows,
        "table": table,
        "figures": written,
        "policy": None if policy is None else dict(policy.record),
    }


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
    can run it in worker processes or Ray tasks; the rows depend only on the job.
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
        placed = place(entry, "policy", policy=policy)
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
        if rollout is not None:
            verdict = rollout(scenario, finals[method], seed=job.rollout_seed)
            row.update(_rollout_columns(verdict))
        rows.append(row)
    return rows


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
        ``"toro_rollout_cause"`` (None when toro_hemisphere was not rolled out).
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


def read_monitor_logs(folder: str | Path) -> list[dict[str, np.ndarray]]:
    """Read SB3 Monitor CSVs (``*.monitor.csv``) of a run: per file, arrays ``r``, ``l``, ``t``."""
    logs = []
    for path in sorted(Path(folder).glob("**/*.monitor.csv")):
        lines = path.read_text().splitlines()
        body = [line for line in lines if not line.startswith("#")]
        if len(body) < 2:
            continue
        reader = csv.DictReader(body)
        records = list(reader)
        if not records:
            continue
        logs.append(
            {
                key: np.array([float(r[key]) for r in records])
                for key in ("r", "l", "t")
                if key in records[0]
            }
        )
    return logs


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


def _write_rows(out: Path, rows: list[dict[str, Any]]) -> None:
    (out / "results.json").write_text(json.dumps(rows, indent=1))
    if not rows:
        return
    fields = list(dict.fromkeys(key for row in rows for key in row))  # rollout keys may be partial
    with (out / "results.csv").open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields, restval="")
        writer.writeheader()
        writer.writerows(rows)


def _figures(out: Path, rows, summary, policy) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    written = []
    methods = list(summary)
    labels = [summary[m]["label"] for m in methods]

    figure = Figure(figsize=(7, 3.5), dpi=110)
    axes = figure.subplots()
    means = [summary[m]["mean_g"] for m in methods]
    medians = [summary[m]["median_g"] for m in methods]
    positions = np.arange(len(methods))
    axes.bar(positions, means, color="tab:blue", alpha=0.7, label="mean")
    axes.plot(positions, medians, "D", color="k", label="median")
    axes.set_xticks(positions, labels, rotation=15, fontsize=8)
    axes.set_ylabel("final g(V) (38)")
    axes.set_title(f"held-out scenarios (n = {summary[methods[0]]['n']})", fontsize=9)
    axes.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(out / "g_bar.png")
    written.append(str(out / "g_bar.png"))

    figure = Figure(figsize=(6, 4), dpi=110)
    axes = figure.subplots()
    for index, method in enumerate(methods):
        points = [r for r in rows if r["method"] == method and r["group"] == "held_out"]
        color = f"C{index}"
        if points:
            axes.scatter(
                [max(r["seconds"], 1e-6) for r in points],
                [r["g"] for r in points],
                s=8,
                alpha=0.3,
                color=color,
            )
        axes.scatter(
            max(summary[method]["seconds_mean"], 1e-6),
            summary[method]["mean_g"],
            s=80,
            marker="*",
            color=color,
            edgecolor="k",
            label=summary[method]["label"],
        )
    axes.set_xscale("log")
    axes.set_xlabel("wall time per scenario (s)")
    axes.set_ylabel("final g(V)")
    axes.legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(out / "g_vs_time.png")
    written.append(str(out / "g_vs_time.png"))

    if policy is not None:
        logs = read_monitor_logs(policy.path)
        found = [
            f
            for f in (
                Path(policy.path) / "evaluations.npz",
                Path(policy.path) / "eval" / "evaluations.npz",
            )
            if f.is_file()
        ]  # an exported policy folder, or a training run folder
        validation = np.load(found[0]) if found else None
        if logs or validation is not None:
            figure = Figure(figsize=(10 if validation is not None else 6, 3.5), dpi=110)
            panels = figure.subplots(1, 2 if validation is not None else 1, squeeze=False)[0]
            axes = panels[0]
            for index, log in enumerate(logs):
                steps = np.cumsum(log["l"])
                window = max(1, min(50, len(log["r"]) // 10))
                smooth = np.convolve(log["r"], np.ones(window) / window, mode="valid")
                axes.plot(steps[window - 1 :], smooth, color=f"C{index}", linewidth=0.8)
            axes.set_xlabel("environment steps (per training env)")
            axes.set_ylabel("episode return (sum of -g)")
            axes.set_title(f"training curves ({len(logs)} Monitor logs)", fontsize=9)
            if validation is not None:
                axes = panels[1]
                mean_g = -validation["results"].mean(axis=1)
                axes.plot(validation["timesteps"], mean_g, "o-", color="C3", markersize=3)
                selected = policy.record.get("selected_checkpoint")
                if selected is not None and selected in set(validation["timesteps"].tolist()):
                    at = int(np.flatnonzero(validation["timesteps"] == selected)[0])
                    axes.plot([selected], [mean_g[at]], "k*", markersize=10, label="shipped")
                    axes.legend(fontsize=7)
                axes.set_xlabel("environment steps (0: after pretraining)")
                axes.set_ylabel("mean g, deterministic")
                axes.set_title("EvalCallback on validation scenarios", fontsize=9)
            figure.tight_layout()
            figure.savefig(out / "training_curves.png")
            written.append(str(out / "training_curves.png"))

    if any("n_rollouts" in stats for stats in summary.values()):
        written.append(_rollout_figure(out, summary))
    return written


def _rollout_figure(out: Path, summary) -> str:
    """``rollout_success.png``: per method, the shares of successes and of each failure cause."""
    from matplotlib.figure import Figure

    methods = [m for m in summary if "n_rollouts" in summary[m]]
    causes = [c for c in ROLLOUT_CAUSES if any(summary[m]["causes"].get(c) for m in methods)]
    causes += sorted({c for m in methods for c in summary[m]["causes"]} - set(ROLLOUT_CAUSES))
    figure = Figure(figsize=(7, 3.5), dpi=110)
    axes = figure.subplots()
    positions = np.arange(len(methods))
    shares = np.array([summary[m]["rollout_success_rate"] for m in methods])
    axes.bar(positions, shares, color="tab:green", label="success")
    bottom = shares.copy()
    for index, cause in enumerate(causes):
        part = np.array(
            [summary[m]["causes"].get(cause, 0) / summary[m]["n_rollouts"] for m in methods]
        )
        color = _CAUSE_COLORS.get(cause, f"C{5 + index}")
        axes.bar(positions, part, bottom=bottom, color=color, label=cause)
        bottom += part
    for position, method in zip(positions, methods, strict=True):
        axes.text(position, 1.01, f"n = {summary[method]['n_rollouts']}", ha="center", fontsize=7)
    labels = [summary[m]["label"] for m in methods]
    axes.set_xticks(positions, labels, rotation=15, fontsize=8)
    axes.set_ylim(0.0, 1.1)
    axes.set_ylabel("share of rollouts")
    axes.set_title("PyBullet rollouts of each method's final waypoints", fontsize=9)
    axes.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.0, 0.5))
    figure.tight_layout()
    figure.savefig(out / "rollout_success.png")
    return str(out / "rollout_success.png")
