"""Fast exact feasibility: the stance's wrench set in halfspace form (Section V future work).

For a stance, the total wrenches its contacts can produce about a fixed reference point
``p_ref`` form a polyhedron ``H_w = {A w <= b, E w = e}``: a cone when every contact's normal
force is unbounded, a polytope along the directions limited by finite ``max_normal_force``.
It is computed once per stance by double description (generators -> facets). The generators
``[f; tau]`` of the contacts' wrench cones (unit normal force each) are lifted to R^(6+B), B the
number of bounded contacts: a generator of bounded contact k gets a unit entry in coordinate
``s_k`` (it spends normal-force budget), and ``(0, e_k)`` stands for unused budget. The wrench
set is the slice ``s = f_max`` of that cone. The cone's facets come from the convex hull of
``{0}`` and the normalized generators (the facets through the origin), computed in the
generators' linear span so that lower-dimensional sets
(a single point contact, two point contacts, coplanar or collinear contacts) are handled exactly:
directions outside the span become equality rows.

The usual stance (unbounded contacts, a full-rank pointed cone) takes one hull of the cone's
cross-section in 5-D instead (:func:`_pointed_cone_facets`), read from Qhull's merged facets
(:func:`_facet_equations`); a cone that is the whole space (contacts pushing against each other
from all sides) is recognized by a certificate and has no row (:func:`_spans_everything`).

A wrench ``[f; tau]`` needed about the CoM x is moved to the reference,
``tau_ref = tau + (x - p_ref) x f``, and tested against all rows by one matrix product.
Wrenches are normalized by the robot weight m g (torques also by the length scale L), and each
row is scaled to unit norm, so a row's value is the signed distance to that facet in units of
m g.

Layout: the pointedness test and the whole-space certificate are in
:mod:`dcm_gym.contacts.pointed_cones`, the stance's wrench generators about p_ref in
:mod:`dcm_gym.contacts.stance_wrenches`; the Qhull facet path (:func:`_facet_equations`, its
private-Qhull fast path and the ``ConvexHull`` fallback), the double description and
:class:`WrenchPolytope` are here.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from dcm_gym._validation import as_float_array
from dcm_gym.contacts.cones import contact_wrench_generators
from dcm_gym.contacts.contact import Stance
from dcm_gym.contacts.pointed_cones import (
    _orthogonal_basis,
    _pointing_direction,
    _spans_everything,
)
from dcm_gym.contacts.qp import effective_normal_force_bounds
from dcm_gym.contacts.stance_wrenches import _wrench_columns
from dcm_gym.errors import ShapeError, SolverError

__all__ = [
    "MAX_BOUNDED_CONTACTS",
    "PolytopeTooLargeError",
    "WrenchPolytope",
    "cone_halfspaces",
]

#: Default bound on the number of contacts with finite normal force (see WrenchPolytope).
MAX_BOUNDED_CONTACTS = 3


class PolytopeTooLargeError(SolverError):
    """The stance has too many bounded contacts for the double description."""


_RANK_RTOL = 1e-9
_ORIGIN_TOL = 1e-9
#: Entries of the (points x rows) product evaluated at once: 2 MB blocks stay in the cache (the
#: product has only 6 columns, so its cost is the memory traffic of the block; 32 MB blocks ran
#: the duration search's batches of 16,000 samples 2-4x slower)
_CHUNK = 1 << 18


def _span(points: np.ndarray, rtol: float = _RANK_RTOL) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal bases ``(U (D, r), C (D - r, D))`` of the row span and its complement."""
    dim = points.shape[1]
    if points.shape[0] == 0:
        return np.zeros((dim, 0)), np.eye(dim)
    # vt is (D, D) either way; full_matrices only when there are fewer points than D (the
    # complement rows), which saves the (n, n) U of a tall generator matrix
    _, sing, vt = np.linalg.svd(points, full_matrices=points.shape[0] < dim)
    if sing.size == 0 or sing[0] <= 0.0:
        return np.zeros((dim, 0)), np.eye(dim)
    rank = int(np.sum(sing > rtol * sing[0]))
    return vt[:rank].T, vt[rank:]


def _hull(points: np.ndarray) -> ConvexHull:
    try:
        return ConvexHull(points)
    except QhullError:
        try:
            return ConvexHull(points, qhull_options="QJ")
        except QhullError as exc:  # pragma: no cover - qhull failure on valid full-rank input
            raise SolverError(f"qhull failed on the wrench generators: {exc}") from None


#: Qhull options of the facet enumeration: exact pre-merges (``Qx``, scipy's default from 5-D
#: on, used in every dimension here) and no final correction of the outer planes (``Q5``: it
#: only sizes Qhull's reported outer-plane distances, the facets' hyperplanes are unchanged).
_QHULL_OPTIONS = b"Qx Q5"


def _private_qhull():
    """The private ``scipy.spatial._qhull._Qhull`` class, or None where it is missing."""
    try:
        from scipy.spatial import _qhull
    except ImportError:
        return None
    return getattr(_qhull, "_Qhull", None)


#: Whether the slower ``ConvexHull`` path of :func:`_facet_equations` has been warned about.
_FALLBACK_WARNED = False


def _warn_fallback(reason: str) -> None:
    """Warn, once per process, that the private-Qhull fast path is lost (results unchanged)."""
    global _FALLBACK_WARNED
    if _FALLBACK_WARNED:
        return
    _FALLBACK_WARNED = True
    import warnings

    warnings.warn(
        f"dcm_gym.contacts: {reason}; wrench polytopes fall back to scipy's ConvexHull (the "
        "same facets, with about 40 % more hull time). Please report this scipy version.",
        RuntimeWarning,
        stacklevel=3,
    )


def _fast_facet_equations(points: np.ndarray) -> np.ndarray | None:
    """The fast path of :func:`_facet_equations`; None where it is unavailable (warned once).

    Raises:
        QhullError: Qhull failed on the input (degenerate points; the caller retries joggled).
    """
    qhull_class = _private_qhull()
    if qhull_class is None:
        _warn_fallback("scipy.spatial._qhull._Qhull is not available")
        return None
    try:
        qhull = qhull_class(b"i", points, _QHULL_OPTIONS, required_options=b"")
    except (AttributeError, TypeError) as exc:  # a scipy with another signature
        _warn_fallback(f"scipy.spatial._qhull._Qhull has another signature ({exc})")
        return None
    try:
        _, equations = qhull.get_hull_facets()
    except (AttributeError, TypeError, ValueError) as exc:
        _warn_fallback(f"scipy.spatial._qhull._Qhull.get_hull_facets failed ({exc!r})")
        return None
    finally:
        qhull.close()
    return np.asarray(equations, dtype=float)


def _facet_equations(points: np.ndarray) -> np.ndarray:
    """One equation ``[a, off]`` (unit ``a``, ``a . y + off <= 0`` inside) per hull facet.

    Qhull's merged (non-simplicial) facets, read directly: scipy's ``ConvexHull`` always
    triangulates them (``Qt``) and then computes volumes and neighbours, and the triangles of a
    merged facet carry that facet's hyperplane, so its de-duplicated equations are exactly
    these rows (tests/test_scene_prep_exact.py compares them); the triangulation, the extra
    output and the de-duplication took 30 % of the preparation's hull time. scipy's private
    ``_Qhull`` is used where available (tests/test_contacts_qhull_fastpath.py checks that it is
    on the installed scipy), with ``ConvexHull`` as the fallback, which warns once per process
    (and, silently, for the joggled retry on degenerate input).
    """
    pts = np.ascontiguousarray(points, dtype=float)
    try:
        equations = _fast_facet_equations(pts)
    except QhullError:
        return _unique_rows(_hull(pts).equations)
    if equations is None:
        return _unique_rows(_hull(pts).equations)
    return equations


#: Weights of the sort key of :func:`_unique_rows` (any fixed, irrational-looking values).
_ROW_KEY = np.array([1.0, 0.7548776662, 0.5698402910, 0.4301597090, 0.3247179572, 0.2451223338])


def _unique_rows(rows: np.ndarray, decimals: int = 9) -> np.ndarray:
    """Rows without repeats (equal after rounding to ``decimals``), first occurrences in order.

    The rows ``np.unique(..., axis=0, return_index=True)`` picks, without its structured
    sort (5-10x slower): equal rows share a scalar key (a fixed linear form, computed column
    by column so that equal rows give bitwise equal keys), so one stable sort of the keys puts
    them next to each other; if two different rows share a key, a full lexicographic sort
    decides instead.
    """
    if rows.shape[0] <= 1:
        return rows
    cols = rows.shape[1]
    if cols <= _ROW_KEY.size:
        # rows equal after rounding differ by <= 10^-decimals per entry, so their keys by
        # less than 3.4 * 10^-decimals (sum of the weights < 3.4); every gap between sorted
        # keys above that rules repeats out (the usual case: Qhull's facets are distinct)
        key = rows @ _ROW_KEY[:cols]
        gaps = np.diff(np.sort(key))
        tol = 4.0 * 10.0 ** (-decimals) + 1e-15 * float(np.abs(key).max())
        if float(gaps.min()) > tol:
            return rows
    rounded = np.round(rows, decimals) + 0.0  # + 0.0: -0.0 and 0.0 are one value
    if cols <= _ROW_KEY.size:
        key = rounded[:, 0].copy()
        for j in range(1, cols):
            key += _ROW_KEY[j] * rounded[:, j]
        order = np.argsort(key, kind="stable")
        ranked = rounded[order]
        differ = np.any(ranked[1:] != ranked[:-1], axis=1)
        ranked_key = key[order]
        collision = np.any(differ & (ranked_key[1:] == ranked_key[:-1]))
    if cols > _ROW_KEY.size or collision:
        order = np.lexsort(rounded.T[::-1])  # stable: equal rows keep their original order
        ranked = rounded[order]
        differ = np.any(ranked[1:] != ranked[:-1], axis=1)
    first = np.ones(rows.shape[0], dtype=bool)
    first[1:] = differ
    return rows[np.sort(order[first])]


def _pointed_cone_facets(gens: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Facet normals of the full-dimensional pointed cone spanned by unit generators.

    The cone's cross-section ``{w : c . w = 1}`` is the polytope spanned by the generators
    scaled onto that plane; its facets ``a . y + off <= 0`` (in an orthonormal basis B of the
    plane's directions) are the cone's facets ``(B a + off c) . w <= 0``. One convex hull in
    dimension D - 1 instead of the hull of the origin and the generators in dimension D (whose
    facets away from the origin are wasted work): 3-10x faster in the 6-D wrench space.
    """
    basis = _orthogonal_basis(c)
    points = (gens @ basis) / (gens @ c)[:, None]
    eq = _facet_equations(points)
    normals = eq[:, :-1] @ basis.T + eq[:, -1:] * c[None, :]
    normals /= np.sqrt(np.einsum("ij,ij->i", normals, normals))[:, None]
    return _unique_rows(normals)


def cone_halfspaces(generators) -> tuple[np.ndarray, np.ndarray]:
    """Halfspace form of the cone spanned by generators: ``{w : A w <= 0, C w = 0}``.

    Works for cones of any dimension (lower-dimensional ones get equality rows) and for cones
    that contain lines (their lineality needs no row). A full-dimensional pointed cone (the
    usual stance) takes one hull of its cross-section (:func:`_pointed_cone_facets`), any other
    the hull of the origin and the generators in their span.

    Args:
        generators: (m, D) array, one generator per row (zero rows are ignored).

    Returns:
        ``(A (p, D), C (q, D))`` with unit-norm rows.
    """
    gens = as_float_array("generators", generators, (None, None))
    dim = gens.shape[1]
    norms = np.sqrt(np.einsum("ij,ij->i", gens, gens))
    scale = norms.max() if norms.size else 0.0
    keep = norms > 1e-12 * max(scale, 1e-300)
    gens = gens[keep] / norms[keep, None]
    if dim >= 3 and gens.shape[0] > dim:
        # the usual stance: full rank (the singular values suffice to tell) and pointed
        sing = np.linalg.svd(gens, compute_uv=False)
        if sing[0] > 0.0 and sing[-1] > _RANK_RTOL * sing[0]:
            c = _pointing_direction(gens)
            if c is not None:
                return _pointed_cone_facets(gens, c), np.zeros((0, dim))
            if _spans_everything(gens):  # contacts that oppose each other from all sides
                return np.zeros((0, dim)), np.zeros((0, dim))
    basis, complement = _span(gens)
    rank = basis.shape[1]
    if rank == 0:
        return np.zeros((0, dim)), complement
    proj = gens @ basis
    if rank == 1:
        h = proj[:, 0]
        if np.all(h > 0):
            return -basis.T.copy(), complement
        if np.all(h < 0):
            return basis.T.copy(), complement
        return np.zeros((0, dim)), complement
    eq = _facet_equations(np.vstack([np.zeros(rank), proj]))
    through_origin = np.abs(eq[:, -1]) <= _ORIGIN_TOL
    normals = eq[through_origin, :-1]
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    normals = _unique_rows(normals)
    return normals @ basis.T, complement


def _slice(rows: np.ndarray, budget: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``[a_w, a_s]`` of the lifted cone at ``s = budget``: unit-norm ``(A, b)``.

    A budget coefficient ``a_s,k`` is ``<= 0`` and exactly 0 when the facet contains the
    unused-budget ray ``(0, e_k)``; the hull returns such zeros with rounding errors (1e-17),
    which the budget would multiply into facet shifts (at 1e17 times the weight, of the order
    of m g). Coefficients within ``_ORIGIN_TOL`` of 0 are therefore set to 0 (the facet is one
    of the unbounded cone's and does not move with the budget).
    """
    a_w = rows[:, :6]
    nrm = np.sqrt(np.einsum("ij,ij->i", a_w, a_w))
    keep = nrm > 1e-9  # rows on the budget alone (s_k >= 0) hold for every w
    if rows.shape[1] == 6:  # no budget: the unbounded cone's rows
        return a_w[keep] / nrm[keep, None], np.zeros(int(np.count_nonzero(keep)))
    a_s = rows[:, 6:].copy()
    a_s[np.abs(a_s) <= _ORIGIN_TOL] = 0.0
    return a_w[keep] / nrm[keep, None], -(a_s[keep] @ budget) / nrm[keep]


def _pointed_stance_rows(columns: np.ndarray) -> np.ndarray | None:
    """Facet rows of a full-rank stance cone (unbounded contacts), or None.

    The common case of :func:`cone_halfspaces` with fewer steps: the generators have unit
    normal force (no zero rows), the rank test needs only the singular values, and the rows
    come out unit-norm (no slicing); a cone that is the whole space has no row
    (:func:`_spans_everything`). None when the cone is lower-dimensional, or not pointed and
    not the whole space (the caller takes the general path).
    """
    gens = columns / np.sqrt(np.einsum("ij,ij->i", columns, columns))[:, None]
    dim = gens.shape[1]
    if gens.shape[0] <= dim:
        return None
    sing = np.linalg.svd(gens, compute_uv=False)
    if not (sing[0] > 0.0 and sing[-1] > _RANK_RTOL * sing[0]):
        return None
    c = _pointing_direction(gens)
    if c is None:
        # not pointed: no row at all when the cone is the whole space (certified), else None
        return np.zeros((0, dim)) if _spans_everything(gens) else None
    return _pointed_cone_facets(gens, c)


class WrenchPolytope:
    """Feasible total wrenches of a stance about a reference point, in halfspace form.

    Args:
        stance: the stance.
        weight: robot weight m g in N (normalization).
        torque_scale: length L in m dividing torques (the same metric as the QP (34)).
        reference: reference point p_ref (3,) in m; default the mean of the contact points.
        max_bounded_contacts: the most contacts with finite ``max_normal_force`` handled; each
            adds one dimension to the lifted cone (0.1 s for 2, a few s for 3, minutes for 4).

    Raises:
        PolytopeTooLargeError: more bounded contacts than ``max_bounded_contacts``; use the QP.

    Attributes:
        reference: p_ref (3,).
        A, b: inequality rows ``A w_n <= b`` (p, 6), (p,), unit-norm rows, normalized wrench
            ``w_n`` about p_ref.
        E, e: equality rows ``E w_n = e`` (q, 6), (q,).
    """

    def __init__(
        self,
        stance: Stance,
        weight: float,
        torque_scale: float = 1.0,
        reference=None,
        max_bounded_contacts: int = MAX_BOUNDED_CONTACTS,
    ) -> None:
        self.stance = stance
        self.weight = float(weight)
        self.torque_scale = float(torque_scale)
        if reference is None:
            self.reference = stance.positions.mean(axis=0)
        else:
            self.reference = as_float_array("reference", reference, (3,)).copy()
        fmax = effective_normal_force_bounds(stance, self.weight)
        bounded = np.flatnonzero(np.isfinite(fmax))
        if bounded.size > max_bounded_contacts:
            raise PolytopeTooLargeError(
                f"stance {stance}: {bounded.size} contacts with a finite max_normal_force "
                f"(the polytope path handles at most {max_bounded_contacts})"
            )
        # (n, 6): normalized wrench about p_ref per unit lam_n, torque tau - p_ref x f
        columns = _wrench_columns(stance, self.reference, self.torque_scale)
        if bounded.size == 0:  # the cone itself (no lift, no budget)
            rows = _pointed_stance_rows(columns)
            if rows is not None:  # the usual stance: full rank and pointed
                self.A, self.b = rows, np.zeros(rows.shape[0])
                self.E, self.e = np.zeros((0, 6)), np.zeros(0)
                return
            ineq, eq = cone_halfspaces(columns)
            self.A, self.b = _slice(ineq, fmax[bounded])
            self.E, self.e = _slice(eq, fmax[bounded])
            return
        owner = np.concatenate(
            [np.full(contact_wrench_generators(c).shape[1], k) for k, c in enumerate(stance)]
        )
        # lifted cone in R^(6+B): generator (g_j, e_k) spends one unit of contact k's normal
        # force budget s_k, (0, e_k) is unused budget; P = {w : (w, fmax_bounded) in cone}
        slot = np.full(len(stance), -1)
        slot[bounded] = np.arange(bounded.size)
        lift = np.zeros((columns.shape[0], bounded.size))
        spend = slot[owner] >= 0
        lift[np.flatnonzero(spend), slot[owner][spend]] = 1.0
        gens = np.vstack(
            [
                np.hstack([columns, lift]),
                np.hstack([np.zeros((bounded.size, 6)), np.eye(bounded.size)]),
            ]
        )
        budget = fmax[bounded]
        ineq, eq = cone_halfspaces(gens)
        self.A, self.b = _slice(ineq, budget)
        self.E, self.e = _slice(eq, budget)

    @classmethod
    def from_arrays(
        cls,
        stance: Stance,
        weight: float,
        torque_scale: float,
        reference,
        A,
        b,
        E,
        e,
    ) -> WrenchPolytope:
        """A polytope from stored rows (a scene cache), without the double description.

        Raises:
            ShapeError: rows of inconsistent shapes.
        """
        self = cls.__new__(cls)
        self.stance = stance
        self.weight = float(weight)
        self.torque_scale = float(torque_scale)
        self.reference = as_float_array("reference", reference, (3,)).copy()
        self.A = as_float_array("A", A, (None, 6)).copy()
        self.b = as_float_array("b", b, (self.A.shape[0],)).copy()
        self.E = as_float_array("E", E, (None, 6)).copy()
        self.e = as_float_array("e", e, (self.E.shape[0],)).copy()
        return self

    @property
    def n_facets(self) -> int:
        """Number of inequality rows."""
        return int(self.A.shape[0])

    def normalized_wrenches(self, X, W) -> np.ndarray:
        """Move CoM wrenches W (k, 6) at CoMs X (k, 3) to p_ref and normalize; (k, 6)."""
        xa = as_float_array("X", X, (None, 3))
        wa = as_float_array("W", W)
        if wa.shape == (6,):
            wa = np.broadcast_to(wa, (xa.shape[0], 6))
        if wa.shape != (xa.shape[0], 6):
            raise ShapeError(f"W: expected shape (6,) or ({xa.shape[0]}, 6), got {wa.shape}")
        f = wa[:, :3] / self.weight
        tau = wa[:, 3:] / self.weight + np.cross(xa - self.reference, f)
        return np.hstack([f, tau / self.torque_scale])

    def violation(self, X, W) -> np.ndarray:
        """Largest signed facet distance (inequalities) or |equality residual|, in N; (k,).

        Non-positive values mean the wrench lies in the set; positive values are the largest
        facet violation, a lower bound of the distance to the set (in the QP's metric at p_ref).
        """
        w = self.normalized_wrenches(X, W)
        return self._row_violation(w) * self.weight

    def contains(self, X, W, atol: float) -> np.ndarray:
        """Whether each CoM wrench is feasible within ``atol`` N (facet distance); bool (k,).

        ``violation(X, W) <= atol``, computed with fewer rows x samples products where the
        samples come in runs of nearby wrenches (a sampled trajectory): see
        :func:`_screened_contains`.
        """
        w = self.normalized_wrenches(X, W)
        tol = float(atol) / self.weight
        if self.E.shape[0] or not self.A.shape[0] or w.shape[0] < 2 * SCREEN_STRIDE:
            return self._row_violation(w) <= tol
        return _screened_contains(w, self.A, self.b, tol, self._row_norm_bound())

    def _row_norm_bound(self) -> float:
        """The largest row norm of ``A`` (a Lipschitz bound of every row, cached)."""
        bound = getattr(self, "_row_norm", None)
        if bound is None:
            bound = float(np.sqrt(np.einsum("ij,ij->i", self.A, self.A)).max())
            self._row_norm = bound
        return bound

    def _row_violation(self, w: np.ndarray) -> np.ndarray:
        """Largest normalized facet or equality residual of normalized wrenches w (k, 6)."""
        if not self.A.shape[0] and not self.E.shape[0]:
            return np.zeros(w.shape[0])
        out = _max_row(w, self.A, self.b) if self.A.shape[0] else np.full(w.shape[0], -np.inf)
        if self.E.shape[0]:
            step = max(1, _CHUNK // self.E.shape[0])
            for start in range(0, w.shape[0], step):
                residual = w[start : start + step] @ self.E.T
                residual -= self.e
                worst = out[start : start + step]  # a view: updated in place
                np.maximum(worst, np.abs(residual, out=residual).max(axis=1), out=worst)
        return out


#: Every SCREEN_STRIDE-th wrench of a batch is checked against every row (an anchor); the
#: wrenches after it are decided from its value where the bound allows (:func:`_screened_contains`).
SCREEN_STRIDE = 8

#: Slack (normalized units) kept on both sides of a screened decision, above rounding error.
_SCREEN_SLACK = 1e-12


def _screened_contains(w, A, b, tol: float, lipschitz: float) -> np.ndarray:
    """``max(A w_i - b) <= tol`` for each row w_i of w (k, 6), by anchors and a Lipschitz bound.

    Each row of A has norm at most ``lipschitz``, so ``r(w) = max_j (A_j w - b_j)`` moves by at
    most ``lipschitz |w' - w|``. Anchors (every :data:`SCREEN_STRIDE`-th wrench) get ``r``
    exactly; a wrench at distance d from its anchor is feasible when ``r_a + L d <= tol`` and
    infeasible when ``r_a - L d > tol`` (both with :data:`_SCREEN_SLACK`); only the rest are
    checked against every row. The same answers as the full check (up to rounding within the
    slack of ``tol``); on a trajectory sampled every 10 ms most wrenches are decided by their
    anchor.
    """
    k = w.shape[0]
    anchors = np.arange(0, k, SCREEN_STRIDE)
    value = _max_row(w[anchors], A, b)
    owner = np.repeat(np.arange(anchors.size), SCREEN_STRIDE)[:k]
    gap = w - w[anchors][owner]
    reach = lipschitz * np.sqrt(np.einsum("ij,ij->i", gap, gap))
    centre = value[owner]
    inside = centre + reach <= tol - _SCREEN_SLACK
    outside = centre - reach > tol + _SCREEN_SLACK
    out = inside
    open_ = np.flatnonzero(~(inside | outside))
    if open_.size:
        out[open_] = _max_row(w[open_], A, b) <= tol
    return out


def _max_row(w, A, b) -> np.ndarray:
    """``max_j (A_j w_i - b_j)`` for each row w_i of w, in cache-sized blocks."""
    out = np.empty(w.shape[0])
    step = max(1, _CHUNK // max(A.shape[0], 1))
    for start in range(0, w.shape[0], step):
        product = w[start : start + step] @ A.T
        product -= b
        product.max(axis=1, out=out[start : start + step])
    return out
