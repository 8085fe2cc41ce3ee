"""``dcm-gym demonstrations``: margin-optimal placements of training scenarios, for pretraining."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from dcm_gym.jobs._options import Overwrite, RayAddress, exit_on_error


def command(
    count: Annotated[int, typer.Option(min=0, help="Training scenarios (generator seeds).")] = 600,
    seed: Annotated[int, typer.Option(min=0, help="First training seed.")] = 0,
    variants: Annotated[
        list[str] | None,
        typer.Option(help="Also random variants of this shipped scenario (repeatable)."),
    ] = None,
    n_variants: Annotated[int, typer.Option(min=1, help="Variants per --variants name.")] = 100,
    variant_seed: Annotated[int, typer.Option(min=0, help="First variant seed.")] = 0,
    families: Annotated[
        list[str] | None,
        typer.Option(
            help="Also training scenes of this scene family (repeatable; 'all' for every one)."
        ),
    ] = None,
    n_family: Annotated[int, typer.Option(min=1, help="Scenes per --families name.")] = 50,
    family_seed: Annotated[int, typer.Option(min=0, help="First family seed.")] = 0,
    experiment: Annotated[
        Path | None,
        typer.Option(help="Experiment YAML whose env_kwargs the policy trains with."),
    ] = Path("configs/experiments/shipped.yml"),
    out: Annotated[
        Path,
        typer.Option(
            help="Output file (.npz appended when missing); an existing one only with "
            "--overwrite, never a folder."
        ),
    ] = Path("runs/demonstrations/demonstrations.npz"),
    max_evaluations: Annotated[
        int, typer.Option(min=1, help="Margin evaluations per scenario (Nelder-Mead).")
    ] = 1000,
    workers: Annotated[int, typer.Option(min=1, help="Worker processes (or local Ray CPUs).")] = 2,
    ray_address: RayAddress = None,
    progress: Annotated[bool, typer.Option(help="Show a progress bar.")] = True,
    overwrite: Overwrite = False,
) -> None:
    """Collect (observation, margin-optimal action) pairs; see dcm_gym.training.imitation."""
    from dcm_gym.scenarios.families import FAMILIES, family_scenes
    from dcm_gym.scenarios.variants import variants as make_variants
    from dcm_gym.training.config import load_experiment_config
    from dcm_gym.training.imitation import (
        check_demonstrations_out,
        collect_demonstrations_parallel,
    )

    with exit_on_error():
        path = check_demonstrations_out(out, overwrite=overwrite)  # the file written
        settings = load_experiment_config(experiment)
        items: list = list(range(seed, seed + count))
        for name in variants or []:
            items += make_variants(name, n_variants, seed=variant_seed)
        chosen = list(FAMILIES) if "all" in (families or []) else list(families or [])
        seeds = range(family_seed, family_seed + n_family)
        for name in chosen:
            items += family_scenes(name, seeds)  # held-out seeds are refused below
        data = collect_demonstrations_parallel(
            items,
            settings.env_kwargs,
            max_evaluations=max_evaluations,
            workers=workers,
            ray_address=ray_address,
            out=path,
            progress=progress,
            overwrite=overwrite,
        )
    feasible = float((data["margins"] <= 0.0).mean())
    typer.echo(f"{len(data['seeds'])} demonstrations ({100 * feasible:.0f} % certified) in {path}")
