"""Temporal interpolation of the VRP inside a transition phase, eq. (12).

The VRP of a phase moves as ``v(t) = (1 - f(t)) v0 + f(t) vT`` with ``f(t) = s(t / T)`` and a
polynomial ``s`` that satisfies ``s(0) = 0``, ``s(1) = 1`` and ``0 <= s <= 1`` on [0, 1]. The
derivatives are ``f^(k)(t) = s^(k)(t / T) / T^k``.
"""

from __future__ import annotations

import functools

import numpy as np
from numpy.polynomial import polynomial as npoly

from dcm_gym._validation import as_float_array, positive_scalar
from dcm_gym.errors import InvalidArgumentError, OutOfRangeError

__all__ = ["PolynomialInterpolation", "Smoothstep", "as_interpolation"]

_SMOOTHSTEP_COEFFICIENTS: dict[int, tuple[float, ...]] = {
    1: (0.0, 1.0),
    3: (0.0, 0.0, 3.0, -2.0),
    5: (0.0, 0.0, 0.0, 10.0, -15.0, 6.0),
    7: (0.0, 0.0, 0.0, 0.0, 35.0, -84.0, 70.0, -20.0),
}
_TOLERANCE = 1e-12


class PolynomialInterpolation:
    """A user polynomial ``s(τ) = Σ_k c_k τ^k`` used as the interpolation of eq. (12).

    Args:
        coefficients: ``c_0 .. c_p`` in ascending powers of τ; trailing zeros are dropped.

    Raises:
        InvalidArgumentError: if ``s(0) != 0``, ``s(1) != 1`` or ``s`` leaves [0, 1] on [0, 1].
    """

    def __init__(self, coefficients) -> None:
        c = as_float_array("coefficients", coefficients, (None,))
        c = np.trim_zeros(c, "b")
        if c.size < 2:
            raise InvalidArgumentError("coefficients: polynomial must have degree >= 1")
        if abs(c[0]) > _TOLERANCE:
            raise InvalidArgumentError(f"coefficients: s(0) must be 0, got {c[0]:g}")
        if abs(c.sum() - 1.0) > _TOLERANCE:
            raise InvalidArgumentError(f"coefficients: s(1) must be 1, got {c.sum():g}")
        extremes = self._extreme_values(c)
        if extremes.min() < -_TOLERANCE or extremes.max() > 1.0 + _TOLERANCE:
            raise InvalidArgumentError(
                "coefficients: s(τ) must stay in [0, 1] for τ in [0, 1], "
                f"got range [{extremes.min():g}, {extremes.max():g}]"
            )
        self._coefficients = c
        self._derivative_coefficients = [c]
        for _ in range(c.size - 1):
            self._derivative_coefficients.append(npoly.polyder(self._derivative_coefficients[-1]))
        self._boundary = self.normalized_derivatives(np.array([0.0, 1.0]))
        self._boundary.flags.writeable = False

    @staticmethod
    def _extreme_values(c: np.ndarray) -> np.ndarray:
        """Values of s at 0, 1 and every real critical point inside (0, 1)."""
        roots = npoly.polyroots(npoly.polyder(c)) if c.size > 2 else np.empty(0)
        real = roots[np.abs(roots.imag) < 1e-9].real
        inside = real[(real > 0.0) & (real < 1.0)]
        return npoly.polyval(np.concatenate(([0.0, 1.0], inside)), c)

    @property
    def order(self) -> int:
        """Degree p of the polynomial (number of nonzero derivatives)."""
        return self._coefficients.size - 1

    @property
    def coefficients(self) -> np.ndarray:
        """Copy of the coefficients in ascending powers of τ."""
        return self._coefficients.copy()

    @property
    def boundary_derivatives(self) -> np.ndarray:
        """``s^(k)(0)`` and ``s^(k)(1)`` for k = 0..p, read-only, shape (p + 1, 2)."""
        return self._boundary

    def normalized_derivatives(self, tau) -> np.ndarray:
        """``s^(k)(τ)`` for k = 0..p, shape (p + 1, len(tau)); τ is not range-checked."""
        tau = np.atleast_1d(np.asarray(tau, dtype=np.float64))
        return np.stack([npoly.polyval(tau, d) for d in self._derivative_coefficients])

    def derivatives(self, t, T: float) -> np.ndarray:
        """Derivatives ``f^(k)(t) = s^(k)(t/T) / T^k`` of eq. (12) for k = 0..p.

        Args:
            t: times inside the phase, in s, each in [0, T] (scalar or 1-D).
            T: phase duration, in s, > 0.

        Returns:
            Array of shape (p + 1, len(t)).
        """
        T = positive_scalar("T", T)
        t = np.atleast_1d(as_float_array("t", t))
        if t.ndim != 1:
            raise InvalidArgumentError(f"t: expected a scalar or 1-D array, got shape {t.shape}")
        if np.any(t < -_TOLERANCE * T) or np.any(t > T * (1.0 + _TOLERANCE)):
            raise OutOfRangeError(f"t: every time must lie in [0, T] = [0, {T:g}] s")
        tau = np.clip(t / T, 0.0, 1.0)
        scale = T ** -np.arange(self.order + 1, dtype=np.float64)
        return self.normalized_derivatives(tau) * scale[:, None]

    def __call__(self, tau) -> np.ndarray:
        """Evaluate ``s(τ)``."""
        return npoly.polyval(np.asarray(tau, dtype=np.float64), self._coefficients)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, PolynomialInterpolation):
            return NotImplemented
        return np.array_equal(self._coefficients, other._coefficients)

    def __hash__(self) -> int:
        return hash(tuple(self._coefficients.tolist()))

    def __repr__(self) -> str:
        return f"PolynomialInterpolation({self._coefficients.tolist()})"


class Smoothstep(PolynomialInterpolation):
    """Smoothstep polynomial of order 1, 3, 5 or 7 (NOTES.md: s1, s3, s5, s7).

    Orders above 1 have vanishing derivatives up to order (p - 1) / 2 at both ends, so the VRP
    starts and stops smoothly.

    Args:
        order: polynomial degree, one of 1, 3, 5, 7.
    """

    def __init__(self, order: int) -> None:
        if (
            not isinstance(order, int | np.integer)
            or isinstance(order, bool)
            or (int(order) not in _SMOOTHSTEP_COEFFICIENTS)
        ):
            raise InvalidArgumentError(
                f"order: must be one of {sorted(_SMOOTHSTEP_COEFFICIENTS)}, got {order!r}"
            )
        super().__init__(_SMOOTHSTEP_COEFFICIENTS[int(order)])

    def __repr__(self) -> str:
        return f"Smoothstep({self.order})"


@functools.lru_cache(maxsize=8)
def _cached_smoothstep(order: int) -> Smoothstep:
    return Smoothstep(order)


def as_interpolation(interp) -> PolynomialInterpolation:
    """Accept an interpolation object or a smoothstep order (int) and return the object."""
    if isinstance(interp, PolynomialInterpolation):
        return interp
    if isinstance(interp, int | np.integer) and not isinstance(interp, bool):
        return _cached_smoothstep(int(interp))
    raise InvalidArgumentError(
        f"interp: expected Smoothstep, PolynomialInterpolation or an order in (1, 3, 5, 7), "
        f"got {type(interp).__name__}"
    )
