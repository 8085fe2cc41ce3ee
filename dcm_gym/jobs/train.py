"""``dcm-gym train``: train PPO or SAC on ``dcm_gym/VrpPlacement-v0`` from rl-zoo3 YAML."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from dcm_gym.jobs._options import Overwrite, exit_on_error


def command(
    algo: Annotated[str, typer.Option(help="Algorithm: ppo or sac.")] = "ppo",
    config: Annotated[
        Path, typer.Option(help="rl-zoo3 hyperparameter YAML (keyed by env id).")
    ] = Path("configs/ppo.yml"),
    timesteps: Annotated[
        int | None,
        typer.Option(min=1, help="Training budget in env steps (default: the config's)."),
    ] = None,
    seed: Annotated[int, typer.Option(min=0, help="Seed of algorithm, networks, envs.")] = 0,
    out: Annotated[
        Path | None, typer.Option(help="Run folder (default runs/train-<UTC time>).")
    ] = None,
    experiment: Annotated[
        Path | None,
        typer.Option(help="Experiment YAML: env kwargs and callbacks (configs/experiments)."),
    ] = None,
    n_envs: Annotated[int | None, typer.Option(min=1, help="Override the config's n_envs.")] = None,
    vec_env: Annotated[
        str | None, typer.Option(help="dummy or subproc (default from the experiment).")
    ] = None,
    progress: Annotated[bool, typer.Option(help="Show a progress bar.")] = True,
    verbose: Annotated[int, typer.Option(min=0, max=2, help="SB3 verbosity.")] = 0,
    overwrite: Overwrite = False,
) -> None:
    """Train an agent; save model.zip, vecnormalize.pkl and config.yml to the run folder."""
    from dcm_gym.training import train

    with exit_on_error():
        run = train(
            algo,
            config,
            timesteps=timesteps,
            seed=seed,
            out=out,
            experiment=experiment,
            n_envs=n_envs,
            vec_env=vec_env,
            progress_bar=progress,
            verbose=verbose,
            overwrite=overwrite,
        )
    typer.echo(
        f"trained {algo} for {run.timesteps} steps in {run.seconds:.1f} s; saved {run.model_path}"
    )
