"""Command-line checks shared by the benchmark scripts."""

from __future__ import annotations

import os
from pathlib import Path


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
