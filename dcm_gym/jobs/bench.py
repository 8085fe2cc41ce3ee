"""``dcm-gym bench``: run the repository's benchmark scripts (``benchmarks/bench_*.py``)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Annotated

import typer

from dcm_gym.errors import InvalidArgumentError

__all__ = ["command"]


def command(
    directory: Annotated[
        Path, typer.Option("--dir", help="Folder holding the bench_*.py scripts.")
    ] = Path("benchmarks"),
    only: Annotated[
        list[str] | None, typer.Option(help="Run only these topics, e.g. --only dcm --only hulls.")
    ] = None,
) -> None:
    """Run each benchmark script and print its markdown section (see benchmarks/RESULTS.md).

    Runs inside the commands' error context (:func:`dcm_gym.jobs._options.guarded`): a bad
    ``--dir`` or ``--only`` is one ``error:`` line and exit status 2.
    """
    if not directory.is_dir():
        raise InvalidArgumentError(
            f"--dir: {directory} is not a folder; run from the repository root or pass --dir"
        )
    scripts = sorted(directory.glob("bench_*.py"))
    if only:
        scripts = [s for s in scripts if s.stem.removeprefix("bench_") in set(only)]
    if not scripts:
        raise InvalidArgumentError(f"--only: no matching bench_*.py in {directory}")
    failed = []
    for script in scripts:
        typer.echo(f"\n## {script.name}\n")
        result = subprocess.run([sys.executable, str(script)], check=False)
        if result.returncode != 0:
            failed.append(script.name)
    if failed:
        typer.echo(f"failed: {', '.join(failed)}", err=True)
        raise typer.Exit(1)
