"""Argument checks shared by the public functions (internal).

Each helper names the argument in its error message so that users see which input was bad.
"""

from __future__ import annotations

import math
import reprlib
from collections.abc import Mapping, Sequence, Set
from dataclasses import dataclass

import numpy as np

from dcm_gym.errors import InvalidArgumentError, NonFiniteError, OutOfRangeError, ShapeError

__all__ = [
    "as_float_array",
    "as_points",
    "as_point",
    "as_times",
    "positive_scalar",
    "finite_scalar",
    "PhysicalRange",
    "in_range",
    "short",
    "clip",
]


def as_float_array(
    name: str,
    value,
    shape: Sequence[int | None] | None = None,
    *,
    allow_nonfinite: bool = False,
) -> np.ndarray:
    """Convert ``value`` to a float64 array and check its shape and finiteness.

    Args:
        name: argument name used in error messages.
        value: array-like input.
        shape: expected shape; ``None`` entries match any length.
        allow_nonfinite: accept NaN/inf entries (default False).

    Returns:
        The validated float64 array (a copy only when conversion needs one).

    Raises:
        ShapeError: wrong number of dimensions or wrong length along an axis.
        NonFiniteError: NaN or inf present and not allowed.
        InvalidArgumentError: the value cannot be read as numbers.
    """
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as exc:
        raise InvalidArgumentError(f"{name}: cannot be read as a float array ({exc})") from None
    if shape is not None:
        if array.ndim != len(shape):
            raise ShapeError(
                f"{name}: expected {len(shape)}-D array of shape {_fmt(shape)}, "
                f"got shape {array.shape}"
            )
        for axis, (got, want) in enumerate(zip(array.shape, shape, strict=True)):
            if want is not None and got != want:
                raise ShapeError(
                    f"{name}: expected shape {_fmt(shape)}, got {array.shape} (axis {axis})"
                )
    if not allow_nonfinite and not np.all(np.isfinite(array)):
        raise NonFiniteError(f"{name}: contains NaN or inf")
    return array


def as_points(name: str, value, dim: int = 3, count: int | None = None) -> np.ndarray:
    """Validate an (k, dim) array of points (rows), finite, float64."""
    return as_float_array(name, value, (count, dim))


def as_point(name: str, value, dim: int = 3) -> np.ndarray:
    """Validate a single finite point of length ``dim``."""
    return as_float_array(name, value, (dim,))


def finite_scalar(name: str, value) -> float:
    """Validate a finite real scalar and return it as a Python float."""
    array = as_float_array(name, value)
    if array.ndim != 0:
        raise ShapeError(f"{name}: expected a scalar, got shape {array.shape}")
    return float(array)


def positive_scalar(name: str, value) -> float:
    """Validate a finite scalar > 0 and return it as a Python float."""
    number = finite_scalar(name, value)
    if number <= 0.0:
        raise OutOfRangeError(f"{name}: must be > 0, got {number}")
    return number


@dataclass(frozen=True)
class PhysicalRange:
    """An interval of accepted physical values, printed as ``[1, 1000] kg`` or ``(0, 10]``.

    Attributes:
        low: lower end.
        high: upper end (``math.inf`` for no upper bound; ``high_open=False`` then accepts inf).
        unit: unit appended to the printed interval (``""`` for dimensionless values).
        low_open: the lower end itself is excluded.
        high_open: the upper end itself is excluded.
    """

    low: float
    high: float
    unit: str = ""
    low_open: bool = False
    high_open: bool = False

    def __contains__(self, value: float) -> bool:
        if math.isnan(value):
            return False
        above = value > self.low if self.low_open else value >= self.low
        below = value < self.high if self.high_open else value <= self.high
        return above and below

    def __str__(self) -> str:
        text = (
            f"{'(' if self.low_open else '['}{_number(self.low)}, "
            f"{_number(self.high)}{')' if self.high_open else ']'}"
        )
        return f"{text} {self.unit}" if self.unit else text


def in_range(name: str, value, accepted: PhysicalRange, error: type | None = None) -> float:
    """Validate a real scalar inside a :class:`PhysicalRange` and return it as a Python float.

    Args:
        name: argument or field name used in error messages.
        value: the number (bools and strings are refused).
        accepted: the accepted interval; infinity passes only as its closed upper end.
        error: exception class for every failure; ``None`` (default) picks it by the kind of
            failure, as listed under Raises.

    Raises:
        InvalidArgumentError: not a real number.
        NonFiniteError: NaN, or an infinity outside the range.
        OutOfRangeError: a finite value outside the range.
    """

    def fail(kind: type, message: str) -> Exception:
        return (kind if error is None else error)(f"{name}: {message}")

    if isinstance(value, bool | str | bytes):
        raise fail(InvalidArgumentError, f"expected a number in {accepted}, got {short(value)}")
    item = value
    for _ in range(64):  # [[5.0]] reads as 5.0; a list of any other length is no number
        if not isinstance(item, Sequence) or len(item) != 1:
            break
        item = item[0]
    if isinstance(item, Sequence | Mapping | Set):  # before numpy walks a huge nested list
        raise fail(InvalidArgumentError, f"expected a number in {accepted}, got {short(value)}")
    try:
        number = float(np.asarray(item, dtype=np.float64).reshape(()))
    except (TypeError, ValueError, OverflowError):
        raise fail(
            InvalidArgumentError, f"expected a number in {accepted}, got {short(value)}"
        ) from None
    if number not in accepted:
        kind = OutOfRangeError if math.isfinite(number) else NonFiniteError
        raise fail(kind, f"must be in {accepted}, got {number!r}")
    return number


def short(value, limit: int = 80) -> str:
    """A repr of ``value`` of at most ``limit`` characters, for error messages about any input.

    The text is built by :class:`_BoundedRepr` (a :class:`reprlib.Repr`): at most 3 levels
    deep, 6 items of a list, tuple, set or mapping, ``limit`` characters of a string or
    bytes, and huge integers by their size, so its cost is bounded whatever the value (a
    YAML alias bomb of 10**9 nested items, a recursive list, a 5000-digit integer) and the
    full repr is never built.
    """
    limit = max(int(limit), 16)
    try:
        text = _BoundedRepr(limit).repr(value)
    except Exception:  # a broken __repr__ of a user object
        text = f"<{type(value).__name__} object>"
    return text if len(text) <= limit else f"{text[: limit - 3]}..."


def clip(text: str, limit: int = 200) -> str:
    """``text`` (a path, a message) cut to ``limit`` characters, without quotes."""
    text = str(text)
    return text if len(text) <= limit else f"{text[: max(limit, 16) - 3]}..."


class _BoundedRepr(reprlib.Repr):
    """:class:`reprlib.Repr` whose cost and length are bounded for every value."""

    def __init__(self, limit: int):
        super().__init__()
        self.maxlevel = 3
        self.maxtuple = self.maxlist = self.maxarray = self.maxdict = 6
        self.maxset = self.maxfrozenset = self.maxdeque = 6
        self.maxstring = self.maxother = self.maxlong = limit

    def repr_int(self, x, level):
        if x.bit_length() > 256:  # str() of a huge int is slow, or refused past 4300 digits
            return f"<int of {x.bit_length()} bits>"
        return super().repr_int(x, level)

    def repr_bytes(self, x, level):
        text = repr(x[: self.maxstring])
        return text if len(x) <= self.maxstring else f"{text}..."

    def repr_bytearray(self, x, level):
        return f"bytearray({self.repr_bytes(bytes(x[: self.maxstring + 1]), level)})"

    def repr_ndarray(self, x, level):
        if x.dtype == object:  # numpy would repr every shown item in full
            return f"<ndarray of shape {x.shape}, dtype object>"
        with np.printoptions(threshold=6, edgeitems=2):
            return repr(x)

    def repr_instance(self, x, level):
        if isinstance(x, Mapping | Set):  # not a dict or set: reprlib would repr it whole
            return f"<{type(x).__name__} of {len(x)} items>"
        if isinstance(x, Sequence) and not isinstance(x, str | bytes):
            return f"<{type(x).__name__} of {len(x)} items>"
        return super().repr_instance(x, level)


def _number(value: float) -> str:
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    return f"{value:g}"


def as_times(name: str, value, end: float) -> np.ndarray:
    """Validate times of a motion: a scalar or 1-D array, finite, each in ``[0, end]`` (s).

    A relative slack of 1e-12 above ``end`` absorbs rounding of summed durations; the result
    is clipped to ``[0, end]``.

    Raises:
        ShapeError: more than one dimension.
        NonFiniteError: NaN or inf.
        OutOfRangeError: a time outside ``[0, end]``.
    """
    times = np.atleast_1d(as_float_array(name, value))
    if times.ndim != 1:
        raise ShapeError(f"{name}: expected a scalar or 1-D array, got shape {times.shape}")
    if np.any(times < 0.0) or np.any(times > end * (1.0 + 1e-12)):
        raise OutOfRangeError(f"{name}: every time must lie in [0, duration] = [0, {end:g}] s")
    return np.clip(times, 0.0, end)


def _fmt(shape: Sequence[int | None]) -> str:
    return "(" + ", ".join("k" if s is None else str(s) for s in shape) + ")"
