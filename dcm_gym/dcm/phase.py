"""Closed-form DCM and CoM coefficients of one transition phase, eqs. (14)-(18).

Inside a phase of duration T the VRP moves as ``v(t) = (1 - f) v0 + f vT`` (12) and

- DCM (14): ``ξ(t) = α_ξ v0 + β_ξ vT + γ_ξ ξ_T``,
- CoM (17): ``x(t) = α_x v0 + β_x vT + γ_x ξ_T + δ_x x0``.

Numerics. The textbook forms use σ = Σ b^k f^(k) and ρ = Σ b^{2k} f^(2k) (15), (18), whose terms
grow like (b/T)^p and cancel for short phases (about 8 digits lost for p = 7, T = 0.1 s,
b = 0.3 s), and ``e^{t/b}`` overflows for long phases. This module evaluates the convolution
integrals of NOTES.md exactly instead. With ``u = t/T``, ``λ = T/b``, ``r = b/T`` and the
regularized lower incomplete gamma function ``P(j+1, z) = (1/j!) ∫_0^z y^j e^{-y} dy``, a finite
Taylor expansion of the polynomial s gives

- ``β_ξ(u) = Σ_j r^j s^(j)(u) P(j+1, λ(1-u))``,
- ``β_x(u) = ½ [Σ_j (-r)^j s^(j)(u) P(j+1, λu) + Σ_j r^j s^(j)(u) P(j+1, λ(1-u))
  - e^{-λu} Σ_j r^j s^(j)(0) P(j+1, λ)]``,

with ``γ_ξ = e^{-λ(1-u)}``, ``δ_x = e^{-λu}``, ``γ_x = ½ e^{-λ(1-u)} (1 - e^{-2λu})``, and the α's
from the unit sums. Every term is a product of a bounded factor and ``r^j P(j+1, ·)``, which stays
O(1) for any λ, so there is no cancellation of large numbers and no overflow. For λ → ∞ the
P's tend to 1 and the sums reduce to σ and ρ of (15), (18).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import gammainc

from dcm_gym._validation import as_float_array, positive_scalar
from dcm_gym.dcm.interpolation import PolynomialInterpolation, as_interpolation
from dcm_gym.errors import InvalidArgumentError, OutOfRangeError

__all__ = ["PhaseCoefficients", "phase_coefficients", "coefficient_arrays", "regularized_gammas"]


@dataclass(frozen=True)
class PhaseCoefficients:
    """Convex coefficients of one phase at the requested times.

    Attributes:
        dcm: rows (α_ξ, β_ξ, γ_ξ) of eq. (14), shape (3, k) (or (3,) for a scalar time).
        com: rows (α_x, β_x, γ_x, δ_x) of eq. (17), shape (4, k) (or (4,) for a scalar time).
    """

    dcm: np.ndarray
    com: np.ndarray


def regularized_gammas(z: np.ndarray, order: int) -> np.ndarray:
    """``P(j+1, z)`` for j = 0..order, shape (order + 1, *z.shape).

    One ``gammainc`` call gives ``P(order+1, z)``; the others follow from the recurrence
    ``P(j+1, z) = P(j+2, z) + e^{-z} z^{j+1} / (j+1)!``, which only adds positive terms and so
    keeps full relative accuracy, also for tiny z where P is tiny.
    """
    z = np.asarray(z, dtype=np.float64)
    out = np.empty((order + 1, *z.shape))
    out[order] = gammainc(order + 1.0, z)
    terms = np.empty_like(out)  # terms[j] = e^{-z} z^{j+1} / (j+1)!
    terms[0] = z * np.exp(-z)
    for j in range(1, order + 1):
        terms[j] = terms[j - 1] * z / (j + 1)
    for j in range(order - 1, -1, -1):
        out[j] = out[j + 1] + terms[j]
    return out


def _incomplete_sums(derivs: np.ndarray, signed_r: np.ndarray, gammas: np.ndarray) -> np.ndarray:
    """``Σ_j signed_r^j derivs[j] P(j+1, z)`` with ``gammas[j] = P(j+1, z)``."""
    total = derivs[0] * gammas[0]
    power = np.ones_like(signed_r)
    for j in range(1, derivs.shape[0]):
        power = power * signed_r
        total = total + power * derivs[j] * gammas[j]
    return total


def coefficient_arrays(
    u: np.ndarray, lam: np.ndarray, interp: PolynomialInterpolation
) -> tuple[np.ndarray, np.ndarray]:
    """Coefficients (14), (17) at normalized times ``u = t/T`` for phases with ``λ = T/b``.

    No validation (internal hot path): ``u`` in [0, 1] and ``λ > 0``, both 1-D and broadcastable.

    Returns:
        ``(dcm (3, k), com (4, k))``.
    """
    u = np.asarray(u, dtype=np.float64)
    lam = np.asarray(lam, dtype=np.float64)
    u, lam = np.broadcast_arrays(u, lam)
    r = 1.0 / lam
    h = 1.0 - u
    d_u = interp.normalized_derivatives(u)
    d_0 = interp.normalized_derivatives(np.zeros(1))

    p = interp.order
    gamma_dcm = np.exp(-lam * h)
    beta_dcm = _incomplete_sums(d_u, r, regularized_gammas(lam * h, p))
    alpha_dcm = -np.expm1(-lam * h) - beta_dcm

    delta_com = np.exp(-lam * u)
    gamma_com = 0.5 * gamma_dcm * -np.expm1(-2.0 * lam * u)
    beta_com = 0.5 * (
        _incomplete_sums(d_u, -r, regularized_gammas(lam * u, p))
        + beta_dcm
        - delta_com * _incomplete_sums(d_0, r, regularized_gammas(lam, p))
    )
    alpha_com = 1.0 - beta_com - gamma_com - delta_com
    dcm = np.stack([alpha_dcm, beta_dcm, gamma_dcm])
    com = np.stack([alpha_com, beta_com, gamma_com, delta_com])
    return dcm, com


def phase_coefficients(t, T: float, b: float, interp) -> PhaseCoefficients:
    """DCM coefficients of eq. (14) and CoM coefficients of eq. (17) of one phase.

    Args:
        t: times since the phase start, in s, in [0, T] (scalar or 1-D array).
        T: phase duration, in s, > 0.
        b: DCM time constant, in s, > 0 (see :func:`time_constant`).
        interp: VRP interpolation, a :class:`Smoothstep`, :class:`PolynomialInterpolation`
            or a smoothstep order.

    Returns:
        :class:`PhaseCoefficients`; each coefficient set is nonnegative and sums to 1.
    """
    T = positive_scalar("T", T)
    b = positive_scalar("b", b)
    interp = as_interpolation(interp)
    t_array = as_float_array("t", t)
    if t_array.ndim > 1:
        raise InvalidArgumentError(f"t: expected a scalar or 1-D array, got shape {t_array.shape}")
    if np.any(t_array < 0.0) or np.any(t_array > T * (1.0 + 1e-12)):
        raise OutOfRangeError(f"t: every time must lie in [0, T] = [0, {T:g}] s")
    u = np.clip(np.atleast_1d(t_array) / T, 0.0, 1.0)
    dcm, com = coefficient_arrays(u, np.full_like(u, T / b), interp)
    if t_array.ndim == 0:
        dcm, com = dcm[:, 0], com[:, 0]
    return PhaseCoefficients(dcm=dcm, com=com)
