"""Thin entry point: ``python agents/baselines.py --out runs/baselines ...``.

Trains PPO, SAC (RL alone), behaviour cloning and BC+PPO, evaluates each on the suites, and
writes one table per suite, ``results.json`` and ``learning_curves.png``; the logic lives in
:func:`dcm_gym.training.baselines.run_baselines`. Example (tiny budgets, a quick look)::

    python agents/baselines.py --out runs/baselines-smoke --budget ppo=512 --budget sac=256 \
        --budget bc+ppo=512 --suite standard
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from dcm_gym.jobs._options import exit_on_error


def _budgets(values: list[str]) -> dict[str, int]:
    budgets = {}
    for value in values:
        method, sep, steps = value.partition("=")
        if not sep or not steps.strip().isdigit():
            raise typer.BadParameter(f"--budget: expected METHOD=STEPS, got {value!r}")
        budgets[method.strip()] = int(steps)
    return budgets


def command(
    out: Annotated[Path, typer.Option(help="Output folder.")] = Path("runs/baselines"),
    method: Annotated[
        list[str] | None,
        typer.Option(help="Method (repeatable): ppo, sac, bc, bc+ppo (default all)."),
    ] = None,
    budget: Annotated[
        list[str] | None,
        typer.Option(
            help="METHOD=STEPS env-step budget (repeatable); default ppo=20000, sac=10000, "
            "bc+ppo=4096 (bc trains no RL steps)."
        ),
    ] = None,
    suite: Annotated[
        list[str] | None,
        typer.Option(
            help="Suite to evaluate on (repeatable; default standard and hard, none when "
            "--scenario is given)."
        ),
    ] = None,
    scenario: Annotated[
        list[Path] | None, typer.Option(help="A user scenario YAML to evaluate on (repeatable).")
    ] = None,
    demonstrations: Annotated[
        list[Path] | None,
        typer.Option(help="Demonstration .npz for bc / bc+ppo (default: shipped.yml's)."),
    ] = None,
    set_: Annotated[
        list[str] | None,
        typer.Option(
            "--set",
            help="Experiment override (repeatable): SECTION.KEY=VALUE with SECTION env_kwargs, "
            "eval_env_kwargs or hyperparams (e.g. env_kwargs.n_scenarios=1000), or KEY=VALUE.",
        ),
    ] = None,
    seed: Annotated[int, typer.Option(min=0, help="Seed of the training runs.")] = 0,
    n_envs: Annotated[int | None, typer.Option(min=1, help="Override the configs' n_envs.")] = None,
    rollouts: Annotated[bool, typer.Option(help="Roll the placements out in PyBullet.")] = False,
    rollout_limit: Annotated[
        int | None, typer.Option(min=0, help="Roll out only the first N scenes of each suite.")
    ] = None,
    workers: Annotated[int, typer.Option(min=1, help="Worker processes per evaluation.")] = 1,
    progress: Annotated[bool, typer.Option(help="Show progress bars.")] = True,
) -> None:
    """Train the RL baselines and write their per-suite tables, results.json and curves."""
    from dcm_gym.training.baselines import BASELINE_METHODS, parse_overrides, run_baselines

    with exit_on_error():
        overrides = parse_overrides(set_ or [])
        report = run_baselines(
            out,
            methods=tuple(method) if method else BASELINE_METHODS,
            budgets=_budgets(budget or []),
            suites=tuple(suite) if suite else (() if scenario else ("standard", "hard")),
            scenario_paths=list(scenario or []),
            seed=seed,
            demonstrations=demonstrations or None,
            n_envs=n_envs,
            rollouts=rollouts,
            rollout_limit=rollout_limit,
            experiment_overrides=overrides or None,
            workers=workers,
            progress=progress,
        )
    for table in report["tables"].values():
        typer.echo(table + "\n")
    typer.echo(f"wrote {Path(report['out_dir']) / 'results.json'}")


if __name__ == "__main__":
    typer.run(command)
