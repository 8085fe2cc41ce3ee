"""Command-line options shared by several ``dcm-gym`` subcommands."""

from __future__ import annotations

from typing import Annotated

import typer

RayAddress = Annotated[
    str | None,
    typer.Option(
        help="Fan out over Ray: 'auto' (a running cluster), a ray:// address, or 'local' "
        "(a local Ray of --workers CPUs); needs the ray extra."
    ),
]
"""``--ray-address`` of the commands that fan out (:mod:`dcm_gym.parallel`)."""
