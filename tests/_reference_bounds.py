"""Bounds of the CoM waypoint coefficients XC (28) found by search, for the reference hulls.

Independent of ``dcm_gym.hulls.com_coefficient_bounds`` (its factorization of XC's entries,
its per-factor extremal problems and its margin are not used) and of ``dcm_gym.dcm`` (no
closed forms):

- the per-phase coefficients are the convolution integrals of ``tests/_reference.py``
  (``xi(0) = a v_i + b v_{i+1} + g xi(T)`` and ``x(T) = A v_i + B v_{i+1} + G xi(T) + D x(0)``),
  evaluated by Gauss-Legendre quadrature in double precision instead of mpmath;
- XC(tau) is the backward DCM / forward CoM recursion of ``reference_xc``, vectorized over
  many duration vectors at once;
- the extremes of every entry over the box ``[t_min, t_max]^(n-1)`` are searched for: every
  box corner (up to 2^11) and 2,000 log-uniform samples, then from the best sample of each
  entry and sense, coordinate sweeps (a 65-point grid in log T over the whole interval, then
  12 zooms of 9 points, each 4x finer) until a sweep gains nothing.

The search returns values of XC at real duration vectors, so its bounds lie inside the true
ranges (up to rounding); ``tests/test_reference_bounds.py`` checks them against the mpmath
coefficients and against the library's bounds.
"""

from __future__ import annotations

import functools
import itertools

import numpy as np

_ORDER = 64
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(_ORDER)
_U = 0.5 * (_NODES + 1.0)  # nodes on [0, 1]
_W = 0.5 * _WEIGHTS
_GRID = 65
_ZOOM = 9
_ZOOMS = 12
_ZOOM_FACTOR = 4.0
_SAMPLES = 2000
_MAX_SWEEPS = 8


def phase_coefficients(T, b: float, coefficients) -> np.ndarray:
    """``(a, b, g, A, B, G, D)`` of one phase of duration T (any shape) as a (7, *shape) array.

    DCM at t = 0: ``g = e^{-T/b}``, ``b = (1/b) int_0^T e^{-s/b} f(s/T) ds``, ``a = 1 - g - b``.
    CoM at t = T: ``B = (1/2b) int_0^T f(q/T) k(q) dq``, ``A = (1/2b) int_0^T (1 - f) k dq`` with
    ``k(q) = e^{-(T-q)/b} - e^{-(T+q)/b}``, ``G = (1 - e^{-2T/b}) / 2``, ``D = e^{-T/b}``.
    """
    T = np.asarray(T, dtype=float)
    lam = (T / b)[..., None]  # integrals over u = s / T in [0, 1]
    f = np.polynomial.polynomial.polyval(_U, np.asarray(coefficients, dtype=float))
    falling = np.exp(-lam * _U)  # e^{-s/b}
    decay = np.exp(-T / b)
    beta_xi = (lam * falling * f) @ _W
    alpha_xi = 1.0 - decay - beta_xi
    kernel = decay[..., None] * (1.0 / falling - falling)  # e^{-(T-q)/b} - e^{-(T+q)/b}
    beta_x = 0.5 * (lam * f * kernel) @ _W
    alpha_x = 0.5 * (lam * (1.0 - f) * kernel) @ _W
    gamma_x = 0.5 * (1.0 - np.exp(-2.0 * T / b))
    return np.stack([alpha_xi, beta_xi, decay, alpha_x, beta_x, gamma_x, decay])


def xc_from_phases(phases: np.ndarray) -> np.ndarray:
    """XC (n, n + 2) of each duration vector from its phase coefficients (m, n - 1, 7)."""
    m, count, _ = phases.shape
    n = count + 1
    eye = np.eye(n + 2)
    xi = [None] * n
    xi[-1] = np.broadcast_to(eye[n], (m, n + 2))
    for k in range(n - 2, -1, -1):
        a, be, g = phases[:, k, 0:1], phases[:, k, 1:2], phases[:, k, 2:3]
        xi[k] = a * eye[k] + be * eye[k + 1] + g * xi[k + 1]
    x = [np.broadcast_to(eye[n + 1], (m, n + 2))]
    for k in range(n - 1):
        A, B, G, D = (phases[:, k, j : j + 1] for j in (3, 4, 5, 6))
        x.append(A * eye[k] + B * eye[k + 1] + G * xi[k + 1] + D * x[k])
    return np.stack(x, axis=1)


def xc(durations, b: float, coefficients) -> np.ndarray:
    """XC (m, n, n + 2) for duration vectors (m, n - 1), in s."""
    durations = np.atleast_2d(np.asarray(durations, dtype=float))
    return xc_from_phases(np.moveaxis(phase_coefficients(durations, b, coefficients), 0, -1))


def _entry_values(phases, axis, axis_phases, row, col) -> np.ndarray:
    """XC[row, col] of each point with phase ``axis`` replaced by each of its candidates.

    The recursions of :func:`xc_from_phases` applied to one column (they are linear, column
    by column). phases: (p, n - 1, 7); axis_phases: (p, c, 7); row, col: (p,). Returns (p, c).
    """
    p, count, _ = phases.shape
    n = count + 1

    def coefficient(k, j):
        return axis_phases[:, :, j] if k == axis else phases[:, k, j][:, None]

    col = col[:, None]
    xi = [None] * n
    xi[-1] = (col == n).astype(float)
    for k in range(n - 2, -1, -1):
        xi[k] = coefficient(k, 0) * (col == k) + coefficient(k, 1) * (col == k + 1)
        xi[k] = xi[k] + coefficient(k, 2) * xi[k + 1]
    x = (col == n + 1).astype(float) * np.ones((1, axis_phases.shape[1]))
    out = np.where(row[:, None] == 0, x, 0.0)
    for k in range(n - 1):
        x = (
            coefficient(k, 3) * (col == k)
            + coefficient(k, 4) * (col == k + 1)
            + coefficient(k, 5) * xi[k + 1]
            + coefficient(k, 6) * x
        )
        out = np.where(row[:, None] == k + 1, x, out)
    return out


def _start_points(count: int, lo: float, hi: float, rng) -> np.ndarray:
    """Log-durations to start from: box corners (at most 2^11) and log-uniform samples."""
    corners = np.array(list(itertools.product((lo, hi), repeat=count)))
    if len(corners) > 2048:
        corners = corners[rng.choice(len(corners), 2048, replace=False)]
    samples = rng.uniform(lo, hi, (_SAMPLES, count))
    return np.vstack([corners, samples])


def searched_bounds(n: int, b: float, coefficients, t_min: float, t_max: float):
    """``(lower, upper)`` (n, n + 2): the least and largest value of each entry of XC found
    over ``[t_min, t_max]^(n - 1)`` (see the module docstring)."""
    return searched_extremes(n, b, coefficients, t_min, t_max)[:2]


@functools.lru_cache(maxsize=32)
def _searched(n: int, b: float, coefficients: tuple, t_min: float, t_max: float):
    found = _search(n, b, coefficients, t_min, t_max)
    for array in found:
        array.setflags(write=False)
    return found


def searched_extremes(n: int, b: float, coefficients, t_min: float, t_max: float):
    """``(lower, upper, at_lower, at_upper)``: the bounds of :func:`searched_bounds` and the
    duration vectors (n, n + 2, n - 1), in s, at which XC takes them (cached, read-only)."""
    key = tuple(float(c) for c in coefficients)
    return _searched(int(n), float(b), key, float(t_min), float(t_max))


def _search(n: int, b: float, coefficients, t_min: float, t_max: float):
    if n == 1:
        one = np.zeros((1, 3))
        one[0, 2] = 1.0
        empty = np.zeros((1, 3, 0))
        return one, one.copy(), empty, empty.copy()
    count = n - 1
    lo, hi = float(np.log(t_min)), float(np.log(t_max))
    starts = _start_points(count, lo, hi, np.random.default_rng(0))
    values = xc(np.exp(starts), b, coefficients).reshape(len(starts), -1)  # (s, entries)
    entries = values.shape[1]
    # one search point per (entry, sense): sense +1 maximizes, -1 minimizes
    sense = np.repeat([1.0, -1.0], entries)
    entry = np.tile(np.arange(entries), 2)
    best = np.concatenate([values.argmax(axis=0), values.argmin(axis=0)])
    points = starts[best].copy()  # (p, count) log-durations
    p = len(points)
    rows = np.arange(p)
    row, col = np.divmod(entry, n + 2)
    score = sense * values[best, entry]
    phases = np.moveaxis(phase_coefficients(np.exp(points), b, coefficients), 0, -1)

    full_grid = np.linspace(lo, hi, _GRID)
    full_phases = np.moveaxis(phase_coefficients(np.exp(full_grid), b, coefficients), 0, -1)
    for _ in range(_MAX_SWEEPS):
        before = score.copy()
        for axis in range(count):
            grid = np.broadcast_to(full_grid, (p, _GRID))
            grid_phases = np.broadcast_to(full_phases, (p, _GRID, 7))
            step = (hi - lo) / (_GRID - 1)
            for zoom in range(_ZOOMS + 1):
                if zoom:
                    grid = np.clip(
                        points[:, axis : axis + 1] + np.linspace(-step, step, _ZOOM), lo, hi
                    )
                    grid_phases = np.moveaxis(
                        phase_coefficients(np.exp(grid), b, coefficients), 0, -1
                    )
                    step /= _ZOOM_FACTOR
                values = _entry_values(phases, axis, grid_phases, row, col)
                signed = sense[:, None] * values
                pick = signed.argmax(axis=1)
                gain = signed[rows, pick]
                better = gain > score
                points[better, axis] = grid[better, pick[better]]
                phases[better, axis] = grid_phases[better, pick[better]]
                score = np.where(better, gain, score)
        if np.all(score <= before + 1e-16):
            break
    upper = score[:entries].reshape(n, n + 2)
    lower = -score[entries:].reshape(n, n + 2)
    at = np.exp(points)
    return (
        lower,
        upper,
        at[entries:].reshape(n, n + 2, count),
        at[:entries].reshape(n, n + 2, count),
    )
