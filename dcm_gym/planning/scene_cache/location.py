"""Where the disk scene cache lives and how large it may grow (environment variables)."""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

from dcm_gym.errors import InvalidArgumentError

__all__ = [
    "ENV_DIR",
    "ENV_MAX_MB",
    "ENV_SWITCH",
    "DEFAULT_MAX_MB",
    "cache_dir",
    "cache_location",
    "enabled",
    "max_bytes",
]

#: Environment variable naming the cache folder (the scene files go to its ``scenes`` subfolder).
ENV_DIR = "DCM_GYM_CACHE_DIR"
#: Environment variable that disables the disk cache when ``0``, ``off``, ``false`` or ``no``.
ENV_SWITCH = "DCM_GYM_DISK_CACHE"
#: Environment variable bounding the cache's size on disk, in MB (10^6 bytes).
ENV_MAX_MB = "DCM_GYM_CACHE_MAX_MB"
#: Bound of the cache's size on disk when :data:`ENV_MAX_MB` is not set, in MB.
DEFAULT_MAX_MB = 500.0

_OFF = ("0", "off", "false", "no")


def _user_cache_root() -> Path:
    try:
        import platformdirs
    except ImportError:
        platformdirs = None
    if platformdirs is not None:
        return Path(platformdirs.user_cache_dir("dcm_gym"))
    if sys.platform == "darwin":
        return Path.home() / "Library" / "Caches" / "dcm_gym"
    if os.name == "nt":
        base = os.environ.get("LOCALAPPDATA") or str(Path.home() / "AppData" / "Local")
        return Path(base) / "dcm_gym" / "Cache"
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "dcm_gym"


def enabled() -> bool:
    """Whether the disk cache is on (:data:`ENV_SWITCH` is not ``0``/``off``/``false``/``no``)."""
    return os.environ.get(ENV_SWITCH, "").strip().lower() not in _OFF


def cache_location() -> Path:
    """The folder of the scene files, whether the cache is on or off."""
    override = os.environ.get(ENV_DIR, "").strip()
    root = Path(override).expanduser() if override else _user_cache_root()
    return root / "scenes"


def cache_dir() -> Path | None:
    """The folder of the scene files, or None when the disk cache is disabled."""
    return cache_location() if enabled() else None


def max_bytes() -> int:
    """The bound of the cache's size on disk, in bytes (:data:`ENV_MAX_MB`, default 500 MB).

    Raises:
        InvalidArgumentError: :data:`ENV_MAX_MB` is not a positive finite number.
    """
    raw = os.environ.get(ENV_MAX_MB, "").strip()
    if not raw:
        return int(DEFAULT_MAX_MB * 1e6)
    try:
        megabytes = float(raw)
    except ValueError:
        megabytes = math.nan
    if not math.isfinite(megabytes) or megabytes <= 0:
        raise InvalidArgumentError(
            f"{ENV_MAX_MB}: expected a positive number of megabytes (10^6 bytes), got "
            f"{raw[:40]!r}; set {ENV_SWITCH}=0 to turn the disk cache off"
        )
    return max(1, int(megabytes * 1e6))
