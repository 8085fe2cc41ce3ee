"""DCM and CoM waypoint matrices in the paper's matrix form, eqs. (20)-(28).

Waypoint i is the start of phase i; there are ``n = n_φ + 1`` waypoints for ``n_φ`` phases.
With the selection matrices ``S_0 = [I 0]`` and ``S_T = [0 I]`` (n_φ × n):

- (24) ``Ξ = ΞC [V; ξ_fᵀ]`` with ``ΞC_V = M⁻¹ S_0ᵀ (A_ξ S_0 + B_ξ S_T)``, ``Ξc_ξ = M⁻¹ s_f``
  and the upper-triangular ``M = I - S_0ᵀ Γ_ξ S_T``;
- (28) ``X = XC [V; ξ_fᵀ; x_sᵀ]`` with ``XC_V = L⁻¹ S_Tᵀ (A_x S_0 + B_x S_T + Γ_x S_T ΞC_V)``,
  ``Xc_ξ = L⁻¹ S_Tᵀ Γ_x S_T Ξc_ξ``, ``Xc_x = L⁻¹ s_s`` and the lower-triangular
  ``L = I - S_Tᵀ Δ_x S_0``.

Both triangular systems have a unit diagonal and a single off-diagonal band (M: the
superdiagonal ``-γ_ξ``, L: the subdiagonal ``-δ_x``), so they are solved by back and forward
substitution in O(n²) without a LAPACK call (which costs more than the solve at these sizes).
"""

from __future__ import annotations

import numpy as np

from dcm_gym._validation import as_float_array, positive_scalar
from dcm_gym.dcm.interpolation import PolynomialInterpolation, as_interpolation
from dcm_gym.dcm.phase import regularized_gammas
from dcm_gym.errors import OutOfRangeError, ShapeError

__all__ = [
    "waypoint_matrices",
    "waypoint_matrices_batch",
    "boundary_coefficients",
    "validate_durations",
]


def validate_durations(durations) -> np.ndarray:
    """Check a 1-D array of at least one finite, positive phase duration (in s)."""
    durations = as_float_array("durations", durations, (None,))
    if durations.size == 0:
        raise ShapeError("durations: need at least one phase duration")
    if np.any(durations <= 0.0):
        raise OutOfRangeError("durations: every phase duration must be > 0 s")
    return durations


def boundary_coefficients(
    durations: np.ndarray, b: float, interp: PolynomialInterpolation
) -> tuple[np.ndarray, np.ndarray]:
    """Per-phase coefficients used by the waypoint matrices (no validation).

    Args:
        durations: phase durations, in s, any shape ``S``.
        b: time constant, in s.
        interp: interpolation object.

    Returns:
        ``(dcm_start (3, *S), com_end (4, *S))``: (α, β, γ)_ξ at t = 0 (20) and
        (α, β, γ, δ)_x at t = T (25) for each phase. They are the formulas of
        :mod:`dcm_gym.dcm.phase` at u = 0 and u = 1, which share ``P(j+1, λ)``.
    """
    lam = np.asarray(durations, dtype=np.float64) / b
    order = interp.order
    expand = (slice(None),) + (None,) * lam.ndim
    d = interp.boundary_derivatives  # s^(j)(0), s^(j)(1), (p + 1, 2)
    gammas = regularized_gammas(lam, order)  # P(j+1, λ), (p + 1, *S)
    powers = (1.0 / lam)[None] ** np.arange(order + 1)[expand]
    signs = ((-1.0) ** np.arange(order + 1))[expand]
    decay = np.exp(-lam)
    sum_start = (powers * d[:, 0][expand] * gammas).sum(axis=0)
    beta_xi = sum_start
    alpha_xi = -np.expm1(-lam) - beta_xi
    gamma_x = 0.5 * -np.expm1(-2.0 * lam)
    beta_x = 0.5 * ((signs * powers * d[:, 1][expand] * gammas).sum(axis=0) - decay * sum_start)
    alpha_x = 1.0 - beta_x - gamma_x - decay
    return np.stack([alpha_xi, beta_xi, decay]), np.stack([alpha_x, beta_x, gamma_x, decay])


def waypoint_matrices(durations, b: float, interp) -> tuple[np.ndarray, np.ndarray]:
    """DCM and CoM waypoint matrices ΞC of eq. (24) and XC of eq. (28).

    Args:
        durations: phase durations T_1..T_{n-1}, in s, each > 0.
        b: DCM time constant, in s, > 0.
        interp: VRP interpolation (:class:`Smoothstep`, :class:`PolynomialInterpolation`
            or a smoothstep order).

    Returns:
        ``(XiC, XC)``: XiC of shape (n, n+1) with ``Ξ = XiC @ [V; ξ_f]`` and XC of shape
        (n, n+2) with ``X = XC @ [V; ξ_f; x_s]``, n = len(durations) + 1. Every row of both
        holds convex coefficients.
    """
    durations = validate_durations(durations)
    b = positive_scalar("b", b)
    interp = as_interpolation(interp)
    (alpha_xi, beta_xi, gamma_xi), (alpha_x, beta_x, gamma_x, delta_x) = boundary_coefficients(
        durations, b, interp
    )
    n_phases = durations.size
    n = n_phases + 1
    eye = np.eye(n)
    s0, st = eye[:n_phases], eye[1:]  # S_0 and S_T, (n_φ, n)
    s_f = eye[:, -1]
    s_s = eye[:, 0]

    # (23): (I - S_0ᵀ Γ_ξ S_T) Ξ = S_0ᵀ (A_ξ S_0 + B_ξ S_T) V + s_f ξ_fᵀ
    rhs_v = s0.T @ (alpha_xi[:, None] * s0 + beta_xi[:, None] * st)
    xic = _solve_upper_bidiagonal(gamma_xi, np.column_stack([rhs_v, s_f]))

    xi_end = st @ xic  # Ξ_T in terms of [V; ξ_f], (n_φ, n + 1)
    rhs = np.zeros((n, n + 2))
    rhs[:, :n] = st.T @ (alpha_x[:, None] * s0 + beta_x[:, None] * st)
    rhs[:, : n + 1] += st.T @ (gamma_x[:, None] * xi_end)
    rhs[:, n + 1] = s_s
    xc = _solve_lower_bidiagonal(delta_x, rhs)  # (I - S_Tᵀ Δ_x S_0) X = ...
    return xic, xc


def waypoint_matrices_batch(durations, b: float, interp) -> tuple[np.ndarray, np.ndarray]:
    """ΞC (24) and XC (28) for many duration vectors at once.

    The same triangular systems as :func:`waypoint_matrices`, with the selection-matrix
    products written as their (bidiagonal) entries and the substitutions vectorized over the
    batch.

    Args:
        durations: (k, n - 1) phase durations, in s, each > 0.
        b: DCM time constant, in s, > 0.
        interp: VRP interpolation.

    Returns:
        ``(XiC (k, n, n+1), XC (k, n, n+2))``.
    """
    durations = as_float_array("durations", durations, (None, None))
    if durations.shape[1] == 0:
        raise ShapeError("durations: need at least one phase duration per row")
    if np.any(durations <= 0.0):
        raise OutOfRangeError("durations: every phase duration must be > 0 s")
    b = positive_scalar("b", b)
    interp = as_interpolation(interp)
    (alpha_xi, beta_xi, gamma_xi), (alpha_x, beta_x, gamma_x, delta_x) = boundary_coefficients(
        durations, b, interp
    )
    k, n_phases = durations.shape
    n = n_phases + 1
    xic = np.zeros((k, n, n + 1))
    xic[:, n - 1, n] = 1.0  # ξ_n = ξ_f
    for i in range(n_phases - 1, -1, -1):  # back substitution of (23)
        xic[:, i] = gamma_xi[:, i, None] * xic[:, i + 1]
        xic[:, i, i] += alpha_xi[:, i]
        xic[:, i, i + 1] += beta_xi[:, i]
    xc = np.zeros((k, n, n + 2))
    xc[:, 0, n + 1] = 1.0  # x_1 = x_s
    for i in range(n_phases):  # forward substitution of (28)
        xc[:, i + 1] = delta_x[:, i, None] * xc[:, i]
        xc[:, i + 1, : n + 1] += gamma_x[:, i, None] * xic[:, i + 1]
        xc[:, i + 1, i] += alpha_x[:, i]
        xc[:, i + 1, i + 1] += beta_x[:, i]
    return xic, xc


def _solve_upper_bidiagonal(superdiag: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Solve ``(I - diag(superdiag, +1)) Y = rhs`` by back substitution."""
    y = rhs.copy()
    for i in range(y.shape[0] - 2, -1, -1):
        y[i] += superdiag[i] * y[i + 1]
    return y


def _solve_lower_bidiagonal(subdiag: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Solve ``(I - diag(subdiag, -1)) Y = rhs`` by forward substitution."""
    y = rhs.copy()
    for i in range(1, y.shape[0]):
        y[i] += subdiag[i - 1] * y[i - 1]
    return y
