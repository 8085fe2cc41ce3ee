"""``dcm-gym cache info`` and ``dcm-gym cache clear``: the disk cache of prepared scenes.

A command group (``app``, registered with ``add_typer``) rather than one ``command``: see
:mod:`dcm_gym.planning.scene_cache` for what is stored, where, and the size bound.
"""

from __future__ import annotations

import typer

from dcm_gym.jobs._options import exit_on_error

__all__ = ["app", "clear", "info"]

app = typer.Typer(
    help="The disk cache of prepared scenes (rest VRPs, wrench polytopes, g at the rest VRPs).",
    no_args_is_help=True,
)


def _megabytes(count: int) -> str:
    return f"{count / 1e6:.1f} MB"


@app.command("info")
def info() -> None:
    """Print the cache's location, state, number of entries, size and size bound."""
    from dcm_gym.planning import scene_cache

    with exit_on_error():
        state = scene_cache.info()
    switch = "on" if state.enabled else f"off ({scene_cache.ENV_SWITCH}=0)"
    typer.echo(f"location: {state.folder}")
    typer.echo(f"disk cache: {switch}")
    typer.echo(f"entries: {state.entries}")
    typer.echo(f"size: {_megabytes(state.bytes)} ({state.bytes} bytes)")
    typer.echo(
        f"bound: {_megabytes(state.max_bytes)} ({state.max_bytes} bytes; {scene_cache.ENV_MAX_MB} "
        "sets it, least recently used entries go first)"
    )
    if state.temporary:
        typer.echo(f"temporary files: {state.temporary} (writes in progress or interrupted)")


@app.command("clear")
def clear() -> None:
    """Remove every entry (and temporary file) of the cache; nothing else in its folder."""
    from dcm_gym.planning import scene_cache

    with exit_on_error():
        removed, freed = scene_cache.clear()
    folder = scene_cache.cache_location()
    typer.echo(f"removed {removed} files ({_megabytes(freed)}) from {folder}")
