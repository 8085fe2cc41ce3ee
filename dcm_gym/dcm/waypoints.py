"""DCM and CoM waypoint matrices in the paper's matrix form, eqs. (20)-(28).

Waypoint i is the start of phase i; there are ``n = n_φ + 1`` waypoints for ``n_φ`` phases.
With the selection matrices ``S_0 = [I 0]`` and ``S_T = [0 I]`` (n_φ × n):

- (24) ``Ξ = ΞC [V; ξ_fᵀ]`` with ``ΞC_V = M⁻¹ S_0ᵀ (A_ξ S_0 + B_ξ S_T)``, ``Ξc_ξ = M⁻¹ s_f``
  and the upper-triangular ``M = I - S_0ᵀ Γ_ξ S_T``;
- (28) ``X = XC [V; ξ_fᵀ; x_sᵀ]`` with ``XC_V = L⁻¹ S_Tᵀ (A_x S_0 + B_x S_T + Γ_x S_T ΞC_V)``,
  ``Xc_ξ = L⁻¹ S_Tᵀ Γ_x S_T Ξc_ξ``, ``Xc_x = L⁻¹ s_s`` and the lower-triangular
  ``L = I - S_Tᵀ Δ_x S_0``.

Both triangular systems are solved by substitution (``scipy.linalg.solve_triangular``).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_triangular

from dcm_gym._validation import as_float_array, positive_scalar
from dcm_gym.dcm.interpolation import PolynomialInterpolation, as_interpolation
from dcm_gym.dcm.phase import coefficient_arrays
from dcm_gym.errors import OutOfRangeError, ShapeError

__all__ = ["waypoint_matrices", "boundary_coefficients", "validate_durations"]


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

    Returns:
        ``(dcm_start (3, n_φ), com_end (4, n_φ))``: (α, β, γ)_ξ at t = 0 (20) and
        (α, β, γ, δ)_x at t = T (25) for each phase.
    """
    lam = np.asarray(durations, dtype=np.float64) / b
    dcm_start, _ = coefficient_arrays(np.zeros_like(lam), lam, interp)
    _, com_end = coefficient_arrays(np.ones_like(lam), lam, interp)
    return dcm_start, com_end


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

    m_xi = eye - s0.T @ (gamma_xi[:, None] * st)  # (23), upper triangular
    rhs_v = s0.T @ (alpha_xi[:, None] * s0 + beta_xi[:, None] * st)
    xic = solve_triangular(m_xi, np.column_stack([rhs_v, s_f]), lower=False)

    l_x = eye - st.T @ (delta_x[:, None] * s0)  # lower triangular
    xi_end = st @ xic  # Ξ_T in terms of [V; ξ_f], (n_φ, n + 1)
    rhs = np.zeros((n, n + 2))
    rhs[:, :n] = st.T @ (alpha_x[:, None] * s0 + beta_x[:, None] * st)
    rhs[:, : n + 1] += st.T @ (gamma_x[:, None] * xi_end)
    rhs[:, n + 1] = s_s
    xc = solve_triangular(l_x, rhs, lower=True)
    return xic, xc
