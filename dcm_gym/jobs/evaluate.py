"""``dcm-gym evaluate``: compare a policy with rest VRPs, Nelder-Mead and CMA-ES on g(V).

With ``--rollouts`` every method's final waypoints are also rolled out in PyBullet (duration
planner, then simulation) and the table adds rollout success, falls, failure causes and
whether the planned durations were feasible. ``--robust`` rolls every plan out again under
each case of a disturbance protocol and adds nominal and robust success per method.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from dcm_gym.jobs._options import Overwrite, RayAddress, exit_on_error


def command(
    policy: Annotated[
        Path | None,
        typer.Option(help="Trained policy folder (default: the policy shipped in the package)."),
    ] = None,
    n_scenarios: Annotated[int, typer.Option(min=0, help="Held-out generated scenarios.")] = 50,
    out: Annotated[
        Path | None,
        typer.Option(help="Run folder, new or empty (default runs/evaluate-<UTC time>)."),
    ] = None,
    nm_iterations: Annotated[
        int, typer.Option(min=1, help="Nelder-Mead iterations (paper: 200).")
    ] = 200,
    refine_iterations: Annotated[
        int, typer.Option(min=0, help="Nelder-Mead iterations refining the policy's waypoints.")
    ] = 30,
    toro: Annotated[bool, typer.Option(help="Also evaluate toro_hemisphere.")] = True,
    progress: Annotated[bool, typer.Option(help="Show a progress bar.")] = True,
    rollouts: Annotated[
        bool,
        typer.Option(
            help="Roll out every method's final waypoints in PyBullet (needs the sim extra) "
            "and report rollout success, falls, failure causes and feasible durations."
        ),
    ] = False,
    rollout_seed: Annotated[
        int, typer.Option(help="Seed of each rollout's initial CoM offset.")
    ] = 0,
    robust: Annotated[
        bool,
        typer.Option(
            help="With --rollouts: roll every plan out again under each case of the "
            "disturbance protocol (torso mass +-10 kg, 20 N pushes, a 60 N impulse, friction "
            "x0.8, initial CoM offsets) and report nominal and robust success per method."
        ),
    ] = False,
    protocol: Annotated[
        str, typer.Option(help="Disturbance protocol of --robust (dcm_gym.sim.disturbances).")
    ] = "standard",
    protocol_seed: Annotated[
        int, typer.Option(min=0, help="Seed of the protocol's initial CoM offsets.")
    ] = 0,
    rollout_limit: Annotated[
        int | None,
        typer.Option(
            min=0,
            help="Roll out on toro_hemisphere and the first N scenarios of each group "
            "(held-out, each suite, your scenarios) only (default: every scenario).",
        ),
    ] = None,
    suite: Annotated[
        list[str] | None,
        typer.Option(help="Also a shipped suite: easy, standard or hard (repeatable)."),
    ] = None,
    scenario: Annotated[
        list[Path] | None,
        typer.Option(help="Also a scenario YAML file of yours (repeatable)."),
    ] = None,
    method: Annotated[
        list[str] | None,
        typer.Option(
            help="Run only these methods (repeatable): rest, nelder_mead, cmaes, "
            "margin_descent, policy, policy+nm, policy+descent; e.g. the baselines alone: "
            "--method nelder_mead --method cmaes."
        ),
    ] = None,
    workers: Annotated[int, typer.Option(min=1, help="Worker processes (or local Ray CPUs).")] = 1,
    ray_address: RayAddress = None,
    overwrite: Overwrite = False,
) -> None:
    """Write table.md, results.csv/json and figures comparing the methods.

    Without --suite/--scenario the scenes are toro_hemisphere and N held-out generated ones;
    each suite and the user scenarios get their own table section.
    """
    from dcm_gym.training import METHODS, run_comparison

    with exit_on_error():
        result = run_comparison(
            out,
            policy_path=policy,
            n_scenarios=n_scenarios,
            nm_iterations=nm_iterations,
            refine_iterations=refine_iterations,
            include_toro=toro,
            progress=progress,
            rollouts=rollouts,
            rollout_seed=rollout_seed,
            rollout_limit=rollout_limit,
            robust=robust,
            protocol=protocol,
            protocol_seed=protocol_seed,
            suites=list(suite or []),
            scenario_paths=list(scenario or []),
            workers=workers,
            ray_address=ray_address,
            methods=tuple(method) if method else METHODS,
            overwrite=overwrite,
        )
    typer.echo(result["table"])
    typer.echo(f"wrote {result['out_dir']}")
