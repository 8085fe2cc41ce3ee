"""Rollout success of each method's final waypoints: do g(V) = 0 plans walk in PyBullet?

Run: .venv/bin/python benchmarks/bench_rollout_success.py [--held-out 50] [--workers 2]
     [--seed-offset K] [--families N] [--no-shipped] [--robust] [--methods nelder_mead,policy]
Prints a markdown section for benchmarks/RESULTS.md and writes every row to --out (JSON).

Scenes: the shipped scenarios (``dcm_gym.scenarios.names()``, unless ``--no-shipped``),
``--held-out`` generated scenes, ``--families`` scenes of every family, and with ``--suites``
the scenes of those suites (``standard``, ``hard``) on which the method reaches g = 0 (its
plans with g > 0 there are counted as skipped, not planned: the issue's criteria take the
suites' g = 0 plans only). Without ``--seed-offset`` the generated scenes are the
first held-out seeds (the development split of ``dcm_gym.scenarios.splits``: the controller
and planner were debugged on them); with ``--seed-offset K`` both the generated and the family
scenes are a fresh draw from the report split (seeds ``REPORT_SEED_START + K`` on), on which
nothing was tuned. Every scene's split is printed with the results.

Methods: the rest VRPs V_ini (36), Nelder-Mead (200 iterations) on g(V) from V_ini, the
shipped policy, or any other method of ``dcm_gym.planning.place`` (``--methods``, for example
``policy+descent``). Each final V goes through the duration planner once
(``dcm_gym.sim.plan_verdict``), then the whole-body controller in PyBullet (scenario friction,
every link colliding), the same path as ``dcm-gym rollout`` and ``dcm-gym evaluate
--rollouts``. With ``--robust`` every plan is also rolled out under each case of the
``standard`` disturbance protocol (``dcm_gym.sim.disturbances``), every case a job of the
worker pool; a plan is robust when its nominal rollout and every case succeed. Success criteria
are the fixed constants of ``dcm_gym.sim.monitor``. Rollout cost is reported as wall seconds
per simulated second, measured per rollout in this run (worker processes, one BLAS thread
each).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from collections import Counter
from multiprocessing import get_context

from dcm_gym._atomic import write_text

try:  # run as a script (benchmarks/ on sys.path) or imported as benchmarks.<module>
    from _cli import writable_file
except ImportError:  # pragma: no cover
    from benchmarks._cli import writable_file

METHODS = ("rest", "nelder_mead", "policy")
_policy = None


def _init_worker() -> None:
    os.environ["OPENBLAS_NUM_THREADS"] = "1"
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except ImportError:  # pragma: no cover - threadpoolctl is optional
        pass


def _scene(spec: tuple):
    """The scenario of a scene spec.

    ("shipped", name), ("held_out", seed), ("family", family, seed) or ("suite", name, index).
    """
    from dcm_gym import scenarios

    if spec[0] == "suite":
        return scenarios.suite(spec[1])[int(spec[2])]
    if spec[0] == "family":
        return scenarios.family_scene(spec[1], int(spec[2]))
    if spec[0] == "shipped":
        return scenarios.load(spec[1])
    return scenarios.generate(int(spec[1]))


def _waypoints(scenario, method: str):
    global _policy
    from dcm_gym import planning

    if method == "rest":
        return planning.initial_waypoints(scenario), {}
    if method == "nelder_mead":
        return planning.nelder_mead(scenario, max_iterations=200).V, {}
    if method.startswith("policy+"):  # a refinement: its proposal's step s as well
        placed = planning.place(scenario, method)
        extra = {}
        if "step" in placed.details:
            extra = {
                "policy_step": float(placed.details["step"]),
                "policy_certified": bool(placed.details.get("proposal_certified", False)),
            }
        return placed.V, extra
    if method != "policy":
        return planning.place(scenario, method).V, {}
    if _policy is None:
        from dcm_gym.training.policy import load_shipped_policy

        _policy = load_shipped_policy()
    placed = _policy.place(scenario)
    return placed.V, {"policy_step": float(placed.step), "policy_certified": placed.certified}


def _plan_and_run(job: tuple) -> tuple[dict, object]:
    """Place, plan and roll out one (scene, method): the row and the plan (None: planner)."""
    spec, method = job
    from dcm_gym import planning
    from dcm_gym.scenarios import split_of
    from dcm_gym.sim import plan_verdict, simulate_verdict

    scenario = _scene(spec)
    V, extra = _waypoints(scenario, method)
    g = float(planning.cost(V, scenario))
    started = time.perf_counter()
    skipped = spec[0] == "suite" and g > 0.0
    plan = None
    if skipped:  # the suites count their g = 0 plans only
        row = {"success": False, "cause": "skipped", "detail": "g > 0 on a suite scene"}
        row.update(durations_feasible=False, fell=False, simulated_seconds=0.0)
        row.update(wall_seconds=0.0)
    else:
        plan, verdict = plan_verdict(V, scenario)
        if plan is not None:
            verdict = simulate_verdict(plan, scenario, seed=0)
        row = verdict.to_dict()
    row.update(
        group=spec[0],
        scenario=scenario.name,
        split=split_of(scenario),
        method=method,
        g=g,
        skipped=skipped,
        seconds=time.perf_counter() - started,
        **extra,
    )
    return row, plan


def _case(job: tuple) -> dict:
    """One plan under one disturbance case: the case's verdict as a dict."""
    index, spec, plan, case = job
    from dcm_gym.sim import simulate_verdict

    verdict = simulate_verdict(plan, _scene(spec), seed=0, disturbance=case)
    return {"row": index, **verdict.to_dict()}


def _rate(rows, key: str = "success") -> str:
    ok = sum(bool(r[key]) for r in rows)
    return f"{ok}/{len(rows)} ({100.0 * ok / max(len(rows), 1):.0f} %)" if rows else "-"


def _where(row: dict) -> str:
    touch = " on ".join(p for p in (row.get("failure_limb"), row.get("failure_body")) if p)
    parts = [p for p in (row.get("failure_stage"), touch) if p]
    return f" [{'; '.join(parts)}]" if parts else ""


def _scenes(args) -> list[tuple]:
    from dcm_gym import scenarios
    from dcm_gym.scenarios import (
        FAMILIES,
        HELD_OUT_SEED_START,
        REPORT_SEED_START,
        held_out_seeds,
        report_seeds,
    )

    specs = [("shipped", n) for n in scenarios.names()] if args.shipped else []
    fresh = args.seed_offset is not None
    if args.held_out > 0:
        seeds = (
            report_seeds(args.held_out, seed=args.seed_offset)
            if fresh
            else held_out_seeds(args.held_out)
        )
        specs += [("held_out", s) for s in seeds]
    if args.families > 0:
        first = REPORT_SEED_START + args.seed_offset if fresh else HELD_OUT_SEED_START
        specs += [
            ("family", family, first + k) for family in FAMILIES for k in range(args.families)
        ]
    for name in args.suites:
        specs += [("suite", name, k) for k in range(len(scenarios.suite(name)))]
    return specs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--held-out", type=int, default=50)
    parser.add_argument("--families", type=int, default=0, help="scenes per family")
    parser.add_argument(
        "--seed-offset",
        type=int,
        default=None,
        help="draw the generated and family scenes from the report split, from this offset",
    )
    parser.add_argument("--shipped", action=argparse.BooleanOptionalAction, default=True)
    parser.add_argument("--robust", action="store_true", help="the standard protocol too")
    parser.add_argument("--protocol-seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--methods", default=",".join(METHODS))
    parser.add_argument(
        "--suites",
        default="",
        help="comma-separated suites (standard, hard) whose g = 0 plans are rolled out too",
    )
    parser.add_argument("--out", default="runs/bench_rollout_success.json")
    args = parser.parse_args()
    if args.seed_offset is not None and args.seed_offset < 0:
        parser.error("--seed-offset: must be >= 0")
    out = writable_file(parser, args.out)  # before any work: an hour's run must end written

    from dcm_gym.errors import InvalidArgumentError
    from dcm_gym.planning.placement import canonical_method, method_names
    from dcm_gym.scenarios import SUITES
    from dcm_gym.sim import disturbances

    methods = [m for m in args.methods.split(",") if m]
    try:
        methods = [m if m in METHODS else canonical_method(m) for m in methods]
    except InvalidArgumentError:
        parser.error(f"--methods: unknown in {methods}; expected some of {method_names()}")
    if not methods:
        parser.error("--methods: none given")
    args.suites = [s for s in args.suites.split(",") if s]
    if set(args.suites) - set(SUITES):
        parser.error(f"--suites: unknown in {args.suites}; expected some of {sorted(SUITES)}")
    cases = disturbances("standard", seed=args.protocol_seed) if args.robust else ()
    specs = _scenes(args)
    if not specs:
        parser.error("no scene: --held-out 0, --families 0 and --no-shipped")
    if any(m.startswith("policy") for m in methods):  # the shipped policy, before the fan-out
        from dcm_gym.training.policy import load_shipped_policy

        load_shipped_policy()
    jobs = [(spec, method) for spec in specs for method in methods]
    started = time.perf_counter()
    rows, plans = [None] * len(jobs), [None] * len(jobs)
    with get_context("spawn").Pool(args.workers, initializer=_init_worker) as pool:
        for k, (row, plan) in enumerate(pool.imap(_plan_and_run, jobs), 1):
            rows[k - 1], plans[k - 1] = row, plan
            print(
                f"[{k}/{len(jobs)}] {row['scenario']} {row['method']}: "
                f"{'ok' if row['success'] else row['cause']}",
                flush=True,
            )
        case_jobs = [
            (k, jobs[k][0], plan, case)
            for k, plan in enumerate(plans)
            if plan is not None
            for case in cases
        ]
        for row in rows:
            row["cases"] = {}
        for k, outcome in enumerate(pool.imap_unordered(_case, case_jobs), 1):
            row = rows[outcome["row"]]
            row["cases"][outcome["disturbance"]] = outcome
            if k % 20 == 0 or k == len(case_jobs):
                print(f"[cases {k}/{len(case_jobs)}]", flush=True)
    total = time.perf_counter() - started
    for row in rows:
        if cases:
            passed = [row["cases"].get(c.name, {}).get("success", False) for c in cases]
            row["robust_share"] = sum(passed) / len(cases)
            row["robust_success"] = bool(row["success"]) and all(passed)
    write_text(out, json.dumps(rows, indent=1, default=str))
    _report(args, rows, methods, cases, total)


def _report(args, rows, methods, cases, total: float) -> None:
    splits = Counter(r["split"] for r in rows if r["method"] == methods[0])
    scenes = len(rows) // len(methods)
    skipped = Counter(r["method"] for r in rows if r.get("skipped"))
    rows = [r for r in rows if not r.get("skipped")]
    groups = ("shipped", "held_out", "family", "suite")
    groups = [g for g in groups if any(r["group"] == g for r in rows)]
    print()
    print("## Rollout success of the methods' waypoints (`benchmarks/bench_rollout_success.py`)")
    print()
    draw = (
        f"fresh draw `--seed-offset {args.seed_offset}`"
        if args.seed_offset is not None
        else "development seeds"
    )
    print(
        f"Machine: {platform.machine()}, {os.cpu_count()} CPUs (shared), Python "
        f"{platform.python_version()}; {args.workers} worker processes; "
        f"{scenes} scenes ({draw}; splits: "
        f"{', '.join(f'{s} {n}' for s, n in sorted(splits.items()))}); PyBullet DIRECT, 1 ms "
        f"step, scenario friction, every link colliding"
        + (f"; `standard` protocol, {len(cases)} cases" if cases else "")
        + f"; {total / 60:.1f} min in all."
    )
    if skipped:
        print()
        print(
            "Suite plans with g > 0, not rolled out (the suites count their g = 0 plans): "
            + ", ".join(f"{m} {n}" for m, n in skipped.items())
            + "."
        )
    _targets(rows, cases)
    moved = [r for r in rows if r.get("waypoints_moved", 0.0) > 0.0]
    if moved:
        print()
        print(
            f"Plans on body-aware waypoints (moved until the torso clears the world at g = 0, "
            f"`dcm_gym.sim.torso_aware_waypoints`): {len(moved)}, nominal success "
            f"{sum(bool(r['success']) for r in moved)}/{len(moved)}, largest move "
            f"{max(r['waypoints_moved'] for r in moved):.2f} m: "
            + ", ".join(f"{r['scenario']} ({r['method']})" for r in moved)
            + "."
        )
    print()
    header = "| method | success (all) | " + " | ".join(groups)
    header += " | falls | failure causes | durations feasible | mean g | wall s / simulated s |"
    print(header)
    print("|---" * (7 + len(groups)) + "|")
    for method in methods:
        mine = [r for r in rows if r["method"] == method]
        causes = Counter(r["cause"] for r in mine if not r["success"])
        rollouts = [r for r in mine if r["durations_feasible"]]
        rollouts += [c for r in mine for c in r["cases"].values()]
        sim_s = sum(r["simulated_seconds"] for r in rollouts)
        wall_s = sum(r["wall_seconds"] for r in rollouts)
        print(
            f"| {method} | {_rate(mine)} | "
            + " | ".join(_rate([r for r in mine if r["group"] == g]) for g in groups)
            + f" | {sum(r['fell'] for r in mine)} "
            f"| {', '.join(f'{c} {n}' for c, n in causes.most_common()) or '-'} "
            f"| {sum(r['durations_feasible'] for r in mine)}/{len(mine)} "
            f"| {sum(r['g'] for r in mine) / max(len(mine), 1):.4f} "
            f"| {wall_s / max(sim_s, 1e-9):.2f} |"
        )
    if cases:
        _robust_report(rows, methods, cases)
    for method in methods:
        _step_line(rows, method)
    print()
    print("Failed rollouts (the first event of the primary cause, [phase; limb on body]):")
    print()
    for row in sorted(rows, key=lambda r: (r["method"], r["scenario"])):
        if not row["success"]:
            print(
                f"- {row['method']} / {row['scenario']}: {row['cause']} ({row['detail']})"
                + _where(row)
            )
        for name, case in row["cases"].items():
            if not case["success"]:
                print(
                    f"- {row['method']} / {row['scenario']} under {name}: {case['cause']} "
                    f"({case['detail']})" + _where(case)
                )


def _targets(rows, cases) -> None:
    """Issue 20's criteria over every method's plans: g = 0 nominal / robust, any g nominal."""
    zero = [r for r in rows if r["g"] == 0.0]
    accepted = [r for r in rows if r["durations_feasible"]]
    print()
    print(
        f"Over every method's plans: g = 0 plans nominal {_rate(zero)} (target >= 98 %)"
        + (f", robust {_rate(zero, 'robust_success')} (target >= 90 %)" if cases else "")
        + f"; plans whose durations the planner accepts (any g) nominal {_rate(accepted)} "
        "(target >= 95 %)."
    )


def _step_line(rows, method: str) -> None:
    """The distribution of the policy's nearest certified step s in ``method``'s rows."""
    from dcm_gym.training.evaluation.robust import _policy_step_statistics

    stats = _policy_step_statistics([r for r in rows if r["method"] == method])
    if not stats or not stats["certified"]:
        return
    print()
    print(
        f"Policy's nearest certified step s ({method}): {stats['certified']} certified "
        f"proposals of {stats['n']}; min {stats['min']:.3f}, quartiles {stats['q25']:.3f} / "
        f"{stats['median']:.3f} / {stats['q75']:.3f}, max {stats['max']:.3f}; s = 0: "
        f"{stats['at_rest']}, s = 1: {stats['full']}."
    )


def _robust_report(rows, methods, cases) -> None:
    print()
    print(
        "| method | g = 0 plans | nominal | robust (all cases) | mean share of cases passed "
        "| robust, g = 0 plans |"
    )
    print("|---|---|---|---|---|---|")
    for method in methods:
        mine = [r for r in rows if r["method"] == method]
        zero = [r for r in mine if r["g"] == 0.0]
        share = sum(r["robust_share"] for r in mine) / max(len(mine), 1)
        print(
            f"| {method} | {len(zero)}/{len(mine)} | {_rate(mine)} "
            f"| {_rate(mine, 'robust_success')} | {100 * share:.0f} % "
            f"| {_rate(zero, 'robust_success')} |"
        )
    print()
    print("| case | " + " | ".join(methods) + " |")
    print("|---" * (1 + len(methods)) + "|")
    for case in cases:
        cells = []
        for method in methods:
            mine = [r for r in rows if r["method"] == method]
            got = [r["cases"].get(case.name) for r in mine]
            causes = Counter(
                c["cause"] if c else "planner" for c in got if not (c and c["success"])
            )
            passed = len(mine) - sum(causes.values())
            text = ", ".join(f"{c} {n}" for c, n in causes.most_common())
            cells.append(f"{passed}/{len(mine)}" + (f" ({text})" if text else ""))
        print(f"| {case.name} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
