"""Atomic writes of result files (internal): a temporary file in the same folder, then rename.

Every result file (JSON, CSV, markdown tables, figures, ``.npz`` arrays, GIFs) is written
under a temporary name beside its final one and moved into place with :func:`os.replace`, so
a reader (or a run killed half-way) sees either the old file or the complete new one, never a
partial file under the final name. The temporary name keeps the final suffix, so writers that
pick a format by suffix (``savefig``, ``np.savez``, ``imageio``) behave as for the final name:
``.<stem>.<pid>-<token>.tmp<suffix>``. A temporary file left by a killed process (its pid no
longer running, or older than a day) is removed the next time the same file is written.
"""

from __future__ import annotations

import os
import re
import secrets
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = [
    "atomic_path",
    "write_text",
    "write_bytes",
    "save_figure",
    "is_temporary",
    "remove_stale_temporaries",
]

_TEMPORARY = re.compile(r"^\.(?P<stem>.*)\.(?P<pid>\d+)-[0-9a-f]{8}\.tmp(?P<suffix>.*)$")
#: A temporary file older than this is stale even if its pid runs again (pids are reused), s.
STALE_SECONDS = 24 * 3600.0


def is_temporary(path: str | Path) -> bool:
    """Whether ``path`` is named like a temporary file of :func:`atomic_path`."""
    return _TEMPORARY.match(Path(path).name) is not None


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path to write ``path`` through; moved onto ``path`` when the block ends.

    The folder is created if missing. If the block raises, the temporary file is removed and
    ``path`` is left as it was. The file's data is flushed to disk before the rename.

    Args:
        path: the final file.

    Yields:
        The temporary path (same folder, same suffix).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(path)
    temporary = path.with_name(
        f".{path.stem}.{os.getpid()}-{secrets.token_hex(4)}.tmp{path.suffix}"
    )
    try:
        yield temporary
        _flush(temporary)
        os.replace(temporary, path)
    finally:
        if temporary.exists():
            temporary.unlink()


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; return ``path``."""
    return write_bytes(path, text.encode("utf-8"))


def write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; return ``path``."""
    path = Path(path)
    with atomic_path(path) as temporary:
        temporary.write_bytes(data)
    return path


def save_figure(figure, path: str | Path, **options) -> Path:
    """``figure.savefig(path, **options)`` written atomically; return ``path``.

    The format is the one ``path``'s suffix names (``.png`` by default without one).
    """
    path = Path(path)
    options.setdefault("format", path.suffix.lstrip(".") or "png")
    with atomic_path(path) as temporary:
        figure.savefig(temporary, **options)
    return path


def remove_stale_temporaries(path: str | Path) -> list[Path]:
    """Remove the temporary files of ``path`` that a killed process left beside it.

    A temporary file is stale when the process that made it no longer runs, or when it is
    older than :data:`STALE_SECONDS`. Temporary files of running writers stay.

    Returns:
        The files removed.
    """
    path = Path(path)
    removed = []
    try:
        candidates = list(path.parent.glob(f".{_glob_escape(path.stem)}.*.tmp*"))
    except OSError:
        return removed
    for candidate in candidates:
        match = _TEMPORARY.match(candidate.name)
        if match is None or match["stem"] != path.stem or match["suffix"] != path.suffix:
            continue
        try:
            old = time.time() - candidate.stat().st_mtime > STALE_SECONDS
            if old or not _running(int(match["pid"])):
                candidate.unlink()
                removed.append(candidate)
        except OSError:
            continue  # gone already, or not ours to remove
    return removed


def _running(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, OSError):
        return True  # someone else's process, or a pid we cannot judge: leave its file
    return True


def _flush(path: Path) -> None:
    """Push a written file's data to disk, so the rename never exposes an empty file."""
    try:
        descriptor = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(descriptor)
    except OSError:
        pass
    finally:
        os.close(descriptor)


def _glob_escape(text: str) -> str:
    return re.sub(r"([*?\[])", r"[\1]", text)
