"""``dcm-gym evaluate``: placeholder until its issue lands (owned by one developer)."""

from __future__ import annotations

import typer


def command() -> None:
    """Not available yet in this build."""
    raise typer.Exit("dcm-gym evaluate is not available in this build yet")
