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

Robust rollouts (``robust=True``, ``dcm-gym evaluate --rollouts --robust``): each rolled-out
plan is simulated again under every case of a disturbance protocol
(:func:`dcm_gym.sim.disturbances`, ``standard`` by default), the cases fanned out in parallel;
the summary adds per method the nominal success, the robust success (the nominal rollout and
every case passed), the mean share of cases passed and the failure causes per case
(:mod:`~dcm_gym.training.evaluation.robust`), and ``robust_success.png`` shows them. The
policy's nearest certified step s is reported beside its rows.

Layout: this module holds :func:`run_comparison` and exports the public names of
:mod:`dcm_gym.training.evaluation`: the methods and one scenario's evaluation
(:mod:`~dcm_gym.training.evaluation.cases`), the statistics and markdown table
(:mod:`~dcm_gym.training.evaluation.tables`), the rollout columns
(:mod:`~dcm_gym.training.evaluation.rollouts`) and the figures
(:mod:`~dcm_gym.training.evaluation.figures`).
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from dcm_gym._atomic import write_text
from dcm_gym.errors import InvalidArgumentError
from dcm_gym.training.evaluation.cases import (
    METHODS,
    _cases,
    _group_title,
    _Job,
    _policy,
    evaluate_case,
)
from dcm_gym.training.evaluation.figures import _figures, read_monitor_logs
from dcm_gym.training.evaluation.robust import (
    PLAN_KEY,
    ROBUST_COLUMNS,
    policy_step_line,
    robust_rollouts,
    robust_table,
)
from dcm_gym.training.evaluation.rollouts import (
    ROLLOUT_CAUSES,
    ROLLOUT_COLUMNS,
    _postfix,
    _rollout_function,
    _rollout_header,
)
from dcm_gym.training.evaluation.tables import (
    SOLVED_GAP,
    _table_header,
    markdown_table,
    summarize,
)

__all__ = [
    "METHODS",
    "ROLLOUT_COLUMNS",
    "ROLLOUT_CAUSES",
    "ROBUST_COLUMNS",
    "SOLVED_GAP",
    "run_comparison",
    "evaluate_case",
    "summarize",
    "markdown_table",
    "read_monitor_logs",
]


def run_comparison(
    out_dir: str | Path | None,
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
    robust: bool = False,
    robust_limit: int | None = None,
    protocol: str = "standard",
    protocol_seed: int = 0,
    workers: int = 1,
    ray_address: str | None = None,
    overwrite: bool = False,
) -> dict[str, Any]:
    """Run every method on the evaluation scenarios and write a table and figures.

    Args:
        out_dir: run folder for ``results.csv``, ``results.json``, ``table.md`` and the
            figures (:func:`dcm_gym.runs.make_run_dir`: new or empty; None for
            ``runs/evaluate-<UTC time>``). Made after every argument is checked; every file
            is written atomically and the ``COMPLETE`` marker last.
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
        robust: also roll every rolled-out plan out under every case of the disturbance
            protocol (needs ``rollouts``); the rows get
            :data:`~dcm_gym.training.evaluation.robust.ROBUST_COLUMNS` and a
            ``robust:<case>`` column per case, the summary a ``"robust"`` entry, the table a
            robustness section and the figures ``robust_success.png``. The cases of all
            plans are fanned out like the scenarios (``workers``, ``ray_address``).
        robust_limit: robust rollouts on ``toro_hemisphere`` and the first ``robust_limit``
            rolled-out scenarios of each other group only (default: every rolled-out one).
        protocol: the disturbance protocol (:func:`dcm_gym.sim.disturbances`).
        protocol_seed: its seed (the initial CoM offsets), >= 0.
        workers: worker processes (>= 1), or the CPUs of a local Ray with
            ``ray_address="local"``. Every scenario is evaluated on its own (seeded), so the
            rows equal a serial run's except for the wall-clock ``seconds``.
        ray_address: run on Ray: ``"auto"`` (a running cluster), a ``ray://`` address, or
            ``"local"``; needs the ``ray`` extra.
        overwrite: empty and reuse ``out_dir`` when it holds an earlier run.

    Returns:
        ``{"out_dir", "summary" (method -> statistics over the held-out rows, or the first
        group evaluated), "groups" (group -> such a summary), "rows" (per scenario and
        method), "table" (markdown), "figures" (paths), "policy" (its record)}``.

    Raises:
        InvalidArgumentError: unknown method, negative counts, no scenario at all, bad
            ``workers`` / ``ray_address``, ``rollouts`` without pybullet installed, ``robust``
            without ``rollouts``, an unknown protocol or bad protocol seed, or an ``out_dir``
            that is a file or a non-empty folder (without ``overwrite``).
        ScenarioError: an unknown suite or an unreadable scenario file.
        ConfigError: a damaged policy folder (the message names the file).
    """
    from tqdm.auto import tqdm

    from dcm_gym.parallel import check_parallel_arguments, map_ordered
    from dcm_gym.planning.placement import ALIASES
    from dcm_gym.runs import check_out_folder, finish_run, make_run_dir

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
    if robust_limit is not None and int(robust_limit) < 0:
        raise InvalidArgumentError(f"robust_limit: must be >= 0 or None, got {robust_limit}")
    workers, ray_address = check_parallel_arguments(workers, ray_address)
    if rollouts:
        _rollout_function()  # a clear error without pybullet, before any work
    cases_of_protocol = _protocol_cases(robust, rollouts, protocol, protocol_seed)
    chosen = [m for m in METHODS if m in methods]
    cases = _cases(include_toro, n_scenarios, held_out_seed, suites, scenario_paths)
    check_out_folder(out_dir, overwrite=overwrite)
    policy = None
    if {"policy", "policy+nm", "policy+descent"} & set(chosen):
        policy = _policy(None if policy_path is None else str(policy_path))
    out = make_run_dir("evaluate", out_dir, overwrite=overwrite)  # after every check

    jobs = []
    seen: dict[str, int] = {}  # scenes so far per group, for rollout_limit
    for group, scenario in cases:
        roll_here = rollouts and (
            group == "toro" or rollout_limit is None or seen.get(group, 0) < int(rollout_limit)
        )
        robust_here = roll_here and (
            group == "toro" or robust_limit is None or seen.get(group, 0) < int(robust_limit)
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
                robust=bool(robust and robust_here),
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
    if cases_of_protocol:
        planned = sum(r.get(PLAN_KEY) is not None for r in rows)
        bar = tqdm(
            total=planned * len(cases_of_protocol), desc="disturbances", disable=not progress
        )
        robust_rollouts(
            rows,
            cases_of_protocol,
            protocol,
            seed=int(rollout_seed),
            workers=workers,
            ray_address=ray_address,
            on_result=lambda index, outcome: bar.update(1),
        )
        bar.close()

    groups = list(dict.fromkeys(r["group"] for r in rows))
    group_summaries = {
        g: summarize(rows, chosen, group=g) for g in groups if g != "toro" or len(groups) == 1
    }
    main_group = "held_out" if "held_out" in groups else next(iter(group_summaries), "toro")
    summary = summarize(rows, chosen, group=main_group)
    table = _section(summary)
    if main_group not in ("held_out", "toro"):
        count = len({r["scenario"] for r in rows if r["group"] == main_group})
        table = f"**{_group_title(main_group)}** ({count} scenes)\n\n" + table
    for g, stats in group_summaries.items():
        if g != main_group:
            count = len({r["scenario"] for r in rows if r["group"] == g})
            table += f"\n\n**{_group_title(g)}** ({count} scenes)\n\n" + _section(stats)
    _write_rows(out, rows)
    write_text(out / "summary.json", json.dumps(summary, indent=2))
    write_text(out / "groups.json", json.dumps(group_summaries, indent=2))
    header = _table_header(policy, cases, nm_iterations, refine_iterations)
    if rollouts:
        header += _rollout_header(rollout_limit, rollout_seed, len(rolled), include_toro)
    if cases_of_protocol:
        header += (
            f"Robust: every rolled-out plan also under each case of the `{protocol}` "
            f"disturbance protocol (seed {int(protocol_seed)}): "
            f"{', '.join(case.name for case in cases_of_protocol)}.\n\n"
        )
    write_text(out / "table.md", header + table + "\n")
    written: list[str] = []
    if figures:
        written = _figures(out, rows, summary, policy)
    finish_run(out)  # last: the COMPLETE marker lists every file above
    return {
        "out_dir": str(out),
        "summary": summary,
        "groups": group_summaries,
        "rows": rows,
        "table": table,
        "figures": written,
        "policy": None if policy is None else dict(policy.record),
    }


def _protocol_cases(robust: bool, rollouts: bool, protocol: str, seed: int) -> tuple:
    """The disturbance cases of a robust run (validated before any work), else ()."""
    if not robust:
        return ()
    if not rollouts:
        raise InvalidArgumentError("robust: needs rollouts=True (dcm-gym evaluate --rollouts)")
    try:
        from dcm_gym.sim.protocols import disturbances
    except ModuleNotFoundError as error:  # pragma: no cover - _rollout_function checked it
        raise InvalidArgumentError("robust: needs pybullet (the `sim` extra)") from error
    return disturbances(protocol, seed=seed)


def _section(summary: dict[str, dict[str, Any]]) -> str:
    """One group's markdown: the table, then the robust tables and the policy's s, if any."""
    parts = [markdown_table(summary), robust_table(summary), policy_step_line(summary)]
    return "\n\n".join(part for part in parts if part)


def _write_rows(out: Path, rows: list[dict[str, Any]]) -> None:
    write_text(out / "results.json", json.dumps(rows, indent=1))
    if not rows:
        return
    fields = list(dict.fromkeys(key for row in rows for key in row))  # rollout keys may be partial
    handle = io.StringIO(newline="")
    writer = csv.DictWriter(handle, fieldnames=fields, restval="")
    writer.writeheader()
    writer.writerows(rows)
    write_text(out / "results.csv", handle.getvalue())
