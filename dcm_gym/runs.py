"""Run folders: every job writes its figures and reports under one folder it names.

:func:`make_run_dir` gives a job its folder, by default ``runs/<job>-<UTC timestamp>``. The
folder is created atomically (``mkdir`` without ``exist_ok``), so two jobs started in the same
second, in threads or in separate processes, never share one: the second gets a ``-1``
suffix, the third ``-2``, and so on. Jobs call it only once their inputs are validated, so bad
input leaves no folder behind.

A run folder carries two markers:

* :data:`RUN_MARKER` (``.dcm-gym-run``), written when the folder is made: it is a dcm-gym run
  folder, which ``overwrite=True`` (``--overwrite``) may empty and reuse;
* :data:`COMPLETE_MARKER` (``COMPLETE``), written last by :func:`finish_run`, listing every
  file of the run with its size and SHA-256. A folder without it, or whose files differ from
  the list, is an unfinished (crashed, killed) run: :func:`is_complete` tells.

An explicit folder (``out``, the commands' ``--out``) is used when it is new or empty. A
non-empty one is refused unless ``overwrite=True``, and even then only when it is a run folder
(its files are deleted first, the ``COMPLETE`` marker before anything else); a folder of other
files is never emptied. A job that runs inside another job's open run folder (the demo's steps)
writes into it, and only the outermost job marks it complete.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import itertools
import json
import os
import shutil
import threading
from pathlib import Path

from dcm_gym._atomic import is_temporary, write_text
from dcm_gym._validation import clip
from dcm_gym.errors import InvalidArgumentError

__all__ = [
    "make_run_dir",
    "finish_run",
    "is_complete",
    "check_out_folder",
    "RUN_MARKER",
    "COMPLETE_MARKER",
]

#: File that marks a folder as a dcm-gym run folder (written first).
RUN_MARKER = ".dcm-gym-run"
#: File that marks a run as complete (written last; lists every file with its SHA-256).
COMPLETE_MARKER = "COMPLETE"

_OPEN: dict[str, int] = {}  # run folders of this process not finished yet -> nesting depth
_LOCK = threading.Lock()


def _stamp() -> str:
    """The current UTC time as a folder-name timestamp (``YYYYmmdd-HHMMSS``)."""
    return _dt.datetime.now(_dt.timezone.utc).strftime("%Y%m%d-%H%M%S")


def _key(path: Path) -> str:
    return str(path.resolve())


def check_out_folder(out: Path | str | None, *, overwrite: bool = False) -> None:
    """Refuse an ``out`` folder that :func:`make_run_dir` would refuse, without creating it.

    Args:
        out: the folder a job will write (None: a new timestamped folder, always fine).
        overwrite: whether an existing run folder may be emptied and reused.

    Raises:
        InvalidArgumentError: ``out`` is a file; or a non-empty folder, without
            ``overwrite`` or not a run folder.
    """
    if out is None:
        return
    path = Path(out)
    with _LOCK:
        if _key(path) in _OPEN:
            return
    if path.exists() and not path.is_dir():
        raise InvalidArgumentError(f"out: {clip(path)} is a file, not a folder")
    if not path.is_dir() or not any(path.iterdir()):
        return
    if not overwrite:
        raise InvalidArgumentError(
            f"out: {clip(path)} is not empty; pass --overwrite (overwrite=True) to "
            "replace the run in it, or choose a new folder"
        )
    if not (path / RUN_MARKER).is_file() and not (path / COMPLETE_MARKER).is_file():
        raise InvalidArgumentError(
            f"out: {clip(path)} is not empty and not a dcm-gym run folder (no "
            f"{RUN_MARKER} in it); --overwrite replaces run folders only: choose a new or "
            "empty folder"
        )


def make_run_dir(
    job: str,
    out: Path | str | None = None,
    *,
    root: Path | str = "runs",
    overwrite: bool = False,
) -> Path:
    """Create and return the run folder of a job (see the module docstring).

    Args:
        job: job name, used as the folder prefix (``<root>/<job>-<UTC timestamp>``).
        out: explicit folder to use instead: created if missing, used if empty; a non-empty
            one only with ``overwrite`` (a run folder is emptied first), or when it is the
            open run folder of a job of this process (the job writes into it).
        root: parent of the timestamped folders when ``out`` is None; created if missing.
        overwrite: empty and reuse an existing run folder ``out``.

    Returns:
        The run folder, holding :data:`RUN_MARKER`. Without ``out``, a folder this call
        created and no other call returned: when ``<job>-<timestamp>`` is taken, the first
        free ``<job>-<timestamp>-<k>`` (k = 1, 2, ...).

    Raises:
        InvalidArgumentError: ``out`` is a file, a non-empty folder without ``overwrite``, a
            non-empty folder that is not a run folder, or taken by another job meanwhile.
    """
    if out is None:
        parent = Path(root)
        parent.mkdir(parents=True, exist_ok=True)
        base = f"{job}-{_stamp()}"
        for suffix in itertools.count():
            path = parent / (base if suffix == 0 else f"{base}-{suffix}")
            try:
                path.mkdir()  # atomic: exactly one caller creates a given folder
            except FileExistsError:
                continue
            _claim(path, job)
            return path
        raise AssertionError("unreachable")  # pragma: no cover - itertools.count never ends
    path = Path(out)
    with _LOCK:
        if _key(path) in _OPEN:  # a step of the job that made it
            _OPEN[_key(path)] += 1
            return path
    check_out_folder(path, overwrite=overwrite)
    if path.is_dir() and any(path.iterdir()):
        _empty(path)
    path.mkdir(parents=True, exist_ok=True)
    _claim(path, job)
    return path


def _claim(path: Path, job: str) -> None:
    """Write the run marker with O_EXCL (one job per folder) and register the folder open."""
    record = {"job": job, "started": _dt.datetime.now(_dt.timezone.utc).isoformat()}
    record["pid"] = os.getpid()
    try:
        descriptor = os.open(path / RUN_MARKER, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
    except FileExistsError:
        raise InvalidArgumentError(
            f"out: {clip(path)} was taken by another job meanwhile; choose another"
        ) from None
    with os.fdopen(descriptor, "w") as stream:
        json.dump(record, stream)
    with _LOCK:
        _OPEN[_key(path)] = 1


def _empty(path: Path) -> None:
    """Delete a run folder's contents, the COMPLETE marker first.

    A folder emptied half-way (a kill meanwhile) then never passes for a complete run.
    """
    marker = path / COMPLETE_MARKER
    if marker.is_file():
        marker.unlink()
    for child in path.iterdir():
        if child.is_dir() and not child.is_symlink():
            shutil.rmtree(child)
        else:
            child.unlink()


def _listing(path: Path) -> dict[str, dict]:
    """Every file under a run folder but the markers and temporaries: size and SHA-256."""
    files = {}
    for file in sorted(p for p in path.rglob("*") if p.is_file()):
        name = file.relative_to(path).as_posix()
        if name in (RUN_MARKER, COMPLETE_MARKER) or is_temporary(file):
            continue
        files[name] = {"bytes": file.stat().st_size, "sha256": _sha256(file)}
    return files


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def finish_run(run_dir: Path | str) -> Path | None:
    """Mark a run folder complete: write :data:`COMPLETE_MARKER` last, listing every file.

    A job running inside another job's open folder (see :func:`make_run_dir`) leaves the
    marking to the outer job; this call then only closes its own step.

    Args:
        run_dir: the folder :func:`make_run_dir` returned.

    Returns:
        The marker's path, or None when an outer job still holds the folder open.
    """
    path = Path(run_dir)
    key = _key(path)
    with _LOCK:
        depth = _OPEN.get(key, 1)
        if depth > 1:
            _OPEN[key] = depth - 1
            return None
        _OPEN.pop(key, None)
    record = {
        "complete": True,
        "finished": _dt.datetime.now(_dt.timezone.utc).isoformat(),
        "files": _listing(path),
    }
    return write_text(path / COMPLETE_MARKER, json.dumps(record, indent=1) + "\n")


def is_complete(run_dir: Path | str) -> bool:
    """Whether a run folder holds a finished run.

    True when its ``COMPLETE`` marker is there and every file it lists has the listed size
    and SHA-256; False for a run that crashed or was killed, or whose files changed since.
    """
    path = Path(run_dir)
    try:
        record = json.loads((path / COMPLETE_MARKER).read_text())
        files = record["files"]
        return record.get("complete") is True and all(
            (path / name).is_file()
            and (path / name).stat().st_size == entry["bytes"]
            and _sha256(path / name) == entry["sha256"]
            for name, entry in files.items()
        )
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return False
