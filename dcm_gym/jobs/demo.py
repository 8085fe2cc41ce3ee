"""``dcm-gym demo``: the main job, end to end on the embedded default scenario.

Steps, each writing into one run folder:
1. the paper's Fig. 2-style trajectory example (VRP/DCM/CoM figure, waypoint summary);
2. bounded convex hulls of CoM waypoints (Figs. 5-7) and the hull volume ratio;
3. the paper's workflow on ``toro_hemisphere``: rest VRPs, g(V_ini), Nelder-Mead (Figs. 9-10);
4. the comparison of the shipped policy with the baselines on held-out scenarios, with PyBullet
   rollouts of every method's final waypoints on ``toro_hemisphere`` and the first
   :data:`DEMO_ROLLOUT_LIMIT` held-out scenarios (``--no-rollout`` skips them), those on
   ``toro_hemisphere`` also under the ``standard`` disturbance protocol (``--no-robust``
   skips it);
5. duration planning and a PyBullet rollout of the best plan.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from dcm_gym._atomic import write_text
from dcm_gym.jobs._options import Overwrite
from dcm_gym.runs import finish_run, make_run_dir

__all__ = ["command", "trajectory_example"]

DEFAULT_SCENARIO = "toro_hemisphere"
#: Held-out scenarios whose final waypoints the comparison rolls out (besides toro_hemisphere).
DEMO_ROLLOUT_LIMIT = 3
#: Held-out scenarios whose plans the comparison also rolls out under every disturbance case
#: (besides toro_hemisphere; each plan costs 9 more rollouts).
DEMO_ROBUST_LIMIT = 0


def trajectory_example(out_dir: Path) -> dict:
    """Step 1: the Fig. 2-style example; writes ``trajectory.png`` and returns its numbers."""
    from dcm_gym.dcm.examples import example_trajectory
    from dcm_gym.dcm.figures import plot_trajectory

    trajectory = example_trajectory()
    figure = plot_trajectory(trajectory, out_dir / "trajectory.png")
    return {
        "figure": str(figure),
        "n_waypoints": trajectory.n_waypoints,
        "phase_durations_s": trajectory.durations.tolist(),
        "b_s": round(trajectory.b, 6),
        "interpolation": repr(trajectory.interpolation),
        "vrp_waypoints_m": np.round(trajectory.V, 4).tolist(),
        "dcm_waypoints_m": np.round(trajectory.dcm_waypoints, 4).tolist(),
        "com_waypoints_m": np.round(trajectory.com_waypoints, 4).tolist(),
    }


def _json_default(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    return repr(value)


def command(
    out: Annotated[
        Path | None, typer.Option(help="Run folder, new or empty (default runs/demo-<time>).")
    ] = None,
    scenario: Annotated[str, typer.Option(help="Scenario of steps 3 and 5.")] = DEFAULT_SCENARIO,
    n_scenarios: Annotated[
        int, typer.Option(min=1, help="Held-out generated scenarios in the comparison.")
    ] = 50,
    rollout: Annotated[
        bool, typer.Option(help="Run the PyBullet rollouts (comparison and step 5).")
    ] = True,
    gif: Annotated[bool, typer.Option(help="Save the rollout as a GIF.")] = True,
    robust: Annotated[
        bool,
        typer.Option(help="Also roll the toro_hemisphere plans out under the disturbance cases."),
    ] = True,
    overwrite: Overwrite = False,
) -> None:
    """Run the whole pipeline on the embedded default scenario and write a run folder."""
    from dcm_gym import scenarios

    scenarios.load(scenario)  # bad input is refused before any step runs or folder is made
    if rollout:
        from dcm_gym.training.evaluate import _rollout_function

        _rollout_function()  # the sim extra, checked before the steps that do not need it
    out_dir = make_run_dir("demo", out, overwrite=overwrite)
    steps: list[tuple[str, callable]] = [
        ("trajectory", lambda: trajectory_example(out_dir)),
        ("hulls", lambda: _hulls(out_dir)),
        ("baseline", lambda: _baseline(scenario, out_dir)),
        ("comparison", lambda: _comparison(out_dir, n_scenarios, rollout, robust)),
    ]
    if rollout:
        steps.append(("rollout", lambda: _rollout(scenario, out_dir, gif)))
    summary: dict[str, dict] = {}
    for name, step in steps:
        typer.echo(f"[demo] {name} ...")
        start = time.perf_counter()
        result = step()
        result["step_seconds"] = round(time.perf_counter() - start, 2)
        summary[name] = result
        typer.echo(_format_step(name, result))
    write_text(out_dir / "summary.json", json.dumps(summary, indent=2, default=_json_default))
    finish_run(out_dir)  # last: the COMPLETE marker lists every file of every step
    typer.echo(f"[demo] wrote {out_dir}/summary.json and figures in {out_dir}")


def _hulls(out_dir: Path) -> dict:
    from dcm_gym.hulls.figures import write_hull_figures

    return dict(write_hull_figures(out_dir))


def _baseline(scenario: str, out_dir: Path) -> dict:
    from dcm_gym.jobs.baseline import run_baseline

    return dict(run_baseline(scenario, out_dir))


def _comparison(
    out_dir: Path, n_scenarios: int, rollouts: bool = True, robust: bool = True
) -> dict:
    """Step 4; with ``rollouts``, on toro_hemisphere and :data:`DEMO_ROLLOUT_LIMIT` held-out.

    With ``robust`` too, the rolled-out plans of toro_hemisphere and the first
    :data:`DEMO_ROBUST_LIMIT` held-out scenes also run under the ``standard`` protocol.
    """
    from dcm_gym.training.evaluate import run_comparison

    return dict(
        run_comparison(
            out_dir,
            n_scenarios=n_scenarios,
            rollouts=rollouts,
            rollout_limit=DEMO_ROLLOUT_LIMIT,
            robust=rollouts and robust,
            robust_limit=DEMO_ROBUST_LIMIT,
        )
    )


def _rollout(scenario: str, out_dir: Path, gif: bool) -> dict:
    from dcm_gym.jobs.rollout import run_rollout

    return dict(run_rollout(scenario, out_dir, gif=gif))


def _format_step(name: str, result: dict) -> str:
    """Scalars and short lists one per line; multi-line reports and tables as they are."""
    lines, blocks = [], []
    for key, value in result.items():
        if isinstance(value, str) and "\n" in value:
            blocks.append(value.rstrip())
        elif isinstance(value, dict) or (
            isinstance(value, list | np.ndarray) and np.size(value) > 8
        ):
            continue
        else:
            lines.append(
                f"    {key}: {value:.4g}" if isinstance(value, float) else f"    {key}: {value}"
            )
    return "\n".join([f"  {name}:", *lines, *blocks])
