"""``dcm-gym rollout``: plan durations for a VRP placement and roll the motion out in PyBullet.

The waypoints V come from the rest VRPs (``--baseline rest``), the paper's Nelder-Mead on g(V)
(``--baseline nelder_mead``, the default), another placement method without a policy, or a
trained policy (``--policy PATH``). The duration
planner turns V into phase durations and a contact schedule; the whole-body controller tracks
the CoM plan on the simulated humanoid. Writes ``rollout.json`` (tracking metrics, planner time
and motion duration beside the paper's 1.7 s and 3.8 s), ``com_tracking.png`` (planned vs
tracked CoM, like the paper's Fig. 11) and ``rollout.gif`` under the run folder.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from dcm_gym._atomic import write_text
from dcm_gym._validation import short
from dcm_gym.errors import InvalidArgumentError
from dcm_gym.jobs._options import Overwrite
from dcm_gym.runs import check_out_folder, finish_run, make_run_dir

__all__ = ["command", "run_rollout", "format_report", "BASELINES"]

#: Waypoint sources of ``--baseline``: the placement methods without a policy
#: (:func:`dcm_gym.planning.place`; ``nelder-mead`` and the other old spellings accepted).
BASELINES = ("nelder_mead", "rest", "cmaes", "robust", "margin_descent")


def _waypoints(scenario, V, baseline: str, policy, iterations: int):
    """VRP waypoints and a description of where they came from."""
    from dcm_gym import planning
    from dcm_gym.planning.placement import ALIASES

    if V is not None:
        return np.asarray(V, dtype=float), {"source": "given"}
    if policy is not None:
        started = time.perf_counter()
        placed = planning.place(scenario, "policy", policy=policy)
        return np.array(placed.V), {
            "source": f"policy {policy.path}",
            "cost": placed.g,
            "initial_cost": placed.details["initial_g"],
            "seconds": time.perf_counter() - started,
        }
    method = ALIASES.get(str(baseline).strip().lower(), baseline)
    if method not in BASELINES:
        raise InvalidArgumentError(f"baseline: must be one of {BASELINES}, got {short(baseline)}")
    if method == "rest":
        placed = planning.place(scenario, "rest")
        return np.array(placed.V), {"source": "rest VRPs (36)", "cost": placed.g}
    options = {"max_iterations": iterations} if method == "nelder_mead" else {}
    placed = planning.place(scenario, method, **options)
    source = {
        "nelder_mead": f"Nelder-Mead on g(V), {placed.details.get('iterations')} iterations",
        "cmaes": "CMA-ES on g(V)",
        "robust": "Nelder-Mead on the certificate margins",
        "margin_descent": "margin descent (exact margin gradients)",
    }[method]
    return np.array(placed.V), {
        "source": source,
        "cost": placed.g,
        "initial_cost": planning.prepare(scenario).start_cost,
        "seconds": placed.seconds,
    }


def _checked_policy(policy):
    """The policy of ``--policy`` loaded (a damaged folder is a ConfigError), or None."""
    if policy is None:
        return None
    from dcm_gym.training.policy import load_policy

    return load_policy(policy)


def run_rollout(
    scenario_name: str,
    out_dir: str | Path | None = None,
    V=None,
    gif: bool = True,
    *,
    baseline: str = "nelder_mead",
    policy: str | Path | None = None,
    iterations: int = 200,
    seed: int = 0,
    hold: float = 0.5,
    fps: float = 20.0,
    overwrite: bool = False,
) -> dict:
    """Plan durations for V on a scenario, simulate the motion and write the outputs.

    Args:
        scenario_name: a shipped scenario name, a YAML path or ``random-<seed>``.
        out_dir: run folder (default ``runs/rollout-<UTC time>``).
        V: VRP waypoints (n, 3) in m; default from ``policy`` or ``baseline``.
        gif: render frames and write ``rollout.gif``.
        baseline: a placement method of :data:`BASELINES` (default ``"nelder_mead"``), used
            when V and policy are None.
        policy: folder of a trained policy (see :func:`dcm_gym.training.load_policy`).
        iterations: Nelder-Mead iterations.
        seed: seed of the rollout's initial CoM offset.
        hold: simulated time after the motion, s.
        fps: GIF frames per simulated second.
        overwrite: empty and reuse ``out_dir`` when it holds an earlier run.

    Returns:
        A JSON-ready dict: scenario, waypoint source, planner_seconds, motion_duration and the
        paper's figures (1.7 s, 3.8 s), the rollout metrics (success, fell, CoM/DCM errors,
        slip, normal-force margin), simulated seconds per wall second and the written files.

    Raises:
        ScenarioError: unknown scenario. InfeasibleError: the duration planner found no
        feasible durations. InvalidArgumentError: bad V or options, or an ``out_dir``
        that is a file or a non-empty folder (without ``overwrite``). ConfigError: a
        damaged policy folder.
    """
    from dcm_gym import scenarios

    scenario = scenarios.load(scenario_name)  # bad input is refused before pybullet loads
    check_out_folder(out_dir, overwrite=overwrite)
    policy = _checked_policy(policy)
    V, source = _waypoints(scenario, V, baseline, policy, iterations)
    from dcm_gym.sim.executability import plan_for_rollout
    from dcm_gym.sim.rollout import rollout_plan
    from dcm_gym.timing import PAPER_MOTION_SECONDS, PAPER_PLANNER_SECONDS, plan_report

    plan = plan_for_rollout(V, scenario)
    run_dir = make_run_dir("rollout", out_dir, overwrite=overwrite)  # after every check
    record = rollout_plan(
        plan, scenario, hold=hold, seed=seed, frame_fps=fps if gif else 0.0, frame_size=(400, 300)
    )
    files = {"plot": str(record.plot(run_dir / "com_tracking.png"))}
    if gif and record.frames:
        files["gif"] = str(record.save_gif(run_dir / "rollout.gif"))
    planned = plan_report(plan)
    summary = {
        "scenario": scenario.name,
        "waypoints": source,
        "V": np.round(V, 5).tolist(),
        "planner_seconds": planned["planner_seconds"],
        "motion_duration": planned["motion_duration"],
        "paper_planner_seconds": PAPER_PLANNER_SECONDS,
        "paper_motion_duration": PAPER_MOTION_SECONDS,
        "durations": planned["durations"],
        "swings": planned["swings"],
        **record.summary(),
        "files": files,
        "out_dir": str(run_dir),
    }
    summary["report"] = format_report(summary)
    write_text(run_dir / "rollout.json", json.dumps(summary, indent=2, default=str))
    finish_run(run_dir)  # last: the COMPLETE marker lists every file above
    return summary


def format_report(summary: dict) -> str:
    """Human-readable report of :func:`run_rollout`'s result."""
    outcome = "SUCCESS" if summary["success"] else ("FELL" if summary["fell"] else "NOT SUCCESS")
    lines = [
        f"rollout of {summary['scenario']} ({summary['waypoints']['source']}): {outcome}",
        f"  duration planner: {summary['planner_seconds']:.2f} s  "
        f"(paper: {summary['paper_planner_seconds']} s, Matlab)",
        f"  motion duration:  {summary['motion_duration']:.2f} s  "
        f"(paper: {summary['paper_motion_duration']} s)",
        f"  CoM error: RMS {100 * summary['com_error_rms_m']:.2f} cm, "
        f"max {100 * summary['com_error_max_m']:.2f} cm (success below 5 cm)",
        f"  DCM error: RMS {100 * summary['dcm_error_rms_m']:.2f} cm, "
        f"max {100 * summary['dcm_error_max_m']:.2f} cm",
        f"  contact slip: max {1000 * summary['max_slip_m']:.2f} mm; minimum normal force of a "
        f"loaded contact {summary['min_normal_force_N']:.0f} N "
        f"({100 * summary['min_normal_force_ratio']:.0f} % of the weight)",
        f"  simulation: {summary['simulated_seconds']:.2f} s simulated in "
        f"{summary['wall_seconds']:.1f} s ({summary['sim_seconds_per_wall_second']:.2f} x real "
        "time)",
    ]
    failures = summary.get("failures") or []
    if failures:
        lines.append(f"  failure cause: {summary.get('failure_cause') or '-'}; events:")
        for event in failures:
            lines.append(f"    {event['time']:.2f} s  {event['cause']}: {event['detail']}")
    return "\n".join(lines)


def command(
    scenario: Annotated[str, typer.Option(help="Scenario name or YAML path.")] = "toro_hemisphere",
    policy: Annotated[
        Path | None, typer.Option(help="Trained policy folder placing the VRP waypoints.")
    ] = None,
    baseline: Annotated[
        str,
        typer.Option(
            help="Waypoints without a policy: nelder_mead, rest, cmaes, robust or margin_descent."
        ),
    ] = "nelder_mead",
    out: Annotated[Path | None, typer.Option(help="Run folder (default runs/rollout-<time>).")] = (
        None
    ),
    gif: Annotated[bool, typer.Option("--gif/--no-gif", help="Write rollout.gif.")] = True,
    iterations: Annotated[int, typer.Option(help="Nelder-Mead iterations.")] = 200,
    seed: Annotated[int, typer.Option(help="Seed of the initial CoM offset.")] = 0,
    overwrite: Overwrite = False,
) -> None:
    """Plan durations for a VRP placement and roll the motion out on the PyBullet humanoid."""
    from dcm_gym.jobs._options import exit_on_error
    from dcm_gym.planning.placement import ALIASES

    with exit_on_error():
        if ALIASES.get(baseline.strip().lower(), baseline) not in BASELINES:
            raise InvalidArgumentError(
                f"--baseline: must be one of {BASELINES}, got {short(baseline)}"
            )
        summary = run_rollout(
            scenario,
            out,
            gif=gif,
            baseline=baseline,
            policy=policy,
            iterations=iterations,
            seed=seed,
            overwrite=overwrite,
        )
    typer.echo(summary["report"])
    typer.echo(f"[rollout] wrote {summary['out_dir']}")
