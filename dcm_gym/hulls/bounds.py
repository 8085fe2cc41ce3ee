"""Sound and tight bounds of the CoM waypoint coefficients XC of eq. (28), Section IV.

For phase durations ``τ = (T_1 .. T_{n-1}) ∈ [t_min, t_max]^(n-1)`` every entry of ``XC(τ)`` (30)
stays within bounds that depend only on n, b, the interpolation and the interval. They define
the bounded hulls H_{x_i} of the CoM waypoints (Algorithm 1 on row i).

Structure (NOTES.md, Section IV; k, j are 1-based waypoint indices, phase i joins waypoints i
and i + 1). Per-phase coefficients, each a function of one duration, all nonnegative: DCM at
t = 0 (20) ``α_i, β_i, γ_i`` and CoM at t = T (25) ``A_i, B_i, G_i, D_i``; write ``H_i = D_i γ_i``.
The recursions

    ξ_n = ξ_f,     ξ_k = α_k v_k + β_k v_{k+1} + γ_k ξ_{k+1},
    x_1 = x_s,     x_{k+1} = A_k v_k + B_k v_{k+1} + G_k ξ_{k+1} + D_k x_k

give ``x_k = c_k + w_k ξ_k`` with ``w_1 = 0``, ``w_{k+1} = G_k + H_k w_k`` and
``c_{k+1} = D_k c_k + (A_k + D_k w_k α_k) e_k + (B_k + D_k w_k β_k) e_{k+1}``, ``c_1 = e_{x_s}``.
``c_k`` and ``w_k`` depend only on the past durations T_1..T_{k-1}, the weights of ``ξ_k`` only on
the future ones T_k..T_{n-1}. Row k of XC is therefore, entry by entry:

- x_s: ``Π_{i<k} D_i``;
- v_j, j < k: ``(Π_{i=j+1}^{k-1} D_i) c_{j+1,j}``, where ``c_{2,1} = A_1`` and
  ``c_{j+1,j} = A_j + D_j (B_{j-1} + D_{j-1} β_{j-1} w_{j-1})
  + D_j α_j (G_{j-1} + H_{j-1} w_{j-1})`` depends on (T_{j-1}, T_j) and on ``w_{j-1}``
  (durations before T_{j-1});
- v_k: ``B_{k-1} + D_{k-1} β_{k-1} w_{k-1} + α_k (G_{k-1} + H_{k-1} w_{k-1})`` (no α_k term for
  k = n): a function of T_{k-1}, of α_k (T_k) and of ``w_{k-1}``;
- v_j, k < j < n: ``w_k (Π_{i=k}^{j-2} γ_i)(γ_{j-1} α_j + β_{j-1})``;
  v_n: ``w_k (Π_{i=k}^{n-2} γ_i) β_{n-1}``;
- ξ_f: ``w_k Π_{i=k}^{n-1} γ_i`` (``w_n`` for k = n).

Soundness and tightness. (a) Every factor is nonnegative. (b) Factors that multiply depend on
disjoint sets of durations, so they vary independently over the box and the range of the
product is exactly ``[Π min, Π max]``. (c) Where a shared scalar enters (``w_{j-1}``, α_k), the
entry is affine in it with a nonnegative coefficient (sums of products of nonnegative per-phase
terms), and the scalar depends on durations disjoint from the rest of the entry, so the entry's
minimum (maximum) has the scalar at its own minimum (maximum). The range of ``w_k`` follows in
the same way from ``w_{k+1} = G_k + H_k w_k``. (d) What remains are extremal problems in one
duration (x_s, the products, the diagonal, ``w``, ``γ α + β``) or in two adjacent durations
(``c_{j+1,j}``, j >= 2). Each is solved by dense evaluation on a grid uniform in log T (4097
points in 1-D, 513 x 513 in 2-D) and local refinement of its 4 best grid extrema (9 rounds of
local grids, each 8x finer, down to ~1e-11 in log T). The per-phase functions are analytic in T
(exponentials times powers of b/T) with few critical points, so the grid isolates every extremum
and the refinement reaches it up to rounding; a margin of 1e-10 is then added (lower bounds
minus, upper bounds plus, clipped to [0, 1]). So the bounds are sound (up to that margin) and
tight: each is the exact extreme of its entry over the box, attained by some duration vector.
They are not jointly attained across the entries of a row; that over-approximation is the
paper's by design (Algorithm 1 cuts the box of per-entry ranges with Σ = 1). The first row is
exact: ``x_1 = x_s``. The tests check soundness on >= 1e4 sampled duration vectors (log-uniform
and box corners) and tightness against dense sampling.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from dcm_gym._validation import positive_scalar
from dcm_gym.dcm import as_interpolation, boundary_coefficients
from dcm_gym.errors import InvalidArgumentError, OutOfRangeError

__all__ = ["com_coefficient_bounds", "BOUND_MARGIN"]

#: Safety margin added to every computed extreme (absolute; coefficients are in [0, 1]).
#: The extremes are found on double-precision evaluations of the per-phase closed forms, and
#: every consumer evaluates XC(tau) in double precision too: both are off the exact coefficients
#: by a few ulps that grow with the number of factors in a row (measured up to 5e-16 for n = 9;
#: exact mpmath coefficients at the box corners fall outside the unmargined bounds by ~1e-16).
#: Without it, the bounds are sound only up to rounding, and a CoM waypoint of a real duration
#: vector can lie (just) outside its hull. 1e-10 covers that for any n with room to spare and
#: moves a hull point by 1e-10 of |P|, sub-nanometre. tests/test_hulls_bound_margin.py checks
#: soundness with no tolerance (double XC(tau) on 2e4 samples, mpmath XC at the corners); it
#: fails with BOUND_MARGIN = 0.
BOUND_MARGIN = 1e-10
_GRID_1D = 4097
_GRID_2D = 513
_REFINE = 4  # grid extrema refined per problem
_ZOOM_HALF_WIDTH = 8
_ZOOM_ROUNDS = 9


class _Phase:
    """Per-phase coefficients of one duration T: DCM at t = 0 (20) and CoM at t = T (25).

    Evaluated at log-durations ``s = log T`` (clipped to the box); grid values are cached.
    """

    def __init__(self, b: float, interp, t_min: float, t_max: float) -> None:
        self.b, self.interp = b, interp
        self.log_lo, self.log_hi = float(np.log(t_min)), float(np.log(t_max))
        self._grids: dict[int, tuple[np.ndarray, dict[str, np.ndarray]]] = {}

    def __call__(self, log_t) -> dict[str, np.ndarray]:
        s = np.clip(np.atleast_1d(np.asarray(log_t, dtype=np.float64)), self.log_lo, self.log_hi)
        (a, bt, g), (A, B, G, D) = boundary_coefficients(np.exp(s), self.b, self.interp)
        return {"a": a, "b": bt, "g": g, "A": A, "B": B, "G": G, "D": D, "H": D * g}

    def grid(self, size: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        if size not in self._grids:
            points = np.linspace(self.log_lo, self.log_hi, size)
            self._grids[size] = (points, self(points))
        return self._grids[size]


def _top_peaks(values: np.ndarray, count: int) -> np.ndarray:
    """Indices (k, ndim) of up to ``count`` largest grid-local maxima (borders included)."""
    padded = np.pad(values, 1, constant_values=-np.inf)
    centre = tuple(slice(1, -1) for _ in range(values.ndim))
    is_peak = np.ones(values.shape, dtype=bool)
    for offset in np.ndindex(*(3,) * values.ndim):
        if all(o == 1 for o in offset):
            continue
        window = tuple(slice(o, o + n) for o, n in zip(offset, values.shape, strict=True))
        is_peak &= padded[centre] >= padded[window]
    peaks = np.argwhere(is_peak)
    order = np.argsort(values[tuple(peaks.T)])[::-1][:count]
    return peaks[order]


def _zoom(func, centres: np.ndarray, step: float, lo: float, hi: float) -> float:
    """Maximize ``func(points (k, d))`` near each of ``centres`` (c, d) by successive grids.

    Each round evaluates, for every centre at once, a (2m+1)^d grid of spacing ``step`` around
    the best point so far (clipped to [lo, hi]) and shrinks the spacing by m; 9 rounds go from
    the coarse grid's cell down to ~1e-8 of it. Returns the best value over all centres.
    """
    m = _ZOOM_HALF_WIDTH
    dim = centres.shape[1]
    offsets = np.arange(-m, m + 1, dtype=np.float64)
    mesh = np.stack(np.meshgrid(*([offsets] * dim), indexing="ij"), axis=-1).reshape(-1, dim)
    best_points = centres.astype(np.float64)
    best = np.full(len(centres), -np.inf)
    for _ in range(_ZOOM_ROUNDS):
        points = np.clip(best_points[:, None, :] + step * mesh[None], lo, hi)  # (c, g, d)
        values = func(points.reshape(-1, dim)).reshape(len(centres), -1)
        i = np.argmax(values, axis=1)
        top = values[np.arange(len(centres)), i]
        better = top > best
        best = np.where(better, top, best)
        best_points[better] = points[better, i[better]]
        step /= m
    return float(best.max())


def _extreme_1d(func, phase: _Phase, sense: float) -> float:
    """Exact max (sense = +1) or min (sense = -1) over T of ``func(per-phase values)``."""
    grid, values_on_grid = phase.grid(_GRID_1D)
    values = sense * func(values_on_grid)
    best = float(values.max())
    if grid.size < 2 or grid[-1] <= grid[0]:
        return sense * best
    centres = grid[_top_peaks(values, _REFINE)]  # (c, 1)
    refined = _zoom(
        lambda x: sense * func(phase(x[:, 0])), centres, grid[1] - grid[0], grid[0], grid[-1]
    )
    return sense * max(best, refined)


def _extreme_2d(func, phase: _Phase, sense: float) -> float:
    """Exact max/min over (T', T) of ``func(values at T', values at T)`` (broadcasting)."""
    grid, on_grid = phase.grid(_GRID_2D)
    first = {key: value[:, None] for key, value in on_grid.items()}
    second = {key: value[None, :] for key, value in on_grid.items()}
    values = sense * func(first, second)
    best = float(values.max())
    if grid.size < 2 or grid[-1] <= grid[0]:
        return sense * best
    centres = grid[_top_peaks(values, _REFINE)]  # (c, 2)
    refined = _zoom(
        lambda x: sense * func(phase(x[:, 0]), phase(x[:, 1])),
        centres,
        grid[1] - grid[0],
        grid[0],
        grid[-1],
    )
    return sense * max(best, refined)


def _cross_term(w_prev: float):
    """``c_{j+1,j}`` as a function of phase j-1's and phase j's values, for fixed ``w_{j-1}``."""

    def func(prev: dict, cur: dict) -> np.ndarray:
        p = prev["B"] + prev["D"] * prev["b"] * w_prev
        q = prev["G"] + prev["H"] * w_prev
        return cur["A"] + cur["D"] * (p + cur["a"] * q)

    return func


@lru_cache(maxsize=64)
def _bounds_cached(n: int, b: float, interp, t_min: float, t_max: float):
    lower = np.zeros((n, n + 2))
    upper = np.zeros((n, n + 2))
    lower[0, n + 1] = upper[0, n + 1] = 1.0  # x_1 = x_s
    if n == 1:
        lower.setflags(write=False)
        upper.setflags(write=False)
        return lower, upper
    phase = _Phase(b, interp, t_min, t_max)
    low, high = -1.0, 1.0

    def ext(func, sense):
        return _extreme_1d(func, phase, sense)

    a_lo, a_hi = ext(lambda p: p["a"], low), ext(lambda p: p["a"], high)
    b_lo, b_hi = ext(lambda p: p["b"], low), ext(lambda p: p["b"], high)
    g_lo, g_hi = ext(lambda p: p["g"], low), ext(lambda p: p["g"], high)
    d_lo, d_hi = ext(lambda p: p["D"], low), ext(lambda p: p["D"], high)
    # γ_{j-1} α_j + β_{j-1}: increasing in α_j (γ >= 0), so extremes at α's extremes.
    gab_lo = ext(lambda p: p["g"] * a_lo + p["b"], low)
    gab_hi = ext(lambda p: p["g"] * a_hi + p["b"], high)
    # w_k (array index k - 1): w_1 = 0, w_{k+1} = G_k + H_k w_k, increasing in w_k.
    w_lo, w_hi = np.zeros(n), np.zeros(n)
    for k in range(1, n):
        w_lo[k] = ext(lambda p, w=w_lo[k - 1]: p["G"] + p["H"] * w, low)
        w_hi[k] = ext(lambda p, w=w_hi[k - 1]: p["G"] + p["H"] * w, high)
    # c_{j+1,j} (array index j - 1), increasing in w_{j-1}.
    c_lo, c_hi = np.zeros(n - 1), np.zeros(n - 1)
    c_lo[0], c_hi[0] = ext(lambda p: p["A"], low), ext(lambda p: p["A"], high)
    for j in range(2, n):
        c_lo[j - 1] = _extreme_2d(_cross_term(w_lo[j - 2]), phase, low)
        c_hi[j - 1] = _extreme_2d(_cross_term(w_hi[j - 2]), phase, high)

    def diagonal(w: float, alpha: float):
        return lambda p: p["B"] + p["D"] * p["b"] * w + alpha * (p["G"] + p["H"] * w)

    for k in range(2, n + 1):  # 1-based row index
        row = k - 1
        wl, wh = w_lo[k - 1], w_hi[k - 1]
        lower[row, n + 1], upper[row, n + 1] = d_lo ** (k - 1), d_hi ** (k - 1)
        for j in range(1, k):
            lower[row, j - 1] = d_lo ** (k - 1 - j) * c_lo[j - 1]
            upper[row, j - 1] = d_hi ** (k - 1 - j) * c_hi[j - 1]
        alpha_lo, alpha_hi = (a_lo, a_hi) if k < n else (0.0, 0.0)
        lower[row, k - 1] = ext(diagonal(w_lo[k - 2], alpha_lo), low)
        upper[row, k - 1] = ext(diagonal(w_hi[k - 2], alpha_hi), high)
        for j in range(k + 1, n):
            lower[row, j - 1] = wl * g_lo ** (j - 1 - k) * gab_lo
            upper[row, j - 1] = wh * g_hi ** (j - 1 - k) * gab_hi
        if k < n:
            lower[row, n - 1] = wl * g_lo ** (n - 1 - k) * b_lo
            upper[row, n - 1] = wh * g_hi ** (n - 1 - k) * b_hi
        lower[row, n] = wl * g_lo ** (n - k)
        upper[row, n] = wh * g_hi ** (n - k)
    lower[1:] = np.clip(lower[1:] - BOUND_MARGIN, 0.0, 1.0)
    upper[1:] = np.clip(upper[1:] + BOUND_MARGIN, 0.0, 1.0)
    lower.setflags(write=False)
    upper.setflags(write=False)
    return lower, upper


def com_coefficient_bounds(
    n: int, b: float, interp, t_min: float = 0.1, t_max: float = 10.0
) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of every entry of XC (28) over all phase durations in ``[t_min, t_max]^(n-1)``.

    Sound (no duration vector in the box gives an entry outside them, up to a 1e-10 margin) and
    tight (each bound is the exact extreme of its entry); see the module docstring for the
    argument. Results are cached per ``(n, b, interp, t_min, t_max)``.

    Args:
        n: number of waypoints (n - 1 phases), >= 1.
        b: DCM time constant, in s, > 0.
        interp: VRP interpolation (:class:`~dcm_gym.dcm.Smoothstep`,
            :class:`~dcm_gym.dcm.PolynomialInterpolation` or a smoothstep order).
        t_min: shortest phase duration, in s, > 0 (paper: 0.1 s).
        t_max: longest phase duration, in s, >= t_min (paper: 10 s).

    Returns:
        ``(lower, upper)``, each of shape (n, n + 2), columns ordered as ``[V; ξ_f; x_s]``.
        Row 1 is exact (``x_1 = x_s``). Fresh copies: modifying them does not touch the cache.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        raise InvalidArgumentError(f"n: expected an integer number of waypoints, got {n!r}")
    if n < 1:
        raise OutOfRangeError(f"n: need at least one waypoint, got {n}")
    b = positive_scalar("b", b)
    t_min = positive_scalar("t_min", t_min)
    t_max = positive_scalar("t_max", t_max)
    if t_max < t_min:
        raise OutOfRangeError(f"t_max: must be >= t_min = {t_min}, got {t_max}")
    interp = as_interpolation(interp)
    lower, upper = _bounds_cached(int(n), b, interp, t_min, t_max)
    return lower.copy(), upper.copy()
