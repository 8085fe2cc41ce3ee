"""Command-line checks and scratch folders shared by the benchmark scripts."""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
from pathlib import Path

#: The run's scratch folder (made on first use, removed when the process exits).
_SCRATCH: list[str] = []


def writable_file(parser, path: str, what: str = "JSON file") -> Path:
    """``--out`` as a Path whose folder exists and is writable, and that is not a folder.

    Checked before any work (a run of an hour must end written); ``parser.error`` names the
    option otherwise.
    """
    out = Path(path)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        parser.error(f"--out: cannot make the folder of {path!r} ({error})")
    if out.is_dir() or not os.access(out.parent, os.W_OK):
        parser.error(f"--out: expected a {what} path that can be written, got {path!r}")
    return out


def scratch_dir(prefix: str) -> str:
    """A new empty folder for a run's temporary disk caches, removed when the process exits.

    Every folder of a run lies in one temporary folder (a cold-cache benchmark makes a new
    cache per repeat, 13 MB each, which used to stay in /tmp).
    """
    if not _SCRATCH:
        _SCRATCH.append(tempfile.mkdtemp(prefix="dcm_gym-bench-"))
        atexit.register(shutil.rmtree, _SCRATCH[0], ignore_errors=True)
    return tempfile.mkdtemp(prefix=prefix, dir=_SCRATCH[0])
