"""Run folders: every job writes its figures and reports under one folder it names."""

from __future__ import annotations

import datetime as _dt
from pathlib import Path

__all__ = ["make_run_dir"]


def make_run_dir(job: str, out: Path | str | None = None) -> Path:
    """Create and return the run folder of a job.

    Args:
        job: job name, used as the folder prefix (``runs/<job>-<UTC timestamp>``).
        out: explicit folder to use instead; created if missing.

    Returns:
        The (existing) run folder.
    """
    if out is None:
        stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y%m%d-%H%M%S")
        path = Path("runs") / f"{job}-{stamp}"
        suffix = 1
        while path.exists():
            path = Path("runs") / f"{job}-{stamp}-{suffix}"
            suffix += 1
    else:
        path = Path(out)
    path.mkdir(parents=True, exist_ok=True)
    return path
