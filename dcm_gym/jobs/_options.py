"""Command-line options and the error context shared by the ``dcm-gym`` subcommands."""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Annotated

import typer

from dcm_gym.errors import DcmGymError

__all__ = ["RayAddress", "Overwrite", "exit_on_error", "guarded", "one_line"]

RayAddress = Annotated[
    str | None,
    typer.Option(
        help="Fan out over Ray: 'auto' (a running cluster), a ray:// address, or 'local' "
        "(a local Ray of --workers CPUs); needs the ray extra."
    ),
]
"""``--ray-address`` of the commands that fan out (:mod:`dcm_gym.parallel`)."""

Overwrite = Annotated[
    bool,
    typer.Option(
        "--overwrite",
        help="Replace what --out holds: an earlier run folder (emptied first) or file. "
        "Without it an existing file or non-empty folder is refused.",
    ),
]
"""``--overwrite`` of the commands that write ``--out`` (:func:`dcm_gym.runs.make_run_dir`)."""


def one_line(message: str, limit: int = 2000) -> str:
    """A message on one line (newlines and runs of spaces become one space), cut to ``limit``."""
    text = " ".join(str(message).split())
    return text if len(text) <= limit else f"{text[: limit - 3]}..."


@contextmanager
def exit_on_error() -> Iterator[None]:
    """Turn a user error into one line ``error: <message>`` on stderr and exit status 2.

    User errors are :class:`~dcm_gym.errors.DcmGymError` (bad arguments, scenario or policy
    files, missing extras) and :class:`OSError` (a folder that cannot be written, a full
    disk): the message names the argument or file, and no traceback is printed.
    """
    try:
        yield
    except DcmGymError as exc:
        typer.echo(f"error: {one_line(str(exc))}", err=True)
        raise typer.Exit(2) from None
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        reason = exc.strerror or str(exc)
        typer.echo(f"error: {one_line(where + reason)}", err=True)
        raise typer.Exit(2) from None


def guarded(command: Callable) -> Callable:
    """The command run inside :func:`exit_on_error` (the signature typer reads is kept)."""

    @functools.wraps(command)
    def run(*args, **kwargs):
        with exit_on_error():
            return command(*args, **kwargs)

    return run
