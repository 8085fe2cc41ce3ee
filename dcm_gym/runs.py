"""Run folders: every job writes its figures and reports under one folder it names.

:func:`make_run_dir` gives a job its folder, by default ``runs/<job>-<UTC timestamp>``. The
folder is created atomically (``mkdir`` without ``exist_ok``), so two jobs started in the same
second, in threads or in separate processes, never share one: the second gets a ``-1``
suffix, the third ``-2``, and so on.
"""

from __future__ import annotations

import datetime as _dt
import itertools
from pathlib import Path

__all__ = ["make_run_dir"]


def _stamp() -> str:
    """The current UTC time as a folder-name timestamp (``YYYYmmdd-HHMMSS``)."""
    return _dt.datetime.now(_dt.timezone.utc).strftime("%Y%m%d-%H%M%S")


def make_run_dir(job: str, out: Path | str | None = None, *, root: Path | str = "runs") -> Path:
    """Create and return the run folder of a job.

    Args:
        job: job name, used as the folder prefix (``<root>/<job>-<UTC timestamp>``).
        out: explicit folder to use instead; created if missing and reused if present (the
            caller named it).
        root: parent of the timestamped folders when ``out`` is None; created if missing.

    Returns:
        The (existing) run folder. Without ``out``, a folder this call created and no other
        call returned: when ``<job>-<timestamp>`` is taken, the first free
        ``<job>-<timestamp>-<k>`` (k = 1, 2, ...).
    """
    if out is not None:
        path = Path(out)
        path.mkdir(parents=True, exist_ok=True)
        return path
    parent = Path(root)
    parent.mkdir(parents=True, exist_ok=True)
    base = f"{job}-{_stamp()}"
    for suffix in itertools.count():
        path = parent / (base if suffix == 0 else f"{base}-{suffix}")
        try:
            path.mkdir()  # atomic: exactly one caller creates a given folder
        except FileExistsError:
            continue
        return path
    raise AssertionError("unreachable")  # pragma: no cover - itertools.count never ends
