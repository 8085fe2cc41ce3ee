"""One cache entry on disk: a ``.npz`` of plain arrays, written atomically, read strictly.

An entry holds the prepared arrays of one scene, ``inputs`` (the canonical JSON of the key's
inputs, :func:`dcm_gym.planning.scene_cache.inputs.key_inputs`) and ``checksum`` (SHA-256 of
every other array's name, dtype, shape and bytes, :func:`checksum`).

:func:`read_arrays` trusts nothing in the file: it accepts only an uncompressed zip of ``.npy``
members (what :func:`write_arrays` writes), reads each header with numpy's format parser,
refuses object dtypes and sizes that do not match the member, and never unpickles. Whatever
goes wrong (a zip error, an unknown compression method, a truncated member, a bad header)
becomes an :class:`EntryError` saying what. :func:`check_arrays` then checks every array's
dtype, shape, finiteness and range against the scene.
"""

from __future__ import annotations

import hashlib
import io
import math
import os
import stat
import tempfile
import zipfile
from pathlib import Path

import numpy as np

__all__ = ["EntryError", "checksum", "check_arrays", "read_arrays", "write_arrays"]

#: Prefix of the temporary files an atomic write renames into place.
TMP_PREFIX = ".tmp-"
#: Largest entry read, in bytes (entries are 20-100 kB; anything far larger is not ours).
MAX_ENTRY_BYTES = 64 * 2**20
#: Allowed error of ``start_cost`` against ``sum(1 - start_fractions)`` (its definition).
COST_ATOL = 1e-9


class EntryError(Exception):
    """An entry that cannot be served; the message says why (the file is rebuilt)."""


def checksum(arrays: dict[str, np.ndarray]) -> str:
    """SHA-256 (hex) of every array but ``checksum``: name, dtype, shape and bytes, by name."""
    digest = hashlib.sha256()
    for name in sorted(arrays):
        if name == "checksum":
            continue
        array = np.ascontiguousarray(arrays[name])
        for data in (name.encode(), array.dtype.str.encode(), repr(array.shape).encode()):
            digest.update(len(data).to_bytes(8, "little") + data)
        data = array.tobytes()
        digest.update(len(data).to_bytes(8, "little") + data)
    return digest.hexdigest()


def write_arrays(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """Write ``arrays`` and their :func:`checksum` to ``path`` atomically (temp file, rename).

    Raises:
        OSError: the folder cannot be made or written (nothing is left behind).
    """
    arrays = {**arrays, "checksum": np.asarray(checksum(arrays))}
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=TMP_PREFIX, suffix=".npz")
    try:
        with os.fdopen(fd, "wb") as handle:
            np.savez(handle, **arrays)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _read_member(archive: zipfile.ZipFile, info: zipfile.ZipInfo) -> np.ndarray:
    if info.compress_type != zipfile.ZIP_STORED:
        raise EntryError(f"member {info.filename!r}: compression method {info.compress_type}")
    data = archive.read(info)
    stream = io.BytesIO(data)
    version = np.lib.format.read_magic(stream)
    if version == (1, 0):
        shape, fortran, dtype = np.lib.format.read_array_header_1_0(stream)
    elif version == (2, 0):
        shape, fortran, dtype = np.lib.format.read_array_header_2_0(stream)
    else:
        raise EntryError(f"member {info.filename!r}: .npy format version {version}")
    if dtype.hasobject:
        raise EntryError(f"member {info.filename!r}: object dtype")
    count = math.prod(shape)
    body = data[stream.tell() :]
    if count * dtype.itemsize != len(body):
        raise EntryError(
            f"member {info.filename!r}: {len(body)} bytes of data for shape {shape}, {dtype}"
        )
    array = np.frombuffer(body, dtype=dtype, count=count)
    return array.reshape(shape, order="F" if fortran else "C").copy()


def read_arrays(path: Path) -> dict[str, np.ndarray]:
    """The arrays of an entry, read without trusting the file.

    Raises:
        FileNotFoundError: no file, or no folder (a miss, not damage).
        EntryError: anything else that keeps the file from being read, with the cause.
    """
    try:
        status = path.stat()
    except OSError:  # no file, or no folder: nothing stored
        raise FileNotFoundError(path) from None
    size = status.st_size
    try:
        if not stat.S_ISREG(status.st_mode):  # a fifo or a device would block or never end
            raise EntryError("not a regular file")
        if size > MAX_ENTRY_BYTES:
            raise EntryError(f"{size} bytes, more than an entry can hold ({MAX_ENTRY_BYTES})")
        with zipfile.ZipFile(path) as archive:
            members = archive.infolist()
            if sum(info.file_size for info in members) > size:
                raise EntryError("members larger than the file (not an uncompressed archive)")
            arrays = {}
            for info in members:
                name = info.filename.removesuffix(".npy")
                if not info.filename.endswith(".npy") or name in arrays:
                    raise EntryError(f"unexpected member {info.filename!r}")
                arrays[name] = _read_member(archive, info)
    except (EntryError, FileNotFoundError):  # damage, or removed meanwhile (a miss)
        raise
    except Exception as exc:  # noqa: BLE001 - any failure to parse untrusted bytes is damage
        raise EntryError(f"unreadable ({type(exc).__name__}: {str(exc)[:200]})") from None
    return arrays


def _expect(arrays: dict, name: str, dtype: str, shape: tuple) -> np.ndarray:
    if name not in arrays:
        raise EntryError(f"no array {name!r}")
    array = arrays[name]
    if array.dtype != np.dtype(dtype) or array.shape != shape:
        raise EntryError(
            f"{name}: expected {np.dtype(dtype)} {shape}, got {array.dtype} {array.shape}"
        )
    if array.dtype.kind == "f" and not np.all(np.isfinite(array)):
        raise EntryError(f"{name}: not finite")
    return array


def _expect_rows(arrays: dict, name: str, width: int | None, rows: int | None) -> np.ndarray:
    array = arrays.get(name)
    if array is None or array.ndim != (1 if width is None else 2):
        raise EntryError(f"no array {name!r} of the right rank")
    count = array.shape[0] if rows is None else rows
    return _expect(arrays, name, "f8", (count,) if width is None else (count, width))


def check_arrays(arrays: dict, inputs: str, n_stances: int, n_waypoints: int) -> None:
    """Check an entry against the scene: inputs, checksum, dtypes, shapes, finiteness, ranges.

    Args:
        arrays: what :func:`read_arrays` returned.
        inputs: the key inputs the entry must have been written for.
        n_stances: the scene's number of stances.
        n_waypoints: the scene's number of waypoints n.

    Raises:
        EntryError: the first thing found wrong.
    """
    stored = arrays.get("inputs")
    if stored is None or stored.dtype.kind != "U" or stored.shape != () or str(stored) != inputs:
        raise EntryError("written for other inputs (another scene, code or library version)")
    if str(_expect(arrays, "checksum", "U64", ())) != checksum(arrays):
        raise EntryError("checksum mismatch")
    count, n = n_stances, n_waypoints
    _expect(arrays, "vrps", "f8", (count, 3))
    if np.any(_expect(arrays, "objective", "f8", (count,)) < 0):
        raise EntryError("objective: negative value of eq. (36)")
    _expect(arrays, "feasible", "?", (count,))
    if np.any(_expect(arrays, "evaluations", "i8", (count,)) < 0):
        raise EntryError("evaluations: negative count")
    if _expect(arrays, "seconds", "f8", ()) < 0:
        raise EntryError("seconds: negative")
    fractions = _expect(arrays, "start_fractions", "f8", (n,))
    if np.any((fractions < 0) | (fractions > 1)):
        raise EntryError("start_fractions: outside [0, 1]")
    if np.any(_expect(arrays, "start_n_points", "i8", (n,)) < 1):
        raise EntryError("start_n_points: a hull without points")
    cost = float(_expect(arrays, "start_cost", "f8", ()))
    if not 0.0 <= cost <= n or abs(cost - float(np.sum(1.0 - fractions))) > COST_ATOL * n:
        raise EntryError(f"start_cost: {cost} is not sum(1 - start_fractions) in [0, {n}]")
    has = _expect(arrays, "has_polytope", "?", (count,))
    expected = {"inputs", "checksum", "vrps", "objective", "feasible", "evaluations", "seconds"}
    expected |= {"start_fractions", "start_n_points", "start_cost", "has_polytope"}
    for k in np.flatnonzero(has):
        _expect(arrays, f"reference_{k}", "f8", (3,))
        rows = _expect_rows(arrays, f"A_{k}", 6, None).shape[0]
        _expect_rows(arrays, f"b_{k}", None, rows)
        rows = _expect_rows(arrays, f"E_{k}", 6, None).shape[0]
        _expect_rows(arrays, f"e_{k}", None, rows)
        expected |= {f"{name}_{k}" for name in ("reference", "A", "b", "E", "e")}
    extra = sorted(set(arrays) - expected)
    if extra:
        raise EntryError(f"unexpected arrays {extra[:5]}")
