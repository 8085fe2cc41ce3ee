"""The cache folder as a whole: its entries, the size bound, stale temporary files, clearing.

Entries are ``<64 hex digits>.npz``; nothing else in the folder is ever counted or removed,
except the temporary files (``.tmp-*``) of interrupted writes. After each write the folder is
pruned: temporary files older than :data:`STALE_TMP_SECONDS` go, then the least recently used
entries (oldest modification time; a hit touches its file) until the entries fit the bound of
:func:`~dcm_gym.planning.scene_cache.location.max_bytes`.
"""

from __future__ import annotations

import os
import re
import time
from dataclasses import dataclass
from pathlib import Path

from dcm_gym.planning.scene_cache.entry import TMP_PREFIX
from dcm_gym.planning.scene_cache.location import cache_location, enabled, max_bytes

__all__ = ["CacheInfo", "STALE_TMP_SECONDS", "clear", "entries", "info", "prune", "touch"]

#: A temporary file older than this (s) belongs to a write that was killed: it is removed.
STALE_TMP_SECONDS = 600.0

_ENTRY = re.compile(r"[0-9a-f]{64}\.npz")


@dataclass(frozen=True)
class CacheInfo:
    """The state of the disk scene cache.

    Attributes:
        folder: where the entries are (whether or not the cache is on).
        enabled: whether the cache is on (``DCM_GYM_DISK_CACHE``).
        entries: number of entries.
        bytes: their total size, bytes.
        max_bytes: the bound of their total size, bytes (``DCM_GYM_CACHE_MAX_MB``).
        temporary: temporary files of writes in progress or killed.
    """

    folder: Path
    enabled: bool
    entries: int
    bytes: int
    max_bytes: int
    temporary: int


def _scan(folder: Path) -> tuple[list[tuple[float, int, Path]], list[tuple[float, Path]]]:
    """(mtime, size, path) of the entries and (mtime, path) of the temporary files."""
    found, temporary = [], []
    try:
        items = list(os.scandir(folder))
    except OSError:  # no folder yet, or not readable
        return found, temporary
    for item in items:
        try:
            if _ENTRY.fullmatch(item.name) and item.is_file(follow_symlinks=False):
                stat = item.stat(follow_symlinks=False)
                found.append((stat.st_mtime, stat.st_size, Path(item.path)))
            elif item.name.startswith(TMP_PREFIX) and item.is_file(follow_symlinks=False):
                temporary.append((item.stat(follow_symlinks=False).st_mtime, Path(item.path)))
        except OSError:  # removed meanwhile by another process
            continue
    return found, temporary


def entries(folder: Path | None = None) -> list[Path]:
    """The entry files of the folder (default the cache's), least recently used first."""
    found, _ = _scan(cache_location() if folder is None else folder)
    return [path for _, _, path in sorted(found)]


def touch(path: Path) -> None:
    """Mark an entry as just used (its modification time), so eviction keeps it longest."""
    try:
        os.utime(path)
    except OSError:  # a read-only cache still serves
        pass


def prune(folder: Path, now: float | None = None) -> list[Path]:
    """Remove stale temporary files, then the oldest entries until the rest fit the bound.

    Args:
        folder: the cache folder.
        now: the present time (s since the epoch), default ``time.time()``.

    Returns:
        The files removed.

    Raises:
        InvalidArgumentError: a bad ``DCM_GYM_CACHE_MAX_MB``.
    """
    bound = max_bytes()
    now = time.time() if now is None else now
    found, temporary = _scan(folder)
    removed = []
    for mtime, path in temporary:
        if now - mtime > STALE_TMP_SECONDS and _remove(path):
            removed.append(path)
    total = sum(size for _, size, _ in found)
    for _, size, path in sorted(found):
        if total <= bound:
            break
        total -= size
        if _remove(path):
            removed.append(path)
    return removed


def _remove(path: Path) -> bool:
    try:
        path.unlink()
    except FileNotFoundError:  # another process removed it first
        return False
    except OSError:
        return False
    return True


def info() -> CacheInfo:
    """The cache's folder, state, entries, size and bound.

    Raises:
        InvalidArgumentError: a bad ``DCM_GYM_CACHE_MAX_MB``.
    """
    folder = cache_location()
    found, temporary = _scan(folder)
    return CacheInfo(
        folder=folder,
        enabled=enabled(),
        entries=len(found),
        bytes=sum(size for _, size, _ in found),
        max_bytes=max_bytes(),
        temporary=len(temporary),
    )


def clear() -> tuple[int, int]:
    """Remove every entry and temporary file of the cache folder (nothing else in it).

    Returns:
        ``(files removed, bytes freed)``.
    """
    found, temporary = _scan(cache_location())
    count = freed = 0
    for _, size, path in found:
        if _remove(path):
            count, freed = count + 1, freed + size
    for _, path in temporary:
        count += _remove(path)
    return count, freed
