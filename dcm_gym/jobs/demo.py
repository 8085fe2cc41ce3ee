"""``dcm-gym demo``: placeholder until its issue lands (owned by one developer)."""

from __future__ import annotations

import typer


def command() -> None:
    """Not available yet in this build."""
    raise typer.Exit("dcm-gym demo is not available in this build yet")
