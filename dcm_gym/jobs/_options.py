"""Command-line options shared by several ``dcm-gym`` subcommands."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Annotated

import typer

from dcm_gym.errors import DcmGymError

RayAddress = Annotated[
    str | None,
    typer.Option(
        help="Fan out over Ray: 'auto' (a running cluster), a ray:// address, or 'local' "
        "(a local Ray of --workers CPUs); needs the ray extra."
    ),
]
"""``--ray-address`` of the commands that fan out (:mod:`dcm_gym.parallel`)."""


@contextmanager
def exit_on_error() -> Iterator[None]:
    """Turn a :class:`~dcm_gym.errors.DcmGymError` into ``error: <message>`` on stderr and exit 2.

    The commands' one way of reporting bad input: the message names the argument, no traceback.
    """
    try:
        yield
    except DcmGymError as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(2) from None
